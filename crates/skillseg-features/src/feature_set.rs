//! Which of the computed features a classifier uses: the paper's 35, the transfer set, or any
//! union of groups (for the feature ablation).

use crate::features::{FEATURE_NAMES, PAPER_FEATURE_COUNT};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The column of `force_motion_alignment` (followed by `force_direction_spread`).
const FORCE_MOTION_ALIGNMENT: usize = PAPER_FEATURE_COUNT;

/// The column of `path_straightness` (followed by `lateral_reversal`).
const PATH_STRAIGHTNESS: usize = PAPER_FEATURE_COUNT + 2;

/// The column of `log_depth_along_force`.
const LOG_DEPTH_ALONG_FORCE: usize = PAPER_FEATURE_COUNT + 4;

/// The column of `normal_direction_spread`, added after the logarithms.
const NORMAL_DIRECTION_SPREAD: usize = 52;

/// The column of `normal_motion_share`, added after `normal_direction_spread`.
const NORMAL_MOTION_SHARE: usize = 53;

/// A group of features with one physical meaning, the unit of the feature ablation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureGroup {
    /// Spread, extremes, median and mean of `|v|` and `|ω|` (the paper's, without sums).
    Kinematics,
    /// Spread, extremes, median and mean of `|f|` and `|τ|` (the paper's, without sums).
    Wrench,
    /// The paper's `sum_values` of the four channels: they grow with duration.
    Sums,
    /// Table 1 without duration and distance: powers, force slopes, force-torque `R²`.
    Table1,
    /// The paper's raw duration and distance: they grow without bound.
    Extent,
    /// Logarithms of duration, distances, force, torque and speeds: scale enters as a shift.
    LogScale,
    /// How motion relates to the force direction: alignment, direction spread, depth along the
    /// force, whether the surface normal turns, and motion along it.
    Direction,
    /// The shape of the path: straightness and lateral reversals. They tell how a teacher
    /// moves (one stroke or a scrub, a searching wiggle or a straight push), not which contact
    /// skill it is, so the transfer set leaves them out.
    PathShape,
    /// The force profile normalised by its peak: mean and spread over peak, time of the peak.
    ForceProfile,
}

impl FeatureGroup {
    /// Every group, in column order of their first member.
    pub const ALL: [FeatureGroup; 9] = [
        FeatureGroup::Kinematics,
        FeatureGroup::Wrench,
        FeatureGroup::Sums,
        FeatureGroup::Table1,
        FeatureGroup::Extent,
        FeatureGroup::LogScale,
        FeatureGroup::Direction,
        FeatureGroup::PathShape,
        FeatureGroup::ForceProfile,
    ];

    /// The groups of the paper's 35 features.
    pub const PAPER: [FeatureGroup; 5] = [
        FeatureGroup::Kinematics,
        FeatureGroup::Wrench,
        FeatureGroup::Sums,
        FeatureGroup::Table1,
        FeatureGroup::Extent,
    ];

    /// The groups of the transfer set: nothing that grows with a skill's length unbounded, and
    /// force magnitudes only as logarithms. Leaving the raw `|f|`, `|τ|` statistics out raised
    /// leave-one-family-out C in every family (e.g. held-out snap 0.931 → 0.937, surface
    /// 0.898 → 0.926) and the real HIRO trials from 0.900 to 0.997: twelve correlated force
    /// scales otherwise outweigh the six directional descriptors in the RBF distance. The
    /// path shape stays out too (see [`FeatureGroup::PathShape`] and the crate docs).
    pub const TRANSFER: [FeatureGroup; 5] = [
        FeatureGroup::Kinematics,
        FeatureGroup::Table1,
        FeatureGroup::LogScale,
        FeatureGroup::Direction,
        FeatureGroup::ForceProfile,
    ];

    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            FeatureGroup::Kinematics => "kinematics",
            FeatureGroup::Wrench => "wrench",
            FeatureGroup::Sums => "sums",
            FeatureGroup::Table1 => "table1",
            FeatureGroup::Extent => "extent",
            FeatureGroup::LogScale => "log_scale",
            FeatureGroup::Direction => "direction",
            FeatureGroup::PathShape => "path_shape",
            FeatureGroup::ForceProfile => "force_profile",
        }
    }

    /// The columns of the group in [`FEATURE_NAMES`] order.
    pub fn columns(self) -> Vec<usize> {
        let statistics_without_sum = |first: usize| [0, 2, 3, 4, 5, 6].map(|k| first + k);
        match self {
            FeatureGroup::Kinematics => {
                [statistics_without_sum(0), statistics_without_sum(7)].concat()
            }
            FeatureGroup::Wrench => {
                [statistics_without_sum(14), statistics_without_sum(21)].concat()
            }
            FeatureGroup::Sums => vec![1, 8, 15, 22],
            FeatureGroup::Table1 => vec![28, 29, 30, 31, 34],
            FeatureGroup::Extent => vec![32, 33],
            FeatureGroup::Direction => [
                FORCE_MOTION_ALIGNMENT,
                FORCE_MOTION_ALIGNMENT + 1,
                LOG_DEPTH_ALONG_FORCE,
                NORMAL_DIRECTION_SPREAD,
                NORMAL_MOTION_SHARE,
            ]
            .to_vec(),
            FeatureGroup::PathShape => vec![PATH_STRAIGHTNESS, PATH_STRAIGHTNESS + 1],
            FeatureGroup::ForceProfile => {
                (PAPER_FEATURE_COUNT + 5..PAPER_FEATURE_COUNT + 8).collect()
            }
            FeatureGroup::LogScale => (PAPER_FEATURE_COUNT + 8..NORMAL_DIRECTION_SPREAD).collect(),
        }
    }
}

impl fmt::Display for FeatureGroup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FeatureGroup {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        FeatureGroup::ALL
            .into_iter()
            .find(|group| group.name() == s.trim())
            .ok_or_else(|| {
                let names: Vec<_> = FeatureGroup::ALL.iter().map(|g| g.name()).collect();
                format!("unknown feature group {s:?} (known: {})", names.join(", "))
            })
    }
}

/// The features a classifier sees.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureSet {
    /// The paper's 35 features, as the paper defines them.
    Paper,
    /// Features meant to carry over between robots, sensors and teachers: the paper's bounded
    /// motion statistics and Table 1 features, logarithms of what grows with length and
    /// strength, and the directional and force-profile descriptors ([`FeatureGroup::TRANSFER`]).
    Transfer,
    /// Any union of groups, for ablations.
    Groups(Vec<FeatureGroup>),
}

impl FeatureSet {
    /// The groups in the set.
    pub fn groups(&self) -> Vec<FeatureGroup> {
        match self {
            FeatureSet::Paper => FeatureGroup::PAPER.to_vec(),
            FeatureSet::Transfer => FeatureGroup::TRANSFER.to_vec(),
            FeatureSet::Groups(groups) => groups.clone(),
        }
    }

    /// The transfer set without one group: a row of the ablation.
    pub fn transfer_without(left_out: FeatureGroup) -> FeatureSet {
        FeatureSet::Groups(
            FeatureGroup::TRANSFER
                .into_iter()
                .filter(|&group| group != left_out)
                .collect(),
        )
    }

    /// The columns, ascending and without repeats, into a row of [`FEATURE_COUNT`] features.
    pub fn columns(&self) -> Vec<usize> {
        let mut columns: Vec<usize> = self
            .groups()
            .into_iter()
            .flat_map(FeatureGroup::columns)
            .collect();
        columns.sort_unstable();
        columns.dedup();
        columns
    }

    /// The names of the columns.
    pub fn names(&self) -> Vec<&'static str> {
        self.columns()
            .into_iter()
            .map(|c| FEATURE_NAMES[c])
            .collect()
    }

    /// Checks that the set selects at least one feature.
    pub fn check(&self) -> Result<(), String> {
        if self.columns().is_empty() {
            return Err("the feature set selects no features".into());
        }
        Ok(())
    }
}

impl fmt::Display for FeatureSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FeatureSet::Paper => f.write_str("paper"),
            FeatureSet::Transfer => f.write_str("transfer"),
            FeatureSet::Groups(groups) => {
                let names: Vec<_> = groups.iter().map(|g| g.name()).collect();
                f.write_str(&names.join("+"))
            }
        }
    }
}

impl FromStr for FeatureSet {
    type Err = String;

    /// `paper`, `transfer`, or groups joined by `+` or `,` (e.g. `kinematics+direction`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "paper" => Ok(FeatureSet::Paper),
            "transfer" => Ok(FeatureSet::Transfer),
            list => Ok(FeatureSet::Groups(
                list.split(['+', ','])
                    .filter(|part| !part.trim().is_empty())
                    .map(str::parse)
                    .collect::<Result<_, _>>()?,
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_partition_every_column() {
        let mut all: Vec<usize> = FeatureGroup::ALL
            .into_iter()
            .flat_map(FeatureGroup::columns)
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..crate::FEATURE_COUNT).collect::<Vec<_>>());
    }

    #[test]
    fn the_paper_set_is_the_first_35_and_the_transfer_set_has_nothing_unbounded() {
        assert_eq!(
            FeatureSet::Paper.columns(),
            (0..PAPER_FEATURE_COUNT).collect::<Vec<_>>()
        );
        let transfer = FeatureSet::Transfer.names();
        for grows in [
            "speed__sum_values",
            "force__sum_values",
            "duration",
            "distance",
        ] {
            assert!(!transfer.contains(&grows), "{grows} in the transfer set");
        }
        assert!(transfer.contains(&"log_duration"));
        assert!(transfer.contains(&"force_motion_alignment"));
        assert!(transfer.contains(&"normal_motion_share"));
        for teaching_style in ["path_straightness", "lateral_reversal"] {
            assert!(!transfer.contains(&teaching_style), "{teaching_style}");
        }
    }

    #[test]
    fn sets_parse_and_print() {
        assert_eq!("paper".parse::<FeatureSet>(), Ok(FeatureSet::Paper));
        let set: FeatureSet = "kinematics+direction".parse().unwrap();
        assert_eq!(set.to_string(), "kinematics+direction");
        assert!("kinematics+nonsense".parse::<FeatureSet>().is_err());
        assert_eq!(
            FeatureSet::transfer_without(FeatureGroup::Direction)
                .groups()
                .len(),
            4
        );
        assert!(FeatureSet::Groups(Vec::new()).check().is_err());
    }
}
