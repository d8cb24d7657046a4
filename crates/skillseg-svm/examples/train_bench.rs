//! Training and prediction benchmark (prints figures; not a timed test).
//!
//! ```text
//! cargo run --release -p skillseg-svm --example train_bench [-- N_SAMPLES]
//! python3 tools/oracle/svm_bench.py          # scikit-learn on the same data
//! ```
//!
//! Generates `N_SAMPLES` (default 20 000) samples × 35 features in 6 overlapping classes
//! (each a mixture of two Gaussian blobs) deterministically, writes them to
//! `/tmp/skillseg-svm-bench/` for `svm_bench.py`, trains with C = 100, γ = 0.01 and reports
//! training time, support vectors and prediction throughput. It also writes its decision values
//! of the first samples there, which `svm_bench.py` compares with scikit-learn's.

use std::time::Instant;

use skillseg_svm::{Features, SvmParams};

const N_FEATURES: usize = 35;
const N_CLASSES: usize = 6;
const DIR: &str = "/tmp/skillseg-svm-bench";

/// SplitMix64: tiny, deterministic, good enough for synthetic data.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal by Box–Muller (one value per call, for simplicity).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn generate(n: usize) -> (Vec<f64>, Vec<usize>) {
    let mut rng = SplitMix64(20_251_212);
    let centres: Vec<f64> = (0..N_CLASSES * 2 * N_FEATURES)
        .map(|_| 0.5 * rng.normal())
        .collect();
    let mut x = Vec::with_capacity(n * N_FEATURES);
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        let blob = (rng.next_u64() % (2 * N_CLASSES as u64)) as usize;
        y.push(blob / 2);
        let centre = &centres[blob * N_FEATURES..(blob + 1) * N_FEATURES];
        x.extend(centre.iter().map(|c| c + rng.normal()));
    }
    (x, y)
}

fn write_f64(name: &str, values: &[f64]) -> std::io::Result<()> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(format!("{DIR}/{name}"), bytes)
}

fn write_u64(name: &str, values: &[usize]) -> std::io::Result<()> {
    let bytes: Vec<u8> = values
        .iter()
        .flat_map(|&v| (v as u64).to_le_bytes())
        .collect();
    std::fs::write(format!("{DIR}/{name}"), bytes)
}

/// Our decision values and labels of the first samples, for `svm_bench.py` to compare.
const N_CHECK: usize = 1_000;

/// CPU time of this process (all threads) in seconds, from Linux's `/proc/self/stat` (in units of
/// USER_HZ = 100 per second); `None` elsewhere. The machine is shared, so wall time alone misleads.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let mut fields = stat.rsplit_once(')')?.1.split_whitespace().skip(11);
    let utime: f64 = fields.next()?.parse().ok()?;
    let stime: f64 = fields.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map_or(Ok(20_000), |a| a.parse())?;
    let (data, y) = generate(n);
    std::fs::create_dir_all(DIR)?;
    write_f64("x_f64le.bin", &data)?;
    write_u64("y_u64le.bin", &y)?;
    std::fs::write(format!("{DIR}/shape.txt"), format!("{n} {N_FEATURES}\n"))?;
    let x = Features::new(data, N_FEATURES)?;
    println!(
        "data: {n} samples x {N_FEATURES} features, {N_CLASSES} classes (written to {DIR}), rayon threads: {}",
        rayon::current_num_threads()
    );

    let params = SvmParams::new(100.0, 0.01);
    let (start, cpu_start) = (Instant::now(), process_cpu_seconds());
    let model = params.fit(&x, &y)?;
    let train_s = start.elapsed().as_secs_f64();
    let train_cpu = process_cpu_seconds()
        .zip(cpu_start)
        .map(|(end, start)| end - start);
    let iterations: usize = model.pair_stats().iter().map(|s| s.iterations).sum();
    println!(
        "train: {train_s:.2} s ({} CPU), {} support vectors {:?}, {iterations} SMO iterations over {} pairs",
        train_cpu.map_or("unknown".to_string(), |s| format!("{s:.2} s")),
        model.n_support(),
        model.n_support_per_class(),
        model.n_pairs()
    );

    // Per-call latency of the online path (one sample, reused workspace), as percentiles because
    // the machine is shared and means are noisy.
    let n_eval = n.min(5_000);
    let mut ws = model.workspace();
    let mut scores = vec![0.0; model.n_classes()];
    let mut latencies = Vec::with_capacity(n_eval);
    for i in 0..n_eval {
        let start = Instant::now();
        model.decision_function_ovr_with(&mut ws, x.row(i), &mut scores)?;
        latencies.push(start.elapsed().as_secs_f64() * 1e6);
    }
    latencies.sort_by(f64::total_cmp);
    let percentile = |q: f64| latencies[((latencies.len() - 1) as f64 * q) as usize];
    println!(
        "ovr scores, one sample per call: min {:.1} µs, p50 {:.1} µs, p99 {:.1} µs ({} SVs x {N_FEATURES} features)",
        percentile(0.0),
        percentile(0.5),
        percentile(0.99),
        model.n_support()
    );
    let start = Instant::now();
    let all = model.predict_all(&x)?;
    let batch_s = start.elapsed().as_secs_f64();
    let train_acc = all.iter().zip(&y).filter(|(a, b)| a == b).count() as f64 / n as f64;
    println!(
        "predict_all (parallel batch): {:.0} samples/s; training accuracy {train_acc:.4}",
        n as f64 / batch_s
    );

    let n_check = n.min(N_CHECK);
    let mut ovo = vec![0.0; n_check * model.n_pairs()];
    for (i, out) in ovo.chunks_exact_mut(model.n_pairs()).enumerate() {
        model.decision_function_ovo_with(&mut ws, x.row(i), out)?;
    }
    write_f64("ours_ovo_f64le.bin", &ovo)?;
    write_u64("ours_labels_u64le.bin", &all[..n_check])?;
    Ok(())
}
