//! The real-time recogniser gives the offline result, whenever its worker's combinations come
//! back: over whole demonstrations at 50 Hz and 1 kHz, with the stream ending just after a
//! region was cut, after a `reset` with combinations out, and when dropped with some out.

#[path = "../../skillseg-recognize/tests/common/mod.rs"]
mod common;

use common::model;
use skillseg_core::Sample;
use skillseg_realtime::RealtimeRecognizer;
use skillseg_recognize::{OnlineEvent, TaskSegment};
use skillseg_sim::{SimParams, TaskKind};

fn demo(kind: TaskKind, rate_hz: f64, seed: u64, user: u32) -> Vec<Sample> {
    let params = SimParams {
        users: 6,
        seed,
        rate_hz,
        kinds: vec![kind],
        ..SimParams::default()
    };
    let demo = match kind {
        TaskKind::Assembly => skillseg_sim::simulate_assembly(&params, user, None),
        _ => skillseg_sim::simulate_stamping(&params, user, None),
    };
    demo.unwrap().demonstration.samples().to_vec()
}

/// Pushes every sample and finishes; returns the final segments, checking that every
/// `Finalized` event names segments that exist.
fn realtime_finals(recognizer: &mut RealtimeRecognizer, samples: &[Sample]) -> Vec<TaskSegment> {
    let mut finals = Vec::new();
    let check = |events: &[OnlineEvent], finalized: usize| {
        for event in events {
            if let OnlineEvent::Finalized { first, count } = *event {
                assert!(first + count <= finalized, "{event:?} beyond {finalized}");
            }
        }
    };
    for sample in samples {
        let events = recognizer.push(sample).to_vec();
        check(&events, recognizer.finalized().len());
        finals.extend(recognizer.take_finalized());
    }
    let events = recognizer.finish().to_vec();
    check(&events, recognizer.finalized().len());
    assert_eq!(recognizer.combining(), 0, "finish leaves nothing out");
    finals.extend(recognizer.take_finalized());
    finals
}

fn offline(samples: &[Sample]) -> Vec<TaskSegment> {
    model().recognize(samples).unwrap().task.segments
}

#[test]
fn whole_demonstrations_give_the_offline_result() {
    let mut recognizer = RealtimeRecognizer::new(model());
    for (kind, rate_hz, seed, user) in [
        (TaskKind::Stamping, 50.0, 3, 4),
        (TaskKind::Assembly, 50.0, 5, 6),
        (TaskKind::Stamping, 1000.0, 7, 3),
    ] {
        let samples = demo(kind, rate_hz, seed, user);
        let expected = offline(&samples);
        assert!(expected.iter().filter(|s| s.label.is_gripper()).count() >= 2);
        assert_eq!(realtime_finals(&mut recognizer, &samples), expected);
        recognizer.reset();
    }
}

#[test]
fn a_stream_ending_while_regions_are_combined_gives_the_offline_result() {
    let samples = demo(TaskKind::Stamping, 50.0, 9, 5);
    // Where the first two regions are cut, from an ordinary run.
    let mut probe = RealtimeRecognizer::new(model());
    let mut cuts = Vec::new();
    for (i, sample) in samples.iter().enumerate() {
        let before = probe.combining();
        probe.push(sample);
        if probe.combining() > before {
            cuts.push(i);
        }
    }
    assert!(cuts.len() >= 2, "cuts at {cuts:?}");
    for end in [cuts[0] + 1, cuts[1] + 1, cuts[1] + 3] {
        let short = &samples[..end];
        let mut recognizer = RealtimeRecognizer::new(model());
        assert_eq!(realtime_finals(&mut recognizer, short), offline(short));
    }
}

#[test]
fn a_reset_with_combinations_out_starts_afresh() {
    let samples = demo(TaskKind::Assembly, 50.0, 11, 3);
    let mut recognizer = RealtimeRecognizer::new(model());
    let mut out = false;
    for sample in &samples {
        recognizer.push(sample);
        if recognizer.combining() > 0 {
            out = true;
            break;
        }
    }
    assert!(out, "a region was cut");
    recognizer.reset();
    assert_eq!(recognizer.combining(), 0);
    assert_eq!(
        realtime_finals(&mut recognizer, &samples),
        offline(&samples)
    );
}

#[test]
fn dropping_with_combinations_out_ends_the_worker() {
    let samples = demo(TaskKind::Stamping, 50.0, 13, 6);
    for _ in 0..4 {
        let mut recognizer = RealtimeRecognizer::new(model());
        for sample in &samples {
            recognizer.push(sample);
            if recognizer.combining() > 0 {
                break;
            }
        }
        // Dropped here, with a combination out: the test ends only if the worker does.
    }
}
