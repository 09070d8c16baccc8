//! `quadgrasp mjcf`: the MuJoCo scene of a saved plan's grasp (`quadgrasp::mjcf`).

use crate::args::parse_vec3;
use crate::error::CliError;
use crate::output::write_atomically;
use crate::{read_plan, CliResult};
use clap::Args;
use quadgrasp::batch::load;
use quadgrasp::geom::{to_array, Vec3};
use quadgrasp::mjcf::{scene, SceneOptions};
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct MjcfArgs {
    /// The mesh the plan was made for.
    pub(crate) mesh: PathBuf,
    /// Plan JSON written by `plan --json`.
    pub(crate) plan: PathBuf,
    /// Which grasp of the plan (0 = the first).
    #[arg(long, default_value_t = 0)]
    pub(crate) grasp: usize,
    /// Write the scene to FILE (MJCF XML), or to stdout with "-".
    #[arg(long, value_name = "FILE")]
    pub(crate) out: String,
    /// Mass of the object (kg; the mesh is read in metres).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub(crate) mass: f64,
    /// Sum of the fingers' normal forces (N). Default: --safety × the weight / the grasp's
    /// capacity_force, so that the grasp holds its weight in every direction with that margin.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) squeeze: Option<f64>,
    /// The margin of the default squeeze (>= 1).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub(crate) safety: f64,
    /// Gravity "X,Y,Z" (m/s²).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,0,-9.81")]
    pub(crate) gravity: Vec3,
    /// Fingertip sphere radius (object units). Default: the plan's --finger-radius, or 0.5 % of the
    /// bounding-box diagonal for point fingers.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) finger_radius: Option<f64>,
    /// Simulation time step (s).
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    pub(crate) timestep: f64,
}

pub(crate) fn run_mjcf(a: MjcfArgs) -> CliResult {
    let plan = read_plan(&a.plan)?;
    if !a.mesh.exists() {
        return Err(CliError::NoSuchFile(a.mesh.clone()));
    }
    // the file's own faces and solid (with --repair's, for a plan made on a surface taken as it stands)
    let object = load(
        &a.mesh,
        &quadgrasp::plan::ObjectOptions {
            repair: true,
            ..quadgrasp::plan::ObjectOptions::exact()
        },
    )?;
    let options = SceneOptions {
        mass: a.mass,
        squeeze: a.squeeze,
        safety: a.safety,
        gravity: to_array(&a.gravity),
        finger_radius: a.finger_radius,
        timestep: a.timestep,
    };
    let xml = scene(&object, &plan, a.grasp, &options)?;
    if a.out == "-" {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        return out
            .write_all(xml.as_bytes())
            .and_then(|_| out.flush())
            .map_err(CliError::Stdout);
    }
    write_atomically(std::path::Path::new(&a.out), xml.as_bytes())
}
