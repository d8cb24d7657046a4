//! Onset of the contact on the real HIRO snap-assembly recordings (200 Hz): `move`, then
//! `peg_in_hole` from the labelled contact onset to the end.

mod common;

use common::assert_tiles;
use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{GripperState, Sample, Skill};
use skillseg_symbolic::{SymbolicParams, recognize};
use std::path::{Path, PathBuf};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real/hiro-snap")
}

/// A minimal reader for demonstration CSV v1 with a label column (the io crate's job; this only
/// needs to read these files).
fn read(path: &Path) -> (Vec<Sample>, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "time,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z,force_x,force_y,force_z,\
             torque_x,torque_y,torque_z,gripper_width,gripper_state,label"
        )
    );
    let mut samples = Vec::new();
    let mut labels = Vec::new();
    for (number, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 17, "{}:{}", path.display(), number + 2);
        let v: Vec<f64> = fields[..16].iter().map(|f| f.parse().unwrap()).collect();
        samples.push(Sample {
            time: v[0],
            position: Vector3::new(v[1], v[2], v[3]),
            orientation: Quaternion::new(v[4], v[5], v[6], v[7]),
            force: Vector3::new(v[8], v[9], v[10]),
            torque: Vector3::new(v[11], v[12], v[13]),
            gripper_width: v[14],
            gripper_state: GripperState::from_code(v[15] as i64).unwrap(),
        });
        labels.push(fields[16].to_owned());
    }
    (samples, labels)
}

#[test]
fn contact_onset_is_within_0_2_s_of_the_label_on_every_hiro_recording() {
    let dir = data_dir();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("skipped: no HIRO recordings at {}", dir.display());
        return;
    };
    let mut paths: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    paths.sort();
    assert_eq!(paths.len(), 10);
    let params = SymbolicParams::default();
    let mut worst: f64 = 0.0;
    eprintln!("file                               labelled  threshold  refined  error");
    for path in &paths {
        let (samples, labels) = read(path);
        let onset_index = labels.iter().position(|l| l != "move").unwrap();
        assert!(labels[onset_index..].iter().all(|l| l == "peg_in_hole"));
        let onset = samples[onset_index].time;
        let threshold_crossing = samples
            .iter()
            .find(|s| {
                s.force_norm() > params.force_threshold_n
                    || s.torque_norm() > params.torque_threshold_nm
            })
            .unwrap()
            .time;
        let segments = recognize(&samples, &params).unwrap();
        assert_tiles(&segments, samples.len());
        let skills: Vec<Skill> = segments.iter().map(|s| s.skill).collect();
        assert_eq!(
            skills,
            vec![Skill::Move, Skill::Contact],
            "{}",
            path.display()
        );
        let refined = segments[1].start_time;
        let error = refined - onset;
        eprintln!(
            "{:34} {onset:8.3}  {threshold_crossing:9.3}  {refined:7.3}  {error:+.3}",
            path.file_name().unwrap().to_string_lossy()
        );
        worst = worst.max(error.abs());
    }
    eprintln!("worst |error| {worst:.3} s");
    assert!(worst <= 0.2, "worst onset error {worst} s");
}
