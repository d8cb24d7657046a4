//! The gripper skills, from the gripper status `h`.
//!
//! A gripper skill covers a maximal run of `Moving` samples; which one it is follows from the
//! status before the run (pre-state) and after it (post-state), the pre- and post-conditions of
//! Fig. 2 read on the gripper status:
//!
//! | pre → post | skill |
//! |---|---|
//! | any → `Holding` | `pick` (includes `Holding → Holding`, a re-grasp: like a pick, it ends holding, and in Algorithm 1 the post-condition decides) |
//! | `Holding` → `NoObject` | `place` |
//! | `NoObject` → `NoObject` | `open_gripper` if the width grew, `close_gripper` if it shrank; with no net change, by where it ended: above the closed width `open_gripper`, else `close_gripper` |
//!
//! A recording that starts with moving fingers has the pre-state `NoObject` at the first width;
//! one that ends with moving fingers is classified as if it ended with `NoObject` at the last
//! width (a release from `Holding` is a `place`, otherwise the width direction decides). Every
//! `Moving` run counts, however short: the status is a discrete driver signal, not a noisy one.

use crate::contact::Mark;
use skillseg_core::{GripperState, Sample, Skill};

/// Width changes below this are no change, metres: the width reading's resolution.
const WIDTH_TOLERANCE_M: f64 = 5e-4;

/// What a sample changed about the fingers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum GripperChange {
    /// The fingers started moving at this sample.
    Started,
    /// The fingers came to rest at this sample; the gripper skill ran from `start` to here.
    Finished { skill: Skill, start: Mark },
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Rest {
    state: GripperState,
    width: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Run {
    pre: Rest,
    start: Mark,
}

/// Follows the gripper status of one stream.
#[derive(Clone, Debug, Default)]
pub(crate) struct GripperTracker {
    /// The last sample with the fingers at rest.
    rest: Option<Rest>,
    /// The run of moving samples in progress.
    run: Option<Run>,
    last_width: f64,
}

impl GripperTracker {
    pub(crate) fn step(
        &mut self,
        sample: &Sample,
        now: Mark,
        closed_width: f64,
    ) -> Option<GripperChange> {
        self.last_width = sample.gripper_width;
        if sample.gripper_state == GripperState::Moving {
            if self.run.is_some() {
                return None;
            }
            let pre = self.rest.unwrap_or(Rest {
                state: GripperState::NoObject,
                width: sample.gripper_width,
            });
            self.run = Some(Run { pre, start: now });
            return Some(GripperChange::Started);
        }
        let post = Rest {
            state: sample.gripper_state,
            width: sample.gripper_width,
        };
        self.rest = Some(post);
        self.run.take().map(|run| GripperChange::Finished {
            skill: classify(run.pre, post, closed_width),
            start: run.start,
        })
    }

    /// The unfinished gripper skill at the end of the data, and where it started.
    pub(crate) fn finish(&self, closed_width: f64) -> Option<(Skill, Mark)> {
        self.run.map(|run| {
            let post = Rest {
                state: GripperState::NoObject,
                width: self.last_width,
            };
            (classify(run.pre, post, closed_width), run.start)
        })
    }
}

/// Whether empty fingers are apart: the paper's GripperOpen (false while holding, as the pick
/// post-condition "HoldingObject and not GripperOpen" requires).
pub(crate) fn gripper_open(state: GripperState, width: f64, closed_width: f64) -> bool {
    state != GripperState::Holding && width > closed_width
}

fn classify(pre: Rest, post: Rest, closed_width: f64) -> Skill {
    if post.state == GripperState::Holding {
        return Skill::Pick;
    }
    if pre.state == GripperState::Holding {
        return Skill::Place;
    }
    let change = post.width - pre.width;
    let opened = if change.abs() > WIDTH_TOLERANCE_M {
        change > 0.0
    } else {
        gripper_open(post.state, post.width, closed_width)
    };
    if opened {
        Skill::OpenGripper
    } else {
        Skill::CloseGripper
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use GripperState::*;

    #[test]
    fn pre_and_post_state_decide_the_skill() {
        let cases = [
            ((NoObject, 0.085), (Holding, 0.04), Skill::Pick),
            ((Holding, 0.04), (Holding, 0.038), Skill::Pick),
            ((Holding, 0.04), (NoObject, 0.085), Skill::Place),
            ((NoObject, 0.085), (NoObject, 0.0), Skill::CloseGripper),
            ((NoObject, 0.0), (NoObject, 0.085), Skill::OpenGripper),
            ((NoObject, 0.05), (NoObject, 0.05), Skill::OpenGripper),
            ((NoObject, 0.002), (NoObject, 0.002), Skill::CloseGripper),
        ];
        for ((pre_state, pre_width), (post_state, post_width), skill) in cases {
            let pre = Rest {
                state: pre_state,
                width: pre_width,
            };
            let post = Rest {
                state: post_state,
                width: post_width,
            };
            assert_eq!(classify(pre, post, 0.01), skill, "{pre:?} -> {post:?}");
        }
    }
}
