//! `reach paper` as a user runs it: the binary starts every stage, runs the experiment and writes the
//! report; Table I's CSV has the paper's columns and labels, and the upper half meets the ratios.
//! Sized for the suite: four of the default scenario's six movements (the Fig. 4 pair, the crossing and one
//! way back) and two drawn configurations.

use std::process::Command;

#[test]
fn reach_paper_writes_table_one_beside_the_papers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let root = reach::stages::workspace_root();
    // A plant configuration as a user writes one: one setting, the defaults for the rest.
    let plant = dir.path().join("plant.toml");
    std::fs::write(&plant, "seed = 3\n").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_reach"))
        .args([
            "paper",
            "--out",
            out.to_str().unwrap(),
            "--data-dir",
            dir.path().join("data").to_str().unwrap(),
        ])
        .args(["--listen", "tcp/127.0.0.1:0"])
        .args(["--plant", plant.to_str().unwrap()])
        .args(["--movements", "reach-a,reach-b,reach-c,reach-e", "--configurations", "2"])
        .args(["--rerun", dir.path().join("paper.rrd").to_str().unwrap()])
        .current_dir(&root)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "reach paper failed: {}\n{stdout}", String::from_utf8_lossy(&run.stderr));
    eprintln!("{stdout}");
    let csv = std::fs::read_to_string(out.join("table1.csv")).unwrap();
    let paper = reach::report::PAPER_TABLE1;
    let header = |t: &str| t.lines().find(|l| l.starts_with("task,")).unwrap().to_string();
    // The paper's columns, then which torque each row fed forward.
    assert_eq!(header(&csv), format!("{},feedforward", header(paper)));
    for l in csv.lines().skip(1) {
        let ok = if l.contains(",C_low+tau_ff,") {
            l.ends_with(",commanded") || l.ends_with(",compensated")
        } else {
            l.ends_with(",none")
        };
        assert!(ok, "{l}");
    }
    // The plant it ran on, in full: the given setting and every default.
    let used = std::fs::read_to_string(out.join("plant.toml")).unwrap();
    assert!(used.contains("seed = 3") && used.contains("torque_loop_gain"), "{used}");
    // Task1/Task2: C_high, C_low at κ 1; for each of the two torques, C_low + τ_ff at κ 1-3 of Task1,
    // Task2, Task12 and Task21; mean and std each.
    assert_eq!(csv.lines().count(), 1 + 2 * (2 * 2 + 2 * 4 * 3));
    for label in [
        "Task1,C_high,1,mean",
        "Task2,C_low,1,std",
        "Task12,C_low+tau_ff,3,mean",
        "Task21,C_low+tau_ff,2,std",
    ] {
        assert!(csv.contains(label), "{label} missing");
    }
    // The calibration targets (the plant's settings were chosen on these rows, docs/plant.md): Σ C_high
    // ≤ 20 and Σ C_low / Σ C_high ≥ 40 for both demonstrations. The predictions are printed.
    let sum = |label: &str, method: &str| -> f64 {
        let line = csv
            .lines()
            .find(|l| l.starts_with(label) && l.ends_with(&format!(",{method}")))
            .unwrap_or_else(|| panic!("{label} ({method}) missing"));
        line.split(',').nth(11).unwrap().parse().unwrap()
    };
    for task in ["Task1", "Task2"] {
        let high = sum(&format!("{task},C_high,1,mean"), "none");
        let low = sum(&format!("{task},C_low,1,mean"), "none");
        let mut line = format!("{task}: Σ C_high {high:.2}, C_low / C_high {:.0}", low / high);
        for method in ["commanded", "compensated"] {
            let ff = sum(&format!("{task},C_low+tau_ff,1,mean"), method);
            line += &format!(", C_low / (C_low + τ_ff, {method}) {:.0}", low / ff);
        }
        eprintln!("{line}");
        assert!(high <= 20.0, "{task}: Σ C_high {high}");
        assert!(low >= 40.0 * high, "{task}: Σ C_low {low} vs Σ C_high {high}");
    }
    for task in ["Task12", "Task21"] {
        for method in ["commanded", "compensated"] {
            let per_kappa: Vec<f64> =
                (1..=3).map(|k| sum(&format!("{task},C_low+tau_ff,{k},mean"), method)).collect();
            eprintln!("{task}: Σ C_low + τ_ff ({method}) at κ 1, 2, 3: {per_kappa:.2?}");
        }
    }
    for check in [
        "Task1: Σ C_low / Σ C_high (calibration)",
        "Task2: Σ C_high (calibration)",
        "Task2: Σ C_low / Σ (C_low + τ_ff, commanded) at κ = 1",
    ] {
        let line = stdout.lines().find(|l| l.contains(check)).unwrap();
        assert!(line.ends_with("| ok |"), "{line}");
    }
    let md = std::fs::read_to_string(out.join("table1.md")).unwrap();
    assert!(md.contains("(0.306)"));
    assert!(
        md.contains("the paper's method")
            && md.contains("Where the numbers depart from the paper's")
            && md.contains("the same C_high runs")
            && md.contains("## Ours beside the paper's method"),
        "{md}"
    );

    // The library: every ordered pair of the four, at every κ where it was found. a, b and c join (the
    // corridor a and b share, crossed by c): found with a switch, each at one level over its κ rows. e
    // passes the corridor the other way: nothing it shares with them, so every pair with it is no_path.
    let synthesis = std::fs::read_to_string(out.join("synthesis.csv")).unwrap();
    eprintln!("{synthesis}");
    let mut lines = synthesis.lines();
    assert_eq!(lines.next(), Some(reach::library::SYNTHESIS_HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let joined = ["reach-a", "reach-b", "reach-c"];
    for from in ["reach-a", "reach-b", "reach-c", "reach-e"] {
        for to in ["reach-a", "reach-b", "reach-c", "reach-e"].into_iter().filter(|&t| t != from) {
            let pair: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == from && r[1] == to).collect();
            if joined.contains(&from) && joined.contains(&to) {
                assert_eq!(pair.len(), 3, "{from} → {to}: one row per κ");
                for r in &pair {
                    assert_eq!(r[3], "ok", "{r:?}");
                    assert!(r[6].parse::<usize>().unwrap() >= 1, "{from} → {to} switches nowhere: {r:?}");
                    assert_eq!((r[4], r[5]), (pair[0][4], pair[0][5]), "one plan for every κ");
                    let (sum, demo): (f64, f64) = (r[7].parse().unwrap(), r[8].parse().unwrap());
                    assert!(sum.is_finite() && demo > 0.0, "{r:?}");
                    assert_eq!(r[9], "demonstration_segments", "the planner's default synthesis: {r:?}");
                }
            } else {
                assert_eq!(pair.len(), 1, "{from} → {to}: one row without a path");
                assert_eq!(pair[0][3], "no_path", "{from} → {to}: {:?}", pair[0]);
            }
        }
    }
    assert!(md.contains("## The library") && md.contains("**Found: 6 of 12 pairs**"), "{md}");
    // Each demonstration from its own start to its own end, at κ = 1: the synthesis's error without a switch.
    let resynthesis = std::fs::read_to_string(out.join("resynthesis.csv")).unwrap();
    let own: Vec<&str> = resynthesis.lines().skip(1).collect();
    assert_eq!(own.len(), 4, "{resynthesis}");
    for l in own {
        let f: Vec<&str> = l.split(',').collect();
        assert!(f[0] == f[1] && f[2] == "1" && f[3] == "ok" && f[6] == "0", "{l}");
    }
    let configurations = std::fs::read_to_string(out.join("configurations.csv")).unwrap();
    assert_eq!(configurations.lines().next(), Some(reach::library::CONFIGURATIONS_HEADER));
    assert_eq!(configurations.lines().count(), 1 + 2, "{configurations}");

    // Figs. 3-6 and the library's as PNG files that decode (their content is tested in reach::figures).
    for fig in [
        "fig3_controllers.png",
        "fig4_task_space.png",
        "fig5_task_space_planes.png",
        "fig6_synthesized.png",
        "fig_library.png",
    ] {
        let file = std::fs::File::open(out.join(fig)).unwrap_or_else(|e| panic!("{fig}: {e}"));
        let info = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
        assert!(info.info().width >= 800 && info.info().height >= 500, "{fig}");
        assert!(stdout.contains(fig), "{fig} not listed: {stdout}");
    }

    // The MCAP of all the experiment's traffic, read by the independent Python readers: every channel has
    // a schema and every message decodes; the robot's streams, the executor's tracking and the stages'
    // JSON publications are there.
    let traffic = out.join("traffic.mcap");
    let script = root.join("plant-sim/tests/python/check_mcap.py");
    let check =
        Command::new("python3").arg(script).arg(&traffic).output().expect(
            "python3 with mcap and mcap-ros2-support is required: pip install -r .ci/requirements.txt",
        );
    assert!(check.status.success(), "check_mcap.py: {}", String::from_utf8_lossy(&check.stderr));
    let seen: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    let channels = seen["channels"].as_array().unwrap();
    for c in channels {
        assert!(c["schema_bytes"].as_u64().unwrap() > 0, "{c}");
    }
    let decoded = |topic: &str| {
        channels.iter().find(|c| c["topic"] == topic).and_then(|c| c["decoded"].as_u64()).unwrap_or(0)
    };
    // Teaching, learning at three κ and every evaluation: far more than 50 s of 1 kHz periods.
    assert!(decoded("reach/robot/lwr/state") > 50_000, "{seen}");
    assert!(decoded("reach/robot/lwr/command") > 50_000, "{seen}");
    assert!(decoded("reach/executor/lwr/tracking") > 1_000, "{seen}");
    assert!(stdout.contains("traffic.mcap"), "{stdout}");

    // The live Rerun view, saved: the .rrd file is complete (its footer, written when the monitor is
    // stopped as by Ctrl-C) and opens with rerun-sdk of the monitor's version, with the executor's e(t)
    // and the arm's links (monitor/tests covers the content).
    let rrd = dir.path().join("paper.rrd");
    let script = "import sys, json\nfrom rerun.experimental import RrdReader\nr = RrdReader(sys.argv[1])\nr.store()\n\
                  rows = {}\nfor c in r.stream().to_chunks():\n    rows[str(c.entity_path)] = rows.get(str(c.entity_path), 0) + c.num_rows\n\
                  print(json.dumps({'recordings': len(r.recordings()), 'rows': rows}))\n";
    let read = Command::new("python3")
        .args(["-c", script])
        .arg(&rrd)
        .output()
        .expect("python3 with rerun-sdk is required: pip install -r .ci/requirements.txt");
    assert!(
        read.status.success(),
        "rerun-sdk cannot read {}: {}",
        rrd.display(),
        String::from_utf8_lossy(&read.stderr)
    );
    let seen: serde_json::Value = serde_json::from_slice(&read.stdout).unwrap();
    assert_eq!(seen["recordings"], 1, "{seen}");
    let rows = seen["rows"].as_object().unwrap();
    let rows_of = |prefix: &str| {
        rows.iter().filter(|(k, _)| k.starts_with(prefix)).map(|(_, v)| v.as_u64().unwrap()).sum::<u64>()
    };
    assert!(rows_of("/tracking/executor") > 100, "{seen}");
    assert!(rows_of("/world/robot") > 100, "{seen}");
}
