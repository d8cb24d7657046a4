//! Helpers shared by the integration tests.

#![allow(dead_code)] // each test binary uses its own subset

use skillseg_core::nalgebra::Vector3;
use skillseg_features::DerivedSample;

/// A small deterministic generator (splitmix64), so the tests need no `rand`.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A derived sample with the given magnitudes and powers (vectors consistent where cheap).
pub fn derived(
    time: f64,
    position: Vector3<f64>,
    magnitudes: [f64; 4],
    powers: [f64; 2],
) -> DerivedSample {
    DerivedSample {
        time,
        position,
        velocity: Vector3::new(magnitudes[0], 0.0, 0.0),
        angular_velocity: Vector3::new(0.0, magnitudes[1], 0.0),
        force_base: Vector3::new(0.0, 0.0, magnitudes[2]),
        torque_base: Vector3::new(magnitudes[3], 0.0, 0.0),
        speed: magnitudes[0],
        angular_speed: magnitudes[1],
        force_norm: magnitudes[2],
        torque_norm: magnitudes[3],
        translation_power: powers[0],
        rotation_power: powers[1],
        on_grid: true,
    }
}

/// Whether `a` and `b` agree to `relative`, or differ by at most `absolute` (for values that
/// cancel to near zero, where relative error is meaningless).
pub fn close(a: f64, b: f64, relative: f64, absolute: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs()) || (a - b).abs() <= absolute
}
