//! Wrench-space metrics against the independent oracle, and the hull against brute force.
//!
//! Reference numbers come from `tests/metrics_reference.py` (run as
//! `python3 tests/metrics_reference.py ../shared/oracle`), which calls the oracle's own
//! `primitive_wrenches`, `epsilon_l1` (qhull) and `lattice`; ε_L∞ and the volume use scipy's qhull on the
//! same wrenches, and min μ is bracketed by LPs on inscribed and circumscribed 512-sided pyramids.

use proptest::prelude::*;
use quadgrasp::core::WrenchFrame;
use quadgrasp::geom::Vec3;
use quadgrasp::metrics::hull::{convex_hull, nearest_facets, volume, HullError};
use quadgrasp::metrics::*;

const MU: f64 = 0.36;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-12)
}

fn assert_close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(close(got, want, rel), "{what}: got {got:.17e}, want {want:.17e}");
}

/// The regular tetrahedron of `tetrahedron.obj`: faces as (outward-CCW polygon, inward unit normal).
/// The regular tetrahedron's faces with world-axis cone tangents (the oracle's).
fn tetrahedron() -> [(Vec<Vec3>, Vec3, Vec3); 4] {
    let v = [
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(1.0, -1.0, -1.0),
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(-1.0, -1.0, 1.0),
    ];
    let face = |a: usize, b: usize, c: usize| {
        let p = vec![v[a], v[b], v[c]];
        let n = -(p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
        (p, n, quadgrasp::geom::tangent_basis(&n).0)
    };
    [face(1, 2, 0), face(3, 0, 2), face(3, 2, 1), face(3, 1, 0)]
}

fn centroid(poly: &[Vec3]) -> Vec3 {
    poly.iter().sum::<Vec3>() / poly.len() as f64
}

fn origin_frame() -> WrenchFrame {
    WrenchFrame {
        center_of_mass: Vec3::zeros(),
        torque_scale: 3f64.sqrt(),
    }
}

fn tet_centroid_grasp() -> Vec<ContactPoint> {
    tetrahedron()
        .iter()
        .map(|(p, n, _)| ContactPoint::world(centroid(p), *n))
        .collect()
}

fn tet_offset_grasp() -> Vec<ContactPoint> {
    tetrahedron()
        .iter()
        .map(|(p, n, _)| {
            let c = centroid(p);
            ContactPoint::world(c + 0.3 * (p[0] - c) + 0.1 * (p[1] - c), *n)
        })
        .collect()
}

fn contacts(points: [[f64; 3]; 4], normals: [[f64; 3]; 4]) -> Vec<ContactPoint> {
    points
        .iter()
        .zip(normals.iter())
        .map(|(p, n)| ContactPoint::world(Vec3::from(*p), Vec3::from(*n)))
        .collect()
}

/// Cube [-1,1]^3, one contact on each of the side faces x = ±1, y = ±1, deliberately not symmetric.
fn cube_sides_grasp() -> Vec<ContactPoint> {
    contacts(
        [[1.0, 0.2, 0.1], [-1.0, -0.3, 0.4], [0.1, 1.0, -0.5], [-0.2, -1.0, 0.3]],
        [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
    )
}

struct Reference {
    eps_l1_m4: f64,
    eps_l1_m8: f64,
    eps_linf_m4: f64,
    volume_m8: f64,
    /// (lower, upper) bounds on the exact-cone min μ.
    min_mu: (f64, f64),
}

fn check(name: &str, g: &[ContactPoint], frame: &WrenchFrame, r: &Reference) {
    assert_close(
        &format!("{name} eps_l1 m4"),
        epsilon_l1(g, MU, 4, frame),
        r.eps_l1_m4,
        1e-6,
    );
    assert_close(
        &format!("{name} eps_l1 m8"),
        epsilon_l1(g, MU, 8, frame),
        r.eps_l1_m8,
        1e-6,
    );
    assert_close(
        &format!("{name} eps_linf m4"),
        epsilon_linf(g, MU, 4, frame),
        r.eps_linf_m4,
        1e-6,
    );
    assert_close(
        &format!("{name} volume m8"),
        gws_volume(g, MU, 8, frame),
        r.volume_m8,
        1e-6,
    );
    let mm = min_mu(g, frame).expect("force-closure for some mu");
    assert!(
        mm >= r.min_mu.0 * (1.0 - 1e-6) && mm <= r.min_mu.1 * (1.0 + 1e-6) + 1e-8,
        "{name} min_mu {mm} outside {:?}",
        r.min_mu
    );
}

#[test]
fn tetrahedron_face_centroids_match_the_oracle() {
    let g = tet_centroid_grasp();
    // docs/method.md F6 quotes 0.0755 for ε_L1 (m = 4).
    let r = Reference {
        eps_l1_m4: 0.07554760805304091,
        eps_l1_m8: 0.08521824483144495,
        eps_linf_m4: 0.26366320749733535,
        volume_m8: 0.002812471316468014,
        // Lines of action meet at the centre: pure normal forces balance, so any μ > 0 closes.
        min_mu: (0.0, 1.2e-10),
    };
    check("tet centroids", &g, &origin_frame(), &r);
}

#[test]
fn tetrahedron_offset_contacts_match_the_oracle() {
    let r = Reference {
        eps_l1_m4: 0.0,
        eps_l1_m8: 0.004479257782596342,
        eps_linf_m4: 0.0,
        volume_m8: 0.0031580656328343733,
        min_mu: (0.3267010532817949, 0.32670720345777227),
    };
    check("tet offset", &tet_offset_grasp(), &origin_frame(), &r);
}

#[test]
fn cube_side_contacts_match_the_oracle() {
    let r = Reference {
        eps_l1_m4: 0.005712961050600023,
        eps_l1_m8: 0.010028198898158612,
        eps_linf_m4: 0.015288094165728617,
        volume_m8: 0.011328994946010217,
        min_mu: (0.2915428956202959, 0.2915483839387889),
    };
    check("cube sides", &cube_sides_grasp(), &origin_frame(), &r);
}

#[test]
fn shifted_centre_of_mass_and_torque_scale_match_the_oracle() {
    let frame = WrenchFrame {
        center_of_mass: Vec3::new(0.3, -0.2, 0.1),
        torque_scale: 2.5,
    };
    let r = Reference {
        eps_l1_m4: 0.004001026091488669,
        eps_l1_m8: 0.006949044023914483,
        eps_linf_m4: 0.010701664633767406,
        volume_m8: 0.0037674998102747003,
        min_mu: (0.29154289566577063, 0.29154838398426364),
    };
    check("cube sides, shifted com", &cube_sides_grasp(), &frame, &r);
}

#[test]
fn min_mu_is_consistent_with_the_margin() {
    for (name, g) in [("tet offset", tet_offset_grasp()), ("cube sides", cube_sides_grasp())] {
        let frame = origin_frame();
        let mm = min_mu(&g, &frame).unwrap();
        assert!(
            exact_cone_margin(&g, mm * 1.01, &frame) > 0.0,
            "{name}: not closure above min_mu"
        );
        assert!(
            exact_cone_margin(&g, mm * 0.99, &frame) <= 0.0,
            "{name}: closure below min_mu"
        );
    }
}

#[test]
fn symmetric_cube_grasp_is_exact_cone_force_closure() {
    let g = contacts(
        [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]],
        [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
    );
    let frame = origin_frame();
    // Pure normal forces of 1/4 balance, so the margin is μ/4 exactly.
    assert_close("margin", exact_cone_margin(&g, MU, &frame), MU / 4.0, 1e-6);
    assert!(epsilon_l1(&g, MU, 4, &frame) > 0.0);
}

#[test]
fn contacts_on_one_face_are_not_force_closure() {
    let n = [0.0, 0.0, 1.0];
    let g = contacts(
        [
            [0.5, 0.5, -1.0],
            [-0.5, 0.5, -1.0],
            [-0.5, -0.5, -1.0],
            [0.3, -0.6, -1.0],
        ],
        [n; 4],
    );
    let frame = origin_frame();
    assert!(exact_cone_margin(&g, MU, &frame) <= 0.0);
    assert!(exact_cone_margin(&g, 5.0, &frame) <= 0.0);
    assert_eq!(min_mu(&g, &frame), None);
    assert_eq!(epsilon_l1(&g, MU, 4, &frame), 0.0);
    assert_eq!(epsilon_linf(&g, MU, 4, &frame), 0.0);
}

#[test]
fn collinear_contacts_are_rank_deficient_and_score_zero() {
    // Two antipodal pairs on the x axis: nothing resists a rotation about it.
    let g = contacts(
        [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]],
        [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
    );
    let frame = origin_frame();
    assert_eq!(epsilon_l1(&g, MU, 4, &frame), 0.0);
    assert_eq!(epsilon_l1(&g, MU, 8, &frame), 0.0);
    assert_eq!(epsilon_linf(&g, MU, 4, &frame), 0.0);
    assert_eq!(gws_volume(&g, MU, 8, &frame), 0.0);
    assert!(exact_cone_margin(&g, MU, &frame) <= 0.0);
    assert_eq!(min_mu(&g, &frame), None);
    let m = grasp_metrics(&g, None, MU, &frame);
    assert_eq!(m.min_mu, None, "no μ up to the cap (null in the JSON)");
    assert_eq!(MetricsJson::from(&m).min_mu, None);
    assert!(m.exact_cone_margin <= 0.0);
}

#[test]
fn grasp_metrics_gathers_the_metrics_and_round_trips_through_json() {
    let g = cube_sides_grasp();
    let frame = origin_frame();
    let m = grasp_metrics(&g, None, MU, &frame);
    // computed in the grasp's own frame, where each metric alone gives the same bits
    let (own, _) = in_own_frame(&g, &frame);
    let unit = WrenchFrame::unit();
    assert_eq!(m.epsilon_l1_m4, epsilon_l1(&own, MU, 4, &unit));
    assert_eq!(m.epsilon_l1_m8, epsilon_l1(&own, MU, 8, &unit));
    assert_eq!(m.epsilon_linf_m4, epsilon_linf(&own, MU, 4, &unit));
    assert_eq!(m.gws_volume_m8, gws_volume(&own, MU, 8, &unit));
    assert_eq!(m.min_mu, min_mu(&own, &unit));
    // and the same values as in the given frame, to rounding
    assert!((m.epsilon_l1_m4 - epsilon_l1(&g, MU, 4, &frame)).abs() < 1e-14);
    assert!(m.exact_cone_margin > 0.0);
    let back: GraspMetrics = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(back, m);
}

#[test]
fn the_registry_is_the_json_schema_and_each_metric_alone_gives_its_field() {
    let g = cube_sides_grasp();
    let frame = origin_frame();
    let keys: Vec<&str> = METRICS.iter().map(|(k, _)| *k).collect();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(keys, sorted, "keys are unique and in the files' alphabetical order");
    let all = serde_json::to_value(grasp_metrics(&g, None, MU, &frame)).unwrap();
    let json = serde_json::to_value(MetricsJson::from(&grasp_metrics(&g, None, MU, &frame))).unwrap();
    let json_keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(json_keys, keys);
    let (own, _) = in_own_frame(&g, &frame);
    for (key, metric) in METRICS {
        // a fresh input: no hull shared with another metric
        let alone = metric.json(&MetricInput::new(&own, MU, &WrenchFrame::unit()));
        assert_eq!(all[key].as_f64(), alone, "{key}");
    }
}

#[test]
fn lattice_points_follow_the_oracle_rule() {
    let tet = tetrahedron();
    let want8 = [
        [0.8099166666666667, -0.6198333333333332, -0.8099166666666667],
        [0.8099166666666667, -0.14483333333333326, -0.33491666666666675],
        [0.8099166666666667, 0.8051666666666669, 0.6150833333333334],
        [0.33491666666666675, -0.1448333333333333, -0.8099166666666667],
        [0.33491666666666675, 0.3301666666666667, -0.33491666666666675],
        [0.33491666666666675, 0.8051666666666668, 0.14008333333333334],
        [-0.14008333333333334, 0.8051666666666668, -0.33491666666666675],
        [-0.6150833333333334, 0.8051666666666669, -0.8099166666666667],
    ];
    let got = lattice_points(&tet[0].0, 8, 0.05);
    assert_eq!(got.len(), 8);
    for (g, w) in got.iter().zip(want8.iter()) {
        assert!((g - Vec3::from(*w)).norm() < 1e-14, "{g:?} vs {w:?}");
    }
    // A square: two fan triangles, and linspace rounding (1.5 → 2, 4.5 → 4, ties to even).
    let square = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let want5 = [
        [0.3385, 0.18175, 0.0],
        [0.8135, 0.65675, 0.0],
        [0.8135, 0.18175, 0.0],
        [0.18175, 0.8135, 0.0],
        [0.65675, 0.8135, 0.0],
    ];
    let got = lattice_points(&square, 5, 0.05);
    assert_eq!(got.len(), 5);
    for (g, w) in got.iter().zip(want5.iter()) {
        assert!((g - Vec3::from(*w)).norm() < 1e-14, "{g:?} vs {w:?}");
    }
}

#[test]
fn brute_force_optimum_matches_the_oracle_on_the_tetrahedron() {
    let tet = tetrahedron();
    let frame = origin_frame();
    for (k, want) in [(3, 0.14278651044627838), (8, 0.18741882668268614)] {
        let (best, pts) = brute_force_optimum(&tet, k, MU, &frame, None);
        assert_close(&format!("K={k} optimum"), best, want, 1e-6);
        // The returned points are lattice points, one per face, and reproduce the optimum.
        let g: Vec<ContactPoint> = pts
            .iter()
            .zip(tet.iter())
            .map(|(p, (_, n, _))| ContactPoint::world(*p, *n))
            .collect();
        for (p, (poly, ..)) in pts.iter().zip(tet.iter()) {
            assert!(lattice_points(poly, k, 0.05).contains(p));
        }
        assert_eq!(epsilon_l1(&g, MU, 4, &frame), best);
    }
}

#[test]
fn metrics_do_not_depend_on_units() {
    // The same grasp in millimetres: tolerances are relative, and torques are divided by r_max.
    let s = 1000.0;
    let g: Vec<ContactPoint> = cube_sides_grasp()
        .iter()
        .map(|c| ContactPoint::world(c.point * s, c.normal))
        .collect();
    let frame = WrenchFrame {
        center_of_mass: Vec3::zeros(),
        torque_scale: 3f64.sqrt() * s,
    };
    assert_close("eps m4", epsilon_l1(&g, MU, 4, &frame), 0.005712961050600023, 1e-6);
    assert_close("eps linf", epsilon_linf(&g, MU, 4, &frame), 0.015288094165728617, 1e-6);
    assert_close(
        "margin",
        exact_cone_margin(&g, MU, &frame),
        exact_cone_margin(&cube_sides_grasp(), MU, &origin_frame()),
        1e-5,
    );
}

fn rotation(a: f64, b: f64, c: f64) -> nalgebra::Rotation3<f64> {
    nalgebra::Rotation3::from_euler_angles(a, b, c)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Translating contacts and centre of mass together changes no metric.
    #[test]
    fn translation_changes_no_metric(t in prop::array::uniform3(-50.0f64..50.0)) {
        let t = Vec3::from(t);
        let g0 = tet_offset_grasp();
        let f0 = origin_frame();
        let g: Vec<ContactPoint> = g0.iter().map(|c| ContactPoint::world(c.point + t, c.normal)).collect();
        let f = WrenchFrame { center_of_mass: t, torque_scale: f0.torque_scale };
        for m in [4, 8] {
            let (a, b) = (epsilon_l1(&g, MU, m, &f), epsilon_l1(&g0, MU, m, &f0));
            prop_assert!((a - b).abs() <= 1e-9 * b.max(1e-3), "m={} {} vs {}", m, a, b);
        }
        let (a, b) = (gws_volume(&g, MU, 8, &f), gws_volume(&g0, MU, 8, &f0));
        prop_assert!((a - b).abs() <= 1e-9 * b);
        let (a, b) = (exact_cone_margin(&g, MU, &f), exact_cone_margin(&g0, MU, &f0));
        prop_assert!((a - b).abs() <= 1e-6);
    }

    /// A rotation of contacts and centre of mass is an orthogonal map diag(R, R) of wrench space, so the
    /// hull depth of the rotated wrenches and the exact-cone metrics are unchanged. (ε on pyramids is not:
    /// the tangent-basis rule fixes the pyramid's orientation in the world frame, so it turns differently.)
    #[test]
    fn rotation_changes_no_exact_metric(a in -3.0f64..3.0, b in -1.5f64..1.5, c in -3.0f64..3.0, t in prop::array::uniform3(-2.0f64..2.0)) {
        let r = rotation(a, b, c);
        let t = Vec3::from(t);
        let g0 = cube_sides_grasp();
        let f0 = origin_frame();
        let g: Vec<ContactPoint> = g0.iter().map(|q| ContactPoint::world(r * q.point + t, r * q.normal)).collect();
        let f = WrenchFrame { center_of_mass: t, torque_scale: f0.torque_scale };
        let m0 = exact_cone_margin(&g0, MU, &f0);
        prop_assert!((exact_cone_margin(&g, MU, &f) - m0).abs() <= 1e-6 * m0.abs().max(1e-2));
        let w0 = primitive_wrenches(&g0, MU, 8, &f0);
        let w: Vec<[f64; 6]> = w0.iter().map(|w| {
            let (x, y) = (r * Vec3::new(w[0], w[1], w[2]), r * Vec3::new(w[3], w[4], w[5]));
            [x.x, x.y, x.z, y.x, y.y, y.z]
        }).collect();
        let depth = |w: &[[f64; 6]]| convex_hull(w).unwrap().iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
        let (d, d0) = (depth(&w), depth(&w0));
        prop_assert!((d - d0).abs() <= 1e-9 * d0.abs());
        prop_assert!((d0 - epsilon_l1(&g0, MU, 8, &f0)).abs() <= 1e-15);
    }

    #[test]
    fn hull_of_random_points_passes_the_facet_checks(seed in any::<u64>(), n in 7usize..80) {
        check_hull::<6>(&random_points(seed, n, 1.0));
        check_hull::<4>(&random_points(seed, n, 1.0));
        check_hull::<3>(&random_points(seed, n, 1.0));
    }

    /// Points on a coarse integer grid are massively coplanar and cospherical: the hard case for quickhull.
    #[test]
    fn hull_of_grid_points_passes_the_facet_checks(seed in any::<u64>(), n in 7usize..120) {
        let pts: Vec<[f64; 6]> = random_points(seed, n, 1.0).iter().map(|p| p.map(|x| (x * 2.0).round())).collect();
        match convex_hull(&pts) {
            Ok(_) => check_hull::<6>(&pts),
            Err(HullError::Degenerate { rank }) => prop_assert!(rank < 6),
            Err(e) => prop_assert!(false, "{}", e),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The hull grown only near the origin finds the whole hull's nearest facet, or one with the origin
    /// above it when it is outside (random or massively coplanar points), and every facet it returns is
    /// one of the hull's.
    #[test]
    fn nearest_facets_agree_with_the_whole_hull(seed in any::<u64>(), n in 7usize..60, shift in 0.0f64..1.5, grid in any::<bool>(), keep in 1usize..30) {
        let pts: Vec<[f64; 6]> = random_points(seed, n, 1.0)
            .iter()
            .map(|p: &[f64; 6]| {
                let p = if grid { p.map(|x| (x * 2.0).round()) } else { *p };
                std::array::from_fn(|k| p[k] - if k == 0 { shift } else { 0.0 })
            })
            .collect();
        check_nearest(&pts, keep)?;
    }

    /// The same on the wrenches of random grasps on the cube's sides, the search's and the metrics' input,
    /// down to friction so small that each contact's wrenches nearly coincide (rounding then puts hull
    /// vertices above facets; the expansion must still end).
    #[test]
    fn nearest_facets_agree_on_grasp_wrenches(p in prop::array::uniform4(prop::array::uniform2(-0.9f64..0.9)), m in 3usize..9, keep in 1usize..30, mu in prop::sample::select(vec![1e-6, 1e-5, 1.7e-5, 1e-3, MU, 1.0])) {
        // one contact on each of the sides x = ±1, y = ±1 of the cube [-1, 1]³, inward normals
        let g = contacts(
            [[1.0, p[0][0], p[0][1]], [-1.0, p[1][0], p[1][1]], [p[2][0], 1.0, p[2][1]], [p[3][0], -1.0, p[3][1]]],
            [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
        );
        check_nearest(&primitive_wrenches(&g, mu, m, &origin_frame()), keep)?;
    }
}

/// A paper-rule grasp on the cube under friction so small that each contact's wrenches nearly coincide:
/// rounding once put a hull vertex above a facet, and the nearest-facet expansion added it again forever.
#[test]
fn epsilon_l1_ends_when_friction_nearly_vanishes() {
    let g = contacts(
        [
            [0.0, 0.17658994526208857, -1.0],
            [0.0, -1.0000000000000002, 0.1765899452620884],
            [1.0000000000000002, 0.1450849872299137, 0.14508498722991364],
            [-1.0000000000000002, 0.1450849872299137, 0.14508498722991356],
        ],
        [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
    );
    for mu in [1e-6, 1e-5, 1.7e-5, 1e-4] {
        for m in [4, 8] {
            let w = primitive_wrenches(&g, mu, m, &origin_frame());
            check_nearest(&w, 1).unwrap();
            check_nearest(&w, 24).unwrap();
        }
    }
}

/// `nearest_facets(pts, keep)` against `convex_hull(pts)`: the same error, or the same nearest offset (to
/// rounding) when the origin is inside and a non-positive one when it is not, offsets ascending, every
/// facet a supporting plane of the points through its vertices.
fn check_nearest(pts: &[[f64; 6]], keep: usize) -> Result<(), TestCaseError> {
    let dot = |a: &[f64; 6], b: &[f64; 6]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    match (convex_hull(pts), nearest_facets(pts, keep)) {
        (Err(a), Err(b)) => prop_assert_eq!(a, b),
        (Ok(hull), Ok(near)) => {
            prop_assert!(!near.is_empty() && near.len() <= keep);
            // as tight as the whole hull's own facets (near-degenerate input is hulled at a coarser tolerance)
            let worst = hull
                .iter()
                .flat_map(|h| pts.iter().map(move |q| dot(&h.normal, q) - h.offset))
                .fold(0.0, f64::max);
            let (slack, tol) = (f64::max(1e-12, 2.0 * worst), f64::max(1e-9, 2.0 * worst));
            let min = hull.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
            if min > slack {
                prop_assert!(
                    (near[0].offset - min).abs() <= slack,
                    "nearest {} vs the hull's {}",
                    near[0].offset,
                    min
                );
            } else {
                // the origin outside: some facet has it above, not necessarily the farthest such
                prop_assert!(
                    near[0].offset <= 2.0 * slack,
                    "nearest {} with the origin outside ({})",
                    near[0].offset,
                    min
                );
            }
            prop_assert!(near.windows(2).all(|w| w[0].offset <= w[1].offset));
            for f in &near {
                for q in pts {
                    let above = dot(&f.normal, q) - f.offset;
                    prop_assert!(
                        above <= tol,
                        "a point above a returned facet by {} (whole hull: {})",
                        above,
                        worst
                    );
                }
                for &v in &f.vertices {
                    prop_assert!((dot(&f.normal, &pts[v]) - f.offset).abs() <= tol);
                }
            }
        }
        // the nearest facets can be built where the whole hull fails to rounding (never the reverse)
        (Err(HullError::Inconsistent), Ok(near)) => {
            for f in &near {
                prop_assert!(pts.iter().all(|q| dot(&f.normal, q) <= f.offset + 1e-5));
            }
        }
        (a, b) => prop_assert!(
            false,
            "hull {:?} vs nearest {:?}",
            a.map(|f| f.len()),
            b.map(|f| f.len())
        ),
    }
    Ok(())
}

/// Deterministic pseudo-random points in [-s, s]^D (splitmix64).
fn random_points<const D: usize>(seed: u64, n: usize, s: f64) -> Vec<[f64; D]> {
    let mut x = seed;
    let mut next = || {
        x = x.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * s - s
    };
    (0..n).map(|_| std::array::from_fn(|_| next())).collect()
}

/// Every point on the inner side of every facet, every facet's D vertices on its plane, unit normals,
/// and (for small inputs) the facets' planes are exactly the supporting planes found by trying every D-subset.
fn check_hull<const D: usize>(pts: &[[f64; D]]) {
    let facets = convex_hull(pts).expect("full-dimensional input");
    let tol = 1e-9;
    let dot = |a: &[f64; D], b: &[f64; D]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    for f in &facets {
        assert!((dot(&f.normal, &f.normal) - 1.0).abs() < 1e-12);
        for p in pts {
            assert!(dot(&f.normal, p) <= f.offset + tol, "point outside a facet");
        }
        for &v in &f.vertices {
            assert!(
                (dot(&f.normal, &pts[v]) - f.offset).abs() < tol,
                "facet not supported by its vertices"
            );
        }
    }
    if pts.len() <= 12 {
        let mut brute = brute_force_facets(pts, tol);
        let mut ours: Vec<Vec<usize>> = facets
            .iter()
            .map(|f| {
                let mut on: Vec<usize> = (0..pts.len())
                    .filter(|&i| (dot(&f.normal, &pts[i]) - f.offset).abs() < tol)
                    .collect();
                on.sort();
                on
            })
            .collect();
        ours.sort();
        ours.dedup();
        brute.sort();
        brute.dedup();
        assert_eq!(ours, brute, "facet planes differ from brute force");
    }
    // The volume is the same as the sum of the simplices from the centroid (inside) to every facet.
    let g: [f64; D] = std::array::from_fn(|k| pts.iter().map(|p| p[k]).sum::<f64>() / pts.len() as f64);
    let fact: f64 = (1..=D).map(|k| k as f64).product();
    let from_centroid: f64 = facets
        .iter()
        .map(|f| {
            nalgebra::DMatrix::from_fn(D, D, |r, c| pts[f.vertices[r]][c] - g[c])
                .determinant()
                .abs()
                / fact
        })
        .sum();
    let vol = volume(pts, &facets);
    assert!(
        vol > 0.0 && (vol - from_centroid).abs() <= 1e-9 * vol,
        "volume {vol} vs {from_centroid}"
    );
}

/// All supporting hyperplanes through D affinely independent input points, as the sets of points on them.
fn brute_force_facets<const D: usize>(pts: &[[f64; D]], tol: f64) -> Vec<Vec<usize>> {
    let n = pts.len();
    let mut out = Vec::new();
    let mut idx: Vec<usize> = (0..D).collect();
    loop {
        if let Some((normal, offset)) = plane_through(pts, &idx) {
            let side: Vec<f64> = pts
                .iter()
                .map(|p| p.iter().zip(&normal).map(|(x, y)| x * y).sum::<f64>() - offset)
                .collect();
            let (above, below) = (side.iter().any(|&s| s > tol), side.iter().any(|&s| s < -tol));
            if !(above && below) {
                out.push((0..n).filter(|&i| side[i].abs() < tol).collect());
            }
        }
        // Next D-combination in lexicographic order.
        let mut i = D;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if idx[i] < n - D + i {
                idx[i] += 1;
                for j in i + 1..D {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

/// Hyperplane through the given D points by solving for the null vector of the edge matrix (Gaussian
/// elimination with full pivoting, the free unknown set to 1); `None` when the points are dependent.
fn plane_through<const D: usize>(pts: &[[f64; D]], idx: &[usize]) -> Option<([f64; D], f64)> {
    let p0 = pts[idx[0]];
    let mut m: Vec<[f64; D]> = idx[1..]
        .iter()
        .map(|&i| std::array::from_fn(|k| pts[i][k] - p0[k]))
        .collect();
    let mut perm: Vec<usize> = (0..D).collect();
    for r in 0..D - 1 {
        let (mut br, mut bc, mut bv) = (r, r, 0.0);
        for (rr, row) in m.iter().enumerate().skip(r) {
            for c in r..D {
                if row[perm[c]].abs() > bv {
                    (br, bc, bv) = (rr, c, row[perm[c]].abs());
                }
            }
        }
        if bv < 1e-9 {
            return None;
        }
        m.swap(r, br);
        perm.swap(r, bc);
        let pr = m[r];
        for row in m.iter_mut().skip(r + 1) {
            let f = row[perm[r]] / pr[perm[r]];
            for k in 0..D {
                row[k] -= f * pr[k];
            }
        }
    }
    let mut x = [0.0; D];
    x[perm[D - 1]] = 1.0;
    for r in (0..D - 1).rev() {
        let s: f64 = (r + 1..D).map(|c| m[r][perm[c]] * x[perm[c]]).sum();
        x[perm[r]] = -s / m[r][perm[r]];
    }
    let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let x = x.map(|v| v / norm);
    Some((x, x.iter().zip(&p0).map(|(a, b)| a * b).sum()))
}

#[test]
fn hull_of_known_polytopes_has_the_right_volume_and_facets() {
    // Unit hypercube in 6-D: 64 vertices, 12 facet planes, volume 1, plus interior and on-facet points.
    let mut pts: Vec<[f64; 6]> = (0..64u32)
        .map(|b| std::array::from_fn(|k| ((b >> k) & 1) as f64))
        .collect();
    pts.extend(random_points::<6>(7, 40, 0.5).iter().map(|p| p.map(|x| x + 0.5)));
    pts.push([0.5, 0.5, 0.5, 0.5, 0.5, 1.0]);
    let f = convex_hull(&pts).unwrap();
    assert!((volume(&pts, &f) - 1.0).abs() < 1e-12);
    let mut planes: Vec<(usize, bool)> = f
        .iter()
        .map(|f| {
            let k = (0..6)
                .max_by(|&a, &b| f.normal[a].abs().total_cmp(&f.normal[b].abs()))
                .unwrap();
            let outward_positive = f.normal[k] > 0.0;
            assert!((f.normal[k].abs() - 1.0).abs() < 1e-12);
            assert!((f.offset - if outward_positive { 1.0 } else { 0.0 }).abs() < 1e-12);
            (k, outward_positive)
        })
        .collect();
    planes.sort();
    planes.dedup();
    assert_eq!(planes.len(), 12);
    // Standard simplex: volume 1/6!.
    let mut simplex = vec![[0.0; 6]];
    simplex.extend((0..6).map(|k| std::array::from_fn(|j| u8::from(j == k) as f64)));
    let f = convex_hull(&simplex).unwrap();
    assert_eq!(f.len(), 7);
    assert!((volume(&simplex, &f) - 1.0 / 720.0).abs() < 1e-15);
}

#[test]
fn rank_deficient_point_sets_are_reported_not_hulled() {
    // 30 points in a 5-D subspace of 6-D, with and without rounding-level noise.
    let base = random_points::<5>(3, 30, 1.0);
    let flat: Vec<[f64; 6]> = base
        .iter()
        .map(|p| [p[0], p[1], p[2], p[3], p[4], 0.5 * p[0] - p[2]])
        .collect();
    assert_eq!(convex_hull(&flat), Err(HullError::Degenerate { rank: 5 }));
    let noisy: Vec<[f64; 6]> = flat
        .iter()
        .zip(random_points::<6>(4, 30, 1e-14))
        .map(|(p, e)| std::array::from_fn(|k| p[k] + e[k]))
        .collect();
    assert_eq!(convex_hull(&noisy), Err(HullError::Degenerate { rank: 5 }));
    assert_eq!(convex_hull(&[[1.0; 6]; 10]), Err(HullError::Degenerate { rank: 0 }));
    assert_eq!(convex_hull::<6>(&[]), Err(HullError::Degenerate { rank: 0 }));
}

#[test]
fn near_degenerate_hulls_are_retried_until_they_contain_every_point() {
    // Lattice points jittered by 1e-11, just under the first tolerance: without the checked retry about 1 in
    // 140 of these hulls left points far outside.
    for seed in 0..600u64 {
        let n = 40 + (seed as usize * 7) % 110;
        let noise = random_points::<6>(seed + 10_000, n, 5e-12);
        let pts: Vec<[f64; 6]> = random_points::<6>(seed, n, 1.0)
            .iter()
            .zip(noise)
            .map(|(p, e)| std::array::from_fn(|k| (p[k] * 1.5).round() + e[k]))
            .collect();
        let facets = match convex_hull(&pts) {
            Ok(f) => f,
            Err(HullError::Degenerate { .. }) => continue,
            Err(e) => panic!("seed {seed}: {e}"),
        };
        let worst = facets
            .iter()
            .flat_map(|f| {
                pts.iter()
                    .map(move |p| f.normal.iter().zip(p).map(|(a, b)| a * b).sum::<f64>() - f.offset)
            })
            .fold(f64::MIN, f64::max);
        assert!(worst < 1e-6, "seed {seed}: a point lies {worst:e} outside the hull");
    }
}
