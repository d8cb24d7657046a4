//! The demonstration figure: bands, labels and legend are in the SVG.

use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{DemoMeta, Demonstration, GripperState, Sample, Segment, Skill};
use skillseg_plot::{BandRow, FigureOptions, PlotError, demonstration_figure, skill_color};

/// A press between two moves and a pick: force z dips to -20 N during the press.
fn pressing_demo(samples: usize) -> Demonstration {
    let rate = 50.0;
    let mut data = Vec::new();
    let mut labels = Vec::new();
    for i in 0..samples {
        let time = i as f64 / rate;
        let phase = i as f64 / samples as f64;
        let (label, force_z) = match phase {
            p if (0.3..0.6).contains(&p) => (Skill::Press, -20.0 * ((p - 0.3) * 10.5).sin()),
            p if p >= 0.8 => (Skill::Pick, 0.0),
            _ => (Skill::Move, 0.0),
        };
        data.push(Sample {
            time,
            position: Vector3::new(0.4, 0.0, 0.3 - 0.1 * (phase * 6.0).sin().abs()),
            orientation: Quaternion::identity(),
            force: Vector3::new(1.0, 0.5, force_z),
            torque: Vector3::zeros(),
            gripper_width: 0.085,
            gripper_state: GripperState::NoObject,
        });
        labels.push(label);
    }
    let meta = DemoMeta {
        source: "sim:test/press".into(),
        nominal_rate_hz: Some(rate),
    };
    Demonstration::new(meta, data, Some(labels)).unwrap()
}

/// The contents of the SVG's `<text>` elements.
fn texts(svg: &str) -> Vec<&str> {
    svg.split("<text")
        .skip(1)
        .filter_map(|element| {
            let body = &element[element.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim())
        })
        .collect()
}

fn hex(skill: Skill) -> String {
    let (r, g, b) = skill_color(skill);
    format!("#{r:02X}{g:02X}{b:02X}")
}

#[test]
fn figure_has_truth_and_recognised_bands_with_legend() {
    let demo = pressing_demo(500);
    let recognised = [
        Segment {
            label: Skill::Move,
            start: 0.0,
            end: 3.5,
        },
        Segment {
            label: Skill::Slide,
            start: 3.5,
            end: 6.0,
        },
        // Extends past the end of the recording: cut off, not drawn outside.
        Segment {
            label: Skill::Move,
            start: 6.0,
            end: 50.0,
        },
    ];
    let rows = [BandRow {
        name: "recognised",
        segments: &recognised,
    }];
    let svg = demonstration_figure(&demo, &rows, &FigureOptions::default()).unwrap();
    std::fs::write(format!("{}/figure.svg", env!("CARGO_TARGET_TMPDIR")), &svg).unwrap();

    assert!(svg.starts_with("<svg"), "{}", &svg[..100]);
    let texts = texts(&svg);
    for text in [
        "truth",
        "recognised",
        "position z [m]",
        "force [N]",
        "time [s]",
        "force z",
        "|f|",
        "sim:test/press",
    ] {
        assert!(texts.contains(&text), "missing text {text} in {texts:?}");
    }
    for skill in [Skill::Move, Skill::Press, Skill::Pick, Skill::Slide] {
        assert!(texts.contains(&skill.name()), "legend lacks {skill}");
        assert!(
            svg.contains(&format!("fill=\"{}\"", hex(skill))),
            "no band in the colour of {skill}"
        );
    }
    assert!(
        !texts.contains(&"peg_in_hole"),
        "the legend lists only skills that appear"
    );
    // Opaque bands: truth has 4 runs (move, press, move, pick), recognised 3 segments, the
    // legend 4 swatches. Shading in both panels: press and pick (move stays unshaded).
    let opaque = svg.matches("opacity=\"1\" fill=\"#").count();
    assert!(opaque >= 4 + 3 + 4, "{opaque} opaque rectangles");
    assert_eq!(svg.matches("opacity=\"0.22\"").count(), 2 * 2);
    assert!(!svg.contains(&format!("opacity=\"0.22\" fill=\"{}\"", hex(Skill::Move))));
}

#[test]
fn long_recordings_are_decimated_to_the_pixel_columns() {
    let short =
        demonstration_figure(&pressing_demo(2_000), &[], &FigureOptions::default()).unwrap();
    let long =
        demonstration_figure(&pressing_demo(200_000), &[], &FigureOptions::default()).unwrap();
    // Three polylines; 200k samples would be megabytes if drawn point by point.
    assert!(
        long.len() < 3 * short.len(),
        "{} vs {}",
        long.len(),
        short.len()
    );
    assert!(long.len() < 400_000, "{} bytes", long.len());
}

#[test]
fn unlabelled_and_empty_demonstrations() {
    let (meta, samples, _) = pressing_demo(100).into_parts();
    let unlabelled = Demonstration::new(meta, samples, None).unwrap();
    let svg = demonstration_figure(&unlabelled, &[], &FigureOptions::default()).unwrap();
    assert!(!texts(&svg).contains(&"truth"));
    // One sample and no nominal rate: no period, so no time span of its own.
    let (mut meta, samples, labels) = pressing_demo(1).into_parts();
    meta.nominal_rate_hz = None;
    let single = Demonstration::new(meta, samples, labels).unwrap();
    let svg = demonstration_figure(&single, &[], &FigureOptions::default()).unwrap();
    assert!(
        !svg.contains("NaN"),
        "a single sample still maps to finite coordinates"
    );
    assert!(texts(&svg).contains(&"move"));
    assert!(matches!(
        demonstration_figure(&Demonstration::default(), &[], &FigureOptions::default()),
        Err(PlotError::NoSamples)
    ));
}
