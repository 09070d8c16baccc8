//! Batch mode of `screen` and `plan` (`--jsonl OUT`): sharding, resume and one line per mesh.

use crate::error::CliError;
use crate::{CliResult, INTERRUPTED};
use quadgrasp::batch::Shard;
use quadgrasp::report::ErrorRecord;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// The inputs of shard `shard` (all of them without `--shard`), in their order.
pub(crate) fn select_shard(inputs: Vec<PathBuf>, shard: Option<Shard>) -> Vec<PathBuf> {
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
pub(crate) fn run_batch<R: serde::Serialize>(
    inputs: &[PathBuf],
    jsonl: &Path,
    schema: &'static str,
    verb: &str,
    mut one: impl FnMut(&Path) -> Result<R, CliError>,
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
            Ok(report) => serde_json::to_string(&report)?,
            Err(e) if INTERRUPTED.load(Ordering::SeqCst) => return Err(e),
            Err(e) => {
                failed += 1;
                serde_json::to_string(&ErrorRecord::new(schema, &key, &e.to_string()))?
            }
        };
        // one write() of the whole line (O_APPEND): a kill leaves whole lines or one torn tail
        out.write_all(format!("{line}\n").as_bytes())
            .map_err(CliError::file(jsonl))?;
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
pub(crate) fn canonical_key(path: &Path) -> String {
    std::fs::canonicalize(path)
        .unwrap_or_else(|_| path.to_path_buf())
        .to_string_lossy()
        .into_owned()
}

/// Opens a batch file for appending, holding an exclusive lock until the run ends (a second run on the
/// same file waits, then resumes after the first), cuts a torn last line left by a killed run, and returns
/// the keys of the meshes already recorded.
pub(crate) fn open_batch(jsonl: &Path) -> Result<(std::fs::File, std::collections::HashSet<String>), CliError> {
    use std::io::{Read, Seek};
    let err = |source| CliError::File {
        path: jsonl.to_path_buf(),
        source,
    };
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
        .filter_map(|l| serde_json::from_str::<RecordedMesh>(l).ok())
        .filter_map(|r| r.path.or_else(|| r.mesh.map(|m| canonical_key(Path::new(&m)))))
        .collect();
    Ok((file, done))
}

/// What resume reads of a line: the mesh's key (`path`, the canonical path, in files of versions that
/// wrote it; else `mesh`, the path as given).
#[derive(serde::Deserialize)]
struct RecordedMesh {
    path: Option<String>,
    mesh: Option<String>,
}
