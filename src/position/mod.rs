//! Position phase (paper §4.2): does a set admit contacts P_i ∈ A_i whose lines of action along the
//! force directions n_fi give a force-closure grasp?
//!
//! Two modes:
//! - [`PositionMode::Exact`] (default): the equilibrium LP of docs/method.md F3 — with λ fixed by
//!   Σ λ_i n_fi = 0, is there P_i on each inset face with Σ λ_i P_i × n_fi = 0? It covers all three
//!   classes. The class LPs (concurrent, flat-pencil) then say which classes a set admits.
//! - [`PositionMode::Paper`]: cases A, B, C of §4.2 with D_i the one-way sweep of A_i along n_fi,
//!   each as an exact LP over the D_i's defining half-spaces (case C: two common perpendiculars of
//!   equal length whose midpoints lie on a line parallel to n_l — the conditions the paper's
//!   s_M < s_m construction decides).
//!
//! All LPs run in scaled coordinates (x − c_m) / r_max, so c_m is the origin and tolerances are
//! scale-free.

pub mod lp_model;

use crate::core::tolerance::{MIN_SEPARATION, REL_MARGIN, REL_ZERO};
use crate::core::{GraspType, UnknownName};
use crate::geom::Vec3;
use crate::lp::LpStatus;
use lp_model::{FacePoint, LpModel, Scalar, Sign};

/// The position test of a set that passed the orientation screen (docs/method.md §1.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PositionMode {
    /// One LP deciding whether contacts in equilibrium exist for any of the three classes (F3).
    #[default]
    Exact,
    /// The paper's cases A, B and C over the sweeps D_i.
    Paper,
}

impl PositionMode {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            PositionMode::Exact => "exact",
            PositionMode::Paper => "paper",
        }
    }
}

impl std::str::FromStr for PositionMode {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s {
            "exact" => Ok(PositionMode::Exact),
            "paper" => Ok(PositionMode::Paper),
            _ => Err(UnknownName::new("position mode", s, "exact or paper")),
        }
    }
}

/// How a line of action may sit relative to its face: the paper's D_i sweeps one way, into the object;
/// for equilibrium only the line matters, so the exact mode allows both ways.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sweep {
    /// The line of action leaves the face into the object only (the paper's D_i).
    Inward,
    /// The whole line of action, both ways from the face.
    Line,
}

impl Sweep {
    fn sign(self) -> Sign {
        match self {
            Sweep::Inward => Sign::NonNegative,
            Sweep::Line => Sign::Free,
        }
    }
}

/// The pairings {j,k},{r,h} of four fingers.
pub const PAIRINGS: [[usize; 4]; 3] = [[0, 1, 2, 3], [0, 2, 1, 3], [0, 3, 1, 2]];

/// One face set ready for the LPs: scaled inset polygons, force directions and magnitudes.
#[derive(Clone, Debug)]
pub struct SetGeometry<'a> {
    /// The inset face polygons, in scaled coordinates (x − c_m)/r_max.
    pub polygons: [&'a [Vec3]; 4],
    /// Unit force directions n_f1..n_f4.
    pub forces: [Vec3; 4],
    /// λ_i of Σ λ_i n_fi = 0.
    pub magnitudes: [f64; 4],
}

/// What an LP should optimise when its points are wanted, not just its feasibility.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// Any feasible point will do.
    Feasibility,
    /// The paper's "nearest to c_m" (§6), Euclidean (a small QP), so the answer is unique and moves
    /// with the object.
    NearCom,
    /// Minimise this linear functional of the four contacts (scaled coordinates).
    Linear([Vec3; 4]),
    /// `NearCom` plus this linear functional: a strictly convex objective, so a unique optimum even
    /// where the linear one alone has a whole optimal face (and so an arbitrary vertex).
    NearComTilted([Vec3; 4]),
}

/// Contacts found by an LP (scaled coordinates), with the class of construction that produced them.
#[derive(Clone, Copy, Debug)]
pub struct LpContacts {
    /// The contact points, in scaled coordinates.
    pub points: [Vec3; 4],
    /// The class of the construction that gave them.
    pub construction: GraspType,
    /// The separation unknown of the construction (flat pencil: the offset s along n_l between the two
    /// meeting points; paper regulus: the common perpendiculars' signed length σ); 0 elsewhere.
    pub separation: f64,
}

/// How the separation unknown of a flat pencil or paper regulus is treated. With `Free` the LP may
/// return a degenerate member of the class (s = 0 is a concurrent grasp, σ = 0 a flat pencil), which is
/// fine for feasibility; contacts fix it at a chosen non-zero value instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Separation {
    /// Left to the LP.
    Free,
    /// Maximise it (sign +1) or its negative (sign −1).
    Maximise(f64),
    /// Fixed at this value.
    Fixed(f64),
}

/// Reusable LP workspace for one thread.
#[derive(Default, Debug)]
pub struct PositionSolver {
    model: LpModel,
}

impl PositionSolver {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Does the set pass the position phase in this mode?
    pub fn admits(&mut self, g: &SetGeometry, mode: PositionMode) -> bool {
        match mode {
            PositionMode::Exact => self.equilibrium(g, Objective::Feasibility).is_some(),
            PositionMode::Paper => {
                self.concurrent(g, Sweep::Inward, Objective::Feasibility).is_some()
                    || (0..3).any(|p| self.flat_pencil(g, Sweep::Inward, p, Objective::Feasibility).is_some())
                    || (0..3).any(|p| self.regulus_paper(g, p, Objective::Feasibility).is_some())
            }
        }
    }

    /// The classes of grasp a set admits with forces along n_fi.
    pub fn admitted_types(&mut self, g: &SetGeometry, mode: PositionMode) -> Vec<GraspType> {
        let sweep = match mode {
            PositionMode::Exact => Sweep::Line,
            PositionMode::Paper => Sweep::Inward,
        };
        let mut types = Vec::new();
        let concurrent = self.concurrent(g, sweep, Objective::Feasibility).is_some();
        if concurrent {
            types.push(GraspType::Concurrent);
        }
        // A concurrent grasp strictly inside the faces always admits flat-pencil and regulus grasps
        // with the same directions (Ponce et al. 1993); the LPs confirm it rather than assume it, and
        // count only non-degenerate members (two distinct meeting points; perpendiculars of length > 0).
        if self.widest_flat_pencil(g, sweep).is_some() {
            types.push(GraspType::FlatPencil);
        }
        let regulus = match mode {
            PositionMode::Exact => self.equilibrium(g, Objective::Feasibility).is_some(),
            PositionMode::Paper => self.widest_paper_regulus(g).is_some(),
        };
        if regulus {
            types.push(GraspType::Regulus);
        }
        types
    }

    /// The pairing and signed separation s of the flat pencil whose meeting points lie farthest apart,
    /// if any is non-degenerate.
    pub fn widest_flat_pencil(&mut self, g: &SetGeometry, sweep: Sweep) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for p in 0..PAIRINGS.len() {
            for sign in [1.0, -1.0] {
                if let Some(c) = self.flat_pencil_with(g, sweep, p, Objective::Feasibility, Separation::Maximise(sign))
                {
                    if c.separation * sign > MIN_SEPARATION && best.is_none_or(|b| clearly_greater(c.separation, b.1)) {
                        best = Some((p, c.separation));
                    }
                }
            }
        }
        best
    }

    /// The pairing, orientation and σ of the paper regulus with the longest perpendiculars, if any.
    pub fn widest_paper_regulus(&mut self, g: &SetGeometry) -> Option<(usize, f64, f64)> {
        let mut best: Option<(usize, f64, f64)> = None;
        for p in 0..PAIRINGS.len() {
            for orientation in [1.0, -1.0] {
                for sign in [1.0, -1.0] {
                    let sep = Separation::Maximise(sign);
                    if let Some(c) = self.regulus_paper_with(g, p, orientation, Objective::Feasibility, sep) {
                        if c.separation * sign > MIN_SEPARATION
                            && best.is_none_or(|b| clearly_greater(c.separation, b.2))
                        {
                            best = Some((p, orientation, c.separation));
                        }
                    }
                }
            }
        }
        best
    }

    /// Exact equilibrium (F3): P_i on the inset faces with Σ λ_i P_i × n_fi = 0.
    pub fn equilibrium(&mut self, g: &SetGeometry, objective: Objective) -> Option<LpContacts> {
        let m = &mut self.model;
        let with_com = matches!(objective, Objective::NearCom | Objective::NearComTilted(_));
        m.reset(1 + 4 * with_com as usize, 4);
        let pts: [FacePoint; 4] = std::array::from_fn(|i| m.face_point(g.polygons[i], i));
        for i in 0..4 {
            let (lam, f) = (g.magnitudes[i], g.forces[i]);
            m.add_point_mapped(0, pts[i], g.polygons[i], |v| v.cross(&f) * lam);
        }
        if with_com {
            // every contact near c_m (Σ |P_i − c_m|² has one minimiser, unlike the centroid's distance)
            for i in 0..4 {
                m.add_point(1 + i, pts[i], g.polygons[i], 1.0);
                add_l2_cost(m, 1 + i);
            }
        }
        solve_points(m, &pts, g, objective, GraspType::Regulus, SepHandle::None)
    }

    /// Concurrent (case A): one point x on all four lines (or sweeps).
    pub fn concurrent(&mut self, g: &SetGeometry, sweep: Sweep, objective: Objective) -> Option<LpContacts> {
        let m = &mut self.model;
        let with_com = matches!(objective, Objective::NearCom);
        m.reset(3 + with_com as usize, 4);
        let l = Lines::new(m, g, sweep.sign());
        // x = P_0 + t_0 n_f0 = P_i + t_i n_fi
        for i in 1..4 {
            l.add(m, g, i - 1, i, 1.0);
            l.add(m, g, i - 1, 0, -1.0);
        }
        if with_com {
            l.add(m, g, 3, 0, 1.0);
            add_l2_cost(m, 3);
        }
        solve_points(m, &l.pts, g, objective, GraspType::Concurrent, SepHandle::None)
    }

    /// Flat pencil (case B) for pairing `p` of [`PAIRINGS`]: x = L_j ∩ L_k, y = L_r ∩ L_h, y − x ∥ n_l.
    pub fn flat_pencil(&mut self, g: &SetGeometry, sweep: Sweep, p: usize, objective: Objective) -> Option<LpContacts> {
        self.flat_pencil_with(g, sweep, p, objective, Separation::Free)
    }

    /// [`Self::flat_pencil`] with control over the separation s of the two meeting points along n_l.
    pub fn flat_pencil_with(
        &mut self,
        g: &SetGeometry,
        sweep: Sweep,
        p: usize,
        objective: Objective,
        sep: Separation,
    ) -> Option<LpContacts> {
        let [j, k, r, h] = PAIRINGS[p];
        let nl = pencil_axis(g, p)?;
        let m = &mut self.model;
        let with_com = matches!(objective, Objective::NearCom);
        m.reset(3 + 2 * with_com as usize, 4);
        let l = Lines::new(m, g, sweep.sign());
        let s = separation_unknown(m, sep, 2, &nl);
        l.add(m, g, 0, j, 1.0);
        l.add(m, g, 0, k, -1.0);
        l.add(m, g, 1, r, 1.0);
        l.add(m, g, 1, h, -1.0);
        l.add(m, g, 2, r, 1.0);
        l.add(m, g, 2, j, -1.0);
        if with_com {
            l.add(m, g, 3, j, 1.0);
            l.add(m, g, 4, r, 1.0);
            add_l2_cost(m, 3);
            add_l2_cost(m, 4);
        }
        solve_points(m, &l.pts, g, objective, GraspType::FlatPencil, s)
    }

    /// Case C as the paper states its conditions, for pairing `p`: common perpendiculars s_jk ⊥ Π_jk and
    /// s_rh ⊥ Π_rh with endpoints in the sweeps, of equal length, whose midpoints lie on a line ∥ n_l.
    /// Both relative orientations of the two perpendiculars are tried.
    pub fn regulus_paper(&mut self, g: &SetGeometry, p: usize, objective: Objective) -> Option<LpContacts> {
        [1.0, -1.0]
            .into_iter()
            .find_map(|o| self.regulus_paper_with(g, p, o, objective, Separation::Free))
    }

    /// [`Self::regulus_paper`] for one relative orientation (±1) of the two perpendiculars, with
    /// control over their common signed length σ.
    pub fn regulus_paper_with(
        &mut self,
        g: &SetGeometry,
        p: usize,
        orientation: f64,
        objective: Objective,
        sep: Separation,
    ) -> Option<LpContacts> {
        let [j, k, r, h] = PAIRINGS[p];
        let nl = pencil_axis(g, p)?;
        let ujk = g.forces[j].cross(&g.forces[k]).try_normalize(REL_ZERO)?;
        let urh = g.forces[r].cross(&g.forces[h]).try_normalize(REL_ZERO)?;
        let m = &mut self.model;
        let with_com = matches!(objective, Objective::NearCom);
        m.reset(3 + 2 * with_com as usize, 4);
        let l = Lines::new(m, g, Sign::NonNegative);
        // p_k − p_j = σ u_jk ; p_h − p_r = ±σ u_rh (equal lengths): σ enters groups 0 and 1
        let sigma = separation_pair(m, sep, [(0, ujk), (1, urh * orientation)]);
        let s = m.scalar(Sign::Free);
        l.add(m, g, 0, k, 1.0);
        l.add(m, g, 0, j, -1.0);
        l.add(m, g, 1, h, 1.0);
        l.add(m, g, 1, r, -1.0);
        // midpoints on a line parallel to n_l: (p_r + p_h) − (p_j + p_k) = 2 s n_l
        for (i, f) in [(r, 1.0), (h, 1.0), (j, -1.0), (k, -1.0)] {
            l.add(m, g, 2, i, f);
        }
        m.add_scalar(2, s, &(-nl * 2.0));
        if with_com {
            for (group, i) in [(3, j), (3, k), (4, r), (4, h)] {
                l.add(m, g, group, i, 0.5);
            }
            add_l2_cost(m, 3);
            add_l2_cost(m, 4);
        }
        solve_points(m, &l.pts, g, objective, GraspType::Regulus, sigma)
    }
}

/// |a| > |b| beyond rounding: ties (common on symmetric objects) keep the first candidate, so the
/// choice does not flip with the last bits of the input (a moved copy of the object chooses alike).
fn clearly_greater(a: f64, b: f64) -> bool {
    a.abs() > b.abs() * (1.0 + REL_MARGIN) + REL_ZERO
}

/// Points on the four lines of action: P_i on (inset) face i plus t_i · n_fi, with t_i free (lines) or
/// non-negative (the paper's one-way sweeps D_i).
struct Lines {
    pts: [FacePoint; 4],
    t: [Scalar; 4],
}

impl Lines {
    fn new(m: &mut LpModel, g: &SetGeometry, sign: Sign) -> Lines {
        let pts = std::array::from_fn(|i| m.face_point(g.polygons[i], i));
        let t = std::array::from_fn(|_| m.scalar(sign));
        Lines { pts, t }
    }

    /// Adds `factor · (P_i + t_i n_fi)` to vector equation `group`.
    fn add(&self, m: &mut LpModel, g: &SetGeometry, group: usize, i: usize, factor: f64) {
        m.add_point(group, self.pts[i], g.polygons[i], factor);
        m.add_scalar(group, self.t[i], &(g.forces[i] * factor));
    }
}

/// n_l = (n_fj × n_fk) × (n_fr × n_fh), unit; the direction of Π_jk ∩ Π_rh.
pub fn pencil_axis(g: &SetGeometry, p: usize) -> Option<Vec3> {
    let [j, k, r, h] = PAIRINGS[p];
    let a = g.forces[j].cross(&g.forces[k]);
    let b = g.forces[r].cross(&g.forces[h]);
    a.cross(&b).try_normalize(REL_ZERO)
}

/// Adds |e|² to the cost for vector equation `group`, whose other terms equal e.
fn add_l2_cost(m: &mut LpModel, group: usize) {
    for d in 0..3 {
        let mut axis = Vec3::zeros();
        axis[d] = -1.0;
        let e = m.scalar(Sign::Free);
        m.add_scalar(group, e, &axis);
        m.cost_square(e);
    }
}

/// The separation unknown in vector equation `group` with direction `dir` (it enters as −s·dir):
/// a free scalar, one maximised, or a constant moved to the right-hand side.
fn separation_unknown(m: &mut LpModel, sep: Separation, group: usize, dir: &Vec3) -> SepHandle {
    separation_pair(m, sep, [(group, *dir)])
}

/// As [`separation_unknown`] for an unknown shared by several equations.
fn separation_pair<const N: usize>(m: &mut LpModel, sep: Separation, uses: [(usize, Vec3); N]) -> SepHandle {
    match sep {
        Separation::Fixed(v) => {
            for (group, dir) in uses {
                m.set_rhs(group, &(dir * v));
            }
            SepHandle::Fixed(v)
        }
        Separation::Free | Separation::Maximise(_) => {
            let s = m.scalar(Sign::Free);
            for (group, dir) in uses {
                m.add_scalar(group, s, &(-dir));
            }
            if let Separation::Maximise(sign) = sep {
                m.cost_scalar(s, -sign);
            }
            SepHandle::Unknown(s)
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum SepHandle {
    Fixed(f64),
    Unknown(Scalar),
    None,
}

fn solve_points(
    m: &mut LpModel,
    pts: &[FacePoint; 4],
    g: &SetGeometry,
    objective: Objective,
    construction: GraspType,
    sep: SepHandle,
) -> Option<LpContacts> {
    if let Objective::Linear(f) | Objective::NearComTilted(f) = objective {
        for i in 0..4 {
            m.cost_point(pts[i], g.polygons[i], |v| v.dot(&f[i]));
        }
    }
    let optimise = !matches!(objective, Objective::Feasibility) || m.has_cost();
    if m.solve(optimise) != LpStatus::Optimal {
        return None;
    }
    let points = std::array::from_fn(|i| m.point_value(pts[i], g.polygons[i]));
    let separation = match sep {
        SepHandle::Fixed(v) => v,
        SepHandle::Unknown(s) => m.scalar_value(s),
        SepHandle::None => 0.0,
    };
    Some(LpContacts {
        points,
        construction,
        separation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit cube [-1,1]^3 scaled by r_max = √3: four side faces with inward normals, inset 10 %.
    fn cube_sides() -> Vec<Vec<Vec3>> {
        let s = 3f64.sqrt();
        let sq = |c: Vec3, u: Vec3, v: Vec3| -> Vec<Vec3> {
            [(-1., -1.), (1., -1.), (1., 1.), (-1., 1.)]
                .iter()
                .map(|&(a, b)| (c + u * (0.9 * a) + v * (0.9 * b)) / s)
                .collect()
        };
        vec![
            sq(Vec3::new(-1., 0., 0.), Vec3::y(), Vec3::z()),
            sq(Vec3::new(1., 0., 0.), Vec3::y(), Vec3::z()),
            sq(Vec3::new(0., -1., 0.), Vec3::x(), Vec3::z()),
            sq(Vec3::new(0., 1., 0.), Vec3::x(), Vec3::z()),
        ]
    }

    fn tilted_forces() -> [Vec3; 4] {
        let t = 0.2;
        [
            Vec3::new(1., 0., t).normalize(),
            Vec3::new(-1., 0., t).normalize(),
            Vec3::new(0., 1., -t).normalize(),
            Vec3::new(0., -1., -t).normalize(),
        ]
    }

    #[test]
    fn cube_sides_admit_every_class_and_the_points_are_in_equilibrium() {
        let polys = cube_sides();
        let forces = tilted_forces();
        let magnitudes = crate::orientation::positive_dependency(&forces).unwrap();
        let g = SetGeometry {
            polygons: std::array::from_fn(|i| &polys[i][..]),
            forces,
            magnitudes,
        };
        let mut s = PositionSolver::new();
        assert!(s.admits(&g, PositionMode::Exact));
        assert!(s.admits(&g, PositionMode::Paper));
        assert_eq!(s.admitted_types(&g, PositionMode::Exact), GraspType::ALL.to_vec());
        let c = s.equilibrium(&g, Objective::NearCom).unwrap();
        let moment: Vec3 = (0..4).map(|i| c.points[i].cross(&forces[i]) * magnitudes[i]).sum();
        assert!(moment.norm() < 1e-12, "{moment}");
        let c = s.concurrent(&g, Sweep::Line, Objective::NearCom).unwrap();
        // the lines meet at c_m (the origin) by symmetry, and the contacts are the face centres
        for i in 0..4 {
            assert!(c.points[i].cross(&forces[i]).norm() < 1e-12);
        }
    }

    #[test]
    fn a_couple_too_large_to_cancel_fails() {
        // the ±x faces offset by ±10 in y: their force couple about z exceeds anything the ±y pair gives
        let mut polys = cube_sides();
        polys[0].iter_mut().for_each(|p| p.y += 10.0);
        polys[1].iter_mut().for_each(|p| p.y -= 10.0);
        let forces = tilted_forces();
        let magnitudes = crate::orientation::positive_dependency(&forces).unwrap();
        let g = SetGeometry {
            polygons: std::array::from_fn(|i| &polys[i][..]),
            forces,
            magnitudes,
        };
        let mut s = PositionSolver::new();
        assert!(!s.admits(&g, PositionMode::Exact));
        assert!(!s.admits(&g, PositionMode::Paper));
        assert!(s.concurrent(&g, Sweep::Line, Objective::Feasibility).is_none());
    }
}
