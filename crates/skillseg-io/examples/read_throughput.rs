//! Measures how fast demonstration CSV v1 is read and written, and prints the figures.
//!
//! `cargo run --release -p skillseg-io --example read_throughput [FILE...]` (by default the
//! HIRO recordings in `shared/data/real/hiro-snap`). Files are read once first so that the
//! figures measure parsing, not the disk.

use skillseg_io::{DemoReader, read_demonstration, write_csv, write_demonstration};
use std::path::PathBuf;
use std::time::{Duration, Instant};

const REPEATS: usize = 5;

fn best_of<T>(mut run: impl FnMut() -> T) -> (Duration, T) {
    let mut best = Duration::MAX;
    let mut last = None;
    for _ in 0..REPEATS {
        let start = Instant::now();
        let value = run();
        best = best.min(start.elapsed());
        last = Some(value);
    }
    (best, last.expect("REPEATS > 0"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut files: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    if files.is_empty() {
        let hiro =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real/hiro-snap");
        files = skillseg_io::list_demonstrations(hiro)?;
    }
    let scratch = tempfile::tempdir()?;
    let (mut bytes, mut samples) = (0usize, 0usize);
    let [
        mut parse,
        mut gz_read,
        mut format,
        mut plain_write,
        mut gz_write,
    ] = [Duration::ZERO; 5];
    for file in &files {
        let text = std::fs::read(file)?;
        let (elapsed, demo) =
            best_of(|| DemoReader::new(&text[..], file).and_then(DemoReader::read_all));
        let demo = demo?;
        parse += elapsed;
        bytes += text.len();
        samples += demo.len();
        format += best_of(|| write_csv(Vec::with_capacity(text.len()), &demo)).0;
        let plain = scratch.path().join("demo.csv");
        plain_write += best_of(|| write_demonstration(&plain, &demo)).0;
        let gz = scratch.path().join("demo.csv.gz");
        gz_write += best_of(|| write_demonstration(&gz, &demo)).0;
        gz_read += best_of(|| read_demonstration(&gz)).0;
    }
    let megabytes = bytes as f64 / 1e6;
    let rate = |d: Duration| megabytes / d.as_secs_f64();
    println!(
        "{} files, {megabytes:.1} MB of CSV, {samples} samples",
        files.len()
    );
    println!(
        "parse (in memory): {:8.1} MB/s  {:6.2} M samples/s",
        rate(parse),
        samples as f64 / parse.as_secs_f64() / 1e6
    );
    println!("format (in memory):{:8.1} MB/s", rate(format));
    println!(
        "write .csv:        {:8.1} MB/s (atomic, fsync)",
        rate(plain_write)
    );
    println!("read .csv.gz:      {:8.1} MB/s of CSV text", rate(gz_read));
    println!(
        "write .csv.gz:     {:8.1} MB/s of CSV text (atomic, fsync)",
        rate(gz_write)
    );
    Ok(())
}
