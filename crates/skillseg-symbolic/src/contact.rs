//! The `contact` predicates: ContactRisingEdge and ContactFallingEdge with hysteresis,
//! debouncing and onset/end refinement, on the contact level of [`crate::baseline`].
//!
//! Levels are in units of the thresholds (1 = at the force or torque threshold):
//! * **rising edge**: the level exceeds 1 and stays above the release level `1 - hysteresis`
//!   for the debounce time. A spike (back below the release level before the debounce time)
//!   starts nothing; noise around the threshold cannot end the candidate.
//! * **falling edge**: the level drops below the release level and stays below 1 for the
//!   debounce time.
//! * **refinement**: a confirmed contact starts at the sample where the level last rose above
//!   the onset band (walking back from the threshold crossing, at most `max_refine_s` and never
//!   into the previous segment), and ends at the first sample back inside the band after the
//!   falling edge. If the wrench does not return to the band within `max_refine_s` of the
//!   release crossing (a shifted baseline), the contact ends at that crossing instead; if it
//!   rises past the threshold again meanwhile, the contact simply continues.

use crate::SymbolicParams;

/// Slack for comparing elapsed times, seconds: timestamps like `0.25 - 0.21` fall a rounding
/// error short of the 0.04 s they stand for.
const TIME_SLACK_S: f64 = 1e-9;

/// Whether at least `duration` seconds passed from `since` to `now`.
fn elapsed(since: Mark, now: Mark, duration: f64) -> bool {
    now.time - since.time >= duration - TIME_SLACK_S
}

/// A sample, named by its index in the stream and its time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mark {
    pub(crate) index: usize,
    pub(crate) time: f64,
}

/// The recent contact levels and times, in a ring allocated once.
#[derive(Clone, Debug)]
pub(crate) struct History {
    entries: Vec<(f64, f64)>,
    /// Index of the next sample to be recorded.
    next: usize,
}

impl History {
    pub(crate) fn new(capacity: usize) -> Self {
        History {
            entries: vec![(0.0, 0.0); capacity.max(1)],
            next: 0,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.next = 0;
    }

    /// Records the level and time of the next sample.
    pub(crate) fn push(&mut self, level: f64, time: f64) {
        let slot = self.next % self.entries.len();
        self.entries[slot] = (level, time);
        self.next += 1;
    }

    /// Level and time of sample `index`, if it is still held.
    fn get(&self, index: usize) -> Option<(f64, f64)> {
        let held = index < self.next && self.next - index <= self.entries.len();
        held.then(|| self.entries[index % self.entries.len()])
    }
}

/// A confirmed change of the contact predicate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ContactEdge {
    /// A contact is confirmed; it started at `start` (refined).
    Rising { start: Mark },
    /// The open contact ended; `end` is its first sample without contact (refined).
    Falling { end: Mark },
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct FallCandidate {
    /// First sample below the release level.
    fell: Mark,
    /// First sample since `fell` back inside the onset band.
    back: Option<Mark>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// No contact; `rising` is the first sample of a not yet confirmed rising edge.
    Free { rising: Option<Mark> },
    /// A confirmed contact, perhaps with a not yet confirmed falling edge.
    Active { falling: Option<FallCandidate> },
    /// The falling edge is confirmed; waiting for the wrench to return to its baseline.
    Settling { fell: Mark, rising: Option<Mark> },
}

/// The contact predicate state machine of one stream.
#[derive(Clone, Debug)]
pub(crate) struct ContactDetector {
    phase: Phase,
}

impl ContactDetector {
    pub(crate) fn new() -> Self {
        ContactDetector {
            phase: Phase::Free { rising: None },
        }
    }

    /// Forgets any candidate or open contact (fingers started moving, or a new recording).
    pub(crate) fn reset(&mut self) {
        self.phase = Phase::Free { rising: None };
    }

    /// Whether no contact is open or pending, so the baseline may track this sample.
    pub(crate) fn is_idle(&self) -> bool {
        self.phase == Phase::Free { rising: None }
    }

    /// Whether a confirmed contact is open (including while waiting for the baseline).
    pub(crate) fn in_contact(&self) -> bool {
        !matches!(self.phase, Phase::Free { .. })
    }

    /// Where the open contact ends when the data ends at `end`: a falling edge still in its
    /// debounce time counts as confirmed, and one waiting for the baseline ends at its release
    /// crossing, as it would on timeout.
    pub(crate) fn end_at_finish(&self, end: Mark) -> Mark {
        match self.phase {
            Phase::Active {
                falling: Some(candidate),
            } => candidate.back.unwrap_or(candidate.fell),
            Phase::Settling { fell, .. } => fell,
            Phase::Active { falling: None } | Phase::Free { .. } => end,
        }
    }

    /// Advances by one sample whose level is already in `history`. `trigger` is the level a
    /// contact starts above (1, or less where the noise floor lowers the force threshold; the
    /// onset band stays where it is), `floor` the first sample the onset may be moved back to
    /// (the start of the current gap).
    pub(crate) fn step(
        &mut self,
        now: Mark,
        level: f64,
        trigger: f64,
        floor: usize,
        history: &History,
        params: &SymbolicParams,
    ) -> Option<ContactEdge> {
        let release = trigger * (1.0 - params.hysteresis);
        let band = params.onset_level;
        match self.phase {
            Phase::Free { rising } => {
                let rising = debounce_rise(rising, now, level, trigger, release);
                if let Some(first) = rising
                    && elapsed(first, now, params.debounce_s)
                {
                    self.phase = Phase::Active { falling: None };
                    let start = refine_onset(first, floor, history, params);
                    return Some(ContactEdge::Rising { start });
                }
                self.phase = Phase::Free { rising };
                None
            }
            Phase::Active { falling } => {
                let falling = match falling {
                    None => (level < release).then_some(FallCandidate {
                        fell: now,
                        back: (level <= band).then_some(now),
                    }),
                    Some(_) if level > trigger => None,
                    Some(candidate) => Some(FallCandidate {
                        back: candidate.back.or((level <= band).then_some(now)),
                        ..candidate
                    }),
                };
                match falling {
                    Some(candidate) if elapsed(candidate.fell, now, params.debounce_s) => {
                        if let Some(back) = candidate.back {
                            self.phase = Phase::Free { rising: None };
                            return Some(ContactEdge::Falling { end: back });
                        }
                        self.phase = Phase::Settling {
                            fell: candidate.fell,
                            rising: None,
                        };
                    }
                    _ => self.phase = Phase::Active { falling },
                }
                None
            }
            Phase::Settling { fell, rising } => {
                if level <= band {
                    self.phase = Phase::Free { rising: None };
                    return Some(ContactEdge::Falling { end: now });
                }
                let rising = debounce_rise(rising, now, level, trigger, release);
                if let Some(first) = rising
                    && elapsed(first, now, params.debounce_s)
                {
                    self.phase = Phase::Active { falling: None };
                    return None;
                }
                if elapsed(fell, now, params.max_refine_s) {
                    self.phase = Phase::Free { rising: None };
                    return Some(ContactEdge::Falling { end: fell });
                }
                self.phase = Phase::Settling { fell, rising };
                None
            }
        }
    }
}

/// Updates a rising-edge candidate: it starts above the `trigger` level and is dropped below
/// the release level.
fn debounce_rise(
    rising: Option<Mark>,
    now: Mark,
    level: f64,
    trigger: f64,
    release: f64,
) -> Option<Mark> {
    match rising {
        None => (level > trigger).then_some(now),
        Some(_) if level < release => None,
        Some(first) => Some(first),
    }
}

/// Walks back from the threshold crossing `first` to where the level left the onset band.
fn refine_onset(first: Mark, floor: usize, history: &History, params: &SymbolicParams) -> Mark {
    let mut start = first;
    while start.index > floor {
        let Some((level, time)) = history.get(start.index - 1) else {
            break;
        };
        if level <= params.onset_level || first.time - time > params.max_refine_s + TIME_SLACK_S {
            break;
        }
        start = Mark {
            index: start.index - 1,
            time,
        };
    }
    start
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Band 0.2, 0.04 s debounce, 2 s refinement reach.
    fn params() -> SymbolicParams {
        SymbolicParams {
            onset_level: 0.2,
            debounce_s: 0.04,
            max_refine_s: 2.0,
            ..SymbolicParams::default()
        }
    }

    /// Runs levels sampled at 100 Hz through a detector, returning the edges with their sample.
    fn run(levels: &[f64], params: &SymbolicParams) -> Vec<(usize, ContactEdge)> {
        let mut history = History::new(params.history_capacity());
        let mut detector = ContactDetector::new();
        let mut edges = Vec::new();
        let mut floor = 0;
        for (index, &level) in levels.iter().enumerate() {
            let now = Mark {
                index,
                time: index as f64 * 0.01,
            };
            history.push(level, now.time);
            if let Some(edge) = detector.step(now, level, 1.0, floor, &history, params) {
                if let ContactEdge::Falling { end } = edge {
                    floor = end.index;
                }
                edges.push((index, edge));
            }
        }
        edges
    }

    fn starts_and_ends(edges: &[(usize, ContactEdge)]) -> Vec<(char, usize)> {
        edges
            .iter()
            .map(|(_, edge)| match edge {
                ContactEdge::Rising { start } => ('r', start.index),
                ContactEdge::Falling { end } => ('f', end.index),
            })
            .collect()
    }

    #[test]
    fn ramp_onset_and_end_move_to_the_band() {
        // 0 until 10, ramp of 0.1 per sample to 2.0 at 30, hold, ramp down to 0 at 70.
        let levels: Vec<f64> = (0..100)
            .map(|i| match i {
                0..=10 => 0.0,
                11..=30 => (i - 10) as f64 * 0.1,
                31..=50 => 2.0,
                51..=70 => (70 - i) as f64 * 0.1,
                _ => 0.0,
            })
            .collect();
        let edges = run(&levels, &params());
        // Level > 0.2 from sample 13 (0.3); back to <= 0.2 at sample 68.
        assert_eq!(starts_and_ends(&edges), vec![('r', 13), ('f', 68)]);
        // Confirmed 4 samples (0.04 s) after the crossing at 21 (level 1.1).
        assert_eq!(edges[0].0, 25);
    }

    #[test]
    fn a_level_that_never_returns_to_the_band_ends_at_the_release_crossing() {
        let levels: Vec<f64> = (0..400)
            .map(|i| if (10..60).contains(&i) { 2.0 } else { 0.5 })
            .collect();
        let edges = run(&levels, &params());
        assert_eq!(starts_and_ends(&edges), vec![('r', 0), ('f', 60)]);
        // Reported once the refinement time has passed.
        assert_eq!(edges[1].0, 260);
    }

    #[test]
    fn onset_never_walks_back_past_the_floor_or_the_reach() {
        let levels: Vec<f64> = (0..600).map(|i| if i < 500 { 0.5 } else { 2.0 }).collect();
        let edges = run(&levels, &params());
        // 2 s reach at 100 Hz from sample 500.
        assert_eq!(starts_and_ends(&edges), vec![('r', 300)]);
    }
}
