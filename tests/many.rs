//! `plan --grasps K` (`plan::many`): K distinct verified grasps over the best face sets, ranked by
//! robustness, near-duplicates removed; the plan without it is unchanged.

mod common;
use common::*;
use quadgrasp::plan::{grasp_distance, GraspRank, ManyGrasps, PlanError};
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::{PlanOptions, PlanReport, Planner};

fn many(name: &str, m: ManyGrasps) -> PlanReport {
    plan_object(
        &load(name),
        PlanOptions {
            grasps: Some(m),
            ..PlanOptions::default()
        },
    )
}

fn rank_value(g: &quadgrasp::GraspJson, key: &str) -> Option<f64> {
    g.metrics.as_ref().unwrap().get(key.parse().unwrap())
}

/// Every grasp verified and scored, no two within the distance, at most K, in rank order.
fn check(name: &str, report: &PlanReport, k: usize, key: &str, smaller_first: bool) {
    let d = report.distinct.as_ref().expect("the summary");
    assert_eq!(d.asked, k);
    assert_eq!(d.emitted, report.grasps.len(), "{name}");
    assert!(!report.grasps.is_empty() && report.grasps.len() <= k, "{name}");
    for g in &report.grasps {
        assert!(g.force_closure, "{name}: {g:?}");
        assert!(g.equilibrium_residual <= 1e-9, "{name}");
        assert!(g.metrics.is_some(), "{name}");
        assert!(
            g.face_set_rank >= 1 && g.face_set_rank <= report.face_sets.len(),
            "{name}"
        );
        assert_eq!(report.face_sets[g.face_set_rank - 1].faces, g.faces, "{name}");
    }
    let mut least = f64::INFINITY;
    for (i, a) in report.grasps.iter().enumerate() {
        for b in &report.grasps[i + 1..] {
            let dist = grasp_distance(a, b);
            assert!(dist > d.min_distance, "{name}: two grasps {dist} apart");
            least = least.min(dist);
        }
    }
    if report.grasps.len() > 1 {
        assert_eq!(d.least_distance, Some(least), "{name}");
    }
    let values: Vec<f64> = report
        .grasps
        .iter()
        .map(|g| rank_value(g, key).unwrap_or(f64::NAN))
        .collect();
    for w in values.windows(2) {
        let ordered = if smaller_first { w[0] <= w[1] } else { w[0] >= w[1] };
        assert!(ordered, "{name}: {key} out of order: {values:?}");
    }
    // fewer than asked only when the search had no more sets or its cap was reached
    if d.emitted < k {
        assert!(d.every_set || d.sets_searched >= 8 * k, "{name}: {d:?}");
    }
}

#[test]
fn many_grasps_on_the_bundled_meshes_are_distinct_verified_and_ranked() {
    for name in SMALL_MESHES {
        let report = many(name, ManyGrasps::new(20));
        check(name, &report, 20, "epsilon_l1_m4", false);
    }
}

#[test]
fn the_grasps_spread_over_several_face_sets() {
    let report = many("cuboctahedron.obj", ManyGrasps::new(30));
    assert_eq!(report.grasps.len(), 30);
    let mut sets: Vec<[usize; 4]> = report.grasps.iter().map(|g| g.faces).collect();
    sets.sort();
    sets.dedup();
    assert!(sets.len() >= 8, "{} sets", sets.len());
}

#[test]
fn fewer_grasps_than_asked_where_fewer_exist() {
    // the tetrahedron has one valid set: its paper-rule grasps and one optimised grasp
    let report = many("tetrahedron.obj", ManyGrasps::new(10));
    let d = report.distinct.as_ref().unwrap();
    assert!(d.every_set, "{d:?}");
    assert!(report.grasps.len() <= 4 && !report.grasps.is_empty());
    check("tetrahedron.obj", &report, 10, "epsilon_l1_m4", false);
}

#[test]
fn a_distance_beyond_the_object_leaves_one_grasp_and_zero_keeps_every_candidate() {
    let far = many(
        "cube.obj",
        ManyGrasps {
            distance: 2.0,
            ..ManyGrasps::new(5)
        },
    );
    assert_eq!(far.grasps.len(), 1);
    let d = far.distinct.as_ref().unwrap();
    assert!(d.sets_searched >= 15 && d.every_set, "{d:?}");
    // the one kept is the most robust of them all
    let all = many(
        "cube.obj",
        ManyGrasps {
            distance: 0.0,
            ..ManyGrasps::new(1000)
        },
    );
    let best = all
        .grasps
        .iter()
        .map(|g| rank_value(g, "epsilon_l1_m4").unwrap())
        .fold(f64::MIN, f64::max);
    assert_eq!(rank_value(&far.grasps[0], "epsilon_l1_m4"), Some(best));
    assert_eq!(all.grasps.len(), all.distinct.as_ref().unwrap().candidates);
}

#[test]
fn other_orders_rank_most_robust_first() {
    for (rank, key, smaller_first) in [
        ("min_mu", "min_mu", true),
        ("margin", "exact_cone_margin", false),
        ("capacity_force", "capacity_force", false),
    ] {
        let report = many(
            "truncated_octahedron.obj",
            ManyGrasps {
                rank: rank.parse().unwrap(),
                ..ManyGrasps::new(15)
            },
        );
        check(rank, &report, 15, key, smaller_first);
        assert_eq!(report.distinct.as_ref().unwrap().rank_by, key);
    }
    let report = many(
        "truncated_octahedron.obj",
        ManyGrasps {
            rank: GraspRank::Quality,
            ..ManyGrasps::new(15)
        },
    );
    let q: Vec<f64> = report
        .grasps
        .iter()
        .map(|g| report.face_sets[g.face_set_rank - 1].quality)
        .collect();
    assert!(q.windows(2).all(|w| w[0] >= w[1]), "{q:?}");
}

#[test]
fn paper_contacts_give_paper_rule_grasps_only() {
    let report = plan_object(
        &load("cuboctahedron.obj"),
        PlanOptions {
            contacts: quadgrasp::ContactRule::Paper,
            grasps: Some(ManyGrasps::new(10)),
            ..PlanOptions::default()
        },
    );
    assert!(report.grasps.iter().all(|g| g.rule == quadgrasp::ContactRule::Paper));
    check("cuboctahedron.obj", &report, 10, "epsilon_l1_m4", false);
}

#[test]
fn bad_requests_are_errors() {
    let object = load("cube.obj");
    for m in [
        ManyGrasps::new(0),
        ManyGrasps {
            distance: -0.1,
            ..ManyGrasps::new(3)
        },
        ManyGrasps {
            distance: f64::NAN,
            ..ManyGrasps::new(3)
        },
    ] {
        let planner = Planner::new(
            &object,
            PlanOptions {
                grasps: Some(m),
                ..PlanOptions::default()
            },
        )
        .unwrap();
        assert!(matches!(
            planner.plan(&mut CpuScreen::default()),
            Err(PlanError::BadGrasps(_))
        ));
    }
}

#[test]
fn without_grasps_the_report_has_no_summary() {
    let report = plan_object(&load("cube.obj"), PlanOptions::default());
    assert!(report.distinct.is_none());
    assert!(!serde_json::to_string(&report).unwrap().contains("distinct"));
}
