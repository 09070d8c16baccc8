//! The command line's arguments: one `clap` struct per subcommand and the shared groups, and the library
//! options they stand for.

use crate::error::CliError;
use clap::{Args, Parser, Subcommand};
use quadgrasp::batch::Shard;
use quadgrasp::core::{ConeFrame, ContactRule, Optimize};
use quadgrasp::faces::ApproximationOptions;
use quadgrasp::geom::Vec3;
use quadgrasp::plan::{
    Approximate, GraspRank, ManyGrasps, ObjectOptions, PlanOptions, SearchMode, DEFAULT_GRASP_DISTANCE,
};
use quadgrasp::position::PositionMode;
use quadgrasp::regions::RegionOptions;
use quadgrasp::render::View;
use quadgrasp::Friction;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "quadgrasp",
    version,
    about = "Four-finger force-closure grasps on polyhedral objects (Prado & Suárez 2008)"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Plan grasps: screen every 4-face set, rank the valid ones, build and verify contacts.
    Plan(Box<PlanArgs>),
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
    /// Certified independent contact regions of a saved plan's grasps (see `plan --regions`).
    Regions(RegionsArgs),
    /// A MuJoCo scene (MJCF) of a saved plan's grasp: the object free, four fingertips pushing.
    Mjcf(crate::mjcf::MjcfArgs),
}

#[derive(Args)]
pub(crate) struct RegionArgs {
    /// The certified margin as a fraction of the grasp's ε_L1 (every combination keeps ε_L1 ≥ it).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    pub(crate) region_margin: f64,
    /// Sides of the inscribed friction pyramids the regions are certified with.
    #[arg(long, default_value_t = 8)]
    pub(crate) region_sides: usize,
}

#[derive(Args)]
pub(crate) struct RegionsArgs {
    /// The mesh the plan was made for.
    pub(crate) mesh: PathBuf,
    /// Plan JSON written by `plan --json`.
    pub(crate) plan: PathBuf,
    /// Only this grasp of the plan (0 = the first; default: every grasp).
    #[arg(long = "grasp", value_name = "K")]
    pub(crate) grasp: Option<usize>,
    /// The inset the plan's contacts were placed with (regions stay inside the inset faces).
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub(crate) inset: f64,
    #[command(flatten)]
    pub(crate) region: RegionArgs,
    /// Write the plan with its regions as JSON to FILE, or to stdout with "-" (default: a summary).
    #[arg(long)]
    pub(crate) json: Option<String>,
}

#[derive(Args)]
pub(crate) struct EvaluateArgs {
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY.
    pub(crate) mesh: PathBuf,
    /// {"contacts": [{"point": [x,y,z], "normal"?: [..], "force"?: [..]}, ...]} or a plan JSON.
    pub(crate) grasp: PathBuf,
    /// Which grasp of a plan JSON (0 = the first).
    #[arg(long = "grasp", id = "grasp_index", value_name = "K")]
    pub(crate) grasp_index: Option<usize>,
    /// Coulomb friction coefficient μ (default: the plan's, else 0.36).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) mu: Option<f64>,
    /// Centre of mass "X,Y,Z" (default: the plan's, else the volume centroid).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub(crate) com: Option<Vec3>,
    /// A plan JSON with regions (`plan --regions`): report whether the contacts lie in its grasp's
    /// regions (default: the grasp file itself, when it is such a plan).
    #[arg(long, value_name = "PLAN")]
    pub(crate) regions: Option<PathBuf>,
    /// How the metrics' pyramids are turned about the normals: face (fixed to the object, default: the plan's, else face)
    /// or world (world axes, as tools that fix them there do; the metrics then move with the pose).
    #[arg(long)]
    pub(crate) cone_frame: Option<ConeFrame>,
}

#[derive(Args)]
pub(crate) struct OptimumArgs {
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY.
    pub(crate) mesh: PathBuf,
    /// Four face ids "a,b,c,d" (default: the plan's best --sets sets).
    #[arg(long, value_delimiter = ',')]
    pub(crate) faces: Option<Vec<usize>>,
    /// Lattice points per face (K): K⁴ combinations per set.
    #[arg(long, default_value_t = 8)]
    pub(crate) points: usize,
    /// How the metrics' pyramids are turned about the normals: face (fixed to the object, the default)
    /// or world (world axes, as tools that fix them there do; the metrics then move with the pose).
    #[arg(long, default_value = "face")]
    pub(crate) cone_frame: ConeFrame,
    /// How many of the plan's best sets.
    #[arg(long, default_value_t = 1)]
    pub(crate) sets: usize,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    pub(crate) mu: f64,
    /// Write the result as JSON to FILE, or to stdout with "-" (default: a summary on stdout).
    #[arg(long)]
    pub(crate) json: Option<String>,
}

#[derive(Args)]
pub(crate) struct PictureArgs {
    /// Write an SVG picture of the grasp.
    #[arg(long)]
    pub(crate) svg: Option<PathBuf>,
    /// Write a PNG picture of the grasp.
    #[arg(long)]
    pub(crate) png: Option<PathBuf>,
    /// Write a binary glTF scene (object, contacts, force arrows, cones).
    #[arg(long)]
    pub(crate) gltf: Option<PathBuf>,
    /// Viewpoint: iso, front, top or AZ,EL in degrees.
    #[arg(long, default_value = "iso", allow_hyphen_values = true)]
    pub(crate) view: View,
    /// Which emitted grasp to draw (0 = the first).
    #[arg(long, default_value_t = 0)]
    pub(crate) grasp: usize,
    /// A contact sheet of every grasp on the best set.
    #[arg(long)]
    pub(crate) all: bool,
    /// Label faces with their ids.
    #[arg(long)]
    pub(crate) face_ids: bool,
    /// Picture size in pixels.
    #[arg(long, default_value_t = 800)]
    pub(crate) width: u32,
    #[arg(long, default_value_t = 600)]
    pub(crate) height: u32,
}

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// The mesh the plan was made for (checked against the plan's faces by name only).
    pub(crate) mesh: PathBuf,
    /// Plan JSON written by `plan --json`.
    pub(crate) plan: PathBuf,
    #[command(flatten)]
    pub(crate) picture: PictureArgs,
}

#[derive(Args)]
pub(crate) struct Common {
    /// Mesh file: OBJ, STL (ASCII or binary), OFF or PLY (with --jsonl also a folder or a glob).
    pub(crate) mesh: PathBuf,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    pub(crate) mu: f64,
    /// Screening backend: auto (a real GPU if one is found, else the CPU), cpu or gpu.
    #[arg(long, default_value = "auto")]
    pub(crate) backend: String,
}

#[derive(Args)]
pub(crate) struct PlanArgs {
    #[command(flatten)]
    pub(crate) common: Common,
    /// Centre of mass "X,Y,Z" (default: the volume centroid).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub(crate) com: Option<Vec3>,
    /// Fraction by which each face is shrunk about its centroid before contacts are placed on it.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub(crate) inset: f64,
    /// Number of face sets listed, best first.
    #[arg(long, default_value_t = 10)]
    pub(crate) top: usize,
    /// Position phase: exact (equilibrium LP) or paper (cases A, B, C of §4.2).
    #[arg(long, default_value = "exact")]
    pub(crate) position: PositionMode,
    /// Contacts: optimized (the paper-rule grasps plus one maximising ε_L1, listed first) or paper.
    #[arg(long, default_value = "optimized")]
    pub(crate) contacts: ContactRule,
    /// How the best sets are found: best-first (exact bounds, bounded memory), exhaustive (screens and
    /// ranks every set: the reference, with Table 1's counts), or auto (exhaustive up to 55 000 sets,
    /// 35 faces; best-first beyond). All give the same face sets.
    #[arg(long, default_value = "auto")]
    pub(crate) search: SearchMode,
    /// Fingertip radius in object units: faces narrower than the finger take no part, and contacts
    /// keep this distance from every face edge (then --inset applies). 0 = point fingers.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) finger_radius: f64,
    /// How the metrics' pyramids are turned about the normals: face (fixed to the object, the default)
    /// or world (world axes, as tools that fix them there do; the metrics then move with the pose).
    #[arg(long, default_value = "face")]
    pub(crate) cone_frame: ConeFrame,
    /// What the optimised grasp maximises: epsilon (ε_L1) or capacity (what a force-controlled hand
    /// holding the planned normal forces resists in its worst direction: min of capacity_force and
    /// capacity_torque).
    #[arg(long, default_value = "epsilon")]
    pub(crate) optimize: Optimize,
    /// Order the grasps by this metric, largest first (e.g. capacity_force, epsilon_l1_m4; a grasp
    /// without it goes last); default: the optimised grasp first, then the paper-rule grasps. Aliases:
    /// epsilon (epsilon_l1_m4), margin (exact_cone_margin); with --grasps also quality (the face set's
    /// Q). min_mu and friction_ratio rank smallest first. With --grasps the default is epsilon.
    #[arg(long, value_name = "METRIC")]
    pub(crate) rank_by: Option<GraspRank>,
    /// K distinct verified grasps over as many of the best face sets as they need, most robust first
    /// (--rank-by); fewer where fewer exist (stderr says so). Default: the grasps of the best set.
    #[arg(long, value_name = "K")]
    pub(crate) grasps: Option<usize>,
    /// With --grasps: two grasps whose contacts (matched one to one) all lie within this fraction of
    /// the bounding-box diagonal of each other are one grasp.
    #[arg(long, value_name = "F", default_value_t = DEFAULT_GRASP_DISTANCE, allow_hyphen_values = true)]
    pub(crate) grasp_distance: f64,
    /// Write the plan as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    pub(crate) json: Option<String>,
    /// Certified independent contact regions for every emitted grasp.
    #[arg(long)]
    pub(crate) regions: bool,
    #[command(flatten)]
    pub(crate) region: RegionArgs,
    /// Give up after SECONDS: one-line error, exit 1, no output file (the search's budget is then at
    /// most half of it).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub(crate) time_limit: Option<f64>,
    #[command(flatten)]
    pub(crate) answer: AnswerArgs,
    #[command(flatten)]
    pub(crate) picture: PictureArgs,
    /// More meshes, folders of meshes or glob patterns (batch mode, with --jsonl).
    pub(crate) more: Vec<String>,
    #[command(flatten)]
    pub(crate) batch: BatchArgs,
}

/// How `plan` bounds its time and its faces on dense or curved meshes (docs/guide/objects.md).
#[derive(Args)]
pub(crate) struct AnswerArgs {
    /// Seconds the best-first search may take; then it returns the best sets found so far
    /// (counts.search.exact: false, with an upper bound on any Q it did not see).
    #[arg(long, value_name = "SECONDS", default_value_t = 3.0, allow_hyphen_values = true)]
    pub(crate) budget: f64,
    /// No budget: the exact best sets however long the search takes (or nothing, past --time-limit).
    #[arg(long)]
    pub(crate) exact: bool,
    /// Plan on approximate planar faces: auto (when the file has more than 150 planar faces), on or
    /// off. Every grasp is then certified on the file's own triangles.
    #[arg(long, value_name = "WHEN", default_value = "auto")]
    pub(crate) approximate: ApproximateArg,
    /// Largest distance of the approximate faces' triangles from their planes, as a fraction of the
    /// bounding-box diagonal (the finest of a quarter, a half and all of it that fits --max-faces).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.005, allow_hyphen_values = true)]
    pub(crate) approximation_distance: f64,
    /// Most approximate faces (the largest regions are kept).
    #[arg(long, value_name = "N", default_value_t = 48)]
    pub(crate) max_faces: usize,
    /// Plan on a file whose surface is not one closed solid (a hole, non-manifold or crossing
    /// triangles, separate shells) as it stands: contacts only on its triangles, the mass properties
    /// of the surface itself (when it only crosses itself) or else of its convex hull; the report's
    /// `repair` block says which and how far that solid is from the file.
    #[arg(long)]
    pub(crate) repair: bool,
}

/// `--approximate`'s values.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub(crate) enum ApproximateArg {
    Auto,
    On,
    Off,
}

impl AnswerArgs {
    /// The object options these flags ask for, each checked against its range.
    pub(crate) fn object(&self) -> Result<ObjectOptions, CliError> {
        if !(self.approximation_distance > 0.0 && self.approximation_distance < 1.0) {
            return Err(CliError::OutOfRange {
                flag: "--approximation-distance",
                range: "in (0, 1)",
                got: self.approximation_distance,
            });
        }
        if self.max_faces < 4 {
            return Err(CliError::OutOfRange {
                flag: "--max-faces",
                range: "at least 4",
                got: self.max_faces as f64,
            });
        }
        Ok(ObjectOptions {
            approximate: match self.approximate {
                ApproximateArg::Auto => Approximate::Auto,
                ApproximateArg::On => Approximate::Always,
                ApproximateArg::Off => Approximate::Never,
            },
            approximation: ApproximationOptions {
                distance: self.approximation_distance,
                max_faces: self.max_faces,
                ..ApproximationOptions::default()
            },
            repair: self.repair,
        })
    }

    /// The search's budget: none with --exact, else --budget, at most half of `time_limit`.
    pub(crate) fn budget(&self, time_limit: Option<f64>) -> Result<Option<f64>, CliError> {
        if !(self.budget > 0.0 && self.budget.is_finite()) {
            return Err(CliError::OutOfRange {
                flag: "--budget",
                range: "a finite number of seconds > 0",
                got: self.budget,
            });
        }
        Ok((!self.exact).then(|| time_limit.map_or(self.budget, |t| self.budget.min(0.5 * t))))
    }
}

#[derive(Args)]
pub(crate) struct BatchArgs {
    /// Batch mode: append one JSON line per mesh to FILE; meshes already in FILE are skipped.
    #[arg(long)]
    pub(crate) jsonl: Option<PathBuf>,
    /// With --jsonl: process only shard I of N (0 <= I < N), a deterministic part of the inputs by a
    /// hash of their paths, so an array job splits a data set with no coordination.
    #[arg(long, value_name = "I/N")]
    pub(crate) shard: Option<Shard>,
}

#[derive(Args)]
pub(crate) struct ScreenArgs {
    /// Mesh files, folders of meshes or glob patterns (several only with --jsonl).
    #[arg(required = true)]
    pub(crate) meshes: Vec<String>,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    pub(crate) mu: f64,
    /// Screening backend: auto (a real GPU if one is found, else the CPU), cpu or gpu.
    #[arg(long, default_value = "auto")]
    pub(crate) backend: String,
    /// Position phase used for the N_PC count.
    #[arg(long, default_value = "exact")]
    pub(crate) position: PositionMode,
    /// Which phases to run: orientation, or both (orientation then position).
    #[arg(long, default_value = "both")]
    pub(crate) phase: Phase,
    /// Write the counts and timings as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    pub(crate) json: Option<String>,
    /// Write one line "i j k l p" per orientation survivor (p = 1 if it passes the position phase).
    #[arg(long)]
    pub(crate) survivors: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) batch: BatchArgs,
    /// Best face sets listed per mesh.
    #[arg(long, default_value_t = 5)]
    pub(crate) top: usize,
    /// Give up after SECONDS: one-line error, exit 1, no partial output (a batch keeps its whole lines).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub(crate) time_limit: Option<f64>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Phase {
    Orientation,
    Both,
}

#[derive(Args)]
pub(crate) struct FacesArgs {
    pub(crate) mesh: PathBuf,
    /// Write the faces as JSON to FILE, or to stdout with "-".
    #[arg(long)]
    pub(crate) json: Option<String>,
}

pub(crate) fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|_| format!("'{p}' is not a number")))
        .collect::<Result<_, _>>()?;
    match parts[..] {
        [x, y, z] if parts.iter().all(|v| v.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got '{s}'")),
    }
}

impl PlanArgs {
    /// The planner's options these arguments ask for.
    pub(crate) fn options(&self) -> Result<PlanOptions, CliError> {
        Ok(PlanOptions {
            friction: Friction::new(self.common.mu)?,
            center_of_mass: self.com,
            inset: self.inset,
            top: self.top,
            position: self.position,
            contacts: self.contacts,
            search: self.search,
            finger_radius: self.finger_radius,
            cone_frame: self.cone_frame,
            optimize: self.optimize,
            object: self.answer.object()?,
            budget: self.answer.budget(self.time_limit)?,
            // one set's grasps share its Q: `quality` keeps their order
            rank_by: match self.rank_by {
                Some(GraspRank::Metric(key)) if self.grasps.is_none() => Some(key),
                _ => None,
            },
            grasps: self.grasps.map(|count| ManyGrasps {
                count,
                distance: self.grasp_distance,
                rank: self.rank_by.unwrap_or_default(),
            }),
        })
    }
}

impl RegionArgs {
    /// The certificate's options, each flag checked against its range.
    pub(crate) fn options(&self) -> Result<RegionOptions, CliError> {
        if !(self.region_margin > 0.0 && self.region_margin < 1.0) {
            return Err(CliError::OutOfRange {
                flag: "--region-margin",
                range: "in (0, 1)",
                got: self.region_margin,
            });
        }
        if !(3..=64).contains(&self.region_sides) {
            return Err(CliError::OutOfRange {
                flag: "--region-sides",
                range: "in 3..=64",
                got: self.region_sides as f64,
            });
        }
        Ok(RegionOptions {
            sides: self.region_sides,
            margin_fraction: self.region_margin,
        })
    }
}
