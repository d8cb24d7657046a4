use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mixes a list of numbers into one well-spread 64-bit seed (SplitMix64 finaliser over a
/// running hash), so that neighbouring users and indices get unrelated random streams.
pub(crate) fn derive_seed(parts: &[u64]) -> u64 {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for &part in parts {
        state ^= part.wrapping_add(0x9E37_79B9_7F4A_7C15);
        state = state.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        state ^= state >> 31;
        state = state.wrapping_mul(0x94D0_49BB_1331_11EB);
        state ^= state >> 29;
    }
    state
}

/// The persistent teaching style of one simulated user, identical across all recordings of
/// that user for a given master seed.
#[derive(Clone, Debug, PartialEq)]
pub struct UserStyle {
    /// Typical peak speed of free motions, m/s (0.1-0.3; single moves vary around it).
    pub speed: f64,
    /// Scale of applied contact forces (0.6-1.4 around nominal skill forces).
    pub force: f64,
    /// 0 (jerky, irregular via points, hesitant wobble) to 1 (smooth, regular).
    pub smoothness: f64,
    /// Mean pause between actions, s (0.2-1.5).
    pub pause: f64,
    /// Physiological tremor amplitude of the hand, m (1e-4 to 4e-4).
    pub tremor_amplitude: f64,
    /// Tremor centre frequency, Hz (8-12).
    pub tremor_frequency: f64,
    /// Stiffness with which the hand holds the robot, N/m (600-1500).
    pub hand_stiffness: f64,
    /// Damping ratio of the hand-robot coupling (0.6-1.1).
    pub hand_damping_ratio: f64,
    /// Factor on force rise and fall times: above 1 is careful and slow (0.5-2).
    pub care: f64,
    /// How much the user turns the wrist during moves, rad (0.05-0.8).
    pub wrist_turn: f64,
}

impl UserStyle {
    /// Draws the style of `user` from the master seed.
    pub fn draw(seed: u64, user: u32) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(&[seed, 0x0057_171E, u64::from(user)]));
        UserStyle {
            speed: rng.random_range(0.1..0.3),
            force: rng.random_range(0.6..1.4),
            smoothness: rng.random_range(0.0..1.0),
            pause: rng.random_range(0.2..1.5),
            tremor_amplitude: rng.random_range(1e-4..4e-4),
            tremor_frequency: rng.random_range(8.0..12.0),
            hand_stiffness: rng.random_range(600.0..1500.0),
            hand_damping_ratio: rng.random_range(0.6..1.1),
            care: rng.random_range(0.5..2.0),
            wrist_turn: rng.random_range(0.05..0.8),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn styles_are_persistent_and_differ_between_users() {
        assert_eq!(UserStyle::draw(7, 3), UserStyle::draw(7, 3));
        assert_ne!(UserStyle::draw(7, 3), UserStyle::draw(7, 4));
        assert_ne!(UserStyle::draw(7, 3), UserStyle::draw(8, 3));
        assert_ne!(derive_seed(&[1, 2]), derive_seed(&[2, 1]));
    }
}
