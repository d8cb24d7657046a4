//! The online recogniser's hot path does not allocate: once a recogniser has seen a
//! demonstration, pushing it again after `reset` allocates only on the pushes that report
//! events (preliminary and final segments carry their parameters and scores).

mod common;

use skillseg_recognize::OnlineRecognizer;
use skillseg_sim::{SimParams, TaskKind};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn pushes_without_events_do_not_allocate() {
    let model = common::model();
    let params = SimParams {
        users: 1,
        seed: 11,
        rate_hz: 50.0,
        kinds: vec![TaskKind::Stamping],
        ..SimParams::default()
    };
    let stamping = skillseg_sim::simulate_stamping(&params, 1, None).unwrap();
    let samples = stamping.demonstration.samples();

    let mut recognizer = OnlineRecognizer::new(model);
    for sample in samples {
        recognizer.push(sample);
    }
    recognizer.finish();
    recognizer.reset();

    let (mut quiet_pushes, mut quiet_allocations) = (0, 0);
    for sample in samples {
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let reported = !recognizer.push(sample).is_empty();
        let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
        if !reported {
            quiet_pushes += 1;
            quiet_allocations += allocated;
        }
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
