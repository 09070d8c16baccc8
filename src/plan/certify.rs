//! Grasps planned on approximate faces, certified on the file's own triangles (docs/method.md §3.1):
//! each contact moves to the nearest point of the surface and takes the inward normal of the
//! triangle there; the forces are solved again (`optimize::exact_equilibrium`: the exact-cone margin's
//! most robust equilibrium, projected onto exact balance), and the grasp is verified and scored with
//! those points and normals. A grasp that does not hold there is dropped, never emitted unverified.

use super::Planner;
use crate::core::tolerance::CERTIFIED_CONE_SLACK;
use crate::core::ConeFrame;
use crate::geom::{edge_tangent, from_array, to_array, Vec3};
use crate::mesh::{Nearest, SurfaceIndex};
use crate::metrics::ContactPoint;
use crate::optimize::exact_equilibrium;
use crate::report::{ContactJson, GraspJson};
use crate::verify::{planned_forces, verify_grasp};

impl Planner<'_> {
    /// `g` moved onto the triangles of `surface` and verified there, with its metrics; `None` when it
    /// is not a force-closure grasp in equilibrium on them.
    pub(crate) fn certified(&self, g: &GraspJson, surface: &SurfaceIndex) -> Option<GraspJson> {
        let near: Vec<Nearest> = g
            .contacts
            .iter()
            .map(|c| surface.nearest(&from_array(c.point)))
            .collect();
        let contacts: Vec<ContactPoint> = near
            .iter()
            .map(|n| self.triangle_contact(surface, n.triangle, n.point))
            .collect::<Option<_>>()?;
        let mu = self.options.friction.mu;
        let points: [Vec3; 4] = std::array::from_fn(|k| contacts[k].point);
        let normals: [Vec3; 4] = std::array::from_fn(|k| contacts[k].normal);
        let tangents: [Vec3; 4] = std::array::from_fn(|k| contacts[k].tangent);
        let directions = exact_equilibrium(&points, &normals, &tangents, mu, &self.frame)?;
        // inside each cone with room to spare: a reader computes the normals from the file's own
        // (unwelded) corners
        let inside = contacts.iter().zip(&directions).all(|(c, d)| {
            let normal = c.normal.dot(d);
            (d - c.normal * normal).norm() < mu * normal * (1.0 - CERTIFIED_CONE_SLACK)
        });
        if !inside {
            return None;
        }
        let check = verify_grasp(&points, &normals, &tangents, &directions, &self.friction, &self.frame);
        if !check.force_closure || check.magnitudes.iter().any(|&m| !(m > 0.0)) {
            return None;
        }
        let (com, r) = (self.frame.center_of_mass, self.frame.torque_scale);
        let scaled: [Vec3; 4] = std::array::from_fn(|k| (points[k] - com) / r);
        let planned = planned_forces(&directions);
        Some(GraspJson {
            grasp_type: crate::contacts::classify_lines(&scaled, &directions),
            contacts: (0..4)
                .map(|k| ContactJson {
                    face: g.contacts[k].face,
                    point: to_array(&points[k]),
                    normal: to_array(&normals[k]),
                    force: to_array(&directions[k]),
                    triangle: Some(near[k].triangle),
                })
                .collect(),
            magnitudes: check.magnitudes,
            equilibrium_residual: check.equilibrium_residual,
            force_closure: check.force_closure,
            metrics: Some(self.metrics_of(&contacts, planned.as_ref().map(|f| &f[..]))),
            ..g.clone()
        })
    }

    /// The contact at `point` on triangle `t` of `surface`, with the triangle's inward normal and its
    /// first edge as the cone's t₁ (world axes with `--cone-frame world`).
    pub(crate) fn triangle_contact(&self, surface: &SurfaceIndex, t: usize, point: Vec3) -> Option<ContactPoint> {
        let [a, b, c] = surface.triangles().get(t)?.map(|i| surface.vertices()[i]);
        // the mesh is wound outward
        let normal = -(b - a).cross(&(c - a)).try_normalize(0.0)?;
        Some(match self.options.cone_frame {
            ConeFrame::Face => ContactPoint::new(point, normal, edge_tangent(&a, &b, &normal)),
            ConeFrame::World => ContactPoint::world(point, normal),
        })
    }
}
