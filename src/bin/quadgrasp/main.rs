//! `quadgrasp` command line: a thin layer over the library (docs/method.md §4). Arguments are in
//! `args`, everything written in `output`, batch mode in `batch`; the commands are here.

/// `println!` that ignores a closed stdout (`quadgrasp plan x.obj | head` must not panic).
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod args;
mod batch;
mod error;
mod output;

use args::*;
use batch::{run_batch, select_shard};
use clap::Parser;
use error::CliError;
use indicatif::{HumanCount, ProgressBar, ProgressDrawTarget, ProgressStyle};
use output::*;
use quadgrasp::batch::{expand_inputs, load, make_screen};
use quadgrasp::evaluate::EvaluateError;
use quadgrasp::geom::Vec3;
use quadgrasp::plan::{PlanOptions, Planner, SearchMode};
use quadgrasp::regions::{grasp_regions, inset_face, polygon_inradius, RegionOptions};
use quadgrasp::report::{
    FacesReport, OptimumReport, OptimumSet, PlanReport, Recorded, ScreenReport, FACES_SCHEMA, OPTIMUM_CONVENTIONS,
    OPTIMUM_SCHEMA, PLAN_SCHEMA, SCREEN_SCHEMA,
};
use quadgrasp::Friction;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

pub(crate) type CliResult = Result<(), CliError>;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                let _ = e.print(); // --help, --version
                return ExitCode::SUCCESS;
            }
            // one line, like every other error; `--help` has the rest
            let text = e.to_string();
            eprintln!("{} (see --help)", text.lines().next().unwrap_or("error: bad usage"));
            return ExitCode::from(1);
        }
    };
    // Mesa's Vulkan drivers print a warning per instance when XDG_RUNTIME_DIR is unset (headless
    // machines, CI); give them a directory so that stderr carries only our own messages.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    // A panic is a bug; report it as one line like any other error instead of a backtrace.
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(|| match cli.command {
        Command::Plan(a) => run_plan(a),
        Command::Screen(a) => run_screen(a),
        Command::Faces(a) => run_faces(a),
        Command::Render(a) => run_render(a),
        Command::Evaluate(a) => run_evaluate(a),
        Command::Optimum(a) => run_optimum(a),
        Command::Regions(a) => run_regions(a),
    });
    match result {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
        Err(_) => {
            eprintln!("error: internal error (a bug: please report it with the input file)");
            ExitCode::from(1)
        }
    }
}

fn run_plan(a: PlanArgs) -> CliResult {
    let options = PlanOptions {
        friction: Friction::new(a.common.mu)?,
        center_of_mass: a.com,
        inset: a.inset,
        top: a.top,
        position: a.position,
        contacts: a.contacts,
        search: a.search,
        finger_radius: a.finger_radius,
    };
    if let Some(jsonl) = &a.batch.jsonl {
        let p = &a.picture;
        if a.json.is_some() || p.svg.is_some() || p.png.is_some() || p.gltf.is_some() {
            return Err(CliError::Usage(
                "--jsonl writes one line per mesh; --json and pictures go with a single mesh",
            ));
        }
        let mut args = vec![quadgrasp::batch::key_of(&a.common.mesh)];
        args.extend(a.more.iter().cloned());
        let inputs = select_shard(expand_inputs(&args)?, a.batch.shard);
        return run_batch(&inputs, jsonl, PLAN_SCHEMA, "planned", |path| {
            let report = quadgrasp::batch::plan_file(path, &options, &a.common.backend)?;
            Ok(quadgrasp::batch::plan_line(&quadgrasp::batch::key_of(path), report))
        });
    }
    if !a.more.is_empty() || a.batch.shard.is_some() {
        return Err(CliError::Usage("several meshes and --shard need --jsonl FILE"));
    }
    start_time_limit(a.time_limit, &a.common.mesh.display().to_string(), "nothing written")?;
    let object = load(&a.common.mesh)?;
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
    let mut screen = make_screen(
        &a.common.backend,
        quadgrasp::batch::screened_sets(&object, &planner.options),
    )?;
    let backend_ms = t.elapsed().as_secs_f64() * 1e3;
    if object.mesh.removed_triangles > 0 {
        let n = object.mesh.removed_triangles;
        eprintln!(
            "{}: {n} zero-area triangle{} removed (no surface; the rest is closed without {})",
            object.name,
            if n == 1 { " was" } else { "s were" },
            if n == 1 { "it" } else { "them" }
        );
    }
    if object.inner_faces > 0 {
        eprintln!(
            "{}: the union of {} convex pieces; {} of their {} faces are not on its convex hull and take no part",
            object.name,
            object.mesh.pieces(),
            object.inner_faces,
            object.inner_faces + object.faces.len()
        );
    }
    let too_small = planner.faces_too_small();
    if too_small > 0 {
        eprintln!(
            "{}: {too_small} of {} faces are narrower than the finger (radius {}) and take no part",
            object.name,
            object.faces.len(),
            a.finger_radius
        );
    }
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
    if report.grasps.is_empty() {
        eprintln!(
            "{}: no 4-face set admits a force-closure grasp with mu = {}{}",
            object.name,
            a.common.mu,
            if a.regions { ", so there are no regions" } else { "" }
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
        Some(target) => write_output(target, &(serde_json::to_string_pretty(&report)? + "\n"))?,
        None => print_plan_summary(&report),
    }
    write_pictures(&report, &a.picture)
}

fn region_options(r: &RegionArgs) -> Result<RegionOptions, CliError> {
    if !(r.region_margin > 0.0 && r.region_margin < 1.0) {
        return Err(CliError::OutOfRange {
            flag: "--region-margin",
            range: "in (0, 1)",
            got: r.region_margin,
        });
    }
    if !(3..=64).contains(&r.region_sides) {
        return Err(CliError::OutOfRange {
            flag: "--region-sides",
            range: "in 3..=64",
            got: r.region_sides as f64,
        });
    }
    Ok(RegionOptions {
        sides: r.region_sides,
        margin_fraction: r.region_margin,
    })
}

/// Certifies the regions of grasp `k` of `report` and stores them in it.
fn add_regions(planner: &Planner, report: &mut PlanReport, k: usize, r: &RegionArgs) -> CliResult {
    let g = &report.grasps[k];
    let regions = grasp_regions(planner, g, &region_options(r)?)?;
    let (json, cert) = regions.to_json(&g.faces);
    let g = &mut report.grasps[k];
    g.regions = Some(json);
    g.regions_certificate = Some(cert);
    Ok(())
}

fn run_regions(a: RegionsArgs) -> CliResult {
    let mut report = read_plan(&a.plan)?;
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        friction: Friction::new(report.mu)?,
        center_of_mass: Some(Vec3::from(report.center_of_mass)),
        inset: a.inset,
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
        Some(t) => write_output(t, &(serde_json::to_string_pretty(&report)? + "\n")),
        None => {
            for &k in &chosen {
                let g = &report.grasps[k];
                let (Some(regions), Some(cert)) = (&g.regions, &g.regions_certificate) else {
                    continue;
                };
                say!(
                    "grasp {k} on {:?}: eps_L1 (m = {}) {:.4}, certified margin {:.4}, baseline disk {:.4}",
                    g.faces,
                    cert.pyramid_sides,
                    cert.epsilon,
                    cert.margin,
                    cert.baseline_radius
                );
                for r in regions {
                    let face = polygon_inradius(&inset_face(&planner, r.face));
                    say!(
                        "  face {:>4}: inradius {:.4} ({:.2} of the face's, {:.2} x baseline), area {:.4}, {} vertices",
                        r.face,
                        r.inradius,
                        r.inradius / face,
                        r.inradius / cert.baseline_radius,
                        r.area,
                        r.polygon.len()
                    );
                }
            }
            Ok(())
        }
    }
}

/// A saved plan (`plan --json`).
fn read_plan(path: &Path) -> Result<PlanReport, CliError> {
    let text = std::fs::read_to_string(path).map_err(CliError::file(path))?;
    serde_json::from_str(&text).map_err(|source| CliError::NotAPlan {
        path: path.to_path_buf(),
        source,
    })
}

fn run_render(a: RenderArgs) -> CliResult {
    let report = read_plan(&a.plan)?;
    if !a.mesh.exists() {
        return Err(CliError::NoSuchFile(a.mesh.clone()));
    }
    if a.picture.svg.is_none() && a.picture.png.is_none() && a.picture.gltf.is_none() {
        return Err(CliError::Usage("render needs at least one of --svg, --png, --gltf"));
    }
    write_pictures(&report, &a.picture)
}

/// Valid sets kept for ranking by `screen` (≈ 330 bytes each, so ≈ 1 GB at most); beyond it the
/// sets are counted but not ranked.
const VALID_BUDGET: usize = 3_000_000;

/// Set by Ctrl-C; screens stop at the next chunk and nothing partial is left behind.
pub(crate) static INTERRUPTED: AtomicBool = AtomicBool::new(false);

fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// One screened mesh: its summary (the `--json` / JSONL payload).
fn screen_one(path: &Path, a: &ScreenArgs, survivors: Option<&Path>) -> Result<Recorded<ScreenReport>, CliError> {
    let object = load(path)?;
    let options = PlanOptions {
        friction: Friction::new(a.mu)?,
        position: a.position,
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options)?;
    let mut screen = make_screen(&a.backend, quadgrasp::combin::set_count(object.faces.len()))?;
    let bar = progress_bar(quadgrasp::combin::set_count(object.faces.len()), &object.name);
    let progress_handle = bar.clone();
    screen.set_progress(Box::new(move |done, _| progress_handle.set_position(done)));
    let mut writer = match survivors {
        Some(p) => Some(PartialFile::create(p)?),
        None => None,
    };
    let mut write_error: Option<std::io::Error> = None;
    let out = planner.screen_stream(screen.as_mut(), a.phase == Phase::Both, VALID_BUDGET, &mut |chunk| {
        if let Some(w) = writer.as_mut() {
            for (s, p) in chunk {
                if let Err(e) = writeln!(w.file, "{} {} {} {} {}", s[0], s[1], s[2], s[3], *p as u8) {
                    write_error = Some(e);
                    return ControlFlow::Break(());
                }
            }
        }
        if INTERRUPTED.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(CliError::Survivors(e));
    }
    if out.interrupted {
        return Err(CliError::Interrupted); // the partial survivors file is dropped (removed)
    }
    if let Some(w) = writer {
        begin_output();
        w.commit()?;
    }
    let best = if out.position_ran {
        planner.best_sets(&out, a.top)
    } else {
        Vec::new()
    };
    let key = quadgrasp::batch::key_of(path);
    Ok(quadgrasp::batch::screen_record(
        &key, &object, a.mu, a.position, &out, best,
    ))
}

fn run_screen(a: ScreenArgs) -> CliResult {
    install_interrupt_handler();
    let left = if a.batch.jsonl.is_some() {
        "the batch file keeps the meshes finished so far (rerun to resume)"
    } else {
        "nothing written"
    };
    start_time_limit(a.time_limit, "screen", left)?;
    let inputs = expand_inputs(&a.meshes)?;
    let Some(jsonl) = &a.batch.jsonl else {
        if a.batch.shard.is_some() {
            return Err(CliError::Usage("--shard needs --jsonl FILE"));
        }
        let [path] = &inputs[..] else {
            return Err(CliError::SeveralMeshes(inputs.len()));
        };
        let summary = screen_one(path, &a, a.survivors.as_deref())?;
        begin_output();
        return match &a.json {
            Some(t) => write_output(t, &(serde_json::to_string_pretty(&summary)? + "\n")),
            None => {
                let (c, t) = (&summary.report.counts, &summary.report.timings_ms);
                say!(
                    "{:<28} {:>6} {:>14} {:>12} {:>12} {:>14} {:>12}",
                    "mesh",
                    "N_C",
                    "N_SC",
                    "N_OC",
                    "N_PC",
                    "orientation ms",
                    "position ms"
                );
                say!(
                    "{:<28} {:>6} {:>14} {:>12} {:>12} {:>14.1} {:>12.1}",
                    path.file_name().map(|f| f.to_string_lossy()).unwrap_or_default(),
                    c.faces,
                    c.sets,
                    c.orientation.map_or("-".to_string(), |v| v.to_string()),
                    c.position.map_or("-".to_string(), |v| v.to_string()),
                    t.orientation,
                    t.position
                );
                Ok(())
            }
        };
    };
    if a.survivors.is_some() || a.json.is_some() {
        return Err(CliError::Usage(
            "--jsonl writes one line per mesh; --json and --survivors go with a single mesh",
        ));
    }
    let inputs = select_shard(inputs, a.batch.shard);
    run_batch(&inputs, jsonl, SCREEN_SCHEMA, "screened", |path| {
        screen_one(path, &a, None)
    })
}

fn run_faces(a: FacesArgs) -> CliResult {
    let object = load(&a.mesh)?;
    match &a.json {
        Some(t) => {
            let faces = FacesReport {
                schema: FACES_SCHEMA,
                mesh: object.name.clone(),
                faces: object.face_json(),
            };
            write_output(t, &(serde_json::to_string_pretty(&faces)? + "\n"))
        }
        None => {
            say!("{}: {} faces", object.name, object.faces.len());
            for f in &object.faces {
                say!(
                    "  {:>4}  normal [{:+.4}, {:+.4}, {:+.4}]  {} vertices  area {:.6}",
                    f.id,
                    f.normal.x,
                    f.normal.y,
                    f.normal.z,
                    f.vertices.len(),
                    f.area
                );
            }
            Ok(())
        }
    }
}

fn run_evaluate(a: EvaluateArgs) -> CliResult {
    let text = std::fs::read_to_string(&a.grasp).map_err(CliError::file(&a.grasp))?;
    let input = |source| CliError::Input {
        path: a.grasp.clone(),
        source,
    };
    let contacts = quadgrasp::evaluate::parse_contacts(&text, a.grasp_index).map_err(input)?;
    // a plan's own μ, c_m and position mode, so that its grasps score as they were reported
    let plan: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let fields = quadgrasp::evaluate::plan_settings(&plan).map_err(input)?;
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        friction: Friction::new(a.mu.or(fields.mu).unwrap_or(0.36))?,
        center_of_mass: a.com.or(fields.center_of_mass),
        position: fields.position.unwrap_or_default(),
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options)?;
    let mut report = quadgrasp::evaluate::evaluate(&planner, &contacts)?;
    let regions_text = match &a.regions {
        Some(p) => Some(std::fs::read_to_string(p).map_err(CliError::file(p))?),
        None => None,
    };
    quadgrasp::evaluate::add_region_check(
        &mut report,
        regions_text.as_deref().unwrap_or(&text),
        a.grasp_index,
        object.mass.bbox_diagonal,
    )?;
    write_output("-", &(serde_json::to_string_pretty(&report)? + "\n"))
}

fn run_optimum(a: OptimumArgs) -> CliResult {
    if a.points == 0 {
        return Err(CliError::Usage("--points must be at least 1"));
    }
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        friction: Friction::new(a.mu)?,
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
            let outcome = planner.screen(&mut quadgrasp::screen::cpu::CpuScreen::default())?;
            planner.best_sets(&outcome, a.sets).iter().map(|s| s.faces).collect()
        }
    };
    if sets.is_empty() {
        eprintln!(
            "{}: no 4-face set admits a force-closure grasp with mu = {}",
            object.name, a.mu
        );
    }
    let per_set = (a.points as u64).pow(4);
    let bar = ProgressBar::with_draw_target(Some(per_set * sets.len() as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {human_pos}/{human_len} combinations  {per_sec}  ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(object.name.clone());
    let mut results = Vec::new();
    for ids in &sets {
        let faces: [(Vec<Vec3>, Vec3); 4] = ids.map(|i| (object.faces[i].vertices.clone(), object.faces[i].normal));
        let t = std::time::Instant::now();
        let (eps, points) = quadgrasp::metrics::brute_force_optimum(&faces, a.points, a.mu, &planner.frame, Some(&bar));
        results.push(OptimumSet {
            faces: *ids,
            optimum_eps4: eps,
            points: points.map(|p| [p.x, p.y, p.z]),
            ms: t.elapsed().as_secs_f64() * 1e3,
        });
    }
    bar.finish_and_clear();
    let out = OptimumReport {
        schema: OPTIMUM_SCHEMA,
        mesh: object.name.clone(),
        mu: a.mu,
        points: a.points,
        conventions: OPTIMUM_CONVENTIONS,
        sets: results,
    };
    match &a.json {
        Some(t) => write_output(t, &(serde_json::to_string_pretty(&out)? + "\n")),
        None => {
            for r in &out.sets {
                say!(
                    "{}: faces {} K = {}: optimum eps_L1 (m=4) = {:.7} ({:.0} ms)",
                    object.name,
                    serde_json::to_string(&r.faces)?,
                    a.points,
                    r.optimum_eps4,
                    r.ms
                );
            }
            Ok(())
        }
    }
}
