//! SMO solver of the binary C-SVC dual, a line-by-line port of LIBSVM's `Solver` for C-SVC:
//! second-order working-set selection (WSS3 of Fan, Chen & Lin 2005), shrinking with gradient
//! reconstruction, and the same stopping rule (`m(α) − M(α) < ε`).
//!
//! Following LIBSVM keeps the iterates, and with them the support vectors and decision values,
//! the same as scikit-learn's `SVC`, which our oracle tests check.
//!
//! The dual is `min ½αᵀQα − eᵀα` subject to `yᵀα = 0`, `0 ≤ α_i ≤ C_i`.

use crate::kernel::SignedKernel;

/// Guard for a non-positive curvature in the two-variable subproblem, as LIBSVM's `TAU`.
const TAU: f64 = 1e-12;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Bound {
    Lower,
    Upper,
    Free,
}

/// Solver settings of one binary problem.
#[derive(Clone, Copy)]
pub(crate) struct SolverSettings {
    /// Box bound of positive and of negative samples.
    pub c_positive: f64,
    pub c_negative: f64,
    pub gamma: f64,
    pub tolerance: f64,
    pub cache_bytes: usize,
    pub shrinking: bool,
    /// `None`: LIBSVM's `max(10⁷, 100·l)`.
    pub max_iterations: Option<usize>,
}

/// Input of one binary problem.
pub(crate) struct BinaryProblem {
    /// `y.len()` rows, row-major.
    pub x: Vec<f64>,
    pub n_features: usize,
    /// +1 or −1 per row.
    pub y: Vec<i8>,
    pub settings: SolverSettings,
}

/// Result of one binary problem.
pub(crate) struct BinarySolution {
    /// `y_i α_i` in input order.
    pub coefficients: Vec<f64>,
    /// Decision function is `Σ coef_i K(x_i, x) − rho`.
    pub rho: f64,
    pub objective: f64,
    pub iterations: usize,
    pub reached_max_iterations: bool,
}

struct Solver {
    l: usize,
    active_size: usize,
    y: Vec<i8>,
    /// Gradient of the dual objective, `Qα − e`.
    g: Vec<f64>,
    /// `Σ_{j at upper bound} C_j Q_ij`, the part of the gradient that shrinking must restore.
    g_bar: Vec<f64>,
    alpha: Vec<f64>,
    status: Vec<Bound>,
    /// Original position of each (possibly swapped) variable.
    active_set: Vec<usize>,
    q: SignedKernel,
    c_positive: f64,
    c_negative: f64,
    eps: f64,
    unshrink: bool,
}

impl Solver {
    fn c(&self, i: usize) -> f64 {
        if self.y[i] > 0 {
            self.c_positive
        } else {
            self.c_negative
        }
    }

    fn update_status(&mut self, i: usize) {
        self.status[i] = if self.alpha[i] >= self.c(i) {
            Bound::Upper
        } else if self.alpha[i] <= 0.0 {
            Bound::Lower
        } else {
            Bound::Free
        };
    }

    fn swap_index(&mut self, i: usize, j: usize) {
        self.q.swap_index(i, j);
        self.y.swap(i, j);
        self.g.swap(i, j);
        self.status.swap(i, j);
        self.alpha.swap(i, j);
        self.active_set.swap(i, j);
        self.g_bar.swap(i, j);
    }

    /// Restores the gradient of shrunk variables from `g_bar` and the free variables.
    fn reconstruct_gradient(&mut self) {
        let (active, l) = (self.active_size, self.l);
        if active == l {
            return;
        }
        for j in active..l {
            self.g[j] = self.g_bar[j] - 1.0;
        }
        let n_free = (0..active)
            .filter(|&j| self.status[j] == Bound::Free)
            .count();
        // Pick the cheaper loop order, as LIBSVM does: columns of the inactive or of the free ones.
        if n_free * l > 2 * active * (l - active) {
            for i in active..l {
                let qi = self.q.get(i, active);
                let free = self.status.iter().zip(&self.alpha).zip(qi);
                for ((_, &alpha_j), &q) in free.filter(|((s, _), _)| **s == Bound::Free) {
                    self.g[i] += alpha_j * f64::from(q);
                }
            }
        } else {
            for i in 0..active {
                if self.status[i] == Bound::Free {
                    let qi = self.q.get(i, l);
                    let alpha_i = self.alpha[i];
                    for (g, &q) in self.g[active..l].iter_mut().zip(&qi[active..l]) {
                        *g += alpha_i * f64::from(q);
                    }
                }
            }
        }
    }

    /// WSS3: `i` maximally violates the KKT conditions, `j` maximises the second-order decrease.
    /// `None` when the maximal violation is below `eps` (optimal).
    // Index loops over the parallel arrays y, status, g and the column keep this a recognisable
    // port of LIBSVM's select_working_set.
    #[allow(clippy::needless_range_loop)]
    fn select_working_set(&mut self) -> Option<(usize, usize)> {
        let n = self.active_size;
        let mut g_max = f64::NEG_INFINITY;
        let mut g_max_idx = None;
        for t in 0..n {
            if self.y[t] > 0 {
                if self.status[t] != Bound::Upper && -self.g[t] >= g_max {
                    g_max = -self.g[t];
                    g_max_idx = Some(t);
                }
            } else if self.status[t] != Bound::Lower && self.g[t] >= g_max {
                g_max = self.g[t];
                g_max_idx = Some(t);
            }
        }
        let i = g_max_idx?;
        let yi = f64::from(self.y[i]);
        let qd_i = self.q.diagonal(i);
        self.q.ensure(i, n);
        let qi = self.q.column(i);
        let mut g_max2 = f64::NEG_INFINITY;
        let mut g_min_idx = None;
        let mut obj_diff_min = f64::INFINITY;
        for j in 0..n {
            let (grad_diff, sign) = if self.y[j] > 0 {
                if self.status[j] == Bound::Lower {
                    continue;
                }
                if self.g[j] >= g_max2 {
                    g_max2 = self.g[j];
                }
                (g_max + self.g[j], -1.0)
            } else {
                if self.status[j] == Bound::Upper {
                    continue;
                }
                if -self.g[j] >= g_max2 {
                    g_max2 = -self.g[j];
                }
                (g_max - self.g[j], 1.0)
            };
            if grad_diff > 0.0 {
                let quad_coef = qd_i + self.q.diagonal(j) + sign * 2.0 * yi * f64::from(qi[j]);
                let obj_diff =
                    -(grad_diff * grad_diff) / if quad_coef > 0.0 { quad_coef } else { TAU };
                if obj_diff <= obj_diff_min {
                    g_min_idx = Some(j);
                    obj_diff_min = obj_diff;
                }
            }
        }
        if g_max + g_max2 < self.eps {
            return None;
        }
        g_min_idx.map(|j| (i, j))
    }

    fn be_shrunk(&self, i: usize, g_max1: f64, g_max2: f64) -> bool {
        match self.status[i] {
            Bound::Upper => -self.g[i] > if self.y[i] > 0 { g_max1 } else { g_max2 },
            Bound::Lower => self.g[i] > if self.y[i] > 0 { g_max2 } else { g_max1 },
            Bound::Free => false,
        }
    }

    fn do_shrinking(&mut self) {
        let mut g_max1 = f64::NEG_INFINITY; // max { -y_i ∇f(α)_i : i in I_up(α) }
        let mut g_max2 = f64::NEG_INFINITY; // max { y_i ∇f(α)_i : i in I_low(α) }
        for i in 0..self.active_size {
            let (up, low) = if self.y[i] > 0 {
                (-self.g[i], self.g[i])
            } else {
                (self.g[i], -self.g[i])
            };
            // For y = +1, I_up means not at upper bound; for y = −1, not at lower bound.
            let (in_up, in_low) = if self.y[i] > 0 {
                (
                    self.status[i] != Bound::Upper,
                    self.status[i] != Bound::Lower,
                )
            } else {
                (
                    self.status[i] != Bound::Lower,
                    self.status[i] != Bound::Upper,
                )
            };
            if in_up && up >= g_max1 {
                g_max1 = up;
            }
            if in_low && low >= g_max2 {
                g_max2 = low;
            }
        }
        if !self.unshrink && g_max1 + g_max2 <= self.eps * 10.0 {
            self.unshrink = true;
            self.reconstruct_gradient();
            self.active_size = self.l;
        }
        let mut i = 0;
        while i < self.active_size {
            if self.be_shrunk(i, g_max1, g_max2) {
                self.active_size -= 1;
                while self.active_size > i {
                    if !self.be_shrunk(self.active_size, g_max1, g_max2) {
                        self.swap_index(i, self.active_size);
                        break;
                    }
                    self.active_size -= 1;
                }
            }
            i += 1;
        }
    }

    /// Analytic solution of the two-variable subproblem on `(i, j)`, then gradient updates.
    fn take_step(&mut self, i: usize, j: usize) {
        let n = self.active_size;
        self.q.ensure(i, n);
        self.q.ensure(j, n);
        let (c_i, c_j) = (self.c(i), self.c(j));
        let (old_alpha_i, old_alpha_j) = (self.alpha[i], self.alpha[j]);
        let q_ij = f64::from(self.q.column(i)[j]);
        let (qd_i, qd_j) = (self.q.diagonal(i), self.q.diagonal(j));
        let (mut a_i, mut a_j) = (old_alpha_i, old_alpha_j);
        if self.y[i] != self.y[j] {
            let mut quad_coef = qd_i + qd_j + 2.0 * q_ij;
            if quad_coef <= 0.0 {
                quad_coef = TAU;
            }
            let delta = (-self.g[i] - self.g[j]) / quad_coef;
            let diff = a_i - a_j;
            a_i += delta;
            a_j += delta;
            if diff > 0.0 {
                if a_j < 0.0 {
                    a_j = 0.0;
                    a_i = diff;
                }
            } else if a_i < 0.0 {
                a_i = 0.0;
                a_j = -diff;
            }
            if diff > c_i - c_j {
                if a_i > c_i {
                    a_i = c_i;
                    a_j = c_i - diff;
                }
            } else if a_j > c_j {
                a_j = c_j;
                a_i = c_j + diff;
            }
        } else {
            let mut quad_coef = qd_i + qd_j - 2.0 * q_ij;
            if quad_coef <= 0.0 {
                quad_coef = TAU;
            }
            let delta = (self.g[i] - self.g[j]) / quad_coef;
            let sum = a_i + a_j;
            a_i -= delta;
            a_j += delta;
            if sum > c_i {
                if a_i > c_i {
                    a_i = c_i;
                    a_j = sum - c_i;
                }
            } else if a_j < 0.0 {
                a_j = 0.0;
                a_i = sum;
            }
            if sum > c_j {
                if a_j > c_j {
                    a_j = c_j;
                    a_i = sum - c_j;
                }
            } else if a_i < 0.0 {
                a_i = 0.0;
                a_j = sum;
            }
        }
        self.alpha[i] = a_i;
        self.alpha[j] = a_j;

        let delta_i = a_i - old_alpha_i;
        let delta_j = a_j - old_alpha_j;
        {
            let (qi, qj) = (&self.q.column(i)[..n], &self.q.column(j)[..n]);
            for ((g, &qik), &qjk) in self.g[..n].iter_mut().zip(qi).zip(qj) {
                *g += f64::from(qik) * delta_i + f64::from(qjk) * delta_j;
            }
        }

        for (k, c_k) in [(i, c_i), (j, c_j)] {
            let was_upper = self.status[k] == Bound::Upper;
            self.update_status(k);
            if was_upper != (self.status[k] == Bound::Upper) {
                let l = self.l;
                let sign = if was_upper { -c_k } else { c_k };
                let qk = self.q.get(k, l);
                for (gb, &q) in self.g_bar.iter_mut().zip(qk) {
                    *gb += sign * f64::from(q);
                }
            }
        }
    }

    fn calculate_rho(&self) -> f64 {
        let (mut ub, mut lb) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut n_free, mut sum_free) = (0usize, 0.0);
        for i in 0..self.active_size {
            let yg = f64::from(self.y[i]) * self.g[i];
            match (self.status[i], self.y[i] > 0) {
                (Bound::Upper, false) | (Bound::Lower, true) => ub = ub.min(yg),
                (Bound::Upper, true) | (Bound::Lower, false) => lb = lb.max(yg),
                (Bound::Free, _) => {
                    n_free += 1;
                    sum_free += yg;
                }
            }
        }
        if n_free > 0 {
            sum_free / n_free as f64
        } else {
            (ub + lb) / 2.0
        }
    }
}

/// Solves one binary C-SVC problem from `α = 0`.
pub(crate) fn solve(problem: BinaryProblem) -> BinarySolution {
    let l = problem.y.len();
    let settings = problem.settings;
    let max_iterations = settings.max_iterations.unwrap_or(10_000_000.max(100 * l));
    let q = SignedKernel::new(
        problem.x,
        problem.n_features,
        &problem.y,
        settings.gamma,
        settings.cache_bytes,
    );
    let mut s = Solver {
        l,
        active_size: l,
        y: problem.y,
        g: vec![-1.0; l],
        g_bar: vec![0.0; l],
        alpha: vec![0.0; l],
        status: vec![Bound::Lower; l],
        active_set: (0..l).collect(),
        q,
        c_positive: settings.c_positive,
        c_negative: settings.c_negative,
        eps: settings.tolerance,
        unshrink: false,
    };

    let mut iterations = 0;
    let mut counter = l.min(1000) + 1;
    while iterations < max_iterations {
        counter -= 1;
        if counter == 0 {
            counter = l.min(1000);
            if settings.shrinking {
                s.do_shrinking();
            }
        }
        let (i, j) = match s.select_working_set() {
            Some(pair) => pair,
            None => {
                // Optimal on the active set: restore the whole problem and check again.
                s.reconstruct_gradient();
                s.active_size = l;
                match s.select_working_set() {
                    Some(pair) => {
                        counter = 1; // shrink again at the next iteration
                        pair
                    }
                    None => break,
                }
            }
        };
        iterations += 1;
        s.take_step(i, j);
    }
    let reached_max_iterations = iterations >= max_iterations;
    if reached_max_iterations && s.active_size < l {
        s.reconstruct_gradient();
        s.active_size = l;
    }

    let rho = s.calculate_rho();
    let objective = s
        .alpha
        .iter()
        .zip(&s.g)
        .map(|(a, g)| a * (g - 1.0))
        .sum::<f64>()
        / 2.0;
    let mut coefficients = vec![0.0; l];
    for k in 0..l {
        coefficients[s.active_set[k]] = s.alpha[k] * f64::from(s.y[k]);
    }
    BinarySolution {
        coefficients,
        rho,
        objective,
        iterations,
        reached_max_iterations,
    }
}
