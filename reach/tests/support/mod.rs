//! What the system tests share: every stage started in a temporary data directory, and a synthetic
//! kinematic CMP stored like a demonstration's.

#![allow(dead_code)]

use database::store::{NewCmp, NewDemonstration, Provenance};
use database::DbClient;
use primitives::{Cmp, Dmp, DmpConfig, Regression};
use reach::stages::{workspace_root, Launch};
use reach::world::{World, WorldOptions};

/// Every stage, run from the workspace root with its data in a fresh temporary directory (kept alive by
/// the returned guard); `plant_args` are extra flags of `plant-sim run`.
pub async fn world(plant_args: &[&str]) -> (World, tempfile::TempDir) {
    world_with(plant_args, &[]).await
}

/// [`world`], with extra flags of `executor run` too.
pub async fn world_with(plant_args: &[&str], executor_args: &[&str]) -> (World, tempfile::TempDir) {
    let data = tempfile::tempdir().unwrap();
    let options = WorldOptions {
        data_dir: data.path().to_path_buf(),
        plant_args: plant_args.iter().map(|s| s.to_string()).collect(),
        executor_args: executor_args.iter().map(|s| s.to_string()).collect(),
        launch: Launch { dir: workspace_root(), ..Launch::default() },
        ..WorldOptions::default()
    };
    (World::start(&options).await.unwrap(), data)
}

/// The short reach of the recording and monitor tests: from and to (rad), 2 s.
pub const SHORT_REACH: ([f64; 7], [f64; 7]) =
    ([-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0], [0.0, 0.6, 0.2, -1.1, 0.2, 0.8, 0.2]);

/// Store [`SHORT_REACH`] as the demonstration and kinematic CMP `short` (2 s, fitted on 201 points).
pub async fn store_short_reach(world: &World) {
    let (a, b) = SHORT_REACH;
    store_minimum_jerk(world, "short", &a, &b, 2.0, 200).await;
}

/// Store a minimum-jerk reach from `a` to `b` over `duration` s (fitted on `samples` + 1 points) as the
/// demonstration and kinematic CMP `name`.
pub async fn store_minimum_jerk(
    world: &World,
    name: &str,
    a: &[f64],
    b: &[f64],
    duration: f64,
    samples: usize,
) {
    let times: Vec<f64> = (0..=samples).map(|i| i as f64 * duration / samples as f64).collect();
    let q: Vec<Vec<f64>> = times
        .iter()
        .map(|t| {
            let s = t / duration;
            let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            a.iter().zip(b).map(|(x, y)| x + (y - x) * p).collect()
        })
        .collect();
    let dmp = Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap().0;
    let db = DbClient::new(&world.session, &world.keys);
    let demo = NewDemonstration {
        name: name.into(),
        metadata: serde_json::json!({"source": format!("synthetic minimum-jerk reach, {duration} s")}),
        recording: None,
        kinematic_dmp: serde_json::to_value(&dmp).unwrap(),
    };
    db.put_demonstration(demo, true).await.unwrap();
    let cmp = NewCmp {
        name: name.into(),
        provenance: Provenance::Demonstrated { demonstration: name.into() },
        body: serde_json::to_value(Cmp::new(dmp)).unwrap(),
        time_scales: vec![],
        fit_report: serde_json::json!({}),
    };
    db.put_cmp(cmp, true).await.unwrap();
}
