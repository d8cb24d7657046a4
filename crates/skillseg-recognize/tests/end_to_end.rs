//! Train on simulated teachers, recognise demonstrations of a teacher never seen in training,
//! offline and online.

mod common;

use common::runs_of;

use skillseg_core::{Sample, Skill, label_runs};
use skillseg_eval::{FileMetrics, skill_sequence};
use skillseg_recognize::{OnlineEvent, OnlineRecognizer, RecognizerModel, Stage, expand};
use skillseg_sim::{SimParams, StampingStrategy, TaskKind};
use std::sync::{Arc, OnceLock};

fn simulation(users: u32, kinds: Vec<TaskKind>) -> SimParams {
    SimParams {
        users,
        seed: 7,
        rate_hz: 50.0,
        kinds,
        ..SimParams::default()
    }
}

/// A model trained on users 1 and 2 (batches and both tasks), shared by the tests.
fn model() -> Arc<RecognizerModel> {
    static MODEL: OnceLock<Arc<RecognizerModel>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            Arc::new(common::train(&simulation(
                2,
                vec![TaskKind::Batches, TaskKind::Stamping, TaskKind::Assembly],
            )))
        })
        .clone()
}

/// Held-out demonstrations of user 3 (the model saw users 1 and 2 only).
fn held_out() -> Vec<skillseg_sim::SimulatedDemo> {
    let params = simulation(3, TaskKind::ALL.to_vec());
    skillseg_sim::simulate(&params, &|_, _| {})
        .unwrap()
        .into_iter()
        .filter(|demo| demo.user == 3)
        .collect()
}

#[test]
fn an_unseen_teachers_stamping_task_is_recognised() {
    let params = simulation(3, vec![TaskKind::Stamping]);
    let demo =
        skillseg_sim::simulate_stamping(&params, 3, Some(StampingStrategy::Instructed)).unwrap();
    let recognition = model().recognize(demo.demonstration.samples()).unwrap();
    let truth = demo.demonstration.labels().unwrap();
    let predicted = expand(&recognition.combined);
    assert_eq!(
        skill_sequence(&predicted),
        skill_sequence(truth),
        "recognised {:?}",
        recognition.task.sequence()
    );
    let metrics =
        FileMetrics::compute(&demo.demonstration.times(), truth, &predicted, 0.2).unwrap();
    assert!(metrics.accuracy > 0.9, "C = {}", metrics.accuracy);
    assert!(
        recognition
            .task
            .segments
            .iter()
            .all(|s| s.stage == Stage::Final)
    );
}

#[test]
fn combined_recognition_beats_both_sources_on_held_out_data() {
    let model = model();
    let (mut correct, mut total) = ([0usize; 3], 0usize);
    let mut segments = [0usize; 3];
    for demo in held_out() {
        let recognition = model.recognize(demo.demonstration.samples()).unwrap();
        let truth = demo.demonstration.labels().unwrap();
        let outputs = [
            expand(&recognition.symbolic),
            expand(&recognition.window_with_gripper()),
            expand(&recognition.combined),
        ];
        for (k, predicted) in outputs.iter().enumerate() {
            assert_eq!(predicted.len(), truth.len(), "every sample labelled once");
            correct[k] += predicted.iter().zip(truth).filter(|(p, t)| p == t).count();
            segments[k] += label_runs(predicted).len();
        }
        total += truth.len();
    }
    let accuracy = correct.map(|c| c as f64 / total as f64);
    assert!(accuracy[2] > 0.9, "combined C = {}", accuracy[2]);
    assert!(
        accuracy[2] > accuracy[0],
        "combined {accuracy:?}: symbolic cannot name contacts"
    );
    assert!(
        segments[2] * 2 < segments[1],
        "combined {} segments vs window {}: the pool must undo over-segmentation",
        segments[2],
        segments[1]
    );
}

#[test]
fn online_events_build_the_offline_result_stage_by_stage() {
    let model = model();
    for demo in held_out()
        .into_iter()
        .filter(|d| d.kind != TaskKind::Batches)
    {
        let samples = demo.demonstration.samples();
        let mut online = OnlineRecognizer::new(Arc::clone(&model));
        let mut finalized_by_events = 0;
        let mut saw_predicting = false;
        for sample in samples {
            for event in online.push(sample) {
                match event {
                    OnlineEvent::Finalized { first, count } => {
                        assert_eq!(*first, finalized_by_events, "finalized in order");
                        finalized_by_events += count;
                    }
                    OnlineEvent::Predicting { .. } => saw_predicting = true,
                    OnlineEvent::Rejected { reason, .. } => panic!("rejected {reason}"),
                    _ => {}
                }
            }
            // Final segments never move; everything after them is preliminary or predicting.
            let task = online.task();
            let finals = task
                .segments
                .iter()
                .take_while(|s| s.stage == Stage::Final)
                .count();
            assert_eq!(finals, online.finalized().len());
            assert!(
                task.segments[finals..]
                    .iter()
                    .all(|s| s.stage != Stage::Final)
            );
        }
        for event in online.finish() {
            if let OnlineEvent::Finalized { count, .. } = event {
                finalized_by_events += count;
            }
        }
        assert_eq!(finalized_by_events, online.finalized().len());
        assert!(online.preliminary().is_empty());
        assert!(
            saw_predicting,
            "{}: contacts are predicted while open",
            demo.name
        );
        let online_runs = runs_of(online.finalized());
        let mut cursor = 0;
        for run in &online_runs {
            assert_eq!(run.range.start, cursor, "{}: contiguous", demo.name);
            cursor = run.range.end;
        }
        assert_eq!(cursor, samples.len());
        let offline = model.recognize(samples).unwrap();
        assert_eq!(
            online_runs, offline.combined,
            "{}: online final == offline",
            demo.name
        );
    }
}

#[test]
fn a_bad_sample_is_rejected_and_recognition_goes_on() {
    let model = model();
    let params = simulation(3, vec![TaskKind::Stamping]);
    let demo = skillseg_sim::simulate_stamping(&params, 3, None).unwrap();
    let samples = demo.demonstration.samples();
    let mut online = OnlineRecognizer::new(Arc::clone(&model));
    let mut rejected = Vec::new();
    for (i, sample) in samples.iter().enumerate() {
        if i == 300 {
            let mut nan = *sample;
            nan.force.x = f64::NAN;
            let mut back_in_time: Sample = *sample;
            back_in_time.time -= 1.0;
            for bad in [nan, back_in_time] {
                rejected.extend(online.push(&bad).iter().filter_map(|e| match e {
                    OnlineEvent::Rejected { input_index, .. } => Some(*input_index),
                    _ => None,
                }));
            }
        }
        online.push(sample);
    }
    online.finish();
    assert_eq!(rejected, vec![300, 301]);
    let clean = model.recognize(samples).unwrap();
    assert_eq!(runs_of(online.finalized()), clean.combined);
}

#[test]
fn a_saved_model_recognises_identically() {
    let model = model();
    let json = serde_json::to_string(&*model).unwrap();
    let loaded: RecognizerModel = serde_json::from_str(&json).unwrap();
    assert_eq!(&loaded, &*model);
    let params = simulation(3, vec![TaskKind::Assembly]);
    let demo = skillseg_sim::simulate_assembly(&params, 3, None).unwrap();
    let samples = demo.demonstration.samples();
    assert_eq!(
        Arc::new(loaded).recognize(samples).unwrap(),
        model.recognize(samples).unwrap()
    );
    assert!(demo.sequence().contains(&Skill::Slide));
}

#[test]
fn a_model_saved_before_the_feature_grid_and_wrench_smoothing_loads_with_their_defaults() {
    let model = model();
    let mut json = serde_json::to_value(&*model).unwrap();
    let params = json["params"].as_object_mut().unwrap();
    assert!(params.remove("feature_rate_hz").is_some());
    let symbolic = params["symbolic"].as_object_mut().unwrap();
    assert!(symbolic.remove("wrench_smoothing_s").is_some());
    let loaded: RecognizerModel = serde_json::from_value(json).unwrap();
    assert_eq!(&loaded, &*model);
}

/// Counts the true `user` runs shorter than the minimum skill length (taps) in the held-out
/// demonstrations and how many of them a recognised `user` run overlaps.
fn taps_found(model: &Arc<RecognizerModel>) -> (usize, usize, usize) {
    let min_skill_s = model.params.min_skill_s;
    let (mut taps, mut found, mut short_user_runs) = (0, 0, 0);
    for demo in held_out() {
        let times = demo.demonstration.times();
        let duration = |run: &skillseg_core::LabelRun| {
            times
                .get(run.range.end)
                .copied()
                .unwrap_or(times[run.range.end - 1])
                - times[run.range.start]
        };
        let recognised = model.recognize(demo.demonstration.samples()).unwrap();
        let predicted: Vec<_> = recognised
            .combined
            .iter()
            .filter(|run| run.label == Skill::User)
            .collect();
        short_user_runs += predicted
            .iter()
            .filter(|run| duration(run) < min_skill_s)
            .count();
        for tap in label_runs(demo.demonstration.labels().unwrap())
            .into_iter()
            .filter(|run| run.label == Skill::User && duration(run) < min_skill_s)
        {
            taps += 1;
            let overlaps = |run: &&&skillseg_core::LabelRun| {
                run.range.start < tap.range.end && tap.range.start < run.range.end
            };
            found += usize::from(predicted.iter().any(|run| overlaps(&run)));
        }
    }
    (taps, found, short_user_runs)
}

#[test]
fn a_tap_the_force_witnesses_stays_a_user_skill_however_brief() {
    let model = model();
    let (taps, found, _) = taps_found(&model);
    let mut paper_folding = (*model).clone();
    if let skillseg_recognize::SearchMode::Exact {
        keep_witnessed_touches,
        ..
    } = &mut paper_folding.params.mode
    {
        *keep_witnessed_touches = false;
    }
    let (_, found_folding, short_folding) = taps_found(&Arc::new(paper_folding));
    assert!(taps >= 3, "the held-out teacher taps {taps} times");
    assert!(
        2 * found >= taps,
        "{found} of {taps} taps recognised as user"
    );
    assert_eq!(short_folding, 0, "folding keeps no short run");
    assert!(
        found_folding < found,
        "folding finds {found_folding} taps, keeping {found}"
    );
}
