//! Property tests of the orientation stage: the two criteria agree, the F2 rule and the cones keep
//! their guarantees.

use super::hull::affine_minimiser;
use super::star::{base_point, raise_singular_values};
use super::*;
use crate::core::tolerance::CONE_SLACK;
use crate::geom::{angle_between, rotate_towards};
use nalgebra::{Matrix3, Matrix4x3};
use proptest::prelude::*;

/// hull_distance before it skipped the sub-simplices that cannot hold the nearest point.
fn hull_distance_reference(p: &[Vec3; 4]) -> HullDistance {
    let mut best = HullDistance {
        distance: f64::INFINITY,
        point: Vec3::zeros(),
        weights: [0.0; 4],
    };
    for mask in 1u32..16 {
        if let Some((w, q)) = affine_minimiser(p, mask) {
            let d = q.norm();
            if d < best.distance {
                best = HullDistance {
                    distance: d,
                    point: q,
                    weights: w,
                };
            }
        }
    }
    best
}

/// star_normals before its SVD-free path for well-spread normals.
fn star_normals_reference(n: &[Vec3; 4], fr: &Friction) -> Option<[Vec3; 4]> {
    let hd = hull_distance_reference(n);
    let s = fr.sin_alpha;
    if !(hd.distance < s) {
        return None;
    }
    let (c, w) = base_point(n, &hd, s)?;
    let kappa = (s - c.norm()) / 2.0;
    // U: rows n_i - c'. Its columns are orthogonal to w'.
    let u = Matrix4x3::from_fn(|i, j| n[i][j] - c[j]);
    raise_singular_values(&u, &w, kappa)
}

/// The plain search [`largest_inscribed_cone`] replaced, kept to check it: every KKT candidate
/// scored by its clearance in radians, cap-and-two-planes by a 45-step bisection.
fn largest_inscribed_cone_reference(n: &Vec3, alpha: f64, g: &[Vec3; 4]) -> (Vec3, f64) {
    let clearance = |a: &Vec3| -> f64 {
        let mut d = alpha - angle_between(a, n);
        for gk in g {
            d = d.min(gk.dot(a).clamp(-1.0, 1.0).asin());
        }
        d
    };
    // A candidate that is optimal for a relaxation (a subset of the constraints) and meets all the
    // others is optimal outright; most sets end at the first or second stage.
    let c = clearance(n);
    if c >= alpha - CONE_SLACK {
        return (*n, c);
    }
    let mut best = (*n, c);
    let mut consider = |a: Vec3| {
        if a.iter().all(|x| x.is_finite()) {
            let c = clearance(&a);
            if c > best.1 {
                best = (a, c);
            }
        }
    };
    for gk in g {
        // cap and one plane: rotate the axis away from the plane by half the deficit.
        let beta = gk.dot(n).clamp(-1.0, 1.0).asin();
        let t = (alpha - beta) / 2.0;
        if t > 0.0 {
            let a = rotate_towards(n, gk, t);
            consider(a);
            if clearance(&a) >= (alpha + beta) / 2.0 - CONE_SLACK {
                return best;
            }
        }
    }
    for j in 0..4 {
        for k in j + 1..4 {
            // two planes (the lune's bisector) and cap with two planes
            let sum = g[j] + g[k];
            if sum.norm() > 1e-12 {
                consider(sum.normalize());
            }
            if let Some(a) = cap_and_two_planes_bisection(n, alpha, &g[j], &g[k]) {
                consider(a);
            }
            for l in k + 1..4 {
                let m = Matrix3::from_rows(&[g[j].transpose(), g[k].transpose(), g[l].transpose()]);
                if let Some(inv) = m.try_inverse() {
                    let a = inv * Vec3::new(1.0, 1.0, 1.0);
                    if a.norm() > 0.0 {
                        let a = a.normalize();
                        consider(if g[j].dot(&a) >= 0.0 { a } else { -a });
                    }
                }
            }
        }
    }
    best
}

/// The axis equidistant from planes j and k whose distance to them equals its clearance inside the cap:
/// on the bisector great circle, between the peaks of the two distances, found by bisection.
fn cap_and_two_planes_bisection(n: &Vec3, alpha: f64, gj: &Vec3, gk: &Vec3) -> Option<Vec3> {
    let axis = gj - gk;
    if axis.norm() < 1e-12 {
        return None;
    }
    let axis = axis.normalize();
    let proj = |v: &Vec3| -> Option<Vec3> {
        let p = v - axis * axis.dot(v);
        (p.norm() > 1e-12).then(|| p.normalize())
    };
    let (pn, pg) = (proj(n)?, proj(gj)?);
    let plane_d = |a: &Vec3| gj.dot(a).clamp(-1.0, 1.0).asin();
    let cap_d = |a: &Vec3| alpha - angle_between(a, n);
    // walk from the cap's peak pn towards the planes' peak pg
    let span = angle_between(&pn, &pg);
    let at = |t: f64| rotate_towards(&pn, &pg, t);
    if plane_d(&pn) >= cap_d(&pn) {
        return Some(pn);
    }
    if cap_d(&pg) >= plane_d(&pg) {
        return Some(pg);
    }
    let (mut lo, mut hi) = (0.0, span);
    for _ in 0..45 {
        let mid = 0.5 * (lo + hi);
        let a = at(mid);
        if plane_d(&a) < cap_d(&a) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(at(0.5 * (lo + hi)))
}

fn fr() -> Friction {
    Friction::new(0.36).unwrap()
}

fn unit(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2]).normalize()
}

#[test]
fn regular_tetrahedron_normals_contain_the_origin() {
    let n = [
        unit([1., 1., 1.]),
        unit([1., -1., -1.]),
        unit([-1., 1., -1.]),
        unit([-1., -1., 1.]),
    ];
    let hd = hull_distance(&n);
    assert!(hd.distance < 1e-12);
    let fd = force_directions(&n, &fr()).unwrap();
    // *n_i = n_i here (paper's rule), and the forces stay inside the cones
    for i in 0..4 {
        assert!((fd.star[i] - n[i]).norm() < 1e-12);
        assert!(angle_between(&fd.forces[i], &n[i]) < fr().alpha);
    }
}

#[test]
fn cube_side_faces_need_the_coplanar_rule() {
    // four side faces of a cube: coplanar normals through the origin (paper Fig. 9b)
    let n = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
    assert!(passes_delta(&n, &fr()) && passes_proposition1(&n, &fr()));
    let fd = force_directions(&n, &fr()).unwrap();
    for i in 0..4 {
        assert!(angle_between(&fd.forces[i], &n[i]) < fr().alpha);
    }
    assert!(positive_dependency(&fd.forces).is_some());
}

#[test]
fn a_set_with_all_normals_in_one_hemisphere_fails() {
    let n = [
        unit([0., 0., 1.]),
        unit([1., 0., 1.]),
        unit([0., 1., 1.]),
        unit([-1., -1., 2.]),
    ];
    assert!(!passes_delta(&n, &fr()) && !passes_proposition1(&n, &fr()));
    assert!(force_directions(&n, &fr()).is_none());
}

fn assert_same_cone(n: &Vec3, fr: &Friction, g: &[Vec3; 4], thin_ok: bool) {
    let (a, gamma) = largest_inscribed_cone(n, fr, g);
    let (a_ref, gamma_ref) = largest_inscribed_cone_reference(n, fr.alpha, g);
    // Thin cones between nearly parallel planes have flat optima: there the axes may differ by more
    // than rounding, but the fast one is never narrower.
    let dist = (a - a_ref).norm();
    let same = dist < 1e-12 || (thin_ok && dist < 1e-9 && gamma_ref < 1e-2 && gamma >= gamma_ref - 1e-15);
    assert!(
        same && (gamma - gamma_ref).abs() < 1e-12,
        "n={n:?} g={g:?}: {a:?} {gamma} vs {a_ref:?} {gamma_ref}"
    );
}

#[test]
fn the_fast_cone_search_agrees_on_the_bundled_meshes() {
    let fr = fr();
    for mesh in [
        "cuboctahedron",
        "tetrakis_hexahedron",
        "truncated_icosahedron",
        "tetrahedron",
        "cube",
        "l_bracket",
    ] {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("examples/meshes/{mesh}.obj"));
        let obj = crate::plan::Object::load(&path).unwrap();
        let normals: Vec<Vec3> = obj.faces.iter().map(|f| f.normal).collect();
        let mut cones = 0;
        let mut set = [0, 1, 2, 3];
        loop {
            let n = set.map(|i| normals[i]);
            if let Some(star) = star_normals(&n, &fr) {
                let t = trihedra(&star);
                for i in 0..4 {
                    assert_same_cone(&n[i], &fr, &t[i], false);
                    cones += 1;
                }
            }
            if !crate::combin::next_set(normals.len(), &mut set) {
                break;
            }
        }
        assert!(cones > 0, "{mesh}");
    }
}

fn random_unit() -> impl Strategy<Value = Vec3> {
    (0.0..std::f64::consts::TAU, -1.0f64..1.0).prop_map(|(phi, z)| {
        let r = (1.0 - z * z).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

/// Random normals, plus coplanar sets (all normals in one plane, tilted) and near-boundary sets.
fn normal_sets() -> impl Strategy<Value = [Vec3; 4]> {
    let generic = [random_unit(), random_unit(), random_unit(), random_unit()];
    let coplanar = (
        random_unit(),
        -0.5f64..0.5,
        proptest::array::uniform4(0.0..std::f64::consts::TAU),
    )
        .prop_map(|(axis, h, angles)| {
            let e1 = axis
                .cross(&if axis.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() })
                .normalize();
            let e2 = axis.cross(&e1);
            let r = (1.0 - h * h).sqrt();
            angles.map(|a| e1 * (r * a.cos()) + e2 * (r * a.sin()) + axis * h)
        });
    prop_oneof![generic.prop_map(|a| a), coplanar]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, max_global_rejects: 4096, ..ProptestConfig::default() })]
    #[test]
    fn proposition1_agrees_with_delta(n in normal_sets(), mu in 0.05f64..1.5) {
        let fr = Friction::new(mu).unwrap();
        let d = hull_distance(&n).distance;
        prop_assume!((d - fr.sin_alpha).abs() > 1e-9);
        prop_assert_eq!(passes_proposition1(&n, &fr), passes_delta(&n, &fr), "delta={} sin_alpha={}", d, fr.sin_alpha);
    }

    #[test]
    fn force_directions_span_and_stay_inside_their_cones(n in normal_sets(), mu in 0.05f64..1.5) {
        let fr = Friction::new(mu).unwrap();
        let d = hull_distance(&n).distance;
        // Passing by 1e-4 or more: a set passing by 4.8e-6 (μ 0.17) needed two star normals
        // antipodal to 2e-6, whose trihedra came out thinner than rounding (largest inscribed cones
        // −1e-12): it gets no force directions and counts as failing, alike in every path.
        prop_assume!(d < fr.sin_alpha - 1e-4);
        let fd = force_directions(&n, &fr);
        prop_assert!(fd.is_some(), "a set that passes orientation must get force directions");
        let fd = fd.unwrap();
        for i in 0..4 {
            prop_assert!(angle_between(&fd.star[i], &n[i]) < fr.alpha);
            prop_assert!(angle_between(&fd.forces[i], &n[i]) + fd.half_angles[i] <= fr.alpha + 1e-9);
            prop_assert!(fd.half_angles[i] > 0.0);
        }
        prop_assert!(fd.magnitudes.iter().all(|&l| l > 0.0));
    }

    #[test]
    fn the_fast_hull_distance_and_star_normals_match_the_references(n in normal_sets(), mu in 0.05f64..1.5) {
        let fr = Friction::new(mu).unwrap();
        let (fast, slow) = (hull_distance(&n), hull_distance_reference(&n));
        prop_assert!((fast.distance - slow.distance).abs() < 1e-15 && (fast.point - slow.point).norm() < 1e-15);
        prop_assert!((0..4).all(|i| (fast.weights[i] - slow.weights[i]).abs() < 1e-12), "{:?} vs {:?}", fast, slow);
        match (star_normals(&n, &fr), star_normals_reference(&n, &fr)) {
            (Some(a), Some(b)) => prop_assert!((0..4).all(|i| (a[i] - b[i]).norm() < 1e-12), "{:?} vs {:?}", a, b),
            (a, b) => prop_assert!(a.is_none() && b.is_none(), "{:?} vs {:?}", a, b),
        }
    }

    #[test]
    fn the_fast_cone_search_finds_the_reference_optimum(n in normal_sets(), mu in 0.05f64..1.5) {
        let fr = Friction::new(mu).unwrap();
        prop_assume!(hull_distance(&n).distance < fr.sin_alpha - 1e-9);
        let t = trihedra(&star_normals(&n, &fr).unwrap());
        for i in 0..4 {
            assert_same_cone(&n[i], &fr, &t[i], true);
        }
    }

    #[test]
    fn passes_delta_is_the_hull_distance_test_for_every_hint(n in normal_sets(), mu in 0.05f64..1.5, hint in 0u32..16) {
        let fr = Friction::new(mu).unwrap();
        let expected = hull_distance(&n).distance < fr.sin_alpha;
        prop_assert_eq!(passes_delta(&n, &fr), expected);
        prop_assert_eq!(passes_delta_hinted(&n, &fr, hint), expected);
    }

    #[test]
    fn a_passing_triple_passes_with_any_fourth_normal(n in normal_sets(), d in proptest::array::uniform3(-1.0f64..1.0), mu in 0.05f64..1.5) {
        let fr = Friction::new(mu).unwrap();
        let mut other = n;
        other[3] = Vec3::new(d[0], d[1], d[2] + 1e-3).normalize();
        if triple_passes(&n, &fr) {
            prop_assert!(passes_delta(&n, &fr) && passes_delta(&other, &fr));
        }
    }

    #[test]
    fn hull_distance_is_the_minimum_over_sampled_hull_points(n in normal_sets(), w in proptest::array::uniform4(0.0f64..1.0)) {
        let s: f64 = w.iter().sum::<f64>() + 1e-12;
        let p = (0..4).fold(Vec3::zeros(), |acc, i| acc + n[i] * (w[i] / s));
        prop_assert!(hull_distance(&n).distance <= p.norm() + 1e-12);
    }
}
