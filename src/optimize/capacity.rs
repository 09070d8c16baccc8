//! Contact placement that maximises what a force-controlled hand holds: the fixed-squeeze capacity
//! (`metrics::capacity`), the lesser of its force and torque parts, with each finger holding the
//! normal force of the exact-cone margin's most robust equilibrium at those contacts. The capacity is a
//! minimum over facets of a zonotope whose generators move with the contacts, so it has kinks
//! everywhere; a compass search over the four contacts' chart coordinates (best poll of each round,
//! halving the step when none gains) needs nothing but values.

use super::{exact_equilibrium, Coords, OptimizedContacts, SearchAxes, GAIN};
use crate::core::WrenchFrame;
use crate::geom::Vec3;
use crate::metrics::capacity::planned_capacity;
use crate::metrics::{ContactPoint, MetricInput};
use crate::verify::planned_forces;
use rayon::prelude::*;

/// First step and the step the search stops below, as fractions of each face's radius; and the
/// evaluations one search may spend (each solves a cone program).
const FIRST_STEP: f64 = 0.25;
const MIN_STEP: f64 = 2e-3;
const MAX_EVALUATIONS: usize = 600;

/// min(force, torque) capacity of contacts `points` with unit force directions `forces` in equilibrium,
/// the planned forces by the plans' own rule (`verify::planned_forces`); 0 where they do not balance.
pub fn squeeze_capacity(
    points: &[Vec3; 4],
    normals: &[Vec3; 4],
    tangents: &[Vec3; 4],
    forces: &[Vec3; 4],
    mu: f64,
    frame: &WrenchFrame,
) -> f64 {
    let Some(planned) = planned_forces(forces) else {
        return 0.0;
    };
    let contacts: [ContactPoint; 4] = std::array::from_fn(|i| ContactPoint::new(points[i], normals[i], tangents[i]));
    planned_capacity(&MetricInput::new(&contacts, mu, frame).with_forces(&planned))
        .map_or(0.0, |c| c.force.min(c.torque))
}

/// Maximises the squeeze capacity over one contact per polygon (as `optimize_contacts` takes them),
/// from the best of `seeds` (contacts only: each gets the most robust equilibrium's forces). `None` when
/// no seed has positive capacity. `value` is min(capacity_force, capacity_torque) at the answer.
pub fn optimize_capacity(
    polygons: [&[Vec3]; 4],
    normals: &[Vec3; 4],
    tangents: &[Vec3; 4],
    mu: f64,
    frame: &WrenchFrame,
    seeds: &[[Vec3; 4]],
) -> Option<OptimizedContacts> {
    let axes = SearchAxes::new(polygons, normals, tangents, frame, seeds);
    let value = |x: &Coords| -> Option<(f64, [Vec3; 4])> {
        let points: [Vec3; 4] = std::array::from_fn(|i| axes.charts[i].point(x[i]));
        let forces = exact_equilibrium(&points, &axes.normals, &axes.tangents, mu, &axes.frame)?;
        let c = squeeze_capacity(&points, &axes.normals, &axes.tangents, &forces, mu, &axes.frame);
        Some((c, forces))
    };
    let starts = axes.starts();
    // the best seed, ties to the first
    let (mut x, (mut best, mut forces)) = starts
        .par_iter()
        .map(|x| (*x, value(x).unwrap_or((0.0, [Vec3::zeros(); 4]))))
        .collect::<Vec<_>>()
        .into_iter()
        .reduce(|a, b| if b.1 .0 > a.1 .0 { b } else { a })?;
    if !(best > 0.0) {
        return None;
    }
    let mut evaluations = starts.len();
    let mut step = FIRST_STEP;
    while step >= MIN_STEP && evaluations < MAX_EVALUATIONS {
        let polls: Vec<Coords> = (0..16)
            .map(|k| {
                let (i, axis, sign) = (k / 4, (k / 2) % 2, if k % 2 == 0 { 1.0 } else { -1.0 });
                let mut y = x;
                y[i][axis] += sign * step * axes.charts[i].radius;
                y[i] = axes.charts[i].project(y[i]);
                y
            })
            .filter(|y| y != &x)
            .collect();
        evaluations += polls.len();
        let round: Vec<(usize, f64, [Vec3; 4])> = polls
            .par_iter()
            .enumerate()
            .filter_map(|(k, y)| value(y).map(|(c, f)| (k, c, f)))
            .collect();
        // the best poll, ties to the first, so the answer does not depend on the thread count
        let gain = round
            .into_iter()
            .filter(|p| p.1 > best + GAIN * best.abs())
            .reduce(|a, b| if b.1 > a.1 { b } else { a });
        match gain {
            Some((k, c, f)) => (x, best, forces) = (polls[k], c, f),
            None => step *= 0.5,
        }
    }
    let points: [Vec3; 4] = std::array::from_fn(|i| axes.charts[i].point(x[i]));
    Some(OptimizedContacts {
        points: points.map(|p| axes.back(&p)),
        forces: forces.map(|f| axes.turn_back(&f)),
        value: best,
        evaluations,
        hulls: 0,
    })
}
