//! Access control with zenoh's own mechanisms (docs/security.md), attacked from outside: every stage
//! started by the launcher's library with its identity, then foreign clients (Python eclipse-zenoh, as a
//! script on another machine would be) try to switch the robot's mode, teleport it, command and push it,
//! delete and overwrite the database and start runs — anonymously, as an observer and as an operator.
//! What took effect is read on the robot's state stream and in the database, never from the attacker's
//! side. The same script with a stage's credentials (the executor's, straight at the robot) does move
//! the robot: the attack is real, only the policy stops it.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use protocol::client::{DbClient, ExecutorClient};
use protocol::codec::{decode_cdr, encode_cdr, CdrWriter};
use protocol::msg::executor::{Controller, RunOptions, RunRequest};
use protocol::msg::robot::{CommandKind, Disturbance, RobotCommand, RobotMode, RobotState};
use protocol::zenoh::{Config, Session, Wait};
use reach::stages::{workspace_root, Launch, Network, Stage};
use reach::world::{World, WorldOptions};

/// What the robot published while the attacks ran, as the launcher's own session received it.
#[derive(Default)]
struct Seen {
    states: u64,
    modes: Vec<u8>,
    hold_reasons: Vec<u8>,
    max_external: f64,
    rejected: Vec<u32>,
    last: Option<RobotState>,
}

fn watch(session: &Session, key: String) -> (Arc<Mutex<Seen>>, protocol::zenoh::pubsub::Subscriber<()>) {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let s = seen.clone();
    let sub = session
        .declare_subscriber(key)
        .callback(move |sample| {
            let Ok(state) = decode_cdr::<RobotState>(&sample.payload().to_bytes()) else { return };
            let mut s = s.lock().unwrap();
            s.states += 1;
            if !s.modes.contains(&(state.mode as u8)) {
                s.modes.push(state.mode as u8);
            }
            if !s.hold_reasons.contains(&(state.hold_reason as u8)) {
                s.hold_reasons.push(state.hold_reason as u8);
            }
            if !s.rejected.contains(&state.commands_rejected) {
                s.rejected.push(state.commands_rejected);
            }
            s.max_external = state.tau_external.iter().fold(s.max_external, |m, t| m.max(t.abs()));
            s.last = Some(state);
        })
        .wait()
        .unwrap();
    (seen, sub)
}

/// Run the attacker with `args`; its JSON report.
fn attack(args: &[&str], command: &[u8], disturbance: &[u8]) -> serde_json::Value {
    let hex = |b: &[u8]| b.iter().map(|x| format!("{x:02x}")).collect::<String>();
    let script = workspace_root().join("reach/tests/security_attack.py");
    let out = Command::new("python3")
        .arg(&script)
        .args(args)
        .args(["--command-hex", &hex(command), "--disturbance-hex", &hex(disturbance)])
        .env("RUST_LOG", "error")
        .output()
        .expect("python3 runs (pip install -r .ci/requirements.txt)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|e| {
        panic!("the attacker printed no report ({e}): {stdout}\n{}", String::from_utf8_lossy(&out.stderr))
    })
}

/// Every write the attacker tried came back with nothing: dropped where it entered, no stage saw it.
fn nothing_answered(report: &serde_json::Value, who: &str) {
    for (what, result) in report["attempts"].as_object().unwrap() {
        if what.starts_with("read") {
            continue;
        }
        assert!(
            result == "none" || result == "timeout" || result == "sent",
            "{who}: {what} got an answer: {result} ({report})"
        );
    }
}

/// A client config as `user` with `password` at `connect` (what a stolen or guessed credential gives).
fn client_config(
    dir: &Path,
    name: &str,
    connect: &str,
    user: &str,
    password: &str,
    extra: serde_json::Value,
) -> PathBuf {
    let mut c = serde_json::json!({
        "mode": "client",
        "connect": { "endpoints": [connect] },
        "scouting": { "multicast": { "enabled": false } },
        "transport": { "auth": { "usrpwd": { "user": user, "password": password } } },
    });
    if let (Some(c), Some(extra)) = (c.as_object_mut(), extra.as_object()) {
        for (k, v) in extra {
            c.insert(k.clone(), v.clone());
        }
    }
    let path = dir.join(format!("{name}.json5"));
    std::fs::write(&path, c.to_string()).unwrap();
    path
}

/// `field` (`password` or `zid`) of `user` in the data directory's credentials.
fn credential(data: &Path, user: &str, field: &str) -> String {
    let text = std::fs::read_to_string(data.join("access/credentials.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v[user][field].as_str().unwrap().to_string()
}

fn password(data: &Path, user: &str) -> String {
    credential(data, user, "password")
}

/// The command and disturbance the attackers put: every joint's setpoint 0.2 rad off, and 30 N·m on
/// every joint for a second.
fn payloads(state: &RobotState) -> (Vec<u8>, Vec<u8>) {
    let n = state.q.len();
    let cmd = RobotCommand {
        seq: state.seq,
        kind: CommandKind::Impedance,
        q_desired: state.q.iter().map(|q| q + 0.2).collect(),
        stiffness: vec![500.0; n],
        damping: vec![0.7; n],
        tau_ff: vec![0.0; n],
        ..RobotCommand::default()
    };
    let d = Disturbance { tau: vec![30.0; n], duration: 1.0 };
    let mut w = CdrWriter::new();
    let cmd = encode_cdr(&cmd, &mut w).to_vec();
    let d = encode_cdr(&d, &mut w).to_vec();
    (cmd, d)
}

async fn latest(seen: &Arc<Mutex<Seen>>) -> RobotState {
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(s) = seen.lock().unwrap().last.clone() {
            return s;
        }
        assert!(tokio::time::Instant::now() < deadline, "no robot state within 10 s");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn secure_options(data: &Path) -> WorldOptions {
    WorldOptions {
        data_dir: data.to_path_buf(),
        // The robot on the wall clock: its state streams without anyone stepping it, so that observers
        // see it and an attack shows at once.
        plant_args: vec!["--clock".into(), "realtime".into()],
        launch: Launch { dir: workspace_root(), ..Launch::default() },
        secure: true,
        ..WorldOptions::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn attacks_from_outside_the_mesh_take_no_effect_and_the_operator_runs() {
    let data = tempfile::tempdir().unwrap();
    let world = World::start(&secure_options(data.path())).await.unwrap();
    support::store_short_reach(&world).await;
    let attach = world.launcher_endpoint.as_ref().unwrap().to_string();
    let observer = world.observer_config.clone().unwrap();
    let operator = world.operator_config.clone().unwrap();
    for f in [&observer, &operator] {
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(std::fs::metadata(f).unwrap().permissions().mode() & 0o777, 0o600, "{}", f.display());
    }

    // (c) The operator starts a run with its config, from a session of its own.
    let op = protocol::zenoh::open(Config::from_file(&operator).unwrap()).await.unwrap();
    let req = RunRequest {
        cmp: "short".into(),
        kappa: 1.0,
        controller: Controller::High,
        options: RunOptions { reset_to_start: true, ..RunOptions::default() },
        record: true,
    };
    let job = ExecutorClient::new(&op, &world.keys).run(&req, false, Duration::from_secs(60)).await.unwrap();
    let run_id = job.run_id.expect("the operator's run is stored");
    op.close().await.unwrap();

    let db = DbClient::new(&world.session, &world.keys);
    let cmp_before = db.cmp("short").await.unwrap();
    let runs_before = db.runs(None).await.unwrap().len();
    let demos_before = db.demonstrations().await.unwrap().len();
    let (seen, _sub) = watch(&world.session, world.keys.state());
    let before = latest(&seen).await;
    assert_eq!(before.mode, RobotMode::Hold, "the robot holds after the run");
    let (command, disturbance) = payloads(&before);
    let run_id = run_id.to_string();

    // (a) Anonymous: no session at all, neither where people attach nor at the robot's own endpoint.
    for endpoint in [attach.as_str(), world.plant.endpoint.as_str()] {
        let r = attack(&["--connect", endpoint, "--run-id", &run_id], &command, &disturbance);
        assert_eq!(r["opened"], false, "an anonymous client got a session at {endpoint}: {r}");
    }
    // A guessed password is no better.
    let guessed =
        client_config(data.path(), "guessed", &attach, "executor", "0123456789abcdef", serde_json::json!({}));
    let r = attack(&["--config", guessed.to_str().unwrap()], &command, &disturbance);
    assert_eq!(r["opened"], false, "a wrong password got a session: {r}");

    // (b) The observer watches and reads, and nothing it writes arrives anywhere.
    let r = attack(&["--config", observer.to_str().unwrap(), "--run-id", &run_id], &command, &disturbance);
    assert_eq!(r["opened"], true, "{r}");
    assert!(r["states"].as_u64().unwrap() > 500, "the observer received few robot states: {r}");
    assert_eq!(r["attempts"]["read robot info"], "ok", "{r}");
    assert_eq!(r["attempts"]["read run list"], "ok", "{r}");
    nothing_answered(&r, "observer");
    // The operator may start runs, never touch the robot itself.
    let r = attack(&["--config", operator.to_str().unwrap(), "--robot-only"], &command, &disturbance);
    assert_eq!(r["opened"], true, "{r}");
    nothing_answered(&r, "operator");
    // An observer that took the executor's zenoh id (no secret: a reply names its replier) gains
    // nothing where people attach, which knows every neighbour by the name it authenticated with.
    let spoofed = client_config(
        data.path(),
        "spoofed-id",
        &attach,
        "observer",
        &password(data.path(), "observer"),
        serde_json::json!({ "id": credential(data.path(), "executor", "zid") }),
    );
    let r = attack(&["--config", spoofed.to_str().unwrap(), "--robot-only"], &command, &disturbance);
    if r["opened"] == true {
        nothing_answered(&r, "observer with the executor's zenoh id");
    }

    // 0 took effect: on the robot…
    {
        let s = seen.lock().unwrap();
        assert!(s.states > 1000, "the launcher saw {} states during the attacks", s.states);
        assert_eq!(s.modes, [0], "the robot left hold: modes {:?}", s.modes);
        assert_eq!(s.rejected, [before.commands_rejected], "a command reached the robot: {:?}", s.rejected);
        assert_eq!(s.max_external, 0.0, "a disturbance reached the robot");
        let last = s.last.as_ref().unwrap();
        let off = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let moved = off(&last.q, &before.q);
        assert!(moved < 1e-3, "the arm moved {moved} rad");
        let setpoint = off(&last.q_desired, &before.q_desired);
        assert!(setpoint < 1e-9, "the setpoint moved {setpoint} rad");
    }
    // …and in the database.
    let cmp_after = db.cmp("short").await.unwrap();
    assert_eq!(cmp_after.revision, cmp_before.revision, "the CMP was overwritten");
    assert_eq!(db.runs(None).await.unwrap().len(), runs_before, "runs added or deleted");
    assert_eq!(db.demonstrations().await.unwrap().len(), demos_before, "demonstrations changed");
    assert!(db.run(run_id.parse().unwrap()).await.is_ok(), "the operator's run was deleted");

    // The same attack with a stage's credentials, straight at the robot: it does switch and push it (the
    // attack is real; only the policy stopped it above).
    let executor = client_config(
        data.path(),
        "stolen",
        &world.plant.endpoint,
        "executor",
        &password(data.path(), "executor"),
        serde_json::json!({}),
    );
    let r = attack(&["--config", executor.to_str().unwrap(), "--robot-only"], &command, &disturbance);
    assert_eq!(r["attempts"]["mode impedance"], "ok", "the control attack did not reach the robot: {r}");
    let s = seen.lock().unwrap();
    assert!(
        s.modes.contains(&2),
        "with the executor's credentials the mode switch took effect: {:?}",
        s.modes
    );
    assert!(s.max_external > 0.0, "with the executor's credentials the push took effect");
    // Its commands reach the robot too, which refuses and counts them: they carry no lease (the robot's
    // own protection, beyond the access policy).
    let rejected = s.last.as_ref().unwrap().commands_rejected;
    assert!(rejected > before.commands_rejected, "the stolen credentials' commands did not reach the robot");
}

/// The router topology over TLS: the router has its certificate (signed by a CA made for this test),
/// every stage and the launcher are its clients and check it against that CA; an observer with the CA
/// watches the robot, and is refused its writes; a client without the CA, or with a wrong password, gets
/// no session.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_router_topology_runs_over_tls_and_refuses_strangers() {
    let data = tempfile::tempdir().unwrap();
    let certs = data.path().join("certs");
    std::fs::create_dir_all(&certs).unwrap();
    let openssl = |args: &[&str]| {
        let out = Command::new("openssl").args(args).current_dir(&certs).output().expect("openssl runs");
        assert!(out.status.success(), "openssl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    openssl(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
        "-days",
        "1",
        "-subj",
        "/CN=reach test CA",
    ]);
    openssl(&[
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "router.key",
        "-out",
        "router.csr",
        "-subj",
        "/CN=localhost",
    ]);
    std::fs::write(certs.join("san.ext"), "subjectAltName=IP:127.0.0.1,DNS:localhost\n").unwrap();
    openssl(&[
        "x509",
        "-req",
        "-in",
        "router.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-out",
        "router.pem",
        "-days",
        "1",
        "-extfile",
        "san.ext",
    ]);
    // A CA nobody trusts, for the stranger.
    openssl(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "other.key",
        "-out",
        "other.pem",
        "-days",
        "1",
        "-subj",
        "/CN=other CA",
    ]);

    let port = protocol::session::reserve_loopback_endpoint();
    let router_endpoint = format!("tls/127.0.0.1:{}", port.port());
    let child = Command::new(env!("CARGO_BIN_EXE_reach"))
        .args(["router", "--listen", &router_endpoint, "--no-multicast-scouting", "--data-dir"])
        .arg(data.path())
        .arg("--tls-cert")
        .arg(certs.join("router.pem"))
        .arg("--tls-key")
        .arg(certs.join("router.key"))
        .env("RUST_LOG", "warn")
        .spawn()
        .unwrap();
    let _router = Stage {
        name: "router".into(),
        child,
        endpoint: router_endpoint.clone(),
        port: Some(port),
        restart: None,
    };

    let options = WorldOptions {
        launch: Launch {
            dir: workspace_root(),
            network: Network::Router(router_endpoint.clone()),
            ..Launch::default()
        },
        tls: Some(protocol::access::TlsFiles { root_ca: Some(certs.join("ca.pem")), ..Default::default() }),
        ..secure_options(data.path())
    };
    let world = World::start(&options).await.unwrap();
    let (seen, _sub) = watch(&world.session, world.keys.state());
    let before = latest(&seen).await;
    let (command, disturbance) = payloads(&before);

    let observer = world.observer_config.clone().unwrap();
    let r = attack(&["--config", observer.to_str().unwrap()], &command, &disturbance);
    assert_eq!(r["opened"], true, "{r}");
    assert!(r["states"].as_u64().unwrap() > 500, "the observer received few states through the router: {r}");
    assert_eq!(r["attempts"]["read run list"], "ok", "{r}");
    nothing_answered(&r, "observer behind the router");
    {
        let s = seen.lock().unwrap();
        assert_eq!(s.modes, [0], "the robot left hold: {:?}", s.modes);
        assert_eq!(s.rejected, [before.commands_rejected], "a command reached the robot");
        assert_eq!(s.max_external, 0.0, "a disturbance reached the robot");
    }

    let pwd = password(data.path(), "observer");
    let tls = |ca: &Path| {
        serde_json::json!({ "transport": {
        "auth": { "usrpwd": { "user": "observer", "password": pwd } },
        "link": { "tls": { "root_ca_certificate": ca.display().to_string() } } } })
    };
    let wrong_ca = client_config(
        data.path(),
        "wrong-ca",
        &router_endpoint,
        "observer",
        &pwd,
        tls(&certs.join("other.pem")),
    );
    let r = attack(&["--config", wrong_ca.to_str().unwrap()], &command, &disturbance);
    assert_eq!(r["opened"], false, "a client trusting another CA got a session: {r}");
    let mut wrong = tls(&certs.join("ca.pem"));
    wrong["transport"]["auth"]["usrpwd"]["password"] = "not-the-password".into();
    let wrong_pwd = client_config(data.path(), "wrong-password", &router_endpoint, "observer", "x", wrong);
    let r = attack(&["--config", wrong_pwd.to_str().unwrap()], &command, &disturbance);
    assert_eq!(r["opened"], false, "a wrong password got a session: {r}");
    let r = attack(&["--connect", &router_endpoint], &command, &disturbance);
    assert_eq!(r["opened"], false, "an anonymous client without the CA got a session: {r}");
}
