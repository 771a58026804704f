//! What a 1 kHz loop does with every sample it sends or receives allocates nothing once warm: checking a
//! CDR sample's encoding, decoding it into a sized message, encoding one into a reused writer. A counting
//! global allocator (this test binary only) counts the allocations of the test's own thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use protocol::codec::{cdr_encoding, check_cdr_encoding, decode_cdr_into, encode_cdr, CdrWriter};
use protocol::msg::robot::{RobotCommand, RobotState};
use protocol::zenoh::bytes::Encoding;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

#[test]
fn a_period_of_codec_work_allocates_nothing_once_warm() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1, "the counter counts");

    let mut state = RobotState::zeroed(7);
    state.seq = 41;
    let command = RobotCommand::impedance(41, &[0.1; 7], &[1000.0; 7], &[0.7; 7], &[0.5; 7]);
    let mut writer = CdrWriter::new();
    let state_bytes = encode_cdr(&state, &mut writer).to_vec();
    // As zenoh delivers them: the encoding the sender declared, rebuilt from its id and schema.
    let state_enc = cdr_encoding::<RobotState>();
    let command_enc = cdr_encoding::<RobotCommand>();
    let mut decoded_state = RobotState::zeroed(7);
    let mut decoded_command = RobotCommand::default();
    let mut period = || {
        check_cdr_encoding::<RobotState>(&state_enc).unwrap();
        decode_cdr_into(&state_bytes, &mut decoded_state).unwrap();
        let bytes = encode_cdr(&command, &mut writer);
        check_cdr_encoding::<RobotCommand>(&command_enc).unwrap();
        decode_cdr_into(bytes, &mut decoded_command).unwrap();
        check_cdr_encoding::<RobotCommand>(&Encoding::APPLICATION_CDR).unwrap();
    };
    period(); // warm: buffers sized, each type's encoding built once on this thread
    assert_eq!(allocations(|| (0..1000).for_each(|_| period())), 0);
    assert_eq!(decoded_state.seq, 41);
    assert_eq!(decoded_command.seq, 41);

    // Anything else is still refused, naming what was expected.
    let err = check_cdr_encoding::<RobotState>(&command_enc).unwrap_err().to_string();
    assert!(err.contains("reach_msgs/msg/RobotState"), "{err}");
    assert!(check_cdr_encoding::<RobotState>(&Encoding::APPLICATION_JSON).is_err());
}
