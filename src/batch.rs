//! Batch runs over many meshes: input expansion, `--shard I/N` selection and the JSONL records of
//! `screen --jsonl` and `plan --jsonl`. The CLI and the Python package (`quadgrasp.ray`) both build
//! their lines here, so a line is the same whichever front end wrote it.

use crate::core::UnknownName;
use crate::plan::{Object, PlanError, PlanOptions, Planner, ScreenOutcome};
use crate::report::{
    BatchLine, ErrorRecord, PlanReport, Recorded, ScreenReport, ScreenTimings, PLAN_SCHEMA, SCREEN_SCHEMA,
};
use crate::screen::{pick_backend_for, BackendChoice, OrientationScreen, ScreenError};
use std::path::{Path, PathBuf};

/// Why a batch input could not be listed or a mesh of it not planned.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// A folder argument could not be listed.
    #[error("{arg}: {source}")]
    Folder {
        /// The argument as given.
        arg: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A glob pattern argument does not parse.
    #[error("{arg}: {source}")]
    Pattern {
        /// The argument as given.
        arg: String,
        /// The pattern error.
        source: glob::PatternError,
    },
    /// A mesh that could not be loaded; the message names the file once.
    #[error("{}: {}", path.display(), without_file_name(path, source))]
    Load {
        /// The mesh file.
        path: PathBuf,
        /// Why it could not be loaded.
        source: PlanError,
    },
    /// A name that is not one of a choice's (such as `--backend`).
    #[error("{0}")]
    Backend(#[from] UnknownName),
    /// The orientation screen backend failed.
    #[error("{0}")]
    Screen(#[from] ScreenError),
    /// Planning on a loaded mesh failed.
    #[error("{0}")]
    Plan(#[from] PlanError),
}

/// `--shard` that is not I/N with 0 ≤ I < N.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected I/N with 0 <= I < N (e.g. 0/4), got '{0}'")]
pub struct BadShard(pub String);

/// The message of a load error without the file name the readers put first.
fn without_file_name(path: &Path, e: &PlanError) -> String {
    let msg = e.to_string();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    msg.strip_prefix(&format!("{name}: ")).unwrap_or(&msg).to_string()
}

/// Mesh files named by the arguments: files as given, folders' mesh files, glob matches; sorted
/// within each argument, a mesh named twice kept once.
pub fn expand_inputs(args: &[String]) -> Result<Vec<PathBuf>, BatchError> {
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
                .map_err(|source| BatchError::Folder {
                    arg: arg.clone(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && is_mesh(f))
                .collect();
            files.sort();
            out.extend(files);
        } else if arg.contains(['*', '?', '[']) {
            let mut files: Vec<PathBuf> = glob::glob(arg)
                .map_err(|source| BatchError::Pattern {
                    arg: arg.clone(),
                    source,
                })?
                .filter_map(Result::ok)
                .collect();
            files.sort();
            out.extend(files);
        } else {
            out.push(p.to_path_buf());
        }
    }
    // a mesh named twice (a folder and a glob over it) is screened once
    // a mesh named twice (a folder and a glob over it, `./d` and `/abs/d`) is processed once
    let mut seen = std::collections::HashSet::new();
    out.retain(|p| seen.insert(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())));
    Ok(out)
}

/// `--shard I/N`: the inputs whose key hashes to I modulo N (0 ≤ I < N). The key is the path as the
/// JSONL records it, so every job of an array started with the same arguments from the same folder
/// sees the same partition, with no coordination and independent of which other files exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// I: this job's residue.
    pub index: u64,
    /// N: the number of jobs.
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = BadShard;
    fn from_str(s: &str) -> Result<Shard, BadShard> {
        let bad = || BadShard(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether the input of `key` belongs to this shard.
    pub fn contains(&self, key: &str) -> bool {
        fnv1a(key.as_bytes()) % self.count == self.index
    }
}

/// 64-bit FNV-1a: stable across runs, platforms and Rust versions (unlike `std`'s hasher).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The key of a mesh in a JSONL file (its `mesh` field): the path as given.
pub fn key_of(path: &Path) -> String {
    path.to_string_lossy().into_owned()
}

/// Loads a mesh file; the message names the file (what the CLI prints after "error: ").
pub fn load(path: &Path, options: &crate::plan::ObjectOptions) -> Result<Object, BatchError> {
    Object::load_with(path, options).map_err(|source| BatchError::Load {
        path: path.to_path_buf(),
        source,
    })
}

/// The screening backend `--backend NAME` asks for, for a screen of `sets` sets (`auto` takes the CPU
/// on small work without loading a GPU driver).
pub fn make_screen(name: &str, sets: u64) -> Result<Box<dyn OrientationScreen + Send>, BatchError> {
    let choice: BackendChoice = name.parse()?;
    Ok(pick_backend_for(choice, sets)?)
}

/// A best-first search whose rough estimate ([`crate::search::estimated_seconds`]) is below this
/// leaves `--backend auto` on the CPU: probing for a GPU costs ≈ 40 ms even where none is found.
const GPU_SEARCH_MIN_S: f64 = 10.0;

/// How many sets a plan with `options` on `object` could give a GPU: all C(n, 4) for an exhaustive
/// screen and for a long best-first search (its bound pass), none for a short one.
pub fn screened_sets(object: &Object, options: &PlanOptions) -> u64 {
    let n = object.faces.len();
    match options.search.resolve(n) {
        crate::plan::SearchMode::Exhaustive => crate::combin::set_count(n),
        _ if crate::search::estimated_seconds(n, false) >= GPU_SEARCH_MIN_S => crate::combin::set_count(n),
        _ => 0,
    }
}

/// The plan of one mesh file, as `plan` computes it.
pub fn plan_file(path: &Path, options: &PlanOptions, backend: &str) -> Result<PlanReport, BatchError> {
    let object = load(path, &options.object)?;
    let planner = Planner::new(&object, options.clone())?;
    let mut screen = make_screen(backend, screened_sets(&object, options))?;
    Ok(planner.plan(screen.as_mut())?)
}

/// The line of `plan --jsonl` for a mesh that was planned: the `plan --json` report (compact) with
/// `mesh` set to the key, then `"ok": true`.
pub fn plan_line(key: &str, report: PlanReport) -> Recorded<PlanReport> {
    Recorded::new(PlanReport {
        mesh: key.to_string(),
        ..report
    })
}

/// The line of `plan --jsonl` for a mesh: [`plan_line`], or an error record.
pub fn plan_record(key: &str, result: Result<PlanReport, impl std::fmt::Display>) -> BatchLine<PlanReport> {
    match result {
        Ok(report) => BatchLine::Done(plan_line(key, report)),
        Err(e) => BatchLine::Failed(ErrorRecord::new(PLAN_SCHEMA, key, &e.to_string())),
    }
}

/// Valid sets a screen of `screen` (the CLI's and the Python package's) keeps for ranking (≈ 330 bytes
/// each, so ≈ 1 GB at most); beyond it the sets are counted but not ranked.
pub const VALID_BUDGET: usize = 3_000_000;

/// The summary of mesh `key` screened by `planner` with outcome `out`, with its `top` best sets: the
/// `screen --json` object and the line of `screen --jsonl`.
pub fn screen_record(key: &str, planner: &Planner, out: &ScreenOutcome, top: usize) -> Recorded<ScreenReport> {
    let object = planner.object;
    Recorded::new(ScreenReport {
        schema: SCREEN_SCHEMA,
        mesh: key.to_string(),
        mu: planner.options.friction.mu,
        backend: out.backend.clone(),
        phase: if out.position_ran { "both" } else { "orientation" },
        position_mode: planner.options.position.name(),
        counts: crate::report::Counts {
            position: out.counts.position.filter(|_| out.position_ran),
            ..out.counts.clone()
        },
        timings_ms: ScreenTimings {
            load: object.load_ms,
            faces: object.faces_ms,
            orientation: out.orientation_ms,
            position: out.position_ms,
        },
        best_sets: if out.position_ran {
            planner.best_sets(out, top)
        } else {
            Vec::new()
        },
        best_sets_omitted: out.position_ran && out.valid.is_none(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parses_and_rejects() {
        assert_eq!("1/4".parse::<Shard>(), Ok(Shard { index: 1, count: 4 }));
        for bad in ["4/4", "1", "a/2", "0/0", "-1/2", "1/2/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn shards_partition_the_keys() {
        let keys: Vec<String> = (0..500).map(|i| format!("data/mesh_{i}.obj")).collect();
        let n = 7;
        let shards: Vec<Shard> = (0..n).map(|index| Shard { index, count: n }).collect();
        for k in &keys {
            assert_eq!(shards.iter().filter(|s| s.contains(k)).count(), 1, "{k}");
        }
        // roughly balanced: every shard gets something, none more than twice its share
        for s in &shards {
            let size = keys.iter().filter(|k| s.contains(k)).count();
            assert!(
                size > 0 && size < 2 * keys.len() / n as usize,
                "shard {} has {size}",
                s.index
            );
        }
    }

    #[test]
    fn an_error_line_names_schema_mesh_and_error() {
        let line = plan_record("in/a.obj", Err::<PlanReport, _>("a.obj: no faces"));
        assert_eq!(
            serde_json::to_string(&line).unwrap(),
            r#"{"schema":"quadgrasp.plan/2","mesh":"in/a.obj","ok":false,"error":"a.obj: no faces"}"#
        );
    }

    #[test]
    fn a_plan_line_is_the_report_keyed_and_marked_ok() {
        let path = Path::new("examples/meshes/tetrahedron.obj");
        let report = plan_file(path, &PlanOptions::default(), "cpu").unwrap();
        let line = serde_json::to_string(&plan_record("t.obj", Ok::<_, String>(report.clone()))).unwrap();
        let report = serde_json::to_string(&PlanReport {
            mesh: "t.obj".to_string(),
            ..report
        })
        .unwrap();
        assert_eq!(line, format!("{},\"ok\":true}}", report.strip_suffix('}').unwrap()));
    }

    #[test]
    fn fnv1a_is_the_published_function() {
        // test vectors of the FNV reference implementation
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }
}
