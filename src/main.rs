//! `quadgrasp` command line: a thin layer over the library (docs/method.md §4).

use clap::{Args, Parser, Subcommand};
use indicatif::{HumanCount, ProgressBar, ProgressDrawTarget, ProgressStyle};
use quadgrasp::batch::{expand_inputs, load, make_screen, Shard};
use quadgrasp::geom::Vec3;
use quadgrasp::optimize::ContactRule;
use quadgrasp::plan::{PlanOptions, Planner, SearchMode};
use quadgrasp::position::PositionMode;
use quadgrasp::regions::{grasp_regions, inset_face, polygon_inradius, RegionOptions};
use quadgrasp::render::{render_glb, render_png, render_svg, RenderOptions, View};
use quadgrasp::report::{PlanReport, PLAN_SCHEMA};
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "quadgrasp",
    version,
    about = "Four-finger force-closure grasps on polyhedral objects (Prado & Suárez 2008)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan grasps: screen every 4-face set, rank the valid ones, build and verify contacts.
    Plan(PlanArgs),
    /// Run both screening phases and print the Table 1 counts and times.
    Screen(ScreenArgs),
    /// List the planar convex faces of a mesh.
    Faces(FacesArgs),
    /// Draw a saved plan (JSON from `plan --json`) without recomputing it.
    Render(RenderArgs),
    /// Score a given grasp (JSON with four contacts, or a plan): metrics, force closure, Q of its set.
    Evaluate(EvaluateArgs),
    /// The paper's Table 2 brute-force optimum: K lattice points per face, every combination, best ε_L1.
    Optimum(OptimumArgs),
    /// Certified independent contact regions of a saved plan's grasps (see `plan --regions`).
    Regions(RegionsArgs),
}

#[derive(Args)]
struct RegionArgs {
    /// The certified margin as a fraction of the grasp's ε_L1 (every combination keeps ε_L1 ≥ it).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    region_margin: f64,
    /// Sides of the inscribed friction pyramids the regions are certified with.
    #[arg(long, default_value_t = 8)]
    region_sides: usize,
}

#[derive(Args)]
struct RegionsArgs {
    /// The mesh the plan was made for.
    mesh: PathBuf,
    /// Plan JSON written by `plan --json`.
    plan: PathBuf,
    /// Only this grasp of the plan (0 = the first; default: every grasp).
    #[arg(long = "grasp", value_name = "K")]
    grasp: Option<usize>,
    /// The inset the plan's contacts were placed with (regions stay inside the inset faces).
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    inset: f64,
    #[command(flatten)]
    region: RegionArgs,
    /// Write the plan with its regions as JSON to FILE, or to stdout with "-" (default: a summary).
    #[arg(long)]
    json: Option<String>,
}

#[derive(Args)]
struct EvaluateArgs {
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY.
    mesh: PathBuf,
    /// {"contacts": [{"point": [x,y,z], "normal"?: [..], "force"?: [..]}, ...]} or a plan JSON.
    grasp: PathBuf,
    /// Which grasp of a plan JSON (0 = the first).
    #[arg(long = "grasp", id = "grasp_index", value_name = "K")]
    grasp_index: Option<usize>,
    /// Coulomb friction coefficient μ (default: the plan's, else 0.36).
    #[arg(long, allow_hyphen_values = true)]
    mu: Option<f64>,
    /// Centre of mass "X,Y,Z" (default: the plan's, else the volume centroid).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    com: Option<Vec3>,
    /// A plan JSON with regions (`plan --regions`): report whether the contacts lie in its grasp's
    /// regions (default: the grasp file itself, when it is such a plan).
    #[arg(long, value_name = "PLAN")]
    regions: Option<PathBuf>,
}

#[derive(Args)]
struct OptimumArgs {
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY.
    mesh: PathBuf,
    /// Four face ids "a,b,c,d" (default: the plan's best --sets sets).
    #[arg(long, value_delimiter = ',')]
    faces: Option<Vec<usize>>,
    /// Lattice points per face (K): K⁴ combinations per set.
    #[arg(long, default_value_t = 8)]
    points: usize,
    /// How many of the plan's best sets.
    #[arg(long, default_value_t = 1)]
    sets: usize,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    mu: f64,
    /// Write the result as JSON to FILE, or to stdout with "-" (default: a summary on stdout).
    #[arg(long)]
    json: Option<String>,
}

#[derive(Args)]
struct PictureArgs {
    /// Write an SVG picture of the grasp.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Write a PNG picture of the grasp.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Write a binary glTF scene (object, contacts, force arrows, cones).
    #[arg(long)]
    gltf: Option<PathBuf>,
    /// Viewpoint: iso, front, top or AZ,EL in degrees.
    #[arg(long, default_value = "iso", allow_hyphen_values = true)]
    view: View,
    /// Which emitted grasp to draw (0 = the first).
    #[arg(long, default_value_t = 0)]
    grasp: usize,
    /// A contact sheet of every grasp on the best set.
    #[arg(long)]
    all: bool,
    /// Label faces with their ids.
    #[arg(long)]
    face_ids: bool,
    /// Picture size in pixels.
    #[arg(long, default_value_t = 800)]
    width: u32,
    #[arg(long, default_value_t = 600)]
    height: u32,
}

#[derive(Args)]
struct RenderArgs {
    /// The mesh the plan was made for (checked against the plan's faces by name only).
    mesh: PathBuf,
    /// Plan JSON written by `plan --json`.
    plan: PathBuf,
    #[command(flatten)]
    picture: PictureArgs,
}

#[derive(Args)]
struct Common {
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY (with --jsonl also a folder or a glob).
    mesh: PathBuf,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    mu: f64,
    /// Screening backend: auto (a real GPU if one is found, else the CPU), cpu or gpu.
    #[arg(long, default_value = "auto")]
    backend: String,
}

#[derive(Args)]
struct PlanArgs {
    #[command(flatten)]
    common: Common,
    /// Centre of mass "X,Y,Z" (default: the volume centroid).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    com: Option<Vec3>,
    /// Fraction by which each face is shrunk about its centroid before contacts are placed on it.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    inset: f64,
    /// Number of face sets listed, best first.
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Position phase: exact (equilibrium LP) or paper (cases A, B, C of §4.2).
    #[arg(long, default_value = "exact")]
    position: PositionMode,
    /// Contacts: optimized (the paper-rule grasps plus one maximising ε_L1, listed first) or paper.
    #[arg(long, default_value = "optimized")]
    contacts: ContactRule,
    /// How the best sets are found: best-first (exact bounds, bounded memory), exhaustive (screens and
    /// ranks every set: the reference, with Table 1's counts), or auto (exhaustive up to 2 M sets,
    /// best-first beyond). All give the same face sets.
    #[arg(long, default_value = "auto")]
    search: SearchMode,
    /// Fingertip radius in object units: faces narrower than the finger take no part, and contacts
    /// keep this distance from every face edge (then --inset applies). 0 = point fingers.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    finger_radius: f64,
    /// Write the plan as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    json: Option<String>,
    /// Certified independent contact regions for every emitted grasp.
    #[arg(long)]
    regions: bool,
    #[command(flatten)]
    region: RegionArgs,
    /// Give up after SECONDS: one-line error, exit 1, no output file.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    time_limit: Option<f64>,
    #[command(flatten)]
    picture: PictureArgs,
    /// More meshes, folders of meshes or glob patterns (batch mode, with --jsonl).
    more: Vec<String>,
    #[command(flatten)]
    batch: BatchArgs,
}

#[derive(Args)]
struct BatchArgs {
    /// Batch mode: append one JSON line per mesh to FILE; meshes already in FILE are skipped.
    #[arg(long)]
    jsonl: Option<PathBuf>,
    /// With --jsonl: process only shard I of N (0 <= I < N), a deterministic part of the inputs by a
    /// hash of their paths, so an array job splits a data set with no coordination.
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
}

#[derive(Args)]
struct ScreenArgs {
    /// Mesh files, folders of meshes or glob patterns (several only with --jsonl).
    #[arg(required = true)]
    meshes: Vec<String>,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    mu: f64,
    /// Screening backend: auto (a real GPU if one is found, else the CPU), cpu or gpu.
    #[arg(long, default_value = "auto")]
    backend: String,
    /// Position phase used for the N_PC count.
    #[arg(long, default_value = "exact")]
    position: PositionMode,
    /// Which phases to run: orientation, or both (orientation then position).
    #[arg(long, default_value = "both")]
    phase: Phase,
    /// Write the counts and timings as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    json: Option<String>,
    /// Write one line "i j k l p" per orientation survivor (p = 1 if it passes the position phase).
    #[arg(long)]
    survivors: Option<PathBuf>,
    #[command(flatten)]
    batch: BatchArgs,
    /// Best face sets listed per mesh.
    #[arg(long, default_value_t = 5)]
    top: usize,
    /// Give up after SECONDS: one-line error, exit 1, no partial output (a batch keeps its whole lines).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    time_limit: Option<f64>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Phase {
    Orientation,
    Both,
}

#[derive(Args)]
struct FacesArgs {
    mesh: PathBuf,
    /// Write the faces as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    json: Option<String>,
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|_| format!("'{p}' is not a number")))
        .collect::<Result<_, _>>()?;
    match parts[..] {
        [x, y, z] if parts.iter().all(|v| v.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got '{s}'")),
    }
}

type CliResult = Result<(), String>;

/// `println!` that ignores a closed stdout (`quadgrasp plan x.obj | head` must not panic).
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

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

/// Writes `text` to FILE atomically (temp file + rename, so an interrupted run leaves no partial
/// file), or to stdout for "-".
fn write_output(target: &str, text: &str) -> CliResult {
    if target == "-" {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(text.as_bytes())
            .and_then(|_| out.flush())
            .map_err(|e| format!("stdout: {e}"));
    }
    let path = Path::new(target);
    let tmp = path.with_extension(format!(
        "{}.partial",
        path.extension().and_then(|e| e.to_str()).unwrap_or("out")
    ));
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("{target}: {e}"))
}

/// Set once outputs start being written: from then on the time limit no longer applies, so a run ends
/// either with every output in place or with none (the watchdog holds the gate while it exits).
static OUTPUT_GATE: std::sync::Mutex<bool> = std::sync::Mutex::new(false);
/// Temporary files being written during the run (survivors); removed if the time limit ends it.
static PARTIAL_FILES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Starts the `--time-limit` watchdog: when the limit passes before outputs begin, it removes the
/// temporary files, prints one line and exits with status 1 (whatever phase is running).
fn start_time_limit(limit: Option<f64>, what: &str, left: &'static str) -> CliResult {
    let Some(secs) = limit else { return Ok(()) };
    if !(secs.is_finite() && secs > 0.0 && secs < 1e9) {
        return Err(format!("--time-limit must be a positive number of seconds, got {secs}"));
    }
    let what = what.to_string();
    std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_secs_f64(secs));
        let gate = OUTPUT_GATE.lock().unwrap_or_else(|e| e.into_inner());
        if *gate {
            return;
        }
        for p in PARTIAL_FILES.lock().unwrap_or_else(|e| e.into_inner()).iter() {
            let _ = std::fs::remove_file(p);
        }
        eprintln!("error: {what}: time limit of {secs} s reached; {left}");
        std::process::exit(1);
    });
    Ok(())
}

/// Closes the time-limit window: called before the first output is written.
fn begin_output() {
    *OUTPUT_GATE.lock().unwrap_or_else(|e| e.into_inner()) = true;
}

fn run_plan(a: PlanArgs) -> CliResult {
    let options = PlanOptions {
        mu: a.common.mu,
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
            return Err("--jsonl writes one line per mesh; --json and pictures go with a single mesh".to_string());
        }
        let mut args = vec![quadgrasp::batch::key_of(&a.common.mesh)];
        args.extend(a.more.iter().cloned());
        let inputs = select_shard(expand_inputs(&args)?, a.batch.shard);
        return run_batch(&inputs, jsonl, PLAN_SCHEMA, "planned", |path| {
            quadgrasp::batch::plan_file(path, &options, &a.common.backend)
                .map(|r| quadgrasp::batch::plan_record(&quadgrasp::batch::key_of(path), &Ok(r)))
        });
    }
    if !a.more.is_empty() || a.batch.shard.is_some() {
        return Err("several meshes and --shard need --jsonl FILE".to_string());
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
    let planner = Planner::new(&object, options)
        .map_err(|e| e.to_string())?
        .with_stop(&INTERRUPTED)
        .with_progress(&show);
    // a best-first search screens nothing: `auto` then never loads a GPU driver
    let t = std::time::Instant::now();
    let mut screen = make_screen(
        &a.common.backend,
        quadgrasp::batch::screened_sets(&object, &planner.options),
    )?;
    let backend_ms = t.elapsed().as_secs_f64() * 1e3;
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
    if estimate > 60.0 {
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
    let mut report = report.map_err(|e| e.to_string())?;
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
        Some(target) => write_output(
            target,
            &(serde_json::to_string_pretty(&report).map_err(|e| e.to_string())? + "\n"),
        )?,
        None => print_plan_summary(&report),
    }
    write_pictures(&report, &a.picture)
}

fn region_options(r: &RegionArgs) -> Result<RegionOptions, String> {
    if !(r.region_margin > 0.0 && r.region_margin < 1.0) {
        return Err(format!("--region-margin must be in (0, 1), got {}", r.region_margin));
    }
    if !(3..=64).contains(&r.region_sides) {
        return Err(format!("--region-sides must be in 3..=64, got {}", r.region_sides));
    }
    Ok(RegionOptions {
        sides: r.region_sides,
        margin_fraction: r.region_margin,
    })
}

/// Certifies the regions of grasp `k` of `report` and stores them in it.
fn add_regions(planner: &Planner, report: &mut PlanReport, k: usize, r: &RegionArgs) -> CliResult {
    let g = &report.grasps[k];
    let regions = grasp_regions(planner, g, &region_options(r)?).map_err(|e| e.to_string())?;
    let (json, cert) = regions.to_json(&g.faces);
    let g = &mut report.grasps[k];
    g.regions = Some(json);
    g.regions_certificate = Some(cert);
    Ok(())
}

fn run_regions(a: RegionsArgs) -> CliResult {
    let text = std::fs::read_to_string(&a.plan).map_err(|e| format!("{}: {e}", a.plan.display()))?;
    let mut report: PlanReport =
        serde_json::from_str(&text).map_err(|e| format!("{}: not a quadgrasp plan: {e}", a.plan.display()))?;
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        mu: report.mu,
        center_of_mass: Some(Vec3::from(report.center_of_mass)),
        inset: a.inset,
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options).map_err(|e| e.to_string())?;
    let chosen: Vec<usize> = match a.grasp {
        Some(k) if k >= report.grasps.len() => {
            return Err(format!(
                "the plan has {} grasps; --grasp {k} does not exist",
                report.grasps.len()
            ))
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
            return Err(format!("grasp {k}: face {} is not a face of {}", f.face, object.name));
        }
        if !g.force_closure {
            return Err(format!("grasp {k} is not force closure: it has no regions"));
        }
        add_regions(&planner, &mut report, k, &a.region).map_err(|e| format!("grasp {k}: {e}"))?;
    }
    match &a.json {
        Some(t) => write_output(
            t,
            &(serde_json::to_string_pretty(&report).map_err(|e| e.to_string())? + "\n"),
        ),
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

fn write_pictures(report: &PlanReport, p: &PictureArgs) -> CliResult {
    let opts = RenderOptions {
        view: p.view,
        width: p.width,
        height: p.height,
        face_ids: p.face_ids,
        grasp: p.grasp,
        all: p.all,
    };
    let atomic = |path: &PathBuf, bytes: &[u8]| -> CliResult {
        let tmp = path.with_extension("partial");
        std::fs::write(&tmp, bytes)
            .and_then(|_| std::fs::rename(&tmp, path))
            .map_err(|e| format!("{}: {e}", path.display()))
    };
    if let Some(path) = &p.svg {
        atomic(path, render_svg(report, &opts).map_err(|e| e.to_string())?.as_bytes())?;
    }
    if let Some(path) = &p.png {
        atomic(path, &render_png(report, &opts).map_err(|e| e.to_string())?)?;
    }
    if let Some(path) = &p.gltf {
        atomic(path, &render_glb(report, p.grasp).map_err(|e| e.to_string())?)?;
    }
    Ok(())
}

fn run_render(a: RenderArgs) -> CliResult {
    let text = std::fs::read_to_string(&a.plan).map_err(|e| format!("{}: {e}", a.plan.display()))?;
    let report: PlanReport =
        serde_json::from_str(&text).map_err(|e| format!("{}: not a quadgrasp plan: {e}", a.plan.display()))?;
    if !a.mesh.exists() {
        return Err(format!("{}: no such file", a.mesh.display()));
    }
    if a.picture.svg.is_none() && a.picture.png.is_none() && a.picture.gltf.is_none() {
        return Err("render needs at least one of --svg, --png, --gltf".to_string());
    }
    write_pictures(&report, &a.picture)
}

fn print_plan_summary(r: &PlanReport) {
    let c = &r.counts;
    match (c.orientation, c.position, &c.search) {
        (Some(o), Some(p), _) => say!(
            "{}: {} faces, {} sets, {} pass orientation, {} pass position ({} mode, backend {}), {:.1} ms",
            r.mesh,
            c.faces,
            c.sets,
            o,
            p,
            r.position_mode,
            r.backend,
            r.timings_ms.total
        ),
        (_, _, search) => say!(
            "{}: {} faces, {} sets, best-first search: {} bounded, {} hulls, {} position tests ({} mode), {:.1} ms",
            r.mesh,
            c.faces,
            c.sets,
            search.as_ref().map_or(0, |s| s.bounded),
            search.as_ref().map_or(0, |s| s.hulls),
            search.as_ref().map_or(0, |s| s.position_tests),
            r.position_mode,
            r.timings_ms.total
        ),
    }
    for s in &r.face_sets {
        let types: Vec<&str> = s.types.iter().map(|t| t.name()).collect();
        say!(
            "  #{:<3} faces {:?}  Q = {:.4}  (q1 {:.3}, q2 {:.3}, q3 {:.3})  {}",
            s.rank,
            s.faces,
            s.quality,
            s.q1,
            s.q2,
            s.q3,
            types.join(", ")
        );
    }
    for g in &r.grasps {
        let eps = g
            .metrics
            .as_ref()
            .and_then(|m| m["epsilon_l1_m4"].as_f64())
            .unwrap_or(f64::NAN);
        say!(
            "  grasp {:<11} ({:<9}) on {:?}: eps_L1 {:.4}, residual {:.2e}, force closure {}",
            g.grasp_type.name(),
            g.rule.name(),
            g.faces,
            eps,
            g.equilibrium_residual,
            if g.force_closure { "yes" } else { "NO" }
        );
    }
}

/// Valid sets kept for ranking by `screen` (≈ 330 bytes each, so ≈ 1 GB at most); beyond it the
/// sets are counted but not ranked.
const VALID_BUDGET: usize = 3_000_000;

/// Set by Ctrl-C; screens stop at the next chunk and nothing partial is left behind.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// A spinner on stderr for a best-first search, whose length is not known ahead; hidden when stderr
/// is not a terminal.
fn search_spinner(name: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template("{spinner} {msg}  {elapsed}").expect("valid template"));
    bar.set_message(format!("{name}: searching"));
    bar
}

/// A progress bar on stderr with rate and ETA; hidden when stderr is not a terminal.
fn progress_bar(total: u64, name: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {human_pos}/{human_len} sets  {per_sec}  ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(name.to_string());
    bar
}

/// One screened mesh: its summary object (the `--json` / JSONL payload).
fn screen_one(path: &Path, a: &ScreenArgs, survivors: Option<&Path>) -> Result<serde_json::Value, String> {
    let object = load(path)?;
    let options = PlanOptions {
        mu: a.mu,
        position: a.position,
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options).map_err(|e| e.to_string())?;
    let mut screen = make_screen(&a.backend, quadgrasp::combin::set_count(object.faces.len()))?;
    let bar = progress_bar(quadgrasp::combin::set_count(object.faces.len()), &object.name);
    let progress_handle = bar.clone();
    screen.set_progress(Box::new(move |done, _| progress_handle.set_position(done)));
    let mut writer = match survivors {
        Some(p) => Some(PartialFile::create(p)?),
        None => None,
    };
    let mut write_error: Option<String> = None;
    let out = planner
        .screen_stream(screen.as_mut(), a.phase == Phase::Both, VALID_BUDGET, &mut |chunk| {
            if let Some(w) = writer.as_mut() {
                for (s, p) in chunk {
                    if let Err(e) = writeln!(w.file, "{} {} {} {} {}", s[0], s[1], s[2], s[3], *p as u8) {
                        write_error = Some(e.to_string());
                        return ControlFlow::Break(());
                    }
                }
            }
            if INTERRUPTED.load(Ordering::SeqCst) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(format!("survivors file: {e}"));
    }
    if out.interrupted {
        return Err("interrupted".to_string()); // the partial survivors file is dropped (removed)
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
        &key, &object, a.mu, a.position, &out, &best,
    ))
}

/// A file written under a temporary name and renamed into place only when complete.
struct PartialFile {
    file: std::io::BufWriter<std::fs::File>,
    tmp: PathBuf,
    target: PathBuf,
}

impl PartialFile {
    fn create(target: &Path) -> Result<PartialFile, String> {
        let tmp = target.with_extension("partial");
        let file = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
        PARTIAL_FILES
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(tmp.clone());
        Ok(PartialFile {
            file: std::io::BufWriter::new(file),
            tmp,
            target: target.to_path_buf(),
        })
    }

    fn commit(mut self) -> CliResult {
        self.file.flush().map_err(|e| format!("{}: {e}", self.tmp.display()))?;
        std::fs::rename(&self.tmp, &self.target).map_err(|e| format!("{}: {e}", self.target.display()))?;
        self.tmp = PathBuf::new(); // nothing left to clean up
        Ok(())
    }
}

impl Drop for PartialFile {
    fn drop(&mut self) {
        if !self.tmp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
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
            return Err("--shard needs --jsonl FILE".to_string());
        }
        let [path] = &inputs[..] else {
            return Err(format!(
                "{} meshes given: screening several needs --jsonl FILE",
                inputs.len()
            ));
        };
        let summary = screen_one(path, &a, a.survivors.as_deref())?;
        begin_output();
        return match &a.json {
            Some(t) => write_output(
                t,
                &(serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())? + "\n"),
            ),
            None => {
                let c = &summary["counts"];
                let t = &summary["timings_ms"];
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
                    c["faces"],
                    c["sets"],
                    c["orientation"],
                    c["position"].as_u64().map_or("-".to_string(), |v| v.to_string()),
                    t["orientation"].as_f64().unwrap_or(0.0),
                    t["position"].as_f64().unwrap_or(0.0)
                );
                Ok(())
            }
        };
    };
    if a.survivors.is_some() || a.json.is_some() {
        return Err("--jsonl writes one line per mesh; --json and --survivors go with a single mesh".to_string());
    }
    let inputs = select_shard(inputs, a.batch.shard);
    run_batch(&inputs, jsonl, quadgrasp::batch::SCREEN_SCHEMA, "screened", |path| {
        screen_one(path, &a, None)
    })
}

/// The inputs of shard `shard` (all of them without `--shard`), in their order.
fn select_shard(inputs: Vec<PathBuf>, shard: Option<Shard>) -> Vec<PathBuf> {
    match shard {
        Some(s) => inputs
            .into_iter()
            .filter(|p| s.contains(&quadgrasp::batch::key_of(p)))
            .collect(),
        None => inputs,
    }
}

/// Batch mode of `screen` and `plan`: one JSON line per input from `one` (an error line when it
/// fails, and the batch goes on), appended to `jsonl`; inputs already recorded there are skipped.
fn run_batch(
    inputs: &[PathBuf],
    jsonl: &Path,
    schema: &str,
    verb: &str,
    mut one: impl FnMut(&Path) -> Result<serde_json::Value, String>,
) -> CliResult {
    // resume: meshes already recorded (by canonical path) are skipped
    let (mut out, done) = open_batch(jsonl)?;
    let (mut screened, mut failed) = (0, 0);
    for path in inputs {
        let key = quadgrasp::batch::key_of(path);
        if done.contains(&canonical_key(path)) {
            continue;
        }
        let line = match one(path) {
            Ok(v) => v,
            Err(e) if INTERRUPTED.load(Ordering::SeqCst) => return Err(e),
            Err(e) => {
                failed += 1;
                quadgrasp::batch::error_record(schema, &key, &e)
            }
        };
        // one write() of the whole line (O_APPEND): a kill leaves whole lines or one torn tail
        out.write_all(format!("{line}\n").as_bytes())
            .map_err(|e| format!("{}: {e}", jsonl.display()))?;
        screened += 1;
    }
    eprintln!(
        "{screened} meshes {verb} ({failed} with errors), {} already in {}",
        inputs.len() - screened,
        jsonl.display()
    );
    Ok(())
}

/// The resume key of a mesh: its canonical absolute path (`./in/a.obj` and `/abs/in/a.obj` are one mesh),
/// the path as given when it cannot be resolved (a missing file).
fn canonical_key(path: &Path) -> String {
    std::fs::canonicalize(path)
        .unwrap_or_else(|_| path.to_path_buf())
        .to_string_lossy()
        .into_owned()
}

/// Opens a batch file for appending, holding an exclusive lock until the run ends (a second run on the
/// same file waits, then resumes after the first), cuts a torn last line left by a killed run, and returns
/// the keys of the meshes already recorded.
fn open_batch(jsonl: &Path) -> Result<(std::fs::File, std::collections::HashSet<String>), String> {
    use std::io::{Read, Seek};
    let err = |e: std::io::Error| format!("{}: {e}", jsonl.display());
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .append(true)
        .create(true)
        .open(jsonl)
        .map_err(err)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            eprintln!(
                "{}: another run is writing it; waiting for it to finish",
                jsonl.display()
            );
            file.lock().map_err(err)?;
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(err(e)),
    }
    let mut text = Vec::new();
    file.seek(std::io::SeekFrom::Start(0)).map_err(err)?;
    file.read_to_end(&mut text).map_err(err)?;
    let whole = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if whole < text.len() {
        eprintln!(
            "{}: removing a torn last line ({} bytes) left by an interrupted run",
            jsonl.display(),
            text.len() - whole
        );
        file.set_len(whole as u64).map_err(err)?;
    }
    let done = String::from_utf8_lossy(&text[..whole])
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|v| match v["path"].as_str() {
            Some(p) => Some(p.to_string()),
            None => v["mesh"].as_str().map(|m| canonical_key(Path::new(m))),
        })
        .collect();
    Ok((file, done))
}

fn run_faces(a: FacesArgs) -> CliResult {
    let object = load(&a.mesh)?;
    match &a.json {
        Some(t) => {
            let v =
                serde_json::json!({"schema": "quadgrasp.faces/1", "mesh": object.name, "faces": object.face_json()});
            write_output(
                t,
                &(serde_json::to_string_pretty(&v).map_err(|e| e.to_string())? + "\n"),
            )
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
    let text = std::fs::read_to_string(&a.grasp).map_err(|e| format!("{}: {e}", a.grasp.display()))?;
    let contacts =
        quadgrasp::evaluate::parse_contacts(&text, a.grasp_index).map_err(|e| format!("{}: {e}", a.grasp.display()))?;
    // a plan's own μ, c_m and position mode, so that its grasps score as they were reported
    let plan: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let fields = quadgrasp::evaluate::plan_settings(&plan).map_err(|e| format!("{}: {e}", a.grasp.display()))?;
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        mu: a.mu.or(fields.mu).unwrap_or(0.36),
        center_of_mass: a.com.or(fields.center_of_mass),
        position: fields.position.unwrap_or_default(),
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options).map_err(|e| e.to_string())?;
    let mut report = quadgrasp::evaluate::evaluate(&planner, &contacts)?;
    let regions_text = match &a.regions {
        Some(p) => Some(std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?),
        None => None,
    };
    quadgrasp::evaluate::add_region_check(
        &mut report,
        regions_text.as_deref().unwrap_or(&text),
        a.grasp_index,
        object.mass.bbox_diagonal,
    )?;
    write_output(
        "-",
        &(serde_json::to_string_pretty(&report).map_err(|e| e.to_string())? + "\n"),
    )
}

fn run_optimum(a: OptimumArgs) -> CliResult {
    if a.points == 0 {
        return Err("--points must be at least 1".to_string());
    }
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        mu: a.mu,
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options).map_err(|e| e.to_string())?;
    let sets: Vec<[usize; 4]> = match &a.faces {
        Some(f) => {
            let ids: [usize; 4] = f[..]
                .try_into()
                .map_err(|_| format!("--faces needs four face ids, got {}", f.len()))?;
            if let Some(bad) = ids.iter().find(|&&i| i >= object.faces.len()) {
                return Err(format!(
                    "--faces: face {bad} does not exist (the object has {} faces)",
                    object.faces.len()
                ));
            }
            if (0..4).any(|i| (i + 1..4).any(|j| ids[i] == ids[j])) {
                return Err("--faces: the four faces must be distinct".to_string());
            }
            vec![ids]
        }
        None => {
            let outcome = planner
                .screen(&mut quadgrasp::screen::cpu::CpuScreen::default())
                .map_err(|e| e.to_string())?;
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
        results.push(serde_json::json!({
            "faces": ids, "optimum_eps4": eps, "points": points.map(|p| [p.x, p.y, p.z]), "ms": t.elapsed().as_secs_f64() * 1e3,
        }));
    }
    bar.finish_and_clear();
    let out = serde_json::json!({
        "schema": "quadgrasp.optimum/1", "mesh": object.name, "mu": a.mu, "points": a.points,
        "conventions": "4-sided pyramid, torque about c_m divided by r_max, lattice inset 0.05 (docs/method.md §3)",
        "sets": results,
    });
    match &a.json {
        Some(t) => write_output(
            t,
            &(serde_json::to_string_pretty(&out).map_err(|e| e.to_string())? + "\n"),
        ),
        None => {
            for r in out["sets"].as_array().into_iter().flatten() {
                say!(
                    "{}: faces {} K = {}: optimum eps_L1 (m=4) = {:.7} ({:.0} ms)",
                    object.name,
                    r["faces"],
                    a.points,
                    r["optimum_eps4"].as_f64().unwrap_or(0.0),
                    r["ms"].as_f64().unwrap_or(0.0)
                );
            }
            Ok(())
        }
    }
}
