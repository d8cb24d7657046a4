//! The skill parameters the page lets the teacher change (paper §4.6: "parameters the user
//! changes in a GUI without demonstrating again", e.g. the pressing force), and the skills a
//! segment may be exchanged for.
//!
//! Only the numbers the simulated robot's executor (`skillseg-exec`) carries out are offered:
//! changing any other one would change nothing the teacher could see run. Values are stored in
//! the units of `TASK_FORMAT.md` (N, s, m); [`EditableParameter::scale`] is what the page
//! multiplies by to show them in [`EditableParameter::unit`].

use crate::edit::EditError;
use serde::Serialize;
use skillseg_core::Skill;
use skillseg_skills::SkillSpec;

/// A number of a skill's parameters that can be edited.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct EditableParameter {
    /// The skill whose parameters hold it.
    pub skill: Skill,
    /// Its field in the skill's parameters (`parameters.specific` of `TASK_FORMAT.md`).
    pub name: &'static str,
    /// What it does, for people.
    pub meaning: &'static str,
    /// The unit the page shows it in.
    pub unit: &'static str,
    /// Shown value per stored value (1000 for metres shown in mm).
    pub scale: f64,
    /// Smallest value accepted, stored units.
    pub min: f64,
    /// Largest value accepted, stored units.
    pub max: f64,
}

/// Forces below this cannot be told from the contact threshold of the executor (1 N), N.
const MIN_FORCE: f64 = 1.0;
/// Largest contact force offered: above what a teacher presses and the simulated parts bear, N.
const MAX_FORCE: f64 = 100.0;

/// Every editable parameter.
pub const EDITABLE: &[EditableParameter] = &[
    EditableParameter {
        skill: Skill::Press,
        name: "target_force",
        meaning: "force the press ramps to and holds",
        unit: "N",
        scale: 1.0,
        min: MIN_FORCE,
        max: MAX_FORCE,
    },
    EditableParameter {
        skill: Skill::Press,
        name: "dwell_time",
        meaning: "time the force is held",
        unit: "s",
        scale: 1.0,
        min: 0.0,
        max: 10.0,
    },
    EditableParameter {
        skill: Skill::Slide,
        name: "normal_force",
        meaning: "force into the surface while sliding",
        unit: "N",
        scale: 1.0,
        min: MIN_FORCE,
        max: MAX_FORCE,
    },
    EditableParameter {
        skill: Skill::PegInHole,
        name: "insertion_force",
        meaning: "force along the insertion axis",
        unit: "N",
        scale: 1.0,
        min: MIN_FORCE,
        max: MAX_FORCE,
    },
    EditableParameter {
        skill: Skill::PegInHole,
        name: "depth",
        meaning: "how deep to insert",
        unit: "mm",
        scale: 1000.0,
        min: 0.001,
        max: 0.1,
    },
    EditableParameter {
        skill: Skill::PegInHole,
        name: "search_amplitude",
        meaning: "radius of the search around the axis",
        unit: "mm",
        scale: 1000.0,
        min: 0.0,
        max: 0.02,
    },
    EditableParameter {
        skill: Skill::OpenGripper,
        name: "width",
        meaning: "finger opening to open to",
        unit: "mm",
        scale: 1000.0,
        min: 0.0,
        max: 0.1,
    },
];

/// Skills that may stand in for each other: the force-controlled contact skills. They share
/// the symbolic conditions (contact before and after, the gripper unchanged) and each can be
/// parameterised from any contact segment's samples, so a slide can be carried out as a
/// contour or a press. Gripper skills and moves have no such partner: a pick cannot become a
/// close on nothing without a different scene.
pub const EXCHANGEABLE: &[Skill] = &[Skill::Press, Skill::Slide, Skill::Contour, Skill::PegInHole];

/// The editable parameter `name` of `skill`, if there is one.
pub fn editable(skill: Skill, name: &str) -> Option<&'static EditableParameter> {
    EDITABLE
        .iter()
        .find(|parameter| parameter.skill == skill && parameter.name == name)
}

/// The editable parameters of `skill`.
pub fn editable_of(skill: Skill) -> impl Iterator<Item = &'static EditableParameter> {
    EDITABLE
        .iter()
        .filter(move |parameter| parameter.skill == skill)
}

/// Whether a segment of skill `from` may be exchanged for `to`.
pub fn exchangeable(from: Skill, to: Skill) -> bool {
    from != to && EXCHANGEABLE.contains(&from) && EXCHANGEABLE.contains(&to)
}

/// The value of the number `name` in `spec`, if it has one.
pub fn value(spec: &SkillSpec, name: &str) -> Option<f64> {
    serde_json::to_value(spec).ok()?.get(name)?.as_f64()
}

/// `spec` with its editable parameter `name` set to `value`, checked against the parameter's
/// range. Goes through the parameters' JSON form, the one `TASK_FORMAT.md` documents, so that
/// the names the page sends are the names of the file.
pub fn set(spec: &SkillSpec, name: &str, value: f64) -> Result<SkillSpec, EditError> {
    let skill = spec.skill();
    let parameter = editable(skill, name).ok_or_else(|| EditError::NotEditable {
        skill,
        name: name.to_owned(),
    })?;
    if !(value.is_finite() && (parameter.min..=parameter.max).contains(&value)) {
        return Err(EditError::OutOfRange {
            name: name.to_owned(),
            value: value * parameter.scale,
            min: parameter.min * parameter.scale,
            max: parameter.max * parameter.scale,
            unit: parameter.unit,
        });
    }
    let mut json =
        serde_json::to_value(spec).map_err(|err| EditError::Parameters(err.to_string()))?;
    match json.get_mut(name) {
        Some(field) if field.is_number() => *field = value.into(),
        _ => {
            return Err(EditError::Parameters(format!(
                "the {} parameters have no number {name}",
                skill.name()
            )));
        }
    }
    serde_json::from_value(json).map_err(|err| EditError::Parameters(err.to_string()))
}

/// An editable parameter of one segment, as the page shows it.
#[derive(Clone, Debug, Serialize)]
pub struct ParameterView {
    /// Which parameter (its unit, range and meaning).
    #[serde(flatten)]
    pub parameter: EditableParameter,
    /// Its value now, stored units.
    pub value: f64,
    /// The value extracted from the demonstration, if an edit changed it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub original: Option<f64>,
}

/// The editable parameters of `spec` with their values; `original` gives the demonstrated
/// value of each parameter edits have set (by name).
pub fn views(spec: &SkillSpec, original: impl Fn(&str) -> Option<f64>) -> Vec<ParameterView> {
    editable_of(spec.skill())
        .filter_map(|parameter| {
            let value = value(spec, parameter.name)?;
            let original = original(parameter.name).filter(|&before| before != value);
            Some(ParameterView {
                parameter: *parameter,
                value,
                original,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_skills::PressParams;

    fn press(target_force: f64) -> SkillSpec {
        SkillSpec::Press(PressParams {
            contact_point: [0.4, 0.0, 0.1],
            force_direction: [0.0, 0.0, -1.0],
            target_force,
            dwell_time: 0.5,
        })
    }

    #[test]
    fn every_editable_parameter_is_a_number_of_its_skill() {
        use skillseg_core::nalgebra::{Quaternion, Vector3};
        let samples: Vec<_> = (0..10)
            .map(|i| skillseg_core::Sample {
                time: i as f64 * 0.1,
                position: Vector3::new(0.4, 0.0, 0.1 - 0.001 * i as f64),
                orientation: Quaternion::new(0.0, 1.0, 0.0, 0.0),
                force: Vector3::new(0.0, 0.0, i as f64),
                torque: Vector3::zeros(),
                gripper_width: 0.05,
                gripper_state: skillseg_core::GripperState::NoObject,
            })
            .collect();
        for parameter in EDITABLE {
            let spec = skillseg_skills::extract(parameter.skill, &samples, None).unwrap();
            assert!(
                value(&spec, parameter.name).is_some(),
                "{} has no {}",
                parameter.skill.name(),
                parameter.name
            );
            let changed = set(&spec, parameter.name, parameter.max).unwrap();
            assert_eq!(value(&changed, parameter.name), Some(parameter.max));
        }
    }

    #[test]
    fn set_checks_name_and_range() {
        let spec = press(12.0);
        let changed = set(&spec, "target_force", 30.0).unwrap();
        assert_eq!(changed, press(30.0));
        assert!(matches!(
            set(&spec, "contact_point", 1.0),
            Err(EditError::NotEditable { .. })
        ));
        let too_much = set(&spec, "target_force", 500.0).unwrap_err();
        assert_eq!(
            too_much.to_string(),
            "target_force 500 N is outside 1-100 N"
        );
        assert!(set(&spec, "target_force", f64::NAN).is_err());
    }

    #[test]
    fn views_mark_only_values_that_differ_from_the_original() {
        let spec = press(30.0);
        let views = views(&spec, |name| (name == "target_force").then_some(12.0));
        assert_eq!(views.len(), 2);
        assert_eq!(views[0].parameter.name, "target_force");
        assert_eq!((views[0].value, views[0].original), (30.0, Some(12.0)));
        assert_eq!(views[1].original, None);
        let back = super::views(&press(12.0), |_| Some(12.0));
        assert_eq!(back[0].original, None, "set back to what was demonstrated");
    }

    #[test]
    fn only_contact_skills_are_exchanged() {
        assert!(exchangeable(Skill::Slide, Skill::Contour));
        assert!(exchangeable(Skill::Slide, Skill::Press));
        assert!(!exchangeable(Skill::Slide, Skill::Slide));
        assert!(!exchangeable(Skill::Pick, Skill::CloseGripper));
        assert!(!exchangeable(Skill::Move, Skill::Press));
    }
}
