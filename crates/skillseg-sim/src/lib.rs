//! A physically based, deterministic simulator of kinesthetic demonstrations: what a wrist
//! force-torque sensor and a Robotiq 2F-85 gripper record while a person guides a
//! gravity-compensated robot arm by hand, with per-sample ground-truth skill labels.
//!
//! * **Teacher**: each simulated user has a persistent [`UserStyle`] (speed, force level,
//!   smoothness, pauses, 8-12 Hz tremor, hand stiffness). The hand is a compliant spring-damper
//!   pulling the robot towards a minimum-jerk reference through via points; pressing means
//!   aiming the hand below a surface, so forces come from physics, not from a curve.
//! * **Contact**: fingertips and held objects touch signed-distance solids (boxes, tilted
//!   ramps, walls, cylinders, rounded box edges, holes with sub-millimetre clearance) through
//!   Hunt-Crossley normal forces with damping and Coulomb friction with stick-slip; the sensor
//!   sees the wrench with the lever arm of every contact point.
//! * **Sensor**: noise, slow bias drift, spikes, residual gravity compensation of the gripper,
//!   gripper inertia, and the uncompensated weight and inertia of a held object.
//! * **Ground truth**: gripper skills on the samples while the fingers move; a contact skill from
//!   the first to the last sample of physical contact of its interaction; `move` elsewhere.
//! * **Setup families** ([`SetupFamily`]): physically different robots, sensors, parts and
//!   teachers, in each of which every contact skill occurs, so that a model can be tested on a
//!   family it was not trained on. `bench` is the simulator above, bit for bit. `precision`:
//!   small light parts, pegs with 0.3-1 mm clearance inserted with 3-10 N, light presses, a
//!   stiff low-noise sensor. `snap`: snap fits whose catch gives way at 27-38 N after several
//!   pushes along the part with easing off and re-grasping in between (10-40 s, the part
//!   rotated into alignment under load), strong presses, heavy parts. `surface`: 5-30 s
//!   circular or back-and-forth wipes with a held sponge on flat faces (`slide`) and
//!   back-and-forth sweeps along soft curved ones (`contour`), 10-30 N, high friction.
//!   Outside the bench every recording also draws its contact stiffness and friction scales,
//!   sensor noise, bias, drift, low-pass filter and mounting rotation, and a teacher style
//!   ([`TeacherStyle`]: slow, fast, hesitant, restless or usual), all recorded in its
//!   [`SetupParams`]. [`SimParams::rate_range`] draws each recording's rate (50 Hz-1 kHz).
//!   Families rotate over each user's recordings ([`DemoSpec::new`]).
//!
//! The recorded wrench is the one the sensor flange exerts on the tool side: pressing along the
//! tool axis reads as positive `force_z`; a held object of mass `m` reads `+m·g` upwards in the
//! base frame. The crate does no I/O; progress is reported through a callback.

mod family;
#[cfg(test)]
mod family_tests;
mod geometry;
mod motion;
mod params;
mod robot;
mod scene;
mod sim;
mod skills;
mod style;
mod tasks;
#[cfg(test)]
mod tests;

/// Which revision of the simulated physics and teaching scripts this is: bumped whenever the
/// same [`SimParams`] start to give other demonstrations, so that models trained on older ones
/// (such as a cached default model) are recognised as stale.
/// Revision 2: a quarter of the freely taught slides and contours are scrubs in every family.
pub const SIMULATOR_REVISION: u32 = 2;

pub use family::{RateRange, SetupFamily, SetupParams, TeacherStyle, parse_families};
pub use params::{MAX_USERS, SimError, SimParams, TaskKind, parse_kinds};
pub use robot::{IMPEDANCE_STIFFNESS, Robot};
pub use scene::Scene;
pub use style::UserStyle;
pub use tasks::{AssemblyStrategy, StampingStrategy};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use skillseg_core::{DemoMeta, Demonstration, Skill, label_runs};
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Number of random recordings per user.
const RANDOM_PER_USER: u32 = 2;

/// The skills recorded in batches, one recording each.
const BATCH_SKILLS: [Skill; 10] = Skill::CONCRETE;

/// What one recording is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// Ten repetitions of a skill separated by free motion.
    Batch(Skill),
    /// The stamping task with a strategy.
    Stamping(StampingStrategy),
    /// The assembly task with a strategy.
    Assembly(AssemblyStrategy),
    /// The `n`-th random skill sequence of a user (from 1).
    Random(u32),
}

/// One recording to generate: who, what, and in which setup family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DemoSpec {
    /// The user, from 1.
    pub user: u32,
    /// The task.
    pub task: Task,
    /// The setup family it is recorded in.
    pub family: SetupFamily,
}

/// A stable number mixed into the seed of the family rotation.
const FAMILY_TAG: u64 = 0x000F_A411;

impl DemoSpec {
    /// The recording of `task` by `user` in the family `params` assigns to it.
    ///
    /// Families rotate over each user's recordings (the ten batches, stamping, assembly, the
    /// random sequences), shifted by one per user and by an offset drawn from the seed: with
    /// at least as many users as families, every family gets every batch skill and task kind,
    /// from different users, and every user teaches in several families.
    pub fn new(params: &SimParams, user: u32, task: Task) -> Self {
        let mut spec = DemoSpec {
            user,
            task,
            family: SetupFamily::Bench,
        };
        let n = params.families.len().max(1) as u64;
        let offset = style::derive_seed(&[params.seed, FAMILY_TAG]) % n;
        let slot = (u64::from(user.max(1) - 1) + spec.ordinal() + offset) % n;
        spec.family = params
            .families
            .get(slot as usize)
            .copied()
            .unwrap_or_default();
        spec
    }

    /// The family this recording is made in.
    pub fn family(&self) -> SetupFamily {
        self.family
    }

    /// The position of the task among a user's recordings: batches, stamping, assembly,
    /// random sequences.
    fn ordinal(&self) -> u64 {
        let batches = BATCH_SKILLS.len() as u64;
        match self.task {
            Task::Batch(_) => self.index(),
            Task::Stamping(_) => batches,
            Task::Assembly(_) => batches + 1,
            Task::Random(n) => batches + 1 + u64::from(n),
        }
    }

    /// The kind of recording.
    pub fn kind(&self) -> TaskKind {
        match self.task {
            Task::Batch(_) => TaskKind::Batches,
            Task::Stamping(_) => TaskKind::Stamping,
            Task::Assembly(_) => TaskKind::Assembly,
            Task::Random(_) => TaskKind::Random,
        }
    }

    /// File stem, e.g. `user3-stamping`, `user1-batch-press`, `user2-random-1`.
    pub fn name(&self) -> String {
        match self.task {
            Task::Batch(skill) => format!("user{}-batch-{}", self.user, skill.name()),
            Task::Stamping(_) => format!("user{}-stamping", self.user),
            Task::Assembly(_) => format!("user{}-assembly", self.user),
            Task::Random(n) => format!("user{}-random-{n}", self.user),
        }
    }

    /// The strategy name of a task recording, if any.
    pub fn strategy(&self) -> Option<&'static str> {
        match self.task {
            Task::Stamping(s) => Some(s.name()),
            Task::Assembly(s) => Some(s.name()),
            Task::Batch(_) | Task::Random(_) => None,
        }
    }

    /// A number for the task within its kind, mixed into the seed.
    fn index(&self) -> u64 {
        match self.task {
            Task::Batch(skill) => BATCH_SKILLS.iter().position(|s| *s == skill).unwrap_or(0) as u64,
            Task::Stamping(_) | Task::Assembly(_) => 0,
            Task::Random(n) => u64::from(n),
        }
    }
}

/// What the physics did at one sample: the basis of the labels, exposed for checking them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleTruth {
    /// Whether anything touched the tool (an environment contact or the person's hand).
    pub contact: bool,
    /// The scripted interaction in progress, as an index into [`SimulatedDemo::interactions`].
    pub interaction: Option<u32>,
    /// Magnitude of the summed normal contact force, N.
    pub normal_force: f32,
    /// Magnitude of the summed friction force, N.
    pub tangential_force: f32,
    /// Mass hanging in the fingers, kg.
    pub held_mass: f32,
}

/// One scripted contact interaction and where its label ended up.
#[derive(Clone, Debug, PartialEq)]
pub struct InteractionTruth {
    /// The skill performed.
    pub skill: Skill,
    /// Kinetic friction coefficient of the touched surface (0 for `user`).
    pub mu_kinetic: f64,
    /// Samples from its first to its last physical contact, if it touched anything.
    pub contact: Option<Range<usize>>,
}

/// A simulated, labelled demonstration.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulatedDemo {
    /// File stem, e.g. `user3-stamping` or `user1-batch-press`.
    pub name: String,
    /// The simulated user, from 1.
    pub user: u32,
    /// What kind of recording this is.
    pub kind: TaskKind,
    /// The task strategy (Table 3), e.g. `extra_press`.
    pub strategy: Option<String>,
    /// Samples with ground-truth labels.
    pub demonstration: Demonstration,
    /// The setup family it was recorded in.
    pub family: SetupFamily,
    /// How its teacher behaved.
    pub teacher: TeacherStyle,
    /// Its sensor and physics, as randomised (the bench reports its own draws).
    pub setup: SetupParams,
    /// Per-sample physical truth, aligned with the samples.
    pub truth: Vec<SampleTruth>,
    /// The scripted interactions.
    pub interactions: Vec<InteractionTruth>,
    /// The scene as it stood when the script started (`None` for a script that never
    /// rests, which none does).
    pub scene: Option<Scene>,
}

impl SimulatedDemo {
    /// The ground-truth skill sequence: labels with consecutive repeats collapsed.
    pub fn sequence(&self) -> Vec<Skill> {
        self.demonstration
            .labels()
            .map(|labels| label_runs(labels).into_iter().map(|r| r.label).collect())
            .unwrap_or_default()
    }
}

/// The recordings `params` asks for, in a fixed order: per kind, per user.
pub fn plan(params: &SimParams) -> Result<Vec<DemoSpec>, SimError> {
    params.check()?;
    let mut specs = Vec::new();
    for &kind in &params.kinds {
        for user in 1..=params.users {
            match kind {
                TaskKind::Batches => specs.extend(
                    BATCH_SKILLS
                        .iter()
                        .map(|&skill| DemoSpec::new(params, user, Task::Batch(skill))),
                ),
                TaskKind::Stamping => specs.push(DemoSpec::new(
                    params,
                    user,
                    Task::Stamping(StampingStrategy::for_user(user)),
                )),
                TaskKind::Assembly => specs.push(DemoSpec::new(
                    params,
                    user,
                    Task::Assembly(AssemblyStrategy::for_user(user)),
                )),
                TaskKind::Random => specs.extend(
                    (1..=RANDOM_PER_USER).map(|n| DemoSpec::new(params, user, Task::Random(n))),
                ),
            }
        }
    }
    Ok(specs)
}

/// Simulates one recording. Deterministic: the result depends only on `params.seed`, the
/// rate settings and `spec` (including its family).
pub fn simulate_spec(params: &SimParams, spec: &DemoSpec) -> Result<SimulatedDemo, SimError> {
    params.check()?;
    params.check_user(spec.user)?;
    let kind = spec.kind();
    let seed_parts = [
        params.seed,
        u64::from(spec.user),
        kind.seed_tag(),
        spec.index(),
    ];
    let seed = style::derive_seed(&seed_parts);
    let user_style = UserStyle::draw(params.seed, spec.user);
    let setup = family::Setup::draw(
        spec.family,
        &user_style,
        params.rate_hz,
        params.rate_range,
        &seed_parts,
    );
    let (start, rotation) = tasks::start_pose();
    let mut world = sim::Sim::new(seed, setup.style.clone(), setup.rate_hz, start, rotation);
    world.configure(&setup);
    let setup_params = world.setup_params(&setup);
    match spec.task {
        Task::Batch(skill) => tasks::batch(&mut world, skill),
        Task::Stamping(strategy) => tasks::stamping(&mut world, strategy),
        Task::Assembly(strategy) => tasks::assembly(&mut world, strategy),
        Task::Random(_) => tasks::random(&mut world),
    }
    let scene = world.scene.take();
    let recording = world.finish();
    let truth: Vec<SampleTruth> = recording
        .info
        .iter()
        .map(|i| SampleTruth {
            contact: i.contact,
            interaction: i.interaction,
            normal_force: i.normal_force,
            tangential_force: i.tangential_force,
            held_mass: i.held_mass,
        })
        .collect();
    let interactions = recording
        .interactions
        .iter()
        .enumerate()
        .map(|(id, record)| {
            let mut hits = truth
                .iter()
                .enumerate()
                .filter(|(_, t)| t.contact && t.interaction == Some(id as u32))
                .map(|(i, _)| i);
            let first = hits.next();
            let last = hits.next_back().or(first);
            InteractionTruth {
                skill: record.skill,
                mu_kinetic: record.mu_kinetic,
                contact: first.zip(last).map(|(a, b)| a..b + 1),
            }
        })
        .collect();
    let name = spec.name();
    let meta = DemoMeta {
        source: format!("sim:{name}/seed{}", params.seed),
        nominal_rate_hz: Some(setup.rate_hz),
    };
    // The engine writes strictly increasing, finite samples; a failure here is a bug, reported
    // as the simulator producing nothing rather than a panic.
    let demonstration = Demonstration::new(meta.clone(), recording.samples, Some(recording.labels))
        .unwrap_or_else(|_| {
            Demonstration::new(meta, Vec::new(), Some(Vec::new())).unwrap_or_default()
        });
    Ok(SimulatedDemo {
        name,
        user: spec.user,
        kind,
        strategy: spec.strategy().map(str::to_owned),
        demonstration,
        family: spec.family,
        teacher: setup.teacher,
        setup: setup_params,
        truth,
        interactions,
        scene,
    })
}

/// Simulates every recording `params` asks for, in parallel but bit-for-bit deterministic.
/// `progress(done, total)` is called after each recording (from worker threads).
///
/// Everything is held in memory (about 150 bytes per sample: some 1.6 GB for the default
/// dataset at 1 kHz); to write files as they are made, iterate [`plan`] with
/// [`simulate_spec`] instead.
pub fn simulate(
    params: &SimParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SimulatedDemo>, SimError> {
    simulate_where(params, |_| true, progress)
}

/// Simulates the recordings of [`plan`] that `keep` accepts (e.g. only some users), as
/// [`simulate`] does: each recording is the same as in the full plan.
pub fn simulate_where(
    params: &SimParams,
    keep: impl Fn(&DemoSpec) -> bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SimulatedDemo>, SimError> {
    let mut specs = plan(params)?;
    specs.retain(|spec| keep(spec));
    let total = specs.len();
    let done = AtomicUsize::new(0);
    specs
        .par_iter()
        .map(|spec| {
            let demo = simulate_spec(params, spec);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            demo
        })
        .collect()
}

/// The stamping task for one user, with that user's Table 3 strategy unless one is given, in
/// the family [`DemoSpec::new`] assigns.
pub fn simulate_stamping(
    params: &SimParams,
    user: u32,
    strategy: Option<StampingStrategy>,
) -> Result<SimulatedDemo, SimError> {
    let strategy = strategy.unwrap_or_else(|| StampingStrategy::for_user(user));
    simulate_spec(
        params,
        &DemoSpec::new(params, user, Task::Stamping(strategy)),
    )
}

/// The assembly task for one user, with that user's Table 3 strategy unless one is given, in
/// the family [`DemoSpec::new`] assigns.
pub fn simulate_assembly(
    params: &SimParams,
    user: u32,
    strategy: Option<AssemblyStrategy>,
) -> Result<SimulatedDemo, SimError> {
    let strategy = strategy.unwrap_or_else(|| AssemblyStrategy::for_user(user));
    simulate_spec(
        params,
        &DemoSpec::new(params, user, Task::Assembly(strategy)),
    )
}

/// One file of a simulated dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// File name as written, e.g. `user3-stamping.csv`.
    pub file: String,
    /// The simulated user.
    pub user: u32,
    /// The kind of recording.
    pub kind: TaskKind,
    /// The task strategy, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strategy: Option<String>,
    /// Ground-truth skill sequence.
    pub sequence: Vec<Skill>,
    /// Number of samples.
    pub samples: usize,
    /// Duration, s.
    pub duration_s: f64,
    /// The setup family (`bench` in manifests written before families existed).
    #[serde(default)]
    pub family: SetupFamily,
    /// How the teacher behaved.
    #[serde(default)]
    pub teacher: TeacherStyle,
    /// The randomised sensor and physics, including this file's sample rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setup: Option<SetupParams>,
    /// The scene the file was recorded in (absent in manifests written before scenes were),
    /// for `skillseg execute --scene`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<Scene>,
}

/// `manifest.json` of a simulated dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Master seed.
    pub seed: u64,
    /// Sampling rate, Hz (each file's own rate is in its `setup` when `rate_range` is set).
    pub rate_hz: f64,
    /// The range each file's rate was drawn from, if rates were random.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_range: Option<RateRange>,
    /// Number of users.
    pub users: u32,
    /// Kinds generated.
    pub kinds: Vec<TaskKind>,
    /// Setup families the files are spread over.
    #[serde(default)]
    pub families: Vec<SetupFamily>,
    /// One entry per file.
    pub files: Vec<ManifestEntry>,
}

impl Manifest {
    /// A manifest for `demos`, each written to the file `file_name(demo)`.
    pub fn new(
        params: &SimParams,
        demos: &[SimulatedDemo],
        file_name: impl Fn(&SimulatedDemo) -> String,
    ) -> Self {
        Manifest::from_entries(
            params,
            demos
                .iter()
                .map(|demo| ManifestEntry::new(demo, file_name(demo)))
                .collect(),
        )
    }

    /// A manifest of entries made one by one (see [`ManifestEntry::new`]), for writers that
    /// drop each recording once it is on disk.
    pub fn from_entries(params: &SimParams, files: Vec<ManifestEntry>) -> Self {
        Manifest {
            seed: params.seed,
            rate_hz: params.rate_hz,
            rate_range: params.rate_range,
            users: params.users,
            kinds: params.kinds.clone(),
            families: params.families.clone(),
            files,
        }
    }
}

/// Why a manifest gives no scene for a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SceneLookupError {
    /// The manifest lists no file of that name.
    NoEntry(String),
    /// The file's entry was written before scenes were recorded.
    NoScene(String),
}

impl std::fmt::Display for SceneLookupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SceneLookupError::NoEntry(file) => write!(f, "no entry for {file}"),
            SceneLookupError::NoScene(file) => write!(
                f,
                "the entry for {file} has no scene (written before scenes were recorded); \
                 simulate it again"
            ),
        }
    }
}

impl std::error::Error for SceneLookupError {}

impl Manifest {
    /// The scene and setup the file named `file` (as in [`ManifestEntry::file`]) was recorded
    /// in, to set the same world up again for executing its program.
    pub fn scene_of(&self, file: &str) -> Result<(&Scene, &SetupParams), SceneLookupError> {
        let entry = self
            .files
            .iter()
            .find(|entry| entry.file == file)
            .ok_or_else(|| SceneLookupError::NoEntry(file.to_owned()))?;
        match (&entry.scene, &entry.setup) {
            (Some(scene), Some(setup)) => Ok((scene, setup)),
            _ => Err(SceneLookupError::NoScene(file.to_owned())),
        }
    }
}

impl ManifestEntry {
    /// The entry of one recording written to `file`.
    pub fn new(demo: &SimulatedDemo, file: String) -> Self {
        ManifestEntry {
            file,
            user: demo.user,
            kind: demo.kind,
            strategy: demo.strategy.clone(),
            sequence: demo.sequence(),
            samples: demo.demonstration.len(),
            duration_s: demo.demonstration.end_time()
                - demo.demonstration.samples().first().map_or(0.0, |s| s.time),
            family: demo.family,
            teacher: demo.teacher,
            setup: Some(demo.setup.clone()),
            scene: demo.scene.clone(),
        }
    }
}
