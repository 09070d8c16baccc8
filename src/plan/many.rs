//! Many distinct grasps per object (`plan --grasps K`): the paper-rule and optimised grasps of as many
//! of the best face sets as K needs, each verified, ranked by a robustness metric (most robust first),
//! with near-duplicates removed (two grasps are one when each contact of the one lies within a distance
//! of a contact of the other, matched one to one).
//!
//! The sets come from the plan's own search, asked for K sets first (a set gives two to four grasps;
//! the search's time grows slowly with the sets asked for), then for more (doubling) until K distinct grasps
//! are found, every valid set was taken, or the set cap is reached; the grasps of a set are built once.
//! Candidates are ranked by the one metric first (computed as the report computes it), thinned greedily
//! in that order, cut to K, and only the K kept get every metric.

use super::{PlanError, PlanOptions, Planner};
use crate::core::{ContactRule, FaceSet, Optimize, WrenchFrame};
use crate::geom::{from_array, Vec3};
use crate::metrics::{in_own_frame, MetricInput, MetricKey, METRICS};
use crate::position::PositionSolver;
use crate::quality::TripleHulls;
use crate::report::{DistinctJson, FaceSetJson, GraspJson, PlanReport};
use crate::screen::OrientationScreen;
use rayon::prelude::*;
use std::time::Instant;

/// Default distance below which two grasps are the same grasp, as a fraction of the bounding-box
/// diagonal.
pub const DEFAULT_GRASP_DISTANCE: f64 = 0.02;

/// Candidates whose equilibrium residual is above this are left out: the optimised grasp of a set with
/// two pairs of opposite faces (force directions of rank 2) can balance only to ≈ 6e-9 (the cube's
/// sets [0, 2, 3, 5], [1, 2, 3, 4]), where every grasp of a default plan balances to 1e-15.
pub const MAX_RESIDUAL: f64 = 1e-9;

/// At most this many face sets per asked grasp are taken from the search (never fewer than `top`).
pub const SETS_PER_GRASP: usize = 8;

/// What `plan --grasps K` asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManyGrasps {
    /// K: how many distinct grasps (≥ 1).
    pub count: usize,
    /// Two grasps whose contacts, matched one to one, all lie within this fraction of the bounding-box
    /// diagonal of each other are the same grasp: only the more robust is kept.
    pub distance: f64,
    /// What "most robust" means.
    pub rank: GraspRank,
}

impl ManyGrasps {
    /// K grasps at the default distance, ranked by ε_L1 (m = 4).
    pub fn new(count: usize) -> ManyGrasps {
        ManyGrasps {
            count,
            distance: DEFAULT_GRASP_DISTANCE,
            rank: GraspRank::default(),
        }
    }
}

/// The order of the grasps of `plan --grasps`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspRank {
    /// By one metric: largest first, but smallest first for `min_mu` and `friction_ratio` (the
    /// friction a grasp needs or uses); a grasp without a value last.
    Metric(MetricKey),
    /// By the quality Q of the grasp's face set, then by ε_L1 (m = 4).
    Quality,
}

impl Default for GraspRank {
    fn default() -> Self {
        GraspRank::Metric("epsilon_l1_m4".parse().expect("a registered metric"))
    }
}

impl std::str::FromStr for GraspRank {
    type Err = crate::metrics::UnknownMetric;
    /// `quality`, or a metric key or its alias (`epsilon`, `margin`: see [`MetricKey`]).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "quality" => Ok(GraspRank::Quality),
            s => s.parse().map(GraspRank::Metric),
        }
    }
}

impl GraspRank {
    /// The name the report records: the metric's key, or `quality`.
    pub fn name(self) -> &'static str {
        match self {
            GraspRank::Metric(k) => k.name(),
            GraspRank::Quality => "quality",
        }
    }

    /// The metric this order reads from each grasp.
    fn metric(self) -> MetricKey {
        match self {
            GraspRank::Metric(k) => k,
            GraspRank::Quality => GraspRank::default().metric(),
        }
    }
}

/// Whether a smaller value of `key` is the more robust grasp.
pub fn smaller_is_better(key: MetricKey) -> bool {
    matches!(key.name(), "min_mu" | "friction_ratio")
}

/// The distance between two grasps: the least, over the one-to-one matchings of their contacts, of
/// the largest distance between matched contacts (object units). Below the plan's distance they are
/// the same grasp.
pub fn grasp_distance(a: &GraspJson, b: &GraspJson) -> f64 {
    let p = |g: &GraspJson| -> [Vec3; 4] { std::array::from_fn(|k| from_array(g.contacts[k].point)) };
    let (pa, pb) = (p(a), p(b));
    let mut best = f64::INFINITY;
    for perm in PERMUTATIONS {
        let worst = (0..4).map(|k| (pa[k] - pb[perm[k]]).norm()).fold(0.0, f64::max);
        best = best.min(worst);
    }
    best
}

/// The 24 orderings of four contacts.
const PERMUTATIONS: [[usize; 4]; 24] = {
    let mut out = [[0; 4]; 24];
    let mut n = 0;
    let mut a = 0;
    while a < 4 {
        let mut b = 0;
        while b < 4 {
            let mut c = 0;
            while c < 4 {
                if a != b && b != c && a != c {
                    out[n] = [a, b, c, 6 - a - b - c];
                    n += 1;
                }
                c += 1;
            }
            b += 1;
        }
        a += 1;
    }
    out
};

/// The least distance between two of `grasps` ([`grasp_distance`]); `None` for fewer than two.
pub fn least_distance(grasps: &[GraspJson]) -> Option<f64> {
    let mut least: Option<f64> = None;
    for (i, a) in grasps.iter().enumerate() {
        for b in &grasps[i + 1..] {
            let d = grasp_distance(a, b);
            least = Some(least.map_or(d, |l| l.min(d)));
        }
    }
    least
}

/// A verified force-closure grasp with the values it is ranked by.
struct Candidate {
    grasp: GraspJson,
    /// Larger is more robust.
    key: (f64, f64),
}

impl Planner<'_> {
    /// The plan of `plan --grasps K` ([`PlanOptions::grasps`]).
    pub(super) fn plan_many(
        &self,
        screen: &mut dyn OrientationScreen,
        many: &ManyGrasps,
    ) -> Result<PlanReport, PlanError> {
        if many.count == 0 {
            return Err(PlanError::BadGrasps("--grasps must be at least 1".to_string()));
        }
        if !(many.distance >= 0.0 && many.distance.is_finite()) {
            return Err(PlanError::BadGrasps(format!(
                "--grasp-distance must be a finite number >= 0, got {}",
                many.distance
            )));
        }
        let t_total = Instant::now();
        let min_distance = many.distance * self.object.mass.bbox_diagonal;
        let cap = self.options.top.max(SETS_PER_GRASP * many.count);
        let mut top = self.options.top.max(many.count).min(cap);
        let mut candidates: Vec<Candidate> = Vec::new();
        // grasps built, before certification on approximate faces and the balance filter
        let mut built = 0;
        let mut contacts_ms = 0.0;
        // sets whose grasps are built: the best `done`
        let mut done = 0;
        loop {
            // the plan's own search for `top` sets; its grasps (paper rule, best set) are not used
            let mut sets = Planner::new(
                self.object,
                PlanOptions {
                    top,
                    contacts: ContactRule::Paper,
                    rank_by: None,
                    grasps: None,
                    ..self.options.clone()
                },
            )?;
            sets.control = self.control;
            // without the retry on coarser faces: that retry is the whole plan's (`Planner::plan`)
            let report = sets.plan_once(screen)?;
            let t = Instant::now();
            let fresh: Vec<(Vec<Candidate>, usize)> = report.face_sets[done.min(report.face_sets.len())..]
                .par_iter()
                .map_init(
                    || (PositionSolver::new(), TripleHulls::default()),
                    |(solver, hulls), fs| self.candidates_on(solver, hulls, fs, many.rank),
                )
                .collect();
            done = done.max(report.face_sets.len());
            for (c, n) in fresh {
                built += n;
                candidates.extend(c);
            }
            contacts_ms += super::ms(t);
            let exhausted = report.face_sets.len() < top;
            let chosen = select(&candidates, many.count, min_distance);
            if chosen.len() >= many.count || exhausted || top >= cap {
                let t = Instant::now();
                let mut grasps: Vec<GraspJson> = chosen.iter().map(|&i| candidates[i].grasp.clone()).collect();
                self.score(&mut grasps);
                contacts_ms += super::ms(t);
                let mut report = report;
                if let Some(a) = &mut report.approximation {
                    // what was certified over every set taken, not the inner plan's best set alone
                    (a.grasps_planned, a.grasps_certified, a.sets_tried) = (built, candidates.len(), done);
                }
                return Ok(self.many_report(
                    report,
                    grasps,
                    many,
                    min_distance,
                    candidates.len(),
                    exhausted,
                    contacts_ms,
                    t_total,
                ));
            }
            // the next pass builds only the sets beyond this one's
            top = (top * 2).min(cap);
        }
    }

    /// The verified force-closure grasps on face set `fs`: its paper-rule grasps and, with optimised
    /// contacts, the optimised one; each with the value it is ranked by (metrics not yet filled in);
    /// and how many were built.
    fn candidates_on(
        &self,
        solver: &mut PositionSolver,
        hulls: &mut TripleHulls,
        fs: &FaceSetJson,
        rank: GraspRank,
    ) -> (Vec<Candidate>, usize) {
        let faces: FaceSet = fs.faces.map(|i| i as u32);
        let Some(directions) = self.position_of(solver, &faces) else {
            return (Vec::new(), 0);
        };
        let v = self.valid_set(hulls, &faces, directions);
        let mut paper = self.unscored_grasps_on(solver, &v, fs.rank);
        let optimized = match (self.options.contacts, self.options.optimize) {
            (ContactRule::Paper, _) => None,
            (ContactRule::Optimized, Optimize::Epsilon) => self
                .optimized_contacts(&v, &paper)
                .map(|opt| self.optimized_json(&v, fs.rank, &opt)),
            (ContactRule::Optimized, Optimize::Capacity) => {
                self.score(&mut paper);
                self.capacity_grasp(&v, fs.rank, &paper)
            }
        };
        let built: Vec<GraspJson> = optimized.into_iter().chain(paper).collect();
        let n = built.len();
        let kept = built
            .into_iter()
            // on approximate faces, what holds on the file's own triangles
            .filter_map(|g| match &self.object.approximation {
                Some(a) => self.certified(&g, &a.surface),
                None => Some(g),
            })
            .filter(|g| g.force_closure && g.equilibrium_residual <= MAX_RESIDUAL)
            .map(|grasp| {
                let value = self.metric_value(&grasp, rank.metric());
                let value = match value {
                    Some(x) if rank != GraspRank::Quality && smaller_is_better(rank.metric()) => -x,
                    Some(x) => x,
                    None => f64::NEG_INFINITY,
                };
                let key = match rank {
                    GraspRank::Quality => (fs.quality, value),
                    GraspRank::Metric(_) => (value, 0.0),
                };
                Candidate { grasp, key }
            })
            .collect();
        (kept, n)
    }

    /// The metric `key` of grasp `g`, exactly as the report scores it, without the others.
    pub fn metric_value(&self, g: &GraspJson, key: MetricKey) -> Option<f64> {
        let contacts: Vec<_> = g.contacts.iter().map(|c| self.contact_of(c)).collect();
        let directions: [Vec3; 4] = std::array::from_fn(|k| from_array(g.contacts[k].force).normalize());
        let forces = crate::verify::planned_forces(&directions);
        // as `grasp_metrics` computes every metric: in the grasp's own frame
        let (own, r) = in_own_frame(&contacts, &self.frame);
        let unit = WrenchFrame::unit();
        let own_forces: Option<Vec<Vec3>> = forces.map(|f| f.iter().map(|f| r * f).collect());
        let mut input = MetricInput::new(&own, self.options.friction.mu, &unit);
        if let Some(f) = &own_forces {
            input = input.with_forces(f);
        }
        let (_, metric) = METRICS.iter().find(|(name, _)| *name == key.name())?;
        metric.json(&input)
    }

    #[allow(clippy::too_many_arguments)]
    fn many_report(
        &self,
        report: PlanReport,
        grasps: Vec<GraspJson>,
        many: &ManyGrasps,
        min_distance: f64,
        candidates: usize,
        exhausted: bool,
        contacts_ms: f64,
        t_total: Instant,
    ) -> PlanReport {
        let sets = report.face_sets.len();
        let used = grasps.iter().map(|g| g.face_set_rank).max().unwrap_or(0);
        let mut face_sets = report.face_sets;
        face_sets.truncate(used.max(self.options.top.min(sets)));
        let distinct = DistinctJson {
            asked: many.count,
            emitted: grasps.len(),
            rank_by: many.rank.name().to_string(),
            min_distance,
            least_distance: least_distance(&grasps),
            sets_searched: sets,
            candidates,
            every_set: exhausted,
        };
        let mut timings = report.timings_ms;
        timings.contacts = contacts_ms;
        timings.total = self.object.load_ms + self.object.faces_ms + super::ms(t_total);
        PlanReport {
            face_sets,
            grasps,
            distinct: Some(distinct),
            timings_ms: timings,
            ..report
        }
    }
}

/// The indices of at most `k` of `candidates`, most robust first, no two within `min_distance`
/// ([`grasp_distance`]): greedily in rank order (ties keep the candidates' order: by set rank, then the
/// optimised grasp before the paper-rule ones).
fn select(candidates: &[Candidate], k: usize, min_distance: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..candidates.len())
        .filter(|&i| candidates[i].grasp.force_closure)
        .collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (candidates[a].key, candidates[b].key);
        kb.0.total_cmp(&ka.0).then(kb.1.total_cmp(&ka.1))
    });
    let mut chosen: Vec<usize> = Vec::new();
    for i in order {
        if chosen.len() == k {
            break;
        }
        let g = &candidates[i].grasp;
        if chosen
            .iter()
            .all(|&j| grasp_distance(g, &candidates[j].grasp) > min_distance)
        {
            chosen.push(i);
        }
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_permutations_are_the_24_orderings() {
        let mut seen = std::collections::HashSet::new();
        for p in PERMUTATIONS {
            let mut s = p;
            s.sort();
            assert_eq!(s, [0, 1, 2, 3]);
            assert!(seen.insert(p));
        }
        assert_eq!(seen.len(), 24);
    }

    #[test]
    fn rank_names_and_aliases_parse() {
        let name = |s: &str| s.parse::<GraspRank>().unwrap().name();
        assert_eq!(name("epsilon"), "epsilon_l1_m4");
        assert_eq!(name("margin"), "exact_cone_margin");
        assert_eq!(name("min_mu"), "min_mu");
        assert_eq!(name("quality"), "quality");
        assert_eq!(name("capacity_force"), "capacity_force");
        assert!("robustness".parse::<GraspRank>().is_err());
    }
}
