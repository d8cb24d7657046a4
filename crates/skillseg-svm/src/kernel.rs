//! RBF kernel and the column cache of the SMO solver.
//!
//! The cache follows LIBSVM's `Cache`: columns of the signed kernel matrix `Q_ij = y_i y_j K_ij`
//! are stored as `f32` (halving memory, as LIBSVM's `Qfloat`), each column only as long as it was
//! requested (shrinking asks for the active prefix), evicted least recently used first when the
//! byte budget is exhausted.

/// Dot product with four independent accumulators so the compiler can vectorise the loop.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Support vectors whose partial distances are accumulated together (they stay in L1).
const BLOCK: usize = 256;

/// `out[s - first] = exp(-γ‖x − sv_s‖²)` for the support vectors `s` in `first..first +
/// out.len()` of the `n` stored feature-major (`sv_by_feature[f * n + s]`).
///
/// The inner loop runs over support vectors, so it vectorises while each distance is still summed
/// feature by feature in order, exactly like LIBSVM's prediction kernel. Each value depends only
/// on its own support vector, so a row computed in several ranges is bit-identical to one
/// computed whole.
#[inline(always)]
pub(crate) fn rbf_range(
    x: &[f64],
    sv_by_feature: &[f64],
    n: usize,
    gamma: f64,
    first: usize,
    out: &mut [f64],
) {
    let count = out.len();
    for offset in (0..count).step_by(BLOCK) {
        let start = first + offset;
        let block = &mut out[offset..(offset + BLOCK).min(count)];
        block.fill(0.0);
        let len = block.len();
        let column = |f: usize| &sv_by_feature[f * n + start..f * n + start + len];
        // Four features per pass over the block cut its loads and stores by four; the additions
        // still happen in feature order.
        let mut f = 0;
        while f + 4 <= x.len() {
            let (c0, c1, c2, c3) = (column(f), column(f + 1), column(f + 2), column(f + 3));
            let (x0, x1, x2, x3) = (x[f], x[f + 1], x[f + 2], x[f + 3]);
            let columns = c0.iter().zip(c1).zip(c2).zip(c3);
            for (acc, (((v0, v1), v2), v3)) in block.iter_mut().zip(columns) {
                let (d0, d1, d2, d3) = (x0 - v0, x1 - v1, x2 - v2, x3 - v3);
                *acc = (((*acc + d0 * d0) + d1 * d1) + d2 * d2) + d3 * d3;
            }
            f += 4;
        }
        for (f, &xf) in x.iter().enumerate().skip(f) {
            for (acc, &v) in block.iter_mut().zip(column(f)) {
                let d = xf - v;
                *acc += d * d;
            }
        }
        for v in block.iter_mut() {
            *v = exp_non_positive(-gamma * *v);
        }
    }
}

/// `e^x` for `x ≤ 0`, within 2 ulp of `f64::exp`, branch-free so that loops over it vectorise
/// (the libm call is half of the prediction time otherwise). Values below `e^-708` are
/// returned as `e^-708` instead of subnormals: as kernel values they are indistinguishable from 0.
#[inline(always)]
pub(crate) fn exp_non_positive(x: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // ln 2 split so that n·LN2_HI is exact for the |n| ≤ 1022 used here (fdlibm's constants).
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Adding 1.5·2^52 rounds to an integer held in the low mantissa bits.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let x = x.clamp(-708.0, 0.0);
    let t = x * LOG2_E + ROUND;
    let n = t - ROUND;
    let r = (x - n * LN2_HI) - n * LN2_LO; // |r| ≤ ln2 / 2
    // Taylor polynomial of degree 12: the remainder is below 2e-16 for |r| ≤ ln2 / 2.
    const INV_FACTORIAL: [f64; 13] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
    ];
    let p = INV_FACTORIAL.iter().rev().fold(0.0, |acc, &c| acc * r + c);
    let exponent = (t.to_bits() as i64).wrapping_sub(ROUND.to_bits() as i64);
    p * f64::from_bits(((exponent + 1023) << 52) as u64)
}

/// Sentinel node of the LRU list (index `l` in `prev`/`next`).
const NONE: usize = usize::MAX;

/// LRU cache of variable-length `f32` columns with a bound on the total number of stored floats.
struct ColumnCache {
    columns: Vec<Vec<f32>>,
    /// Doubly linked LRU list over column indices; node `head` is the sentinel.
    prev: Vec<usize>,
    next: Vec<usize>,
    head: usize,
    /// Floats that may still be stored.
    free: usize,
}

impl ColumnCache {
    fn new(l: usize, cache_bytes: usize) -> Self {
        // Like LIBSVM: account for per-column bookkeeping, and always allow two full columns
        // because an SMO step needs both of its columns at once.
        let per_column = (std::mem::size_of::<Vec<f32>>() + 2 * std::mem::size_of::<usize>())
            / std::mem::size_of::<f32>();
        let floats = (cache_bytes / std::mem::size_of::<f32>()).saturating_sub(l * per_column);
        let mut prev = vec![NONE; l + 1];
        let mut next = vec![NONE; l + 1];
        prev[l] = l;
        next[l] = l;
        Self {
            columns: vec![Vec::new(); l],
            prev,
            next,
            head: l,
            free: floats.max(2 * l),
        }
    }

    fn lru_delete(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        self.next[p] = n;
        self.prev[n] = p;
    }

    /// Inserts `i` as the most recently used column.
    fn lru_insert(&mut self, i: usize) {
        let last = self.prev[self.head];
        self.next[i] = self.head;
        self.prev[i] = last;
        self.next[last] = i;
        self.prev[self.head] = i;
    }

    /// Makes column `i` at least `len` long and returns the index from which its entries still
    /// have to be computed (`len` when nothing is missing).
    fn request(&mut self, i: usize, len: usize) -> usize {
        let cached = self.columns[i].len();
        if cached > 0 {
            self.lru_delete(i);
        }
        let start = if len > cached {
            let more = len - cached;
            while self.free < more {
                let oldest = self.next[self.head];
                self.lru_delete(oldest);
                self.free += self.columns[oldest].len();
                self.columns[oldest] = Vec::new();
            }
            self.free -= more;
            // reserve_exact keeps the budget honest (plain growth would double the capacity).
            self.columns[i].reserve_exact(more);
            self.columns[i].resize(len, 0.0);
            cached
        } else {
            len
        };
        self.lru_insert(i);
        start
    }

    /// Exchanges the roles of indices `i` and `j` (used when shrinking reorders variables).
    fn swap_index(&mut self, i: usize, j: usize) {
        if i == j {
            return;
        }
        for k in [i, j] {
            if !self.columns[k].is_empty() {
                self.lru_delete(k);
            }
        }
        self.columns.swap(i, j);
        for k in [i, j] {
            if !self.columns[k].is_empty() {
                self.lru_insert(k);
            }
        }
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        let mut node = self.next[self.head];
        while node != self.head {
            let following = self.next[node];
            let column = &mut self.columns[node];
            if column.len() > lo {
                if column.len() > hi {
                    column.swap(lo, hi);
                } else {
                    // The column covers `lo` but not `hi`: it cannot be fixed, so drop it.
                    self.lru_delete(node);
                    self.free += self.columns[node].len();
                    self.columns[node] = Vec::new();
                }
            }
            node = following;
        }
    }
}

/// The signed RBF kernel matrix `Q_ij = y_i y_j exp(-γ‖x_i − x_j‖²)` of one binary problem, with
/// rows that can be reordered (shrinking) and cached columns.
pub(crate) struct SignedKernel {
    n_features: usize,
    gamma: f64,
    /// Samples, row-major in the solver's current order.
    x: Vec<f64>,
    /// Squared norms of the rows, so `‖a−b‖² = ‖a‖² + ‖b‖² − 2a·b` costs one dot product.
    x_sq: Vec<f64>,
    y: Vec<i8>,
    /// Diagonal `Q_ii`, kept in `f64` like LIBSVM's `QD`.
    diagonal: Vec<f64>,
    cache: ColumnCache,
    /// Exponents of the column being computed, so that the exponentials run as one vector loop.
    exponents: Vec<f64>,
}

impl SignedKernel {
    /// `x` holds `y.len()` rows of `n_features` values.
    pub(crate) fn new(
        x: Vec<f64>,
        n_features: usize,
        y: &[i8],
        gamma: f64,
        cache_bytes: usize,
    ) -> Self {
        let x_sq: Vec<f64> = x.chunks_exact(n_features).map(|r| dot(r, r)).collect();
        let l = y.len();
        let mut kernel = Self {
            n_features,
            gamma,
            x,
            x_sq,
            y: y.to_vec(),
            diagonal: Vec::new(),
            cache: ColumnCache::new(l, cache_bytes),
            exponents: Vec::new(),
        };
        kernel.diagonal = (0..l).map(|i| kernel.kernel(i, i)).collect();
        kernel
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.x[i * self.n_features..(i + 1) * self.n_features]
    }

    fn kernel(&self, i: usize, j: usize) -> f64 {
        let d2 = self.x_sq[i] + self.x_sq[j] - 2.0 * dot(self.row(i), self.row(j));
        (-self.gamma * d2).exp()
    }

    pub(crate) fn diagonal(&self, i: usize) -> f64 {
        self.diagonal[i]
    }

    /// Ensures that column `i` holds at least its first `len` entries.
    pub(crate) fn ensure(&mut self, i: usize, len: usize) {
        let start = self.cache.request(i, len);
        if start < len {
            let mut column = std::mem::take(&mut self.cache.columns[i]);
            let mut exponents = std::mem::take(&mut self.exponents);
            exponents.resize(len - start, 0.0);
            self.fill_column(i, start, &mut exponents, &mut column[start..len]);
            self.cache.columns[i] = column;
            self.exponents = exponents;
        }
    }

    /// `out[k] = y_i y_j K(x_i, x_j)` for `j = start + k`, on the widest vectors the CPU has
    /// (kernel columns are most of the training time).
    fn fill_column(&self, i: usize, start: usize, exponents: &mut [f64], out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, the only feature `fill_column_avx2` is built for.
            return unsafe { self.fill_column_avx2(i, start, exponents, out) };
        }
        self.fill_column_portable(i, start, exponents, out);
    }

    /// [`Self::fill_column_portable`] compiled for 256-bit vectors, bit-identical results.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_column_avx2(
        &self,
        i: usize,
        start: usize,
        exponents: &mut [f64],
        out: &mut [f32],
    ) {
        self.fill_column_portable(i, start, exponents, out);
    }

    #[inline(always)]
    fn fill_column_portable(&self, i: usize, start: usize, exponents: &mut [f64], out: &mut [f32]) {
        let (xi, sq_i) = (self.row(i), self.x_sq[i]);
        let rows = self.x[start * self.n_features..].chunks_exact(self.n_features);
        for ((e, xj), &sq_j) in exponents.iter_mut().zip(rows).zip(&self.x_sq[start..]) {
            *e = -self.gamma * (sq_i + sq_j - 2.0 * dot(xi, xj));
        }
        let yi = f64::from(self.y[i]);
        for ((q, &e), &yj) in out.iter_mut().zip(exponents.iter()).zip(&self.y[start..]) {
            // Rounded to f32 like LIBSVM's Qfloat; the fast exp's last-bit differences vanish there.
            *q = (yi * f64::from(yj) * exp_non_positive(e)) as f32;
        }
    }

    /// Column `i`; valid up to the length last passed to [`Self::ensure`] for it.
    pub(crate) fn column(&self, i: usize) -> &[f32] {
        &self.cache.columns[i]
    }

    /// Ensures and returns the first `len` entries of column `i`.
    pub(crate) fn get(&mut self, i: usize, len: usize) -> &[f32] {
        self.ensure(i, len);
        &self.cache.columns[i][..len]
    }

    pub(crate) fn swap_index(&mut self, i: usize, j: usize) {
        self.cache.swap_index(i, j);
        let d = self.n_features;
        for k in 0..d {
            self.x.swap(i * d + k, j * d + k);
        }
        self.x_sq.swap(i, j);
        self.y.swap(i, j);
        self.diagonal.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        for k in 0..=200_000 {
            let x = -(k as f64) * 700.0 / 200_000.0 - 1e-9 * (k % 7) as f64;
            let (ours, libm) = (exp_non_positive(x), x.exp());
            worst = worst.max(((ours - libm) / libm).abs());
        }
        assert!(worst <= 4.5e-16, "relative error {worst:e}");
        assert_eq!(exp_non_positive(0.0), 1.0);
        assert_eq!(exp_non_positive(-0.0), 1.0);
        assert!(exp_non_positive(-1e6) < 1e-300);
    }

    #[test]
    fn rbf_range_matches_direct_formula() {
        let (d, n) = (5, 300);
        let svs: Vec<f64> = (0..n * d)
            .map(|k| ((k * 37 % 101) as f64 - 50.0) / 17.0)
            .collect();
        let by_feature: Vec<f64> = (0..d)
            .flat_map(|f| (0..n).map(move |s| (f, s)))
            .map(|(f, s)| svs[s * d + f])
            .collect();
        let x = [0.3, -1.0, 2.0, 0.0, 0.7];
        let mut out = vec![0.0; n];
        rbf_range(&x, &by_feature, n, 0.2, 0, &mut out);
        for (s, &k) in out.iter().enumerate() {
            let d2: f64 = svs[s * d..(s + 1) * d]
                .iter()
                .zip(&x)
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            assert!((k - (-0.2 * d2).exp()).abs() <= 1e-15, "sv {s}");
        }
        // Ranges that do not start on a block boundary give the same bits.
        let mut pieces = vec![0.0; n];
        for (first, end) in [(0, 7), (7, 263), (263, 300)] {
            rbf_range(&x, &by_feature, n, 0.2, first, &mut pieces[first..end]);
        }
        assert_eq!(pieces, out);
    }
}
