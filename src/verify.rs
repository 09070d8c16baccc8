//! Built-in verification of every emitted grasp: magnitudes from force balance, the equilibrium
//! residual of docs/method.md §4, and a force-closure decision that is certified, never assumed.
//!
//! Force closure of four frictional point contacts holds iff the 6×12 contact wrench map M has rank 6
//! and some forces strictly inside the friction cones are in equilibrium (M is then open onto R⁶, so
//! the cone image is all of R⁶). Two certificates, tried in order:
//! 1. *Witness*: f_i = λ_i n_fi leaves a residual wrench r; the least-norm correction has size
//!    ≤ |r|/σ_min(M). If that is below every force's clearance to its cone, an exact equilibrium
//!    strictly inside the cones exists.
//! 2. *Inscribed pyramid*: an LP finds β ≥ t > 0 with Σ β_k w_k = 0 over the primitive wrenches of a
//!    16-sided pyramid inscribed in each cone; closure of the inscribed pyramid implies closure of the
//!    exact cone. This decides grasps whose forces are not along n_fi (the paper's regulus rule, F3).
//!
//! A grasp neither certifies is reported as not force closure.

use crate::core::tolerance::{CLOSURE_MARGIN, LP_TOL, REL_MARGIN};
use crate::core::{Friction, WrenchFrame};
use crate::geom::{angle_between, Vec3};
use crate::lp::{LpStatus, Simplex};
use crate::orientation::positive_dependency;
use nalgebra::{DMatrix, SMatrix};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Certificate {
    Witness,
    InscribedPyramid,
    None,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verification {
    /// λ_i of Σ λ_i n_fi = 0 (Σ λ_i = 4); zeros when the directions do not positively span R³.
    pub magnitudes: [f64; 4],
    pub equilibrium_residual: f64,
    pub force_closure: bool,
    pub certificate: Certificate,
}

const PYRAMID_SIDES: usize = 16;

/// Verifies one grasp: contact points, inward unit normals, the cones' t₁ (`ContactPoint::tangent`: the
/// inscribed pyramid turns with the object) and unit force directions.
pub fn verify_grasp(
    points: &[Vec3; 4],
    normals: &[Vec3; 4],
    tangents: &[Vec3; 4],
    forces: &[Vec3; 4],
    fr: &Friction,
    frame: &WrenchFrame,
) -> Verification {
    let rel: [Vec3; 4] = std::array::from_fn(|i| (points[i] - frame.center_of_mass) / frame.torque_scale);
    let Some(magnitudes) = positive_dependency(forces) else {
        let fc = pyramid_closure(&rel, normals, tangents, fr);
        return Verification {
            magnitudes: [0.0; 4],
            equilibrium_residual: f64::INFINITY,
            force_closure: fc,
            certificate: if fc {
                Certificate::InscribedPyramid
            } else {
                Certificate::None
            },
        };
    };
    let moment: Vec3 = (0..4).map(|i| rel[i].cross(&forces[i]) * magnitudes[i]).sum();
    let force: Vec3 = (0..4).map(|i| forces[i] * magnitudes[i]).sum();
    let equilibrium_residual = moment.norm() / 4.0;
    let mut v = Verification {
        magnitudes,
        equilibrium_residual,
        force_closure: false,
        certificate: Certificate::None,
    };
    if witness_closure(&rel, normals, forces, &magnitudes, &force, &moment, fr) {
        v.force_closure = true;
        v.certificate = Certificate::Witness;
    } else if pyramid_closure(&rel, normals, tangents, fr) {
        v.force_closure = true;
        v.certificate = Certificate::InscribedPyramid;
    }
    v
}

/// The planned contact forces of unit `directions`: each times its magnitude λ_i of Σ λ_i n_fi = 0,
/// Σ λ_i = 4; `None` when they do not balance. The one rule for plans and `evaluate` (both normalise the
/// JSON's directions once first), so a grasp scores the same in both, to the bit.
pub fn planned_forces(directions: &[Vec3; 4]) -> Option<[Vec3; 4]> {
    let lambda = positive_dependency(directions)?;
    Some(std::array::from_fn(|i| directions[i] * lambda[i]))
}

/// The 6×12 map from the four contact forces to the total wrench (scaled torques).
fn wrench_map(rel: &[Vec3; 4]) -> SMatrix<f64, 6, 12> {
    let mut m = SMatrix::<f64, 6, 12>::zeros();
    for i in 0..4 {
        for d in 0..3 {
            let mut e = Vec3::zeros();
            e[d] = 1.0;
            let t = rel[i].cross(&e);
            m[(d, 3 * i + d)] = 1.0;
            for k in 0..3 {
                m[(3 + k, 3 * i + d)] = t[k];
            }
        }
    }
    m
}

fn witness_closure(
    rel: &[Vec3; 4],
    normals: &[Vec3; 4],
    forces: &[Vec3; 4],
    lam: &[f64; 4],
    force: &Vec3,
    moment: &Vec3,
    fr: &Friction,
) -> bool {
    let m = wrench_map(rel);
    let sv = m.svd(false, false).singular_values;
    let (smax, smin) = (sv.max(), sv.min());
    if !(smin > REL_MARGIN * smax) {
        return false;
    }
    let residual = (force.norm_squared() + moment.norm_squared()).sqrt();
    let correction = residual / smin;
    (0..4).all(|i| {
        let tilt = angle_between(&forces[i], &normals[i]);
        let clearance = lam[i] * (fr.alpha - tilt).max(0.0).sin();
        correction < 0.5 * clearance
    })
}

/// LP: maximise t subject to β_k = t + s_k, s ≥ 0, Σ β_k w_k = 0, Σ β_k = 1, over the primitive
/// wrenches of inscribed pyramids; closure iff t > 0 and the wrenches span R⁶.
fn pyramid_closure(rel: &[Vec3; 4], normals: &[Vec3; 4], tangents: &[Vec3; 4], fr: &Friction) -> bool {
    let k = 4 * PYRAMID_SIDES;
    let mut w = DMatrix::<f64>::zeros(6, k);
    for i in 0..4 {
        let (t1, t2) = (tangents[i], normals[i].cross(&tangents[i]));
        for s in 0..PYRAMID_SIDES {
            let th = std::f64::consts::TAU * s as f64 / PYRAMID_SIDES as f64;
            let f = normals[i] + (t1 * th.cos() + t2 * th.sin()) * fr.mu;
            let tq = rel[i].cross(&f);
            let col = i * PYRAMID_SIDES + s;
            for d in 0..3 {
                w[(d, col)] = f[d];
                w[(3 + d, col)] = tq[d];
            }
        }
    }
    if w.rank(REL_MARGIN * w.norm()) < 6 {
        return false;
    }
    // columns: s_0..s_{k-1}, t
    let cols = k + 1;
    let mut a = vec![0.0; 7 * cols];
    for r in 0..6 {
        let mut sum = 0.0;
        for c in 0..k {
            a[r * cols + c] = w[(r, c)];
            sum += w[(r, c)];
        }
        a[r * cols + k] = sum;
    }
    for c in 0..k {
        a[6 * cols + c] = 1.0;
    }
    a[6 * cols + k] = k as f64;
    let b = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let mut cost = vec![0.0; cols];
    cost[k] = -1.0;
    let mut lp = Simplex::new();
    if lp.solve(&a, &b, Some(&cost), 7, cols, LP_TOL) != LpStatus::Optimal {
        return false;
    }
    let mut x = vec![0.0; cols];
    lp.solution(&mut x);
    x[k] > CLOSURE_MARGIN
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::tangent_basis;

    /// `verify_grasp` with the cones turned by world axes, about the origin.
    fn verify(points: &[Vec3; 4], normals: &[Vec3; 4], forces: &[Vec3; 4], fr: &Friction) -> Verification {
        verify_grasp(
            points,
            normals,
            &normals.map(|n| tangent_basis(&n).0),
            forces,
            fr,
            &frame(),
        )
    }

    fn frame() -> WrenchFrame {
        WrenchFrame {
            center_of_mass: Vec3::zeros(),
            torque_scale: 3f64.sqrt(),
        }
    }

    #[test]
    fn a_symmetric_cube_grasp_is_certified_by_its_witness() {
        let fr = Friction::new(0.36).unwrap();
        let normals = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        let points = [
            Vec3::new(-1., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(0., -1., 0.),
            Vec3::new(0., 1., 0.),
        ];
        let t = 0.2;
        let forces = [
            Vec3::new(1., 0., t),
            Vec3::new(-1., 0., t),
            Vec3::new(0., 1., -t),
            Vec3::new(0., -1., -t),
        ]
        .map(|v| v.normalize());
        let v = verify(&points, &normals, &forces, &fr);
        assert!(v.equilibrium_residual < 1e-15);
        assert!(v.force_closure);
        assert_eq!(v.certificate, Certificate::Witness);
        assert!((v.magnitudes.iter().sum::<f64>() - 4.0).abs() < 1e-12);
    }

    #[test]
    fn forces_out_of_equilibrium_fall_back_to_the_pyramid() {
        let fr = Friction::new(0.36).unwrap();
        let normals = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        // contacts offset so the n_f lines do not balance, but the contacts still hold the cube
        let points = [
            Vec3::new(-1., 0.6, 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(0., -1., 0.),
            Vec3::new(0., 1., 0.),
        ];
        let t = 0.2;
        let forces = [
            Vec3::new(1., 0., t),
            Vec3::new(-1., 0., t),
            Vec3::new(0., 1., -t),
            Vec3::new(0., -1., -t),
        ]
        .map(|v| v.normalize());
        let v = verify(&points, &normals, &forces, &fr);
        assert!(v.equilibrium_residual > 1e-3);
        assert!(v.force_closure);
        assert_eq!(v.certificate, Certificate::InscribedPyramid);
    }

    #[test]
    fn four_contacts_on_parallel_faces_are_not_force_closure() {
        // all four contacts on two opposite faces at one line: rotation about that line is free
        let fr = Friction::new(0.36).unwrap();
        let normals = [Vec3::x(), Vec3::x(), -Vec3::x(), -Vec3::x()];
        let points = [
            Vec3::new(-1., 0., 0.),
            Vec3::new(-1., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(1., 0., 0.),
        ];
        let forces = normals;
        let v = verify(&points, &normals, &forces, &fr);
        assert!(!v.force_closure);
        assert_eq!(v.certificate, Certificate::None);
    }
}
