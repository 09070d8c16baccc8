//! Face-set quality Q = q1·q2·q3 (paper §5), exactly as defined there:
//! q1 = (d_cmax − d_c)/d_cmax with d_c the distance from the volume centroid of C_D = conv(A_1..A_4)
//! to c_m; q2 = V_c/V_cmax with V_c the volume of C_D; q3 = r_e/0.333 with r_e the radius of the
//! largest origin-centred sphere inside conv(n_f1..n_f4). The maxima run over all valid sets.
//!
//! As docs/method.md F4 notes, q1's normalisation is affine, so — unlike the paper's remark — the choice of
//! d_cmax can change the ranking; the paper's definition is kept.

use crate::core::tolerance::{QUALITY_SCALE, UNDERFLOW};
use crate::core::FaceSet;
use crate::geom::Vec3;
use crate::orientation::ForceDirections;

mod hull;

pub use hull::{faces_hull, TripleHulls};
pub(crate) use hull::{GrowScratch, GrowingHull};

/// r_e,max of the paper (four directions 109.47° apart give r_e = 1/3; the paper writes 0.333).
pub const R_E_MAX: f64 = 0.333;

/// The per-set ingredients of Q, computed once per valid set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetShape {
    /// V_c: volume of the convex hull of the four faces' vertices.
    pub hull_volume: f64,
    /// Volume centroid of that hull (its distance to c_m is d_c).
    pub hull_centroid: Vec3,
    /// r_e: radius of the largest origin-centred ball in conv(n_f1..n_f4).
    pub inradius: f64,
}

/// Q of one set and its factors (docs/method.md §1.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Q = q1·q2·q3.
    pub q: f64,
    /// q1 = (d_cmax − d_c)/d_cmax, or 1 when every d_c is the same.
    pub q1: f64,
    /// q2 = V_c/V_cmax.
    pub q2: f64,
    /// q3 = r_e/0.333.
    pub q3: f64,
}

/// The shape of a set from its faces' hull ([`faces_hull`]) and r_e of the forces.
pub fn set_shape((hull_volume, hull_centroid): (f64, Vec3), forces: &[Vec3; 4]) -> SetShape {
    SetShape {
        hull_volume,
        hull_centroid,
        inradius: inradius(forces),
    }
}

/// Radius of the largest origin-centred sphere inside the tetrahedron of the force directions' tips:
/// the smallest distance from the origin to its four facet planes (0 if the origin is not inside).
pub fn inradius(f: &[Vec3; 4]) -> f64 {
    const FACETS: [[usize; 4]; 4] = [[1, 2, 3, 0], [0, 2, 3, 1], [0, 1, 3, 2], [0, 1, 2, 3]];
    let mut r = f64::INFINITY;
    for [a, b, c, opposite] in FACETS {
        let n = (f[b] - f[a]).cross(&(f[c] - f[a]));
        let len = n.norm();
        if len < UNDERFLOW {
            return 0.0;
        }
        let n = n / len;
        let h0 = n.dot(&f[a]); // signed height of the facet plane over the origin
        let ho = n.dot(&f[opposite]);
        // the origin must be on the same side of the facet plane as the opposite vertex
        if -h0 * (ho - h0) <= 0.0 {
            return 0.0;
        }
        r = r.min(h0.abs());
    }
    r
}

/// The normalisers of Q (paper §5): maxima over every valid set. `length_tol` (relative to the
/// object's size) absorbs rounding: distances d_c below it count as 0, and when every d_c lies within
/// it of d_cmax the formula would give q1 = 0 to all sets (Q = 0 everywhere, e.g. on the octahedron,
/// where all valid sets share one d_c) — then q1 = 1, since no set is farther from c_m than another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalizers {
    /// d_cmax, after the rounding to 0 below `length_tol`.
    pub dc_max: f64,
    /// V_cmax.
    pub v_max: f64,
    /// Every valid set's d_c is within `length_tol` of `dc_max` (then q1 = 1).
    pub dc_flat: bool,
    /// Distances below it count as 0 (see above).
    pub length_tol: f64,
}

impl Normalizers {
    /// From every valid set's shape (the exhaustive definition).
    pub fn of_all(shapes: &[SetShape], center_of_mass: &Vec3, length_tol: f64) -> Normalizers {
        let dc: Vec<f64> = shapes
            .iter()
            .map(|s| centroid_distance(s, center_of_mass, length_tol))
            .collect();
        let dc_max = dc.iter().cloned().fold(0.0, f64::max);
        let dc_min = dc.iter().cloned().fold(f64::INFINITY, f64::min);
        let v_max = shapes.iter().map(|s| s.hull_volume).fold(0.0, f64::max);
        Normalizers {
            dc_max,
            v_max,
            dc_flat: dc_max - dc_min <= length_tol,
            length_tol,
        }
    }

    /// Q of one valid set.
    pub fn quality(&self, s: &SetShape, center_of_mass: &Vec3) -> Quality {
        let d = centroid_distance(s, center_of_mass, self.length_tol);
        let q1 = if self.dc_flat {
            1.0
        } else {
            ((self.dc_max - d) / self.dc_max).max(0.0)
        };
        let q2 = if self.v_max > 0.0 {
            s.hull_volume / self.v_max
        } else {
            0.0
        };
        let q3 = s.inradius / R_E_MAX;
        Quality {
            q: q1 * q2 * q3,
            q1,
            q2,
            q3,
        }
    }
}

/// d_c: the distance from the hull's volume centroid to c_m, 0 below `length_tol`.
pub fn centroid_distance(s: &SetShape, center_of_mass: &Vec3, length_tol: f64) -> f64 {
    let d = (s.hull_centroid - center_of_mass).norm();
    if d < length_tol {
        0.0
    } else {
        d
    }
}

/// Q for every valid set, normalised over all of them ([`Normalizers::of_all`]).
pub fn qualities(shapes: &[SetShape], center_of_mass: &Vec3, length_tol: f64) -> Vec<Quality> {
    let norm = Normalizers::of_all(shapes, center_of_mass, length_tol);
    shapes.iter().map(|s| norm.quality(s, center_of_mass)).collect()
}

/// A set that passed both phases, with what ranking and contacts need.
#[derive(Clone, Debug)]
pub struct ValidSet {
    /// The four faces, ascending.
    pub faces: FaceSet,
    /// The force directions constructed for the set after it passed orientation.
    pub directions: ForceDirections,
    /// The ingredients of Q.
    pub shape: SetShape,
}

/// Q on the ranking's grid (`QUALITY_GRID`): sets whose keys are equal tie, and ties go to smaller face ids.
pub fn quality_key(q: f64) -> i64 {
    (q * QUALITY_SCALE).round() as i64
}

#[cfg(test)]
mod tests {
    use super::hull::{all_points_hull, hull_volume_centroid, is_one_cycle, SMALL};
    use super::*;
    use parry3d_f64::math::Point;
    use proptest::prelude::*;

    /// The hull volume and centroid as computed before the dedicated hull: parry's convex hull, then a
    /// signed-tetrahedron decomposition about the hull vertices' mean.
    fn hull_volume_centroid_parry(p: &[Vec3]) -> (f64, Vec3) {
        let pts: Vec<Point<f64>> = p.iter().map(|v| Point::new(v.x, v.y, v.z)).collect();
        let Ok((verts, tris)) = parry3d_f64::transformation::try_convex_hull(&pts) else {
            panic!("parry failed")
        };
        let o = verts.iter().fold(Vec3::zeros(), |a, p| a + p.coords) / verts.len() as f64;
        let (mut vol, mut moment) = (0.0, Vec3::zeros());
        for t in &tris {
            let [a, b, c] = t.map(|i| verts[i as usize].coords - o);
            let v = a.dot(&b.cross(&c)) / 6.0;
            vol += v;
            moment += (a + b + c) / 4.0 * v;
        }
        (vol.abs(), o + moment / vol)
    }

    /// Exact reference by brute force: every supporting plane through three points, its face polygon
    /// (2-D hull of the points on it), and the pyramids from an interior point over those faces.
    fn hull_volume_centroid_brute(p: &[Vec3]) -> (f64, Vec3) {
        let o = p.iter().fold(Vec3::zeros(), |a, q| a + q) / p.len() as f64;
        let tol = 1e-12;
        // Facets by the points on them: two facets of a fold too slight for a normal tolerance are
        // still two (comparing normals once merged them and dropped one).
        let mut facets: Vec<Vec<usize>> = Vec::new();
        let (mut vol, mut moment) = (0.0, Vec3::zeros());
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                for k in j + 1..p.len() {
                    let Some(mut n) = (p[j] - p[i]).cross(&(p[k] - p[i])).try_normalize(1e-9) else {
                        continue;
                    };
                    let mut d = n.dot(&p[i]);
                    if n.dot(&o) > d {
                        n = -n;
                        d = -d;
                    }
                    if p.iter().any(|q| n.dot(q) > d + tol) {
                        continue;
                    }
                    let on: Vec<usize> = (0..p.len()).filter(|&m| (n.dot(&p[m]) - d).abs() <= 1e-9).collect();
                    if facets.contains(&on) {
                        continue;
                    }
                    facets.push(on);
                    // the face: 2-D convex hull (monotone chain) of the points on the plane
                    let (t1, t2) = crate::geom::tangent_basis(&n);
                    let mut q: Vec<(f64, f64)> = p
                        .iter()
                        .filter(|q| (n.dot(q) - d).abs() <= 1e-9)
                        .map(|q| (q.dot(&t1), q.dot(&t2)))
                        .collect();
                    q.sort_by(|a, b| a.partial_cmp(b).unwrap());
                    q.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
                    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
                        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
                    };
                    let mut hull: Vec<(f64, f64)> = Vec::new();
                    for pass in 0..2 {
                        let start = hull.len();
                        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
                            Box::new(q.iter())
                        } else {
                            Box::new(q.iter().rev())
                        };
                        for &pt in iter {
                            while hull.len() >= start + 2
                                && cross(hull[hull.len() - 2], hull[hull.len() - 1], pt) <= 0.0
                            {
                                hull.pop();
                            }
                            hull.push(pt);
                        }
                        hull.pop();
                    }
                    // polygon area and centroid in the plane, then the pyramid from o
                    let (mut area, mut cx, mut cy) = (0.0, 0.0, 0.0);
                    for w in 0..hull.len() {
                        let (a, b) = (hull[w], hull[(w + 1) % hull.len()]);
                        let c = a.0 * b.1 - b.0 * a.1;
                        area += c / 2.0;
                        cx += (a.0 + b.0) * c / 6.0;
                        cy += (a.1 + b.1) * c / 6.0;
                    }
                    if area.abs() < 1e-300 {
                        continue;
                    }
                    let centroid = t1 * (cx / area) + t2 * (cy / area) + n * d;
                    let pyramid = area.abs() * (d - n.dot(&o)) / 3.0;
                    vol += pyramid;
                    moment += (o + (centroid - o) * 0.75) * pyramid;
                }
            }
        }
        if vol <= 0.0 {
            return (0.0, o);
        }
        (vol, moment / vol)
    }

    fn assert_same_hull(p: &[Vec3]) {
        let scale = p
            .iter()
            .map(|a| p.iter().map(|b| (a - b).norm()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let (v, c) = hull_volume_centroid(p);
        let (v_ref, c_ref) = hull_volume_centroid_parry(p);
        assert!((v - v_ref).abs() <= 1e-9 * scale.powi(3), "volume {v} vs {v_ref}");
        assert!((c - c_ref).norm() <= 1e-9 * scale, "centroid {c:?} vs {c_ref:?}");
    }

    /// Four convex polygons (`sides` vertices on a circle) in random planes: what set_shape is given.
    fn polygon_sets(sides: std::ops::Range<usize>) -> impl Strategy<Value = Vec<Vec3>> {
        let polygon = (
            proptest::array::uniform3(-1.0f64..1.0),
            proptest::array::uniform3(-1.0f64..1.0),
            0.05f64..1.0,
            sides,
            0.0..std::f64::consts::TAU,
        )
            .prop_map(|(c, axis, r, k, phase)| {
                let axis = Vec3::new(axis[0], axis[1], axis[2] + 1e-3).normalize();
                let (t1, t2) = crate::geom::tangent_basis(&axis);
                let c = Vec3::new(c[0], c[1], c[2]);
                (0..k)
                    .map(|i| {
                        let a = phase + std::f64::consts::TAU * i as f64 / k as f64;
                        c + (t1 * a.cos() + t2 * a.sin()) * r
                    })
                    .collect::<Vec<Vec3>>()
            });
        proptest::collection::vec(polygon, 4).prop_map(|v| v.concat())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        #[test]
        fn the_hull_matches_parry_on_random_polygons(p in polygon_sets(3..9)) {
            assert_same_hull(&p);
        }

        /// More than [`SMALL`] points: the horizon and the cycle are found by scanning.
        #[test]
        fn the_hull_matches_parry_on_many_sided_polygons(p in polygon_sets(17..40)) {
            prop_assume!(p.len() > SMALL);
            assert_same_hull(&p);
        }

        #[test]
        fn the_hull_matches_brute_force_on_random_clouds(p in proptest::collection::vec(proptest::array::uniform3(-1.0f64..1.0), 4..30)) {
            // (parry is no reference here: it returns ~0 for thin tetrahedra that have volume 9e-5)
            let mut p: Vec<Vec3> = p.iter().map(|a| Vec3::new(a[0], a[1], a[2])).collect();
            // duplicates, as where faces share vertices
            p.extend_from_within(..p.len() / 3);
            let (v, c) = hull_volume_centroid(&p);
            let (v_ref, c_ref) = hull_volume_centroid_brute(&p);
            prop_assert!((v - v_ref).abs() <= 1e-9 * 8.0, "volume {} vs {}", v, v_ref);
            if v_ref > 1e-6 {
                prop_assert!((c - c_ref).norm() <= 1e-7, "centroid {:?} vs {:?}", c, c_ref);
            }
        }
    }

    /// Four of the five points nearly coplanar (a slight fold; proptest's shrunk case): scipy's volume,
    /// and the brute-force reference agrees (it once merged the fold's two facets and lost one).
    #[test]
    fn a_quad_facet_counts_once() {
        let a = [
            [0.6138104940727944, -0.8848277646504564, -0.14751973755823566],
            [0.6175316621930298, 0.8675285109875102, 0.054184839423406385],
            [0.4727565213958714, 0.7974566343126663, -0.3006840437600274],
            [0.23754370984150672, 0.16616763706850796, -0.9341566308220186],
            [0.0, 0.0, 0.0],
        ];
        let mut p: Vec<Vec3> = a.iter().map(|a| Vec3::new(a[0], a[1], a[2])).collect();
        p.push(p[0]);
        let (v, c) = hull_volume_centroid(&p);
        assert!((v - 0.18725711429159447).abs() < 1e-12, "{v}");
        let (v_ref, c_ref) = hull_volume_centroid_brute(&p);
        assert!((v - v_ref).abs() < 1e-12 && (c - c_ref).norm() < 1e-12, "{v_ref}");
    }

    /// A hull grown from three faces' hull by a fourth face (what [`faces_hull`] reports) has the
    /// volume and centroid of the hull of all the points at once up to rounding, whatever the faces
    /// (real fixtures, float32 ones turned at random included); so has the volume summed from the
    /// pyramids the fourth face adds (what the cluster table uses).
    #[test]
    fn a_grown_hull_is_the_all_points_hull_up_to_rounding() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for path in [
            "examples/meshes/icosphere_1.obj",
            "examples/meshes/plate_with_hole.obj",
            "tests/fixtures/repro/turned_float32_cylinder_24.stl",
        ] {
            let obj = crate::plan::Object::load(&dir.join(path)).expect("fixture");
            let n = obj.faces.len() as u64;
            let mut seed = 7u64;
            let mut next = || {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((seed >> 33) % n) as usize
            };
            let mut scratch = GrowScratch::default();
            let mut hull = GrowingHull::default();
            let mut compared = 0;
            for _ in 0..400 {
                let set = [next(), next(), next(), next()];
                if (1..4).any(|k| set[..k].contains(&set[k])) {
                    continue;
                }
                let faces = set.map(|f| &obj.faces[f].vertices[..]);
                let (v, g) = all_points_hull(faces);
                if !hull.rebuild(&faces[..3], &mut scratch) {
                    continue;
                }
                let Some((gv, gg)) = hull.with(faces[3], &mut scratch) else {
                    continue;
                };
                let size = obj.mass.bbox_diagonal;
                assert!((gv - v).abs() <= 1e-12 * size.powi(3), "{path} {set:?}: {gv} vs {v}");
                let pyramids = hull
                    .volume_with(hull.volume(), faces[3], &mut scratch)
                    .expect("grows as `with` does");
                assert!(
                    (pyramids - v).abs() <= 1e-12 * size.powi(3),
                    "{path} {set:?}: {pyramids} vs {v}"
                );
                if v > 1e-6 * size.powi(3) {
                    assert!((gg - g).norm() <= 1e-9 * size, "{path} {set:?}: {gg} vs {g}");
                }
                compared += 1;
            }
            assert!(compared > 200, "{path}: {compared}");
        }
    }

    /// The exhaustive screen's triple hulls report exactly what [`faces_hull`] does for each set (the
    /// best-first search computes it set by set, and both must rank alike bit for bit).
    #[test]
    fn triple_hulls_report_the_faces_hull_bit_for_bit() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for path in [
            "examples/meshes/truncated_octahedron.obj",
            "examples/meshes/plate_with_hole.obj",
        ] {
            let obj = crate::plan::Object::load(&dir.join(path)).expect("fixture");
            let n = obj.faces.len();
            let mut hulls = TripleHulls::default();
            let mut set = [0, 1, 2, 3];
            loop {
                let faces = set.map(|f| &obj.faces[f].vertices[..]);
                let (v, g) = hulls.faces_hull(set.map(|f| f as u32), faces);
                let (v2, g2) = faces_hull(faces);
                assert!(v.to_bits() == v2.to_bits() && g == g2, "{path} {set:?}");
                if !crate::combin::next_set(n, &mut set) {
                    break;
                }
            }
        }
    }

    /// Four side faces of a 64-sided cylinder in a random rotation (long thin quads from a float32 STL):
    /// the corner of the first tetrahedron came last and, a rounding error beyond a later facet, was
    /// inserted again, giving 0.000297 (the whole cylinder holds 0.000283). Volume by qhull (scipy).
    #[test]
    fn a_first_corner_is_never_inserted_again() {
        let p = [
            Vec3::new(-0.010545933619141579, -0.03677929565310478, -0.04400075972080231),
            Vec3::new(-0.008582720533013344, -0.035293370485305786, -0.045614853501319885),
            Vec3::new(0.042857713997364044, -0.013238504528999329, 0.037255313247442245),
            Vec3::new(0.04089450091123581, -0.014724429696798325, 0.038869407027959824),
            Vec3::new(-0.044907595962285995, -0.027379397302865982, -0.025172928348183632),
            Vec3::new(-0.04313543438911438, -0.029679136350750923, -0.0256609246134758),
            Vec3::new(0.008305000141263008, -0.0076242717914283276, 0.05720924213528633),
            Vec3::new(0.0065328385680913925, -0.005324533209204674, 0.05769724026322365),
            Vec3::new(-0.04889589175581932, 0.0051337433978915215, -0.03135022148489952),
            Vec3::new(0.0025445425417274237, 0.027188608422875404, 0.05151994526386261),
            Vec3::new(0.003750853007659316, 0.029501760378479958, 0.050155531615018845),
            Vec3::new(-0.04768958315253258, 0.007446895819157362, -0.032714635133743286),
            Vec3::new(-0.010244878940284252, 0.009744384326040745, -0.056569334119558334),
            Vec3::new(0.04119555652141571, 0.03179924935102463, 0.026300832629203796),
            Vec3::new(0.04313543438911438, 0.029679136350750923, 0.0256609246134758),
            Vec3::new(-0.008305000141263008, 0.0076242717914283276, -0.05720924213528633),
        ];
        let (v, _) = hull_volume_centroid(&p);
        assert!((v / 0.00019291962057086997 - 1.0).abs() < 1e-12, "{v}");
    }

    /// Four faces of a plate with a hole, turned and stored as float32 (nearly coplanar vertices): the
    /// tolerance test made sliver facets whose tilted planes broke the surface, giving 1.07e-8 where
    /// qhull (scipy) finds 3.33e-9.
    #[test]
    fn nearly_coplanar_float32_faces_give_qhulls_volume() {
        let p = [
            Vec3::new(-0.002918983343988657, -0.0012903528986498713, -0.0012912909733131528),
            Vec3::new(-0.0019866598304361105, -0.0005157170235179365, -0.0005627909558825195),
            Vec3::new(-0.0003985661023762077, 0.0006027743220329285, -0.0010391679825261235),
            Vec3::new(0.00025720425765030086, 0.0009466297924518585, -0.002244045026600361),
            Vec3::new(-0.0019866598304361105, -0.0005157170235179365, -0.0005627909558825195),
            Vec3::new(-0.0017101067351177335, -8.493662608088925e-05, 0.0013705859892070293),
            Vec3::new(-0.001414146856404841, -0.0004852025886066258, 0.0014174357056617737),
            Vec3::new(-0.001690699951723218, -0.0009159829933196306, -0.0005159412976354361),
            Vec3::new(-0.0017101067351177335, -8.493662608088925e-05, 0.0013705859892070293),
            Vec3::new(-0.00012201298522995785, 0.0010335547849535942, 0.0008942089625634253),
            Vec3::new(0.00017394694441463798, 0.0006332888151519, 0.0009410586790181696),
            Vec3::new(-0.001414146856404841, -0.0004852025886066258, 0.0014174357056617737),
            Vec3::new(-0.0003985661023762077, 0.0006027743220329285, -0.0010391679825261235),
            Vec3::new(-0.00010260617273161188, 0.00020250839588698, -0.000992318382486701),
            Vec3::new(0.00017394694441463798, 0.0006332888151519, 0.0009410586790181696),
            Vec3::new(-0.00012201298522995785, 0.0010335547849535942, 0.0008942089625634253),
        ];
        let (v, _) = hull_volume_centroid(&p);
        assert!((v / 3.3333334258031874e-09 - 1.0).abs() < 1e-12, "{v}");
    }

    /// Both ways of following the edges (the table of small hulls, the scan of large ones).
    #[test]
    fn one_cycle_means_one_simple_loop() {
        let e = |a: u64, b: u64| a << 32 | b;
        for points in [6, SMALL + 1] {
            let cycle = |edges: &[u64]| is_one_cycle(edges, points);
            assert!(cycle(&[e(1, 2), e(2, 3), e(3, 1)]));
            assert!(cycle(&[e(2, 3), e(3, 1), e(1, 2)]));
            assert!(!cycle(&[]));
            assert!(!cycle(&[e(1, 2), e(2, 1), e(3, 4), e(4, 3)]), "two loops");
            assert!(
                !cycle(&[e(1, 2), e(2, 3), e(3, 1), e(1, 4), e(4, 5), e(5, 1)]),
                "pinched"
            );
            assert!(!cycle(&[e(1, 2), e(2, 3)]), "open");
            assert!(!cycle(&[e(1, 2), e(2, 3), e(3, 1), e(4, 5)]), "a stray edge");
        }
    }

    /// Sides and caps of a prism with many sides, turned at random: every hull of four faces lies in
    /// the (convex) prism, and the hull does not depend on the order of its points.
    #[test]
    fn hulls_of_a_turned_prism_lie_inside_it_and_ignore_point_order() {
        let sides = 48;
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20 {
            let axis = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
            let turn = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), rnd() * 6.0);
            let (r, h) = (0.03, 0.1);
            // vertices rounded to f32, as an STL file stores them
            let ring = |z: f64| -> Vec<Vec3> {
                (0..sides)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / sides as f64;
                        (turn * Vec3::new(r * a.cos(), r * a.sin(), z)).map(|x| x as f32 as f64)
                    })
                    .collect()
            };
            let (bottom, top) = (ring(-h / 2.0), ring(h / 2.0));
            let mut faces: Vec<Vec<Vec3>> = (0..sides)
                .map(|i| {
                    let j = (i + 1) % sides;
                    vec![bottom[i], bottom[j], top[j], top[i]]
                })
                .collect();
            faces.push(bottom.clone());
            faces.push(top.clone());
            let inside = std::f64::consts::PI * r * r * h * (1.0 + 1e-6);
            for _ in 0..200 {
                let pick = [0, 1, 2, 3].map(|_| (rnd() * faces.len() as f64) as usize % faces.len());
                let pts: Vec<Vec3> = pick.iter().flat_map(|&f| faces[f].iter().copied()).collect();
                let (v, c) = hull_volume_centroid(&pts);
                assert!(v <= inside, "{pick:?}: {v} > {inside}");
                let reversed: Vec<Vec3> = pts.iter().rev().copied().collect();
                let (v2, c2) = hull_volume_centroid(&reversed);
                assert!(
                    (v - v2).abs() <= 1e-9 * inside && (c - c2).norm() <= 1e-9 * h,
                    "{pick:?}: {v} vs {v2}"
                );
            }
        }
    }

    /// Real meshes (float32 coordinates, thin and many-sided faces): the hull of a face set must not
    /// depend on the order of the faces, the way the first-corner bug did.
    #[test]
    fn hulls_of_real_face_sets_ignore_the_face_order() {
        for file in [
            "robosuite/milk.stl",
            "pybullet/random_807.obj",
            "repro/turned_float32_cylinder_24.stl",
        ] {
            let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("tests/fixtures")
                .join(file);
            let obj = crate::plan::Object::load(&path).unwrap();
            let (n, scale) = (obj.faces.len(), obj.mass.bbox_diagonal);
            let mut seed = 11u64;
            let mut pick = move || {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (seed >> 33) as usize % n
            };
            for _ in 0..3000 {
                let f = [pick(), pick(), pick(), pick()].map(|i| &obj.faces[i].vertices[..]);
                let (v, c) = faces_hull(f);
                let (v2, c2) = faces_hull([f[3], f[2], f[1], f[0]]);
                assert!(
                    (v - v2).abs() <= 1e-9 * v && (c - c2).norm() <= 1e-9 * scale,
                    "{file}: {v} vs {v2}"
                );
            }
        }
    }

    #[test]
    fn the_hull_matches_parry_on_the_bundled_meshes() {
        for mesh in [
            "cuboctahedron",
            "tetrakis_hexahedron",
            "truncated_icosahedron",
            "l_bracket",
            "plate_with_hole",
            "hexagonal_prism",
        ] {
            let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("examples/meshes/{mesh}.obj"));
            let obj = crate::plan::Object::load(&path).unwrap();
            let n = obj.faces.len();
            let mut set = [0, 1, 2, 3];
            loop {
                let pts: Vec<Vec3> = set
                    .iter()
                    .flat_map(|&i| obj.faces[i].vertices.iter().copied())
                    .collect();
                let normals: Vec<Vec3> = set.iter().map(|&i| obj.faces[i].normal).collect();
                // sets whose faces all lie in one plane have no volume; parry does not take them
                let flat = normals.iter().all(|m| (m - normals[0]).norm() < 1e-9)
                    && pts.iter().all(|v| normals[0].dot(&(v - pts[0])).abs() < 1e-9);
                if !flat {
                    assert_same_hull(&pts);
                }
                if !crate::combin::next_set(n, &mut set) {
                    break;
                }
            }
        }
    }

    #[test]
    fn regular_force_directions_reach_the_paper_maximum() {
        let f = [
            Vec3::new(1., 1., 1.),
            Vec3::new(1., -1., -1.),
            Vec3::new(-1., 1., -1.),
            Vec3::new(-1., -1., 1.),
        ]
        .map(|v| v.normalize());
        assert!((inradius(&f) - 1.0 / 3.0).abs() < 1e-12);
        // a set whose directions do not surround the origin has r_e = 0
        let g = [Vec3::x(), Vec3::y(), Vec3::z(), Vec3::new(1., 1., 1.).normalize()];
        assert_eq!(inradius(&g), 0.0);
    }

    #[test]
    fn cube_hull_volume_and_centroid() {
        // two opposite faces of the cube [0,2]^3 span the whole cube
        let bottom = [
            Vec3::new(0., 0., 0.),
            Vec3::new(2., 0., 0.),
            Vec3::new(2., 2., 0.),
            Vec3::new(0., 2., 0.),
        ];
        let top: Vec<Vec3> = bottom.iter().map(|v| v + Vec3::new(0., 0., 2.)).collect();
        let f = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        let s = set_shape(faces_hull([&bottom[..], &top[..], &bottom[..], &top[..]]), &f);
        assert!((s.hull_volume - 8.0).abs() < 1e-12);
        assert!((s.hull_centroid - Vec3::new(1., 1., 1.)).norm() < 1e-12);
    }

    #[test]
    fn qualities_are_normalised_by_the_best_set() {
        let mk = |v: f64, d: f64| SetShape {
            hull_volume: v,
            hull_centroid: Vec3::new(d, 0., 0.),
            inradius: 0.333,
        };
        let q = qualities(&[mk(2.0, 0.0), mk(1.0, 1.0), mk(0.5, 0.5)], &Vec3::zeros(), 1e-9);
        assert!(qualities(&[mk(2.0, 1.0), mk(1.0, 1.0)], &Vec3::zeros(), 1e-9)
            .iter()
            .all(|q| q.q1 == 1.0));
        assert_eq!(q[0].q, 1.0);
        assert_eq!(q[1].q1, 0.0);
        assert!((q[2].q - 0.5 * 0.25).abs() < 1e-15);
    }
}
