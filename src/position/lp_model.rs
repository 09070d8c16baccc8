//! Builds the small LPs of the position phase from geometric pieces: points on (inset) faces as convex
//! combinations of their vertices, scalars times fixed vectors, and vector equations between them.
//! Everything is in scaled coordinates (x − c_m) / r_max so that tolerances are scale-free.

use crate::geom::Vec3;
use crate::lp::{LpStatus, Simplex};

/// Sign constraint of a scalar unknown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    NonNegative,
    Free,
}

/// One LP being assembled: `groups` vector equations (3 rows each) then `scalar_rows` scalar rows.
/// Columns are added one at a time; a free scalar costs two columns (x⁺ − x⁻).
#[derive(Default, Debug)]
pub struct LpModel {
    groups: usize,
    scalar_rows: usize,
    /// Column-major coefficients, `rows()` entries per column.
    cols: Vec<f64>,
    ncols: usize,
    b: Vec<f64>,
    cost: Vec<f64>,
    a: Vec<f64>,
    x: Vec<f64>,
    simplex: Simplex,
    /// Free scalars whose square is added to the objective (turns the LP into a QP).
    squares: Vec<Scalar>,
}

/// Handle to a face point's columns: the convex weights of its polygon's vertices.
#[derive(Clone, Copy, Debug)]
pub struct FacePoint {
    first_col: usize,
    count: usize,
}

/// Handle to a scalar unknown's columns.
#[derive(Clone, Copy, Debug)]
pub struct Scalar {
    col: usize,
    sign: Sign,
}

impl LpModel {
    /// Starts a model with `groups` vector equations and `scalar_rows` scalar equations, all = 0.
    pub fn reset(&mut self, groups: usize, scalar_rows: usize) {
        self.groups = groups;
        self.scalar_rows = scalar_rows;
        self.cols.clear();
        self.ncols = 0;
        self.b.clear();
        self.b.resize(self.rows(), 0.0);
        self.cost.clear();
        self.squares.clear();
    }

    fn rows(&self) -> usize {
        3 * self.groups + self.scalar_rows
    }

    fn new_col(&mut self) -> usize {
        let r = self.rows();
        self.cols.resize(self.cols.len() + r, 0.0);
        self.cost.push(0.0);
        self.ncols += 1;
        self.ncols - 1
    }

    fn col_mut(&mut self, col: usize) -> &mut [f64] {
        let r = self.rows();
        &mut self.cols[col * r..(col + 1) * r]
    }

    /// A point on a convex polygon (`vertices`), with its convexity row `convex_row` (Σ weights = 1).
    pub fn face_point(&mut self, vertices: &[Vec3], convex_row: usize) -> FacePoint {
        let first = self.ncols;
        for _ in vertices {
            let c = self.new_col();
            let g = 3 * self.groups;
            self.col_mut(c)[g + convex_row] = 1.0;
        }
        self.b[3 * self.groups + convex_row] = 1.0;
        FacePoint { first_col: first, count: vertices.len() }
    }

    pub fn scalar(&mut self, sign: Sign) -> Scalar {
        let col = self.new_col();
        if sign == Sign::Free {
            self.new_col();
        }
        Scalar { col, sign }
    }

    /// Adds `factor · P` to vector equation `group`, P the face point over `vertices`.
    pub fn add_point(&mut self, group: usize, p: FacePoint, vertices: &[Vec3], factor: f64) {
        debug_assert_eq!(p.count, vertices.len());
        for (k, v) in vertices.iter().enumerate() {
            let col = self.col_mut(p.first_col + k);
            for d in 0..3 {
                col[3 * group + d] += factor * v[d];
            }
        }
    }

    /// Adds the image of P under a linear map given per vertex: Σ_k w_k · image(v_k) to `group`.
    pub fn add_point_mapped(&mut self, group: usize, p: FacePoint, vertices: &[Vec3], image: impl Fn(&Vec3) -> Vec3) {
        for (k, v) in vertices.iter().enumerate() {
            let im = image(v);
            let col = self.col_mut(p.first_col + k);
            for d in 0..3 {
                col[3 * group + d] += im[d];
            }
        }
    }

    /// Adds `s · v` to vector equation `group`.
    pub fn add_scalar(&mut self, group: usize, s: Scalar, v: &Vec3) {
        let cols = if s.sign == Sign::Free { 2 } else { 1 };
        for (j, sgn) in [1.0, -1.0].into_iter().take(cols).enumerate() {
            let col = self.col_mut(s.col + j);
            for d in 0..3 {
                col[3 * group + d] += sgn * v[d];
            }
        }
    }

    /// Sets the right-hand side of vector equation `group` (default 0).
    pub fn set_rhs(&mut self, group: usize, v: &Vec3) {
        for d in 0..3 {
            self.b[3 * group + d] = v[d];
        }
    }

    /// Adds `weight · s` to the objective (minimised).
    pub fn cost_scalar(&mut self, s: Scalar, weight: f64) {
        self.cost[s.col] += weight;
        if s.sign == Sign::Free {
            self.cost[s.col + 1] -= weight;
        }
    }

    /// Adds `Σ_k w_k · f(v_k)` (a linear functional of P) to the objective.
    pub fn cost_point(&mut self, p: FacePoint, vertices: &[Vec3], f: impl Fn(&Vec3) -> f64) {
        for (k, v) in vertices.iter().enumerate() {
            self.cost[p.first_col + k] += f(v);
        }
    }

    /// Adds s² to the objective (s must be free). A model with squares is solved as a QP.
    pub fn cost_square(&mut self, s: Scalar) {
        debug_assert_eq!(s.sign, Sign::Free);
        self.squares.push(s);
    }

    /// Whether any cost has been set.
    pub fn has_cost(&self) -> bool {
        self.cost.iter().any(|&c| c != 0.0)
    }

    /// Solves; `optimise` false decides feasibility only.
    pub fn solve(&mut self, optimise: bool) -> LpStatus {
        const FEAS_TOL: f64 = 1e-10;
        let (r, n) = (self.rows(), self.ncols);
        self.a.clear();
        self.a.resize(r * n, 0.0);
        for j in 0..n {
            for i in 0..r {
                self.a[i * n + j] = self.cols[j * r + i];
            }
        }
        if optimise && !self.squares.is_empty() {
            return self.solve_qp();
        }
        let cost = optimise.then_some(&self.cost[..]);
        let st = self.simplex.solve(&self.a, &self.b, cost, r, n, FEAS_TOL * r as f64);
        if st == LpStatus::Optimal {
            self.x.resize(n, 0.0);
            if !self.simplex.refined_solution(&self.a, &self.b, &mut self.x) {
                return LpStatus::Stalled;
            }
        }
        st
    }

    /// Interior-point QP (clarabel) for Euclidean objectives, whose optimum is unique and so moves with
    /// the object under rotation (an L1 objective would not). The result is then polished: with the
    /// support fixed, the least-norm correction makes A x = b hold to rounding.
    fn solve_qp(&mut self) -> LpStatus {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT};
        let (r, n) = (self.rows(), self.ncols);
        // P: upper triangle of Σ (x⁺ − x⁻)² ·2 (clarabel minimises ½ xᵀPx + qᵀx)
        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        for s in &self.squares {
            let (a, b) = (s.col, s.col + 1);
            trip.extend([(a, a, 2.0), (b, b, 2.0), (a, b, -2.0)]);
        }
        let (pi, pj, pv) = (trip.iter().map(|t| t.0).collect(), trip.iter().map(|t| t.1).collect(), trip.iter().map(|t| t.2).collect());
        let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..r {
            for j in 0..n {
                let v = self.a[i * n + j];
                if v != 0.0 {
                    ai.push(i);
                    aj.push(j);
                    av.push(v);
                }
            }
        }
        for j in 0..n {
            ai.push(r + j);
            aj.push(j);
            av.push(-1.0);
        }
        let a = CscMatrix::new_from_triplets(r + n, n, ai, aj, av);
        let mut b = self.b.clone();
        b.resize(r + n, 0.0);
        let cones = [ZeroConeT(r), NonnegativeConeT(n)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .tol_feas(1e-12)
            .build()
            .expect("valid settings");
        let Ok(mut solver) = DefaultSolver::new(&p, &self.cost, &a, &b, &cones, settings) else {
            return LpStatus::Stalled;
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => return LpStatus::Infeasible,
            _ => return LpStatus::Stalled,
        }
        self.x = solver.solution.x.iter().map(|v| v.max(0.0)).collect();
        if self.polish() { LpStatus::Optimal } else { LpStatus::Stalled }
    }

    /// Least-norm correction of the current x on its support so that A x = b to rounding.
    fn polish(&mut self) -> bool {
        let (r, n) = (self.rows(), self.ncols);
        let scale = self.x.iter().cloned().fold(0.0, f64::max).max(1.0);
        let support: Vec<usize> = (0..n).filter(|&j| self.x[j] > 1e-9 * scale).collect();
        let a_s = nalgebra::DMatrix::from_fn(r, support.len(), |i, k| self.a[i * n + support[k]]);
        let xs = nalgebra::DVector::from_iterator(support.len(), support.iter().map(|&j| self.x[j]));
        let resid = &a_s * &xs - nalgebra::DVector::from_column_slice(&self.b);
        let Ok(pinv) = a_s.clone().pseudo_inverse(1e-12) else { return false };
        let fixed = xs - pinv * resid;
        for j in 0..n {
            self.x[j] = 0.0;
        }
        for (k, &j) in support.iter().enumerate() {
            self.x[j] = fixed[k].max(0.0);
        }
        let check = &a_s * nalgebra::DVector::from_iterator(support.len(), support.iter().map(|&j| self.x[j]))
            - nalgebra::DVector::from_column_slice(&self.b);
        check.amax() < 1e-12
    }

    /// The point P of the last solution.
    pub fn point_value(&self, p: FacePoint, vertices: &[Vec3]) -> Vec3 {
        let mut out = Vec3::zeros();
        let mut total = 0.0;
        for (k, v) in vertices.iter().enumerate() {
            let w = self.x[p.first_col + k];
            out += v * w;
            total += w;
        }
        out / total
    }

    pub fn scalar_value(&self, s: Scalar) -> f64 {
        match s.sign {
            Sign::NonNegative => self.x[s.col],
            Sign::Free => self.x[s.col] - self.x[s.col + 1],
        }
    }
}
