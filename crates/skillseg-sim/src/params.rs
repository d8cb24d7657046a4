use crate::family::{RateRange, SetupFamily};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// What kind of recording to generate (`--kinds`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// The paper's dataset design (§3.1): per user and skill, one recording of ten repetitions
    /// separated by free motion.
    Batches,
    /// The stamping task of the user study (§4.2.1) with the strategies of Table 3.
    Stamping,
    /// The assembly task of the user study (§4.2.2) with the strategies of Table 3.
    Assembly,
    /// Plausible random skill sequences that respect the gripper preconditions.
    Random,
}

impl TaskKind {
    /// Every kind, in the order they are generated.
    pub const ALL: [TaskKind; 4] = [
        TaskKind::Batches,
        TaskKind::Stamping,
        TaskKind::Assembly,
        TaskKind::Random,
    ];

    /// The name used on the command line and in manifests.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Batches => "batches",
            TaskKind::Stamping => "stamping",
            TaskKind::Assembly => "assembly",
            TaskKind::Random => "random",
        }
    }

    /// A stable number mixed into per-demonstration seeds.
    pub(crate) fn seed_tag(self) -> u64 {
        match self {
            TaskKind::Batches => 1,
            TaskKind::Stamping => 2,
            TaskKind::Assembly => 3,
            TaskKind::Random => 4,
        }
    }
}

impl fmt::Display for TaskKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TaskKind {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TaskKind::ALL
            .into_iter()
            .find(|kind| kind.name() == s.trim())
            .ok_or_else(|| SimError::UnknownKind(s.to_owned()))
    }
}

/// Parses a comma-separated list of kinds such as `batches,stamping` (the CLI's `--kinds`).
/// Duplicates are dropped; order follows [`TaskKind::ALL`].
pub fn parse_kinds(list: &str) -> Result<Vec<TaskKind>, SimError> {
    parse_list(list, SimError::NoKinds)
}

/// Parses a comma-separated list of names into sorted, distinct values; `empty` if none.
pub(crate) fn parse_list<T>(list: &str, empty: SimError) -> Result<Vec<T>, SimError>
where
    T: FromStr<Err = SimError> + Ord,
{
    let mut values: Vec<T> = list
        .split(',')
        .filter(|part| !part.trim().is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    if values.is_empty() {
        return Err(empty);
    }
    values.sort();
    values.dedup();
    Ok(values)
}

/// Why simulation parameters are unusable.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// `users` was zero.
    NoUsers,
    /// More users than the simulator supports.
    TooManyUsers(u32),
    /// The sampling rate is outside 20..=2000 Hz or not finite.
    Rate(f64),
    /// The list of kinds is empty.
    NoKinds,
    /// A kind name that is none of `batches, stamping, assembly, random`.
    UnknownKind(String),
    /// The list of setup families is empty.
    NoFamilies,
    /// A family name that is none of `bench, precision, snap, surface`.
    UnknownFamily(String),
    /// A random-rate range that is empty or reaches outside 20..=2000 Hz.
    RateRange(RateRange),
    /// A user number outside `1..=users`.
    UserOutOfRange {
        /// The user asked for.
        user: u32,
        /// How many users there are.
        users: u32,
    },
    /// A strategy name that the task does not know.
    UnknownStrategy {
        /// The task.
        kind: TaskKind,
        /// The name given.
        name: String,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::NoUsers => write!(f, "users must be at least 1"),
            SimError::TooManyUsers(n) => {
                write!(f, "{n} users requested; at most {MAX_USERS} are supported")
            }
            SimError::Rate(rate) => {
                write!(f, "rate {rate} Hz is outside the supported 20..=2000 Hz")
            }
            SimError::NoKinds => write!(f, "no kinds given (expected some of: {})", kind_list()),
            SimError::UnknownKind(name) => {
                write!(
                    f,
                    "unknown kind {name:?} (expected one of: {})",
                    kind_list()
                )
            }
            SimError::NoFamilies => {
                write!(f, "no families given (expected some of: {})", family_list())
            }
            SimError::UnknownFamily(name) => write!(
                f,
                "unknown family {name:?} (expected one of: {})",
                family_list()
            ),
            SimError::RateRange(range) => write!(
                f,
                "rate range {}..{} Hz is empty or outside the supported 20..=2000 Hz",
                range.min_hz, range.max_hz
            ),
            SimError::UserOutOfRange { user, users } => {
                write!(f, "user {user} is outside 1..={users}")
            }
            SimError::UnknownStrategy { kind, name } => {
                write!(f, "unknown {kind} strategy {name:?}")
            }
        }
    }
}

fn kind_list() -> String {
    TaskKind::ALL.map(TaskKind::name).join(", ")
}

fn family_list() -> String {
    SetupFamily::ALL.map(SetupFamily::name).join(", ")
}

impl std::error::Error for SimError {}

/// The largest number of users: styles and file names stay meaningful well below it, and it
/// bounds the work a typo can request.
pub const MAX_USERS: u32 = 1000;

/// What to simulate: how many teachers, which recordings, in which setups, at what rate,
/// from which seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimParams {
    /// Number of simulated teachers, numbered `1..=users`. Each has a persistent style.
    pub users: u32,
    /// Master seed; every demonstration derives its own seed from it.
    pub seed: u64,
    /// Sampling rate of the recording, Hz (20..=2000); ignored when `rate_range` is set.
    pub rate_hz: f64,
    /// Which recordings to generate.
    pub kinds: Vec<TaskKind>,
    /// The setup families the recordings are spread over (see [`crate::plan`]). The default is
    /// the bench alone, the setup of the paper's experiments; `skillseg simulate` uses all.
    #[serde(default = "bench_only")]
    pub families: Vec<SetupFamily>,
    /// If set, every recording draws its own rate log-uniformly from this range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_range: Option<RateRange>,
}

fn bench_only() -> Vec<SetupFamily> {
    vec![SetupFamily::Bench]
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            users: 6,
            seed: 42,
            rate_hz: 50.0,
            kinds: TaskKind::ALL.to_vec(),
            families: bench_only(),
            rate_range: None,
        }
    }
}

impl SimParams {
    /// Checks every value once, so that simulation itself cannot fail.
    pub fn check(&self) -> Result<(), SimError> {
        if self.users == 0 {
            return Err(SimError::NoUsers);
        }
        if self.users > MAX_USERS {
            return Err(SimError::TooManyUsers(self.users));
        }
        if !self.rate_hz.is_finite() || !(20.0..=2000.0).contains(&self.rate_hz) {
            return Err(SimError::Rate(self.rate_hz));
        }
        if self.kinds.is_empty() {
            return Err(SimError::NoKinds);
        }
        if self.families.is_empty() {
            return Err(SimError::NoFamilies);
        }
        if let Some(range) = self.rate_range {
            let supported = |rate: f64| rate.is_finite() && (20.0..=2000.0).contains(&rate);
            if !supported(range.min_hz) || !supported(range.max_hz) || range.min_hz > range.max_hz {
                return Err(SimError::RateRange(range));
            }
        }
        Ok(())
    }

    /// Checks that `user` is one of this parameter set's users.
    pub(crate) fn check_user(&self, user: u32) -> Result<(), SimError> {
        if user == 0 || user > self.users {
            return Err(SimError::UserOutOfRange {
                user,
                users: self.users,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_from_a_comma_list() {
        assert_eq!(
            parse_kinds("stamping,batches,stamping").unwrap(),
            vec![TaskKind::Batches, TaskKind::Stamping]
        );
        let err = parse_kinds("batches,dance").unwrap_err();
        assert!(err.to_string().contains("\"dance\""), "{err}");
        assert_eq!(parse_kinds(""), Err(SimError::NoKinds));
        let json = serde_json::to_string(&TaskKind::Assembly).unwrap();
        assert_eq!(json, "\"assembly\"");
    }

    #[test]
    fn check_rejects_bad_values() {
        assert!(SimParams::default().check().is_ok());
        let bad_rate = SimParams {
            rate_hz: 10.0,
            ..SimParams::default()
        };
        assert_eq!(bad_rate.check(), Err(SimError::Rate(10.0)));
        let nan_rate = SimParams {
            rate_hz: f64::NAN,
            ..SimParams::default()
        };
        assert!(nan_rate.check().is_err());
        let no_users = SimParams {
            users: 0,
            ..SimParams::default()
        };
        assert_eq!(no_users.check(), Err(SimError::NoUsers));
        let no_kinds = SimParams {
            kinds: vec![],
            ..SimParams::default()
        };
        assert_eq!(no_kinds.check(), Err(SimError::NoKinds));
        assert!(SimParams::default().check_user(7).is_err());
    }
}
