//! Live faults and long sessions: dropouts are reported and restart the features, bad samples
//! are rejected, and a session without gripper events runs in bounded memory.

mod common;

use common::model;

use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{GripperState, Sample, Skill};
use skillseg_recognize::{OnlineEvent, OnlineRecognizer, TaskSegment, expand};

/// Free motion at `time`, with a 2 s press of 15 N every 45 s (from 30 s on).
fn free_motion(time: f64) -> Sample {
    pressing_every(45.0, time)
}

/// Free motion at `time`, with a 2 s press of 15 N every `period` seconds (from 30 s on).
fn pressing_every(period: f64, time: f64) -> Sample {
    let pressing = time >= 30.0 && (time - 30.0) % period < 2.0;
    Sample {
        time,
        position: Vector3::new(0.4 + 0.1 * (0.3 * time).sin(), 0.1, 0.3),
        orientation: Quaternion::identity(),
        force: Vector3::new(0.02, -0.01, if pressing { -15.0 } else { 0.0 }),
        torque: Vector3::new(0.001, 0.0, 0.0),
        gripper_width: 0.085,
        gripper_state: GripperState::NoObject,
    }
}

fn dropouts(events: &[OnlineEvent]) -> Vec<(usize, f64)> {
    events
        .iter()
        .filter_map(|event| match event {
            OnlineEvent::Dropout { index, gap_s, .. } => Some((*index, *gap_s)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_dropout_is_reported_once_and_jitter_or_a_rate_change_is_not() {
    let mut times: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
    // Jitter of ±30 % of the period, then a 3 s gap, then a drop from 100 Hz to 20 Hz.
    times.extend((0..200).map(|i| 2.0 + i as f64 * 0.01 + if i % 2 == 0 { 0.003 } else { 0.0 }));
    times.extend((0..100).map(|i| 7.0 + i as f64 * 0.05));
    let mut online = OnlineRecognizer::new(model());
    let mut seen = Vec::new();
    for time in &times {
        seen.extend(dropouts(online.push(&free_motion(*time))));
    }
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert_eq!(seen[0].0, 400);
    assert!((seen[0].1 - 3.0).abs() < 0.02, "{seen:?}");
}

#[test]
fn features_restart_after_a_dropout() {
    // A press just after a 44 s dropout: the window labels after the gap are those of a fresh
    // recogniser that never saw the samples before it.
    let before: Vec<Sample> = (0..1500).map(|i| free_motion(i as f64 * 0.02)).collect();
    let after: Vec<Sample> = (0..500)
        .map(|i| free_motion(74.0 + i as f64 * 0.02))
        .collect();
    let joined: Vec<Sample> = before.iter().chain(&after).copied().collect();
    let model = model();
    let whole = expand(&model.recognize(&joined).unwrap().window);
    let fresh = expand(&model.recognize(&after).unwrap().window);
    // Half a window of labels at either edge is attributed backwards; compare the rest.
    let edge = 20;
    assert_eq!(
        &whole[before.len() + edge..joined.len() - edge],
        &fresh[edge..after.len() - edge]
    );
}

/// Pushes `seconds` of 100 Hz samples from `sample` (time to sample), draining final segments
/// as a live session does; returns the most samples buffered and the final segments.
fn session(seconds: f64, sample: impl Fn(f64) -> Sample) -> (usize, Vec<TaskSegment>) {
    let rate = 100.0;
    let mut online = OnlineRecognizer::new(model());
    let mut most_buffered = 0;
    let mut finals = Vec::new();
    let samples = (seconds * rate) as usize;
    for i in 0..samples {
        let events = online.push(&sample(i as f64 / rate));
        assert!(
            !events
                .iter()
                .any(|event| matches!(event, OnlineEvent::Rejected { .. })),
            "{events:?}"
        );
        most_buffered = most_buffered.max(online.buffered());
        if i % 10_000 == 0 {
            finals.extend(online.take_finalized());
        }
    }
    online.finish();
    finals.extend(online.take_finalized());
    assert_eq!(finals.first().map(|s| s.start_index), Some(0));
    assert_eq!(finals.last().map(|s| s.end_index), Some(samples));
    for pair in finals.windows(2) {
        assert_eq!(pair[0].end_index, pair[1].start_index);
    }
    (most_buffered, finals)
}

/// Runs of contact segments: each synthetic press is one, whether it comes out as one skill
/// or as two (a press turning into `user` as the hand's sideways motion changes).
fn contacts(finals: &[TaskSegment]) -> usize {
    let is_contact =
        |segment: &TaskSegment| !segment.label.is_gripper() && segment.label != Skill::Move;
    let starts = finals.first().is_some_and(is_contact);
    usize::from(starts)
        + finals
            .windows(2)
            .filter(|pair| !is_contact(&pair[0]) && is_contact(&pair[1]))
            .count()
}

#[test]
fn an_hour_without_gripper_events_runs_in_bounded_memory() {
    let (most_buffered, finals) = session(3600.0, free_motion);
    // 60 s buffered plus the 10 s of free motion a cut waits for, at 100 Hz.
    assert!(most_buffered <= 7000, "{most_buffered} samples buffered");
    // 80 presses in the hour, each recognised as contact.
    let presses = contacts(&finals);
    assert!((70..=90).contains(&presses), "{presses} contact segments");
    // The cuts fall where a free motion begins: none is split into two `move` segments.
    for pair in finals.windows(2) {
        assert!(
            !(pair[0].label == Skill::Move && pair[1].label == Skill::Move),
            "{pair:?}"
        );
    }
}

#[test]
fn presses_too_close_for_a_quiet_cut_still_run_in_bounded_memory() {
    // 6 s of free motion between presses never makes the 10 s a cut first waits for; past
    // 300 s buffered, the reach of a contact onset (about 3 s) is enough.
    let (most_buffered, finals) = session(1200.0, |time| pressing_every(8.0, time));
    assert!(most_buffered <= 31_000, "{most_buffered} samples buffered");
    let presses = contacts(&finals);
    assert!((130..=150).contains(&presses), "{presses} contact segments");
}
