//! Behaviour of training, prediction, errors, serialisation and grid search.

use std::sync::Mutex;

use skillseg_svm::{Features, GridSearch, SvmError, SvmModel, SvmParams};

/// Deterministic pseudo-random numbers in [-1, 1) without extra dependencies.
fn noise(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// `per_class` samples around each of `centres`, with uniform noise of half-width `spread`.
fn clusters(
    centres: &[[f64; 2]],
    labels: &[usize],
    per_class: usize,
    spread: f64,
) -> (Features, Vec<usize>) {
    let mut state = 42;
    let (mut rows, mut y) = (Vec::new(), Vec::new());
    for n in 0..per_class * centres.len() {
        let k = n % centres.len(); // interleaved, so class order differs from label order
        rows.push(vec![
            centres[k][0] + spread * noise(&mut state),
            centres[k][1] + spread * noise(&mut state),
        ]);
        y.push(labels[k]);
    }
    (Features::from_rows(&rows).unwrap(), y)
}

fn overlapping() -> (Features, Vec<usize>) {
    clusters(&[[0.0, 0.0], [1.0, 0.5], [0.5, 1.0]], &[2, 0, 1], 40, 1.0)
}

fn ovo_values(model: &SvmModel, x: &Features) -> Vec<f64> {
    let mut out = vec![0.0; model.n_pairs()];
    let mut ws = model.workspace();
    (0..x.n_samples())
        .flat_map(|i| {
            model
                .decision_function_ovo_with(&mut ws, x.row(i), &mut out)
                .unwrap();
            out.clone()
        })
        .collect()
}

#[test]
fn separable_problem_is_classified_exactly() {
    let (x, y) = clusters(&[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]], &[5, 9, 1], 20, 0.8);
    let model = SvmParams::new(100.0, 0.5).fit(&x, &y).unwrap();
    assert_eq!(model.classes(), &[1, 5, 9]);
    assert_eq!(model.predict_all(&x).unwrap(), y);
    assert_eq!(model.predict(&[4.1, -0.2]).unwrap(), 9);
    assert!(model.pair_stats().iter().all(|s| !s.reached_max_iterations));
}

#[test]
fn ovr_scores_are_votes_plus_bounded_confidence() {
    let (x, y) = overlapping();
    let model = SvmParams::new(10.0, 1.0).fit(&x, &y).unwrap();
    let mut ws = model.workspace();
    let mut scores = vec![0.0; 3];
    for i in 0..x.n_samples() {
        model
            .decision_function_ovr_with(&mut ws, x.row(i), &mut scores)
            .unwrap();
        let votes: f64 = scores.iter().map(|s| s.round()).sum();
        assert_eq!(votes, 3.0, "three pairs cast three votes");
        let best = (0..3)
            .max_by(|&a, &b| scores[a].total_cmp(&scores[b]))
            .unwrap();
        assert_eq!(
            model.classes()[best],
            model.predict_with(&mut ws, x.row(i)).unwrap()
        );
    }
}

#[test]
fn training_is_deterministic_across_thread_counts() {
    let (x, y) = overlapping();
    let params = SvmParams::new(100.0, 0.5);
    let a = params.fit(&x, &y).unwrap();
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = single.install(|| params.fit(&x, &y)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn tiny_cache_and_no_shrinking_give_the_same_solution() {
    let (x, y) = overlapping();
    let reference = SvmParams::new(100.0, 0.5).fit(&x, &y).unwrap();
    // 1e-4 MiB holds fewer than two columns, so the cache runs at its two-column floor.
    let tiny = SvmParams {
        cache_mb: 1e-4,
        ..SvmParams::new(100.0, 0.5)
    }
    .fit(&x, &y)
    .unwrap();
    assert_eq!(tiny.rho(), reference.rho());
    assert_eq!(ovo_values(&tiny, &x), ovo_values(&reference, &x));

    let unshrunk = SvmParams {
        shrinking: false,
        ..SvmParams::new(100.0, 0.5)
    }
    .fit(&x, &y)
    .unwrap();
    assert_eq!(
        unshrunk.predict_all(&x).unwrap(),
        reference.predict_all(&x).unwrap()
    );
    let diff = ovo_values(&unshrunk, &x)
        .iter()
        .zip(ovo_values(&reference, &x))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-2, "shrinking changes decision values by {diff}");
}

#[test]
fn iteration_limit_is_reported() {
    let (x, y) = overlapping();
    let model = SvmParams {
        max_iterations: Some(3),
        ..SvmParams::new(100.0, 0.5)
    }
    .fit(&x, &y)
    .unwrap();
    assert!(
        model
            .pair_stats()
            .iter()
            .all(|s| s.reached_max_iterations && s.iterations == 3)
    );
}

#[test]
fn class_weight_favours_the_weighted_class() {
    let (x, y) = overlapping();
    let count = |model: &SvmModel| {
        model
            .predict_all(&x)
            .unwrap()
            .iter()
            .filter(|&&l| l == 2)
            .count()
    };
    let plain = SvmParams::new(1.0, 0.5).fit(&x, &y).unwrap();
    let weighted = SvmParams {
        class_weight: vec![(2, 20.0), (77, 3.0)],
        ..SvmParams::new(1.0, 0.5)
    }
    .fit(&x, &y)
    .unwrap();
    assert!(
        count(&weighted) > count(&plain),
        "{} vs {}",
        count(&weighted),
        count(&plain)
    );
}

#[test]
fn invalid_parameters_are_rejected() {
    let (x, y) = overlapping();
    let base = SvmParams::new(1.0, 1.0);
    let cases = [
        (
            "c",
            SvmParams {
                c: 0.0,
                ..base.clone()
            },
        ),
        (
            "c",
            SvmParams {
                c: f64::NAN,
                ..base.clone()
            },
        ),
        (
            "gamma",
            SvmParams {
                gamma: -1.0,
                ..base.clone()
            },
        ),
        (
            "tolerance",
            SvmParams {
                tolerance: 0.0,
                ..base.clone()
            },
        ),
        (
            "cache_mb",
            SvmParams {
                cache_mb: f64::INFINITY,
                ..base.clone()
            },
        ),
        (
            "max_iterations",
            SvmParams {
                max_iterations: Some(0),
                ..base.clone()
            },
        ),
        (
            "class_weight",
            SvmParams {
                class_weight: vec![(0, -1.0)],
                ..base.clone()
            },
        ),
        (
            "class_weight",
            SvmParams {
                class_weight: vec![(0, 1.0), (0, 2.0)],
                ..base.clone()
            },
        ),
    ];
    for (field, params) in cases {
        match params.fit(&x, &y) {
            Err(SvmError::InvalidParameter { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: expected InvalidParameter, got {other:?}"),
        }
    }
    assert!(base.check().is_ok());
}

#[test]
fn invalid_data_is_rejected() {
    let params = SvmParams::new(1.0, 1.0);
    let empty = Features::new(Vec::new(), 3).unwrap();
    assert!(matches!(
        params.fit(&empty, &[]),
        Err(SvmError::InvalidData(_))
    ));
    assert!(matches!(
        Features::new(vec![1.0; 5], 2),
        Err(SvmError::InvalidData(_))
    ));
    assert!(matches!(
        Features::new(vec![1.0; 4], 0),
        Err(SvmError::InvalidData(_))
    ));
    assert!(matches!(
        Features::from_rows(&[vec![1.0, 2.0], vec![3.0]]),
        Err(SvmError::InvalidData(_))
    ));

    let x = Features::new(vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0], 2).unwrap();
    assert!(matches!(
        params.fit(&x, &[0, 1]),
        Err(SvmError::InvalidData(_))
    ));
    assert!(matches!(
        params.fit(&x, &[4, 4, 4]),
        Err(SvmError::InvalidData(_))
    ));

    let nan = Features::new(vec![0.0, 1.0, 2.0, f64::NAN, 4.0, 5.0], 2).unwrap();
    match params.fit(&nan, &[0, 1, 0]) {
        Err(SvmError::NonFinite {
            sample: 1,
            feature: 1,
            ..
        }) => {}
        other => panic!("expected NonFinite at sample 1, feature 1, got {other:?}"),
    }
}

#[test]
fn bad_prediction_inputs_are_errors() {
    let (x, y) = overlapping();
    let model = SvmParams::new(1.0, 1.0).fit(&x, &y).unwrap();
    assert_eq!(
        model.predict(&[1.0]),
        Err(SvmError::DimensionMismatch {
            expected: 2,
            actual: 1
        })
    );
    assert!(matches!(
        model.predict(&[1.0, f64::INFINITY]),
        Err(SvmError::NonFinite { feature: 1, .. })
    ));
    let mut short = [0.0; 2];
    assert!(matches!(
        model.decision_function_ovo(&[0.0, 0.0], &mut short),
        Err(SvmError::BufferLength { .. })
    ));
    let binary = SvmParams::new(1.0, 1.0)
        .fit(&x, &y.iter().map(|&l| l % 2).collect::<Vec<_>>())
        .unwrap();
    let mut foreign = binary.workspace();
    assert_eq!(
        model.predict_with(&mut foreign, &[0.0, 0.0]),
        Err(SvmError::ForeignWorkspace)
    );
}

#[test]
fn serde_round_trip_predicts_identically() {
    let (x, y) = overlapping();
    let model = SvmParams::new(100.0, 0.5).fit(&x, &y).unwrap();
    let json = serde_json::to_string(&model).unwrap();
    let back: SvmModel = serde_json::from_str(&json).unwrap();
    assert_eq!(back, model);
    assert_eq!(ovo_values(&back, &x), ovo_values(&model, &x));

    let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
    value["rho"].as_array_mut().unwrap().pop();
    let err = serde_json::from_value::<SvmModel>(value).unwrap_err();
    assert!(err.to_string().contains("corrupt SVM model"), "{err}");
}

#[test]
fn grid_search_is_deterministic_and_reports_progress() {
    let (x, y) = overlapping();
    let grid = GridSearch {
        c_values: vec![0.1, 10.0],
        gamma_values: vec![0.01, 1.0, 100.0],
        folds: 4,
        seed: 3,
        ..GridSearch::new(SvmParams::new(1.0, 1.0))
    };
    let calls = Mutex::new(Vec::new());
    let result = grid
        .run(&x, &y, &|done, total| {
            calls.lock().unwrap().push((done, total))
        })
        .unwrap();
    let mut calls = calls.into_inner().unwrap();
    calls.sort_unstable();
    assert_eq!(calls, (0..=24).map(|d| (d, 24)).collect::<Vec<_>>());

    assert_eq!(result.cells.len(), 6);
    assert_eq!((result.cells[1].c, result.cells[1].gamma), (0.1, 1.0));
    let max = result.cells.iter().map(|c| c.accuracy).fold(0.0, f64::max);
    assert_eq!(result.best.accuracy, max);
    assert!(
        result.best.accuracy > 0.4,
        "better than chance on three classes"
    );
    assert_eq!(grid.run(&x, &y, &|_, _| {}).unwrap(), result);

    let bad = GridSearch {
        folds: 1,
        ..grid.clone()
    };
    assert!(matches!(
        bad.run(&x, &y, &|_, _| {}),
        Err(SvmError::InvalidParameter { name: "folds", .. })
    ));
    let bad = GridSearch {
        c_values: vec![1.0, -1.0],
        ..grid
    };
    assert!(matches!(
        bad.run(&x, &y, &|_, _| {}),
        Err(SvmError::InvalidParameter { name: "c", .. })
    ));
}

#[test]
fn probabilities_are_distributions_and_deterministic() {
    let (x, y) = overlapping();
    let plain = SvmParams::new(10.0, 0.5).fit(&x, &y).unwrap();
    let mut out = vec![0.0; 3];
    assert_eq!(
        plain.predict_proba(&[0.0, 0.0], &mut out),
        Err(SvmError::NoProbability)
    );

    let params = SvmParams {
        probability: true,
        probability_seed: 11,
        ..SvmParams::new(10.0, 0.5)
    };
    let model = params.fit(&x, &y).unwrap();
    assert!(model.has_probability());
    assert_eq!(model.rho(), plain.rho(), "the SVM itself is unchanged");
    assert_eq!(model, params.fit(&x, &y).unwrap());
    let mut ws = model.workspace();
    let mut likely = 0;
    for (i, &label) in y.iter().enumerate() {
        model
            .predict_proba_with(&mut ws, x.row(i), &mut out)
            .unwrap();
        assert!(out.iter().all(|&p| (0.0..=1.0).contains(&p)));
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let best = (0..3).max_by(|&a, &b| out[a].total_cmp(&out[b])).unwrap();
        likely += usize::from(model.classes()[best] == label);
    }
    assert!(
        likely > x.n_samples() / 2,
        "most training samples get their own class as most likely"
    );

    let back: SvmModel = serde_json::from_str(&serde_json::to_string(&model).unwrap()).unwrap();
    let mut again = vec![0.0; 3];
    model.predict_proba(x.row(5), &mut out).unwrap();
    back.predict_proba(x.row(5), &mut again).unwrap();
    assert_eq!(out, again);
    assert_eq!(
        model.predict_with(&mut plain.workspace(), x.row(0)),
        Err(SvmError::ForeignWorkspace)
    );
}
