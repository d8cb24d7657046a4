use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A skill of the paper's taxonomy (Fig. 2).
///
/// *Logic skills* (`move` and the gripper skills) are recognised from pre- and post-conditions;
/// *classified skills* (`move` and the contact skills) by a trained classifier. `contact` is the
/// abstract skill the symbolic layer emits for any contact; it is refined into a contact skill
/// and never appears in ground truth or in a final result.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Skill {
    /// Free motion: no contact, fingers at rest.
    Move,
    /// Press the tool on a surface.
    Press,
    /// Press and slide the tool parallel to a surface.
    Slide,
    /// Follow a non-linear outer contour of an object.
    Contour,
    /// Insert one object into another.
    PegInHole,
    /// The person pushes, taps or pulls the robot itself.
    User,
    /// Close the fingers on an object (ends holding it).
    Pick,
    /// Open the fingers and release a held object.
    Place,
    /// Open the empty fingers.
    OpenGripper,
    /// Close the empty fingers.
    CloseGripper,
    /// Abstract contact skill of the symbolic layer, refined later.
    Contact,
}

impl Skill {
    /// Every concrete skill (all but the abstract `contact`), in a fixed order used for confusion
    /// matrices and reports.
    pub const CONCRETE: [Skill; 10] = [
        Skill::Move,
        Skill::Press,
        Skill::Slide,
        Skill::Contour,
        Skill::PegInHole,
        Skill::User,
        Skill::Pick,
        Skill::Place,
        Skill::OpenGripper,
        Skill::CloseGripper,
    ];

    /// Every skill: the concrete ones in [`Skill::CONCRETE`] order, then the abstract `contact`.
    pub const ALL: [Skill; 11] = [
        Skill::Move,
        Skill::Press,
        Skill::Slide,
        Skill::Contour,
        Skill::PegInHole,
        Skill::User,
        Skill::Pick,
        Skill::Place,
        Skill::OpenGripper,
        Skill::CloseGripper,
        Skill::Contact,
    ];

    /// The skills a classifier predicts (Fig. 2, bottom): `move` and the contact skills.
    pub const CLASSIFIED: [Skill; 6] = [
        Skill::Move,
        Skill::Press,
        Skill::Slide,
        Skill::Contour,
        Skill::PegInHole,
        Skill::User,
    ];

    /// The contact skills a classifier tells apart (the classified skills but `move`).
    pub const CONTACT_CLASSIFIED: [Skill; 5] = [
        Skill::Press,
        Skill::Slide,
        Skill::Contour,
        Skill::PegInHole,
        Skill::User,
    ];

    /// The gripper skills, recognised symbolically from the gripper status.
    pub const GRIPPER: [Skill; 4] = [
        Skill::Pick,
        Skill::Place,
        Skill::OpenGripper,
        Skill::CloseGripper,
    ];

    /// The name used in files and on screen, e.g. `peg_in_hole`.
    pub fn name(self) -> &'static str {
        match self {
            Skill::Move => "move",
            Skill::Press => "press",
            Skill::Slide => "slide",
            Skill::Contour => "contour",
            Skill::PegInHole => "peg_in_hole",
            Skill::User => "user",
            Skill::Pick => "pick",
            Skill::Place => "place",
            Skill::OpenGripper => "open_gripper",
            Skill::CloseGripper => "close_gripper",
            Skill::Contact => "contact",
        }
    }

    /// Whether this is one of the gripper skills.
    pub fn is_gripper(self) -> bool {
        Self::GRIPPER.contains(&self)
    }

    /// Whether this is a contact skill (a classified skill other than `move`), or the abstract
    /// `contact`.
    pub fn is_contact(self) -> bool {
        matches!(
            self,
            Skill::Press
                | Skill::Slide
                | Skill::Contour
                | Skill::PegInHole
                | Skill::User
                | Skill::Contact
        )
    }

    /// Whether a classifier predicts this skill.
    pub fn is_classified(self) -> bool {
        Self::CLASSIFIED.contains(&self)
    }
}

impl fmt::Display for Skill {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A label that names no skill.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownSkill(pub String);

impl fmt::Display for UnknownSkill {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown skill label {:?} (expected one of: move, press, slide, contour, \
             peg_in_hole, user, pick, place, open_gripper, close_gripper, contact)",
            self.0
        )
    }
}

impl std::error::Error for UnknownSkill {}

impl FromStr for Skill {
    type Err = UnknownSkill;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Skill::ALL
            .iter()
            .copied()
            .find(|skill| skill.name() == s)
            .ok_or_else(|| UnknownSkill(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_from_str_and_serde() {
        assert_eq!(Skill::ALL[..10], Skill::CONCRETE);
        for skill in &Skill::ALL {
            assert_eq!(skill.name().parse::<Skill>().unwrap(), *skill);
            let json = serde_json::to_string(skill).unwrap();
            assert_eq!(json, format!("\"{}\"", skill.name()));
        }
    }

    #[test]
    fn unknown_label_is_rejected_with_its_text() {
        let err = "wipe".parse::<Skill>().unwrap_err();
        assert!(err.to_string().contains("\"wipe\""));
    }

    #[test]
    fn families_partition_the_concrete_skills() {
        for skill in Skill::CONCRETE {
            let families = [skill.is_gripper(), skill == Skill::Move, skill.is_contact()];
            assert_eq!(families.iter().filter(|f| **f).count(), 1, "{skill}");
        }
    }
}
