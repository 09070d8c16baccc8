//! `quadgrasp screen`: Table 1's counts of one mesh (with its survivors file), or a batch.

use crate::args::{Phase, ScreenArgs};
use crate::batch::{run_batch, select_shard};
use crate::error::CliError;
use crate::output::*;
use crate::{install_interrupt_handler, CliResult, INTERRUPTED};
use quadgrasp::batch::{expand_inputs, key_of, load, make_screen, screen_record, VALID_BUDGET};
use quadgrasp::plan::{PlanOptions, Planner};
use quadgrasp::report::{Recorded, ScreenReport, SCREEN_SCHEMA};
use quadgrasp::Friction;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::atomic::Ordering;

pub(crate) fn run_screen(a: ScreenArgs) -> CliResult {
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
            Some(t) => write_json(t, &summary),
            None => {
                print_screen_summary(path, &summary.report);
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

/// One screened mesh: its summary (the `--json` / JSONL payload), its survivors written to `survivors`.
fn screen_one(path: &Path, a: &ScreenArgs, survivors: Option<&Path>) -> Result<Recorded<ScreenReport>, CliError> {
    let object = load(path, &quadgrasp::plan::ObjectOptions::exact())?;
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
    Ok(screen_record(&key_of(path), &planner, &out, a.top))
}
