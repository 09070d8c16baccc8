//! Contact points on a chosen set (paper §6), one grasp per class the set admits.
//!
//! - Concurrent (§6.1): the point of ∩D_i nearest to c_m, projected back onto each face along n_fi.
//! - Flat-pencil (§6.2): points P_11 ∈ D_11, P_12 ∈ D_12 on a line ∥ n_l, nearest to c_m.
//! - Regulus: in paper mode §6.3's equal common perpendiculars (which do not give equilibrium,
//!   docs/method.md F3: the residual is reported); in exact mode a solution of the equilibrium LP near c_m,
//!   moved into the relative interior of the feasible set when the nearest solution is degenerate
//!   (its lines concurrent or a flat pencil), so that the grasp is a true regulus.
//!
//! "Nearest" is Euclidean (a small QP), so the contacts move with the object.

use crate::core::tolerance::{LINES_MEET, REL_MARGIN, REL_ZERO, ROUNDOFF};
use crate::core::GraspType;
use crate::geom::Vec3;
use crate::position::{Objective, PositionMode, PositionSolver, Separation, SetGeometry, Sweep, PAIRINGS};
use rayon::prelude::*;

/// The contacts of one grasp of every class the set admits, in the order concurrent, flat-pencil,
/// regulus, in the scaled coordinates of the position phase (the class is read back from the lines by
/// [`classify_lines`]). The three classes are independent programs and are solved in parallel (the
/// solver is a workspace only, so each gets its own and the answers are the same).
pub fn grasps_for_set(solver: &mut PositionSolver, g: &SetGeometry, mode: PositionMode) -> Vec<[Vec3; 4]> {
    let sweep = match mode {
        PositionMode::Exact => Sweep::Line,
        PositionMode::Paper => Sweep::Inward,
    };
    let concurrent = |solver: &mut PositionSolver| solver.concurrent(g, sweep, Objective::NearCom).map(|c| c.points);
    // Separations are fixed at half their largest feasible value: zero would collapse the class into
    // the one below it, the maximum would pin contacts to the edges of their insets.
    let flat_pencil = |solver: &mut PositionSolver| {
        let (p, s) = solver.widest_flat_pencil(g, sweep)?;
        solver
            .flat_pencil_with(g, sweep, p, Objective::NearCom, Separation::Fixed(s / 2.0))
            .map(|c| c.points)
    };
    let regulus = |solver: &mut PositionSolver| match mode {
        PositionMode::Paper => solver.widest_paper_regulus(g).and_then(|(p, o, sigma)| {
            solver
                .regulus_paper_with(g, p, o, Objective::NearCom, Separation::Fixed(sigma / 2.0))
                .map(|c| c.points)
        }),
        PositionMode::Exact => exact_regulus(solver, g),
    };
    let (c, (f, r)) = rayon::join(
        || concurrent(solver),
        || {
            rayon::join(
                || flat_pencil(&mut PositionSolver::new()),
                || regulus(&mut PositionSolver::new()),
            )
        },
    );
    [c, f, r].into_iter().flatten().collect()
}

fn exact_regulus(solver: &mut PositionSolver, g: &SetGeometry) -> Option<[Vec3; 4]> {
    let near = solver.equilibrium(g, Objective::NearCom)?.points;
    if classify_lines(&near, &g.forces) == GraspType::Regulus {
        return Some(near);
    }
    // Move towards the feasible solutions whose lines 0,1 (and 2,3) are farthest apart along their
    // common normal: a convex combination of feasible points is feasible (the constraints are linear),
    // these points are defined by the geometry alone (so the grasp moves with the object), and lines
    // that no longer meet rule out the degenerate classes. The six programs (three pairs, two signs)
    // are independent and run in parallel, each with its own workspace: this is the longest of the
    // classes, on every plan's path.
    let tilted: Vec<Option<[Vec3; 4]>> = (0..2 * FAR_PAIRS.len())
        .into_par_iter()
        .map_init(PositionSolver::new, |solver, t| {
            let (a, b) = FAR_PAIRS[t / 2];
            tilted_apart(solver, g, a, b, if t % 2 == 0 { 1.0 } else { -1.0 })
        })
        .collect();
    let far: [Option<[Vec3; 4]>; 3] =
        std::array::from_fn(|p| farthest_apart(g, FAR_PAIRS[p], &tilted[2 * p..2 * p + 2]));
    let far = [far[0]?, far[1]?, far[2]?];
    // Symmetric objects give symmetric ingredients, so the blends use uneven weights.
    const BLENDS: [[f64; 4]; 4] = [
        [0.5, 0.25, 0.25, 0.0],
        [0.5, 0.3, 0.0, 0.2],
        [0.5, 0.1, 0.15, 0.25],
        [0.4, 0.35, 0.2, 0.05],
    ];
    Some(
        BLENDS
            .iter()
            .map(|w| -> [Vec3; 4] {
                std::array::from_fn(|k| near[k] * w[0] + far[0][k] * w[1] + far[1][k] * w[2] + far[2][k] * w[3])
            })
            .find(|p| classify_lines(p, &g.forces) == GraspType::Regulus)
            .unwrap_or(near),
    )
}

/// The pairs of lines the regulus moves apart.
const FAR_PAIRS: [(usize, usize); 3] = [(0, 1), (2, 3), (0, 2)];

/// The unit common normal u of force lines a and b (`None` when they are parallel).
fn common_normal(g: &SetGeometry, a: usize, b: usize) -> Option<Vec3> {
    g.forces[a].cross(&g.forces[b]).try_normalize(REL_ZERO)
}

/// The equilibrium solution with contacts near c_m pushed to separate lines a and b along ±u (the sign
/// `sgn`), u their common normal (unique: a strictly convex objective).
fn tilted_apart(solver: &mut PositionSolver, g: &SetGeometry, a: usize, b: usize, sgn: f64) -> Option<[Vec3; 4]> {
    let u = common_normal(g, a, b)?;
    let mut f = [Vec3::zeros(); 4];
    f[a] = u * sgn;
    f[b] = -u * sgn;
    solver.equilibrium(g, Objective::NearComTilted(f)).map(|c| c.points)
}

/// Of the two signs' solutions (`tilted`, + first) for lines a and b, the one that separates them most.
fn farthest_apart(g: &SetGeometry, (a, b): (usize, usize), tilted: &[Option<[Vec3; 4]>]) -> Option<[Vec3; 4]> {
    let u = common_normal(g, a, b)?;
    let gap = |p: &[Vec3; 4]| (p[b] - p[a]).dot(&u).abs();
    let mut best: Option<[Vec3; 4]> = None;
    for c in tilted.iter().flatten() {
        // the first of equal gaps wins (see `clearly_greater` in position)
        if best.is_none_or(|p| gap(c) > gap(&p) * (1.0 + REL_MARGIN) + REL_ZERO) {
            best = Some(*c);
        }
    }
    best
}

/// Distance between the lines p + s u and q + t v, and the midpoint of their common perpendicular.
fn line_gap(p: &Vec3, u: &Vec3, q: &Vec3, v: &Vec3) -> (f64, Vec3) {
    let w = p - q;
    let (a, b, c, d, e) = (u.dot(u), u.dot(v), v.dot(v), u.dot(&w), v.dot(&w));
    let den = a * c - b * b;
    let (s, t) = if den.abs() < ROUNDOFF {
        (0.0, e / c)
    } else {
        ((b * e - c * d) / den, (a * e - b * d) / den)
    };
    let (x, y) = (p + u * s, q + v * t);
    ((x - y).norm(), (x + y) * 0.5)
}

/// Which class four lines of action form: concurrent, flat pencil or (otherwise) regulus.
pub fn classify_lines(points: &[Vec3; 4], forces: &[Vec3; 4]) -> GraspType {
    let meet = |a: usize, b: usize| -> Option<Vec3> {
        let (gap, mid) = line_gap(&points[a], &forces[a], &points[b], &forces[b]);
        (gap < LINES_MEET).then_some(mid)
    };
    if let Some(x) = meet(0, 1) {
        let on = |i: usize| (points[i] - x).cross(&forces[i]).norm() < LINES_MEET;
        if on(2) && on(3) {
            return GraspType::Concurrent;
        }
    }
    for [j, k, r, h] in PAIRINGS {
        if let (Some(x), Some(y)) = (meet(j, k), meet(r, h)) {
            let njk = forces[j].cross(&forces[k]).normalize();
            let nrh = forces[r].cross(&forces[h]).normalize();
            if (y - x).dot(&njk).abs() < LINES_MEET && (y - x).dot(&nrh).abs() < LINES_MEET {
                return GraspType::FlatPencil;
            }
        }
    }
    GraspType::Regulus
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_the_three_classes() {
        let f = [
            Vec3::new(1., 0., 0.2),
            Vec3::new(-1., 0., 0.2),
            Vec3::new(0., 1., -0.2),
            Vec3::new(0., -1., -0.2),
        ]
        .map(|v| v.normalize());
        let through = |x: Vec3| f.map(|fi| x - fi * 0.7);
        assert_eq!(classify_lines(&through(Vec3::zeros()), &f), GraspType::Concurrent);
        // pairs meeting at two points on the line x = y = 0 (n_l is z here)
        let mut p = through(Vec3::new(0., 0., 0.3));
        let q = through(Vec3::new(0., 0., -0.3));
        p[2] = q[2];
        p[3] = q[3];
        assert_eq!(classify_lines(&p, &f), GraspType::FlatPencil);
        p[0] += Vec3::new(0., 0.1, 0.);
        assert_eq!(classify_lines(&p, &f), GraspType::Regulus);
    }
}
