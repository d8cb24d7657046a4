//! The Table 1 features and the rate-invariant definitions on signals with known answers.

mod common;

use common::derived;
use skillseg_core::nalgebra::Vector3;
use skillseg_features::{DerivedSample, FEATURE_COUNT, FEATURE_NAMES, segment_features};

fn index(name: &str) -> usize {
    FEATURE_NAMES.iter().position(|n| *n == name).unwrap()
}

fn features(samples: &[DerivedSample]) -> [f64; FEATURE_COUNT] {
    let mut out = [0.0; FEATURE_COUNT];
    segment_features(samples, &mut out);
    out
}

/// `count` samples at `rate_hz` from t = 1 s, with magnitudes and powers given as functions of
/// the time since the start.
fn sampled(
    rate_hz: f64,
    count: usize,
    signal: impl Fn(f64) -> ([f64; 4], [f64; 2], Vector3<f64>),
) -> Vec<DerivedSample> {
    (0..count)
        .map(|k| {
            let t = k as f64 / rate_hz;
            let (magnitudes, powers, position) = signal(t);
            derived(1.0 + t, position, magnitudes, powers)
        })
        .collect()
}

fn assert_close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{what}: {a} != {b}"
    );
}

#[test]
fn names_are_unique_and_in_documented_order() {
    let mut names = FEATURE_NAMES.to_vec();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), FEATURE_COUNT);
    assert_eq!(index("force__mean"), 20);
    assert_eq!(index("mean_translation_power"), 28);
    assert_eq!(index("force_torque_r2"), 34);
}

#[test]
fn slopes_to_and_from_max_force_are_in_newtons_per_second() {
    // |f| rises 0 → 10 N over 0.2 s, then falls to 4 N over the next 0.3 s.
    let force = |t: f64| {
        if t <= 0.2 {
            50.0 * t
        } else {
            10.0 - 20.0 * (t - 0.2)
        }
    };
    let samples = sampled(50.0, 26, |t| {
        ([0.0, 0.0, force(t), 1.0], [0.0; 2], Vector3::zeros())
    });
    let f = features(&samples);
    assert_close(f[index("slope_to_max_force")], 50.0, "slope to max");
    assert_close(f[index("slope_from_max_force")], -20.0, "slope from max");
    assert_close(f[index("force__maximum")], 10.0, "max");
}

#[test]
fn slopes_are_zero_when_the_maximum_is_at_an_end() {
    let rising = sampled(50.0, 10, |t| {
        ([0.0, 0.0, t, 0.0], [0.0; 2], Vector3::zeros())
    });
    let f = features(&rising);
    assert_close(f[index("slope_to_max_force")], 1.0, "rising slope");
    assert_eq!(f[index("slope_from_max_force")], 0.0);
    let falling = sampled(50.0, 10, |t| {
        ([0.0, 0.0, 5.0 - t, 0.0], [0.0; 2], Vector3::zeros())
    });
    let f = features(&falling);
    assert_eq!(f[index("slope_to_max_force")], 0.0);
    assert_close(f[index("slope_from_max_force")], -1.0, "falling slope");
}

#[test]
fn r2_of_force_on_torque() {
    let torque = |t: f64| 1.0 + (7.0 * t).sin();
    let linear = sampled(50.0, 40, |t| {
        (
            [0.0, 0.0, 3.0 * torque(t) + 2.0, torque(t)],
            [0.0; 2],
            Vector3::zeros(),
        )
    });
    assert_close(features(&linear)[34], 1.0, "exact linear relation");

    let constant_torque = sampled(50.0, 40, |t| {
        ([0.0, 0.0, t, 2.0], [0.0; 2], Vector3::zeros())
    });
    assert_eq!(features(&constant_torque)[34], 0.0);
    let constant_force = sampled(50.0, 40, |t| {
        ([0.0, 0.0, 2.0, t], [0.0; 2], Vector3::zeros())
    });
    assert_eq!(features(&constant_force)[34], 0.0);

    // |f| = τ² on a symmetric grid around 0 is uncorrelated with τ: R² = 0 up to rounding.
    let symmetric = sampled(50.0, 41, |t| {
        let tau = t - 0.4;
        ([0.0, 0.0, tau * tau, tau], [0.0; 2], Vector3::zeros())
    });
    assert!(features(&symmetric)[34] < 1e-20);
}

#[test]
fn distance_duration_and_mean_powers() {
    let samples = sampled(50.0, 11, |t| {
        (
            [0.0; 4],
            [2.0 * t, -1.0],
            Vector3::new(3.0 * t, 4.0 * t, 0.0),
        )
    });
    let f = features(&samples);
    assert_close(f[index("distance")], 1.0, "distance over 0.2 s at 5 m/s");
    assert_close(f[index("duration")], 0.22, "11 samples at 50 Hz");
    assert_close(
        f[index("mean_translation_power")],
        0.2,
        "mean of 2t over 0..0.2",
    );
    assert_close(
        f[index("mean_rotation_power")],
        -1.0,
        "constant rotation power",
    );
}

#[test]
fn a_window_of_the_same_signal_gives_the_same_features_at_50_and_500_hz() {
    // Linear |v|, constant |ω|, a force peak in the middle, a linear |τ|: 0.4 s of it.
    let signal = |t: f64| {
        let force = 8.0 - 40.0 * (t - 0.2).abs();
        (
            [0.1 + t, 0.5, force, 2.0 + 3.0 * t],
            [force * 0.1, 0.25],
            Vector3::new(t, 0.0, 0.0),
        )
    };
    let slow = features(&sampled(50.0, 20, signal));
    let fast = features(&sampled(500.0, 200, signal));
    for name in [
        "angular_speed__sum_values",
        "angular_speed__mean",
        "duration",
        "slope_to_max_force",
        "slope_from_max_force",
        "force__maximum",
        "mean_rotation_power",
    ] {
        assert_close(fast[index(name)], slow[index(name)], name);
    }
    assert_close(slow[index("duration")], 0.4, "duration");
    assert_close(
        slow[index("angular_speed__sum_values")],
        10.0,
        "20 samples of 0.5",
    );
    // Sums and means of a ramp differ by where the samples fall: 50 Hz sees t ≤ 0.38 s, 500 Hz
    // t ≤ 0.398 s, which moves the mean of 0.1 + t by 3%; nothing scales with the rate.
    for name in [
        "speed__sum_values",
        "torque__sum_values",
        "speed__mean",
        "distance",
    ] {
        let (a, b) = (fast[index(name)], slow[index(name)]);
        assert!((a - b).abs() < 0.05 * b.abs(), "{name}: {a} vs {b}");
    }
}

#[test]
fn one_sample_and_empty_segments_are_finite() {
    let one = sampled(50.0, 1, |_| {
        ([0.3, 0.2, 5.0, 1.0], [1.5, 0.2], Vector3::zeros())
    });
    let f = features(&one);
    assert!(f.iter().all(|x| x.is_finite()));
    assert_eq!(f[index("force__sum_values")], 5.0);
    assert_eq!(f[index("force__standard_deviation")], 0.0);
    assert_eq!(f[index("slope_to_max_force")], 0.0);
    assert_eq!(f[index("force_torque_r2")], 0.0);
    assert_eq!(f[index("duration")], 0.02);
    assert_eq!(f[index("mean_translation_power")], 1.5);
    assert_eq!(features(&[]), [0.0; FEATURE_COUNT]);
}

/// A sample moving with velocity `v` under force `f` (base frame) at `position`.
fn moving(time: f64, position: Vector3<f64>, v: Vector3<f64>, f: Vector3<f64>) -> DerivedSample {
    DerivedSample {
        velocity: v,
        force_base: f,
        speed: v.norm(),
        force_norm: f.norm(),
        translation_power: f.dot(&v),
        ..derived(time, position, [0.0; 4], [0.0; 2])
    }
}

/// 2 s at 50 Hz of a motion given as velocity and force over time; positions integrate the
/// velocity.
fn motion(signal: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>)) -> Vec<DerivedSample> {
    let mut position = Vector3::zeros();
    (0..100)
        .map(|k| {
            let t = k as f64 / 50.0;
            let (v, f) = signal(t);
            position += v / 50.0;
            moving(t, position, v, f)
        })
        .collect()
}

#[test]
fn a_press_moves_along_the_force_and_a_slide_across_it() {
    let down = Vector3::new(0.0, 0.0, -0.01);
    let press = features(&motion(|t| (down, Vector3::new(0.0, 0.0, 5.0 + 10.0 * t))));
    let slide = features(&motion(|_| {
        (Vector3::new(0.05, 0.0, 0.0), Vector3::new(-1.5, 0.0, 10.0))
    }));
    let alignment = index("force_motion_alignment");
    assert_close(press[alignment], 1.0, "press alignment");
    // |v·f| / |v||f| = 1.5 / √(1.5² + 10²): the friction share of the wrench.
    assert_close(
        slide[alignment],
        1.5 / (1.5f64.powi(2) + 100.0).sqrt(),
        "slide",
    );
    // The press travels 19.8 mm along the force; the slide's 99 mm project onto the force
    // only through the friction share.
    let depth = index("log_depth_along_force");
    assert_close(press[depth], 20.8f64.ln(), "press depth");
    let friction_share = 1.5 / (1.5f64.powi(2) + 100.0).sqrt();
    assert_close(
        slide[depth],
        (1.0 + 99.0 * friction_share).ln(),
        "slide depth",
    );
    // Both hold the force direction and go straight.
    for (name, row) in [("press", &press), ("slide", &slide)] {
        assert!(row[index("force_direction_spread")] < 1e-9, "{name} spread");
        assert_close(row[index("path_straightness")], 1.0, name);
    }
}

#[test]
fn a_slide_moves_across_the_surface_normal_whatever_its_friction_and_an_insertion_along_it() {
    let share = index("normal_motion_share");
    // Friction leans the force against the travel; without its share along the motion the
    // force is the normal, and the slide runs wholly across it, at any friction.
    for friction in [0.0, 1.5, 8.0] {
        let slide = features(&motion(|_| {
            (
                Vector3::new(0.05, 0.0, 0.0),
                Vector3::new(-friction, 0.0, 10.0),
            )
        }));
        assert!(slide[share] < 1e-9, "friction {friction}: {}", slide[share]);
    }
    // An insertion: down along the force, a lateral search at 2 Hz.
    let insertion = features(&motion(|t| {
        let lateral = 0.01 * (std::f64::consts::TAU * 2.0 * t).cos();
        (
            Vector3::new(lateral, 0.0, -0.01),
            Vector3::new(0.0, 0.0, 20.0),
        )
    }));
    // Speed-weighted: Σ|v| cos²θ / Σ|v| with cos θ = v_z / |v|.
    let expected = {
        let (along, speed) = (0..100).fold((0.0, 0.0), |(along, speed), k| {
            let t = k as f64 / 50.0;
            let v = Vector3::new(0.01 * (std::f64::consts::TAU * 2.0 * t).cos(), 0.0, -0.01);
            (along + v.z * v.z / v.norm(), speed + v.norm())
        });
        (along / speed).sqrt()
    };
    assert_close(insertion[share], expected, "insertion");
    assert!(insertion[share] > 0.7);
    // A straight push along the force leaves no normal (all of it is along the motion), as
    // no motion or no force does: 0.
    let push = features(&motion(|_| {
        (Vector3::new(0.0, 0.0, -0.01), Vector3::new(0.0, 0.0, 5.0))
    }));
    assert_eq!(push[share], 0.0);
    let still = features(&motion(|_| (Vector3::zeros(), Vector3::new(0.0, 0.0, 5.0))));
    assert_eq!(still[share], 0.0);
    let free = features(&motion(|_| {
        (Vector3::new(0.05, 0.0, 0.0), Vector3::zeros())
    }));
    assert_eq!(free[share], 0.0);
}

#[test]
fn a_contour_turns_its_force_and_a_search_reverses_laterally() {
    // Around a cylinder: the normal force turns with the path, half a turn in 2 s.
    let contour = features(&motion(|t| {
        let angle = std::f64::consts::PI * t / 2.0;
        let normal = Vector3::new(angle.cos(), angle.sin(), 0.0);
        let tangent = Vector3::new(-angle.sin(), angle.cos(), 0.0);
        (tangent * 0.05, normal * 8.0)
    }));
    // Half a circle: resultant 2/π of the summed magnitudes.
    let spread = contour[index("force_direction_spread")];
    assert!(
        (spread - (1.0 - 2.0 / std::f64::consts::PI)).abs() < 0.02,
        "{spread}"
    );
    assert!(contour[index("path_straightness")] < 0.7);
    // A peg pushed down with a lateral wiggle back and forth at 2 Hz.
    let search = features(&motion(|t| {
        let lateral = 0.02 * (std::f64::consts::TAU * 2.0 * t).cos();
        (
            Vector3::new(lateral, 0.0, -0.002),
            Vector3::new(0.0, 0.0, 6.0),
        )
    }));
    assert!(search[index("lateral_reversal")] > 0.9);
    let steady = features(&motion(|_| {
        (Vector3::new(0.03, 0.0, 0.0), Vector3::new(0.0, 0.0, 6.0))
    }));
    assert!(steady[index("lateral_reversal")] < 1e-9);
}

#[test]
fn scale_features_are_logarithms_and_profiles_are_normalised_by_the_peak() {
    // |f| rises linearly 0 → 20 N over 2 s: mean/peak = ½, peak at the end.
    let ramp = features(&motion(|t| {
        (
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, 10.0 * t * 100.0 / 99.0),
        )
    }));
    let stronger = features(&motion(|t| {
        (
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, 40.0 * t * 100.0 / 99.0),
        )
    }));
    for row in [&ramp, &stronger] {
        assert_close(row[index("force_mean_over_peak")], 0.5, "mean over peak");
        assert_close(
            row[index("peak_force_time_fraction")],
            1.0,
            "peak at the end",
        );
    }
    // A robot with four times the force reads the same profile, and a shifted log.
    assert_close(ramp[index("log_peak_force")], 21.0f64.ln(), "log peak");
    assert_close(
        stronger[index("log_peak_force")],
        81.0f64.ln(),
        "log peak ×4",
    );
    assert_close(ramp[index("log_duration")], 3.0f64.ln(), "log of 2 s");
    assert_eq!(
        ramp[index("force_motion_alignment")],
        0.0,
        "no motion, no alignment"
    );
}
