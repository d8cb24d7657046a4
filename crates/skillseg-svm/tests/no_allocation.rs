//! The online path must not allocate: a counting allocator checks the `*_with` methods.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use skillseg_svm::{Features, SvmParams};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Counts allocations of the current thread, so other test-harness threads do not interfere.
struct Counting;

// SAFETY: forwards to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn prediction_with_a_workspace_does_not_allocate() {
    let rows: Vec<[f64; 3]> = (0..120)
        .map(|i| {
            [
                (i % 4) as f64 + (i % 7) as f64 * 0.3,
                (i % 5) as f64,
                (i / 40) as f64,
            ]
        })
        .collect();
    let y: Vec<usize> = (0..120).map(|i| i / 40).collect();
    let params = SvmParams {
        probability: true,
        ..SvmParams::new(10.0, 0.5)
    };
    let model = params
        .fit(&Features::from_rows(&rows).unwrap(), &y)
        .unwrap();
    let mut ws = model.workspace();
    let mut ovo = vec![0.0; model.n_pairs()];
    let mut per_class = vec![0.0; model.n_classes()];

    let before = ALLOCATIONS.with(Cell::get);
    for row in &rows {
        model.predict_with(&mut ws, row).unwrap();
        model
            .decision_function_ovo_with(&mut ws, row, &mut ovo)
            .unwrap();
        model
            .decision_function_ovr_with(&mut ws, row, &mut per_class)
            .unwrap();
        model
            .predict_proba_with(&mut ws, row, &mut per_class)
            .unwrap();
    }
    assert_eq!(ALLOCATIONS.with(Cell::get), before);

    // The counter is live: the convenience method allocates its workspace.
    model.predict(&rows[0]).unwrap();
    assert!(ALLOCATIONS.with(Cell::get) > before);
}
