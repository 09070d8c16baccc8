//! The exact best-first search on round objects (issue 27's benchmark): for each mesh, its own planar
//! faces (no approximation, no budget), the time of each of the four searches, what the bounds cut
//! and how many sets needed an exact hull.
//!
//! `cargo run --release --example round_objects -- MESH... [--top N] [--check]`
//! (`--check`: the exhaustive ranking too, where it can run, and whether the top sets agree)

use quadgrasp::plan::SearchMode;
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::search::{best_sets, Control, Stage, Status};
use std::sync::Mutex;
use std::time::Instant;

/// Stage order of the table's columns.
const STAGES: [Stage; 4] = [
    Stage::VolumeMax,
    Stage::DistanceMax,
    Stage::DistanceSpread,
    Stage::TopSets,
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let check = take_flag(&mut args, "--check");
    let top = take_value(&mut args, "--top").map_or(Ok(10), |v| v.parse())?;
    if args.is_empty() {
        return Err("usage: round_objects MESH... [--top N] [--check]".into());
    }
    println!(
        "{:<28} {:>6} {:>13} {:>8} {:>8} {:>8} {:>8} {:>9} {:>11} {:>9} {:>8}",
        "object", "faces", "sets", "V_cmax", "d_cmax", "spread", "top", "total s", "bounded", "hulls", "grown"
    );
    for path in &args {
        let object = Object::load(std::path::Path::new(path))?;
        let options = PlanOptions {
            budget: None,
            ..PlanOptions::default()
        };
        let planner = Planner::new(&object, options.clone())?;
        // when each stage was first reported, from the search's start
        let seen: Mutex<Vec<(Stage, f64)>> = Mutex::new(Vec::new());
        let t = Instant::now();
        let progress = |s: &Status| {
            let mut seen = seen.lock().expect("stage log");
            if seen.last().is_none_or(|(stage, _)| *stage != s.stage) {
                // on stderr too: a run cut short by a timeout still tells where it was
                eprintln!("  {:.2} s: {:?}", t.elapsed().as_secs_f64(), s.stage);
                seen.push((s.stage, t.elapsed().as_secs_f64()));
            }
        };
        let ctl = Control {
            progress: Some(&progress),
            ..Control::default()
        };
        let outcome = best_sets(&planner, top, &ctl)?;
        let total = t.elapsed().as_secs_f64();
        let seen = seen.into_inner().expect("stage log");
        let spent = |stage: Stage| -> String {
            let Some(at) = seen.iter().position(|(s, _)| *s == stage) else {
                return "-".into();
            };
            let end = seen.get(at + 1).map_or(total, |(_, t)| *t);
            format!("{:.2}", end - seen[at].1)
        };
        let c = &outcome.counts;
        let name = std::path::Path::new(path)
            .file_name()
            .map_or(path.clone(), |n| n.to_string_lossy().into_owned());
        println!(
            "{:<28} {:>6} {:>13} {:>8} {:>8} {:>8} {:>8} {:>9.2} {:>11} {:>9} {:>8}",
            name,
            object.faces.len(),
            quadgrasp::combin::set_count(object.faces.len()),
            spent(STAGES[0]),
            spent(STAGES[1]),
            spent(STAGES[2]),
            spent(STAGES[3]),
            total,
            c.bounded,
            c.hulls,
            c.grown_hulls
        );
        println!(
            "    pruned by pair {}, triple {} (of them by the d_c extent bounds {}), set {}, orientation {}; \
             position tests {}, passes {}; cluster table {}",
            c.pruned_by_pair,
            c.pruned_by_triple,
            c.pruned_by_extent,
            c.pruned_by_set,
            c.pruned_by_orientation,
            c.position_tests,
            c.passes,
            c.clusters
        );
        for (rank, (v, q)) in outcome.ranked.iter().enumerate().take(3) {
            println!("    #{} {:?} Q = {:.9}", rank + 1, v.faces, q.q);
        }
        if check {
            let exhaustive = Planner::new(
                &object,
                PlanOptions {
                    search: SearchMode::Exhaustive,
                    ..options
                },
            )?;
            let t = Instant::now();
            let screened = exhaustive.screen(&mut CpuScreen::default())?;
            let reference = exhaustive.best_sets(&screened, top);
            let same = reference.len() == outcome.ranked.len()
                && reference
                    .iter()
                    .zip(&outcome.ranked)
                    .all(|(r, (v, _))| r.faces.map(|f| f as u32) == v.faces);
            println!(
                "    exhaustive: {:.2} s, top {} {}",
                t.elapsed().as_secs_f64(),
                reference.len(),
                if same { "identical" } else { "DIFFERENT" }
            );
        }
    }
    Ok(())
}

fn take_flag(args: &mut Vec<String>, flag: &str) -> bool {
    let had = args.iter().any(|a| a == flag);
    args.retain(|a| a != flag);
    had
}

fn take_value(args: &mut Vec<String>, flag: &str) -> Option<String> {
    let at = args.iter().position(|a| a == flag)?;
    let value = args.get(at + 1).cloned();
    args.drain(at..(at + 2).min(args.len()));
    value
}
