//! `quadgrasp optimum`: the paper's Table 2 reference on the given face set or the best sets.

use crate::args::OptimumArgs;
use crate::error::CliError;
use crate::output::*;
use crate::CliResult;
use quadgrasp::batch::load;
use quadgrasp::plan::{PlanOptions, Planner};
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::Friction;

pub(crate) fn run_optimum(a: OptimumArgs) -> CliResult {
    if a.points == 0 {
        return Err(CliError::Usage("--points must be at least 1"));
    }
    let object = load(&a.mesh, &quadgrasp::plan::ObjectOptions::exact())?;
    let options = PlanOptions {
        friction: Friction::new(a.mu)?,
        cone_frame: a.cone_frame,
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options)?;
    let sets: Vec<[usize; 4]> = match &a.faces {
        Some(f) => {
            let ids: [usize; 4] = f[..].try_into().map_err(|_| CliError::FaceCount(f.len()))?;
            if let Some(bad) = ids.iter().find(|&&i| i >= object.faces.len()) {
                return Err(CliError::NoSuchFace {
                    face: *bad,
                    faces: object.faces.len(),
                });
            }
            if (0..4).any(|i| (i + 1..4).any(|j| ids[i] == ids[j])) {
                return Err(CliError::Usage("--faces: the four faces must be distinct"));
            }
            vec![ids]
        }
        None => {
            let outcome = planner.screen(&mut CpuScreen::default())?;
            planner.best_sets(&outcome, a.sets).iter().map(|s| s.faces).collect()
        }
    };
    if sets.is_empty() {
        eprintln!(
            "{}: no 4-face set admits a force-closure grasp with mu = {}",
            object.name, a.mu
        );
    }
    let bar = combinations_bar((a.points as u64).pow(4) * sets.len() as u64, &object.name);
    let report = planner.optimum(&sets, a.points, Some(&bar));
    bar.finish_and_clear();
    match &a.json {
        Some(t) => write_json(t, &report),
        None => print_optimum_summary(&report),
    }
}
