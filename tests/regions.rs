//! Independent contact regions (`regions`): sampled combinations inside the certified regions are all
//! force closure by an LP written here (clarabel, its own primitive wrenches: no code shared with the
//! certificate), every region lies inside its inset face and holds its contact, the regions contain the
//! baseline disk, and they move and scale with the object.

mod common;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT};
use common::{load, plan_object, SMALL_MESHES};
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};
use quadgrasp::mesh::TriMesh;
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::regions::{contact_regions, grasp_regions, inset_face, ContactRegions, RegionOptions};
use quadgrasp::report::GraspJson;
use rayon::prelude::*;

type V3 = Vector3<f64>;

/// SplitMix64: a small seeded generator, so the samples are reproducible.
struct Rng(u64);

impl Rng {
    fn seeded(seed: u64) -> Rng {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn index(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n
    }
}

/// The m-sided pyramid of METHOD.md §3 written out again: f_k = n + μ(cos θ_k t1 + sin θ_k t2),
/// t1 = n × (x or y) normalised, t2 = n × t1; wrench (f, (p − c) × f / r).
fn wrenches(points: &[V3; 4], normals: &[V3; 4], mu: f64, m: usize, c: &V3, r: f64) -> DMatrix<f64> {
    let mut w = DMatrix::zeros(6, 4 * m);
    for i in 0..4 {
        let n = normals[i];
        let helper = if n.x.abs() < 0.9 { V3::x() } else { V3::y() };
        let t1 = n.cross(&helper).normalize();
        let t2 = n.cross(&t1);
        for k in 0..m {
            let th = std::f64::consts::TAU * k as f64 / m as f64;
            let f = n + mu * (th.cos() * t1 + th.sin() * t2);
            let tq = (points[i] - c).cross(&f) / r;
            for d in 0..3 {
                w[(d, i * m + k)] = f[d];
                w[(3 + d, i * m + k)] = tq[d];
            }
        }
    }
    w
}

/// Force closure of the pyramids: the wrenches span R⁶ and max t s.t. Σβ w = 0, Σβ = 1, β ≥ t has t > 0
/// (the origin strictly inside their hull).
fn lp_force_closure(w: &DMatrix<f64>) -> bool {
    let sv = w.clone().svd(false, false).singular_values;
    if sv.min() <= 1e-9 * sv.max() {
        return false;
    }
    let n = w.ncols();
    // x = (β_1..β_n, t); minimise −t
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    for d in 0..6 {
        rows.push((0..n).map(|j| (j, w[(d, j)])).collect());
    }
    rows.push((0..n).map(|j| (j, 1.0)).collect());
    for j in 0..n {
        rows.push(vec![(j, -1.0), (n, 1.0)]); // t − β_j + s = 0, s ≥ 0
    }
    let mut b = vec![0.0; 7 + n];
    b[6] = 1.0;
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for col in 0..=n {
        for (r, row) in rows.iter().enumerate() {
            if let Some(&(_, v)) = row.iter().find(|&&(c, _)| c == col) {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(7 + n, n + 1, colptr, rowval, nzval);
    let p = CscMatrix::zeros((n + 1, n + 1));
    let mut q = vec![0.0; n + 1];
    q[n] = -1.0;
    let cones = [ZeroConeT(7), NonnegativeConeT(n)];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) && solver.solution.x[n] > 1e-9
}

/// A uniform point of a convex polygon (fan triangles chosen by area).
fn sample(poly: &[V3], rng: &mut Rng) -> V3 {
    let tri_area = |k: usize| (poly[k] - poly[0]).cross(&(poly[k + 1] - poly[0])).norm();
    let areas: Vec<f64> = (1..poly.len() - 1).map(tri_area).collect();
    let mut x = rng.unit() * areas.iter().sum::<f64>();
    let mut k = 1;
    for (j, a) in areas.iter().enumerate() {
        k = j + 1;
        if x < *a {
            break;
        }
        x -= a;
    }
    let (mut u, mut v) = (rng.unit(), rng.unit());
    if u + v > 1.0 {
        (u, v) = (1.0 - u, 1.0 - v);
    }
    poly[0] + (poly[k] - poly[0]) * u + (poly[k + 1] - poly[0]) * v
}

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

/// Whether `p` is in the convex polygon `poly` (counter-clockwise seen from `-normal`) within `tol`.
fn in_polygon(poly: &[V3], normal: &V3, p: &V3, tol: f64) -> bool {
    let n = poly.len();
    (p - poly[0]).dot(normal).abs() <= tol
        && (0..n).all(|k| {
            let e = poly[(k + 1) % n] - poly[k];
            e.cross(&(p - poly[k])).dot(&-normal) >= -tol * e.norm()
        })
}

/// Checks one grasp's regions; returns the number of sampled combinations.
fn check_grasp(planner: &Planner, g: &GraspJson, samples: usize, seed: u64) -> (usize, ContactRegions) {
    let regions = grasp_regions(planner, g, &RegionOptions::default()).expect("a verified grasp gets regions");
    let diag = planner.object.mass.bbox_diagonal;
    let tol = 1e-9 * diag;
    let normals: [V3; 4] = std::array::from_fn(|k| v3(g.contacts[k].normal));
    let contacts: [V3; 4] = std::array::from_fn(|k| v3(g.contacts[k].point));
    for (k, r) in regions.regions.iter().enumerate() {
        let face = inset_face(planner, g.contacts[k].face);
        let n = normals[k];
        assert!(r.polygon.len() >= 3, "region {k} is degenerate");
        for v in &r.polygon {
            assert!(
                in_polygon(&face, &n, v, tol),
                "region {k} vertex {v:?} outside its inset face"
            );
        }
        // convex and counter-clockwise seen from outside
        let m = r.polygon.len();
        for j in 0..m {
            let (a, b, c) = (r.polygon[j], r.polygon[(j + 1) % m], r.polygon[(j + 2) % m]);
            assert!(
                (b - a).cross(&(c - b)).dot(&-n) >= -1e-12 * diag * diag,
                "region {k} not convex CCW"
            );
        }
        assert!(
            in_polygon(&r.polygon, &n, &contacts[k], tol),
            "region {k} misses its contact"
        );
        // the baseline disk, clipped by the face, fits: inradius ≥ min(baseline, contact's clearance)
        let clearance = (0..face.len())
            .map(|j| {
                let e = face[(j + 1) % face.len()] - face[j];
                e.cross(&(contacts[k] - face[j])).dot(&-n) / e.norm()
            })
            .fold(f64::INFINITY, f64::min);
        let disk = regions.baseline_radius.min(clearance);
        assert!(
            r.inradius >= disk * (1.0 - 1e-9),
            "{} grasp {seed}: region {k}: inradius {} < baseline disk {disk} (clearance {clearance})",
            planner.object.name,
            r.inradius
        );
        assert!(r.area > 0.0);
    }
    let (c, rm) = (v3(planner.frame.center_of_mass.into()), planner.frame.torque_scale);
    let m = regions.sides;
    let mu = planner.options.friction.mu;
    let failures: Vec<[V3; 4]> = (0..samples)
        .into_par_iter()
        .filter_map(|s| {
            let mut rng = Rng::seeded(seed * 1_000_003 + s as u64);
            let pts: [V3; 4] = std::array::from_fn(|k| {
                let poly = &regions.regions[k].polygon;
                // one in ten takes region vertices, where a failure would show first
                if s % 10 == 0 {
                    poly[rng.index(poly.len())]
                } else {
                    sample(poly, &mut rng)
                }
            });
            (!lp_force_closure(&wrenches(&pts, &normals, mu, m, &c, rm))).then_some(pts)
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {samples} combinations not force closure, e.g. {:?}",
        failures.len(),
        failures[0]
    );
    (samples, regions)
}

const SAMPLES: usize = 10_000;

#[test]
fn sampled_combinations_in_the_regions_of_every_bundled_mesh_are_force_closure() {
    for (i, name) in SMALL_MESHES.iter().enumerate() {
        let object = load(name);
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let report = plan_object(&object, PlanOptions::default());
        assert!(!report.grasps.is_empty(), "{name}");
        // the first grasp with the full sample; the others with fewer
        for (k, g) in report.grasps.iter().enumerate() {
            let n = if k == 0 { SAMPLES } else { SAMPLES / 10 };
            check_grasp(&planner, g, n, (i * 10 + k) as u64);
        }
    }
}

/// A random convex polytope: the hull of `n` points on a random ellipsoid, as a closed outward mesh.
fn random_polytope(rng: &mut Rng, n: usize) -> Object {
    let axes = V3::new(rng.range(0.5, 2.0), rng.range(0.5, 2.0), rng.range(0.5, 2.0));
    let pts: Vec<parry3d_f64::math::Point<f64>> = (0..n)
        .map(|_| {
            let d = V3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            let d = d.normalize().component_mul(&axes);
            parry3d_f64::math::Point::new(d.x, d.y, d.z)
        })
        .collect();
    let (vs, tris) = parry3d_f64::transformation::convex_hull(&pts);
    let vertices: Vec<V3> = vs.iter().map(|p| V3::new(p.x, p.y, p.z)).collect();
    let centre = vertices.iter().sum::<V3>() / vertices.len() as f64;
    let triangles: Vec<[usize; 3]> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|x| x as usize);
            let outward = (vertices[b] - vertices[a]).cross(&(vertices[c] - vertices[a]));
            if outward.dot(&(vertices[a] - centre)) > 0.0 {
                [a, b, c]
            } else {
                [a, c, b]
            }
        })
        .collect();
    Object::from_mesh("random".into(), TriMesh::from_raw(vertices, triangles).unwrap()).unwrap()
}

#[test]
fn sampled_combinations_in_the_regions_of_random_polytopes_are_force_closure() {
    let mut rng = Rng::seeded(12);
    let mut checked = 0;
    while checked < 3 {
        let n = 8 + rng.index(8);
        let object = random_polytope(&mut rng, n);
        let report = plan_object(&object, PlanOptions::default());
        let Some(g) = report.grasps.first() else { continue };
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        check_grasp(&planner, g, SAMPLES, 100 + checked);
        checked += 1;
    }
}

#[test]
fn the_certificate_is_not_vacuous_regions_three_times_larger_lose_closure_somewhere() {
    // the same LP finds non-closure combinations once the regions are blown up about their contacts
    let mut found = false;
    for name in ["cube.obj", "tetrahedron.obj", "l_bracket.obj"] {
        let object = load(name);
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let report = plan_object(&object, PlanOptions::default());
        let g = &report.grasps[0];
        let regions = grasp_regions(&planner, g, &RegionOptions::default()).unwrap();
        let normals: [V3; 4] = std::array::from_fn(|k| v3(g.contacts[k].normal));
        let contacts: [V3; 4] = std::array::from_fn(|k| v3(g.contacts[k].point));
        let big: Vec<Vec<V3>> = (0..4)
            .map(|k| {
                regions.regions[k]
                    .polygon
                    .iter()
                    .map(|v| contacts[k] + (v - contacts[k]) * 3.0)
                    .collect()
            })
            .collect();
        let c = planner.frame.center_of_mass;
        let mut rng = Rng::seeded(7);
        for _ in 0..2000 {
            let pts: [V3; 4] = std::array::from_fn(|k| big[k][rng.index(big[k].len())]);
            if !lp_force_closure(&wrenches(
                &pts,
                &normals,
                planner.options.friction.mu,
                8,
                &c,
                planner.frame.torque_scale,
            )) {
                found = true;
                break;
            }
        }
    }
    assert!(found);
}

/// Regions of the same grasp after x ↦ s·R·x + t: polygons map to the moved polygons, inradii scale by s.
fn moved_regions(planner: &Planner, g: &GraspJson, rot: &Matrix3<f64>, s: f64, t: &V3) -> ContactRegions {
    let mv = |p: &V3| rot * p * s + t;
    let faces: Vec<Vec<V3>> = g
        .contacts
        .iter()
        .map(|c| inset_face(planner, c.face).iter().map(mv).collect())
        .collect();
    let contacts: [quadgrasp::metrics::ContactPoint; 4] = std::array::from_fn(|k| {
        let c = planner.contact(g.contacts[k].face, v3(g.contacts[k].point));
        quadgrasp::metrics::ContactPoint::new(mv(&c.point), rot * c.normal, rot * c.tangent)
    });
    let frame = quadgrasp::core::WrenchFrame {
        center_of_mass: mv(&planner.frame.center_of_mass),
        torque_scale: planner.frame.torque_scale * s,
    };
    contact_regions(
        &contacts,
        std::array::from_fn(|k| &faces[k][..]),
        planner.options.friction.mu,
        &frame,
        &RegionOptions::default(),
    )
    .unwrap()
}

#[test]
fn regions_move_and_scale_with_the_object() {
    for name in ["cube.obj", "truncated_octahedron.obj", "l_bracket.obj"] {
        let object = load(name);
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let report = plan_object(&object, PlanOptions::default());
        let g = &report.grasps[0];
        let base = moved_regions(&planner, g, &Matrix3::identity(), 1.0, &V3::zeros());
        // a rigid motion and a scaling keep the friction pyramids on their faces: the regions map exactly
        let (s, t) = (37.5, V3::new(120.0, -4.0, 9.5));
        for rot in [
            Matrix3::identity(),
            *Rotation3::from_euler_angles(0.3, -1.1, 2.0).matrix(),
        ] {
            let moved = moved_regions(&planner, g, &rot, s, &t);
            assert!(
                (moved.margin - base.margin).abs() < 1e-9 * base.margin,
                "{name}: margin is scale-free"
            );
            for (k, (a, b)) in base.regions.iter().zip(&moved.regions).enumerate() {
                let normal = rot * v3(g.contacts[k].normal);
                assert!(
                    (b.inradius - s * a.inradius).abs() < 1e-7 * s * a.inradius,
                    "{name}: inradius scales"
                );
                assert!(
                    (b.area - s * s * a.area).abs() < 1e-7 * s * s * a.area,
                    "{name}: area scales"
                );
                // the same polygon: each lies in the other (moved), within rounding
                let mapped: Vec<V3> = a.polygon.iter().map(|p| rot * p * s + t).collect();
                let tol = 1e-7 * s * object.mass.bbox_diagonal;
                assert!(
                    b.polygon.iter().all(|q| in_polygon(&mapped, &normal, q, tol)),
                    "{name}: moved region grew"
                );
                assert!(
                    mapped.iter().all(|p| in_polygon(&b.polygon, &normal, p, tol)),
                    "{name}: moved region shrank"
                );
            }
        }
    }
}

// ---- command line ----

fn quadgrasp(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args(args)
        .output()
        .unwrap()
}

fn json_of(out: &std::process::Output) -> serde_json::Value {
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn plan_regions_and_evaluate_on_the_command_line() {
    let cube = common::mesh_path("cube.obj");
    let cube = cube.to_str().unwrap();
    let plain = json_of(&quadgrasp(&["plan", cube, "--backend", "cpu", "--json", "-"]));
    assert!(
        !serde_json::to_string(&plain).unwrap().contains("regions"),
        "no regions unless asked"
    );
    let with = json_of(&quadgrasp(&[
        "plan",
        cube,
        "--backend",
        "cpu",
        "--regions",
        "--json",
        "-",
    ]));
    let grasps = with["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty());
    for g in grasps {
        let regions = g["regions"].as_array().unwrap();
        assert_eq!(regions.len(), 4);
        for (k, r) in regions.iter().enumerate() {
            assert_eq!(r["face"], g["contacts"][k]["face"]);
            assert!(r["inradius"].as_f64().unwrap() > 0.0 && r["area"].as_f64().unwrap() > 0.0);
        }
        let cert = &g["regions_certificate"];
        assert!(cert["margin"].as_f64().unwrap() > 0.0, "{cert}");
        assert!(cert["method"].as_str().unwrap().starts_with("normal-fan"));
    }
    // the same regions from a saved plan
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("plan.json");
    std::fs::write(&plan_path, serde_json::to_string(&plain).unwrap()).unwrap();
    let plan_path = plan_path.to_str().unwrap();
    let again = json_of(&quadgrasp(&["regions", cube, plan_path, "--grasp", "0", "--json", "-"]));
    assert_eq!(again["grasps"][0]["regions"], with["grasps"][0]["regions"]);
    let bad = quadgrasp(&["regions", cube, plan_path, "--grasp", "99"]);
    assert_eq!(bad.status.code(), Some(1));
    // a grasp that is not force closure is named, exit 1, one line
    let mut broken = plain.clone();
    broken["grasps"][0]["force_closure"] = serde_json::json!(false);
    let broken_path = dir.path().join("broken.json");
    std::fs::write(&broken_path, serde_json::to_string(&broken).unwrap()).unwrap();
    let out = quadgrasp(&["regions", cube, broken_path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("grasp 0") && err.trim().lines().count() == 1, "{err}");
    // evaluate: the plan's own grasp lies in its regions; a contact moved far on its face does not
    let with_path = dir.path().join("with.json");
    std::fs::write(&with_path, serde_json::to_string(&with).unwrap()).unwrap();
    let with_path = with_path.to_str().unwrap();
    let ev = json_of(&quadgrasp(&["evaluate", cube, with_path]));
    assert_eq!(
        ev["in_regions"]["inside"],
        serde_json::json!(true),
        "{}",
        ev["in_regions"]
    );
    let g = &with["grasps"][0];
    let face = g["contacts"][0]["face"].as_u64().unwrap() as usize;
    let verts = with["faces"][face]["vertices"].as_array().unwrap();
    let xyz = |v: &serde_json::Value| -> Vec<f64> { (0..3).map(|d| v[d].as_f64().unwrap()).collect() };
    let at = xyz(&g["contacts"][0]["point"]);
    // the face corner farthest from the contact, 90 % of the way from the face's centre
    let far = verts
        .iter()
        .map(xyz)
        .max_by(|a, b| {
            let d = |v: &[f64]| (0..3).map(|k| (v[k] - at[k]).powi(2)).sum::<f64>();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let corner: Vec<f64> = (0..3)
        .map(|d| {
            let c: f64 = verts.iter().map(|v| v[d].as_f64().unwrap()).sum::<f64>() / verts.len() as f64;
            c + 0.9 * (far[d] - c)
        })
        .collect();
    let mut contacts: Vec<serde_json::Value> = g["contacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| serde_json::json!({"point": c["point"]}))
        .collect();
    contacts[0] = serde_json::json!({ "point": corner });
    let moved_path = dir.path().join("moved.json");
    std::fs::write(&moved_path, serde_json::json!({ "contacts": contacts }).to_string()).unwrap();
    let ev = json_of(&quadgrasp(&[
        "evaluate",
        cube,
        moved_path.to_str().unwrap(),
        "--regions",
        with_path,
    ]));
    assert_eq!(
        ev["in_regions"]["contacts"],
        serde_json::json!([false, true, true, true]),
        "{}",
        ev["in_regions"]
    );
    assert_eq!(ev["in_regions"]["inside"], serde_json::json!(false));
}
