//! The incremental sliding window against the batch computation on the same samples.

mod common;

use common::{Rng, close};
use skillseg_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Sample};
use skillseg_features::{
    FEATURE_COUNT, FEATURE_NAMES, KinematicsTracker, SlidingWindow, WindowConfig, segment_features,
};

/// A long recording at about `rate_hz` that exercises the numerics: loud motion and contact,
/// stretches held exactly still (zero speed, constant wrench), a heavy constant offset with tiny
/// noise, timestamp jitter, repeated timestamps, a dropped-sample gap shorter than the window and
/// one longer than it, and quaternion sign flips.
fn recording(rate_hz: f64, seconds: f64, seed: u64) -> Vec<Sample> {
    let mut rng = Rng(seed);
    let step = 1.0 / rate_hz;
    let mut samples = Vec::new();
    let mut time = 0.0;
    let mut position = Vector3::new(0.5, 0.0, 0.3);
    let mut rotation = UnitQuaternion::identity();
    let mut force = Vector3::zeros();
    let mut torque = Vector3::zeros();
    while time < seconds {
        // Phases of 1.3 s: 0 loud, 1 still, 2 offset + tiny noise, 3 quiet noise.
        let phase = ((time / 1.3) as usize) % 4;
        match phase {
            0 => {
                position += Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.3 * step;
                let spin = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 2.0 * step;
                rotation = UnitQuaternion::from_scaled_axis(spin) * rotation;
                force = Vector3::new(
                    30.0 * rng.normal(),
                    10.0 * rng.uniform(),
                    50.0 * rng.uniform(),
                );
                torque = Vector3::new(rng.normal(), rng.normal(), 3.0 * rng.uniform());
            }
            1 => {}
            2 => {
                force = Vector3::new(0.0, 0.0, -200.0 + 1e-4 * rng.normal());
                torque = Vector3::new(4.0 + 1e-5 * rng.normal(), 0.0, 0.0);
                position += Vector3::new(1e-7 * rng.normal(), 0.0, 0.0);
            }
            _ => {
                force = Vector3::new(1e-3 * rng.normal(), 1e-3 * rng.normal(), 0.0);
                torque = Vector3::new(0.0, 1e-4 * rng.normal(), 0.0);
                position += Vector3::new(1e-6 * rng.normal(), 1e-6 * rng.normal(), 0.0);
            }
        }
        let sign = if rng.uniform() < 0.1 { -1.0 } else { 1.0 };
        samples.push(Sample {
            time,
            position,
            orientation: rotation.into_inner() * sign,
            force: rotation.inverse() * force,
            torque: rotation.inverse() * torque,
            gripper_width: 0.05,
            gripper_state: GripperState::NoObject,
        });
        // Jittered steps, an occasional repeated timestamp, and two gaps.
        let mut next = step * (0.5 + rng.uniform());
        if rng.uniform() < 0.01 {
            next = 0.0;
        }
        let before = time;
        time += next;
        if before < 2.0 && time >= 2.0 {
            time += 0.15;
        }
        if before < 4.5 && time >= 4.5 {
            time += 0.7;
        }
    }
    samples
}

/// Pushes a recording through the window and compares every window with the batch features of
/// the same samples, printing the largest relative error seen on values above 1e-9 of the
/// feature's scale.
fn compare(rate_hz: f64, seconds: f64, length_s: f64, seed: u64) {
    let derived = KinematicsTracker::new().derive(&recording(rate_hz, seconds, seed));
    let config = WindowConfig::new(length_s, rate_hz * 1.5).unwrap();
    let mut window = SlidingWindow::new(&config);
    let mut incremental = Vec::with_capacity(derived.len());
    let mut batch = Vec::with_capacity(derived.len());
    for (i, sample) in derived.iter().enumerate() {
        incremental.push(*window.push(*sample));
        // Membership by the documented rule: strictly less than W old (1 µs tolerance).
        let start = (0..=i)
            .find(|&j| sample.time - derived[j].time < length_s - 1e-6)
            .unwrap();
        assert_eq!(window.len(), i + 1 - start, "window length at sample {i}");
        let mut features = [0.0; FEATURE_COUNT];
        segment_features(&derived[start..=i], &mut features);
        batch.push(features);
    }

    // Absolute slack for values that cancel to ~0 (signed powers, R² of uncorrelated series):
    // 1e-12 of the largest magnitude the feature takes anywhere in the recording.
    let mut scale = [0.0f64; FEATURE_COUNT];
    for features in &batch {
        for (s, x) in scale.iter_mut().zip(features) {
            *s = s.max(x.abs());
        }
    }
    let mut worst: f64 = 0.0;
    for (i, (ours, theirs)) in incremental.iter().zip(&batch).enumerate() {
        for k in 0..FEATURE_COUNT {
            let (a, b) = (ours[k], theirs[k]);
            assert!(a.is_finite(), "{} is {a} at sample {i}", FEATURE_NAMES[k]);
            assert!(
                close(a, b, 1e-9, 1e-12 * scale[k]),
                "{} at sample {i} ({rate_hz} Hz): window {a}, batch {b}",
                FEATURE_NAMES[k]
            );
            if a.abs().max(b.abs()) > 1e-9 * scale[k] {
                worst = worst.max((a - b).abs() / a.abs().max(b.abs()));
            }
        }
    }
    // Re-syncs restore precision after loud stretches leave the window; they must stay rare
    // for the window to be incremental in practice.
    assert!(
        window.resync_count() * 20 < derived.len() as u64,
        "{} re-syncs over {} samples",
        window.resync_count(),
        derived.len()
    );
    println!(
        "{rate_hz} Hz, W = {length_s} s: {} samples, {} re-syncs, max relative error {worst:e}",
        derived.len(),
        window.resync_count()
    );
}

#[test]
fn window_equals_batch_at_50_hz() {
    compare(50.0, 60.0, 0.4, 1);
}

#[test]
fn window_equals_batch_at_500_hz() {
    compare(500.0, 12.0, 0.4, 2);
}

#[test]
fn window_equals_batch_at_2_khz_with_a_longer_window() {
    compare(2000.0, 6.0, 0.75, 3);
}

#[test]
fn window_grows_past_its_preallocation_and_stays_correct() {
    // Sized for 50 Hz but fed 400 Hz: the buffers grow instead of dropping samples.
    let derived = KinematicsTracker::new().derive(&recording(400.0, 3.0, 4));
    let mut window = SlidingWindow::new(&WindowConfig::new(0.4, 50.0).unwrap());
    for sample in &derived {
        window.push(*sample);
    }
    let mut batch = [0.0; FEATURE_COUNT];
    segment_features(&derived[derived.len() - window.len()..], &mut batch);
    assert!(window.len() > 100);
    for k in 0..FEATURE_COUNT {
        assert!(
            close(window.features()[k], batch[k], 1e-9, 1e-12),
            "{}",
            FEATURE_NAMES[k]
        );
    }
}

#[test]
fn single_sample_and_repeated_timestamps_give_finite_features() {
    let still = Sample {
        time: 3.0,
        position: Vector3::new(0.1, 0.2, 0.3),
        orientation: Quaternion::identity(),
        force: Vector3::new(0.0, 0.0, 4.0),
        torque: Vector3::zeros(),
        gripper_width: 0.0,
        gripper_state: GripperState::Holding,
    };
    let derived = KinematicsTracker::new().derive(&[still, still, still]);
    let mut window = SlidingWindow::new(&WindowConfig::default());
    let first = *window.push(derived[0]);
    assert!(first.iter().all(|x| x.is_finite()));
    assert_eq!(first[32], 0.02, "one sample lasts one design period");
    assert_eq!(
        first[15], 4.0,
        "sum of one value at the design rate is the value"
    );
    for sample in &derived[1..] {
        let features = window.push(*sample);
        assert!(features.iter().all(|x| x.is_finite()));
    }
    assert_eq!(window.len(), 3);
    let mut batch = [0.0; FEATURE_COUNT];
    segment_features(&derived, &mut batch);
    assert_eq!(&batch, window.features());
}

#[test]
fn a_non_finite_sample_stops_mattering_once_it_leaves_the_window() {
    let mut samples = recording(50.0, 3.0, 5);
    samples[40].force.x = f64::NAN;
    samples[41].position.y = f64::INFINITY;
    let derived = KinematicsTracker::new().derive(&samples);
    let mut window = SlidingWindow::new(&WindowConfig::default());
    for sample in &derived {
        window.push(*sample);
    }
    let mut batch = [0.0; FEATURE_COUNT];
    segment_features(&derived[derived.len() - window.len()..], &mut batch);
    for k in 0..FEATURE_COUNT {
        let a = window.features()[k];
        assert!(
            close(a, batch[k], 1e-9, 1e-12),
            "{}: {a} vs {}",
            FEATURE_NAMES[k],
            batch[k]
        );
    }
}
