//! Agreement with the simulator's ground truth on its stamping and assembly demonstrations of
//! all six default users: every ground-truth contact and gripper skill should be found, with its
//! lines within 0.2 s.
//!
//! The few misses are the simulator's ground-truth conventions, which a force threshold cannot
//! follow: setting a held object down (or lifting it off) with an impact past the threshold is
//! physical contact but labelled `move` (it comes out as a short `contact`, which the combined
//! recognition's minimum skill length folds away); a press or slide that lingers at a few newtons
//! stays physical contact, and part of its ground truth, below the onset band.

mod common;

use common::{assert_tiles, online_events};
use skillseg_core::{LabelRun, Skill};
use skillseg_sim::{
    DemoSpec, SimParams, SimulatedDemo, Task, simulate_assembly, simulate_spec, simulate_stamping,
};
use skillseg_symbolic::{SymbolicEvent, SymbolicParams, SymbolicSegment, recognize};

/// What the symbolic layer can tell apart: contact skills are all `contact`.
fn symbolic_class(skill: Skill) -> Skill {
    if skill.is_contact() {
        Skill::Contact
    } else {
        skill
    }
}

#[derive(Default)]
struct Tally {
    truth: usize,
    found: usize,
    lines: usize,
    lines_within: usize,
    extra: usize,
    fragments: usize,
    samples: usize,
    samples_agree: usize,
    worst_line_error: f64,
}

fn compare(demo: &SimulatedDemo, tally: &mut Tally) -> Vec<String> {
    let samples = demo.demonstration.samples();
    let times = demo.demonstration.times();
    let time = |index: usize| {
        times
            .get(index)
            .copied()
            .unwrap_or_else(|| demo.demonstration.end_time())
    };
    let segments = recognize(samples, &SymbolicParams::default()).unwrap();
    assert_tiles(&segments, samples.len());
    let truth: Vec<LabelRun> = demo.demonstration.label_runs().unwrap();
    let mut notes = Vec::new();
    let recognised_of = |segment: &SymbolicSegment| segment.skill;
    // Per-sample agreement of the classes.
    let mut predicted = vec![Skill::Move; samples.len()];
    for segment in &segments {
        predicted[segment.range()].fill(recognised_of(segment));
    }
    for run in &truth {
        let class = symbolic_class(run.label);
        tally.samples += run.range.len();
        tally.samples_agree += predicted[run.range.clone()]
            .iter()
            .filter(|p| **p == class)
            .count();
        if class == Skill::Move {
            continue;
        }
        tally.truth += 1;
        // The recognised segments of the same class that overlap the run: one, ideally; its
        // lines are those of the first and the last.
        let hits: Vec<&SymbolicSegment> = segments
            .iter()
            .filter(|s| s.skill == class && overlap(&s.range(), &run.range) > 0)
            .collect();
        tally.fragments += hits.len().saturating_sub(1);
        match hits.first().zip(hits.last()) {
            Some((first, last)) => {
                tally.found += 1;
                for (line, got, want) in [
                    ("start", first.start, run.range.start),
                    ("end", last.end, run.range.end),
                ] {
                    let error = time(got) - time(want);
                    tally.lines += 1;
                    tally.worst_line_error = tally.worst_line_error.max(error.abs());
                    if error.abs() <= 0.2 {
                        tally.lines_within += 1;
                    } else {
                        notes.push(format!(
                            "{} {} {line}: off by {error:+.2} s at {:.2} s",
                            demo.name,
                            run.label,
                            time(want)
                        ));
                    }
                }
            }
            None => notes.push(format!(
                "{} {} at {:.2}-{:.2} s: not found",
                demo.name,
                run.label,
                time(run.range.start),
                time(run.range.end)
            )),
        }
    }
    for segment in segments.iter().filter(|s| s.skill != Skill::Move) {
        let matched = truth.iter().any(|run| {
            symbolic_class(run.label) == segment.skill && overlap(&segment.range(), &run.range) > 0
        });
        if !matched {
            tally.extra += 1;
            notes.push(format!(
                "{} extra {} at {:.2}-{:.2} s",
                demo.name, segment.skill, segment.start_time, segment.end_time
            ));
        }
    }
    notes
}

fn overlap(a: &std::ops::Range<usize>, b: &std::ops::Range<usize>) -> usize {
    a.end.min(b.end).saturating_sub(a.start.max(b.start))
}

fn agreement(rate_hz: f64) {
    let params = SimParams {
        rate_hz,
        ..SimParams::default()
    };
    let mut tally = Tally::default();
    let mut notes = Vec::new();
    for user in 1..=params.users {
        for demo in [
            simulate_stamping(&params, user, None).unwrap(),
            simulate_assembly(&params, user, None).unwrap(),
        ] {
            notes.extend(compare(&demo, &mut tally));
        }
    }
    for note in &notes {
        eprintln!("  {note}");
    }
    eprintln!(
        "{rate_hz} Hz: {}/{} contact and gripper skills found ({} split), {}/{} lines within \
         0.2 s (worst {:.3} s), {} extra, {:.2}% of samples agree",
        tally.found,
        tally.truth,
        tally.fragments,
        tally.lines_within,
        tally.lines,
        tally.worst_line_error,
        tally.extra,
        100.0 * tally.samples_agree as f64 / tally.samples as f64
    );
    // Loose enough to survive the simulator's evolution, tight enough to catch a regression
    // (the report above has the figures).
    assert_eq!(tally.found, tally.truth);
    assert!(tally.fragments <= 3);
    assert!(tally.lines_within as f64 >= 0.9 * tally.lines as f64);
    assert!(tally.extra <= 4);
    assert!(tally.samples_agree as f64 >= 0.98 * tally.samples as f64);
}

#[test]
fn stamping_and_assembly_lines_match_the_ground_truth_at_50_hz() {
    agreement(50.0);
}

/// Slow in a debug build; `cargo test --release -- --ignored` runs it.
#[test]
#[ignore]
fn stamping_and_assembly_lines_match_the_ground_truth_at_200_hz() {
    agreement(200.0);
}

#[test]
fn online_and_offline_agree_and_tile_random_simulated_demonstrations() {
    // The lowest rate keeps the simulation quick in a debug build.
    let params = SimParams {
        rate_hz: 20.0,
        ..SimParams::default()
    };
    for user in 1..=4 {
        let demo = simulate_spec(&params, &DemoSpec::new(&params, user, Task::Random(1))).unwrap();
        let samples = demo.demonstration.samples();
        let offline = recognize(samples, &SymbolicParams::default()).unwrap();
        assert_tiles(&offline, samples.len());
        let online: Vec<SymbolicSegment> = online_events(samples)
            .into_iter()
            .filter_map(|event| match event {
                SymbolicEvent::SkillDone(segment) => Some(segment),
                _ => None,
            })
            .collect();
        assert_eq!(online, offline, "{}", demo.name);
    }
}
