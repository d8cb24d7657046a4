//! Physics and ground-truth checks on small scenes built directly on the engine, plus the
//! public task API.

use crate::geometry::{Material, Shape, Solid};
use crate::sim::{Object, ObjectShape, Recording, Sim};
use crate::skills::{self, Surface, tool_down};
use crate::style::UserStyle;
use crate::{
    SimParams, StampingStrategy, TaskKind, simulate, simulate_assembly, simulate_stamping,
};
use nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Skill, label_runs};

fn scene(seed: u64, user: u32, rate: f64, mu: f64) -> Sim {
    let mut sim = Sim::new(
        seed,
        UserStyle::draw(seed, user),
        rate,
        Vector3::new(0.45, 0.0, 0.25),
        tool_down(0.0),
    );
    sim.fixed.push(Shape {
        solid: Solid::cuboid(
            Vector3::new(0.5, 0.0, -0.025),
            UnitQuaternion::identity(),
            Vector3::new(1.2, 1.2, 0.05),
        ),
        material: Material::new(3e6, mu, 1.3),
    });
    sim.hold(0.5);
    sim
}

fn table_at(x: f64, y: f64, mu: f64) -> Surface {
    Surface {
        point: Vector3::new(x, y, 0.0),
        normal: Vector3::z(),
        mu,
    }
}

/// Samples of each labelled run of `skill`.
fn runs_of(recording: &Recording, skill: Skill) -> Vec<std::ops::Range<usize>> {
    label_runs(&recording.labels)
        .into_iter()
        .filter(|r| r.label == skill)
        .map(|r| r.range)
        .collect()
}

#[test]
fn press_peaks_stay_in_the_press_range() {
    for user in 1..=6 {
        let mut sim = scene(user as u64, user, 50.0, 0.4);
        for i in 0..3 {
            let force = skills::press_force(&mut sim);
            skills::press(
                &mut sim,
                &table_at(0.4 + 0.05 * i as f64, 0.0, 0.4),
                force,
                false,
            );
        }
        let recording = sim.finish();
        let runs = runs_of(&recording, Skill::Press);
        assert_eq!(runs.len(), 3, "user {user}");
        for run in runs {
            let peak = recording.samples[run]
                .iter()
                .map(|s| s.force.norm())
                .fold(0.0, f64::max);
            assert!(
                (5.0..=45.0).contains(&peak),
                "user {user}: press peak {peak} N"
            );
        }
    }
}

#[test]
fn slide_friction_ratio_matches_mu() {
    for (user, mu) in [(1, 0.3), (2, 0.5)] {
        let mut sim = scene(7, user, 200.0, mu);
        let surface = table_at(0.4, -0.05, mu);
        skills::slide(&mut sim, &surface, Vector3::x(), 0.12, 12.0);
        let recording = sim.finish();
        // Samples where the tool slides: in contact and moving tangentially.
        let mut ratios: Vec<f64> = Vec::new();
        let mut measured: Vec<f64> = Vec::new();
        for (i, pair) in recording.samples.windows(2).enumerate() {
            let info = recording.info[i + 1];
            let v = (pair[1].position - pair[0].position) / (pair[1].time - pair[0].time);
            if info.normal_force > 3.0 && v.xy().norm() > 0.02 {
                ratios.push(f64::from(info.tangential_force / info.normal_force));
                let f = pair[1].force_in_base();
                measured.push(f.xy().norm() / f.z.abs());
            }
        }
        assert!(
            ratios.len() > 20,
            "too few sliding samples: {}",
            ratios.len()
        );
        ratios.sort_by(f64::total_cmp);
        measured.sort_by(f64::total_cmp);
        let median = ratios[ratios.len() / 2];
        let median_measured = measured[measured.len() / 2];
        assert!(
            (median - mu).abs() < 0.05 * mu + 0.01,
            "μ {mu}: physics ratio {median}"
        );
        assert!(
            (median_measured - mu).abs() < 0.2 * mu,
            "μ {mu}: sensor ratio {median_measured}"
        );
    }
}

#[test]
fn free_motion_force_is_at_noise_level() {
    let mut sim = scene(3, 2, 50.0, 0.4);
    for target in [
        Vector3::new(0.6, 0.2, 0.3),
        Vector3::new(0.3, -0.2, 0.15),
        Vector3::new(0.5, 0.1, 0.35),
    ] {
        skills::wander_to(&mut sim, target);
        skills::pause(&mut sim);
    }
    let recording = sim.finish();
    assert!(recording.info.iter().all(|i| !i.contact));
    let mut norms: Vec<f64> = recording.samples.iter().map(|s| s.force.norm()).collect();
    norms.sort_by(f64::total_cmp);
    let median = norms[norms.len() / 2];
    let p99 = norms[norms.len() * 99 / 100];
    assert!(median < 0.4, "median |f| {median} N");
    assert!(p99 < 1.5, "99th percentile |f| {p99} N");
}

#[test]
fn held_object_adds_its_weight_in_the_base_frame() {
    let mass = 0.4;
    let mut sim = scene(5, 3, 100.0, 0.4);
    sim.objects.push(Object {
        mass,
        size: Vector3::new(0.05, 0.05, 0.04),
        shape: ObjectShape::Block,
        material: Material::new(3e6, 0.4, 1.2),
        center: Vector3::new(0.45, 0.0, 0.02),
        rotation: UnitQuaternion::identity(),
        between_fingers: false,
    });
    let before = sim_samples_force(&mut sim);
    skills::pick(&mut sim, 0);
    assert_eq!(sim.gripper_state(), GripperState::Holding);
    skills::move_to(&mut sim, Vector3::new(0.5, 0.1, 0.25), tool_down(0.6));
    let after = sim_samples_force(&mut sim);
    let added = after - before;
    let weight = mass * 9.81;
    assert!(
        (added.z - weight).abs() < 0.25,
        "added {added:?}, weight {weight}"
    );
    assert!(added.xy().norm() < 0.25, "added {added:?}");
}

/// Mean base-frame force over two seconds of holding still.
fn sim_samples_force(sim: &mut Sim) -> Vector3<f64> {
    let start = sim.recorded();
    sim.hold(2.0);
    let samples = &sim.samples()[start..];
    samples
        .iter()
        .map(|s| s.force_in_base())
        .sum::<Vector3<f64>>()
        / samples.len() as f64
}

#[test]
fn contact_forces_are_continuous_at_1khz() {
    let mut sim = scene(11, 4, 1000.0, 0.4);
    skills::press(&mut sim, &table_at(0.4, 0.0, 0.4), 30.0, false);
    skills::slide(
        &mut sim,
        &table_at(0.45, 0.1, 0.4),
        Vector3::y(),
        0.08,
        10.0,
    );
    let recording = sim.finish();
    let max_step = recording
        .info
        .windows(2)
        .map(|w| (w[1].normal_force - w[0].normal_force).abs())
        .fold(0.0, f32::max);
    // Forces ramp over tens of milliseconds at least: never more than 2 N per millisecond.
    assert!(max_step < 2.0, "normal force step {max_step} N in 1 ms");
    let peak = recording
        .info
        .iter()
        .map(|i| i.normal_force)
        .fold(0.0, f32::max);
    assert!(peak > 20.0, "the press did load the surface: {peak}");
}

/// Checks the ground-truth conventions on a labelled task demonstration.
pub(crate) fn check_conventions(demo: &crate::SimulatedDemo) {
    let samples = demo.demonstration.samples();
    let labels = demo.demonstration.labels().unwrap_or_default();
    assert_eq!(labels.len(), samples.len());
    for (i, (sample, label)) in samples.iter().zip(labels).enumerate() {
        assert_eq!(
            sample.gripper_state == GripperState::Moving,
            label.is_gripper(),
            "{}: sample {i} state {:?} label {label}",
            demo.name,
            sample.gripper_state
        );
        let q = sample.orientation.norm();
        assert!((q - 1.0).abs() < 1e-9, "quaternion norm {q}");
        if i > 0 {
            assert!(sample.time > samples[i - 1].time);
        }
    }
    for run in label_runs(labels) {
        let before = run
            .range
            .start
            .checked_sub(1)
            .map(|i| samples[i].gripper_state);
        let after = samples.get(run.range.end).map(|s| s.gripper_state);
        match run.label {
            Skill::Pick => {
                assert_eq!(before, Some(GripperState::NoObject));
                assert_eq!(after, Some(GripperState::Holding), "pick ends holding");
            }
            Skill::Place => {
                assert_eq!(before, Some(GripperState::Holding), "place starts holding");
                assert_eq!(after, Some(GripperState::NoObject));
            }
            Skill::CloseGripper | Skill::OpenGripper => {
                assert_eq!(before, Some(GripperState::NoObject));
                assert_eq!(after, Some(GripperState::NoObject));
            }
            skill if skill.is_contact() => {
                // A contact label starts and ends on contact, unless a gripper skill cut it.
                let first = run.range.start;
                let last = run.range.end - 1;
                let cut_before = first > 0 && labels[first - 1].is_gripper();
                let cut_after = labels.get(last + 1).is_some_and(|l| l.is_gripper());
                assert!(
                    cut_before || demo.truth[first].contact,
                    "{}: {skill} at {first}",
                    demo.name
                );
                assert!(
                    cut_after || demo.truth[last].contact,
                    "{}: {skill} at {last}",
                    demo.name
                );
            }
            _ => {}
        }
    }
    // Contact within an interaction carries that interaction's label (or a gripper label).
    for (i, truth) in demo.truth.iter().enumerate() {
        if let (true, Some(id)) = (truth.contact, truth.interaction) {
            let skill = demo.interactions[id as usize].skill;
            assert!(labels[i] == skill || labels[i].is_gripper(), "sample {i}");
        }
    }
}

#[test]
fn stamping_follows_table_3_and_the_label_conventions() {
    let params = SimParams::default();
    for strategy in StampingStrategy::ALL {
        let demo = simulate_stamping(&params, 1, Some(strategy)).expect("valid parameters");
        assert_eq!(demo.sequence(), strategy.expected(), "{}", strategy.name());
        check_conventions(&demo);
    }
    let instructed = simulate_stamping(&params, 1, None).expect("valid parameters");
    assert_eq!(instructed.strategy.as_deref(), Some("instructed"));
}

#[test]
fn assembly_with_press_then_place_and_close_onto_press_follows_table_3() {
    let params = SimParams::default();
    for user in [1, 3] {
        let demo = simulate_assembly(&params, user, None).expect("valid parameters");
        let strategy = crate::AssemblyStrategy::for_user(user);
        assert_eq!(demo.sequence(), strategy.expected(), "user {user}");
        check_conventions(&demo);
    }
}

#[test]
fn every_assembly_strategy_follows_table_3() {
    let params = SimParams::default();
    for strategy in crate::AssemblyStrategy::ALL {
        let demo = simulate_assembly(&params, 2, Some(strategy)).expect("valid parameters");
        assert_eq!(demo.sequence(), strategy.expected(), "{}", strategy.name());
        check_conventions(&demo);
    }
}

#[test]
fn simulation_is_deterministic_for_a_seed() {
    let params = SimParams {
        users: 2,
        kinds: vec![TaskKind::Stamping],
        ..SimParams::default()
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let a = simulate(&params, &|_, total| {
        assert_eq!(total, 2);
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .expect("valid parameters");
    assert_eq!(calls.into_inner(), 2);
    let b = simulate(&params, &|_, _| {}).expect("valid parameters");
    assert_eq!(a, b);
    assert_eq!(a[0].name, "user1-stamping");
    assert_eq!(a[1].name, "user2-stamping");
    let other = simulate_stamping(
        &SimParams {
            seed: 43,
            ..params.clone()
        },
        1,
        None,
    )
    .expect("valid parameters");
    assert_ne!(
        other.demonstration.samples()[10],
        a[0].demonstration.samples()[10]
    );
}

#[test]
fn rate_1000_records_every_millisecond() {
    let params = SimParams {
        rate_hz: 1000.0,
        ..SimParams::default()
    };
    let demo = simulate_stamping(&params, 2, None).expect("valid parameters");
    let period = demo.demonstration.median_period().unwrap_or(0.0);
    assert!((period - 0.001).abs() < 1e-4, "period {period}");
    assert_eq!(demo.sequence(), StampingStrategy::Instructed.expected());
    check_conventions(&demo);
}

#[test]
fn bad_parameters_are_errors_not_panics() {
    let bad = SimParams {
        rate_hz: 5000.0,
        ..SimParams::default()
    };
    assert!(simulate(&bad, &|_, _| {}).is_err());
    assert!(simulate_stamping(&SimParams::default(), 9, None).is_err());
}

#[test]
fn every_kind_of_one_user_follows_the_conventions() {
    let params = SimParams {
        users: 1,
        seed: 9,
        ..SimParams::default()
    };
    let demos = simulate(&params, &|_, _| {}).expect("valid parameters");
    assert_eq!(demos.len(), 14);
    for demo in &demos {
        check_conventions(demo);
        if let Some(skill) = demo.name.strip_prefix("user1-batch-") {
            let skill: Skill = skill.parse().expect("batch names end in a skill");
            if skill == Skill::Move {
                assert_eq!(demo.sequence(), vec![Skill::Move]);
                continue;
            }
            let repetitions = demo.sequence().iter().filter(|s| **s == skill).count();
            assert_eq!(repetitions, 10, "{}: {:?}", demo.name, demo.sequence());
        }
        // No place without holding: every place follows a pick.
        let sequence = demo.sequence();
        let mut holding = false;
        for skill in sequence {
            match skill {
                Skill::Pick => holding = true,
                Skill::Place => {
                    assert!(holding, "{}: place without holding", demo.name);
                    holding = false;
                }
                _ => {}
            }
        }
    }
}

#[test]
fn table_3_strategies_are_assigned_to_users_as_in_the_paper() {
    let params = SimParams::default();
    let stamping: Vec<&str> = (1..=6)
        .map(|u| StampingStrategy::for_user(u).name())
        .collect();
    assert_eq!(
        stamping,
        [
            "instructed",
            "instructed",
            "instructed",
            "extra_press",
            "instructed",
            "missing_press"
        ]
    );
    for user in 1..=6 {
        let demo = simulate_stamping(&params, user, None).expect("valid parameters");
        assert_eq!(demo.sequence(), StampingStrategy::for_user(user).expected());
        let demo = simulate_assembly(&params, user, None).expect("valid parameters");
        assert_eq!(
            demo.sequence(),
            crate::AssemblyStrategy::for_user(user).expected()
        );
    }
}

#[test]
fn manifest_lists_files_with_sequences_and_round_trips_through_json() {
    let params = SimParams {
        users: 1,
        kinds: vec![TaskKind::Stamping],
        ..SimParams::default()
    };
    let demos = simulate(&params, &|_, _| {}).expect("valid parameters");
    let manifest = crate::Manifest::new(&params, &demos, |d| format!("{}.csv", d.name));
    assert_eq!(manifest.files.len(), 1);
    let entry = &manifest.files[0];
    assert_eq!(entry.file, "user1-stamping.csv");
    assert_eq!(entry.kind, TaskKind::Stamping);
    assert_eq!(entry.strategy.as_deref(), Some("instructed"));
    assert_eq!(entry.sequence, StampingStrategy::Instructed.expected());
    assert_eq!(entry.samples, demos[0].demonstration.len());
    let json = serde_json::to_string(&manifest).expect("serialisable");
    assert!(json.contains("\"sequence\":[\"move\",\"pick\""), "{json}");
    let back: crate::Manifest = serde_json::from_str(&json).expect("round trip");
    assert_eq!(back, manifest);

    let (scene, setup) = manifest.scene_of("user1-stamping.csv").expect("recorded");
    assert_eq!(Some(scene), demos[0].scene.as_ref());
    assert_eq!(setup, &demos[0].setup);
    assert_eq!(
        manifest.scene_of("user2-stamping.csv"),
        Err(crate::SceneLookupError::NoEntry(
            "user2-stamping.csv".into()
        ))
    );
    let mut before_scenes = manifest.clone();
    before_scenes.files[0].scene = None;
    assert_eq!(
        before_scenes.scene_of("user1-stamping.csv"),
        Err(crate::SceneLookupError::NoScene(
            "user1-stamping.csv".into()
        ))
    );
}

#[test]
fn extreme_rates_still_give_the_instructed_sequence() {
    for rate in [20.0, 2000.0] {
        let params = SimParams {
            rate_hz: rate,
            ..SimParams::default()
        };
        let demo = simulate_stamping(&params, 1, None).expect("valid parameters");
        assert_eq!(
            demo.sequence(),
            StampingStrategy::Instructed.expected(),
            "{rate} Hz"
        );
        check_conventions(&demo);
    }
}

#[test]
fn strategies_parse_from_their_names() {
    for strategy in StampingStrategy::ALL {
        assert_eq!(strategy.name().parse::<StampingStrategy>(), Ok(strategy));
    }
    for strategy in crate::AssemblyStrategy::ALL {
        assert_eq!(
            strategy.name().parse::<crate::AssemblyStrategy>(),
            Ok(strategy)
        );
    }
    let err = "juggle".parse::<StampingStrategy>().unwrap_err();
    assert!(err.to_string().contains("\"juggle\""), "{err}");
}
