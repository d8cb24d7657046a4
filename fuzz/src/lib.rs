//! Helpers shared by the fuzz targets: a small trained model, and samples decoded from fuzzer
//! bytes.

use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{GripperState, Sample};
use skillseg_recognize::{ModelFile, OnlineRecognizer, RecognizerModel};
use std::f64::consts::FRAC_1_SQRT_2;
use std::sync::{Arc, OnceLock};

/// The small model of the model loader's seed corpus (one support vector per class, trained
/// on simulated batches), parsed once per fuzzing process: training one under the sanitizer
/// would take most of a bounded run.
pub fn model() -> Arc<RecognizerModel> {
    static MODEL: OnceLock<Arc<RecognizerModel>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            let file: ModelFile =
                serde_json::from_str(include_str!("../seeds/model_loader/small_model.json"))
                    .expect("the seed model parses");
            file.check().expect("the seed model is valid");
            Arc::new(file.model)
        })
        .clone()
}

/// Bytes per decoded sample.
pub const SAMPLE_BYTES: usize = 12;

/// Decodes samples from fuzzer bytes, `SAMPLE_BYTES` each: a time step (including zero,
/// negative, huge and non-finite ones), a position step, force and torque levels up to contact
/// size, an orientation (sometimes flipped, zero or not unit), and the gripper. Small deltas
/// let the fuzzer walk the recogniser through contacts and gripper skills; the special codes
/// reach every rejection.
pub fn decode_samples(data: &[u8]) -> Vec<Sample> {
    let mut time = 0.0;
    let mut position = Vector3::new(0.4, 0.1, 0.3);
    data.chunks_exact(SAMPLE_BYTES)
        .map(|b| {
            time += match b[0] {
                0 => 0.0,
                1 => -0.5,
                2 => 30.0,
                3 => f64::NAN,
                4 => f64::INFINITY,
                code => f64::from(code) * 1e-4,
            };
            let step = |byte: u8| f64::from(byte as i8) * 1e-4;
            position += Vector3::new(step(b[1]), step(b[2]), step(b[3]));
            let level = |byte: u8| f64::from(byte as i8) * 0.25;
            let orientation = match b[10] % 8 {
                0 => -Quaternion::identity(),
                1 => Quaternion::new(0.0, 0.0, 0.0, 0.0),
                2 => Quaternion::new(0.9, 0.0, 0.0, 0.0),
                3 => Quaternion::new(FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2, 0.0),
                _ => Quaternion::identity(),
            };
            Sample {
                time,
                position,
                orientation,
                force: Vector3::new(level(b[4]), level(b[5]), level(b[6])),
                torque: Vector3::new(level(b[7]) * 0.1, level(b[8]) * 0.1, level(b[9]) * 0.1),
                gripper_width: f64::from(b[11] & 0x7f) / 127.0 * 0.085,
                gripper_state: match b[11] >> 6 {
                    0 => GripperState::NoObject,
                    1 => GripperState::Moving,
                    _ => GripperState::Holding,
                },
            }
        })
        .collect()
}

/// Bytes of a fixed 50 Hz recording: free motion, a press, a pick, then holding.
pub fn script() -> Vec<u8> {
    (0..60u8)
        .flat_map(|i| {
            let force_z = if (15..25).contains(&i) { 0xc0 } else { 0 }; // -16 N: a press
            let gripper = match i {
                0..35 => 0x7f,                           // open, no object
                35..40 => 0x40 | (0x7f - 20 * (i - 35)), // closing
                _ => 0x80 | 0x20,                        // holding
            };
            [200, 3, 0, 0, 0, 0, force_z, 0, 0, 0, 4, gripper]
        })
        .collect()
}

/// Pushes every sample through a new online recogniser, then finishes it, and checks that
/// the final segments tile the accepted samples.
pub fn recognise_online(model: Arc<RecognizerModel>, samples: &[Sample]) {
    let mut online = OnlineRecognizer::new(model);
    for sample in samples {
        online.push(sample);
        let _ = online.task();
    }
    online.finish();
    let accepted = online.accepted();
    let segments = online.finalized();
    if accepted == 0 {
        assert!(segments.is_empty());
        return;
    }
    assert_eq!(segments.first().map(|s| s.start_index), Some(0));
    assert_eq!(segments.last().map(|s| s.end_index), Some(accepted));
    for pair in segments.windows(2) {
        assert_eq!(pair[0].end_index, pair[1].start_index);
    }
}
