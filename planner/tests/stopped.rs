//! A planner process stopped with SIGSTOP (real planner and database processes): a client's plan gets
//! reach's JSON `timeout` (or `unavailable` once zenoh's lease closed the link) within the timeout it asked
//! for — never zenoh's bare "Timeout", never no answer — and once the process continues (SIGCONT) the
//! planner answers again, also after a stop longer than zenoh's 10 s lease, which closes the links and
//! undeclares the planner's liveliness token until they are opened again.
//!
//! The planner's answer used here is its refusal to plan before a motion database is built (`unavailable`,
//! naming the motion database): a reply the planner sent, told from the client's own `unavailable` for no
//! reply by its variant (`QueryError::Remote`).
//!
//! Needs the stage binaries (`cargo build --release --bins`).

use std::time::{Duration, Instant};

use protocol::client::PlannerClient;
use protocol::msg::planner::{Endpoint, PlanRequest};
use protocol::query::QueryError;
use protocol::Keys;
use test_support::process::{ask_while_stopped, Process};

fn request() -> PlanRequest {
    PlanRequest {
        from: Endpoint::Start("reach-a".into()),
        to: Endpoint::Final("reach-b".into()),
        kappa: 1.0,
        level: Default::default(),
        all_kappas: false,
        name: None,
        store: false,
    }
}

/// The planner's own answer: a reply it sent (a remote error), not the client's account of a missing one.
fn answered(r: &Result<protocol::msg::planner::PlanReply, QueryError>) -> bool {
    matches!(r, Ok(_) | Err(QueryError::Remote { .. }))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stopped_planner_answers_timeout_in_time_and_answers_again_when_continued() {
    let data = tempfile::tempdir().unwrap();
    let dir = data.path().to_str().unwrap();
    let database = Process::start_listening("database", &["run", "--data-dir", dir], &[]);
    let planner = Process::start_listening("planner", &["run"], &[&database.endpoint()]);
    let session = test_support::session::connected_to(&[database.endpoint(), planner.endpoint()]).await;
    for who in ["database/**", "planner/**"] {
        protocol::session::wait_alive(&session, &format!("reach/alive/{who}"), Duration::from_secs(60))
            .await
            .unwrap();
    }
    let mut client = PlannerClient::new(&session, &Keys::default());
    client.timeout = Duration::from_secs(5);
    let first = client.plan(&request()).await;
    assert!(answered(&first), "the running planner did not answer: {first:?}");
    let first = first.expect_err("a plan on an empty database");

    // 2 s within zenoh's lease; 12 s beyond it (the links close, the liveliness token goes).
    for stop in [Duration::from_secs(2), Duration::from_secs(12)] {
        client.timeout = Duration::from_secs(1);
        let req = request();
        let asked = ask_while_stopped(&planner, stop, client.timeout, || client.plan(&req)).await;
        let resumed = Instant::now();
        client.timeout = Duration::from_secs(2);
        let back = loop {
            let r = client.plan(&request()).await;
            if answered(&r) {
                break r.expect_err("a plan on an empty database");
            }
            assert!(resumed.elapsed() < Duration::from_secs(30), "no answer 30 s after SIGCONT: {r:?}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        assert_eq!(back.error_reply(), first.error_reply(), "{back}");
        eprintln!(
            "planner stopped {stop:?}: {asked} plans refused with timeout/unavailable in time; answering again \
             {:?} after SIGCONT",
            resumed.elapsed()
        );
    }
}
