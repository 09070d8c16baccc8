//! A small dense two-phase simplex for the tiny linear programs of the position phase and the contact
//! construction (7–13 equality rows, ≤ 40 columns). A generic interior-point solve costs ~100 µs; this
//! costs a few µs and allocates nothing once its workspace has grown, so it can run once per face set.
//!
//! Standard form: minimise c·x subject to A x = b, x ≥ 0. Bland's rule makes it terminate.

use crate::core::tolerance::{LP_PIVOT, LP_TOL, ROUNDOFF};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LpStatus {
    Optimal,
    Infeasible,
    Unbounded,
    /// The iteration guard tripped (numerical trouble); treated as "no answer" by callers.
    Stalled,
}

/// Reusable tableau; keep one per thread.
#[derive(Default, Clone, Debug)]
pub struct Simplex {
    t: Vec<f64>,
    basis: Vec<usize>,
    rows: usize,
    cols: usize,
    width: usize,
    phase1_residual: f64,
    /// Workspace of [`Self::refined_solution_with`]: the basis matrix (row-major) and right-hand side.
    lu: Vec<f64>,
    rhs: Vec<f64>,
    /// Copy of the pivot row during a pivot.
    prow: Vec<f64>,
}

impl Simplex {
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves the LP. `a` is row-major `rows × cols`. With `cost = None` only feasibility is decided
    /// (phase 1). `feas_tol` bounds the sum of infeasibilities accepted as feasible.
    pub fn solve(
        &mut self,
        a: &[f64],
        b: &[f64],
        cost: Option<&[f64]>,
        rows: usize,
        cols: usize,
        feas_tol: f64,
    ) -> LpStatus {
        debug_assert_eq!(a.len(), rows * cols);
        self.solve_with(|i, j| a[i * cols + j], b, cost, rows, cols, feas_tol)
    }

    /// [`Self::solve`] with the coefficient A_ij given by `a(i, j)`, so that callers holding another
    /// layout (column-major models) need no copy.
    pub fn solve_with(
        &mut self,
        a: impl Fn(usize, usize) -> f64,
        b: &[f64],
        cost: Option<&[f64]>,
        rows: usize,
        cols: usize,
        feas_tol: f64,
    ) -> LpStatus {
        debug_assert_eq!(b.len(), rows);
        self.rows = rows;
        self.cols = cols;
        self.width = cols + rows + 1;
        let w = self.width;
        self.t.clear();
        self.t.resize((rows + 1) * w, 0.0);
        self.basis.clear();
        for i in 0..rows {
            let sign = if b[i] < 0.0 { -1.0 } else { 1.0 };
            let row = &mut self.t[i * w..(i + 1) * w];
            for j in 0..cols {
                row[j] = sign * a(i, j);
            }
            row[cols + i] = 1.0;
            row[w - 1] = sign * b[i];
            self.basis.push(cols + i);
        }
        // Phase-1 reduced costs: minimise the sum of artificials.
        for j in 0..cols {
            let s: f64 = (0..rows).map(|i| self.t[i * w + j]).sum();
            self.t[rows * w + j] = -s;
        }
        let s: f64 = (0..rows).map(|i| self.t[i * w + w - 1]).sum();
        self.t[rows * w + w - 1] = -s;
        match self.iterate(cols + rows) {
            LpStatus::Optimal => {}
            other => return other,
        }
        // The tableau's own objective carries the rounding of every pivot (1e-8 seen on these
        // LPs); recompute the infeasibility from the original data with the final basis instead,
        // so that the decision does not depend on the pivot order (i.e. on how faces are numbered).
        self.phase1_residual = self.basis_infeasibility(&a, b).unwrap_or(-self.t[rows * w + w - 1]);
        if self.phase1_residual > feas_tol {
            return LpStatus::Infeasible;
        }
        self.drive_out_artificials();
        let Some(c) = cost else { return LpStatus::Optimal };
        for j in 0..w {
            self.t[rows * w + j] = 0.0;
        }
        for j in 0..cols {
            self.t[rows * w + j] = c[j];
        }
        for i in 0..rows {
            let bj = self.basis[i];
            if bj < cols && c[bj] != 0.0 {
                let cb = c[bj];
                for j in 0..w {
                    self.t[rows * w + j] -= cb * self.t[i * w + j];
                }
            }
        }
        self.iterate(cols)
    }

    /// Writes the primal solution of the last solve into `x` (length `cols`).
    pub fn solution(&self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        for (i, &bj) in self.basis.iter().enumerate() {
            if bj < self.cols {
                x[bj] = self.t[i * self.width + self.width - 1].max(0.0);
            }
        }
    }

    /// Σ of artificial basics plus negative parts of original basics, from a fresh factorisation of
    /// the final basis (so the decision does not carry the tableau's accumulated rounding).
    fn basis_infeasibility(&mut self, a: &impl Fn(usize, usize) -> f64, b: &[f64]) -> Option<f64> {
        if !self.basic_values(a, b) {
            return None;
        }
        let cols = self.cols;
        Some(
            self.basis
                .iter()
                .zip(&self.rhs)
                .map(|(&j, &v)| if j >= cols { v.abs() } else { (-v).max(0.0) })
                .sum(),
        )
    }

    /// Recomputes the basic solution from the original data with a fresh LU factorisation of the final
    /// basis. Long pivot sequences accumulate rounding in the tableau; this restores full accuracy of
    /// A x = b (to the basis' conditioning). Returns false if the basis is singular. A_ij is `a(i, j)`.
    pub fn refined_solution_with(&mut self, a: impl Fn(usize, usize) -> f64, b: &[f64], x: &mut [f64]) -> bool {
        if !self.basic_values(&a, b) {
            return false;
        }
        let n = self.cols;
        x.iter_mut().for_each(|v| *v = 0.0);
        for (k, &j) in self.basis.iter().enumerate() {
            if j < n {
                x[j] = self.rhs[k].max(0.0);
            }
        }
        true
    }

    /// B⁻¹ b into `self.rhs`, B the final basis' original columns (an artificial column is ±e_i, its
    /// sign that of the row flip made for b_i < 0). Gaussian elimination with partial pivoting in a
    /// reused workspace: no allocation once it has grown.
    fn basic_values(&mut self, a: &impl Fn(usize, usize) -> f64, b: &[f64]) -> bool {
        let (m, n) = (self.rows, self.cols);
        self.lu.clear();
        for i in 0..m {
            for &j in &self.basis {
                self.lu.push(if j < n {
                    a(i, j)
                } else if i == j - n {
                    if b[i] < 0.0 {
                        -1.0
                    } else {
                        1.0
                    }
                } else {
                    0.0
                });
            }
        }
        self.rhs.clear();
        self.rhs.extend_from_slice(b);
        let (lu, rhs) = (&mut self.lu, &mut self.rhs);
        for k in 0..m {
            let Some(p) = (k..m).max_by(|&r, &s| lu[r * m + k].abs().total_cmp(&lu[s * m + k].abs())) else {
                return false;
            };
            if lu[p * m + k] == 0.0 {
                return false;
            }
            if p != k {
                for j in 0..m {
                    lu.swap(k * m + j, p * m + j);
                }
                rhs.swap(k, p);
            }
            let pivot = lu[k * m + k];
            for r in k + 1..m {
                let f = lu[r * m + k] / pivot;
                if f != 0.0 {
                    for j in k..m {
                        lu[r * m + j] -= f * lu[k * m + j];
                    }
                    rhs[r] -= f * rhs[k];
                }
            }
        }
        for k in (0..m).rev() {
            let s: f64 = (k + 1..m).map(|j| lu[k * m + j] * rhs[j]).sum();
            rhs[k] = (rhs[k] - s) / lu[k * m + k];
        }
        true
    }

    /// Pivots with Bland's rule over entering columns `0..allowed`.
    fn iterate(&mut self, allowed: usize) -> LpStatus {
        let (rows, w) = (self.rows, self.width);
        let guard = 50 * (rows + allowed) + 100;
        for _ in 0..guard {
            let obj = rows * w;
            let Some(enter) = (0..allowed).find(|&j| self.t[obj + j] < -LP_TOL) else {
                return LpStatus::Optimal;
            };
            let mut leave: Option<usize> = None;
            let mut best = f64::INFINITY;
            for i in 0..rows {
                let aij = self.t[i * w + enter];
                if aij > LP_PIVOT {
                    let ratio = self.t[i * w + w - 1] / aij;
                    let better = match leave {
                        None => true,
                        Some(l) => {
                            ratio < best - ROUNDOFF || (ratio <= best + ROUNDOFF && self.basis[i] < self.basis[l])
                        }
                    };
                    if better {
                        best = ratio;
                        leave = Some(i);
                    }
                }
            }
            let Some(leave) = leave else { return LpStatus::Unbounded };
            self.pivot(leave, enter);
        }
        LpStatus::Stalled
    }

    fn pivot(&mut self, r: usize, c: usize) {
        let w = self.width;
        let p = self.t[r * w + c];
        self.t[r * w..(r + 1) * w].iter_mut().for_each(|v| *v /= p);
        // the pivot row beside the tableau, so that every other row is one plain slice update
        self.prow.clear();
        self.prow.extend_from_slice(&self.t[r * w..(r + 1) * w]);
        for (i, row) in self.t.chunks_exact_mut(w).enumerate() {
            let f = row[c];
            if i != r && f != 0.0 {
                for (v, &q) in row.iter_mut().zip(&self.prow) {
                    *v -= f * q;
                }
            }
        }
        self.basis[r] = c;
    }

    /// After phase 1, replaces artificial basics (at value ~0) by original columns where possible,
    /// so that phase 2 never lets an artificial become positive again.
    fn drive_out_artificials(&mut self) {
        let w = self.width;
        for i in 0..self.rows {
            if self.basis[i] >= self.cols {
                if let Some(j) = (0..self.cols).find(|&j| self.t[i * w + j].abs() > LP_PIVOT) {
                    self.pivot(i, j);
                }
            }
        }
    }
}

/// The other small LP form: maximise c·x subject to A x ≤ b, x ≥ 0, with b ≥ 0, so that x = 0 is a
/// vertex and no first phase is needed. A dictionary (Tucker) tableau of (rows + 1) × (cols + 1):
/// the slacks stay implicit, so a pivot costs rows × cols, not rows × (rows + cols). The contact
/// search's linearised steps (about 50 rows, 17 columns) solve in a few µs. Dantzig's rule, then
/// Bland's.
#[derive(Default, Clone, Debug)]
pub struct Dictionary {
    /// Row-major: row i < rows is basic variable `basic[i]` = t[i][cols] − Σ_j t[i][j] x_nonbasic[j];
    /// row `rows` is the objective ζ + Σ_j t[rows][j] x_nonbasic[j], with −ζ in its last entry (so that
    /// one update rule serves every row).
    t: Vec<f64>,
    /// Labels: 0..cols are the variables, cols.. the slacks of the rows.
    basic: Vec<usize>,
    nonbasic: Vec<usize>,
    rows: usize,
    cols: usize,
}

impl Dictionary {
    /// Maximises `c`·x over A x ≤ `b`, x ≥ 0 (`a` row-major rows × cols, every b_i ≥ 0), writing the
    /// optimal x into `x` (length cols) and returning the optimum.
    pub fn maximise(&mut self, a: &[f64], b: &[f64], c: &[f64], x: &mut [f64]) -> Result<f64, LpStatus> {
        let (rows, cols) = (b.len(), c.len());
        debug_assert!(a.len() == rows * cols && x.len() == cols && b.iter().all(|&v| v >= 0.0));
        (self.rows, self.cols) = (rows, cols);
        let w = cols + 1;
        self.t.clear();
        for i in 0..rows {
            self.t.extend_from_slice(&a[i * cols..(i + 1) * cols]);
            self.t.push(b[i]);
        }
        self.t.extend_from_slice(c);
        self.t.push(0.0);
        self.basic.clear();
        self.basic.extend(cols..cols + rows);
        self.nonbasic.clear();
        self.nonbasic.extend(0..cols);
        let obj = rows * w;
        let dantzig = 2 * (rows + cols);
        for pivots in 0..50 * (rows + cols) + 100 {
            // entering: the largest reduced cost (few pivots), after `dantzig` pivots the smallest label
            // with a positive one (Bland: no cycling on degenerate vertices)
            let positive = (0..cols).filter(|&j| self.t[obj + j] > LP_TOL);
            let enter = if pivots < dantzig {
                positive.max_by(|&i, &j| self.t[obj + i].total_cmp(&self.t[obj + j]))
            } else {
                positive.min_by_key(|&j| self.nonbasic[j])
            };
            let Some(j) = enter else {
                x.iter_mut().for_each(|v| *v = 0.0);
                for (i, &l) in self.basic.iter().enumerate() {
                    if l < cols {
                        x[l] = self.t[i * w + cols].max(0.0);
                    }
                }
                return Ok(-self.t[obj + cols]);
            };
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..rows {
                let aij = self.t[i * w + j];
                if aij > LP_PIVOT {
                    let ratio = self.t[i * w + cols] / aij;
                    let better = leave.is_none_or(|(l, best)| {
                        ratio < best - ROUNDOFF || (ratio <= best + ROUNDOFF && self.basic[i] < self.basic[l])
                    });
                    if better {
                        leave = Some((i, ratio));
                    }
                }
            }
            let Some((r, _)) = leave else {
                return Err(LpStatus::Unbounded);
            };
            self.pivot(r, j);
        }
        Err(LpStatus::Stalled)
    }

    /// Exchanges basic `r` and nonbasic `j`: x_j = (b_r − Σ_{k≠j} a_rk x_k − s_r)/a_rj substituted in
    /// every other row and the objective.
    fn pivot(&mut self, r: usize, j: usize) {
        let w = self.cols + 1;
        let p = self.t[r * w + j];
        // the pivot row becomes that of x_j, its entry j the coefficient of the leaving variable
        self.t[r * w + j] = 1.0;
        let inv = 1.0 / p;
        self.t[r * w..(r + 1) * w].iter_mut().for_each(|v| *v *= inv);
        let (before, rest) = self.t.split_at_mut(r * w);
        let (prow, after) = rest.split_at_mut(w);
        for row in before.chunks_exact_mut(w).chain(after.chunks_exact_mut(w)) {
            let f = row[j];
            if f != 0.0 {
                // entry j starts at 0 so that the plain update leaves −f · (1/p) there
                row[j] = 0.0;
                for (v, q) in row.iter_mut().zip(prow.iter()) {
                    *v -= f * q;
                }
            }
        }
        std::mem::swap(&mut self.basic[r], &mut self.nonbasic[j]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_textbook_lp() {
        // min -x - y  s.t. x + 2y + s1 = 4, 3x + y + s2 = 6  → x = 1.6, y = 1.2
        let a = [1.0, 2.0, 1.0, 0.0, 3.0, 1.0, 0.0, 1.0];
        let mut s = Simplex::new();
        assert_eq!(
            s.solve(&a, &[4.0, 6.0], Some(&[-1.0, -1.0, 0.0, 0.0]), 2, 4, 1e-12),
            LpStatus::Optimal
        );
        let mut x = [0.0; 4];
        s.solution(&mut x);
        assert!((x[0] - 1.6).abs() < 1e-12 && (x[1] - 1.2).abs() < 1e-12, "{x:?}");
    }

    #[test]
    fn detects_infeasible_and_unbounded() {
        let mut s = Simplex::new();
        // x + y = -1 with x, y >= 0
        assert_eq!(s.solve(&[1.0, 1.0], &[-1.0], None, 1, 2, 1e-12), LpStatus::Infeasible);
        // min -x s.t. x - y = 1
        assert_eq!(
            s.solve(&[1.0, -1.0], &[1.0], Some(&[-1.0, 0.0]), 1, 2, 1e-12),
            LpStatus::Unbounded
        );
    }

    #[test]
    fn handles_redundant_rows() {
        // x + y = 1 twice; min x → x = 0, y = 1
        let mut s = Simplex::new();
        assert_eq!(
            s.solve(&[1.0, 1.0, 1.0, 1.0], &[1.0, 1.0], Some(&[1.0, 0.0]), 2, 2, 1e-12),
            LpStatus::Optimal
        );
        let mut x = [0.0; 2];
        s.solution(&mut x);
        assert!(x[0].abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn dictionary_maximises_over_inequalities() {
        // max x + y s.t. x + 2y ≤ 4, 3x + y ≤ 6 → (1.6, 1.2), 2.8
        let mut d = Dictionary::default();
        let mut x = [0.0; 2];
        let z = d
            .maximise(&[1.0, 2.0, 3.0, 1.0], &[4.0, 6.0], &[1.0, 1.0], &mut x)
            .unwrap();
        assert!(
            (z - 2.8).abs() < 1e-12 && (x[0] - 1.6).abs() < 1e-12 && (x[1] - 1.2).abs() < 1e-12,
            "{z} {x:?}"
        );
        // degenerate start (a zero bound) and a redundant row: max y s.t. y − x ≤ 0, x ≤ 1, x + y ≤ 2, x + y ≤ 3
        let a = [-1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0];
        let z = d.maximise(&a, &[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0], &mut x).unwrap();
        assert!(
            (z - 1.0).abs() < 1e-12 && (x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12,
            "{z} {x:?}"
        );
        assert_eq!(
            d.maximise(&[1.0, -1.0], &[1.0], &[0.0, 1.0], &mut x),
            Err(LpStatus::Unbounded)
        );
    }
}
