//! More than one machine: a zenoh router (`reach router`, its own process) with every stage a zenoh
//! client of it, so the stages can reach each other only through the router. The paper's experiment (at
//! κ = 1: teach, learn, Table I's upper half, build, plan, execute) runs across it; the router's admin
//! space shows every stage connected to it as a client; with the router gone nothing reaches anything.

mod support;

use std::process::{Command, Stdio};
use std::time::Duration;

use protocol::session::reserve_loopback_endpoint;
use reach::paper::{run_paper, PaperOptions};
use reach::stages::{workspace_root, Launch, Network, Stage};
use reach::world::{World, WorldOptions};

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_stages_reach_each_other_only_through_the_router() {
    let router_port = reserve_loopback_endpoint();
    let router_endpoint = router_port.to_string();
    let child = Command::new(env!("CARGO_BIN_EXE_reach"))
        .args(["router", "--listen", &router_endpoint, "--no-multicast-scouting", "--insecure"])
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let mut router = Stage {
        name: "router".into(),
        child,
        endpoint: router_endpoint.clone(),
        port: Some(router_port),
        restart: None,
    };

    let data = tempfile::tempdir().unwrap();
    let options = WorldOptions {
        data_dir: data.path().to_path_buf(),
        launch: Launch {
            dir: workspace_root(),
            network: Network::Router(router_endpoint.clone()),
            ..Launch::default()
        },
        ..WorldOptions::default()
    };
    let world = World::start(&options).await.unwrap();

    // Who is connected to the router, by its own account (zenoh's admin space).
    let routers: Vec<_> = world.session.info().routers_zid().await.collect();
    assert_eq!(routers.len(), 1, "this process is a client of exactly one router");
    let peers: Vec<_> = world.session.info().peers_zid().await.collect();
    assert!(peers.is_empty(), "a client has no peers: {peers:?}");
    let admin = format!("@/{}/router", routers[0]);
    let replies = world.session.get(&admin).timeout(Duration::from_secs(5)).await.unwrap();
    let reply = replies.recv_async().await.unwrap();
    let info: serde_json::Value =
        serde_json::from_slice(&reply.result().unwrap().payload().to_bytes()).unwrap();
    let sessions = info["sessions"].as_array().expect("the router lists its sessions");
    // plant, database, human, teach recorder, executor, torque learner, planner, and this process: each
    // one client, one link.
    assert_eq!(sessions.len(), 8, "{}", serde_json::to_string_pretty(&info).unwrap());
    for s in sessions {
        assert_eq!(s["whatami"], "client", "{s}");
        assert_eq!(s["links"].as_array().map(Vec::len), Some(1), "{s}");
    }

    let out = data.path().join("report");
    let o = PaperOptions {
        scenario: workspace_root().join("scenarios/default.toml"),
        movements: Some(vec!["reach-a".into(), "reach-b".into()]),
        kappas: vec![1.0],
        out: out.clone(),
        feedforward: vec![protocol::msg::learner::Target::Commanded],
        plant_config: None,
        configurations: 0,
        seed: 1,
    };
    let result = run_paper(&world, &o, |p| eprintln!("[{}/{}] {}", p.step, p.steps, p.what)).await.unwrap();
    for c in &result.checks {
        eprintln!("{} = {:.2} ({})", c.what, c.value, c.bound);
    }
    // Table I's upper half through the router, as in the mesh: the ratios of the executor issue.
    for c in result.checks.iter().filter(|c| c.what.starts_with("Task1:") || c.what.starts_with("Task2:")) {
        assert!(c.ok, "{} = {} ({})", c.what, c.value, c.bound);
    }
    assert_eq!(result.plans.len(), 2);

    // Without the router nothing reaches anything.
    router.stop();
    let db = protocol::client::DbClient::new(&world.session, &world.keys);
    let gone = tokio::time::timeout(Duration::from_secs(20), db.demonstrations()).await;
    assert!(matches!(gone, Ok(Err(_))), "the database still answered without the router: {gone:?}");
}
