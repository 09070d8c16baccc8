//! Everything the command line writes: atomic files, the time-limit gate, progress bars, summaries
//! and pictures.

use crate::args::PictureArgs;
use crate::error::CliError;
use crate::CliResult;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use quadgrasp::plan::{Object, Planner};
use quadgrasp::regions::{inset_face, polygon_inradius};
use quadgrasp::render::{render_glb, render_png, render_svg, RenderOptions};
use quadgrasp::report::{OptimumReport, PlanReport, ScreenReport};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `text` to FILE atomically, or to stdout for "-".
fn write_output(target: &str, text: &str) -> CliResult {
    if target == "-" {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(text.as_bytes())
            .and_then(|_| out.flush())
            .map_err(CliError::Stdout);
    }
    write_atomically(Path::new(target), text.as_bytes())
}

/// Writes `value` as pretty JSON (with a final newline) to FILE atomically, or to stdout for "-".
pub(crate) fn write_json(target: &str, value: &impl serde::Serialize) -> CliResult {
    write_output(target, &(serde_json::to_string_pretty(value)? + "\n"))
}

/// The one whole-file writer: a temporary file beside `path`, renamed into place once complete, so an
/// interrupted run leaves no partial file.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> CliResult {
    let tmp = path.with_extension(format!(
        "{}.partial",
        path.extension().and_then(|e| e.to_str()).unwrap_or("out")
    ));
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(CliError::file(path))
}

/// Set once outputs start being written: from then on the time limit no longer applies, so a run ends
/// either with every output in place or with none (the watchdog holds the gate while it exits).
pub(crate) static OUTPUT_GATE: std::sync::Mutex<bool> = std::sync::Mutex::new(false);

/// Temporary files being written during the run (survivors); removed if the time limit ends it.
pub(crate) static PARTIAL_FILES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Starts the `--time-limit` watchdog: when the limit passes before outputs begin, it removes the
/// temporary files, prints one line and exits with status 1 (whatever phase is running).
pub(crate) fn start_time_limit(limit: Option<f64>, what: &str, left: &'static str) -> CliResult {
    let Some(secs) = limit else { return Ok(()) };
    if !(secs.is_finite() && secs > 0.0 && secs < 1e9) {
        return Err(CliError::OutOfRange {
            flag: "--time-limit",
            range: "a positive number of seconds",
            got: secs,
        });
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
pub(crate) fn begin_output() {
    *OUTPUT_GATE.lock().unwrap_or_else(|e| e.into_inner()) = true;
}

pub(crate) fn write_pictures(report: &PlanReport, p: &PictureArgs) -> CliResult {
    let opts = RenderOptions {
        view: p.view,
        width: p.width,
        height: p.height,
        face_ids: p.face_ids,
        grasp: p.grasp,
        all: p.all,
    };
    if let Some(path) = &p.svg {
        write_atomically(path, render_svg(report, &opts)?.as_bytes())?;
    }
    if let Some(path) = &p.png {
        write_atomically(path, &render_png(report, &opts)?)?;
    }
    if let Some(path) = &p.gltf {
        write_atomically(path, &render_glb(report, p.grasp)?)?;
    }
    Ok(())
}

pub(crate) fn print_plan_summary(r: &PlanReport) {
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
        let eps = g.metrics.as_ref().and_then(|m| m.epsilon_l1_m4).unwrap_or(f64::NAN);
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

/// What stderr says about the object before a plan: triangles removed, faces that take no part.
pub(crate) fn print_object_notes(planner: &Planner, finger_radius: f64) {
    let object = planner.object;
    if object.mesh.removed_triangles > 0 {
        let n = object.mesh.removed_triangles;
        eprintln!(
            "{}: {n} zero-area or folded triangle{} removed (no surface; the rest is closed without {})",
            object.name,
            if n == 1 { " was" } else { "s were" },
            if n == 1 { "it" } else { "them" }
        );
    }
    if let Some(r) = &object.repair {
        eprintln!(
            "{}: repaired ({}): contacts on its triangles only, the mass properties of {}, {:.2} % of the \
             diagonal from them at most",
            object.name,
            r.defect,
            match r.solid {
                "as-wound" => "the surface as it winds",
                _ => "its convex hull",
            },
            100.0 * r.max_distance / object.mass.bbox_diagonal
        );
    }
    if let Some(a) = object.approximation.as_ref().filter(|_| object.repair.is_none()) {
        eprintln!(
            "{}: {} planar faces; planned on {} approximate ones, within {:.2} % of the diagonal of the file's \
             triangles, and every grasp certified on those triangles (--approximate off: the exact search)",
            object.name,
            a.faces_before,
            object.faces.len(),
            100.0 * a.stats.max_distance / object.mass.bbox_diagonal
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
            finger_radius
        );
    }
}

/// The table of `screen` without `--json`: Table 1's counts and the phases' times.
pub(crate) fn print_screen_summary(path: &Path, r: &ScreenReport) {
    let (c, t) = (&r.counts, &r.timings_ms);
    let count = |n: Option<u64>| n.map_or("-".to_string(), |v| v.to_string());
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
        count(c.orientation),
        count(c.position),
        t.orientation,
        t.position
    );
}

/// The summary of `regions` without `--json`: per chosen grasp its certificate and each region's size.
pub(crate) fn print_regions_summary(planner: &Planner, report: &PlanReport, chosen: &[usize]) {
    for &k in chosen {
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
            let face = polygon_inradius(&inset_face(planner, r.face));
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
}

/// The summary of `optimum` without `--json`: one line per face set.
pub(crate) fn print_optimum_summary(r: &OptimumReport) -> CliResult {
    for s in &r.sets {
        say!(
            "{}: faces {} K = {}: optimum eps_L1 (m=4) = {:.7} ({:.0} ms)",
            r.mesh,
            serde_json::to_string(&s.faces)?,
            r.points,
            s.optimum_eps4,
            s.ms
        );
    }
    Ok(())
}

/// The listing of `faces` without `--json`.
pub(crate) fn print_faces(object: &Object) {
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
}

/// A spinner on stderr for a best-first search, whose length is not known ahead; hidden when stderr
/// is not a terminal.
pub(crate) fn search_spinner(name: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template("{spinner} {msg}  {elapsed}").expect("valid template"));
    bar.set_message(format!("{name}: searching"));
    bar
}

/// A progress bar on stderr over `total` face sets, with rate and ETA; hidden when stderr is not a
/// terminal.
pub(crate) fn progress_bar(total: u64, name: &str) -> ProgressBar {
    counting_bar(total, name, "sets")
}

/// `progress_bar` over `total` contact combinations (`optimum`).
pub(crate) fn combinations_bar(total: u64, name: &str) -> ProgressBar {
    counting_bar(total, name, "combinations")
}

fn counting_bar(total: u64, name: &str, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:30}}] {{human_pos}}/{{human_len}} {what}  {{per_sec}}  ETA {{eta}}"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(name.to_string());
    bar
}

/// A file written under a temporary name and renamed into place only when complete.
pub(crate) struct PartialFile {
    pub(crate) file: std::io::BufWriter<std::fs::File>,
    tmp: PathBuf,
    target: PathBuf,
}

impl PartialFile {
    pub(crate) fn create(target: &Path) -> Result<PartialFile, CliError> {
        let tmp = target.with_extension("partial");
        let file = std::fs::File::create(&tmp).map_err(CliError::file(&tmp))?;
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

    pub(crate) fn commit(mut self) -> CliResult {
        self.file.flush().map_err(CliError::file(&self.tmp))?;
        std::fs::rename(&self.tmp, &self.target).map_err(CliError::file(&self.target))?;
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
