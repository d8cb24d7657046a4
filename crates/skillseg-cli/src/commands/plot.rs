use anyhow::Context;
use skillseg_core::Segment;
use skillseg_plot::{BandRow, FigureOptions};
use std::path::PathBuf;

/// Arguments of `skillseg plot`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration CSV (or .csv.gz), or a rosbag2 bag, to draw.
    pub file: PathBuf,
    /// The SVG file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Segments to draw as an extra band row under the ground truth, named after the file; may
    /// be repeated. Either the task JSON of `skillseg segment --json` or a plain JSON list
    /// (`[{"label":"move","start":0.0,"end":1.2}, ...]`).
    #[arg(long = "segments", value_name = "JSON")]
    pub segments: Vec<PathBuf>,
    /// Figure width, pixels.
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Figure height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Title; the input file's path by default.
    #[arg(long)]
    pub title: Option<String>,
    /// Repair instead of rejecting, with a warning (as `inspect --repair`).
    #[arg(long)]
    pub repair: bool,
}

/// What `--segments` reads: the fields of a task program's segments beyond label and times
/// are ignored.
#[derive(serde::Deserialize)]
#[serde(
    untagged,
    expecting = "a task program (`skillseg segment --json`) or a JSON list of \
    segments with label, start and end"
)]
enum SegmentsFile {
    List(Vec<Segment>),
    Task { segments: Vec<Segment> },
}

/// Draws position z and force over time with the skill bands, like the paper's Fig. 9.
pub fn run(args: Args) -> anyhow::Result<()> {
    // The figure needs every sample; plotting does not stream.
    let (demo, repairs) =
        super::inspect::open_reader(&args.file, args.repair)?.read_all_repaired()?;
    super::inspect::warn_repairs(&args.file, &repairs);
    let mut rows: Vec<(String, Vec<Segment>)> = Vec::new();
    for path in &args.segments {
        let segments = match skillseg_io::read_json(path)? {
            SegmentsFile::List(segments) | SegmentsFile::Task { segments } => segments,
        };
        let name = path.file_stem().map_or_else(
            || "segments".into(),
            |stem| stem.to_string_lossy().into_owned(),
        );
        rows.push((name, segments));
    }
    let rows: Vec<BandRow<'_>> = rows
        .iter()
        .map(|(name, segments)| BandRow { name, segments })
        .collect();
    let options = FigureOptions {
        width: args.width,
        height: args.height,
        title: args.title,
    };
    let svg = skillseg_plot::demonstration_figure(&demo, &rows, &options)
        .with_context(|| args.file.display().to_string())?;
    skillseg_io::write_atomic(&args.output, |output| output.write_all(svg.as_bytes()))?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}
