//! `quadgrasp` command line: a thin layer over the library (METHOD.md §4).

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use quadgrasp::geom::Vec3;
use quadgrasp::optimize::ContactRule;
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::position::PositionMode;
use quadgrasp::render::{render_glb, render_png, render_svg, RenderOptions, View};
use quadgrasp::report::PlanReport;
use quadgrasp::screen::{pick_backend_for, BackendChoice, OrientationScreen};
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
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY.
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
    /// Write the plan as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    json: Option<String>,
    #[command(flatten)]
    picture: PictureArgs,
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
    /// Batch mode: append one JSON line per mesh to FILE; meshes already in FILE are skipped.
    #[arg(long)]
    jsonl: Option<PathBuf>,
    /// Best face sets listed per mesh.
    #[arg(long, default_value_t = 5)]
    top: usize,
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

/// The backend for a screen of `sets` sets (`auto` takes the CPU on small work without loading Vulkan).
fn make_screen(name: &str, sets: u64) -> Result<Box<dyn OrientationScreen + Send>, String> {
    let choice: BackendChoice = name.parse()?;
    pick_backend_for(choice, sets).map_err(|e| e.to_string())
}

fn load(path: &Path) -> Result<Object, String> {
    Object::load(path).map_err(|e| format!("{}: {e}", path.display()))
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

fn run_plan(a: PlanArgs) -> CliResult {
    let object = load(&a.common.mesh)?;
    let options = PlanOptions {
        mu: a.common.mu,
        center_of_mass: a.com,
        inset: a.inset,
        top: a.top,
        position: a.position,
        contacts: a.contacts,
    };
    let planner = Planner::new(&object, options).map_err(|e| e.to_string())?;
    let t = std::time::Instant::now();
    let mut screen = make_screen(&a.common.backend, quadgrasp::combin::set_count(object.faces.len()))?;
    let backend_ms = t.elapsed().as_secs_f64() * 1e3;
    let mut report = planner.plan(screen.as_mut()).map_err(|e| e.to_string())?;
    report.timings_ms.backend = backend_ms;
    report.timings_ms.total += backend_ms;
    if report.grasps.is_empty() {
        eprintln!(
            "{}: no 4-face set admits a force-closure grasp with mu = {}",
            object.name, a.common.mu
        );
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
    say!(
        "{}: {} faces, {} sets, {} pass orientation, {} pass position ({} mode, backend {}), {:.1} ms",
        r.mesh,
        r.counts.faces,
        r.counts.sets,
        r.counts.orientation,
        r.counts.position,
        r.position_mode,
        r.backend,
        r.timings_ms.total
    );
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
        w.commit()?;
    }
    let c = &out.counts;
    let best = if out.position_ran {
        planner.best_sets(&out, a.top)
    } else {
        Vec::new()
    };
    Ok(serde_json::json!({
        "schema": "quadgrasp.screen/1",
        "mesh": path.to_string_lossy(),
        "ok": true,
        "mu": a.mu,
        "backend": out.backend,
        "phase": if out.position_ran { "both" } else { "orientation" },
        "position_mode": a.position.name(),
        "counts": {"faces": c.faces, "sets": c.sets, "orientation": c.orientation,
                   "position": if out.position_ran { Some(c.position) } else { None }},
        "timings_ms": {"load": object.load_ms, "faces": object.faces_ms, "orientation": out.orientation_ms, "position": out.position_ms},
        "best_sets": best,
        "best_sets_omitted": out.position_ran && out.valid.is_none(),
    }))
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

/// Mesh files named by the arguments: files as given, folders' mesh files, glob matches; sorted.
fn expand_inputs(args: &[String]) -> Result<Vec<PathBuf>, String> {
    let is_mesh = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| ["obj", "stl", "off", "ply"].contains(&e.to_ascii_lowercase().as_str()))
    };
    let mut out = Vec::new();
    for arg in args {
        let p = Path::new(arg);
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| format!("{arg}: {e}"))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && is_mesh(f))
                .collect();
            files.sort();
            out.extend(files);
        } else if arg.contains(['*', '?', '[']) {
            let mut files: Vec<PathBuf> = glob::glob(arg)
                .map_err(|e| format!("{arg}: {e}"))?
                .filter_map(Result::ok)
                .collect();
            files.sort();
            out.extend(files);
        } else {
            out.push(p.to_path_buf());
        }
    }
    // a mesh named twice (a folder and a glob over it) is screened once
    let mut seen = std::collections::HashSet::new();
    out.retain(|p| seen.insert(p.clone()));
    Ok(out)
}

fn run_screen(a: ScreenArgs) -> CliResult {
    install_interrupt_handler();
    let inputs = expand_inputs(&a.meshes)?;
    let Some(jsonl) = &a.jsonl else {
        let [path] = &inputs[..] else {
            return Err(format!(
                "{} meshes given: screening several needs --jsonl FILE",
                inputs.len()
            ));
        };
        let summary = screen_one(path, &a, a.survivors.as_deref())?;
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
    // resume: meshes already recorded are skipped
    let done: std::collections::HashSet<String> = std::fs::read_to_string(jsonl)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|v| v["mesh"].as_str().map(String::from))
        .collect();
    let mut out = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(jsonl)
        .map_err(|e| format!("{}: {e}", jsonl.display()))?;
    let (mut screened, mut failed) = (0, 0);
    for path in &inputs {
        let key = path.to_string_lossy().into_owned();
        if done.contains(&key) {
            continue;
        }
        let line = match screen_one(path, &a, None) {
            Ok(v) => v,
            Err(e) if INTERRUPTED.load(Ordering::SeqCst) => return Err(e),
            Err(e) => {
                failed += 1;
                serde_json::json!({"schema": "quadgrasp.screen/1", "mesh": key, "ok": false, "error": e})
            }
        };
        writeln!(out, "{line}")
            .and_then(|_| out.flush())
            .map_err(|e| format!("{}: {e}", jsonl.display()))?;
        screened += 1;
    }
    eprintln!(
        "{screened} meshes screened ({failed} with errors), {} already in {}",
        inputs.len() - screened,
        jsonl.display()
    );
    Ok(())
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
    // a plan's own μ and c_m, so that its grasps score as they were reported
    let plan: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let plan_com = plan["center_of_mass"].as_array().and_then(|c| match c[..] {
        [ref x, ref y, ref z] => Some(Vec3::new(x.as_f64()?, y.as_f64()?, z.as_f64()?)),
        _ => None,
    });
    let object = load(&a.mesh)?;
    let options = PlanOptions {
        mu: a.mu.or(plan["mu"].as_f64()).unwrap_or(0.36),
        center_of_mass: a.com.or(plan_com),
        ..PlanOptions::default()
    };
    let planner = Planner::new(&object, options).map_err(|e| e.to_string())?;
    let report = quadgrasp::evaluate::evaluate(&planner, &contacts)?;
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
        "conventions": "4-sided pyramid, torque about c_m divided by r_max, lattice inset 0.05 (METHOD.md §3)",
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
