//! `push` allocates nothing: counted by a global allocator, on this thread only.

mod common;

use common::{Builder, bump};
use skillseg_core::GripperState;
use skillseg_symbolic::{SymbolicParams, SymbolicRecognizer};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above, which is the system allocator's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn push_and_finish_allocate_nothing() {
    let mut b = Builder::new(1000.0).noise(0.1);
    b.free(1.0);
    b.gripper(0.5, 0.04, GripperState::Holding);
    b.carry(0.2, 4.0);
    b.free(1.0);
    b.carry(0.2, 0.0);
    b.press(1.5, |t| 20.0 * bump(t, 0.4, 0.7));
    b.gripper(0.5, 0.085, GripperState::NoObject);
    b.free(1.0);
    let samples = b.build();
    let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default()).unwrap();
    let mut events = 0;
    COUNTING.with(|c| c.set(true));
    for sample in &samples {
        events += recognizer.push(sample).unwrap().len();
    }
    events += recognizer.finish().len();
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.with(Cell::get), 0);
    assert!(events >= 8, "{events} events");
}
