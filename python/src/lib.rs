//! `quadgrasp._native`: the PyO3 layer under the `quadgrasp` Python package. It calls the library
//! (`Object::load`, `Object::from_mesh`, `Planner`) with the GIL released and hands results back as
//! the JSON the CLI writes (the same serde structs), which `quadgrasp/__init__.py` turns into typed
//! objects. Argument and mesh errors become `ValueError` with the CLI's message.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use quadgrasp::batch;
use quadgrasp::core::Friction;
use quadgrasp::evaluate::ContactInput;
use quadgrasp::geom::Vec3;
use quadgrasp::mesh::MeshError;
use quadgrasp::plan::{
    GraspRank, ManyGrasps, Object, ObjectOptions, PlanError, PlanOptions, Planner, SearchMode, DEFAULT_GRASP_DISTANCE,
};
use quadgrasp::report::{ErrorRecord, PlanReport, PLAN_SCHEMA};
use quadgrasp::screen::{OrientationScreen, Progress, ScreenError, ScreenStats, Sink};
use std::ops::ControlFlow;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

const INTERNAL: &str = "internal error (a bug: please report it with the input file)";

/// Runs `f` with the GIL released; a panic becomes a `RuntimeError`, never a crash of the interpreter.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> PyResult<T> + Send) -> PyResult<T> {
    py.detach(|| {
        std::panic::catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| Err(PyRuntimeError::new_err(INTERNAL)))
    })
}

fn value_error(e: impl ToString) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A backend whose sink also runs Python's signal handlers between chunks, so Ctrl-C (a
/// `KeyboardInterrupt` from the handler) stops a long screen; the error is kept to be raised.
struct Interruptible {
    inner: Box<dyn OrientationScreen + Send>,
    error: Option<PyErr>,
}

impl Interruptible {
    fn new(backend: &str, sets: u64) -> PyResult<Interruptible> {
        Ok(Interruptible {
            inner: batch::make_screen(backend, sets).map_err(screen_error)?,
            error: None,
        })
    }

    /// `result` unless a signal handler raised during the screen (then its exception).
    fn finish<T>(&mut self, result: Result<T, PlanError>) -> PyResult<T> {
        match self.error.take() {
            Some(e) => Err(e),
            None => result.map_err(plan_error),
        }
    }
}

impl OrientationScreen for Interruptible {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn set_progress(&mut self, progress: Progress) {
        self.inner.set_progress(progress)
    }
    #[cfg(feature = "gpu")]
    fn device(&self) -> Option<&Arc<quadgrasp::screen::gpu::GpuContext>> {
        self.inner.device()
    }
    fn screen(
        &mut self,
        normals: &[Vec3],
        friction: &Friction,
        sink: &mut Sink<'_>,
    ) -> Result<ScreenStats, ScreenError> {
        let error = &mut self.error;
        self.inner.screen(normals, friction, &mut |chunk| {
            if sink(chunk).is_break() {
                return ControlFlow::Break(());
            }
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    *error = Some(e);
                    ControlFlow::Break(())
                }
            }
        })
    }
}

/// A bad backend name is a bad argument; a missing GPU is a runtime condition.
fn screen_error(e: batch::BatchError) -> PyErr {
    match e {
        batch::BatchError::Backend(_) => PyValueError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

fn plan_error(e: PlanError) -> PyErr {
    match e {
        PlanError::Screen(s) => PyRuntimeError::new_err(s.to_string()),
        e => value_error(e),
    }
}

fn plan_options(
    mu: f64,
    top: usize,
    com: Option<[f64; 3]>,
    position: &str,
    contacts: &str,
    inset: f64,
) -> PyResult<PlanOptions> {
    Ok(PlanOptions {
        friction: Friction::new(mu).map_err(value_error)?,
        center_of_mass: com.map(Vec3::from),
        inset,
        top,
        position: position.parse().map_err(value_error)?,
        contacts: contacts.parse().map_err(value_error)?,
        ..PlanOptions::default()
    })
}

/// `time_limit` as the search's budget: seconds > 0, or `None` for the exact answer however long.
fn budget(time_limit: Option<f64>) -> PyResult<Option<f64>> {
    match time_limit {
        Some(t) if !(t > 0.0 && t.is_finite()) => Err(value_error(format!(
            "time_limit must be a finite number of seconds > 0 (or None: no limit), got {t}"
        ))),
        t => Ok(t),
    }
}

/// The `approximate` option by name.
fn approximate_mode(name: &str) -> PyResult<quadgrasp::plan::Approximate> {
    use quadgrasp::plan::Approximate;
    match name {
        "auto" => Ok(Approximate::Auto),
        "on" => Ok(Approximate::Always),
        "off" => Ok(Approximate::Never),
        _ => Err(value_error(format!(
            "unknown approximate {name:?}: expected auto, on or off"
        ))),
    }
}

/// `rank_by` and `grasps` as the CLI reads `--rank-by`, `--grasps` and `--grasp-distance`.
fn set_rank_and_grasps(
    options: &mut PlanOptions,
    rank_by: Option<&str>,
    grasps: Option<usize>,
    grasp_distance: f64,
) -> PyResult<()> {
    let rank: Option<GraspRank> = rank_by.map(str::parse).transpose().map_err(value_error)?;
    options.rank_by = match rank {
        Some(GraspRank::Metric(key)) if grasps.is_none() => Some(key),
        _ => None,
    };
    options.grasps = grasps.map(|count| ManyGrasps {
        count,
        distance: grasp_distance,
        rank: rank.unwrap_or_default(),
    });
    Ok(())
}

fn plan_object(object: &Object, options: PlanOptions, backend: &str) -> PyResult<PlanReport> {
    let sets = batch::screened_sets(object, &options);
    // a best-first search runs Python's signal handlers between its batches of candidates
    let stop = AtomicBool::new(false);
    let interrupt: Mutex<Option<PyErr>> = Mutex::new(None);
    let check = |_: &quadgrasp::search::Status| {
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            *interrupt.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            stop.store(true, Ordering::Relaxed);
        }
    };
    let planner = Planner::new(object, options)
        .map_err(plan_error)?
        .with_stop(&stop)
        .with_progress(&check);
    let mut screen = Interruptible::new(backend, sets)?;
    let report = planner.plan(&mut screen);
    if let Some(e) = interrupt.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(e);
    }
    screen.finish(report)
}

fn to_json(v: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string_pretty(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A batch line: compact JSON.
fn to_line(v: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A loaded object (mesh, planar convex faces, mass properties); immutable, shareable across threads.
#[pyclass(name = "NativeObject", module = "quadgrasp._native", frozen)]
struct NativeObject {
    inner: Arc<Object>,
}

#[pymethods]
impl NativeObject {
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Welded vertices, (n, 3) float64.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = &self.inner.mesh.vertices;
        let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        Array2::from_shape_vec((v.len(), 3), flat)
            .expect("n x 3")
            .into_pyarray(py)
    }

    /// Outward-wound triangles, (m, 3) int64.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let t = &self.inner.mesh.triangles;
        let flat: Vec<i64> = t.iter().flat_map(|t| t.map(|i| i as i64)).collect();
        Array2::from_shape_vec((t.len(), 3), flat)
            .expect("m x 3")
            .into_pyarray(py)
    }

    /// Volume centroid (uniform density).
    #[getter]
    fn center_of_mass<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let c = self.inner.mass.center_of_mass;
        PyArray1::from_slice(py, &[c.x, c.y, c.z])
    }

    /// Whether the object was loaded with `repair` and its surface is not one closed solid.
    #[getter]
    fn repaired(&self) -> bool {
        self.inner.repair.is_some()
    }

    #[getter]
    fn volume(&self) -> f64 {
        self.inner.mass.volume
    }

    #[getter]
    fn face_count(&self) -> usize {
        self.inner.faces.len()
    }

    /// The faces as `faces --json` lists them.
    fn faces_json(&self) -> PyResult<String> {
        to_json(&self.inner.face_json())
    }

    /// The `plan --json` report.
    #[pyo3(signature = (mu, top, com, position, contacts, backend, inset, search="auto", finger_radius=0.0, optimize="epsilon", rank_by=None, cone_frame="face", time_limit=Some(3.0), approximate="auto", grasps=None, grasp_distance=DEFAULT_GRASP_DISTANCE))]
    #[allow(clippy::too_many_arguments)]
    fn plan_json(
        &self,
        py: Python<'_>,
        mu: f64,
        top: usize,
        com: Option<[f64; 3]>,
        position: &str,
        contacts: &str,
        backend: &str,
        inset: f64,
        search: &str,
        finger_radius: f64,
        optimize: &str,
        rank_by: Option<&str>,
        cone_frame: &str,
        time_limit: Option<f64>,
        approximate: &str,
        grasps: Option<usize>,
        grasp_distance: f64,
    ) -> PyResult<String> {
        let mut options = plan_options(mu, top, com, position, contacts, inset)?;
        options.budget = budget(time_limit)?;
        options.object.approximate = approximate_mode(approximate)?;
        options.search = match search {
            "auto" => SearchMode::Auto,
            "best-first" => SearchMode::BestFirst,
            "exhaustive" => SearchMode::Exhaustive,
            _ => {
                return Err(value_error(format!(
                    "unknown search {search:?}: expected auto, best-first or exhaustive"
                )))
            }
        };
        options.finger_radius = finger_radius;
        options.optimize = optimize.parse().map_err(value_error)?;
        options.cone_frame = cone_frame.parse().map_err(value_error)?;
        set_rank_and_grasps(&mut options, rank_by, grasps, grasp_distance)?;
        let object = self.inner.clone();
        detached(py, || {
            let object = (*object).clone().approximated(&options.object).map_err(plan_error)?;
            to_json(&plan_object(&object, options, backend)?)
        })
    }

    /// The `screen --json` summary (`mesh` is the object's name).
    #[pyo3(signature = (mu, backend, position, phase, top))]
    fn screen_json(
        &self,
        py: Python<'_>,
        mu: f64,
        backend: &str,
        position: &str,
        phase: &str,
        top: usize,
    ) -> PyResult<String> {
        let both = match phase {
            "both" => true,
            "orientation" => false,
            _ => {
                return Err(value_error(format!(
                    "unknown phase '{phase}' (expected orientation or both)"
                )))
            }
        };
        let options = plan_options(mu, top, None, position, "optimized", 0.05)?;
        let object = self.inner.clone();
        detached(py, || {
            let planner = Planner::new(&object, options).map_err(plan_error)?;
            let mut screen = Interruptible::new(backend, quadgrasp::combin::set_count(object.faces.len()))?;
            let out = planner.screen_stream(&mut screen, both, batch::VALID_BUDGET, &mut |_| {
                ControlFlow::Continue(())
            });
            let out = screen.finish(out)?;
            to_json(&batch::screen_record(&object.name, &planner, &out, top))
        })
    }

    /// The `evaluate` report of four contacts.
    #[pyo3(signature = (points, normals, forces, mu, com))]
    fn evaluate_json(
        &self,
        py: Python<'_>,
        points: Vec<[f64; 3]>,
        normals: Option<Vec<[f64; 3]>>,
        forces: Option<Vec<[f64; 3]>>,
        mu: f64,
        com: Option<[f64; 3]>,
    ) -> PyResult<String> {
        for (what, list) in [("normals", &normals), ("forces", &forces)] {
            if let Some(l) = list.as_ref().filter(|l| l.len() != points.len()) {
                return Err(value_error(format!("{} points but {} {what}", points.len(), l.len())));
            }
        }
        if points.len() != 4 {
            return Err(value_error(format!(
                "a four-finger grasp needs 4 contacts, got {}",
                points.len()
            )));
        }
        let contacts: Vec<ContactInput> = (0..4)
            .map(|k| ContactInput {
                point: points[k],
                normal: normals.as_ref().map(|n| n[k]),
                force: forces.as_ref().map(|f| f[k]),
            })
            .collect();
        // the check `parse_contacts` makes on the CLI's input
        for (k, c) in contacts.iter().enumerate() {
            let finite = |a: &[f64; 3]| a.iter().all(|x| x.is_finite());
            if !finite(&c.point) || !c.normal.as_ref().is_none_or(finite) || !c.force.as_ref().is_none_or(finite) {
                return Err(value_error(format!("contact {k}: coordinates must be finite numbers")));
            }
        }
        let options = PlanOptions {
            friction: Friction::new(mu).map_err(value_error)?,
            center_of_mass: com.map(Vec3::from),
            ..PlanOptions::default()
        };
        let object = self.inner.clone();
        detached(py, || {
            let planner = Planner::new(&object, options).map_err(plan_error)?;
            let report = quadgrasp::evaluate::evaluate(&planner, &contacts).map_err(value_error)?;
            to_json(&report)
        })
    }
}

/// Loads a mesh file (OBJ, STL, OFF, PLY); errors carry the CLI's message. `repair`: a surface that
/// is not one closed solid is taken as it stands (the CLI's `--repair`).
#[pyfunction]
#[pyo3(signature = (path, repair=false))]
fn load(py: Python<'_>, path: PathBuf, repair: bool) -> PyResult<NativeObject> {
    let options = ObjectOptions {
        repair,
        ..ObjectOptions::exact()
    };
    detached(py, || match Object::load_with(&path, &options) {
        Ok(o) => Ok(NativeObject { inner: Arc::new(o) }),
        Err(e) => {
            let message = format!("{}: {e}", path.display());
            Err(match e {
                PlanError::Mesh(MeshError::Unreadable { source, .. }) => match source.kind() {
                    std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
                    _ => PyOSError::new_err(message),
                },
                _ => PyValueError::new_err(message),
            })
        }
    })
}

/// An object from a vertex array (n, 3) and a triangle array (m, 3), validated like a file (`repair`:
/// as `load`'s).
#[pyfunction]
#[pyo3(signature = (vertices, triangles, name, repair=false))]
fn from_arrays(
    py: Python<'_>,
    vertices: PyReadonlyArray2<'_, f64>,
    triangles: PyReadonlyArray2<'_, i64>,
    name: String,
    repair: bool,
) -> PyResult<NativeObject> {
    let (v, t) = (vertices.as_array(), triangles.as_array());
    if v.ncols() != 3 {
        return Err(value_error(format!(
            "vertices must be an (n, 3) array, got shape {:?}",
            v.shape()
        )));
    }
    if t.ncols() != 3 {
        return Err(value_error(format!(
            "faces must be an (m, 3) array of vertex indices, got shape {:?}",
            t.shape()
        )));
    }
    let points: Vec<Vec3> = v.rows().into_iter().map(|r| Vec3::new(r[0], r[1], r[2])).collect();
    // a negative index is reported as such by `from_raw`
    let tris: Vec<[usize; 3]> = t
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]].map(|i| usize::try_from(i).unwrap_or(usize::MAX)))
        .collect();
    detached(py, || {
        let options = ObjectOptions {
            repair,
            ..ObjectOptions::exact()
        };
        let object = Object::from_raw_with(name, points, tris, &options).map_err(plan_error)?;
        Ok(NativeObject {
            inner: Arc::new(object),
        })
    })
}

/// One line of `quadgrasp plan --jsonl` for a mesh file, or for an object keyed by `key`: a failing
/// mesh gives its error line (the batch goes on); only bad option names raise.
#[pyfunction]
#[pyo3(signature = (key, path, object, mu, top, com, position, contacts, backend, inset, time_limit=Some(3.0), approximate="auto", repair=false, grasps=None, grasp_distance=DEFAULT_GRASP_DISTANCE, rank_by=None))]
#[allow(clippy::too_many_arguments)]
fn plan_record(
    py: Python<'_>,
    key: String,
    path: Option<PathBuf>,
    object: Option<PyRef<'_, NativeObject>>,
    mu: f64,
    top: usize,
    com: Option<[f64; 3]>,
    position: &str,
    contacts: &str,
    backend: &str,
    inset: f64,
    time_limit: Option<f64>,
    approximate: &str,
    repair: bool,
    grasps: Option<usize>,
    grasp_distance: f64,
    rank_by: Option<&str>,
) -> PyResult<String> {
    let mut options = plan_options(mu, top, com, position, contacts, inset)?;
    options.budget = budget(time_limit)?;
    options.object.approximate = approximate_mode(approximate)?;
    options.object.repair = repair;
    set_rank_and_grasps(&mut options, rank_by, grasps, grasp_distance)?;
    let object = object.map(|o| o.inner.clone());
    detached(py, || {
        let result = match (&path, &object) {
            (Some(p), None) => batch::plan_file(p, &options, backend).map_err(|e| e.to_string()),
            (None, Some(o)) => match (**o)
                .clone()
                .approximated(&options.object)
                .map_err(plan_error)
                .and_then(|o| plan_object(&o, options, backend))
            {
                Ok(r) => Ok(r),
                // Ctrl-C stops the batch; anything else is this object's error line
                Err(e) => Err(Python::attach(|py| {
                    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                        Err(e)
                    } else {
                        Ok(e.value(py).to_string())
                    }
                })?),
            },
            _ => return Err(value_error("give exactly one of path and object")),
        };
        to_line(&batch::plan_record(&key, result))
    })
}

/// Validates plan option names (what the CLI rejects before it starts a batch).
#[pyfunction]
fn check_plan_options(position: &str, contacts: &str) -> PyResult<()> {
    plan_options(0.36, 0, None, position, contacts, 0.05).map(|_| ())
}

/// The mesh files the CLI's batch mode reads for these arguments (files, folders, globs), as keys.
#[pyfunction]
fn expand_inputs(args: Vec<String>) -> PyResult<Vec<String>> {
    let paths = batch::expand_inputs(&args).map_err(value_error)?;
    Ok(paths.iter().map(|p| batch::key_of(p)).collect())
}

/// The error line of `plan --jsonl` for `key`.
#[pyfunction]
fn error_record(key: &str, message: &str) -> PyResult<String> {
    to_line(&ErrorRecord::new(PLAN_SCHEMA, key, message))
}

/// Whether `key` belongs to shard "I/N" (the CLI's `--shard`).
#[pyfunction]
fn shard_contains(key: &str, shard: &str) -> PyResult<bool> {
    let shard: batch::Shard = shard.parse().map_err(value_error)?;
    Ok(shard.contains(key))
}

#[pymodule]
mod _native {
    #[pymodule_export]
    use super::{
        check_plan_options, error_record, expand_inputs, from_arrays, load, plan_record, shard_contains, NativeObject,
    };
}
