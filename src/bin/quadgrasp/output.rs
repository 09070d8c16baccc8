//! Everything the command line writes: atomic files, the time-limit gate, progress bars, summaries
//! and pictures.

use crate::args::PictureArgs;
use crate::error::CliError;
use crate::CliResult;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use quadgrasp::render::{render_glb, render_png, render_svg, RenderOptions};
use quadgrasp::report::PlanReport;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `text` to FILE atomically, or to stdout for "-".
pub(crate) fn write_output(target: &str, text: &str) -> CliResult {
    if target == "-" {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(text.as_bytes())
            .and_then(|_| out.flush())
            .map_err(CliError::Stdout);
    }
    write_atomically(Path::new(target), text.as_bytes())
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

/// A spinner on stderr for a best-first search, whose length is not known ahead; hidden when stderr
/// is not a terminal.
pub(crate) fn search_spinner(name: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template("{spinner} {msg}  {elapsed}").expect("valid template"));
    bar.set_message(format!("{name}: searching"));
    bar
}

/// A progress bar on stderr with rate and ETA; hidden when stderr is not a terminal.
pub(crate) fn progress_bar(total: u64, name: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {human_pos}/{human_len} sets  {per_sec}  ETA {eta}")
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
