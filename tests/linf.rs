//! ε_L∞ from the summands' faces against the reference hull of the 625 Minkowski-sum points, on random,
//! real and degenerate grasps.

mod common;

use quadgrasp::geom::Vec3;
use quadgrasp::metrics::{epsilon_linf, epsilon_linf_by_hull, ContactPoint};
use quadgrasp::WrenchFrame;

/// splitmix64 in [-1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn vec(&mut self, s: f64) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next()) * s
    }
}

/// Equal to 1e-9 relative; 1e-14 absolute where the origin lies on the boundary (both sides return 0 or
/// rounding noise).
fn same(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-9 * want + 1e-14
}

/// ε_L∞ by the faces equals the hull's (`same`); returns the hull's, NaN where the hull gave up.
fn assert_same(what: &str, g: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> f64 {
    let fast = epsilon_linf(g, mu, 4, frame);
    let hull = epsilon_linf_by_hull(g, mu, 4, frame);
    assert!(fast.is_finite() && fast >= 0.0, "{what}: {fast}");
    if hull.is_nan() {
        return hull;
    }
    assert!(same(fast, hull), "{what}: faces {fast:.17e}, hull {hull:.17e}");
    hull
}

fn unit_frame() -> WrenchFrame {
    WrenchFrame {
        center_of_mass: Vec3::zeros(),
        torque_scale: 1.0,
    }
}

#[test]
fn random_grasps_on_a_sphere_match_the_hull() {
    let mut rng = Rng(7);
    let mut positive = 0;
    for k in 0..200 {
        let g: Vec<ContactPoint> = (0..4)
            .map(|_| {
                let p = rng.vec(1.0).normalize();
                ContactPoint::world(p, (-p + rng.vec(0.4)).normalize())
            })
            .collect();
        let mu = 0.2 + 0.4 * (rng.next() + 1.0);
        let frame = WrenchFrame {
            center_of_mass: rng.vec(0.2),
            torque_scale: 1.0 + 0.5 * rng.next(),
        };
        if assert_same(&format!("random {k}"), &g, mu, &frame) > 0.0 {
            positive += 1;
        }
    }
    assert!(positive > 60, "only {positive} of 200 random grasps are closure");
}

/// Other pyramids: a triangle (no parallel edges) and a hexagon (parallel pairs, planes of an apex edge
/// and a base edge that are not faces).
#[test]
fn three_and_six_sided_pyramids_match_the_hull() {
    let mut rng = Rng(5);
    for (m, cases) in [(3, 24), (6, 4)] {
        for k in 0..cases {
            let g: Vec<ContactPoint> = (0..4)
                .map(|_| {
                    let p = rng.vec(1.0).normalize();
                    ContactPoint::world(p, (-p + rng.vec(0.3)).normalize())
                })
                .collect();
            let frame = unit_frame();
            let (fast, hull) = (
                epsilon_linf(&g, 0.5, m, &frame),
                epsilon_linf_by_hull(&g, 0.5, m, &frame),
            );
            assert!(
                same(fast, hull),
                "m = {m}, case {k}: faces {fast:.17e}, hull {hull:.17e}"
            );
        }
    }
}

#[test]
fn lattice_grasps_on_the_bundled_meshes_match_the_hull() {
    let mut rng = Rng(11);
    for name in [
        "tetrahedron.obj",
        "cube.obj",
        "octahedron.obj",
        "cuboctahedron.obj",
        "l_bracket.obj",
    ] {
        let o = common::load(name);
        let frame = WrenchFrame {
            center_of_mass: o.mass.center_of_mass,
            torque_scale: o.mass.r_max,
        };
        let nf = o.faces.len();
        for k in 0..40 {
            let g: Vec<ContactPoint> = (0..4)
                .map(|_| {
                    let f = &o.faces[((rng.next() + 1.0) * 0.5 * nf as f64) as usize % nf];
                    // a point of the fan triangle (v0, v1, v2), possibly on its edge or vertex
                    let (a, b) = ((rng.next() + 1.0) * 0.5, (rng.next() + 1.0) * 0.5);
                    let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
                    let (a, b) = if k % 5 == 0 { (a.round(), 0.0) } else { (a, b) };
                    let v = &f.vertices;
                    ContactPoint::world(v[0] + (v[1] - v[0]) * a + (v[2] - v[0]) * b, f.normal)
                })
                .collect();
            assert_same(&format!("{name} {k}"), &g, 0.36, &frame);
        }
    }
}

/// Symmetric and repeated contacts: many facets of the sum lie in one hyperplane and have several bases.
#[test]
fn symmetric_and_repeated_contacts_match_the_hull() {
    let c = |p: [f64; 3], n: [f64; 3]| ContactPoint::world(Vec3::from(p), Vec3::from(n));
    let cases = [
        vec![
            c([1., 0., 0.], [-1., 0., 0.]),
            c([-1., 0., 0.], [1., 0., 0.]),
            c([0., 1., 0.], [0., -1., 0.]),
            c([0., -1., 0.], [0., 1., 0.]),
        ],
        vec![
            c([1., 0.2, 0.1], [-1., 0., 0.]),
            c([-1., 0.2, 0.1], [1., 0., 0.]),
            c([0.1, 1., -0.5], [0., -1., 0.]),
            c([0.1, -1., -0.5], [0., 1., 0.]),
        ],
        // two fingers at one point
        vec![
            c([1., 0.2, 0.1], [-1., 0., 0.]),
            c([1., 0.2, 0.1], [-1., 0., 0.]),
            c([-1., -0.3, 0.4], [1., 0., 0.]),
            c([0., 1., 0.], [0., -1., 0.]),
        ],
        // three faces of a cube meeting at a corner, and the opposite corner
        vec![
            c([1., 0.5, 0.5], [-1., 0., 0.]),
            c([0.5, 1., 0.5], [0., -1., 0.]),
            c([0.5, 0.5, 1.], [0., 0., -1.]),
            c([-1., -1., -1.], [1., 1., 1.]),
        ],
    ];
    for (k, g) in cases.iter().enumerate() {
        for mu in [0.1, 0.36, 1.0] {
            let frame = WrenchFrame {
                center_of_mass: Vec3::zeros(),
                torque_scale: 3f64.sqrt(),
            };
            assert_same(&format!("case {k} mu {mu}"), g, mu, &frame);
        }
    }
}

/// ε_L∞ of the near-degenerate grasps below by the oracle's qhull (`tests/linf_reference.py`); NaN where
/// qhull refuses the input.
const QHULL_NEAR_DEGENERATE: [f64; 60] = [
    6.020773135201638e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    0.08262564090048617,
    0.0,
    7.634249825650921e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    0.08262565744593361,
    f64::NAN,
    7.055172113258415e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    0.08262562775763349,
    0.0,
    8.421961967960817e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    5.701575224238841e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    0.0826256416828658,
    f64::NAN,
    3.574218041258823e-08,
    0.08262561645228939,
    0.0,
    f64::NAN,
    0.08262557470652336,
    f64::NAN,
    1.197209131063596e-07,
    f64::NAN,
    0.0,
    f64::NAN,
    0.08262557417688535,
    f64::NAN,
    4.041317200477594e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    0.08262560871505173,
    f64::NAN,
    4.601399846553809e-08,
    f64::NAN,
    0.0,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    0.0,
    f64::NAN,
    0.08262562137874392,
    f64::NAN,
];

/// Near-degenerate grasps: 1e-7 and 1e-12 noise on collinear, coincident and coplanar contacts, as from
/// float32 meshes. The reference is qhull: our hull is not reliable at depths near its tolerance (it gives
/// 0 for the first of these, whose depth is 6.0e-8) and sometimes gives up (NaN).
#[test]
fn near_degenerate_grasps_match_qhull() {
    let mut rng = Rng(23);
    let mut compared = 0;
    for (k, want) in QHULL_NEAR_DEGENERATE.iter().enumerate() {
        let base: [([f64; 3], [f64; 3]); 4] = match k % 3 {
            0 => [
                ([1., 0., 0.], [-1., 0., 0.]),
                ([-1., 0., 0.], [1., 0., 0.]),
                ([1., 0., 0.], [-1., 0., 0.]),
                ([-1., 0., 0.], [1., 0., 0.]),
            ],
            1 => [
                ([1., 0.2, 0.1], [-1., 0., 0.]),
                ([1., 0.2, 0.1], [-1., 0., 0.]),
                ([-1., 0.2, 0.1], [1., 0., 0.]),
                ([0.1, 1., 0.], [0., -1., 0.]),
            ],
            _ => [
                ([1., 0.5, 0.5], [-1., 0., 0.]),
                ([1., -0.5, 0.5], [-1., 0., 0.]),
                ([-1., 0.5, -0.5], [1., 0., 0.]),
                ([-1., -0.5, -0.5], [1., 0., 0.]),
            ],
        };
        let noise = if k % 2 == 0 { 1e-7 } else { 1e-12 };
        let g: Vec<ContactPoint> = base
            .iter()
            .map(|(p, n)| {
                ContactPoint::world(
                    Vec3::from(*p) + rng.vec(noise),
                    (Vec3::from(*n) + rng.vec(noise)).normalize(),
                )
            })
            .collect();
        let got = epsilon_linf(&g, 0.36, 4, &unit_frame());
        assert!(got.is_finite() && got >= 0.0, "case {k}: {got}");
        if !want.is_nan() {
            assert!(same(got, *want), "case {k}: faces {got:.17e}, qhull {want:.17e}");
            compared += 1;
        }
    }
    assert!(compared >= 30, "qhull answered only {compared} of 60");
}
