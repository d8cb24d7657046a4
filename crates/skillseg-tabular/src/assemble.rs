//! A table's columns to samples: units to SI, the orientation to a quaternion, the wrench
//! into the sensor frame, the gripper state from the width when the file has none, and checks
//! that the numbers fit the declared units (with the likely fix when they do not).

use crate::map::{ColumnMap, ForceFrame, LengthUnit, Orientation, Plan, TimeUnit};
use crate::table::{ColumnData, Table, TableError};
use skillseg_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use skillseg_core::{DemoMeta, Demonstration, GripperState, Sample, Skill, derive_gripper_states};
use skillseg_io::QUATERNION_TOLERANCE;

/// Sample periods a recording can plausibly have, seconds: 10 µs (100 kHz) to 10 s. Outside,
/// the time unit is almost certainly wrong.
const PLAUSIBLE_PERIOD_S: std::ops::RangeInclusive<f64> = 1e-5..=10.0;

/// Periods that suggest a unit: 0.2 ms to 0.1 s (5 kHz to 10 Hz). Narrower than a factor of
/// 1000, so at most one unit lands in it.
const LIKELY_PERIOD_S: std::ops::RangeInclusive<f64> = 2e-4..=0.1;

/// No robot arm reaches this far from its base, metres: larger positions are millimetres.
const MAX_REACH_M: f64 = 20.0;

/// Below this over a whole recording, metres, positions declared in millimetres are probably
/// metres (a sensor frame in millimetres would have barely left the base's origin).
const MIN_MM_EXTENT_M: f64 = 0.005;

/// No gripper opens wider than this, metres: wider widths are millimetres.
const MAX_GRIPPER_WIDTH_M: f64 = 0.5;

/// Where the gripper state of a demonstration came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GripperSource {
    /// The file's gripper state column.
    Column,
    /// Derived from the width (the file has a width but no state).
    DerivedFromWidth,
    /// The file has no gripper channel: no gripper skills can be recognised.
    Absent,
}

/// A demonstration read from a table, with what the reader noticed.
#[derive(Clone, Debug)]
pub struct Assembled {
    /// The demonstration, in CSV v1 units and conventions.
    pub demonstration: Demonstration,
    /// Where the gripper state came from.
    pub gripper: GripperSource,
    /// The file's columns no channel uses.
    pub ignored: Vec<String>,
    /// Doubts that did not stop the reading, each with a suggested fix.
    pub warnings: Vec<String>,
}

/// Reads the demonstration a table holds under a map; `plan` is `map.resolve(&table.names)`.
pub fn assemble(table: &Table, plan: &Plan, map: &ColumnMap) -> Result<Assembled, TableError> {
    if table.rows == 0 {
        return Err(TableError::file(&table.path, "the file has no samples"));
    }
    let units = &map.units;
    let mut warnings = Vec::new();
    let times = times(table, plan.time, units.time)?;
    let positions = positions(table, plan, units.position, &mut warnings)?;
    let rotations = orientations(table, plan)?;
    let force = vectors(table, plan.force, 1.0)?;
    let torque = vectors(table, plan.torque, 1.0)?;
    let widths = match plan.gripper_width {
        Some(column) => Some(gripper_widths(table, column, units.gripper_width)?),
        None => None,
    };
    let (states, gripper) = match (plan.gripper_state, &widths) {
        (Some(column), _) => (gripper_states(table, column)?, GripperSource::Column),
        (None, Some(widths)) => (
            derive_gripper_states(&times, widths, &map.derive_gripper),
            GripperSource::DerivedFromWidth,
        ),
        (None, None) => (
            vec![GripperState::NoObject; table.rows],
            GripperSource::Absent,
        ),
    };
    let labels = match plan.label {
        Some(column) => labels(table, column)?,
        None => None,
    };
    let samples = (0..table.rows)
        .map(|row| {
            let orientation = rotations[row];
            let (force, torque) = match units.force_frame {
                ForceFrame::Sensor => (force[row], torque[row]),
                ForceFrame::Base => {
                    // The sensor frame's orientation in the base frame rotates sensor vectors
                    // into the base; its inverse brings the base-frame wrench back.
                    let rotation = UnitQuaternion::from_quaternion(orientation).inverse();
                    (rotation * force[row], rotation * torque[row])
                }
            };
            Sample {
                time: times[row],
                position: positions[row],
                orientation,
                force,
                torque,
                gripper_width: widths.as_ref().map_or(0.0, |widths| widths[row]),
                gripper_state: states[row],
            }
        })
        .collect();
    let meta = DemoMeta {
        source: table.path.display().to_string(),
        nominal_rate_hz: None,
    };
    let demonstration = Demonstration::new(meta, samples, labels)
        .map_err(|err| TableError::file(&table.path, err.to_string()))?;
    Ok(Assembled {
        demonstration,
        gripper,
        ignored: plan.ignored.clone(),
        warnings,
    })
}

/// Times in seconds (other units counted from the first sample); strictly increasing, at a
/// rate that fits the unit.
fn times(table: &Table, column: usize, unit: TimeUnit) -> Result<Vec<f64>, TableError> {
    let raw = table.numbers(column)?;
    let origin = raw[0];
    for (row, pair) in raw.windows(2).enumerate() {
        if pair[1] <= pair[0] {
            return Err(table.error(
                Some(row + 1),
                Some(column),
                &format!(
                    "time {} is not after the previous sample's time {}",
                    pair[1], pair[0]
                ),
            ));
        }
    }
    let mut steps: Vec<f64> = raw.windows(2).map(|pair| pair[1] - pair[0]).collect();
    if !steps.is_empty() {
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        let period = median * unit.seconds();
        if !PLAUSIBLE_PERIOD_S.contains(&period) {
            let suggestion = TimeUnit::ALL
                .iter()
                .find(|other| LIKELY_PERIOD_S.contains(&(median * other.seconds())))
                .map_or_else(String::new, |other| {
                    format!(
                        "; is time in {}? set [units] time = \"{}\"",
                        other.name(),
                        other.name()
                    )
                });
            return Err(table.error(
                None,
                Some(column),
                &format!(
                    "the median time step is {median} {} = {period} s, not a recording's \
                     sample period{suggestion}",
                    unit.name()
                ),
            ));
        }
    }
    if unit == TimeUnit::S {
        // Seconds are kept as written (any origin), as CSV v1 keeps them.
        return Ok(raw.to_vec());
    }
    // The origin is subtracted before scaling, so epoch stamps lose nothing to the scale.
    Ok(raw
        .iter()
        .map(|&time| (time - origin) * unit.seconds())
        .collect())
}

fn vectors(
    table: &Table,
    columns: [usize; 3],
    scale: f64,
) -> Result<Vec<Vector3<f64>>, TableError> {
    let [x, y, z] = [
        table.numbers(columns[0])?,
        table.numbers(columns[1])?,
        table.numbers(columns[2])?,
    ];
    Ok((0..table.rows)
        .map(|row| Vector3::new(x[row], y[row], z[row]) * scale)
        .collect())
}

fn positions(
    table: &Table,
    plan: &Plan,
    unit: LengthUnit,
    warnings: &mut Vec<String>,
) -> Result<Vec<Vector3<f64>>, TableError> {
    let positions = vectors(table, plan.position, unit.metres())?;
    let (row, farthest) = positions
        .iter()
        .map(|p| p.amax())
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("at least one row");
    match unit {
        LengthUnit::M if farthest > MAX_REACH_M => Err(table.error(
            Some(row),
            Some(plan.position[0]),
            &format!(
                "positions reach {farthest} m, farther than any robot arm; is the position in \
                 millimetres? set [units] position = \"mm\""
            ),
        )),
        LengthUnit::Mm if farthest < MIN_MM_EXTENT_M => {
            warnings.push(format!(
                "positions stay within {} mm of the base's origin; are they metres? then \
                 set [units] position = \"m\"",
                farthest * 1e3
            ));
            Ok(positions)
        }
        _ => Ok(positions),
    }
}

/// Every row's orientation as a quaternion, scalar first.
fn orientations(table: &Table, plan: &Plan) -> Result<Vec<Quaternion<f64>>, TableError> {
    let columns = plan
        .orientation
        .iter()
        .map(|&column| table.numbers(column))
        .collect::<Result<Vec<_>, _>>()?;
    let value = |row: usize, index: usize| columns[index][row];
    let kind = plan.orientation_kind;
    let mut quaternions = Vec::with_capacity(table.rows);
    for row in 0..table.rows {
        let quaternion = match kind {
            Orientation::QuatWxyz => {
                Quaternion::new(value(row, 0), value(row, 1), value(row, 2), value(row, 3))
            }
            Orientation::QuatXyzw => {
                Quaternion::new(value(row, 3), value(row, 0), value(row, 1), value(row, 2))
            }
            Orientation::RpyRad | Orientation::RpyDeg => {
                let scale = if kind == Orientation::RpyDeg {
                    std::f64::consts::PI / 180.0
                } else {
                    1.0
                };
                let [roll, pitch, yaw] = [0, 1, 2].map(|index| value(row, index) * scale);
                if kind == Orientation::RpyRad
                    && [roll, pitch, yaw]
                        .iter()
                        .any(|angle| angle.abs() > std::f64::consts::TAU + 1e-6)
                {
                    return Err(table.error(
                        Some(row),
                        Some(plan.orientation[0]),
                        &format!(
                            "angles ({roll}, {pitch}, {yaw}) exceed a full turn in radians; \
                             are they degrees? set [units] orientation = \"rpy_deg\""
                        ),
                    ));
                }
                *UnitQuaternion::from_euler_angles(roll, pitch, yaw).quaternion()
            }
            Orientation::Rotvec => {
                let vector = Vector3::new(value(row, 0), value(row, 1), value(row, 2));
                *UnitQuaternion::from_scaled_axis(vector).quaternion()
            }
        };
        let norm = quaternion.norm();
        if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
            return Err(table.error(
                Some(row),
                Some(plan.orientation[0]),
                &format!(
                    "quaternion length {norm} is not 1 (as {}); {}",
                    kind.name(),
                    quaternion_hint(&[0, 1, 2, 3].map(|index| value(row, index)))
                ),
            ));
        }
        quaternions.push(quaternion);
    }
    Ok(quaternions)
}

/// The likely reason four numbers are not a unit quaternion.
fn quaternion_hint(values: &[f64; 4]) -> String {
    let first_three_norm = Vector3::new(values[0], values[1], values[2]).norm();
    let last_three_norm = Vector3::new(values[1], values[2], values[3]).norm();
    let angles = |three: &[f64]| three.iter().all(|v| v.abs() <= std::f64::consts::TAU);
    if angles(&values[..3]) || angles(&values[1..]) {
        let degrees = values.iter().any(|v| v.abs() > std::f64::consts::TAU);
        format!(
            "are these Euler angles or a rotation vector (lengths of three of them: {first_three_norm:.3}, \
             {last_three_norm:.3})? then map three columns with orientation = \"rpy_rad\", \
             \"rpy_deg\" or \"rotvec\"{}; a quaternion in the other order (quat_wxyz / \
             quat_xyzw) has the same length, so check the columns named",
            if degrees {
                " (the values look like degrees)"
            } else {
                ""
            }
        )
    } else {
        "are these the four quaternion columns? one of the columns named may hold another \
         channel, or rpy_deg angles"
            .to_owned()
    }
}

fn gripper_widths(table: &Table, column: usize, unit: LengthUnit) -> Result<Vec<f64>, TableError> {
    let raw = table.numbers(column)?;
    let widths: Vec<f64> = raw.iter().map(|&width| width * unit.metres()).collect();
    if let Some((row, &widest)) = widths.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))
        && unit == LengthUnit::M
        && widest > MAX_GRIPPER_WIDTH_M
    {
        return Err(table.error(
            Some(row),
            Some(column),
            &format!(
                "the gripper opens {widest} m wide; is the width in millimetres? set [units] \
                 gripper_width = \"mm\""
            ),
        ));
    }
    Ok(widths)
}

fn gripper_states(table: &Table, column: usize) -> Result<Vec<GripperState>, TableError> {
    table
        .numbers(column)?
        .iter()
        .enumerate()
        .map(|(row, &code)| {
            if code.fract() == 0.0 && code.abs() <= 1.0 {
                GripperState::from_code(code as i64)
                    .map_err(|err| table.error(Some(row), Some(column), &err.to_string()))
            } else {
                Err(table.error(
                    Some(row),
                    Some(column),
                    &format!(
                        "`{code}` is not a gripper state (-1 no object, 0 fingers moving, 1 \
                         object held); leave the column out to derive it from the width"
                    ),
                ))
            }
        })
        .collect()
}

/// The labels, if every cell has one; `None` if every cell is empty.
fn labels(table: &Table, column: usize) -> Result<Option<Vec<Skill>>, TableError> {
    let ColumnData::Texts(texts) = &table.columns[column] else {
        return Err(table.error(None, Some(column), "holds no text labels"));
    };
    if texts.iter().all(|text| text.trim().is_empty()) {
        return Ok(None);
    }
    texts
        .iter()
        .enumerate()
        .map(|(row, text)| match text.trim().parse::<Skill>() {
            Ok(skill) if skill != Skill::Contact => Ok(skill),
            _ => Err(table.error(
                Some(row),
                Some(column),
                &format!(
                    "`{}` is not a skill label (valid: {}; all cells empty for no labels)",
                    text.trim(),
                    Skill::CONCRETE
                        .iter()
                        .map(|skill| skill.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

#[cfg(test)]
mod tests {
    use crate::map::ColumnMap;
    use crate::{GripperSource, read_csv_bytes};
    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::{UnitQuaternion, Vector3};

    /// A recording of `rows` samples at 100 Hz as CSV with the given header, each row made by
    /// `row(time_s)`.
    fn csv(header: &str, rows: usize, row: impl Fn(f64) -> String) -> String {
        let mut text = format!("{header}\n");
        for index in 0..rows {
            text += &row(index as f64 * 0.01);
            text += "\n";
        }
        text
    }

    fn read(text: &str, map: &str) -> Result<crate::Assembled, String> {
        let map = ColumnMap::from_toml(map).unwrap();
        read_csv_bytes(text.as_bytes(), "log.csv", &map).map_err(|err| err.to_string())
    }

    #[test]
    fn units_and_conventions_convert_to_csv_v1() {
        // The sensor frame turned 90° about z: a force along the sensor's x is along base y.
        let rotation =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let q = rotation.quaternion();
        let text = csv(
            "stamp;extra;fy_base;fx_base;fz_base;tx;ty;tz;qx;qy;qz;qw;X;Y;Z",
            20,
            |t| {
                format!(
                    "{};\"a;b\";5;0;0;0;0;1;{};{};{};{};400;-100;{}",
                    1_700_000_000_000_000_000u64 + (t * 1e9).round() as u64,
                    q.i,
                    q.j,
                    q.k,
                    q.w,
                    250.0 + t * 100.0
                )
            },
        );
        let map = "[columns]\ntime = \"stamp\"\npos_x = \"X\"\npos_y = \"Y\"\npos_z = \"Z\"\n\
                   orientation = [\"qx\", \"qy\", \"qz\", \"qw\"]\n\
                   force = [\"fx_base\", \"fy_base\", \"fz_base\"]\n\
                   torque = [\"tx\", \"ty\", \"tz\"]\n\
                   [units]\ntime = \"ns\"\nposition = \"mm\"\norientation = \"quat_xyzw\"\n\
                   force_frame = \"base\"\n";
        let read = read(&text, map).unwrap();
        let samples = read.demonstration.samples();
        assert_eq!(samples.len(), 20);
        assert_eq!(samples[0].time, 0.0, "ns stamps count from the first");
        assert!(
            (samples[19].time - 0.19).abs() < 1e-6,
            "{}",
            samples[19].time
        );
        assert!((samples[0].position - Vector3::new(0.4, -0.1, 0.25)).norm() < 1e-12);
        // Base y is the sensor's -x after the 90° turn: the wrench is back in the sensor frame.
        assert!(
            (samples[0].force - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-9,
            "{}",
            samples[0].force
        );
        assert!((samples[0].torque - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9);
        assert!((samples[0].force_in_base() - Vector3::new(0.0, 5.0, 0.0)).norm() < 1e-9);
        assert_eq!(read.ignored, ["extra"]);
        assert_eq!(read.gripper, GripperSource::Absent);
        assert!(
            samples
                .iter()
                .all(|s| s.gripper_state == GripperState::NoObject)
        );
    }

    #[test]
    fn euler_angles_and_rotation_vectors_become_quaternions() {
        let header =
            "time,pos_x,pos_y,pos_z,a,b,c,force_x,force_y,force_z,torque_x,torque_y,torque_z";
        let rows = |angles: &str| csv(header, 3, |t| format!("{t},0.4,0,0.3,{angles},0,0,0,0,0,0"));
        let expected = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        for (angles, convention) in [
            ("0,0,90", "rpy_deg"),
            ("0,0,1.5707963267948966", "rpy_rad"),
            ("0,0,1.5707963267948966", "rotvec"),
        ] {
            let map = format!(
                "[columns]\norientation = [\"a\", \"b\", \"c\"]\n[units]\norientation = \"{convention}\"\n"
            );
            let read = read(&rows(angles), &map).unwrap();
            let rotation = read.demonstration.samples()[0].rotation();
            assert!(rotation.angle_to(&expected) < 1e-9, "{convention}");
        }
        let why = read(
            &rows("0,0,90"),
            "[columns]\norientation = [\"a\", \"b\", \"c\"]\n[units]\norientation = \"rpy_rad\"\n",
        )
        .unwrap_err();
        assert!(
            why.contains("set [units] orientation = \"rpy_deg\""),
            "{why}"
        );
    }

    #[test]
    fn gripper_state_is_derived_from_the_width_in_mm() {
        let header = skillseg_io::HEADER.replace(",gripper_state", "");
        // Fingers close from 80 mm to 30 mm between 0.5 s and 1 s, then rest on the object.
        let text = csv(&header, 200, |t| {
            let width = 80.0 - 50.0 * ((t - 0.5) / 0.5).clamp(0.0, 1.0);
            format!("{t},0.4,0,0.3,1,0,0,0,0,0,0,0,0,0,{width}")
        });
        let read = read(&text, "[units]\ngripper_width = \"mm\"\n").unwrap();
        assert_eq!(read.gripper, GripperSource::DerivedFromWidth);
        let samples = read.demonstration.samples();
        assert_eq!(samples[10].gripper_state, GripperState::NoObject);
        assert_eq!(samples[75].gripper_state, GripperState::Moving);
        assert_eq!(samples[190].gripper_state, GripperState::Holding);
        assert!((samples[190].gripper_width - 0.03).abs() < 1e-12);
    }

    #[test]
    fn numbers_that_do_not_fit_the_units_suggest_the_fix() {
        let header = skillseg_io::HEADER;
        let line = |time: f64, x: f64, quat: &str, width: f64| {
            format!("{time},{x},0,0.3,{quat},0,0,0,0,0,0,{width},-1")
        };
        let cases = [
            (
                csv(header, 5, |t| line(t, 412.0, "1,0,0,0", 0.0)),
                "column pos_x: positions reach 412 m",
                "position = \"mm\"",
            ),
            (
                csv(header, 5, |t| line(1.7e18 + t * 1e9, 0.4, "1,0,0,0", 0.0)),
                "column time: the median time step",
                "set [units] time = \"ns\"",
            ),
            (
                csv(header, 5, |t| line(t, 0.4, "0.1,0.2,3.1,0", 0.0)),
                "log.csv:2: column quat_w: quaternion length",
                "rpy_rad",
            ),
            (
                csv(header, 5, |t| line(t, 0.4, "1,0,0,0", 85.0)),
                "column gripper_width: the gripper opens 85 m wide",
                "gripper_width = \"mm\"",
            ),
        ];
        for (text, place, fix) in cases {
            let why = read(&text, "").unwrap_err();
            assert!(why.contains(place), "{why}");
            assert!(why.contains(fix), "{why}");
        }
        let bad_number = csv(header, 3, |t| line(t, 0.4, "1,0,0,0", 0.0)).replace("0.3", "abc");
        let why = read(&bad_number, "").unwrap_err();
        assert!(
            why.starts_with("log.csv:2: column pos_z: `abc` is not a number"),
            "{why}"
        );
        let why = read("time,pos_x\n0,1\n", "").unwrap_err();
        assert!(
            why.starts_with("log.csv:1: missing column `pos_y`"),
            "{why}"
        );
    }
}
