//! Property tests on random convex polyhedra: every grasp the planner emits is verified, exact-mode
//! residuals stay ≤ 1e-9, and the orientation count equals a brute-force δ recount.

mod common;
use common::{plan_object, random_polyhedron};
use proptest::prelude::*;
use quadgrasp::combin::next_set;
use quadgrasp::core::Friction;
use quadgrasp::geom::from_array;
use quadgrasp::orientation::hull_distance;
use quadgrasp::plan::{PlanOptions, SearchMode};
use quadgrasp::position::PositionMode;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn every_grasp_on_a_random_convex_polyhedron_verifies(
        points in proptest::collection::vec(proptest::array::uniform3(-1.0f64..1.0), 6..14),
        mu in 0.2f64..0.8,
        paper in proptest::bool::ANY,
    ) {
        let Some(object) = random_polyhedron(&points) else { return Ok(()) };
        let position = if paper { PositionMode::Paper } else { PositionMode::Exact };
        let report = plan_object(&object, PlanOptions { friction: Friction::new(mu).unwrap(), position, top: 2, search: SearchMode::Exhaustive, ..PlanOptions::default() });
        // brute-force δ recount of the orientation survivors
        let fr = Friction::new(mu).unwrap();
        let n = object.faces.len();
        let (mut set, mut count) = ([0, 1, 2, 3], 0u64);
        loop {
            if hull_distance(&set.map(|i| object.faces[i].normal)).distance < fr.sin_alpha {
                count += 1;
            }
            if !next_set(n, &mut set) {
                break;
            }
        }
        prop_assert_eq!(report.counts.orientation, Some(count));
        for g in &report.grasps {
            prop_assert!(g.magnitudes.iter().all(|&l| l > 0.0));
            if !paper || g.grasp_type != quadgrasp::core::GraspType::Regulus {
                prop_assert!(g.equilibrium_residual <= 1e-9, "residual {}", g.equilibrium_residual);
                prop_assert!(g.force_closure);
            }
            for c in &g.contacts {
                let f = &object.faces[c.face];
                prop_assert!(f.contains(&from_array(c.point), 1e-9 * object.mass.bbox_diagonal));
                prop_assert!(quadgrasp::geom::angle_between(&from_array(c.force), &f.normal) < fr.alpha);
            }
        }
    }
}
