//! Builds the small LPs of the position phase from geometric pieces: points on (inset) faces as convex
//! combinations of their vertices, scalars times fixed vectors, and vector equations between them.
//! Everything is in scaled coordinates (x − c_m) / r_max so that tolerances are scale-free.

use crate::core::tolerance::{EQUILIBRIUM_FEASIBILITY, LP_TOL, REL_MARGIN, REL_ZERO};
use crate::geom::Vec3;
use crate::lp::{LpStatus, Simplex};

/// Sign constraint of a scalar unknown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    /// ≥ 0 (one column).
    NonNegative,
    /// Any sign (two non-negative columns, their difference).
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
    /// Workspace of the least-norm feasibility certificate: A Aᵀ (then its Cholesky factor) and y.
    gram: Vec<f64>,
    y: Vec<f64>,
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
        FacePoint {
            first_col: first,
            count: vertices.len(),
        }
    }

    /// Adds a scalar unknown with this sign constraint.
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

    /// Solves; `optimise` false decides feasibility only, first by the least-norm certificate. The
    /// simplex reads the column-major coefficients as they are; only the QP path needs them row-major.
    pub fn solve(&mut self, optimise: bool) -> LpStatus {
        if optimise && !self.squares.is_empty() {
            let (r, n) = (self.rows(), self.ncols);
            self.a.clear();
            self.a.resize(r * n, 0.0);
            for j in 0..n {
                for i in 0..r {
                    self.a[i * n + j] = self.cols[j * r + i];
                }
            }
            return self.solve_qp();
        }
        if !optimise && self.least_norm_is_feasible(EQUILIBRIUM_FEASIBILITY * self.rows() as f64) {
            return LpStatus::Optimal;
        }
        self.solve_simplex(optimise)
    }

    fn solve_simplex(&mut self, optimise: bool) -> LpStatus {
        let (r, n) = (self.rows(), self.ncols);
        let cost = optimise.then_some(&self.cost[..]);
        let cols = &self.cols;
        let st = self.simplex.solve_with(
            |i, j| cols[j * r + i],
            &self.b,
            cost,
            r,
            n,
            EQUILIBRIUM_FEASIBILITY * r as f64,
        );
        if st == LpStatus::Optimal {
            self.x.resize(n, 0.0);
            if !self
                .simplex
                .refined_solution_with(|i, j| cols[j * r + i], &self.b, &mut self.x)
            {
                return LpStatus::Stalled;
            }
        }
        st
    }

    /// A feasibility certificate that skips the simplex for most sets: the least-norm solution
    /// x = Aᵀ(AAᵀ)⁻¹b of A x = b (for face points, the vertex mean moved just enough to balance). If it is
    /// ≥ 0 with infeasibility within `tol`, the simplex's phase 1 would end within `tol` too, so the LP
    /// is feasible; x is kept as the solution. False (the simplex decides) when AAᵀ is not positive
    /// definite or x has a negative entry.
    fn least_norm_is_feasible(&mut self, tol: f64) -> bool {
        let (r, n) = (self.rows(), self.ncols);
        let (cols, g) = (&self.cols, &mut self.gram);
        g.clear();
        g.resize(r * r, 0.0);
        for col in cols.chunks_exact(r) {
            for a in 0..r {
                if col[a] != 0.0 {
                    for b in 0..=a {
                        g[a * r + b] += col[a] * col[b];
                    }
                }
            }
        }
        // Cholesky G = L Lᵀ in the lower triangle, then y = G⁻¹ b
        for k in 0..r {
            let d = g[k * r + k] - (0..k).map(|j| g[k * r + j] * g[k * r + j]).sum::<f64>();
            if !(d > 0.0) {
                return false;
            }
            let d = d.sqrt();
            g[k * r + k] = d;
            for i in k + 1..r {
                let s: f64 = (0..k).map(|j| g[i * r + j] * g[k * r + j]).sum();
                g[i * r + k] = (g[i * r + k] - s) / d;
            }
        }
        let y = &mut self.y;
        y.clear();
        y.extend_from_slice(&self.b);
        for i in 0..r {
            y[i] = (y[i] - (0..i).map(|j| g[i * r + j] * y[j]).sum::<f64>()) / g[i * r + i];
        }
        for i in (0..r).rev() {
            y[i] = (y[i] - (i + 1..r).map(|j| g[j * r + i] * y[j]).sum::<f64>()) / g[i * r + i];
        }
        self.x.clear();
        for col in cols.chunks_exact(r) {
            let v: f64 = col.iter().zip(y.iter()).map(|(a, b)| a * b).sum();
            if v < 0.0 {
                return false;
            }
            self.x.push(v);
        }
        // infeasibility Σ|A x − b|, as phase 1 measures it
        let mut resid = 0.0;
        for i in 0..r {
            let ax: f64 = (0..n).map(|j| cols[j * r + i] * self.x[j]).sum();
            resid += (ax - self.b[i]).abs();
        }
        resid <= tol
    }

    /// Interior-point QP (clarabel) for Euclidean objectives, whose optimum is unique and so moves with
    /// the object under rotation (an L1 objective would not). The result is then polished: with the
    /// support fixed, the least-norm correction makes A x = b hold to rounding.
    fn solve_qp(&mut self) -> LpStatus {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{
            DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
        };
        let (r, n) = (self.rows(), self.ncols);
        // P: upper triangle of Σ (x⁺ − x⁻)² ·2 (clarabel minimises ½ xᵀPx + qᵀx)
        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        for s in &self.squares {
            let (a, b) = (s.col, s.col + 1);
            trip.extend([(a, a, 2.0), (b, b, 2.0), (a, b, -2.0)]);
        }
        let (pi, pj, pv) = (
            trip.iter().map(|t| t.0).collect(),
            trip.iter().map(|t| t.1).collect(),
            trip.iter().map(|t| t.2).collect(),
        );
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
            .tol_gap_abs(LP_TOL)
            .tol_gap_rel(LP_TOL)
            .tol_feas(LP_TOL)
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
        if self.polish() {
            LpStatus::Optimal
        } else {
            LpStatus::Stalled
        }
    }

    /// Least-norm correction of the current x on its support so that A x = b to rounding.
    fn polish(&mut self) -> bool {
        let (r, n) = (self.rows(), self.ncols);
        let scale = self.x.iter().cloned().fold(0.0, f64::max).max(1.0);
        let support: Vec<usize> = (0..n).filter(|&j| self.x[j] > REL_MARGIN * scale).collect();
        let a_s = nalgebra::DMatrix::from_fn(r, support.len(), |i, k| self.a[i * n + support[k]]);
        let xs = nalgebra::DVector::from_iterator(support.len(), support.iter().map(|&j| self.x[j]));
        let resid = &a_s * &xs - nalgebra::DVector::from_column_slice(&self.b);
        let Ok(pinv) = a_s.clone().pseudo_inverse(REL_ZERO) else {
            return false;
        };
        let fixed = xs - pinv * resid;
        for j in 0..n {
            self.x[j] = 0.0;
        }
        for (k, &j) in support.iter().enumerate() {
            self.x[j] = fixed[k].max(0.0);
        }
        let check = &a_s * nalgebra::DVector::from_iterator(support.len(), support.iter().map(|&j| self.x[j]))
            - nalgebra::DVector::from_column_slice(&self.b);
        check.amax() < REL_ZERO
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

    /// The value of scalar `s` in the last solution.
    pub fn scalar_value(&self, s: Scalar) -> f64 {
        match s.sign {
            Sign::NonNegative => self.x[s.col],
            Sign::Free => self.x[s.col] - self.x[s.col + 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The equilibrium LP of four polygons (Σ λ_i P_i × f_i = 0, P_i on polygon i).
    fn equilibrium_model(polygons: &[Vec<Vec3>], forces: &[Vec3]) -> LpModel {
        let mut m = LpModel::default();
        m.reset(1, 4);
        for (i, (poly, f)) in polygons.iter().zip(forces).enumerate() {
            let p = m.face_point(poly, i);
            m.add_point_mapped(0, p, poly, |v| v.cross(f));
        }
        m
    }

    fn vec3() -> impl Strategy<Value = Vec3> {
        proptest::array::uniform3(-1.0f64..1.0).prop_map(|a| Vec3::new(a[0], a[1], a[2]))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        #[test]
        fn the_least_norm_certificate_agrees_with_the_simplex(
            centres in proptest::collection::vec(vec3(), 4),
            offsets in proptest::collection::vec(proptest::collection::vec(vec3(), 3..7), 4),
            size in 0.01f64..0.5,
            tilts in proptest::collection::vec(vec3(), 4),
            tilt in 0.0f64..1.5,
        ) {
            // forces roughly through the origin, as in a grasp: balanced near the polygons' centres
            // for small tilts, not for large ones
            let forces: Vec<Vec3> = centres.iter().zip(&tilts).map(|(c, t)| -c + t * tilt).collect();
            let polygons: Vec<Vec<Vec3>> = centres.iter().zip(&offsets).map(|(c, o)| o.iter().map(|d| c + d * size).collect()).collect();
            let mut m = equilibrium_model(&polygons, &forces);
            let certified = m.least_norm_is_feasible(EQUILIBRIUM_FEASIBILITY * 7.0);
            if certified {
                prop_assert!(m.x.iter().all(|&v| v >= 0.0));
                for i in 0..7 {
                    let ax: f64 = (0..m.ncols).map(|j| m.cols[j * 7 + i] * m.x[j]).sum();
                    prop_assert!((ax - m.b[i]).abs() < 1e-12);
                }
            }
            let by_simplex = m.solve_simplex(false);
            prop_assert!(!certified || by_simplex == LpStatus::Optimal, "certified but the simplex says {:?}", by_simplex);
            prop_assert_eq!(m.solve(false), by_simplex);
        }
    }

    #[test]
    fn the_certificate_decides_a_balanced_set_and_leaves_an_unbalanced_one_to_the_simplex() {
        // four squares about the origin with forces through their centres: balanced at the centres
        let sq = |c: Vec3, u: Vec3, v: Vec3| -> Vec<Vec3> {
            [(-1., -1.), (1., -1.), (1., 1.), (-1., 1.)]
                .iter()
                .map(|&(a, b)| c + u * (0.1 * a) + v * (0.1 * b))
                .collect()
        };
        let polys = vec![
            sq(Vec3::x(), Vec3::y(), Vec3::z()),
            sq(-Vec3::x(), Vec3::y(), Vec3::z()),
            sq(Vec3::y(), Vec3::x(), Vec3::z()),
            sq(-Vec3::y(), Vec3::x(), Vec3::z()),
        ];
        let forces = [-Vec3::x(), Vec3::x(), -Vec3::y(), Vec3::y()];
        assert!(equilibrium_model(&polys, &forces).least_norm_is_feasible(7e-10));
        // forces along the faces instead make a couple (all four moments along +z) nothing cancels
        let twisted = [Vec3::y(), -Vec3::y(), -Vec3::x(), Vec3::x()];
        let mut m = equilibrium_model(&polys, &twisted);
        assert!(!m.least_norm_is_feasible(7e-10));
        assert_eq!(m.solve(false), LpStatus::Infeasible);
    }
}
