//! The control loop's side of a run's stream to the database allocates nothing and never waits: rows
//! handed over a chunk at a time in preallocated buffers, also when the writer falls behind (rows are
//! held back, none lost) and when it is gone. A counting global allocator (this test binary only) counts
//! allocations on the loop's thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

use executor::recording::{stream_channel, STREAM_BUFFERS};
use protocol::msg::executor::RunSamples;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

const DOF: usize = 7;

/// One period of the loop: the row it records (into buffers reserved for the whole run), then the offer.
fn push_row(s: &mut RunSamples, k: usize) {
    let x = k as f64;
    s.seq.push(k as u64);
    s.time.push(x * 1e-3);
    for j in 0..DOF {
        s.q_desired.push(x + j as f64);
        s.q.push(x);
        s.tau_commanded.push(-x);
        s.tau_ff.push(0.5 * x);
    }
    s.tracking_error.push(x * 1e-9);
}

#[test]
fn handing_rows_to_the_writer_allocates_nothing_and_loses_no_row() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
    let rows = 5_000;
    let chunk = 100;
    let (mut feed, buffers) = stream_channel(DOF, chunk);
    let mut samples = RunSamples::with_capacity(DOF, rows);
    // The writer: drains slowly at first (falling STREAM_BUFFERS chunks behind), then keeps up.
    let writer = std::thread::spawn(move || {
        let mut got = RunSamples::with_capacity(DOF, 0);
        std::thread::sleep(Duration::from_millis(300));
        let deadline = Instant::now() + Duration::from_secs(30);
        while got.len() < rows - rows % chunk && Instant::now() < deadline {
            buffers.drain_into(&mut got, Duration::from_millis(5));
        }
        got
    });
    let mut worst = Duration::ZERO;
    let n = allocations(|| {
        for k in 0..rows {
            push_row(&mut samples, k);
            let t = Instant::now();
            feed.offer(&samples);
            worst = worst.max(t.elapsed());
            if k % 50 == 0 {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    });
    assert_eq!(n, 0, "the loop's side allocated {n} times over {rows} periods");
    // The writer catches up once it drains: the loop hands the held rows over at its next offers.
    let deadline = Instant::now() + Duration::from_secs(10);
    while feed.streamed() < rows && Instant::now() < deadline {
        feed.offer(&samples);
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(feed.streamed(), rows, "every whole chunk handed over");
    let got = writer.join().unwrap();
    assert_eq!(got, samples, "the writer got every row once, in order");
    eprintln!("{rows} periods, chunks of {chunk} rows, {STREAM_BUFFERS} buffers: 0 allocations, slowest offer {worst:?}");

    // The writer gone: offers still allocate nothing and return at once.
    let (mut feed, buffers) = stream_channel(DOF, chunk);
    drop(buffers);
    let mut samples = RunSamples::with_capacity(DOF, 1_000);
    let n = allocations(|| {
        for k in 0..1_000 {
            push_row(&mut samples, k);
            feed.offer(&samples);
        }
    });
    assert_eq!(n, 0);
}
