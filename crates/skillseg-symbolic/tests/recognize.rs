//! Symbolic recognition on hand-made recordings.

mod common;

use GripperState::{Holding, NoObject};
use Skill::{CloseGripper, Contact, Move, OpenGripper, Pick, Place};
use common::{Builder, assert_tiles, bump, labels, online_events, segments, segments_with};
use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Skill};
use skillseg_symbolic::{
    InputError, SymbolicEvent, SymbolicParams, SymbolicRecognizer, SymbolicSegment, recognize,
};
use std::f64::consts::PI;

const RATE: f64 = 100.0;

#[test]
fn a_press_is_one_contact_whose_lines_sit_where_the_force_leaves_and_regains_its_baseline() {
    let mut b = Builder::new(RATE).noise(0.05);
    b.free(2.0);
    let (start, end) = b.smooth_press(0.5, 1.0, 20.0);
    b.free(2.0);
    let samples = b.build();
    let segments = segments(&samples);
    assert_eq!(labels(&segments), vec![Move, Contact, Move]);
    // The raised cosine reaches the 0.75 N band 0.06 s into its rise and leaves it 0.06 s before
    // its end; the 5 N threshold alone would be 0.17 s late.
    let contact = segments[1];
    let onset_error = contact.start_time - samples[start].time;
    let end_error = contact.end_time - samples[end].time;
    assert!(
        (0.0..0.1).contains(&onset_error),
        "onset error {onset_error}"
    );
    assert!((-0.1..0.0).contains(&end_error), "end error {end_error}");
}

#[test]
fn a_torque_alone_makes_a_contact() {
    let mut b = Builder::new(RATE).noise(0.05);
    b.free(1.0);
    b.wrench(1.5, |t| {
        (Vector3::zeros(), Vector3::x() * 4.0 * bump(t, 0.3, 0.9))
    });
    b.free(1.0);
    assert_eq!(labels(&segments(b.samples())), vec![Move, Contact, Move]);
}

#[test]
fn noise_chattering_around_the_threshold_gives_one_contact() {
    let mut b = Builder::new(RATE).noise(0.05);
    b.free(1.0);
    let start = b.index();
    // Rise to 5 N with ±0.7 N of extra jitter, so |f| crosses 5 N again and again.
    let mut wobble = 0.0f64;
    b.press(3.0, |t| {
        wobble = (wobble * 7.3 + 0.37).fract();
        5.0 * bump(t, 0.3, 2.4) + 0.7 * (2.0 * wobble - 1.0) * bump(t, 0.3, 2.4)
    });
    let end = b.index();
    b.free(1.0);
    let samples = b.build();
    let crossings = samples[start..end]
        .windows(2)
        .filter(|w| (w[0].force_norm() > 5.0) != (w[1].force_norm() > 5.0))
        .count();
    assert!(
        crossings >= 20,
        "the test needs chatter: {crossings} crossings"
    );
    assert_eq!(labels(&segments(&samples)), vec![Move, Contact, Move]);
}

#[test]
fn a_single_sample_spike_starts_nothing() {
    for rate in [20.0, 100.0, 1000.0] {
        let mut b = Builder::new(rate).noise(0.05);
        b.free(1.0);
        b.press(1.0 / rate, |_| 40.0);
        b.free(1.0);
        b.wrench(1.0 / rate, |_| (Vector3::zeros(), Vector3::y() * 10.0));
        b.free(1.0);
        assert_eq!(labels(&segments(b.samples())), vec![Move], "rate {rate}");
    }
}

/// Picks an object of weight `weight` N off the table, lifts it, carries it around with
/// accelerations and a tilting wrist, sets it down and places it.
fn pick_carry_place(b: &mut Builder, weight: f64) -> [(usize, usize); 2] {
    b.free(1.0);
    let pick = b.gripper(0.8, 0.04, Holding);
    b.free(0.5); // the object still rests on the table
    b.carry(0.15, weight); // lift-off
    let mass = weight / 9.81;
    let mut carried = 0.0;
    let (mut step, period) = (0.0, 0.01);
    while carried < 4.0 {
        // Swinging motion: up to 3 m/s² horizontally and vertically, the wrist tilting by 40°.
        let phase = 2.0 * PI * 0.5 * step;
        let tilt = UnitQuaternion::from_euler_angles(0.7 * phase.sin(), 0.3 * phase.cos(), 0.0);
        b.rotate_to(tilt);
        let accel = Vector3::new(3.0 * phase.sin(), 0.0, 3.0 * (2.0 * phase).cos());
        b.wrench(period, |_| (-accel * mass, Vector3::zeros()));
        carried += period;
        step += period;
    }
    b.rotate_to(UnitQuaternion::identity());
    b.free(0.5);
    b.carry(0.2, 0.0); // set down gently: the table takes the weight
    b.free(0.3);
    let place = b.gripper(0.8, 0.085, NoObject);
    b.free(1.0);
    [pick, place]
}

#[test]
fn picking_and_carrying_a_heavy_object_fires_no_contact() {
    for weight in [0.5, 2.5, 4.9] {
        let mut b = Builder::new(RATE).noise(0.1);
        let [pick, place] = pick_carry_place(&mut b, weight);
        let samples = b.build();
        let segments = segments(&samples);
        assert_eq!(
            labels(&segments),
            vec![Move, Pick, Move, Place, Move],
            "weight {weight} N"
        );
        assert_eq!(segments[1].range(), pick.0..pick.1);
        assert_eq!(segments[3].range(), place.0..place.1);
    }
    // The recording is hard enough that, without the payload allowance, the weight and swing of
    // the heavy object alone would read as a contact.
    let mut b = Builder::new(RATE).noise(0.1);
    pick_carry_place(&mut b, 4.9);
    let no_allowance = SymbolicParams {
        max_payload_n: 0.0,
        ..SymbolicParams::default()
    };
    assert!(labels(&segments_with(b.samples(), &no_allowance)).contains(&Contact));
}

/// Free motion, a pick and lift-off of an object of `weight` N, 3 s of carrying with the wrist
/// turning about the vertical, and what `held` adds while holding it; then setting it down and
/// placing it. Returns the index range of `held`'s piece.
fn carry_heavy(b: &mut Builder, weight: f64, held: impl FnOnce(&mut Builder)) -> (usize, usize) {
    b.free(1.0);
    b.gripper(0.8, 0.04, Holding);
    b.free(0.5); // the object still rests on the table
    b.carry(0.3, weight); // lift-off
    for step in 0..30 {
        b.rotate_to(UnitQuaternion::from_euler_angles(
            0.0,
            0.0,
            0.05 * step as f64,
        ));
        b.free(0.1);
    }
    let start = b.index();
    held(b);
    let end = b.index();
    b.free(1.0);
    b.carry(0.3, 0.0); // set down: the table takes the weight
    b.free(0.3);
    b.gripper(0.8, 0.085, NoObject);
    b.free(1.0);
    (start, end)
}

#[test]
fn a_heavy_object_is_weighed_as_it_leaves_the_table() {
    let light_contact = SymbolicParams::light_contact();
    let unweighed = SymbolicParams {
        max_measured_payload_n: 0.0,
        ..light_contact.clone()
    };
    // 1.2 and 3 kg, read by a sensor mounted straight and 6° off the flange (1.2 N of a 12 N
    // weight across the vertical, turning with the wrist).
    for weight in [12.0, 30.0] {
        for tilt in [0.0, 0.1] {
            let mut b = Builder::new(RATE)
                .noise(0.1)
                .mounted_off_by(UnitQuaternion::from_euler_angles(tilt, 0.0, 0.0));
            // A press with the held object, 10 N beyond its weight.
            let press = carry_heavy(&mut b, weight, |b| {
                b.smooth_press(0.3, 0.5, weight + 10.0);
            });
            let samples = b.build();
            let segments = segments_with(&samples, &light_contact);
            let case = format!("{weight} N, tilt {tilt}");
            assert_eq!(
                labels(&segments),
                vec![Move, Pick, Move, Contact, Move, Place, Move],
                "{case}"
            );
            assert!(
                segments[3].start >= press.0 && segments[3].end <= press.1 + 10,
                "{case}: contact {:?}, press {press:?}",
                segments[3].range()
            );
            // Allowed only the fixed 5 N, the weight reads as contact from lift-off on.
            let fixed = segments_with(&samples, &unweighed);
            assert!(
                fixed
                    .iter()
                    .any(|s| s.skill == Contact && s.start + 100 < press.0 && s.end > press.0),
                "{case}: {:?}",
                labels(&fixed)
            );
        }
    }
}

#[test]
fn a_pull_on_a_weighed_object_is_contact() {
    let mut b = Builder::new(RATE).noise(0.1);
    // Once the weight has settled, a hand pulls the held object down by 8 N: the same direction
    // as more weight, but not taken for it.
    let pull = carry_heavy(&mut b, 12.0, |b| {
        b.wrench(1.0, |t| {
            (Vector3::z() * 8.0 * bump(t, 0.3, 0.4), Vector3::zeros())
        });
    });
    let samples = b.build();
    let segments = segments_with(&samples, &SymbolicParams::light_contact());
    assert_eq!(
        labels(&segments),
        vec![Move, Pick, Move, Contact, Move, Place, Move]
    );
    assert!(segments[3].start >= pull.0 && segments[3].end <= pull.1 + 10);
}

/// Free motion, a pick, lift-off of an object of `weight` N, a second of carrying, and setting it
/// down again (the table takes the weight), still held.
fn pick_lift_set_down(b: &mut Builder, weight: f64) {
    b.free(1.0);
    b.gripper(0.8, 0.04, Holding);
    b.free(0.3);
    b.carry(0.15, weight);
    b.free(1.0);
    b.carry(0.15, 0.0);
}

#[test]
fn pressing_a_held_object_is_measured_beyond_its_weight() {
    let mut b = Builder::new(RATE).noise(0.1);
    pick_lift_set_down(&mut b, 4.9);
    let (start, end) = b.smooth_press(0.4, 0.8, 12.0);
    b.free(1.0);
    let samples = b.build();
    let segments = segments(&samples);
    assert_eq!(labels(&segments), vec![Move, Pick, Move, Contact, Move]);
    let onset_error = segments[3].start_time - samples[start].time;
    let end_error = segments[3].end_time - samples[end].time;
    assert!(onset_error.abs() < 0.15, "onset error {onset_error}");
    assert!(end_error.abs() < 0.15, "end error {end_error}");
}

#[test]
fn a_press_that_ends_by_opening_the_gripper_is_contact_directly_followed_by_place() {
    let mut b = Builder::new(RATE).noise(0.1);
    pick_lift_set_down(&mut b, 2.0);
    let press_start = b.index();
    b.press(1.5, |t| 15.0 * bump(t, 0.4, 2.0));
    // Still pressing, the fingers open: the force fades as the object is let go.
    let place = b.gripper_with(0.8, 0.085, NoObject, |t| {
        -Vector3::z() * 15.0 * (1.0 - t / 0.3).max(0.0)
    });
    b.free(1.5);
    let samples = b.build();
    let segments = segments(&samples);
    assert_eq!(
        labels(&segments),
        vec![Move, Pick, Move, Contact, Place, Move]
    );
    assert_eq!(segments[3].end, place.0);
    assert_eq!(segments[4].range(), place.0..place.1);
    assert!((segments[3].start_time - samples[press_start].time).abs() < 0.1);
}

#[test]
fn empty_fingers_closing_and_opening_are_close_and_open_gripper() {
    let mut b = Builder::new(RATE).noise(0.05);
    b.free(1.0);
    let close = b.gripper(0.6, 0.0, NoObject);
    b.free(1.0);
    // Subject 5 of §4.2.2: press with the closed empty gripper.
    b.smooth_press(0.3, 0.5, 15.0);
    b.free(0.5);
    let open = b.gripper(0.6, 0.085, NoObject);
    b.free(1.0);
    let segments = segments(b.samples());
    assert_eq!(
        labels(&segments),
        vec![Move, CloseGripper, Move, Contact, Move, OpenGripper, Move]
    );
    assert_eq!(segments[1].range(), close.0..close.1);
    assert_eq!(segments[5].range(), open.0..open.1);
}

#[test]
fn a_regrasp_ends_holding_and_counts_as_pick() {
    let mut b = Builder::new(RATE).holding_tared(0.04);
    b.free(1.0);
    b.gripper(0.3, 0.045, GripperState::Holding);
    b.free(1.0);
    assert_eq!(labels(&segments(b.samples())), vec![Move, Pick, Move]);
}

#[test]
fn data_ending_while_the_fingers_move_ends_with_that_gripper_skill() {
    let mut b = Builder::new(RATE);
    b.free(1.0);
    b.gripper(0.5, 0.02, GripperState::Moving);
    let segments = segments(b.samples());
    assert_eq!(labels(&segments), vec![Move, CloseGripper]);
}

#[test]
fn releasing_an_object_the_sensor_was_tared_with_is_no_contact() {
    let mut b = Builder::new(RATE).noise(0.2).holding_tared(0.04);
    b.free(2.0);
    b.gripper(0.8, 0.085, NoObject);
    // The weight the sensor was tared with is gone: it reads 4.9 N downwards from then on, which
    // the noise would push across the threshold.
    b.set_payload(-4.9);
    b.free(2.0);
    b.smooth_press(0.3, 0.5, 15.0);
    b.free(1.0);
    let segments = segments(b.samples());
    assert_eq!(labels(&segments), vec![Move, Place, Move, Contact, Move]);
}

#[test]
fn a_slowly_rising_press_is_not_absorbed_into_the_baseline() {
    let mut b = Builder::new(RATE).noise(0.1);
    b.free(3.0);
    let start = b.index();
    // 3 s of linear rise to 10 N: the 5 N threshold is crossed 1.5 s after the onset.
    b.press(4.0, |t| {
        if t < 3.0 {
            10.0 * t / 3.0
        } else {
            10.0 * (4.0 - t)
        }
    });
    b.free(2.0);
    let samples = b.build();
    let segments = segments(&samples);
    assert_eq!(labels(&segments), vec![Move, Contact, Move]);
    let onset_error = segments[1].start_time - samples[start].time;
    // The band is 0.75 N: reached 0.23 s into the rise.
    assert!(
        (0.0..0.4).contains(&onset_error),
        "onset error {onset_error}"
    );
}

#[test]
fn slow_sensor_drift_is_tracked_and_fires_nothing() {
    let mut b = Builder::new(RATE).noise(0.1);
    // 3 N of force drift and 1 Nm of torque drift over a minute, in the sensor frame.
    b.wrench(60.0, |t| {
        (
            Vector3::new(0.03, 0.02, -0.05) * t,
            Vector3::new(0.0, 0.0, 1.0 / 60.0) * t,
        )
    });
    assert_eq!(labels(&segments(b.samples())), vec![Move]);
}

/// A 2 N press between `before` and `after` seconds of free motion with ± `noise` newtons per
/// force component.
fn light_press_in_noise(noise: f64, before: f64, after: f64) -> Vec<skillseg_core::Sample> {
    let mut b = Builder::new(RATE).noise(noise);
    b.free(before);
    b.smooth_press(0.3, 1.5, 2.0);
    b.free(after);
    b.build()
}

#[test]
fn a_quiet_recording_lowers_the_threshold_to_a_light_contact() {
    // After 15 s of quiet free motion the noise floor has brought the threshold down from 3 N
    // to its 1 N minimum.
    let samples = light_press_in_noise(0.05, 15.0, 2.0);
    let params = SymbolicParams::light_contact();
    assert!(params.noise_floor.is_some());
    assert_eq!(
        labels(&segments_with(&samples, &params)),
        vec![Move, Contact, Move]
    );
    let fixed = SymbolicParams {
        noise_floor: None,
        ..params
    };
    assert_eq!(labels(&segments_with(&samples, &fixed)), vec![Move]);
}

#[test]
fn a_light_contact_in_a_noisy_recording_keeps_below_the_threshold_as_noise_does() {
    // ±1.2 N per component: the free-motion median holds the threshold at its fixed 3 N, where
    // neither the noise nor the 2 N press reach it for the debounce time.
    let samples = light_press_in_noise(1.2, 30.0, 30.0);
    assert_eq!(
        labels(&segments_with(&samples, &SymbolicParams::light_contact())),
        vec![Move]
    );
}

#[test]
fn line_times_do_not_depend_on_the_sample_rate() {
    let lines = |rate: f64| {
        let mut b = Builder::new(rate).noise(0.05);
        b.free(1.0);
        b.smooth_press(0.5, 1.0, 20.0);
        b.free(1.0);
        let segments = segments(b.samples());
        assert_eq!(labels(&segments), vec![Move, Contact, Move]);
        (segments[1].start_time, segments[1].end_time)
    };
    let reference = lines(1000.0);
    for rate in [20.0, 50.0, 200.0] {
        let (start, end) = lines(rate);
        assert!(
            (start - reference.0).abs() <= 1.5 / rate + 0.01,
            "{rate} Hz start"
        );
        assert!(
            (end - reference.1).abs() <= 1.5 / rate + 0.01,
            "{rate} Hz end"
        );
    }
}

/// A recording with every kind of segment.
fn everything() -> Vec<skillseg_core::Sample> {
    let mut b = Builder::new(RATE).noise(0.1);
    pick_lift_set_down(&mut b, 3.0);
    b.press(1.5, |t| 15.0 * bump(t, 0.4, 2.0));
    b.gripper_with(0.8, 0.085, NoObject, |t| {
        -Vector3::z() * 15.0 * (1.0 - t / 0.3).max(0.0)
    });
    b.free(1.0);
    b.gripper(0.5, 0.0, NoObject);
    b.smooth_press(0.2, 0.4, 25.0);
    b.free(0.3);
    b.gripper(0.5, 0.085, NoObject);
    b.smooth_press(0.05, 0.05, 10.0); // a tap
    b.free(1.0);
    b.build()
}

#[test]
fn online_events_agree_with_the_offline_result() {
    let samples = everything();
    let offline = segments(&samples);
    assert_eq!(
        labels(&offline),
        vec![
            Move,
            Pick,
            Move,
            Contact,
            Place,
            Move,
            CloseGripper,
            Move,
            Contact,
            Move,
            OpenGripper,
            Move,
            Contact,
            Move
        ]
    );
    let events = online_events(&samples);
    let done: Vec<SymbolicSegment> = events
        .iter()
        .filter_map(|e| match e {
            SymbolicEvent::SkillDone(s) => Some(*s),
            _ => None,
        })
        .collect();
    assert_eq!(done, offline);
    // Every contact is announced before it is done, with the same start; every gripper skill
    // likewise.
    for segment in &offline {
        let announced = events.iter().position(|e| match (segment.skill, e) {
            (
                Contact,
                SymbolicEvent::ContactStarted {
                    start,
                    start_time,
                    confirmed_at,
                },
            ) => {
                *start == segment.start
                    && *start_time == segment.start_time
                    && *confirmed_at < segment.end
            }
            (skill, SymbolicEvent::GripperStarted { index, time }) if skill.is_gripper() => {
                *index == segment.start && *time == segment.start_time
            }
            _ => false,
        });
        let finished = events
            .iter()
            .position(|e| *e == SymbolicEvent::SkillDone(*segment));
        if segment.skill != Move {
            assert!(announced.is_some() && announced < finished, "{segment:?}");
        }
    }
}

#[test]
fn recognition_is_deterministic_and_the_recogniser_is_reusable() {
    let samples = everything();
    let first = segments(&samples);
    assert_eq!(first, segments(&samples));
    let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default()).unwrap();
    for _ in 0..2 {
        let mut done = Vec::new();
        for sample in &samples {
            for event in &recognizer.push(sample).unwrap() {
                if let SymbolicEvent::SkillDone(segment) = event {
                    done.push(*segment);
                }
            }
        }
        done.extend(recognizer.finish().iter().filter_map(|e| match e {
            SymbolicEvent::SkillDone(s) => Some(*s),
            _ => None,
        }));
        assert_eq!(done, first);
    }
}

#[test]
fn predicates_follow_the_sample() {
    let mut b = Builder::new(RATE);
    b.free(0.5);
    b.press(1.0, |_| 10.0);
    let samples = b.build();
    let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default()).unwrap();
    let mut rising = Vec::new();
    for (index, sample) in samples.iter().enumerate() {
        recognizer.push(sample).unwrap();
        let p = recognizer.predicates();
        assert!(!p.holding_object && p.gripper_open && !p.gripper_moving);
        if p.contact_rising_edge {
            rising.push(index);
        }
        if index > 60 {
            assert!(p.in_contact && p.contact_level.unwrap() > 1.9);
        }
    }
    // Confirmed one debounce time (0.02 s) after the step at sample 50.
    assert_eq!(rising, vec![52]);
    assert_eq!(recognizer.samples_seen(), samples.len());
}

#[test]
fn bad_samples_are_rejected_with_their_index() {
    let mut b = Builder::new(RATE);
    b.free(0.1);
    let mut samples = b.build();
    samples[5].time = samples[4].time;
    assert_eq!(
        recognize(&samples, &SymbolicParams::default()),
        Err(InputError::TimeNotIncreasing {
            index: 5,
            time: samples[4].time,
            previous: samples[4].time
        }
        .into())
    );
    samples[5].time = samples[4].time + 0.005;
    samples[7].force.y = f64::INFINITY;
    let err = recognize(&samples, &SymbolicParams::default()).unwrap_err();
    assert_eq!(err.to_string(), "sample 7: a value is NaN or infinite");
    samples[7].force.y = 0.0;
    samples[8].orientation = skillseg_core::nalgebra::Quaternion::new(0.0, 0.0, 0.0, 0.0);
    assert!(matches!(
        recognize(&samples, &SymbolicParams::default()),
        Err(skillseg_symbolic::SymbolicError::Input(
            InputError::ZeroOrientation { index: 8 }
        ))
    ));
    let bad = SymbolicParams {
        debounce_s: -1.0,
        ..SymbolicParams::default()
    };
    assert!(
        recognize(&samples, &bad)
            .unwrap_err()
            .to_string()
            .contains("debounce_s")
    );
}

#[test]
fn no_samples_give_no_segments_and_one_sample_one_move() {
    assert!(segments(&[]).is_empty());
    let mut b = Builder::new(RATE);
    b.free(0.01);
    let segments = segments_with(b.samples(), &SymbolicParams::default());
    assert_eq!(labels(&segments), vec![Move]);
    assert_tiles(&segments, 1);
}

#[test]
fn a_lasting_sensor_offset_after_a_contact_is_recovered_from() {
    let mut b = Builder::new(RATE).noise(0.05);
    b.free(1.0);
    b.smooth_press(0.3, 1.0, 30.0);
    // The sensor keeps 2.5 N of offset after the heavy press (hysteresis of the gauge).
    let release = b.index();
    b.press(8.0, |_| 2.5);
    let start = b.index();
    b.press(1.6, |t| 2.5 + 15.0 * bump(t, 0.3, 1.0));
    b.press(1.0, |_| 2.5);
    let samples = b.build();
    let second_onset_error = |params: &SymbolicParams| {
        let segments = segments_with(&samples, params);
        assert_eq!(labels(&segments), vec![Move, Contact, Move, Contact, Move]);
        // The first contact never returns to the band: it ends where it fell below release.
        assert!(segments[1].end <= release);
        segments[3].start_time - samples[start].time
    };
    // After the baseline moved to the offset, the second onset is found as sharply as ever;
    // stuck on the old baseline, it would be moved back the whole refinement reach.
    let error = second_onset_error(&SymbolicParams::default());
    assert!((0.0..0.1).contains(&error), "onset error {error}");
    let stuck = SymbolicParams {
        baseline_recovery_s: 100.0,
        ..SymbolicParams::default()
    };
    assert!(second_onset_error(&stuck) < -1.9);
}

#[test]
fn the_opposite_sign_convention_is_a_parameter() {
    let mut b = Builder::new(RATE).noise(0.1);
    pick_carry_place(&mut b, 4.9);
    b.smooth_press(0.3, 0.5, 15.0);
    b.free(0.5);
    let samples = b.build();
    let expected = segments(&samples);
    // A sensor reporting the external wrench on the tool reads everything negated.
    let mirrored: Vec<_> = samples
        .iter()
        .map(|s| skillseg_core::Sample {
            force: -s.force,
            torque: -s.torque,
            ..*s
        })
        .collect();
    let params = SymbolicParams {
        payload_direction_base: -Vector3::z(),
        ..SymbolicParams::default()
    };
    assert_eq!(segments_with(&mirrored, &params), expected);
    assert_eq!(
        labels(&expected),
        vec![Move, Pick, Move, Place, Move, Contact, Move]
    );
}

#[test]
fn contacts_close_together_are_one_interaction() {
    let recording = |gap: f64| {
        let mut b = Builder::new(RATE).noise(0.05);
        b.free(1.0);
        let first = b.smooth_press(0.2, 0.3, 12.0);
        b.free(gap);
        let second = b.smooth_press(0.2, 0.3, 12.0);
        b.free(1.0);
        (b.build(), first, second)
    };
    // Taps 0.3 s apart (a peg-in-hole search, a user tapping twice) are one contact ...
    let (samples, first, second) = recording(0.3);
    let merged = segments(&samples);
    assert_eq!(labels(&merged), vec![Move, Contact, Move]);
    assert!(merged[1].start.abs_diff(first.0) < 10 && merged[1].end.abs_diff(second.1) < 10);
    // ... and it is reported DONE only once the merge gap has passed without a new contact.
    let events = online_events(&samples);
    let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default()).unwrap();
    let done_at = samples
        .iter()
        .position(|s| {
            recognizer
                .push(s)
                .unwrap()
                .iter()
                .any(|e| matches!(e, SymbolicEvent::SkillDone(d) if d.skill == Contact))
        })
        .unwrap();
    let gap = samples[done_at].time - merged[1].end_time;
    assert!((0.5..0.52).contains(&gap), "reported {gap} s after its end");
    assert_eq!(
        events
            .iter()
            .filter(|e| matches!(e, SymbolicEvent::ContactStarted { .. }))
            .count(),
        1
    );
    // Presses a second apart are two.
    let (samples, _, _) = recording(1.0);
    assert_eq!(
        labels(&segments(&samples)),
        vec![Move, Contact, Move, Contact, Move]
    );
}

#[test]
fn fingers_moving_during_the_merge_gap_close_the_contact_and_the_move_after_it() {
    let mut b = Builder::new(RATE).noise(0.05);
    b.free(1.0);
    b.smooth_press(0.2, 0.3, 12.0);
    b.free(0.2);
    let close = b.gripper(0.5, 0.0, NoObject);
    b.free(1.0);
    let samples = b.build();
    let segments = segments(&samples);
    assert_eq!(
        labels(&segments),
        vec![Move, Contact, Move, CloseGripper, Move]
    );
    assert_eq!(segments[3].range(), close.0..close.1);
    // All three arrive with the first moving sample.
    let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default()).unwrap();
    for sample in &samples[..close.0] {
        recognizer.push(sample).unwrap();
    }
    let events = recognizer.push(&samples[close.0]).unwrap();
    assert_eq!(events.len(), 3);
    assert!(matches!(events[2], SymbolicEvent::GripperStarted { index, .. } if index == close.0));
}
