//! Region sizes and times on the bundled meshes: for every emitted grasp of `plan`, the smallest and
//! largest region inradius relative to its inset face's inradius and to the baseline disk
//! (ε − η)·r_max/√(1+μ²) — also clipped, min(baseline, the contact's distance to its face's edges), the
//! largest disk about the contact any region inside the face can hold (over the contacts not on an edge;
//! `inf` when all are) — and the median time per grasp.
//! `cargo run --release --no-default-features --example regions [SIDES] [MARGIN_FRACTION]`

use quadgrasp::geom::from_array;
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::regions::{grasp_regions, inset_face, polygon_inradius, RegionOptions};
use quadgrasp::screen::cpu::CpuScreen;
use std::path::Path;
use std::time::Instant;

const MESHES: [&str; 11] = [
    "tetrahedron.obj",
    "cube.obj",
    "octahedron.obj",
    "triangular_prism.obj",
    "hexagonal_prism.obj",
    "cuboctahedron.obj",
    "truncated_octahedron.obj",
    "tetrakis_hexahedron.obj",
    "truncated_icosahedron.obj",
    "l_bracket.obj",
    "plate_with_hole.obj",
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sides = args
        .get(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(RegionOptions::default().sides);
    let margin_fraction = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(RegionOptions::default().margin_fraction);
    let opts = RegionOptions { sides, margin_fraction };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes");
    println!("pyramid sides {sides}, margin {margin_fraction} eps");
    println!(
        "{:<26} {:>5} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6} {:>8}",
        "mesh", "grasp", "eps", "baseline", "min r", "min/base", "min/clip", "min/face", "cons", "ms"
    );
    for name in MESHES {
        let object = Object::load(&dir.join(name)).unwrap();
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let report = planner.plan(&mut CpuScreen::default()).unwrap();
        for (k, g) in report.grasps.iter().enumerate() {
            let mut times = Vec::new();
            let mut out = None;
            for _ in 0..9 {
                let t = Instant::now();
                out = Some(grasp_regions(&planner, g, &opts));
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            match out.unwrap() {
                Ok(r) => {
                    let (imin, rmin) = r
                        .regions
                        .iter()
                        .enumerate()
                        .map(|(i, x)| (i, x.inradius))
                        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
                    let face_r = polygon_inradius(&inset_face(&planner, g.contacts[imin].face));
                    let vs_clipped = (0..4)
                        .map(|i| {
                            let face = inset_face(&planner, g.contacts[i].face);
                            let p = from_array(g.contacts[i].point);
                            let n = from_array(g.contacts[i].normal);
                            let clearance = (0..face.len())
                                .map(|j| {
                                    let e = face[(j + 1) % face.len()] - face[j];
                                    e.cross(&(p - face[j])).dot(&-n) / e.norm()
                                })
                                .fold(f64::INFINITY, f64::min);
                            // a contact on its face's edge (optimised contacts) has no disk about it in the face
                            if clearance > 1e-9 * object.mass.bbox_diagonal {
                                r.regions[i].inradius / r.baseline_radius.min(clearance)
                            } else {
                                f64::INFINITY
                            }
                        })
                        .fold(f64::INFINITY, f64::min);
                    println!(
                        "{:<26} {:>5} {:>8.4} {:>9.4} {:>9.4} {:>9.2} {:>9.2} {:>9.3} {:>6} {:>8.2}",
                        name,
                        k,
                        r.epsilon,
                        r.baseline_radius,
                        rmin,
                        rmin / r.baseline_radius,
                        vs_clipped,
                        rmin / face_r,
                        r.constraints,
                        times[4]
                    );
                }
                Err(e) => println!("{name:<26} {k:>5} {e}"),
            }
        }
    }
}
