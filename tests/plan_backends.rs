//! The whole plan, not only the survivor list, is identical on every backend (timings and the backend
//! name aside).
#![cfg(feature = "gpu")]

mod common;
use common::*;
use quadgrasp::plan::{PlanOptions, Planner};
use quadgrasp::report::PlanReport;
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::screen::gpu::{GpuContext, GpuScreen};
use std::sync::Arc;

fn normalised(mut r: PlanReport) -> String {
    r.timings_ms = Default::default();
    r.backend = String::new();
    serde_json::to_string(&r).unwrap()
}

#[test]
fn cpu_and_gpu_plans_are_identical_on_every_bundled_mesh() {
    let ctx = match GpuContext::new(true) {
        Ok(c) => Arc::new(c),
        Err(e) => {
            println!("skipped: no GPU adapter at all ({e})");
            return;
        }
    };
    for name in SMALL_MESHES {
        let object = load(name);
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let cpu = planner.plan(&mut CpuScreen::default()).unwrap();
        let mut gpu_screen = GpuScreen::new(&ctx).unwrap();
        let gpu = planner.plan(&mut gpu_screen).unwrap();
        assert!(gpu.backend.starts_with("gpu"), "{}", gpu.backend);
        assert_eq!(normalised(cpu), normalised(gpu), "{name}");
    }
}
