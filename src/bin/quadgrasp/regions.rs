//! `quadgrasp regions`: certified contact regions for the grasps of a saved plan.

use crate::args::RegionsArgs;
use crate::error::CliError;
use crate::output::*;
use crate::plan::add_regions;
use crate::{read_plan, CliResult};
use quadgrasp::batch::load;
use quadgrasp::evaluate::EvaluateError;
use quadgrasp::geom::Vec3;
use quadgrasp::plan::{PlanOptions, Planner};
use quadgrasp::Friction;

pub(crate) fn run_regions(a: RegionsArgs) -> CliResult {
    let mut report = read_plan(&a.plan)?;
    let object = load(&a.mesh, &quadgrasp::plan::ObjectOptions::exact())?;
    let options = PlanOptions {
        friction: Friction::new(report.mu)?,
        center_of_mass: Some(Vec3::from(report.center_of_mass)),
        inset: a.inset,
        cone_frame: report.cone_frame.parse()?,
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options)?;
    let chosen: Vec<usize> = match a.grasp {
        Some(k) if k >= report.grasps.len() => {
            return Err(EvaluateError::NoSuchGrasp {
                grasps: report.grasps.len(),
                asked: k,
            }
            .into())
        }
        Some(k) => vec![k],
        None => (0..report.grasps.len()).collect(),
    };
    if chosen.is_empty() {
        eprintln!("{}: the plan has no grasp, so there are no regions", a.plan.display());
    }
    for &k in &chosen {
        let g = &report.grasps[k];
        if let Some(f) = g.contacts.iter().find(|c| c.face >= object.faces.len()) {
            return Err(CliError::NotAFace {
                grasp: k,
                face: f.face,
                mesh: object.name.clone(),
            });
        }
        if !g.force_closure {
            return Err(CliError::NotForceClosure(k));
        }
        add_regions(&planner, &mut report, k, &a.region).map_err(|e| CliError::Grasp {
            grasp: k,
            source: Box::new(e),
        })?;
    }
    match &a.json {
        Some(t) => write_json(t, &report),
        None => {
            print_regions_summary(&planner, &report, &chosen);
            Ok(())
        }
    }
}
