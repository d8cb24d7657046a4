//! The online path allocates nothing once constructed: kinematics, window push, window-sized
//! batch features and scaling.

use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Sample};
use skillseg_features::{
    FEATURE_COUNT, KinematicsTracker, SlidingWindow, StandardScaler, WindowConfig, segment_features,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations made by the current thread (other test-harness threads do not count).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn online_path_does_not_allocate() {
    let rate = 1000.0;
    let samples: Vec<Sample> = (0..20_000)
        .map(|k| {
            let t = k as f64 / rate;
            Sample {
                time: t,
                position: Vector3::new(t.sin(), (2.0 * t).cos(), 0.1 * t),
                orientation: UnitQuaternion::from_euler_angles(t, 0.5 * t, -t).into_inner(),
                force: Vector3::new((7.0 * t).sin() * 10.0, 1.0, (3.0 * t).cos()),
                torque: Vector3::new(0.1, (5.0 * t).sin(), 0.2),
                gripper_width: 0.04,
                gripper_state: GripperState::Holding,
            }
        })
        .collect();
    let scaler = StandardScaler
        .fit(&[[0.0; FEATURE_COUNT], [1.0; FEATURE_COUNT]])
        .unwrap();
    let mut tracker = KinematicsTracker::new();
    let construction = allocations();
    let mut window = SlidingWindow::new(&WindowConfig::new(0.4, rate).unwrap());
    assert!(
        allocations() > construction,
        "the counter sees the window's buffers"
    );
    let mut recent = Vec::with_capacity(64);
    let mut batch = [0.0; FEATURE_COUNT];

    let before = allocations();
    for sample in &samples {
        let derived = tracker.push(sample);
        let mut features = *window.push(derived);
        scaler.transform(&mut features).unwrap();
        if recent.len() == 64 {
            recent.remove(0);
        }
        recent.push(derived);
        segment_features(&recent, &mut batch);
    }
    assert_eq!(allocations() - before, 0);
    assert_eq!(window.len(), 400);
}
