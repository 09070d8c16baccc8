//! The search's bound pass on a GPU: `bounds.wgsl` runs the set-level bounds of `bounds` (V_c, d_c,
//! Q) in f32, pushed outward by [`crate::core::tolerance::FILTER_MARGIN`], with the f32 orientation certificate, over ranges
//! of sets, and hands back the sets that may still matter. The walks then bound those in f64 exactly
//! as without it, so the search's answers are the CPU's by construction; only the sets it drops are
//! spared the CPU's bounds (`counts.search.pruned_by_gpu`).

use super::bounds::{Prep, Q3_MAX};
use super::filter::{FilterMode, SetFilter};
use crate::core::{FaceSet, Friction};
use crate::geom::Vec3;
use crate::screen::gpu::{GpuConfig, GpuContext, RankKernel};
use crate::screen::shader::bound_source;
use crate::screen::ScreenError;
use std::ops::{ControlFlow, Range};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Uniform block of `bounds.wgsl` (`BoundParams`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct BoundParams {
    mode: u32,
    m: u32,
    dc_flat: u32,
    pad: u32,
    floor: f32,
    v_max: f32,
    dc_max: f32,
    length_tol: f32,
    q3_max: f32,
    scale: f32,
    pad2: [u32; 2],
}
const _: () = assert!(std::mem::size_of::<BoundParams>() == 48);

/// A face as the kernel reads it: centroid − c_m, then the radius (vec4<f32>: no vec3 in storage).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuFace([f32; 4]);
const _: () = assert!(std::mem::size_of::<GpuFace>() == 16);

/// The nearest f32 at or above `x`.
fn f32_up(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) < x {
        y.next_up()
    } else {
        y
    }
}

/// The nearest f32 at or below `x`.
fn f32_down(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) > x {
        y.next_down()
    } else {
        y
    }
}

/// The bound pass of one object on one device: a [`SetFilter`] for the search's walks. Walks run in
/// parallel and take turns on the device.
pub(crate) struct GpuFilter {
    kernel: Mutex<RankKernel>,
    params: wgpu::Buffer,
    m: u32,
    scale: f32,
    failed: AtomicBool,
    name: String,
}

impl GpuFilter {
    /// Uploads `prep`'s faces and cluster table to `ctx`'s device and compiles the kernel.
    pub fn new(ctx: &Arc<GpuContext>, prep: &Prep, normals: &[Vec3], friction: &Friction) -> Result<Self, ScreenError> {
        let com = prep.center_of_mass();
        let faces: Vec<GpuFace> = prep
            .c
            .iter()
            .zip(&prep.r)
            .map(|(c, &r)| {
                let d = c - com;
                GpuFace([d.x as f32, d.y as f32, d.z as f32, f32_up(r)])
            })
            .collect();
        let scale = prep
            .c
            .iter()
            .zip(&prep.r)
            .map(|(c, r)| (c - com).norm() + r)
            .fold(0.0, f64::max);
        let (m, of, table) = prep.clusters().table_f32(f32_up);
        let of: Vec<u32> = of.iter().map(|&c| c as u32).collect();
        let extent: Vec<[f32; 2]> = prep
            .extents()
            .iter()
            .flat_map(|e| e.lo.iter().zip(&e.hi).map(|(&lo, &hi)| [f32_down(lo), f32_up(hi)]))
            .collect();
        let storage = wgpu::BufferUsages::STORAGE;
        let params = ctx.buffer(
            "bound_params",
            std::mem::size_of::<BoundParams>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let extra = vec![
            params.clone(),
            ctx.buffer_init("faces", bytemuck::cast_slice(&faces), storage),
            ctx.buffer_init("cluster_of", bytemuck::cast_slice(&of), storage),
            ctx.buffer_init("cluster_v", bytemuck::cast_slice(&table), storage),
            ctx.buffer_init("extent", bytemuck::cast_slice(&extent), storage),
        ];
        let pipeline = ctx.pipeline(bound_source(), "screen")?;
        let kernel = RankKernel::new(ctx, &pipeline, GpuConfig::default(), normals, friction, extra)?;
        Ok(GpuFilter {
            kernel: Mutex::new(kernel),
            params,
            m: m as u32,
            scale: f32_up(scale * (1.0 + 1e-6)),
            failed: AtomicBool::new(false),
            name: format!("gpu ({})", ctx.adapter_name()),
        })
    }

    fn params(&self, mode: &FilterMode, floor: f64) -> BoundParams {
        let mut p = BoundParams {
            mode: 0,
            m: self.m,
            dc_flat: 0,
            pad: 0,
            floor: f32_down(floor),
            v_max: 0.0,
            dc_max: 0.0,
            length_tol: 0.0,
            q3_max: 0.0,
            scale: self.scale,
            pad2: [0; 2],
        };
        match mode {
            FilterMode::Volume => {}
            FilterMode::Distance => p.mode = 1,
            FilterMode::Quality(norm) => {
                p.mode = 2;
                p.dc_flat = norm.dc_flat as u32;
                p.v_max = f32_down(norm.v_max);
                p.dc_max = f32_up(norm.dc_max);
                p.length_tol = f32_up(norm.length_tol);
                p.q3_max = f32_up(Q3_MAX);
            }
        }
        p
    }
}

impl SetFilter for GpuFilter {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn survivors(&self, mode: &FilterMode, floor: f64, ranks: Range<u64>) -> Option<Vec<FaceSet>> {
        if self.failed.load(Ordering::Relaxed) {
            return None;
        }
        let mut kernel = self.kernel.lock().unwrap_or_else(|e| e.into_inner());
        kernel
            .context()
            .write(&self.params, bytemuck::bytes_of(&self.params(mode, floor)));
        let mut out = Vec::new();
        let ran = kernel.survivors(ranks.start, ranks.end, &mut |_, raw| {
            out.extend(raw.iter().map(|r| r.set));
            ControlFlow::Continue(())
        });
        match ran {
            Ok(()) => Some(out),
            Err(e) => {
                if !self.failed.swap(true, Ordering::Relaxed) {
                    eprintln!("warning: the GPU bound pass failed ({e}); the CPU bounds every set from here on");
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::bounds::set_bound;
    use super::super::SearchInput;
    use super::*;
    use crate::orientation::passes_delta;
    use crate::plan::{Object, PlanOptions, Planner};
    use crate::quality::{Normalizers, SetShape};
    use crate::screen::cpu::CpuScreen;
    use std::collections::HashSet;

    /// The kernel keeps every set that the f64 bounds keep and that passes the exact orientation
    /// test, in each mode and at floors from none to the top percent; and it does drop sets.
    #[test]
    fn the_kernel_keeps_every_set_the_f64_bounds_keep() {
        let ctx = match GpuContext::new(true) {
            Ok(ctx) => Arc::new(ctx),
            Err(e) => {
                eprintln!("skipped: no GPU adapter ({e})");
                return;
            }
        };
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes");
        // (a centre of mass far off the object widens the kernel's absolute margins: they must still hold)
        for (name, mu, off) in [
            ("tetrakis_hexahedron.obj", 0.36, 0.0),
            ("l_bracket.obj", 0.2, 0.0),
            ("l_bracket.obj", 0.36, 0.4),
            ("plate_with_hole.obj", 0.8, 0.0),
            ("icosphere_1.obj", 0.36, 0.0),
        ] {
            let obj = Object::load(&dir.join(name)).unwrap();
            let shift = Vec3::new(1.0, -0.5, 0.25) * off * obj.mass.bbox_diagonal;
            let options = PlanOptions {
                friction: Friction::new(mu).unwrap(),
                center_of_mass: Some(obj.mass.center_of_mass + shift),
                ..PlanOptions::default()
            };
            let planner = Planner::new(&obj, options).unwrap();
            let com = planner.frame.center_of_mass;
            let valid = planner.screen(&mut CpuScreen::new()).unwrap().valid.unwrap();
            let shapes: Vec<SetShape> = valid.iter().map(|v| v.shape).collect();
            let norm = Normalizers::of_all(&shapes, &com, planner.length_tolerance());
            let prep = super::super::prep_of(&planner, &Default::default());
            let filter = GpuFilter::new(&ctx, &prep, planner.normals(), &planner.friction).unwrap();
            let n = obj.faces.len();
            let total = crate::combin::set_count(n);
            let passing: Vec<[usize; 4]> = (0..total)
                .map(|r| crate::combin::unrank_set(n, r))
                .filter(|s| passes_delta(&s.map(|f| planner.normals()[f]), &planner.friction))
                .collect();
            for mode in [FilterMode::Volume, FilterMode::Distance, FilterMode::Quality(norm)] {
                let mut ubs: Vec<f64> = passing
                    .iter()
                    .map(|s| set_bound(&prep, &mode, *s, f64::NEG_INFINITY))
                    .collect();
                ubs.sort_by(f64::total_cmp);
                let floors = [0.0, 0.5, 0.9, 0.99].map(|f| ubs[((ubs.len() - 1) as f64 * f) as usize]);
                for floor in floors {
                    let kept: HashSet<FaceSet> =
                        filter.survivors(&mode, floor, 0..total).unwrap().into_iter().collect();
                    for s in &passing {
                        if !(set_bound(&prep, &mode, *s, floor) < floor) {
                            let set = s.map(|f| f as u32);
                            assert!(kept.contains(&set), "{name} {mode:?} floor {floor}: {set:?} dropped");
                        }
                    }
                    assert!((kept.len() as u64) < total, "{name} {mode:?}: nothing dropped");
                }
            }
        }
    }
}
