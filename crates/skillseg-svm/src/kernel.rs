//! RBF kernel and the column cache of the SMO solver.
//!
//! The cache follows LIBSVM's `Cache`: columns of the signed kernel matrix `Q_ij = y_i y_j K_ij`
//! are stored as `f32` (halving memory, as LIBSVM's `Qfloat`), each column only as long as it was
//! requested (shrinking asks for the active prefix), evicted least recently used first when the
//! byte budget is exhausted.

/// Dot product with four independent accumulators so the compiler can vectorise the loop.
#[inline]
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

/// Squared Euclidean distance, vectorisable like [`dot`]. Used at prediction, where computing the
/// difference directly (as LIBSVM's `k_function` does) is more accurate than the norm expansion.
#[inline]
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| (x - y) * (x - y))
        .sum();
    let mut acc = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            let d = x[k] - y[k];
            acc[k] += d * d;
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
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
            let yi = f64::from(self.y[i]);
            let mut column = std::mem::take(&mut self.cache.columns[i]);
            for (j, q) in column.iter_mut().enumerate().take(len).skip(start) {
                *q = (yi * f64::from(self.y[j]) * self.kernel(i, j)) as f32;
            }
            self.cache.columns[i] = column;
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
