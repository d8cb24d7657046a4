//! The task representation (paper §2.6): the recognised skills in order, with what a robot
//! program needs to replay each one. Serialised as the JSON documented in `TASK_FORMAT.md`.

use serde::{Deserialize, Serialize};
use skillseg_core::{LabelRun, Sample, Skill};
pub use skillseg_skills::SkillSpec;
use skillseg_skills::{reference_index, unloaded_reference};

/// Version of the task JSON; bumped on any incompatible change. Version 2 added the per-skill
/// parameters (`parameters.specific`); version-1 files read as programs without them.
pub const TASK_SCHEMA_VERSION: u32 = 2;

/// How far the online recognition of a segment has come (paper Fig. 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// A contact is open and the window classifier is still predicting it.
    Predicting,
    /// The part is finished; symbolic and window results are shown, not yet combined.
    Preliminary,
    /// The combined recognition has run on this part; it will not change.
    Final,
}

/// A label with the score the recogniser gave it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelScore {
    /// The skill.
    pub label: Skill,
    /// Its score (a probability or a decision value, depending on the model's scoring).
    pub score: f64,
}

/// Parameters of a skill that a robot program would need.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkillParameters {
    /// Length in seconds.
    pub duration: f64,
    /// Sensor position at the start, base frame, metres.
    pub start_position: [f64; 3],
    /// Sensor position at the end, base frame, metres.
    pub end_position: [f64; 3],
    /// Orientation at the start as a unit quaternion `[w, x, y, z]`.
    pub start_orientation: [f64; 4],
    /// Orientation at the end as a unit quaternion `[w, x, y, z]`.
    pub end_orientation: [f64; 4],
    /// Largest force magnitude, newtons.
    pub peak_force: f64,
    /// Mean force magnitude, newtons.
    pub mean_force: f64,
    /// Largest torque magnitude, newton-metres.
    pub peak_torque: f64,
    /// Length of the path travelled by the sensor, metres.
    pub path_length: f64,
    /// Gripper opening at the start, metres.
    pub start_gripper_width: f64,
    /// Gripper opening at the end, metres.
    pub end_gripper_width: f64,
    /// The parameters of the segment's skill type (schema version 2; see `TASK_FORMAT.md`):
    /// absent for `user`, `contact`, segments still `predicting` and version-1 files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specific: Option<SkillSpec>,
}

impl SkillParameters {
    /// These parameters with those of `label`'s skill type taken from the same samples;
    /// `reference` is the sample just before them, if any, from which contact forces are
    /// measured ([`skillseg_skills::contact_forces`]).
    pub fn with_specific(
        mut self,
        label: Skill,
        samples: &[Sample],
        reference: Option<&Sample>,
    ) -> Self {
        self.specific = skillseg_skills::extract(label, samples, reference);
        self
    }
}

/// One recognised skill of the task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskSegment {
    /// The skill.
    pub label: Skill,
    /// Start time, seconds (time of the first sample).
    pub start: f64,
    /// End time, seconds (time of the first sample after the segment).
    pub end: f64,
    /// Index of the first sample.
    pub start_index: usize,
    /// Index one past the last sample.
    pub end_index: usize,
    /// How final the recognition is.
    pub stage: Stage,
    /// The best few labels with their scores, best first (empty for gripper skills and
    /// symbolic-only results, which carry no score).
    pub scores: Vec<LabelScore>,
    /// How far the segment's features lie from the model's training data, as a multiple of
    /// the bound that held-out training recordings stay within (99 % of their segments);
    /// `None` for gripper skills, segments still being predicted, and models without the
    /// measure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub novelty: Option<f64>,
    /// The novelty is beyond the bound: the label is the model's best guess on data unlike
    /// its training, and the teacher should confirm it.
    #[serde(default)]
    pub uncertain: bool,
    /// Parameters for a robot program.
    pub parameters: SkillParameters,
}

/// The whole recognised task.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TaskProgram {
    /// [`TASK_SCHEMA_VERSION`] of the writer.
    pub schema_version: u32,
    /// The skills in time order, tiling the demonstration.
    pub segments: Vec<TaskSegment>,
}

impl TaskProgram {
    /// The recognised skill sequence.
    pub fn sequence(&self) -> Vec<Skill> {
        self.segments.iter().map(|s| s.label).collect()
    }
}

/// Computes a segment's parameters from its samples. `end_time` is the time just after the
/// last sample.
pub fn skill_parameters(samples: &[Sample], end_time: f64) -> SkillParameters {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return SkillParameters {
            duration: 0.0,
            start_position: [0.0; 3],
            end_position: [0.0; 3],
            start_orientation: [1.0, 0.0, 0.0, 0.0],
            end_orientation: [1.0, 0.0, 0.0, 0.0],
            peak_force: 0.0,
            mean_force: 0.0,
            peak_torque: 0.0,
            path_length: 0.0,
            start_gripper_width: 0.0,
            end_gripper_width: 0.0,
            specific: None,
        };
    };
    let quaternion = |sample: &Sample| {
        let q = sample.rotation();
        [q.w, q.i, q.j, q.k]
    };
    let forces = samples.iter().map(Sample::force_norm);
    SkillParameters {
        duration: end_time - first.time,
        start_position: first.position.into(),
        end_position: last.position.into(),
        start_orientation: quaternion(first),
        end_orientation: quaternion(last),
        peak_force: forces.clone().fold(0.0, f64::max),
        mean_force: forces.sum::<f64>() / samples.len() as f64,
        peak_torque: samples.iter().map(Sample::torque_norm).fold(0.0, f64::max),
        path_length: samples
            .windows(2)
            .map(|w| (w[1].position - w[0].position).norm())
            .sum(),
        start_gripper_width: first.gripper_width,
        end_gripper_width: last.gripper_width,
        specific: None,
    }
}

/// The label and start index of the runs before run `k`, for [`reference_index`].
pub(crate) fn preceding(
    runs: &[LabelRun],
    k: usize,
) -> impl DoubleEndedIterator<Item = (Skill, usize)> + '_ {
    runs[..k].iter().map(|run| (run.label, run.range.start))
}

/// Builds task segments for runs over `samples`; `end_time` closes the last run.
pub fn task_segments(
    runs: &[LabelRun],
    samples: &[Sample],
    end_time: f64,
    stage: Stage,
) -> Vec<TaskSegment> {
    runs.iter()
        .enumerate()
        .map(|(k, run)| {
            let end = samples
                .get(run.range.end)
                .map_or(end_time, |sample| sample.time);
            TaskSegment {
                label: run.label,
                start: samples[run.range.start].time,
                end,
                start_index: run.range.start,
                end_index: run.range.end,
                stage,
                scores: Vec::new(),
                novelty: None,
                uncertain: false,
                parameters: skill_parameters(&samples[run.range.clone()], end).with_specific(
                    run.label,
                    &samples[run.range.clone()],
                    reference_index(run.range.start, preceding(runs, k))
                        .map(|i| &samples[unloaded_reference(samples, i, run.range.clone())]),
                ),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::{Quaternion, Vector3};

    fn sample(time: f64, x: f64, force_z: f64) -> Sample {
        Sample {
            time,
            position: Vector3::new(x, 0.0, 0.2),
            orientation: Quaternion::new(-2.0, 0.0, 0.0, 0.0),
            force: Vector3::new(0.0, 0.0, force_z),
            torque: Vector3::zeros(),
            gripper_width: 0.085,
            gripper_state: GripperState::NoObject,
        }
    }

    #[test]
    fn parameters_summarise_the_samples_of_a_segment() {
        let samples = [
            sample(0.0, 0.0, 1.0),
            sample(0.5, 0.1, 20.0),
            sample(1.0, 0.3, 3.0),
        ];
        let p = skill_parameters(&samples, 1.5);
        assert_eq!(p.duration, 1.5);
        assert_eq!(p.peak_force, 20.0);
        assert!((p.mean_force - 8.0).abs() < 1e-12);
        assert!((p.path_length - 0.3).abs() < 1e-12);
        assert_eq!(p.end_position, [0.3, 0.0, 0.2]);
        // A non-unit, negative quaternion is reported as the unit rotation it denotes.
        assert!((p.start_orientation[0].abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn json_has_the_documented_shape() {
        let samples = [sample(0.0, 0.0, 1.0), sample(0.5, 0.1, 20.0)];
        let runs = [LabelRun {
            label: Skill::Press,
            range: 0..2,
        }];
        let program = TaskProgram {
            schema_version: TASK_SCHEMA_VERSION,
            segments: task_segments(&runs, &samples, 1.0, Stage::Final),
        };
        let json: serde_json::Value = serde_json::to_value(&program).unwrap();
        assert_eq!(json["segments"][0]["label"], "press");
        assert_eq!(json["segments"][0]["start"], 0.0);
        assert_eq!(json["segments"][0]["end"], 1.0);
        assert_eq!(json["segments"][0]["stage"], "final");
        assert_eq!(json["segments"][0]["parameters"]["peak_force"], 20.0);
        assert_eq!(
            json["segments"][0]["parameters"]["specific"]["type"],
            "press"
        );
    }

    #[test]
    fn version_1_files_still_read() {
        let v1 = r#"{"schema_version": 1, "segments": [{"label": "move", "start": 0.0,
            "end": 1.0, "start_index": 0, "end_index": 2, "stage": "final", "scores": [],
            "parameters": {"duration": 1.0, "start_position": [0, 0, 0],
            "end_position": [0, 0, 0], "start_orientation": [1, 0, 0, 0],
            "end_orientation": [1, 0, 0, 0], "peak_force": 0, "mean_force": 0,
            "peak_torque": 0, "path_length": 0, "start_gripper_width": 0.085,
            "end_gripper_width": 0.085}}]}"#;
        let program: TaskProgram = serde_json::from_str(v1).unwrap();
        assert_eq!(program.schema_version, 1);
        assert_eq!(program.segments[0].parameters.specific, None);
    }
}
