//! The pipeline: object → orientation screen → position phase → ranking → contacts → verification,
//! as a library call returning the typed [`PlanReport`].

use crate::combin::set_count;
use crate::contacts::{classify_lines, grasps_for_set};
use crate::core::tolerance::{CONTACT_SURFACE_TOLERANCE, REL_MARGIN, ROUNDOFF_SNAP};
use crate::core::{BadFriction, ConeFrame, ContactRule, FaceSet, Friction, GraspType, Optimize, WrenchFrame};
use crate::faces::{Face, FaceError};
use crate::geom::{from_array, to_array, Vec3};
use crate::mesh::MeshError;
use crate::metrics::{grasp_metrics, ContactPoint, MetricKey};
use crate::optimize::{optimize_contacts, OptimizedContacts, SearchOptions};
use crate::orientation::{force_directions, ForceDirections};
use crate::position::{PositionSolver, SetGeometry};
use crate::quality::{qualities, set_shape, Quality, SetShape, TripleHulls};
pub use crate::quality::{quality_key, ValidSet};

mod certify;
mod many;
mod object;
mod options;
mod polygon;

use crate::report::{
    ContactJson, Counts, FaceSetJson, GraspJson, MetricsJson, OptimumReport, OptimumSet, PlanReport, Timings,
    OPTIMUM_CONVENTIONS, OPTIMUM_SCHEMA, PLAN_SCHEMA,
};
use crate::screen::{OrientationScreen, ScreenError};
use crate::verify::verify_grasp;
pub use many::{grasp_distance, least_distance, smaller_is_better, GraspRank, ManyGrasps, DEFAULT_GRASP_DISTANCE};
pub use object::{Approximate, Object, ObjectApproximation, ObjectOptions, ObjectRepair, APPROXIMATE_ABOVE};
pub use options::{PlanOptions, SearchMode, AUTO_EXHAUSTIVE_SETS};
use polygon::polygon_centroid;
pub use polygon::shrink_polygon;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The fewest faces a retry on coarser approximate faces goes down to (`Planner::plan`).
const MIN_COARSER_FACES: usize = 12;

/// Why an object could not be loaded or planned on.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The mesh file could not be read or failed validation.
    #[error("{0}")]
    Mesh(#[from] MeshError),
    /// The file's surface is not one closed solid (a hole, crossing triangles, ...): refused unless
    /// `ObjectOptions::repair` asks to plan on it as it stands.
    #[error("{0} (--repair plans on it as it stands)")]
    NeedsRepair(MeshError),
    /// The search's budget ended before Q's normalisers were known, so no set was ranked.
    #[error(
        "the search's budget of {0} s ended before any set was ranked: raise it (--budget SECONDS) or search \
         without one (--exact)"
    )]
    NothingRanked(f64),
    /// Splitting the mesh into planar convex faces failed.
    #[error("{0}")]
    Faces(#[from] FaceError),
    /// The orientation screen backend failed.
    #[error("{0}")]
    Screen(#[from] ScreenError),
    /// The friction coefficient μ is out of range.
    #[error(transparent)]
    BadFriction(#[from] BadFriction),
    /// `inset` is outside [0, 1).
    #[error("--inset must be in [0, 1), got {0}")]
    BadInset(f64),
    /// The centre of mass has a non-finite coordinate.
    #[error("center of mass must be finite, got {0:?}")]
    BadCenterOfMass([f64; 3]),
    /// Fewer than four planar faces: no four-finger grasp exists.
    #[error("the object has {0} planar faces; a four-finger grasp needs at least 4")]
    TooFewFaces(usize),
    /// Stopped by the stop flag (Ctrl-C) before finishing.
    #[error("interrupted")]
    Interrupted,
    /// `top` is 0.
    #[error("--top must be at least 1")]
    NoSetsAsked,
    /// `finger_radius` is negative or not finite.
    #[error("--finger-radius must be a finite number >= 0, got {0}")]
    BadFingerRadius(f64),
    /// `grasps` asks for no grasp or has a bad distance.
    #[error("{0}")]
    BadGrasps(String),
}

/// The outcome of the screening phases.
#[derive(Clone, Debug)]
pub struct ScreenOutcome {
    /// How many sets each phase examined and passed.
    pub counts: Counts,
    /// The valid sets, in ascending order; `None` when more of them passed than the memory budget
    /// allowed to keep (see [`Planner::screen_stream`]).
    pub valid: Option<Vec<ValidSet>>,
    /// Whether the position phase ran (`counts.position` is 0 otherwise).
    pub position_ran: bool,
    /// The sink stopped the screen early (Ctrl-C): counts cover only what was examined.
    pub interrupted: bool,
    /// Face sets the orientation phase examined.
    pub examined: u64,
    /// Name of the orientation screen backend that ran.
    pub backend: String,
    /// Wall time of the orientation phase, in milliseconds.
    pub orientation_ms: f64,
    /// Wall time of the position phase, in milliseconds.
    pub position_ms: f64,
}

/// Receives each chunk of orientation survivors with their position verdicts (always `false` when the
/// position phase does not run), ascending; `Break` stops the screen.
pub type SurvivorSink<'a> = dyn FnMut(&[(FaceSet, bool)]) -> ControlFlow<()> + 'a;

/// The per-object context shared by the phases.
pub struct Planner<'a> {
    /// The object being planned on.
    pub object: &'a Object,
    /// The options, as validated by `new`.
    pub options: PlanOptions,
    /// `options.friction`, at hand for the stages (the search reads it as a field).
    pub friction: Friction,
    /// Centre of mass and torque scale r_max the wrenches are expressed in.
    pub frame: WrenchFrame,
    /// Inset face polygons in scaled coordinates (x − c_m)/r_max.
    scaled: Vec<Vec<Vec3>>,
    normals: Vec<Vec3>,
    /// t₁ of each face's linearised cones (`options.cone_frame`).
    tangents: Vec<Vec3>,
    /// Stop flag and progress display of a best-first search.
    control: crate::search::Control<'a>,
}

impl<'a> Planner<'a> {
    /// Validates `options` against `object` and prepares the scaled face polygons.
    pub fn new(object: &'a Object, options: PlanOptions) -> Result<Planner<'a>, PlanError> {
        let friction = options.friction;
        if !(options.inset >= 0.0 && options.inset < 1.0) {
            return Err(PlanError::BadInset(options.inset));
        }
        if object.faces.len() < 4 {
            return Err(PlanError::TooFewFaces(object.faces.len()));
        }
        let com = options.center_of_mass.unwrap_or(object.mass.center_of_mass);
        if !com.iter().all(|x| x.is_finite()) {
            return Err(PlanError::BadCenterOfMass(to_array(&com)));
        }
        let r_max = object
            .mesh
            .vertices
            .iter()
            .map(|v| (v - com).norm())
            .fold(0.0, f64::max);
        let frame = WrenchFrame {
            center_of_mass: com,
            torque_scale: r_max,
        };
        if options.top == 0 {
            return Err(PlanError::NoSetsAsked);
        }
        if !(options.finger_radius >= 0.0 && options.finger_radius.is_finite()) {
            return Err(PlanError::BadFingerRadius(options.finger_radius));
        }
        // Contact polygons: each face shrunk by the finger radius (empty: the face takes no part),
        // then about its centroid by the inset.
        let scaled = object
            .faces
            .iter()
            .map(|f| {
                let (polygon, centroid) = if options.finger_radius > 0.0 {
                    let p = shrink_polygon(&f.vertices, &f.normal, options.finger_radius);
                    let c = polygon_centroid(&p);
                    (p, c)
                } else {
                    (f.vertices.clone(), f.centroid)
                };
                polygon
                    .iter()
                    .map(|v| ((centroid + (v - centroid) * (1.0 - options.inset)) - com) / r_max)
                    .collect()
            })
            .collect();
        let normals = object.faces.iter().map(|f| f.normal).collect();
        let tangents = object
            .faces
            .iter()
            .map(|f| match options.cone_frame {
                ConeFrame::Face => f.cone_tangent(),
                ConeFrame::World => crate::geom::tangent_basis(&f.normal).0,
            })
            .collect();
        Ok(Planner {
            object,
            options,
            friction,
            frame,
            scaled,
            normals,
            tangents,
            control: Default::default(),
        })
    }

    /// Lets `stop` end a best-first search early ([`PlanError::Interrupted`]).
    pub fn with_stop(mut self, stop: &'a AtomicBool) -> Self {
        self.control.stop = Some(stop);
        self
    }

    /// Reports the progress of a best-first search to `progress` (a few times a second at most).
    pub fn with_progress(mut self, progress: &'a (dyn Fn(&crate::search::Status) + Sync)) -> Self {
        self.control.progress = Some(progress);
        self
    }

    fn geometry(&self, set: &FaceSet, d: &ForceDirections) -> SetGeometry<'_> {
        SetGeometry {
            polygons: set.map(|i| &self.scaled[i as usize][..]),
            forces: d.forces,
            magnitudes: d.magnitudes,
        }
    }

    /// Lengths below this (relative to the object's size) are rounding: it sets the d_c grid of q1.
    pub(crate) fn length_tolerance(&self) -> f64 {
        REL_MARGIN * self.object.mass.bbox_diagonal
    }

    /// Faces whose contact polygon is empty (narrower than the finger): no set with one is valid.
    pub fn faces_too_small(&self) -> usize {
        self.scaled.iter().filter(|p| p.is_empty()).count()
    }

    /// Position phase of one orientation survivor: its force directions if it passes.
    pub(crate) fn position_of(&self, solver: &mut PositionSolver, set: &FaceSet) -> Option<ForceDirections> {
        self.position_gated(solver, set, |_| true)
    }

    /// [`Self::position_of`], where a set whose force directions `gate` refuses goes no further (no LP).
    pub(crate) fn position_gated(
        &self,
        solver: &mut PositionSolver,
        set: &FaceSet,
        gate: impl FnOnce(&ForceDirections) -> bool,
    ) -> Option<ForceDirections> {
        if set.iter().any(|&i| self.scaled[i as usize].is_empty()) {
            return None;
        }
        let directions = self.set_force_directions(set).filter(gate)?;
        solver
            .admits(&self.geometry(set, &directions), self.options.position)
            .then_some(directions)
    }

    /// The §4.1 construction for `set`, made in the axes of its first face's cones (t₁, t₂, n) with
    /// rounding-level components zeroed: where the normals are parallel or coplanar, the directions the
    /// auxiliary *n_i are raised along are picked by an SVD, which would pick them from the rounding of
    /// the pose; here it sees the same numbers in every pose, so the directions move with the object.
    fn set_force_directions(&self, set: &FaceSet) -> Option<ForceDirections> {
        let first = &self.object.faces[set[0] as usize];
        let (t1, n0) = (first.cone_tangent(), first.normal);
        let r = nalgebra::Matrix3::from_rows(&[t1.transpose(), n0.cross(&t1).transpose(), n0.transpose()]);
        let own = |i: &u32| (r * self.normals[*i as usize]).map(|x| if x.abs() < ROUNDOFF_SNAP { 0.0 } else { x });
        let d = force_directions(&set.map(|i| own(&i)), &self.friction)?;
        let back = |v: Vec3| r.transpose() * v;
        Some(ForceDirections {
            star: d.star.map(back),
            forces: d.forces.map(back),
            ..d
        })
    }

    /// A passing set with the quality ingredients that ranking needs.
    fn valid_set(&self, hulls: &mut TripleHulls, set: &FaceSet, directions: ForceDirections) -> ValidSet {
        let faces = set.map(|i| &self.object.faces[i as usize].vertices[..]);
        ValidSet {
            faces: *set,
            directions,
            shape: set_shape(hulls.faces_hull(*set, faces), &directions.forces),
        }
    }

    /// Runs both phases and keeps every valid set (what ranking needs).
    pub fn screen(&self, screen: &mut dyn OrientationScreen) -> Result<ScreenOutcome, PlanError> {
        self.screen_stream(screen, true, usize::MAX, &mut |_| ControlFlow::Continue(()))
    }

    /// Streams the screen: the position phase (if `position_phase`) runs on all cores chunk by chunk as
    /// the orientation screen produces survivors, each chunk then goes to `sink`, and at most
    /// `valid_budget` valid sets are kept (memory stays bounded on large meshes: beyond the budget
    /// they are counted, not kept).
    pub fn screen_stream(
        &self,
        screen: &mut dyn OrientationScreen,
        position_phase: bool,
        valid_budget: usize,
        sink: &mut SurvivorSink<'_>,
    ) -> Result<ScreenOutcome, PlanError> {
        let t = Instant::now();
        let mut valid: Option<Vec<ValidSet>> = Some(Vec::new());
        let mut position_count = 0u64;
        let mut position_ms = 0.0;
        let mut interrupted = false;
        let mut tagged: Vec<(FaceSet, bool)> = Vec::new();
        // reused: a fresh buffer of a few MB per sub-chunk costs its page faults every time
        let mut results: Vec<Option<Option<ValidSet>>> = Vec::new();
        // The sink sees sub-chunks, so a stop request (Ctrl-C) takes effect within a fraction of a second.
        const SUB_CHUNK: usize = 8192;
        let stats = screen.screen(&self.normals, &self.friction, &mut |chunk: &[FaceSet]| {
            for part in chunk.chunks(SUB_CHUNK) {
                let tp = Instant::now();
                tagged.clear();
                if position_phase {
                    // quality ingredients only while the sets are still being kept for ranking
                    let keeping = valid.is_some();
                    part.par_iter()
                        .map_init(
                            || (PositionSolver::new(), TripleHulls::default()),
                            |(solver, hulls), set| {
                                self.position_of(solver, set)
                                    .map(|d| keeping.then(|| self.valid_set(hulls, set, d)))
                            },
                        )
                        .collect_into_vec(&mut results);
                    for (set, r) in part.iter().zip(results.drain(..)) {
                        tagged.push((*set, r.is_some()));
                        if let Some(v) = r {
                            position_count += 1;
                            if let (Some(keep), Some(v)) = (valid.as_mut(), v) {
                                if keep.len() < valid_budget {
                                    keep.push(v);
                                } else {
                                    valid = None;
                                }
                            }
                        }
                    }
                } else {
                    tagged.extend(part.iter().map(|s| (*s, false)));
                }
                position_ms += ms(tp);
                if sink(&tagged).is_break() {
                    interrupted = true;
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        })?;
        let total_ms = ms(t);
        let counts = Counts {
            faces: self.object.faces.len(),
            sets: set_count(self.object.faces.len()),
            orientation: Some(stats.survivors),
            position: Some(position_count),
            search: None,
        };
        Ok(ScreenOutcome {
            counts,
            valid,
            position_ran: position_phase,
            interrupted,
            examined: stats.examined,
            backend: screen.name(),
            orientation_ms: total_ms - position_ms,
            position_ms,
        })
    }

    /// The `top` best valid sets of a screen, as the report lists them (empty if they were not kept).
    pub fn best_sets(&self, outcome: &ScreenOutcome, top: usize) -> Vec<FaceSetJson> {
        let Some(valid) = &outcome.valid else { return Vec::new() };
        let order = rank(valid, &self.frame.center_of_mass, self.length_tolerance(), top);
        let ranked: Vec<(&ValidSet, &Quality)> = order.iter().map(|(idx, q)| (&valid[*idx], q)).collect();
        self.face_set_jsons(&ranked)
    }

    /// The report's entries of ranked sets, best first: the classes each admits come from a few LPs per
    /// set, so the sets run in parallel.
    fn face_set_jsons(&self, ranked: &[(&ValidSet, &Quality)]) -> Vec<FaceSetJson> {
        ranked
            .par_iter()
            .enumerate()
            .map_init(PositionSolver::new, |solver, (r, (v, q))| {
                let types = solver.admitted_types(&self.geometry(&v.faces, &v.directions), self.options.position);
                self.face_set_json(r + 1, v, q, types)
            })
            .collect()
    }

    /// The paper's Table 2 reference (`quadgrasp optimum`): on each of `sets` (face ids), the best ε_L1
    /// over `points`⁴ lattice combinations (`metrics::brute_force_optimum`), `progress` advanced by each.
    ///
    /// ```
    /// use quadgrasp::{Object, PlanOptions, Planner};
    ///
    /// let object = Object::load(std::path::Path::new("examples/meshes/tetrahedron.obj"))?;
    /// let planner = Planner::new(&object, PlanOptions::default())?;
    /// let report = planner.optimum(&[[0, 1, 2, 3]], 2, None);
    /// assert_eq!((report.schema, report.points, report.sets.len()), ("quadgrasp.optimum/1", 2, 1));
    /// assert!(report.sets[0].optimum_eps4 > 0.0); // the tetrahedron's one set is force closure
    /// # Ok::<(), quadgrasp::PlanError>(())
    /// ```
    pub fn optimum(
        &self,
        sets: &[[usize; 4]],
        points: usize,
        progress: Option<&indicatif::ProgressBar>,
    ) -> OptimumReport {
        let sets = sets
            .iter()
            .map(|ids| {
                let polygons = self.lattice_faces(*ids);
                let t = Instant::now();
                let (eps, best) = crate::metrics::brute_force_optimum(
                    &polygons,
                    points,
                    self.options.friction.mu,
                    &self.frame,
                    progress,
                );
                OptimumSet {
                    faces: *ids,
                    optimum_eps4: eps,
                    points: best.map(|p| to_array(&p)),
                    ms: ms(t),
                }
            })
            .collect();
        OptimumReport {
            schema: OPTIMUM_SCHEMA,
            mesh: self.object.name.clone(),
            mu: self.options.friction.mu,
            points,
            conventions: OPTIMUM_CONVENTIONS,
            sets,
        }
    }

    /// The full plan: the best sets (by [`SearchMode`]), contacts on the best set, verification of
    /// every grasp. On approximate faces, a budget that ends before any set is ranked is tried again
    /// on half as many faces (down to 12), each try with the whole budget.
    pub fn plan(&self, screen: &mut dyn OrientationScreen) -> Result<PlanReport, PlanError> {
        match self.plan_once(screen) {
            Err(PlanError::NothingRanked(budget)) if self.object.faces.len() > 2 * MIN_COARSER_FACES => {
                match self.object.coarser()? {
                    Some(coarser) => Planner {
                        control: self.control,
                        ..Planner::new(&coarser, self.options.clone())?
                    }
                    .plan(screen),
                    None => Err(PlanError::NothingRanked(budget)),
                }
            }
            other => other,
        }
    }

    /// [`Self::plan`] without the retry on coarser faces.
    fn plan_once(&self, screen: &mut dyn OrientationScreen) -> Result<PlanReport, PlanError> {
        if let Some(many) = &self.options.grasps {
            return self.plan_many(screen, many);
        }
        let t_total = Instant::now();
        let top = self.options.top;
        let search = self.options.search.resolve(self.object.faces.len());
        let (ranked, counts, backend, timings) = match search {
            SearchMode::Exhaustive => {
                let outcome = self.screen(screen)?;
                let valid = outcome.valid.unwrap_or_default();
                let t = Instant::now();
                let order = rank(&valid, &self.frame.center_of_mass, self.length_tolerance(), top);
                let ranked: Vec<(ValidSet, Quality)> =
                    order.into_iter().map(|(idx, q)| (valid[idx].clone(), q)).collect();
                let timings = Timings {
                    orientation: outcome.orientation_ms,
                    position: outcome.position_ms,
                    ranking: ms(t),
                    ..Timings::default()
                };
                (ranked, outcome.counts, outcome.backend, timings)
            }
            SearchMode::BestFirst | SearchMode::Auto => {
                let t = Instant::now();
                let mut ctl = self.control;
                ctl.deadline = self
                    .options
                    .budget
                    .map(|b| t_total + std::time::Duration::from_secs_f64(b));
                #[cfg(feature = "gpu")]
                {
                    ctl.gpu = screen.device();
                }
                let outcome = crate::search::best_sets(self, top, &ctl).map_err(|_| PlanError::Interrupted)?;
                if !outcome.counts.exact && outcome.counts.upper_bound.is_none() {
                    return Err(PlanError::NothingRanked(self.options.budget.unwrap_or(0.0)));
                }
                let n = self.object.faces.len();
                let counts = Counts {
                    faces: n,
                    sets: set_count(n),
                    orientation: None,
                    position: None,
                    search: Some(outcome.counts),
                };
                let timings = Timings {
                    search: Some(ms(t)),
                    ..Timings::default()
                };
                (outcome.ranked, counts, outcome.backend, timings)
            }
        };

        let t = Instant::now();
        let face_sets = self.face_set_jsons(&ranked.iter().map(|(v, q)| (v, q)).collect::<Vec<_>>());
        let (grasps, approximation) = match &self.object.approximation {
            None => (
                ranked
                    .first()
                    .map(|(best, _)| self.set_grasps(best, 1))
                    .unwrap_or_default(),
                None,
            ),
            Some(a) => {
                let grasps = self.certified_grasps(&ranked, &a.surface);
                let json = a.json(self.object.faces.len(), self.object.mass.bbox_diagonal, &grasps);
                (grasps.into_iter().flat_map(|(_, c)| c).collect(), Some(json))
            }
        };
        let grasps = match self.options.rank_by {
            Some(key) => rank_grasps_by(grasps, key),
            None => grasps,
        };
        let contacts_ms = ms(t);

        let com = self.frame.center_of_mass;
        Ok(PlanReport {
            schema: PLAN_SCHEMA.to_string(),
            mesh: self.object.name.clone(),
            mu: self.options.friction.mu,
            center_of_mass: to_array(&com),
            torque_scale: self.frame.torque_scale,
            backend,
            position_mode: self.options.position.name().to_string(),
            cone_frame: self.options.cone_frame.name().to_string(),
            optimize: self.options.optimize.name().to_string(),
            approximation,
            repair: self
                .object
                .repair
                .as_ref()
                .map(|r| r.json(self.object.mass.bbox_diagonal)),
            faces: self.object.face_json(),
            search: search.name().to_string(),
            finger_radius: self.options.finger_radius,
            counts,
            timings_ms: Timings {
                load: self.object.load_ms,
                faces: self.object.faces_ms,
                contacts: contacts_ms,
                backend: 0.0,
                total: self.object.load_ms + self.object.faces_ms + ms(t_total),
                ..timings
            },
            face_sets,
            grasps,
            distinct: None,
        })
    }

    /// The grasps of the listed set `v` (rank `rank`): one per class it admits by the paper's rule, and
    /// the optimised one as the options say; verified and scored.
    fn set_grasps(&self, v: &ValidSet, rank: usize) -> Vec<GraspJson> {
        let mut paper = self.unscored_grasps_on(&mut PositionSolver::new(), v, rank);
        match self.options.contacts {
            ContactRule::Paper => {
                self.score(&mut paper);
                paper
            }
            ContactRule::Optimized if self.options.optimize == Optimize::Capacity => {
                self.score(&mut paper);
                let optimized = self.capacity_grasp(v, rank, &paper);
                optimized.into_iter().chain(paper).collect()
            }
            // the paper grasps' metrics (they dominate the contact step) beside the search, which
            // needs only their contacts
            ContactRule::Optimized => {
                let seeds = paper.clone();
                let (optimized, ()) = rayon::join(
                    || {
                        let mut g: Vec<GraspJson> = self
                            .optimized_contacts(v, &seeds)
                            .map(|opt| self.optimized_json(v, rank, &opt))
                            .into_iter()
                            .collect();
                        self.score(&mut g);
                        g
                    },
                    || self.score(&mut paper),
                );
                optimized.into_iter().chain(paper).collect()
            }
        }
    }

    /// On approximate faces: the grasps of the listed sets, best first, each set's grasps certified
    /// on `surface` (`certify`), until a set has a certified grasp; per set tried, the grasps built
    /// and those certified.
    fn certified_grasps(
        &self,
        ranked: &[(ValidSet, Quality)],
        surface: &crate::mesh::SurfaceIndex,
    ) -> Vec<(usize, Vec<GraspJson>)> {
        let mut tried = Vec::new();
        for (i, (v, _)) in ranked.iter().enumerate() {
            let built = self.set_grasps(v, i + 1);
            let certified: Vec<GraspJson> = built.par_iter().filter_map(|g| self.certified(g, surface)).collect();
            let done = !certified.is_empty();
            tried.push((built.len(), certified));
            if done {
                break;
            }
        }
        tried
    }

    fn face_set_json(&self, rank: usize, v: &ValidSet, q: &Quality, types: Vec<GraspType>) -> FaceSetJson {
        FaceSetJson {
            rank,
            faces: v.faces.map(|i| i as usize),
            quality: q.q,
            q1: q.q1,
            q2: q.q2,
            q3: q.q3,
            types,
            force_directions: v.directions.forces.map(|f| to_array(&f)),
        }
    }

    /// One verified grasp of every class the set admits.
    pub fn grasps_on(&self, solver: &mut PositionSolver, v: &ValidSet, face_set_rank: usize) -> Vec<GraspJson> {
        let mut grasps = self.unscored_grasps_on(solver, v, face_set_rank);
        self.score(&mut grasps);
        grasps
    }

    /// [`Self::grasps_on`] without the metrics.
    fn unscored_grasps_on(&self, solver: &mut PositionSolver, v: &ValidSet, face_set_rank: usize) -> Vec<GraspJson> {
        let g = self.geometry(&v.faces, &v.directions);
        grasps_for_set(solver, &g, self.options.position)
            .into_par_iter()
            .map(|points| self.grasp_json(v, face_set_rank, &points, &v.directions.forces, ContactRule::Paper))
            .collect()
    }

    /// Fills in the metrics of `grasps` (from their contacts), all grasps in parallel.
    fn score(&self, grasps: &mut [GraspJson]) {
        grasps.par_iter_mut().for_each(|g| {
            let contacts: Vec<ContactPoint> = g.contacts.iter().map(|c| self.contact_of(c)).collect();
            let directions: [Vec3; 4] = std::array::from_fn(|k| from_array(g.contacts[k].force).normalize());
            let forces = crate::verify::planned_forces(&directions);
            g.metrics = Some(self.metrics_of(&contacts, forces.as_ref().map(|f| &f[..])));
        });
    }

    /// The grasp on `v` whose contacts maximise ε_L1 (m = 4) on the inset faces, forces free inside
    /// their cones (`optimize`), seeded with the paper-rule grasps; verified like every other.
    /// `None` when the search finds no force-closure contacts.
    pub fn optimized_grasp(&self, v: &ValidSet, face_set_rank: usize, paper: &[GraspJson]) -> Option<GraspJson> {
        let best = self.optimized_contacts(v, paper)?;
        Some(self.scored(self.optimized_json(v, face_set_rank, &best)))
    }

    /// `g` with its metrics.
    fn scored(&self, g: GraspJson) -> GraspJson {
        let mut g = [g];
        self.score(&mut g);
        let [g] = g;
        g
    }

    /// The contacts of `grasps` in scaled coordinates: the seeds of the contact searches.
    fn scaled_seeds(&self, grasps: &[GraspJson]) -> Vec<[Vec3; 4]> {
        let (com, r) = (self.frame.center_of_mass, self.frame.torque_scale);
        grasps
            .iter()
            .map(|g| std::array::from_fn(|k| (from_array(g.contacts[k].point) - com) / r))
            .collect()
    }

    /// The grasp on `v` that maximises the squeeze capacity min(capacity_force, capacity_torque)
    /// (`optimize::capacity`), seeded with the scored paper-rule grasps `paper`. The reported capacity
    /// decides: where the search's grasp, once placed on the surface and verified, holds less than a
    /// paper-rule grasp, that grasp (its contacts and forces) is the answer, so the optimised grasp holds
    /// at least as much as every paper-rule grasp of its set. `None` when none has positive capacity.
    pub fn capacity_grasp(&self, v: &ValidSet, face_set_rank: usize, paper: &[GraspJson]) -> Option<GraspJson> {
        let capacity = |g: &GraspJson| {
            let m = g.metrics.as_ref()?;
            Some(m.capacity_force?.min(m.capacity_torque?))
        };
        let seeds = self.scaled_seeds(paper);
        let searched = crate::optimize::capacity::optimize_capacity(
            v.faces.map(|i| &self.scaled[i as usize][..]),
            &v.faces.map(|i| self.normals[i as usize]),
            &v.faces.map(|i| self.tangents[i as usize]),
            self.options.friction.mu,
            &WrenchFrame::unit(),
            &seeds,
        )
        .map(|c| self.scored(self.grasp_json(v, face_set_rank, &c.points, &c.forces, ContactRule::Optimized)));
        let best_paper = paper
            .iter()
            .filter(|g| capacity(g).is_some_and(|c| c > 0.0))
            .reduce(|a, b| if capacity(b) > capacity(a) { b } else { a })
            .map(|g| GraspJson {
                rule: ContactRule::Optimized,
                face_set_rank,
                ..g.clone()
            });
        match (searched, best_paper) {
            (Some(s), Some(p)) if capacity(&p) > capacity(&s) => Some(p),
            (Some(s), _) if capacity(&s).is_some_and(|c| c > 0.0) => Some(s),
            (_, p) => p,
        }
    }

    /// The verified grasp of a search result, without its metrics.
    fn optimized_json(&self, v: &ValidSet, face_set_rank: usize, best: &OptimizedContacts) -> GraspJson {
        self.grasp_json(v, face_set_rank, &best.points, &best.forces, ContactRule::Optimized)
    }

    /// The ε_L1-optimising search behind [`Self::optimized_grasp`] (contacts in scaled coordinates).
    pub fn optimized_contacts(&self, v: &ValidSet, paper: &[GraspJson]) -> Option<OptimizedContacts> {
        let seeds = self.scaled_seeds(paper);
        let normals = v.faces.map(|i| self.normals[i as usize]);
        let tangents = v.faces.map(|i| self.tangents[i as usize]);
        let polygons = v.faces.map(|i| &self.scaled[i as usize][..]);
        optimize_contacts(
            polygons,
            &normals,
            &tangents,
            self.options.friction.mu,
            &WrenchFrame::unit(),
            &seeds,
            &SearchOptions::default(),
        )
    }

    /// A grasp on `v` from contacts in scaled coordinates and unit force directions, verified; its
    /// metrics are left to [`Self::score`].
    fn grasp_json(
        &self,
        v: &ValidSet,
        face_set_rank: usize,
        scaled: &[Vec3; 4],
        forces: &[Vec3; 4],
        rule: ContactRule,
    ) -> GraspJson {
        let (com, r) = (self.frame.center_of_mass, self.frame.torque_scale);
        let normals = v.faces.map(|i| self.object.faces[i as usize].normal);
        // on the real triangles, not just on the merged face polygon
        let keep = CONTACT_SURFACE_TOLERANCE * self.object.mass.bbox_diagonal;
        let points: [Vec3; 4] = std::array::from_fn(|k| {
            self.object
                .mesh
                .snap_to_surface(&(com + scaled[k] * r), &normals[k], &forces[k], keep)
        });
        let tangents = v.faces.map(|i| self.tangents[i as usize]);
        let check = verify_grasp(&points, &normals, &tangents, forces, &self.friction, &self.frame);
        // the class is what the lines actually form, not what the construction aimed at
        let grasp_type = classify_lines(scaled, forces);
        GraspJson {
            face_set_rank,
            grasp_type,
            rule,
            faces: v.faces.map(|i| i as usize),
            contacts: (0..4)
                .map(|k| ContactJson {
                    face: v.faces[k] as usize,
                    point: to_array(&points[k]),
                    normal: to_array(&normals[k]),
                    force: to_array(&forces[k]),
                    triangle: None,
                })
                .collect(),
            magnitudes: check.magnitudes,
            equilibrium_residual: check.equilibrium_residual,
            force_closure: check.force_closure,
            metrics: None,
            regions: None,
            regions_certificate: None,
        }
    }
}

impl Planner<'_> {
    /// The standard metrics of a grasp (docs/method.md §3 conventions), as the report records them.
    /// `forces`: the planned contact forces (magnitude × direction), where the grasp has them.
    pub fn metrics_of(&self, contacts: &[ContactPoint], forces: Option<&[Vec3]>) -> MetricsJson {
        MetricsJson::from(&grasp_metrics(contacts, forces, self.options.friction.mu, &self.frame))
    }

    /// Faces `ids` as the brute-force optimum reads them: polygon, inward normal, cone tangent.
    pub fn lattice_faces(&self, ids: [usize; 4]) -> [(Vec<Vec3>, Vec3, Vec3); 4] {
        ids.map(|i| (self.object.faces[i].vertices.clone(), self.normals[i], self.tangents[i]))
    }

    /// The contact a report's contact stands for: on the file's triangle it was certified on, where it
    /// has one (approximate faces), else on its face.
    pub fn contact_of(&self, c: &ContactJson) -> ContactPoint {
        match (c.triangle, &self.object.approximation) {
            (Some(t), Some(a)) => self
                .triangle_contact(&a.surface, t, from_array(c.point))
                .unwrap_or_else(|| self.contact(c.face, from_array(c.point))),
            _ => self.contact(c.face, from_array(c.point)),
        }
    }

    /// The contact at `point` (object coordinates) on face `face`, its cone turned as the options say.
    pub fn contact(&self, face: usize, point: Vec3) -> ContactPoint {
        ContactPoint::new(point, self.normals[face], self.tangents[face])
    }
}

/// `grasps` ordered by metric `key`, most robust first (largest first; smallest first for `min_mu`
/// and `friction_ratio`); a grasp without a value goes last, ties keep their order.
pub fn rank_grasps_by(mut grasps: Vec<GraspJson>, key: MetricKey) -> Vec<GraspJson> {
    // the friction a grasp needs or uses: less is more robust, as `plan --grasps` ranks it
    let sign = if smaller_is_better(key) { -1.0 } else { 1.0 };
    let value = |g: &GraspJson| {
        g.metrics
            .as_ref()
            .and_then(|m| m.get(key))
            .map_or(f64::NEG_INFINITY, |v| sign * v)
    };
    grasps.sort_by(|a, b| value(b).total_cmp(&value(a)));
    grasps
}

impl crate::search::SearchInput for Planner<'_> {
    fn faces(&self) -> &[Face] {
        &self.object.faces
    }
    fn normals(&self) -> &[Vec3] {
        &self.normals
    }
    fn friction(&self) -> &Friction {
        &self.friction
    }
    fn center_of_mass(&self) -> Vec3 {
        self.frame.center_of_mass
    }
    fn bbox_diagonal(&self) -> f64 {
        self.object.mass.bbox_diagonal
    }
    fn length_tolerance(&self) -> f64 {
        Planner::length_tolerance(self)
    }
    fn position_gated(
        &self,
        solver: &mut PositionSolver,
        set: &FaceSet,
        gate: &mut dyn FnMut(&ForceDirections) -> bool,
    ) -> Option<ForceDirections> {
        Planner::position_gated(self, solver, set, gate)
    }
}

/// The `top` best valid sets, best first: by Q descending, ties by face ids ascending (deterministic).
/// Q is compared on a 1e-9 grid so that rounding noise (which differs between a mesh and its moved
/// copy) cannot reorder sets whose quality is equal. The order is total, so the `top` are the first
/// `top` of the whole order; they are selected in linear time and only they are sorted.
pub fn rank(valid: &[ValidSet], com: &Vec3, length_tol: f64, top: usize) -> Vec<(usize, Quality)> {
    let shapes: Vec<SetShape> = valid.iter().map(|v| v.shape).collect();
    let q = qualities(&shapes, com, length_tol);
    let mut order: Vec<(i64, usize, Quality)> = q
        .into_iter()
        .enumerate()
        .map(|(i, q)| (quality_key(q.q), i, q))
        .collect();
    let best_first = |a: &(i64, usize, Quality), b: &(i64, usize, Quality)| {
        b.0.cmp(&a.0).then_with(|| valid[a.1].faces.cmp(&valid[b.1].faces))
    };
    crate::core::select::keep_first(&mut order, top, best_first);
    order.into_iter().map(|(_, i, q)| (i, q)).collect()
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
