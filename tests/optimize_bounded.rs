//! The ε-optimising contact search ends in a bounded number of evaluations on meshes whose faces are not
//! aligned with anything (issue 13 item 1): a cube and an L-bracket exported as rotated float32 STL, and
//! meshes whose vertices were jittered by 1e-7 × diagonal. Each used to take 39–348 s (millions of ε
//! evaluations sliding along a face edge by rounding-level steps).

mod common;
use common::{mesh_path, repro_path};

use quadgrasp::optimize::SearchOptions;
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::screen::cpu::CpuScreen;
use std::path::PathBuf;

fn evaluations(path: PathBuf) -> usize {
    let object = Object::load(&path).unwrap();
    let planner = Planner::new(&object, PlanOptions::default()).unwrap();
    let outcome = planner.screen(&mut CpuScreen::default()).unwrap();
    let valid = outcome.valid.unwrap();
    let ranked = quadgrasp::plan::rank(
        &valid,
        &planner.frame.center_of_mass,
        1e-9 * object.mass.bbox_diagonal,
        1,
    );
    let best = &valid[ranked[0].0];
    let mut solver = quadgrasp::position::PositionSolver::new();
    let paper = planner.grasps_on(&mut solver, best, 1);
    let found = planner
        .optimized_contacts(best, &paper)
        .expect("force-closure contacts");
    assert!(found.value > 0.0);
    found.evaluations
}

/// Far below the per-search cap times the number of starts: the fix, not the backstop, ends the search.
fn assert_like_clean(repro: &str, clean: &str) {
    let (n, n0) = (evaluations(repro_path(repro)), evaluations(mesh_path(clean)));
    let cap = SearchOptions::default().max_evaluations;
    assert!(
        n <= 3 * n0.max(500) && n < cap,
        "{repro}: {n} evaluations ({clean}: {n0}, cap {cap} per start)"
    );
}

#[test]
fn rotated_float32_cube_searches_like_the_clean_cube() {
    assert_like_clean("slow_rotated_cube_float32.stl", "cube.obj");
}

#[test]
fn rotated_float32_l_bracket_searches_like_the_clean_one() {
    assert_like_clean("slow_rotated_l_bracket_float32.stl", "l_bracket.obj");
}

#[test]
fn jittered_l_bracket_searches_like_the_clean_one() {
    assert_like_clean("slow_perturb_1e-07_l_bracket.obj", "l_bracket.obj");
}

#[test]
fn jittered_triangular_prism_searches_like_the_clean_one() {
    assert_like_clean("slow_perturb_1e-07_triangular_prism.obj", "triangular_prism.obj");
}
