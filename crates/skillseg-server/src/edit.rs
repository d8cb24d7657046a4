//! Corrections of the recognised task (paper §4.1 debug phase, §4.6): relabel, delete, merge,
//! split and replace, and changes of the program itself: a skill parameter set, a skill
//! exchanged for a compatible one. All are kept as one log so that they can be undone, redone
//! and replayed after a restart.
//!
//! An edit names segments by the recording they come from and their first sample, never by
//! their position in the list: the recogniser keeps appending final segments while the teacher
//! corrects earlier ones, and positions would shift under the log.

use crate::parameters;
use serde::{Deserialize, Serialize};
use skillseg_core::{LabelRun, Sample, Skill};
use skillseg_recognize::task::{TASK_SCHEMA_VERSION, task_segments};
use skillseg_recognize::{Stage, TaskProgram, TaskSegment};
use std::collections::BTreeMap;
use thiserror::Error;

/// A segment of the edited program: which recording (take) it is from, and its first sample
/// there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SegmentRef {
    /// Index of the take (0 is the main demonstration, later ones are replacements).
    pub take: usize,
    /// The segment's `start_index` in that take.
    pub start_index: usize,
}

/// One correction, as stored in the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Edit {
    /// Give a segment another skill label, or confirm an `uncertain` one with its own label;
    /// either way it is no longer uncertain. A new label is a correction of what the
    /// demonstration shows: its parameters are extracted again for the new skill.
    Relabel {
        /// The segment.
        segment: SegmentRef,
        /// Its new skill.
        label: Skill,
    },
    /// Drop a segment from the program.
    Delete {
        /// The segment.
        segment: SegmentRef,
    },
    /// Join a segment with the one after it; the result keeps the first one's label.
    Merge {
        /// The first segment.
        segment: SegmentRef,
        /// The one after it, of the same take.
        next: SegmentRef,
    },
    /// Cut a segment in two at the first sample at or after `time`; both keep the label.
    Split {
        /// The segment.
        segment: SegmentRef,
        /// Time on the take's clock, seconds.
        time: f64,
    },
    /// Put the final segments of another take in place of a segment.
    Replace {
        /// The segment.
        segment: SegmentRef,
        /// The take that replaces it.
        take: usize,
    },
    /// Set one editable number of a segment's skill parameters ([`parameters::EDITABLE`]).
    SetParameter {
        /// The segment.
        segment: SegmentRef,
        /// The parameter's field name, e.g. `target_force`.
        name: String,
        /// Its new value, in the units of `TASK_FORMAT.md` (N, s, m).
        value: f64,
    },
    /// Carry a segment out as another, compatible skill ([`parameters::EXCHANGEABLE`]): the
    /// program's skill changes and its parameters are extracted for it from the same samples;
    /// what the demonstration shows (and adapting learns) does not change.
    Exchange {
        /// The segment.
        segment: SegmentRef,
        /// The skill to carry it out as.
        skill: Skill,
    },
}

/// Why an edit cannot be applied.
#[derive(Debug, Error, PartialEq)]
pub enum EditError {
    /// The segment is not in the program (any more).
    #[error("no segment of take {} starting at sample {} in the program", .0.take, .0.start_index)]
    NoSuchSegment(SegmentRef),
    /// Merge of segments that are not direct neighbours in one recording.
    #[error("only neighbouring segments of the same recording can be merged")]
    NotNeighbours,
    /// Split outside the segment, or so that a part would be empty.
    #[error("split time {0} s is not inside the segment")]
    SplitOutside(f64),
    /// The replacing take does not exist or has no final segments.
    #[error("take {0} has no final segments to put in")]
    EmptyTake(usize),
    /// The skill has no such editable parameter.
    #[error("{name} is not an editable parameter of {}", .skill.name())]
    NotEditable {
        /// The segment's skill.
        skill: Skill,
        /// The parameter asked for.
        name: String,
    },
    /// A parameter value outside its range (in the page's unit).
    #[error("{name} {value} {unit} is outside {min}-{max} {unit}")]
    OutOfRange {
        /// The parameter.
        name: String,
        /// The value asked for.
        value: f64,
        /// Smallest value accepted.
        min: f64,
        /// Largest value accepted.
        max: f64,
        /// The unit of the three.
        unit: &'static str,
    },
    /// The segment's skill has no parameters (`user`), or they do not read as the schema's.
    #[error("{0}")]
    Parameters(String),
    /// The skills cannot stand in for each other.
    #[error("{} cannot be exchanged for {} (only the contact skills press, slide, contour and peg_in_hole stand in for each other)", .from.name(), .to.name())]
    NotExchangeable {
        /// The segment's skill.
        from: Skill,
        /// The skill asked for.
        to: Skill,
    },
}

/// A segment of the edited program with the take it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgramSegment {
    /// The take the segment's indices and times refer to.
    pub take: usize,
    /// The segment, on that take's clock; its label is the skill the program carries out.
    pub segment: TaskSegment,
    /// The skill the demonstration shows there: the label, unless the skill was exchanged.
    pub demonstrated: Skill,
    /// The values extracted from the demonstration of the parameters edits have set, by name.
    pub original: BTreeMap<String, f64>,
}

impl ProgramSegment {
    /// A segment as recognised (or re-derived), before any parameter edit.
    pub fn new(take: usize, segment: TaskSegment) -> ProgramSegment {
        ProgramSegment {
            take,
            demonstrated: segment.label,
            segment,
            original: BTreeMap::new(),
        }
    }

    /// How edits refer to this segment.
    pub fn reference(&self) -> SegmentRef {
        SegmentRef {
            take: self.take,
            start_index: self.segment.start_index,
        }
    }
}

/// What edits need to know about the recordings: the samples of each take and its final
/// segments.
pub trait Takes {
    /// The samples recorded in `take` (empty if there is no such take).
    fn samples(&self, take: usize) -> &[Sample];
    /// The final segments of `take`.
    fn final_segments(&self, take: usize) -> Vec<TaskSegment>;
}

fn find(program: &[ProgramSegment], segment: SegmentRef) -> Result<usize, EditError> {
    program
        .iter()
        .position(|s| s.reference() == segment)
        .ok_or(EditError::NoSuchSegment(segment))
}

/// Re-derives a final segment of `like` (its take, skill and demonstrated skill) over `range`
/// of the take's samples, so that its parameters (peak force, path, ...) describe what it now
/// covers; edited parameter values do not carry over. `end_time` closes the range if it
/// reaches the end of the take.
fn rebuild(
    takes: &dyn Takes,
    like: &ProgramSegment,
    range: std::ops::Range<usize>,
    end_time: f64,
) -> ProgramSegment {
    let samples = takes.samples(like.take);
    let run = LabelRun {
        label: like.segment.label,
        range,
    };
    let mut segments = task_segments(&[run], samples, end_time, Stage::Final);
    ProgramSegment {
        demonstrated: like.demonstrated,
        ..ProgramSegment::new(like.take, segments.remove(0))
    }
}

/// The samples a segment covers in its take.
fn samples_of<'a>(segment: &ProgramSegment, takes: &'a dyn Takes) -> &'a [Sample] {
    takes
        .samples(segment.take)
        .get(segment.segment.start_index..segment.segment.end_index)
        .unwrap_or_default()
}

/// The unloaded sample the segment at `position` measures its contact forces from
/// ([`skillseg_skills::reference_index`]): before it in its take, past the gripper skills of
/// that take that lead into it.
fn reference_of<'a>(
    program: &[ProgramSegment],
    position: usize,
    takes: &'a dyn Takes,
) -> Option<&'a Sample> {
    let target = &program[position];
    let start = target.segment.start_index;
    let preceding = program[..position]
        .iter()
        .filter(|other| other.take == target.take && other.segment.end_index <= start)
        .map(|other| (other.segment.label, other.segment.start_index));
    let index = skillseg_skills::reference_index(start, preceding)?;
    let samples = takes.samples(target.take);
    let index =
        skillseg_skills::unloaded_reference(samples, index, start..target.segment.end_index);
    samples.get(index)
}

/// The parameters of skill `label` for the segment at `position`, from its samples.
fn extract_at(
    program: &[ProgramSegment],
    position: usize,
    label: Skill,
    takes: &dyn Takes,
) -> Option<skillseg_skills::SkillSpec> {
    let samples = samples_of(&program[position], takes);
    skillseg_skills::extract(label, samples, reference_of(program, position, takes))
}

/// Gives the segment at `position` the skill `label` with parameters extracted for it from
/// its samples.
fn reparameterise(
    program: &mut [ProgramSegment],
    position: usize,
    label: Skill,
    takes: &dyn Takes,
) {
    let specific = extract_at(program, position, label, takes);
    let segment = &mut program[position];
    segment.segment.label = label;
    segment.segment.parameters.specific = specific;
    segment.original.clear();
}

/// Applies one edit to the program.
pub fn apply(
    program: &mut Vec<ProgramSegment>,
    edit: &Edit,
    takes: &dyn Takes,
) -> Result<(), EditError> {
    match *edit {
        Edit::Relabel { segment, label } => {
            let position = find(program, segment)?;
            if program[position].segment.label != label {
                reparameterise(program, position, label, takes);
            }
            let target = &mut program[position];
            target.demonstrated = label;
            // The teacher has decided: relabelling (to the same label, too) confirms it.
            target.segment.uncertain = false;
        }
        Edit::Delete { segment } => {
            let position = find(program, segment)?;
            program.remove(position);
        }
        Edit::Merge { segment, next } => {
            let position = find(program, segment)?;
            let (first, second) = match program.get(position..position + 2) {
                Some([first, second]) if second.reference() == next => (first, second),
                _ => return Err(EditError::NotNeighbours),
            };
            if first.take != second.take
                || first.segment.end_index != second.segment.start_index
                || second.segment.end_index > takes.samples(first.take).len()
            {
                return Err(EditError::NotNeighbours);
            }
            let merged = rebuild(
                takes,
                first,
                first.segment.start_index..second.segment.end_index,
                second.segment.end,
            );
            program.splice(position..position + 2, [merged]);
        }
        Edit::Split { segment, time } => {
            let position = find(program, segment)?;
            let original = &program[position];
            let samples = takes.samples(original.take);
            let range = original.segment.start_index..original.segment.end_index;
            let cut = samples
                .get(range.clone())
                .and_then(|inside| inside.iter().position(|s| s.time >= time))
                .map(|offset| range.start + offset)
                .filter(|&cut| cut > range.start && cut < range.end)
                .ok_or(EditError::SplitOutside(time))?;
            let end = original.segment.end;
            let first = rebuild(takes, original, range.start..cut, end);
            let second = rebuild(takes, original, cut..range.end, end);
            program.splice(position..position + 1, [first, second]);
        }
        Edit::Replace { segment, take } => {
            let position = find(program, segment)?;
            let replacement: Vec<ProgramSegment> = takes
                .final_segments(take)
                .into_iter()
                .map(|segment| ProgramSegment::new(take, segment))
                .collect();
            if replacement.is_empty() {
                return Err(EditError::EmptyTake(take));
            }
            program.splice(position..position + 1, replacement);
        }
        Edit::SetParameter {
            segment,
            ref name,
            value,
        } => {
            let position = find(program, segment)?;
            let label = program[position].segment.label;
            // Sessions recorded before schema 2 have tasks without parameters: extract them.
            let spec = match &program[position].segment.parameters.specific {
                Some(spec) => spec.clone(),
                None => extract_at(program, position, label, takes).ok_or_else(|| {
                    EditError::Parameters(format!(
                        "a {} segment has no skill parameters",
                        label.name()
                    ))
                })?,
            };
            let target = &mut program[position];
            let before = parameters::value(&spec, name);
            let changed = parameters::set(&spec, name, value)?;
            if let Some(before) = before {
                // The first edit of a parameter remembers what was demonstrated.
                target.original.entry(name.clone()).or_insert(before);
            }
            target.segment.parameters.specific = Some(changed);
        }
        Edit::Exchange { segment, skill } => {
            let position = find(program, segment)?;
            let from = program[position].segment.label;
            if !parameters::exchangeable(from, skill) {
                return Err(EditError::NotExchangeable { from, to: skill });
            }
            reparameterise(program, position, skill, takes);
        }
    }
    Ok(())
}

/// The edited program: the main take's final segments with every edit of the log applied in
/// order. An edit that no longer applies (which a validated log never contains) is skipped, so
/// a damaged session file still opens.
pub fn edited_program(takes: &dyn Takes, edits: &[Edit]) -> Vec<ProgramSegment> {
    let mut program: Vec<ProgramSegment> = takes
        .final_segments(0)
        .into_iter()
        .map(|segment| ProgramSegment::new(0, segment))
        .collect();
    for edit in edits {
        let _ = apply(&mut program, edit, takes);
    }
    program
}

/// The task program in the engine's schema (`TASK_FORMAT.md`).
///
/// Segments are laid end to end on one clock starting at the first segment's start, so the
/// exported program tiles as the schema requires even after deletions and replacements from
/// other recordings; without such edits the indices and times are those of the recording.
/// Parameters (positions, forces) are the measured ones.
pub fn export(segments: &[TaskSegment]) -> TaskProgram {
    let mut index = 0;
    let mut time = segments.first().map_or(0.0, |s| s.start);
    let segments = segments
        .iter()
        .map(|segment| {
            let length = segment.end_index - segment.start_index;
            let duration = segment.end - segment.start;
            let placed = TaskSegment {
                start_index: index,
                end_index: index + length,
                start: time,
                end: time + duration,
                ..segment.clone()
            };
            index += length;
            time += duration;
            placed
        })
        .collect();
    TaskProgram {
        schema_version: TASK_SCHEMA_VERSION,
        segments,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::{Quaternion, Vector3};

    /// Two takes of ten samples at 1 Hz: take 0 is move, press, move; take 1 slide, contour.
    struct Fixture {
        samples: Vec<Sample>,
    }

    impl Takes for Fixture {
        fn samples(&self, _take: usize) -> &[Sample] {
            &self.samples
        }
        fn final_segments(&self, take: usize) -> Vec<TaskSegment> {
            let runs = match take {
                0 => vec![
                    (Skill::Move, 0..3),
                    (Skill::Press, 3..6),
                    (Skill::Move, 6..10),
                ],
                1 => vec![(Skill::Slide, 0..4), (Skill::Contour, 4..10)],
                _ => vec![],
            };
            let runs: Vec<_> = runs
                .into_iter()
                .map(|(label, range)| LabelRun { label, range })
                .collect();
            task_segments(&runs, &self.samples, 10.0, Stage::Final)
        }
    }

    fn fixture() -> Fixture {
        let samples = (0..10)
            .map(|i| Sample {
                time: i as f64,
                position: Vector3::new(0.0, 0.0, 0.2),
                orientation: Quaternion::new(1.0, 0.0, 0.0, 0.0),
                force: Vector3::new(0.0, 0.0, -(i as f64)),
                torque: Vector3::zeros(),
                gripper_width: 0.085,
                gripper_state: GripperState::NoObject,
            })
            .collect();
        Fixture { samples }
    }

    fn at(take: usize, start_index: usize) -> SegmentRef {
        SegmentRef { take, start_index }
    }

    fn labels(program: &[ProgramSegment]) -> Vec<(Skill, usize, usize)> {
        program
            .iter()
            .map(|s| (s.segment.label, s.segment.start_index, s.segment.end_index))
            .collect()
    }

    #[test]
    fn relabelling_an_uncertain_segment_confirms_it() {
        let takes = fixture();
        let mut program = edited_program(&takes, &[]);
        program[1].segment.uncertain = true;
        program[1].segment.novelty = Some(2.5);
        let confirm = Edit::Relabel {
            segment: at(0, 3),
            label: Skill::Press,
        };
        apply(&mut program, &confirm, &takes).unwrap();
        assert_eq!(program[1].segment.label, Skill::Press);
        assert!(!program[1].segment.uncertain, "the teacher confirmed it");
        assert_eq!(program[1].segment.novelty, Some(2.5), "the measure is kept");
    }

    #[test]
    fn merge_and_split_recompute_the_parameters() {
        let takes = fixture();
        let program = edited_program(
            &takes,
            &[Edit::Merge {
                segment: at(0, 0),
                next: at(0, 3),
            }],
        );
        assert_eq!(
            labels(&program),
            [(Skill::Move, 0, 6), (Skill::Move, 6, 10)]
        );
        assert_eq!(program[0].segment.parameters.peak_force, 5.0);
        let program = edited_program(
            &takes,
            &[Edit::Split {
                segment: at(0, 6),
                time: 7.5,
            }],
        );
        assert_eq!(
            labels(&program)[2..],
            [(Skill::Move, 6, 8), (Skill::Move, 8, 10)]
        );
        assert_eq!(program[2].segment.end, 8.0);
        assert_eq!(program[3].segment.end, 10.0);
    }

    fn press_force(segment: &ProgramSegment) -> f64 {
        match &segment.segment.parameters.specific {
            Some(skillseg_skills::SkillSpec::Press(p)) => p.target_force,
            other => panic!("not press parameters: {other:?}"),
        }
    }

    #[test]
    fn a_parameter_edit_keeps_the_demonstrated_value_and_later_edits_reset_it() {
        let takes = fixture();
        let demonstrated = press_force(&edited_program(&takes, &[])[1]);
        let set = |value| Edit::SetParameter {
            segment: at(0, 3),
            name: "target_force".to_owned(),
            value,
        };
        let program = edited_program(&takes, &[set(25.0), set(30.0)]);
        assert_eq!(press_force(&program[1]), 30.0);
        assert_eq!(program[1].original["target_force"], demonstrated);
        // A relabel or a split derives the parameters from the samples again.
        let relabelled = Edit::Relabel {
            segment: at(0, 3),
            label: Skill::Contour,
        };
        let program = edited_program(&takes, &[set(25.0), relabelled]);
        assert!(program[1].original.is_empty());
        assert_eq!(program[1].demonstrated, Skill::Contour);
        assert!(matches!(
            program[1].segment.parameters.specific,
            Some(skillseg_skills::SkillSpec::Contour(_))
        ));
        let split = Edit::Split {
            segment: at(0, 3),
            time: 4.5,
        };
        let program = edited_program(&takes, &[set(25.0), split]);
        assert!(program[1].original.is_empty());
        assert_ne!(press_force(&program[1]), 25.0);
    }

    #[test]
    fn an_exchange_changes_the_skill_carried_out_not_the_one_demonstrated() {
        let takes = fixture();
        let mut program = edited_program(&takes, &[]);
        let exchange = Edit::Exchange {
            segment: at(0, 3),
            skill: Skill::Slide,
        };
        apply(&mut program, &exchange, &takes).unwrap();
        assert_eq!(program[1].segment.label, Skill::Slide);
        assert_eq!(program[1].demonstrated, Skill::Press);
        assert!(matches!(
            program[1].segment.parameters.specific,
            Some(skillseg_skills::SkillSpec::Slide(_))
        ));
        let not_a_contact = Edit::Exchange {
            segment: at(0, 0),
            skill: Skill::Press,
        };
        assert_eq!(
            apply(&mut program, &not_a_contact, &takes),
            Err(EditError::NotExchangeable {
                from: Skill::Move,
                to: Skill::Press
            })
        );
        // The merged segment carries the exchanged skill on, and what was demonstrated.
        let merge = Edit::Merge {
            segment: at(0, 3),
            next: at(0, 6),
        };
        apply(&mut program, &merge, &takes).unwrap();
        assert_eq!(
            (program[1].segment.label, program[1].demonstrated),
            (Skill::Slide, Skill::Press)
        );
    }

    #[test]
    fn invalid_edits_are_refused() {
        let takes = fixture();
        let mut program = edited_program(&takes, &[]);
        let not_neighbours = Edit::Merge {
            segment: at(0, 0),
            next: at(0, 6),
        };
        assert_eq!(
            apply(&mut program, &not_neighbours, &takes),
            Err(EditError::NotNeighbours)
        );
        let outside = Edit::Split {
            segment: at(0, 3),
            time: 3.0,
        };
        assert_eq!(
            apply(&mut program, &outside, &takes),
            Err(EditError::SplitOutside(3.0))
        );
        let missing = Edit::Delete { segment: at(0, 4) };
        assert!(matches!(
            apply(&mut program, &missing, &takes),
            Err(EditError::NoSuchSegment(_))
        ));
        assert_eq!(program, edited_program(&takes, &[]));
    }

    #[test]
    fn export_tiles_after_replace_and_delete() {
        let takes = fixture();
        let program = edited_program(
            &takes,
            &[
                Edit::Replace {
                    segment: at(0, 3),
                    take: 1,
                },
                Edit::Delete { segment: at(0, 0) },
                Edit::Relabel {
                    segment: at(1, 4),
                    label: Skill::PegInHole,
                },
            ],
        );
        let segments: Vec<_> = program.into_iter().map(|s| s.segment).collect();
        let exported = export(&segments);
        assert_eq!(
            exported.sequence(),
            [Skill::Slide, Skill::PegInHole, Skill::Move]
        );
        let bounds: Vec<_> = exported
            .segments
            .iter()
            .map(|s| (s.start_index, s.end_index, s.start, s.end))
            .collect();
        assert_eq!(
            bounds,
            [(0, 4, 0.0, 4.0), (4, 10, 4.0, 10.0), (10, 14, 10.0, 14.0)]
        );
        // Without edits the export is the recognised program itself.
        let untouched: Vec<_> = takes.final_segments(0);
        assert_eq!(export(&untouched).segments, untouched);
    }
}
