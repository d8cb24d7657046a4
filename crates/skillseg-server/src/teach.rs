//! A corrected session as labelled demonstrations, which `skillseg adapt` and the page's adapt
//! action learn from: the teacher's corrections are the ground truth the model did not have.

use crate::models::{LoadedModel, Models};
use crate::session::{Session, SessionError, default_models_directory};
use skillseg_core::{DemoMeta, Demonstration, Skill};
use skillseg_recognize::{AddedDemonstration, RecognizerModel};
use skillseg_report::adaptation::Teaching;
use std::path::Path;
use std::sync::Arc;

impl Session {
    /// Every part of the recordings that the edited program covers, labelled with the skills
    /// the demonstration shows there (a relabel corrects them; an exchange changes only what
    /// the program carries out, so it teaches nothing). A span no final segment covers (deleted, replaced by another take, or
    /// never finished) is no ground truth, so it splits its take: each demonstration returned
    /// is one contiguous labelled stretch of one take, named `SESSION/take-T[.P]`.
    pub fn labelled_demonstrations(&self) -> Vec<Demonstration> {
        let mut labels: Vec<Vec<Option<Skill>>> = self
            .takes
            .iter()
            .map(|take| vec![None; take.samples.len()])
            .collect();
        for entry in self.edited() {
            if let Some(take) = labels.get_mut(entry.take) {
                let end = entry.segment.end_index.min(take.len());
                let start = entry.segment.start_index.min(end);
                take[start..end].fill(Some(entry.demonstrated));
            }
        }
        let mut demos = Vec::new();
        for (index, (take, labels)) in self.takes.iter().zip(&labels).enumerate() {
            let mut parts = Vec::new();
            let mut start = 0;
            while start < labels.len() {
                if labels[start].is_none() {
                    start += 1;
                    continue;
                }
                let end = labels[start..]
                    .iter()
                    .position(Option::is_none)
                    .map_or(labels.len(), |length| start + length);
                parts.push(start..end);
                start = end;
            }
            let numbered = parts.len() > 1;
            for (part, range) in parts.into_iter().enumerate() {
                let source = if numbered {
                    format!("{}/take-{index}.{part}", self.id)
                } else {
                    format!("{}/take-{index}", self.id)
                };
                let meta = DemoMeta {
                    source,
                    nominal_rate_hz: None,
                };
                let samples = take.samples[range.clone()].to_vec();
                let labels = labels[range].iter().flatten().copied().collect();
                // The samples were accepted into the take in strictly increasing time, so
                // every part is a valid demonstration.
                if let Ok(demo) = Demonstration::new(meta, samples, Some(labels)) {
                    demos.push(demo);
                }
            }
        }
        demos
    }
}

impl Session {
    /// [`Session::labelled_demonstrations`] with their lineage entries: each is hashed as
    /// the labelled CSV v1 it amounts to.
    pub fn teaching(&self) -> Vec<Teaching> {
        self.labelled_demonstrations()
            .into_iter()
            .filter_map(|demonstration| {
                // Writing to memory fails only for samples CSV cannot hold; such a stretch
                // could not be named in the lineage, so it is left out.
                let csv = skillseg_io::write_csv(Vec::new(), &demonstration).ok()?;
                Some(Teaching {
                    added: AddedDemonstration {
                        file: demonstration.meta.source.clone(),
                        samples: demonstration.len(),
                        sha256: skillseg_io::sha256_hex(&csv),
                    },
                    demonstration,
                })
            })
            .collect()
    }
}

/// The session saved in `directory` as teaching for an adaptation (see [`Session::teaching`]).
/// A take whose recording was cut off is recognised with the session's model from the models
/// directory beside it (the server's default), else with `model`.
pub fn teaching(
    directory: &Path,
    model: &Arc<RecognizerModel>,
) -> Result<Vec<Teaching>, SessionError> {
    let sessions = directory.parent().unwrap_or(Path::new("."));
    let models = Models::new(
        default_models_directory(sessions),
        LoadedModel::untracked(Arc::clone(model)),
    );
    Ok(Session::load(directory, &models)?.0.teaching())
}

/// Whether `directory` holds a saved session.
pub fn is_session_directory(directory: &Path) -> bool {
    directory.join(crate::session::SESSION_FILE).is_file()
}

#[cfg(test)]
mod tests {
    use crate::session::{EditRequest, Session, Take};
    use skillseg_core::{Skill, label_runs};
    use skillseg_recognize::task::task_segments;
    use skillseg_recognize::{Stage, TaskProgram};
    use skillseg_sim::{SimParams, TaskKind};

    /// A session whose one take is a simulated stamping demonstration, "recognised" as its
    /// ground truth, and that ground truth.
    fn session() -> (Session, Vec<Skill>) {
        let params = SimParams {
            users: 1,
            seed: 7,
            rate_hz: 50.0,
            kinds: vec![TaskKind::Stamping],
            ..SimParams::default()
        };
        let demo = skillseg_sim::simulate_stamping(&params, 1, None).unwrap();
        let (_, samples, labels) = demo.demonstration.into_parts();
        let labels = labels.unwrap();
        let end = samples.last().unwrap().time + 0.02;
        let mut take = Take::new("simulated stamping".into());
        take.task = TaskProgram {
            segments: task_segments(&label_runs(&labels), &samples, end, Stage::Final),
            ..TaskProgram::default()
        };
        take.samples = samples;
        take.finished = true;
        let session = Session {
            id: "teach".into(),
            name: "teach".into(),
            created: 0,
            takes: vec![take],
            done: Vec::new(),
            undone: Vec::new(),
            pending_replace: None,
            live_take: None,
            model: crate::models::BASE_MODEL.to_owned(),
            notice: None,
            adapt: None,
            execution: None,
        };
        (session, labels)
    }

    #[test]
    fn an_uncorrected_take_is_one_demonstration_labelled_as_recognised() {
        let (session, truth) = session();
        let demos = session.labelled_demonstrations();
        assert_eq!(demos.len(), 1);
        assert_eq!(demos[0].labels().unwrap(), truth.as_slice());
        assert_eq!(demos[0].meta.source, "teach/take-0");
    }

    #[test]
    fn a_relabel_is_the_new_ground_truth_and_a_deletion_splits_the_take() {
        let (mut session, truth) = session();
        let runs = label_runs(&truth);
        let press = runs.iter().position(|r| r.label == Skill::Press).unwrap();
        session
            .request(EditRequest::Relabel {
                position: press,
                label: Skill::Slide,
            })
            .unwrap();
        let demos = session.labelled_demonstrations();
        let relabelled = &demos[0].labels().unwrap()[runs[press].range.clone()];
        assert!(relabelled.iter().all(|&s| s == Skill::Slide));

        let deleted = press + 1;
        session
            .request(EditRequest::Delete { position: deleted })
            .unwrap();
        let demos = session.labelled_demonstrations();
        assert_eq!(demos.len(), 2, "the deleted span cuts the take in two");
        assert_eq!(demos[0].meta.source, "teach/take-0.0");
        assert_eq!(demos[0].len(), runs[deleted].range.start);
        assert_eq!(
            demos[0].len() + demos[1].len() + runs[deleted].range.len(),
            truth.len()
        );
    }

    #[test]
    fn an_exchange_or_a_parameter_edit_teaches_nothing() {
        let (mut session, truth) = session();
        let press = label_runs(&truth)
            .iter()
            .position(|r| r.label == Skill::Press)
            .unwrap();
        for request in [
            EditRequest::Exchange {
                position: press,
                skill: Skill::Contour,
            },
            EditRequest::Exchange {
                position: press,
                skill: Skill::Press,
            },
            EditRequest::SetParameter {
                position: press,
                name: "target_force".to_owned(),
                value: 30.0,
            },
        ] {
            session.request(request).unwrap();
        }
        assert_eq!(session.edited()[press].segment.label, Skill::Press);
        let demos = session.labelled_demonstrations();
        assert_eq!(demos.len(), 1);
        assert_eq!(demos[0].labels().unwrap(), truth.as_slice());
        session
            .request(EditRequest::Exchange {
                position: press,
                skill: Skill::Slide,
            })
            .unwrap();
        assert_eq!(
            session.labelled_demonstrations()[0].labels().unwrap(),
            truth.as_slice(),
            "the program slides where the teacher pressed: still a press to learn"
        );
    }
}
