//! The online recogniser's hot path does not allocate: once a recogniser has seen a
//! demonstration, pushing it again after `reset` allocates only on the pushes that report
//! events (preliminary and final segments carry their parameters and scores). A deferred
//! recogniser's pushes do not allocate either, its combinations run between them.

mod common;

use skillseg_core::Sample;
use skillseg_recognize::OnlineRecognizer;
use skillseg_sim::{SimParams, TaskKind};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAllocator;

thread_local! {
    /// Allocations made by this thread, so that tests running beside each other do not
    /// count each other's.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count_one() {
    ALLOCATIONS.with(|count| count.set(count.get() + 1));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// The samples of a simulated stamping demonstration at 50 Hz.
fn stamping() -> Vec<Sample> {
    let params = SimParams {
        users: 1,
        seed: 11,
        rate_hz: 50.0,
        kinds: vec![TaskKind::Stamping],
        ..SimParams::default()
    };
    let stamping = skillseg_sim::simulate_stamping(&params, 1, None).unwrap();
    stamping.demonstration.samples().to_vec()
}

/// Pushes `samples` twice (the second time after `reset`), running every combination the
/// recogniser hands out outside the push, and checks that the second time pushes without
/// events allocate nothing.
fn assert_quiet_pushes_do_not_allocate(mut recognizer: OnlineRecognizer, samples: &[Sample]) {
    let combine = |recognizer: &mut OnlineRecognizer| {
        while let Some(mut combination) = recognizer.take_combination() {
            combination.run();
            recognizer.complete(combination);
        }
    };
    for sample in samples {
        recognizer.push(sample);
        combine(&mut recognizer);
    }
    recognizer.finish();
    combine(&mut recognizer);
    recognizer.poll();
    recognizer.reset();

    let (mut quiet_pushes, mut quiet_allocations) = (0, 0);
    for sample in samples {
        let before = allocations();
        let reported = !recognizer.push(sample).is_empty();
        let allocated = allocations() - before;
        if !reported {
            quiet_pushes += 1;
            quiet_allocations += allocated;
        }
        combine(&mut recognizer);
    }
    assert!(
        quiet_pushes > samples.len() / 2,
        "{quiet_pushes} quiet pushes"
    );
    assert_eq!(
        quiet_allocations, 0,
        "allocations over {quiet_pushes} pushes without events"
    );
}

#[test]
fn pushes_without_events_do_not_allocate() {
    let recognizer = OnlineRecognizer::new(common::model());
    assert_quiet_pushes_do_not_allocate(recognizer, &stamping());
}

#[test]
fn deferred_pushes_without_events_do_not_allocate() {
    let recognizer = OnlineRecognizer::deferred(common::model());
    assert_quiet_pushes_do_not_allocate(recognizer, &stamping());
}
