//! Real time between separate processes, briefly: a 3 s C_high run at 1 kHz with plant-sim on the wall
//! clock and the executor on zenoh's low-latency link, as `reach --realtime` starts them. It checks that
//! the loop runs (every period streamed, latency measured, the run completed) and that the client keeps
//! up at all; the figure that matters (≤ 0.1 % of the commands late in a minute, read against the host's
//! floor) is a benchmark: `cargo bench -p reach --bench realtime` (docs/BENCHMARKS.md).

mod support;

use std::time::Duration;

use protocol::client::ExecutorClient;
use protocol::msg::executor::{Controller, RunOptions};
use protocol::msg::robot::{schema, ModeRequest, ModeStatus};
use protocol::msg::JobStatus;
use protocol::query::get_json;
use reach::experiment::run;
use reach::world::World;

const SECONDS: f64 = 3.0;
/// A loop that answers is on time for far more than half its periods on any host this runs on (the worst
/// stolen minute measured on the 2-core VM missed 57.9 %); one that stops answering misses them all.
const STALE_BOUND: f64 = 0.8;

async fn status(world: &World) -> ModeStatus {
    let req = ModeRequest::default();
    get_json(&world.session, &world.keys.mode(), Some((schema::MODE_REQUEST, &req)), Duration::from_secs(5))
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_loop_runs_at_one_kilohertz_between_processes() {
    let (world, _data) = support::world_with(
        &["--clock", "realtime", "--watchdog-ms", "200", "--low-latency-link"],
        &["--low-latency-link"],
    )
    .await;
    let (a, b) = ([-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0], [-0.3, 0.5, 0.1, -1.3, 0.1, 0.7, 0.1]);
    support::store_minimum_jerk(&world, "brief", &a, &b, SECONDS, 300).await;
    let exec = ExecutorClient::new(&world.session, &world.keys);
    let before = status(&world).await;
    let job = run(&exec, "brief", 1.0, Controller::High, &RunOptions::default(), false).await.unwrap();
    let after = status(&world).await;
    assert_eq!(job.status, JobStatus::Completed, "{job:?}");
    let streamed = after.periods_streamed - before.periods_streamed;
    let stale = after.periods_stale - before.periods_stale;
    let latency = after.command_latency.expect("the robot measured the command latency");
    eprintln!(
        "{streamed} periods streamed, {stale} stale; latency p50 {} µs, p99 {} µs, max {} µs",
        latency.p50_us, latency.p99_us, latency.max_us
    );
    assert!(streamed as f64 >= SECONDS * 1000.0, "{streamed} periods streamed in a {SECONDS} s run");
    assert!(stale as f64 <= STALE_BOUND * streamed as f64, "{stale} of {streamed} periods stale");
    assert!(latency.count > 0 && latency.p50_us > 0.0 && latency.p50_us <= latency.max_us, "{latency:?}");
}
