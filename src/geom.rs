//! The one math type of the crate (nalgebra's `Vector3<f64>`) and the few vector helpers every stage uses.
//! Conversions to other math types (parry's points, f32 GPU structs) happen at their own boundaries.

use crate::core::tolerance::ROUNDOFF;

/// A point or vector in object (or scaled) coordinates.
pub type Vec3 = nalgebra::Vector3<f64>;

/// Converts to the plain array form used in JSON and GPU uploads.
pub fn to_array(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Converts from the plain array form used in JSON.
pub fn from_array(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// An orthonormal pair (t1, t2) completing the unit vector `n` to a right-handed frame, fixed in world
/// axes: for 2-D coordinates on a plane, and the independent oracle's cone orientation
/// (`ConeFrame::World`), never for a metric of a plan's default grasps (it would move with the pose).
pub fn tangent_basis(n: &Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = n.cross(&a).normalize();
    (t1, n.cross(&t1))
}

/// The unit direction of the edge a → b in the plane of unit normal `n` (its component along `n`, a
/// rounding residue for an edge of a planar face, removed): the object-fixed t₁ of a face's cones.
pub fn edge_tangent(a: &Vec3, b: &Vec3, n: &Vec3) -> Vec3 {
    let e = b - a;
    (e - n * n.dot(&e)).normalize()
}

/// Angle between two vectors in radians, robust near 0 and pi (atan2 form).
pub fn angle_between(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Rotates unit vector `v` by `angle` towards unit vector `towards`, in the plane they span.
/// When they are parallel the rotation plane is undefined and `v` is returned unchanged.
pub fn rotate_towards(v: &Vec3, towards: &Vec3, angle: f64) -> Vec3 {
    let perp = towards - v * v.dot(towards);
    let len = perp.norm();
    if len < ROUNDOFF {
        return *v;
    }
    (v * angle.cos() + perp / len * angle.sin()).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_basis_is_orthonormal_and_right_handed() {
        for n in [Vec3::x(), Vec3::y(), Vec3::z(), Vec3::new(1.0, 2.0, -3.0).normalize()] {
            let (t1, t2) = tangent_basis(&n);
            assert!(t1.dot(&n).abs() < 1e-15 && t2.dot(&n).abs() < 1e-15 && t1.dot(&t2).abs() < 1e-15);
            assert!((t1.cross(&t2) - n).norm() < 1e-15);
        }
    }

    #[test]
    fn rotate_towards_moves_by_the_angle() {
        let v = rotate_towards(&Vec3::z(), &Vec3::x(), 0.3);
        assert!((angle_between(&v, &Vec3::z()) - 0.3).abs() < 1e-14);
        assert!((angle_between(&v, &Vec3::x()) - (std::f64::consts::FRAC_PI_2 - 0.3)).abs() < 1e-14);
    }
}
