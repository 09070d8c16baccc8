//! `quadgrasp` command line: a thin layer over the library (docs/method.md §4). Arguments are in
//! `args`, everything written in `output`, batch mode in `batch`, the commands that do more than print
//! in `plan`, `screen`, `regions`, `evaluate` and `optimum`; `main` dispatches.

/// `println!` that ignores a closed stdout (`quadgrasp plan x.obj | head` must not panic).
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod args;
mod batch;
mod error;
mod evaluate;
mod mjcf;
mod optimum;
mod output;
mod plan;
mod regions;
mod screen;

use args::{Cli, Command, FacesArgs, RenderArgs};
use clap::Parser;
use error::CliError;
use output::{print_faces, write_json, write_pictures};
use quadgrasp::batch::load;
use quadgrasp::report::{FacesReport, PlanReport, FACES_SCHEMA};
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
        Command::Plan(a) => plan::run_plan(*a),
        Command::Screen(a) => screen::run_screen(a),
        Command::Faces(a) => run_faces(a),
        Command::Render(a) => run_render(a),
        Command::Evaluate(a) => evaluate::run_evaluate(a),
        Command::Optimum(a) => optimum::run_optimum(a),
        Command::Regions(a) => regions::run_regions(a),
        Command::Mjcf(a) => mjcf::run_mjcf(a),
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

/// Set by Ctrl-C; screens stop at the next chunk and nothing partial is left behind.
pub(crate) static INTERRUPTED: AtomicBool = AtomicBool::new(false);

pub(crate) fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// A saved plan (`plan --json`).
pub(crate) fn read_plan(path: &Path) -> Result<PlanReport, CliError> {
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

fn run_faces(a: FacesArgs) -> CliResult {
    let object = load(&a.mesh, &quadgrasp::plan::ObjectOptions::exact())?;
    match &a.json {
        Some(t) => {
            let faces = FacesReport {
                schema: FACES_SCHEMA,
                mesh: object.name.clone(),
                faces: object.face_json(),
            };
            write_json(t, &faces)
        }
        None => {
            print_faces(&object);
            Ok(())
        }
    }
}
