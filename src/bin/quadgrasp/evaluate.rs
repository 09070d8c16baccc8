//! `quadgrasp evaluate`: scores a given grasp (a contacts file, or a grasp of a saved plan).

use crate::args::EvaluateArgs;
use crate::error::CliError;
use crate::output::write_json;
use crate::CliResult;
use quadgrasp::batch::load;
use quadgrasp::evaluate::{add_region_check, evaluate, parse_contacts, plan_settings};
use quadgrasp::plan::{PlanOptions, Planner};
use quadgrasp::Friction;

pub(crate) fn run_evaluate(a: EvaluateArgs) -> CliResult {
    let text = std::fs::read_to_string(&a.grasp).map_err(CliError::file(&a.grasp))?;
    let input = |source| CliError::Input {
        path: a.grasp.clone(),
        source,
    };
    let contacts = parse_contacts(&text, a.grasp_index).map_err(input)?;
    // a plan's own μ, c_m and position mode, so that its grasps score as they were reported
    let fields = plan_settings(&text).map_err(input)?;
    let object = load(&a.mesh, &quadgrasp::plan::ObjectOptions::exact())?;
    let options = PlanOptions {
        friction: Friction::new(a.mu.or(fields.mu).unwrap_or(0.36))?,
        center_of_mass: a.com.or(fields.center_of_mass),
        position: fields.position.unwrap_or_default(),
        cone_frame: a.cone_frame.or(fields.cone_frame).unwrap_or_default(),
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options)?;
    let mut report = evaluate(&planner, &contacts)?;
    let regions_text = match &a.regions {
        Some(p) => Some(std::fs::read_to_string(p).map_err(CliError::file(p))?),
        None => None,
    };
    add_region_check(
        &mut report,
        regions_text.as_deref().unwrap_or(&text),
        a.grasp_index,
        object.mass.bbox_diagonal,
    )?;
    write_json("-", &report)
}
