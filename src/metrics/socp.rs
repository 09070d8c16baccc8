//! Exact-cone force closure by second-order cone programming (clarabel), and the smallest μ giving it.

use super::{wrench, ContactPoint, WrenchFrame};
use crate::geom::{tangent_basis, Vec3};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

/// The largest μ `min_mu` searches; beyond it a grasp is not considered force-closure at all.
pub const MIN_MU_CAP: f64 = 10.0;

/// Margins are floored here: below it (and when no equilibrium with Σ n·f = 1 exists) the value is −1.
const MARGIN_FLOOR: f64 = -1.0;

/// Rank of the 6×3n map from contact forces to the net wrench, relative tolerance 1e-9. It is below 6
/// exactly when the contact points are collinear: a rotation about their line is then unresisted.
fn wrench_map_rank(contacts: &[ContactPoint], frame: &WrenchFrame) -> usize {
    let mut rows: Vec<[f64; 6]> = Vec::with_capacity(3 * contacts.len());
    for c in contacts {
        for e in [Vec3::x(), Vec3::y(), Vec3::z()] {
            rows.push(wrench(&c.point, &e, frame));
        }
    }
    // Columns of the map are `rows`; rank by Gaussian elimination with full pivoting.
    let scale = rows.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if scale == 0.0 {
        return 0;
    }
    let mut rank = 0;
    let mut m = rows;
    let mut cols: Vec<usize> = (0..6).collect();
    while rank < 6 && rank < m.len() {
        let mut best = (rank, rank, 0.0);
        for (r, row) in m.iter().enumerate().skip(rank) {
            for &c in &cols[rank..] {
                if row[c].abs() > best.2 {
                    best = (r, c, row[c].abs());
                }
            }
        }
        if best.2 <= 1e-9 * scale {
            break;
        }
        m.swap(rank, best.0);
        let pc = cols.iter().position(|&c| c == best.1).unwrap();
        cols.swap(rank, pc);
        let c = cols[rank];
        let pivot = m[rank];
        for row in m.iter_mut().skip(rank + 1) {
            let f = row[c] / pivot[c];
            for k in 0..6 {
                row[k] -= f * pivot[k];
            }
        }
        rank += 1;
    }
    rank
}

/// Exact-cone force-closure margin: max s such that Σ W_i f_i = 0, Σ n_i·f_i = 1 and
/// ‖f_i,tangential‖ ≤ μ n_i·f_i − s for every contact. The grasp is force-closure iff the margin is > 0
/// (an equilibrium with every force strictly inside its cone) and the wrench map has rank 6; a
/// rank-deficient grasp returns min(s, 0). Values are floored at −1, which is also returned when no
/// equilibrium with positive total normal force exists (for example every contact on one face) or the
/// solver fails.
pub fn exact_cone_margin(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> f64 {
    let s = margin_socp(contacts, mu, frame);
    if wrench_map_rank(contacts, frame) < 6 {
        s.min(0.0)
    } else {
        s
    }
}

fn margin_socp(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> f64 {
    margin_solution(contacts, mu, frame).map_or(MARGIN_FLOOR, |(s, _)| s)
}

/// The equilibrium forces of the exact-cone margin problem (Σ n_i·f_i = 1), with the margin, when the
/// margin is positive and the wrench map has rank 6: a force-closure grasp's most robust equilibrium,
/// every force strictly inside its cone. Solver accuracy only: callers needing exact balance project
/// the forces onto the equilibrium subspace.
pub fn max_margin_forces(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> Option<(f64, Vec<Vec3>)> {
    if wrench_map_rank(contacts, frame) < 6 {
        return None;
    }
    let (s, x) = margin_solution(contacts, mu, frame)?;
    (s > 0.0).then(|| {
        (
            s,
            (0..contacts.len())
                .map(|i| Vec3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]))
                .collect(),
        )
    })
}

/// The margin and the solver's variables (forces, then s), or `None` when the solver fails.
fn margin_solution(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> Option<(f64, Vec<f64>)> {
    let n = contacts.len();
    if n == 0 {
        return None;
    }
    let nvar = 3 * n + 1;
    let sv = 3 * n;
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut put = |r: usize, c: usize, v: f64| {
        if v != 0.0 {
            ri.push(r);
            ci.push(c);
            vals.push(v);
        }
    };
    // Rows 0..6: net wrench zero; row 6: total normal force one.
    for (i, c) in contacts.iter().enumerate() {
        for (k, e) in [Vec3::x(), Vec3::y(), Vec3::z()].iter().enumerate() {
            let w = wrench(&c.point, e, frame);
            for (r, &x) in w.iter().enumerate() {
                put(r, 3 * i + k, x);
            }
            put(6, 3 * i + k, c.normal[k]);
        }
    }
    b.extend_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    // Row 7: s − MARGIN_FLOOR ≥ 0, which keeps the problem bounded below.
    put(7, sv, -1.0);
    b.push(-MARGIN_FLOOR);
    // Per contact: (μ n·f − s, t1·f, t2·f) in the second-order cone.
    for (i, c) in contacts.iter().enumerate() {
        let (t1, t2) = tangent_basis(&c.normal);
        let r0 = 8 + 3 * i;
        for k in 0..3 {
            put(r0, 3 * i + k, -mu * c.normal[k]);
            put(r0 + 1, 3 * i + k, -t1[k]);
            put(r0 + 2, 3 * i + k, -t2[k]);
        }
        put(r0, sv, 1.0);
        b.extend_from_slice(&[0.0, 0.0, 0.0]);
    }
    let nrow = 8 + 3 * n;
    let a = CscMatrix::new_from_triplets(nrow, nvar, ri, ci, vals);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    q[sv] = -1.0;
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(7), NonnegativeConeT(1)];
    cones.extend((0..n).map(|_| SecondOrderConeT(3)));
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some((solver.solution.x[sv].max(MARGIN_FLOOR), solver.solution.x.clone()))
        }
        _ => None,
    }
}

/// Smallest μ giving exact-cone force closure, by bisection on the margin's sign (the margin grows with μ
/// and cannot be positive at μ = 0, so the root lies in (0, MIN_MU_CAP]), to 1e-9 relative. `None` when the
/// contacts are collinear or the grasp is not force-closure even at `MIN_MU_CAP`.
pub fn min_mu(contacts: &[ContactPoint], frame: &WrenchFrame) -> Option<f64> {
    if wrench_map_rank(contacts, frame) < 6 || margin_socp(contacts, MIN_MU_CAP, frame) <= 0.0 {
        return None;
    }
    let (mut lo, mut hi) = (0.0, MIN_MU_CAP);
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if margin_socp(contacts, mid, frame) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}
