//! The physical signature of every setup family, its labels, determinism and rate
//! randomisation.

use crate::tests::check_conventions;
use crate::{
    DemoSpec, Manifest, RateRange, SetupFamily, SimParams, SimulatedDemo, Task, TaskKind, plan,
    simulate, simulate_spec,
};
use skillseg_core::{Skill, label_runs};
use std::collections::BTreeSet;
use std::ops::Range;
use std::sync::OnceLock;

const CONTACT_SKILLS: [Skill; 5] = [
    Skill::Press,
    Skill::Slide,
    Skill::Contour,
    Skill::PegInHole,
    Skill::User,
];

fn params() -> SimParams {
    SimParams {
        users: 2,
        seed: 7,
        families: SetupFamily::ALL.to_vec(),
        ..SimParams::default()
    }
}

/// The contact-skill batches of users 1 and 2 in every family outside the bench, simulated
/// once for all tests.
fn family_batches() -> &'static [SimulatedDemo] {
    static DEMOS: OnceLock<Vec<SimulatedDemo>> = OnceLock::new();
    DEMOS.get_or_init(|| {
        use rayon::prelude::*;
        let params = params();
        let specs: Vec<DemoSpec> = [
            SetupFamily::Precision,
            SetupFamily::Snap,
            SetupFamily::Surface,
        ]
        .into_iter()
        .flat_map(|family| {
            CONTACT_SKILLS.into_iter().flat_map(move |skill| {
                (1..=2).map(move |user| DemoSpec {
                    user,
                    task: Task::Batch(skill),
                    family,
                })
            })
        })
        .collect();
        specs
            .par_iter()
            .map(|spec| simulate_spec(&params, spec).expect("valid parameters"))
            .collect()
    })
}

/// The labelled runs of `skill` in the batches of `skill` in `family`, with their demo.
fn runs(family: SetupFamily, skill: Skill) -> Vec<(&'static SimulatedDemo, Range<usize>)> {
    let name = format!("-batch-{}", skill.name());
    family_batches()
        .iter()
        .filter(|demo| demo.family == family && demo.name.ends_with(&name))
        .flat_map(|demo| {
            let labels = demo.demonstration.labels().unwrap_or_default();
            label_runs(labels)
                .into_iter()
                .filter(|run| run.label == skill)
                .map(move |run| (demo, run.range))
        })
        .collect()
}

fn duration(demo: &SimulatedDemo, range: &Range<usize>) -> f64 {
    let samples = demo.demonstration.samples();
    samples[range.end - 1].time - samples[range.start].time
}

fn peak_force(demo: &SimulatedDemo, range: &Range<usize>) -> f64 {
    demo.demonstration.samples()[range.clone()]
        .iter()
        .map(|s| s.force.norm())
        .fold(0.0, f64::max)
}

#[test]
fn every_family_batch_repeats_its_skill_ten_times_and_follows_the_conventions() {
    for demo in family_batches() {
        check_conventions(demo);
        let skill: Skill = demo
            .name
            .rsplit("-batch-")
            .next()
            .and_then(|s| s.parse().ok())
            .expect("batch names end in a skill");
        let repetitions = demo.sequence().iter().filter(|s| **s == skill).count();
        assert_eq!(repetitions, 10, "{} ({})", demo.name, demo.family);
    }
}

#[test]
fn snap_insertions_are_long_regrasped_and_snap_at_25_to_50_n() {
    let runs = runs(SetupFamily::Snap, Skill::PegInHole);
    assert_eq!(runs.len(), 20);
    let mut peaks = Vec::new();
    for (demo, range) in runs {
        let seconds = duration(demo, &range);
        let peak = peak_force(demo, &range);
        assert!(
            seconds >= 10.0,
            "{}: insertion of {seconds:.1} s",
            demo.name
        );
        peaks.push(peak);
        // Re-grasping: the push force falls well below its level and rises again.
        let forces: Vec<f64> = demo.demonstration.samples()[range]
            .iter()
            .map(|s| s.force.norm())
            .collect();
        let (high, low) = (0.35 * peak, 0.2 * peak);
        let first_high = forces.iter().position(|f| *f > high).expect("a push");
        let dip = forces[first_high..]
            .iter()
            .position(|f| *f < low)
            .map(|i| first_high + i)
            .unwrap_or_else(|| panic!("{}: no easing off", demo.name));
        assert!(
            forces[dip..].iter().any(|f| *f > high),
            "{}: no push after easing off",
            demo.name
        );
    }
    // The click as the catch gives way can spike the odd insertion a little higher.
    let within = peaks.iter().filter(|p| (25.0..=50.0).contains(*p)).count();
    assert!(within * 10 >= peaks.len() * 8, "peaks {peaks:.1?}");
    assert!(
        peaks.iter().all(|p| (20.0..=70.0).contains(p)),
        "peaks {peaks:.1?}"
    );
}

#[test]
fn precision_pegs_are_inserted_with_3_to_10_n() {
    let runs = runs(SetupFamily::Precision, Skill::PegInHole);
    assert_eq!(runs.len(), 20);
    let peaks: Vec<f64> = runs.iter().map(|(d, r)| peak_force(d, r)).collect();
    let within = peaks.iter().filter(|p| (3.0..=10.0).contains(*p)).count();
    // Landing on the stiff rim now and then spikes a little higher.
    assert!(within * 10 >= peaks.len() * 9, "peaks {peaks:.1?}");
    assert!(peaks.iter().all(|p| *p < 15.0), "peaks {peaks:.1?}");
}

#[test]
fn surface_wipes_are_long_strong_and_tangential() {
    for skill in [Skill::Slide, Skill::Contour] {
        let runs = runs(SetupFamily::Surface, skill);
        assert_eq!(runs.len(), 20, "{skill}");
        for (demo, range) in runs {
            let seconds = duration(demo, &range);
            assert!(seconds >= 5.0, "{}: {skill} of {seconds:.1} s", demo.name);
            let samples = demo.demonstration.samples();
            let travel: f64 = samples[range.clone()]
                .windows(2)
                .map(|w| (w[1].position - w[0].position).norm())
                .sum();
            assert!(
                travel > 0.1,
                "{}: {skill} travelled {travel:.2} m",
                demo.name
            );
            let truth = &demo.truth[range];
            let touching: Vec<_> = truth.iter().filter(|t| t.contact).collect();
            let mean = |f: &dyn Fn(&crate::SampleTruth) -> f32| {
                touching.iter().map(|t| f64::from(f(t))).sum::<f64>() / touching.len() as f64
            };
            let normal = mean(&|t| t.normal_force);
            let tangential = mean(&|t| t.tangential_force);
            assert!(
                (5.0..=40.0).contains(&normal),
                "{}: {skill} mean normal force {normal:.1} N",
                demo.name
            );
            assert!(
                tangential > 0.2 * normal,
                "{}: {skill} friction {tangential:.1} N under {normal:.1} N",
                demo.name
            );
        }
    }
}

/// `|net travel| / path length` of a run across the table (x-y): about 1 for one stroke, near 0
/// for a scrub that circles or strokes back and forth.
fn planar_straightness(demo: &SimulatedDemo, range: &Range<usize>) -> f64 {
    let samples = &demo.demonstration.samples()[range.clone()];
    let planar = |i: usize| samples[i].position.xy();
    let path: f64 = (1..samples.len())
        .map(|i| (planar(i) - planar(i - 1)).norm())
        .sum();
    (planar(samples.len() - 1) - planar(0)).norm() / path.max(1e-9)
}

#[test]
fn free_slides_are_sometimes_scrubbed_in_every_family() {
    for family in [SetupFamily::Precision, SetupFamily::Snap] {
        let straightness: Vec<f64> = runs(family, Skill::Slide)
            .iter()
            .map(|(demo, range)| planar_straightness(demo, range))
            .collect();
        let scrubs = straightness.iter().filter(|&&s| s < 0.5).count();
        assert!(
            scrubs >= 1 && scrubs * 2 < straightness.len(),
            "{family}: {scrubs} of {} slides scrubbed (straightness {straightness:.2?})",
            straightness.len()
        );
    }
}

#[test]
fn every_family_gets_every_task_from_several_users() {
    let params = SimParams {
        users: 6,
        ..params()
    };
    let specs = plan(&params).expect("valid parameters");
    for family in SetupFamily::ALL {
        let mine: Vec<&DemoSpec> = specs.iter().filter(|s| s.family() == family).collect();
        let kinds: BTreeSet<TaskKind> = mine.iter().map(|s| s.kind()).collect();
        assert_eq!(kinds.len(), 4, "{family}: {kinds:?}");
        let batches: BTreeSet<String> = mine
            .iter()
            .filter_map(|s| match s.task {
                Task::Batch(skill) => Some(skill.name().to_owned()),
                _ => None,
            })
            .collect();
        assert_eq!(batches.len(), 10, "{family}: {batches:?}");
        let users: BTreeSet<u32> = mine.iter().map(|s| s.user).collect();
        assert!(users.len() >= 4, "{family}: users {users:?}");
    }
    // One family asked for: everything is in it.
    let snap_only = SimParams {
        families: vec![SetupFamily::Snap],
        ..params
    };
    assert!(
        plan(&snap_only)
            .expect("valid parameters")
            .iter()
            .all(|s| s.family == SetupFamily::Snap)
    );
}

#[test]
fn tasks_in_every_family_follow_the_conventions_and_are_deterministic() {
    use rayon::prelude::*;
    let params = params();
    let specs: Vec<DemoSpec> = SetupFamily::ALL
        .into_iter()
        .flat_map(|family| {
            [
                Task::Stamping(crate::StampingStrategy::Instructed),
                Task::Assembly(crate::AssemblyStrategy::TwoSlidesCloseOntoPress),
                Task::Random(1),
            ]
            .map(|task| DemoSpec {
                user: 1,
                task,
                family,
            })
        })
        .collect();
    let demos: Vec<SimulatedDemo> = specs
        .par_iter()
        .map(|spec| simulate_spec(&params, spec).expect("valid parameters"))
        .collect();
    let mut seen = BTreeSet::new();
    for (spec, demo) in specs.iter().zip(&demos) {
        check_conventions(demo);
        assert_eq!(demo.family, spec.family);
        if let Task::Stamping(strategy) = spec.task {
            assert_eq!(demo.sequence(), strategy.expected(), "{}", spec.family);
        }
        if let Task::Assembly(strategy) = spec.task {
            assert_eq!(demo.sequence(), strategy.expected(), "{}", spec.family);
        }
        seen.insert((spec.family, demo.teacher));
    }
    // Teacher styles vary outside the bench.
    assert!(seen.len() > SetupFamily::ALL.len(), "{seen:?}");
    let again = simulate_spec(&params, &specs[8]).expect("valid parameters");
    assert_eq!(again, demos[8]);
    let other_seed = simulate_spec(
        &SimParams {
            seed: 8,
            ..params.clone()
        },
        &specs[8],
    )
    .expect("valid parameters");
    assert_ne!(other_seed.demonstration, demos[8].demonstration);
}

#[test]
fn random_rates_span_the_requested_range_and_are_recorded() {
    let range = RateRange::TYPICAL;
    let params = SimParams {
        users: 8,
        kinds: vec![TaskKind::Stamping],
        rate_range: Some(range),
        ..params()
    };
    let demos = simulate(&params, &|_, _| {}).expect("valid parameters");
    let rates: Vec<f64> = demos.iter().map(|d| d.setup.rate_hz).collect();
    for (demo, rate) in demos.iter().zip(&rates) {
        assert!((50.0..=1000.0).contains(rate), "{rate} Hz");
        let period = demo.demonstration.median_period().unwrap_or(0.0);
        assert!(
            (period * rate - 1.0).abs() < 0.1,
            "{}: period {period} s at {rate} Hz",
            demo.name
        );
        assert_eq!(demo.demonstration.meta.nominal_rate_hz, Some(*rate));
    }
    let (lowest, highest) = rates.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), r| {
        (lo.min(*r), hi.max(*r))
    });
    assert!(highest / lowest > 2.0, "rates {rates:.0?}");
    let manifest = Manifest::new(&params, &demos, |d| format!("{}.csv", d.name));
    let json = serde_json::to_string(&manifest).expect("serialisable");
    assert!(json.contains("\"family\":\"snap\""), "{json}");
    assert!(json.contains("\"teacher\":"), "{json}");
    assert!(json.contains("\"mount_yaw_rad\":"), "{json}");
    // JSON keeps floats to ~1e-15, so compare what a reader groups files by.
    let back: Manifest = serde_json::from_str(&json).expect("round trip");
    let key = |m: &Manifest| -> Vec<(String, SetupFamily, crate::TeacherStyle)> {
        m.files
            .iter()
            .map(|f| (f.file.clone(), f.family, f.teacher))
            .collect()
    };
    assert_eq!(key(&back), key(&manifest));
    let bad = SimParams {
        rate_range: Some(RateRange {
            min_hz: 10.0,
            max_hz: 100.0,
        }),
        ..params
    };
    assert!(bad.check().is_err());
}

#[test]
fn manifests_from_before_families_read_as_bench() {
    let old = r#"{"seed":1,"rate_hz":50.0,"users":1,"kinds":["stamping"],"files":[
        {"file":"user1-stamping.csv","user":1,"kind":"stamping","sequence":["move"],
         "samples":10,"duration_s":0.2}]}"#;
    let manifest: Manifest = serde_json::from_str(old).expect("old manifests still parse");
    assert_eq!(manifest.files[0].family, SetupFamily::Bench);
    assert_eq!(manifest.files[0].setup, None);
}
