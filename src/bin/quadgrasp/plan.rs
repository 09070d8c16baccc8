//! `quadgrasp plan`: one mesh, with progress, notes on stderr, regions and pictures; or a batch.

use crate::args::{PlanArgs, RegionArgs};
use crate::batch::{run_batch, select_shard};
use crate::error::CliError;
use crate::output::*;
use crate::{install_interrupt_handler, CliResult, INTERRUPTED};
use indicatif::HumanCount;
use quadgrasp::batch::{expand_inputs, key_of, load, make_screen, plan_file, plan_line, screened_sets};
use quadgrasp::plan::{Planner, SearchMode};
use quadgrasp::regions::grasp_regions;
use quadgrasp::report::{PlanReport, PLAN_SCHEMA};

pub(crate) fn run_plan(a: PlanArgs) -> CliResult {
    let options = a.options()?;
    if let Some(jsonl) = &a.batch.jsonl {
        let p = &a.picture;
        if a.json.is_some() || p.svg.is_some() || p.png.is_some() || p.gltf.is_some() {
            return Err(CliError::Usage(
                "--jsonl writes one line per mesh; --json and pictures go with a single mesh",
            ));
        }
        let mut args = vec![key_of(&a.common.mesh)];
        args.extend(a.more.iter().cloned());
        let inputs = select_shard(expand_inputs(&args)?, a.batch.shard);
        return run_batch(&inputs, jsonl, PLAN_SCHEMA, "planned", |path| {
            Ok(plan_line(&key_of(path), plan_file(path, &options, &a.common.backend)?))
        });
    }
    if !a.more.is_empty() || a.batch.shard.is_some() {
        return Err(CliError::Usage("several meshes and --shard need --jsonl FILE"));
    }
    start_time_limit(a.time_limit, &a.common.mesh.display().to_string(), "nothing written")?;
    let object = load(&a.common.mesh, &options.object)?;
    install_interrupt_handler();
    let spinner = search_spinner(&object.name);
    let show = |s: &quadgrasp::search::Status| {
        spinner.set_message(format!(
            "{}: searching {} (pass {}, {} sets bounded, {} evaluated)",
            object.name,
            s.stage.name(),
            s.passes,
            HumanCount(s.bounded),
            HumanCount(s.evaluated)
        ));
        spinner.tick();
    };
    let planner = Planner::new(&object, options)?
        .with_stop(&INTERRUPTED)
        .with_progress(&show);
    // a best-first search screens nothing: `auto` then never loads a GPU driver
    let t = std::time::Instant::now();
    let mut screen = make_screen(&a.common.backend, screened_sets(&object, &planner.options))?;
    let backend_ms = t.elapsed().as_secs_f64() * 1e3;
    print_object_notes(&planner, a.finger_radius);
    let exhaustive = a.search.resolve(object.faces.len()) == SearchMode::Exhaustive;
    let estimate = quadgrasp::search::estimated_seconds(object.faces.len(), exhaustive);
    // Not when a time limit will end the run first: that ending is then the one line on stderr.
    if estimate > 60.0 && a.time_limit.is_none_or(|limit| limit >= estimate) {
        eprintln!(
            "{}: {} faces, {} sets: the search may take about {:.0} min (a rough estimate from the set count)",
            object.name,
            object.faces.len(),
            HumanCount(quadgrasp::combin::set_count(object.faces.len())),
            estimate / 60.0
        );
    }
    if exhaustive {
        let bar = progress_bar(quadgrasp::combin::set_count(object.faces.len()), &object.name);
        screen.set_progress(Box::new(move |done, _| bar.set_position(done)));
    }
    let report = planner.plan(screen.as_mut());
    spinner.finish_and_clear();
    let mut report = report?;
    report.timings_ms.backend = backend_ms;
    report.timings_ms.total += backend_ms;
    begin_output();
    if let Some(bound) = report
        .counts
        .search
        .as_ref()
        .filter(|s| !s.exact)
        .and_then(|s| s.upper_bound)
    {
        eprintln!(
            "{}: the search's budget ended it: these are the best sets found, and no set it did not see has \
             Q above {bound:.4} (--exact: the proven best)",
            object.name
        );
    }
    if report.grasps.is_empty() {
        eprintln!(
            "{}: no 4-face set admits a force-closure grasp with mu = {}{}",
            object.name,
            a.common.mu,
            if a.regions { ", so there are no regions" } else { "" }
        );
    }
    if let Some(d) = report.distinct.as_ref().filter(|d| d.emitted < d.asked) {
        eprintln!(
            "{}: {} distinct grasps asked for, {} found on {} face sets{}",
            object.name,
            d.asked,
            d.emitted,
            d.sets_searched,
            if d.every_set {
                " (every valid set)"
            } else {
                " (the set cap)"
            }
        );
    }
    if a.regions {
        for k in 0..report.grasps.len() {
            // a grasp whose regions cannot be certified keeps none; the others still get theirs
            if let Err(e) = add_regions(&planner, &mut report, k, &a.region) {
                eprintln!("grasp {k}: {e}");
            }
        }
    }
    match &a.json {
        Some(target) => write_json(target, &report)?,
        None => print_plan_summary(&report),
    }
    write_pictures(&report, &a.picture)
}

/// Certifies the regions of grasp `k` of `report` and stores them in it.
pub(crate) fn add_regions(planner: &Planner, report: &mut PlanReport, k: usize, r: &RegionArgs) -> CliResult {
    let g = &report.grasps[k];
    let regions = grasp_regions(planner, g, &r.options()?)?;
    let (json, cert) = regions.to_json(&g.faces);
    let g = &mut report.grasps[k];
    g.regions = Some(json);
    g.regions_certificate = Some(cert);
    Ok(())
}
