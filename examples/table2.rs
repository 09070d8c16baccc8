//! The paper's Table 2, measured: for each bundled object up to 32 faces, ε_L1 (m = 4) of the best
//! paper-rule grasp and of the optimised grasp on the best set, the brute-force optimum on that set
//! with K = 8 and K = 12 lattice points per face, the ratios, and the times.
//! `cargo run --release --example table2 [--no-default-features]`

use quadgrasp::core::ContactRule;
use quadgrasp::core::WrenchFrame;
use quadgrasp::geom::from_array;
use quadgrasp::geom::Vec3;
use quadgrasp::metrics::brute_force_optimum;
use quadgrasp::optimize::{optimize_contacts, SearchOptions};
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::report::PlanReport;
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

fn eps(report: &PlanReport, rule: ContactRule) -> f64 {
    report
        .grasps
        .iter()
        .filter(|g| g.rule == rule)
        .filter_map(|g| g.metrics.as_ref()?.epsilon_l1_m4)
        .fold(0.0, f64::max)
}

/// The plan (median time of `runs`) with the given contact rule.
fn plan(object: &Object, rule: ContactRule, runs: usize) -> (PlanReport, f64) {
    let planner = Planner::new(
        object,
        PlanOptions {
            contacts: rule,
            top: 1,
            ..PlanOptions::default()
        },
    )
    .unwrap();
    let mut times = Vec::new();
    let mut report = None;
    for _ in 0..runs {
        let t = Instant::now();
        report = Some(planner.plan(&mut CpuScreen::default()).unwrap());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    (report.unwrap(), times[runs / 2])
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes");
    println!("| object | faces | best set | ε paper | ε optimised | ε K=8 | ε K=12 | opt/K8 | opt/K12 | paper/K8 | plan paper (ms) | plan optimised (ms) | search (ms) | ε evaluations | hulls | K=8 (ms) | K=12 (ms) | K=8 / search |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in MESHES {
        let object = Object::load(&dir.join(name)).unwrap();
        let (paper, t_paper) = plan(&object, ContactRule::Paper, 3);
        let (opt, t_opt) = plan(&object, ContactRule::Optimized, 3);
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let set = opt.face_sets[0].faces;
        let faces = planner.lattice_faces(set);
        let brute = |k: usize| {
            let t = Instant::now();
            let (e, _) = brute_force_optimum(&faces, k, planner.options.friction.mu, &planner.frame, None);
            (e, t.elapsed().as_secs_f64() * 1e3)
        };
        let ((k8, t8), (k12, t12)) = (brute(8), brute(12));
        // the search alone (what plan adds to the paper rule, besides the new grasp's metrics)
        let (com, r) = (planner.frame.center_of_mass, planner.frame.torque_scale);
        let inset = planner.options.inset;
        let scaled: Vec<Vec<Vec3>> = set
            .iter()
            .map(|&i| {
                object.faces[i]
                    .vertices
                    .iter()
                    .map(|v| (object.faces[i].centroid + (v - object.faces[i].centroid) * (1.0 - inset) - com) / r)
                    .collect()
            })
            .collect();
        let seeds: Vec<[Vec3; 4]> = paper
            .grasps
            .iter()
            .map(|g| std::array::from_fn(|k| (from_array(g.contacts[k].point) - com) / r))
            .collect();
        let unit = WrenchFrame {
            center_of_mass: Vec3::zeros(),
            torque_scale: 1.0,
        };
        let t = Instant::now();
        let search = optimize_contacts(
            std::array::from_fn(|k| &scaled[k][..]),
            &faces.clone().map(|f| f.1),
            &faces.clone().map(|f| f.2),
            planner.options.friction.mu,
            &unit,
            &seeds,
            &SearchOptions::default(),
        )
        .unwrap();
        let t_search = t.elapsed().as_secs_f64() * 1e3;
        let (ep, eo) = (eps(&paper, ContactRule::Paper), eps(&opt, ContactRule::Optimized));
        println!(
            "| {name} | {} | {set:?} | {ep:.4} | {eo:.4} | {k8:.4} | {k12:.4} | {:.1} % | {:.1} % | {:.1} % | {t_paper:.0} | {t_opt:.0} | {t_search:.1} | {} | {} | {t8:.0} | {t12:.0} | {:.1}× |",
            object.faces.len(),
            100.0 * eo / k8,
            100.0 * eo / k12,
            100.0 * ep / k8,
            search.evaluations,
            search.hulls,
            t8 / t_search,
        );
    }
}
