//! The wgpu screen. The kernel (`shader/orientation.wgsl`) drops only sets it can certify as failing
//! (see [`super::cpu::hull`]); every other set is decided again on the CPU by the same f64 test as
//! [`super::cpu::CpuScreen`], so both screens return identical survivor lists by construction.
//!
//! Memory budget: one chunk at a time. Device memory is the normals (16 B per face) plus two
//! buffers of `capacity` × 8 B (output and its read-back copy); host memory is one chunk's
//! survivors. With [`GpuConfig::default`] (chunks of 2^22 sets) that is 64 MiB on the device and at
//! most 64 MiB on the host, whatever the mesh.

use super::cpu::hull::{to_f32, CLASS_FAIL};
use super::cpu::TripleMemo;
use super::shader::{combin_debug_source, orientation_source, PER_THREAD, WORKGROUP};
use super::{FaceSet, OrientationScreen, Progress, ScreenError, ScreenStats, Sink};
use crate::combin::set_count;
use crate::core::Friction;
use crate::geom::Vec3;
use rayon::prelude::*;
use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// Face ids travel packed in 14 bits (see the survivor layout in the WGSL).
pub const MAX_GPU_FACES: usize = 1 << 14;

/// Survivors per parallel f64 recheck task.
const RECHECK_BLOCK: usize = 1 << 14;

/// One wgpu device and queue, created in one place; every kernel takes it by reference.
pub struct GpuContext {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
}

/// "name (type, backend)" of every adapter wgpu can see, for messages and reports.
pub fn list_adapters() -> Vec<String> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY))
        .iter()
        .map(|a| describe(&a.get_info()))
        .collect()
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
}

fn gpu_err(e: impl std::fmt::Display) -> ScreenError {
    ScreenError::Device(e.to_string())
}

impl GpuContext {
    /// The best compute-capable adapter: discrete, then integrated, virtual, other; CPU-type
    /// (software) adapters such as lavapipe only when `allow_software`.
    pub fn new(allow_software: bool) -> Result<GpuContext, ScreenError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
        let listed: Vec<String> = adapters.iter().map(|a| describe(&a.get_info())).collect();
        let score = |a: &wgpu::Adapter| -> Option<u8> {
            if !a
                .get_downlevel_capabilities()
                .flags
                .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
            {
                return None;
            }
            match a.get_info().device_type {
                wgpu::DeviceType::DiscreteGpu => Some(4),
                wgpu::DeviceType::IntegratedGpu => Some(3),
                wgpu::DeviceType::VirtualGpu => Some(2),
                wgpu::DeviceType::Other => Some(1),
                wgpu::DeviceType::Cpu => allow_software.then_some(0),
            }
        };
        let adapter = adapters
            .into_iter()
            .filter_map(|a| score(&a).map(|s| (s, a)))
            .max_by_key(|(s, _)| *s)
            .map(|(_, a)| a)
            .ok_or_else(|| {
                ScreenError::NoAdapter(if listed.is_empty() {
                    "wgpu sees no adapter (no Vulkan, Metal or DX12 driver)".to_string()
                } else if allow_software {
                    format!("none of the adapters can run compute shaders: {}", listed.join(", "))
                } else {
                    format!("only software adapters: {}", listed.join(", "))
                })
            })?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("quadgrasp"),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(gpu_err)?;
        Ok(GpuContext { device, queue, info })
    }

    /// Adapter name, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub fn adapter_name(&self) -> &str {
        &self.info.name
    }

    /// Whether the adapter is a software rasteriser running on the CPU.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Compiles `source`'s entry point `entry` on this device.
    pub(crate) fn pipeline(&self, source: String, entry: &str) -> Result<wgpu::ComputePipeline, ScreenError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(entry),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        });
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(gpu_err(e)),
            None => Ok(pipeline),
        }
    }

    pub(crate) fn buffer(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: false,
        })
    }

    /// Blocks until `buf[0..size]` can be read and copies it out.
    fn read(&self, buf: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, ScreenError> {
        let slice = buf.slice(0..size);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(gpu_err)?;
        rx.recv().map_err(gpu_err)?.map_err(gpu_err)?;
        let bytes = slice.get_mapped_range().map_err(gpu_err)?.to_vec();
        buf.unmap();
        Ok(bytes)
    }

    /// `config` within the device's limits on dispatches and buffers.
    fn clamped(&self, config: GpuConfig) -> GpuConfig {
        let limits = self.device.limits();
        let max_entries =
            (limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) / 8).min(u32::MAX as u64) as u32;
        GpuConfig {
            chunk_sets: config.chunk_sets.clamp(1, 1 << 31),
            capacity: config.capacity.clamp(1, max_entries),
            max_capacity: config.max_capacity.clamp(1, max_entries),
        }
    }

    /// A GPU-side buffer initialised with `contents`.
    pub(crate) fn buffer_init(&self, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    }

    /// Queues a write of `data` into `buffer` (it lands before the next submitted dispatch).
    pub(crate) fn write(&self, buffer: &wgpu::Buffer, data: &[u8]) {
        self.queue.write_buffer(buffer, 0, data);
    }

    /// Workgroup grid for `groups` workgroups: 1-D while it fits, else 2-D (the kernels linearise).
    fn grid(&self, groups: u32) -> (u32, u32) {
        let max = self.device.limits().max_compute_workgroups_per_dimension.max(1);
        let x = groups.clamp(1, max);
        (x, groups.div_ceil(x))
    }
}

/// Uniform block of `orientation.wgsl` (`Params`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    base: [u32; 2],
    total: [u32; 2],
    count: u32,
    n: u32,
    sin_alpha: f32,
    capacity: u32,
}
const _: () = assert!(std::mem::size_of::<Params>() == 32);

/// Uniform block of `combin_debug.wgsl` (`DebugParams`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DebugParams {
    base: [u32; 2],
    total: [u32; 2],
    count: u32,
    n: u32,
    pad: [u32; 2],
}
const _: () = assert!(std::mem::size_of::<DebugParams>() == 32);

/// A normal as the kernel reads it (vec4<f32>, w unused: no vec3 in storage buffers).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuNormal([f32; 4]);
const _: () = assert!(std::mem::size_of::<GpuNormal>() == 16);

fn split64(v: u64) -> [u32; 2] {
    [v as u32, (v >> 32) as u32]
}

/// Sizes of the chunked dispatches.
#[derive(Clone, Copy, Debug)]
pub struct GpuConfig {
    /// Ranks per dispatch (≤ 2^31, so invocation offsets stay in u32).
    pub chunk_sets: u32,
    /// Initial survivor capacity of the output buffer.
    pub capacity: u32,
    /// The output buffer grows on overflow up to this; beyond it the chunk is split instead.
    pub max_capacity: u32,
}

impl Default for GpuConfig {
    fn default() -> GpuConfig {
        GpuConfig {
            chunk_sets: 1 << 22,
            capacity: 1 << 22,
            max_capacity: 1 << 22,
        }
    }
}

/// One rank of [`GpuScreen::unrank_check`]: the set, its rank again, its successor's first and last face.
pub type UnrankRow = ([u32; 4], u64, [u32; 2]);

/// A set the kernel did not drop, with its classification word (class | hint << 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RawSurvivor {
    /// The four faces, ascending.
    pub set: FaceSet,
    /// Class in bits 0..2, hint mask in bits 2..6.
    pub word: u32,
}

impl RawSurvivor {
    fn decode(x: u32, y: u32) -> RawSurvivor {
        let set = [(x >> 14) & 0x3fff, x & 0x3fff, y >> 18, (y >> 4) & 0x3fff];
        RawSurvivor {
            set,
            word: ((x >> 28) & 3) | ((y & 15) << 2),
        }
    }
}

/// What one dispatch of a chunk gave.
enum Ran {
    Done(Vec<RawSurvivor>),
    Overflow(u32),
}

struct Buffers {
    normals: wgpu::Buffer,
    params: wgpu::Buffer,
    counter: wgpu::Buffer,
    counter_read: wgpu::Buffer,
    out: wgpu::Buffer,
    out_read: wgpu::Buffer,
    capacity: u32,
    bind: wgpu::BindGroup,
}

/// One compacting kernel (`shader/ranks.wgsl` with the kernel's `word_of`) set up for one object:
/// it runs any rank range in chunks and hands back, per chunk and ascending, the sets the kernel did
/// not drop. Bindings 0–3 are the shared ones (parameters, normals, counter, output); `extra` are the
/// kernel's own, bound from 4 on.
pub(crate) struct RankKernel {
    ctx: Arc<GpuContext>,
    pipeline: wgpu::ComputePipeline,
    config: GpuConfig,
    n: usize,
    sin_alpha: f32,
    extra: Vec<wgpu::Buffer>,
    b: Buffers,
    /// Overflows met so far (each one reran a chunk with a larger buffer or in halves).
    pub retries: u64,
}

impl RankKernel {
    /// The kernel `pipeline` on `ctx` for an object with these (f64) normals.
    pub fn new(
        ctx: &Arc<GpuContext>,
        pipeline: &wgpu::ComputePipeline,
        config: GpuConfig,
        normals: &[Vec3],
        friction: &Friction,
        extra: Vec<wgpu::Buffer>,
    ) -> Result<RankKernel, ScreenError> {
        let config = ctx.clamped(config);
        let n = normals.len();
        if n < 4 {
            return Err(ScreenError::TooFewFaces(n));
        }
        if n > MAX_GPU_FACES {
            return Err(ScreenError::TooManyFaces(n, MAX_GPU_FACES));
        }
        let data: Vec<GpuNormal> = to_f32(normals)
            .iter()
            .map(|v| GpuNormal([v[0], v[1], v[2], 0.0]))
            .collect();
        let normals = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("normals"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let params = ctx.buffer("params", 32, wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
        let counter = ctx.buffer(
            "counter",
            4,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        );
        let counter_read = ctx.buffer(
            "counter_read",
            4,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let b = Self::with_capacity(
            ctx,
            pipeline,
            &extra,
            [normals, params, counter, counter_read],
            config.capacity,
        );
        Ok(RankKernel {
            ctx: ctx.clone(),
            pipeline: pipeline.clone(),
            config,
            n,
            sin_alpha: friction.sin_alpha as f32,
            extra,
            b,
            retries: 0,
        })
    }

    /// The context the kernel runs on (to write its own buffers).
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    fn with_capacity(
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        extra: &[wgpu::Buffer],
        [normals, params, counter, counter_read]: [wgpu::Buffer; 4],
        capacity: u32,
    ) -> Buffers {
        let size = capacity as u64 * 8;
        let out = ctx.buffer(
            "survivors",
            size,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let out_read = ctx.buffer(
            "survivors_read",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [&params, &normals, &counter, &out]
            .into_iter()
            .chain(extra)
            .enumerate()
            .map(|(binding, buf)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource: buf.as_entire_binding(),
            })
            .collect();
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ranks"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        Buffers {
            normals,
            params,
            counter,
            counter_read,
            out,
            out_read,
            capacity,
            bind,
        }
    }

    fn grow(&mut self, capacity: u32) {
        let ctx = self.ctx.clone();
        let pipeline = self.pipeline.clone();
        let b = &self.b;
        let kept = [&b.normals, &b.params, &b.counter, &b.counter_read].map(|x| x.clone());
        self.b = Self::with_capacity(&ctx, &pipeline, &self.extra, kept, capacity);
    }

    /// One dispatch over ranks `start..start+count`; survivors in no particular order.
    fn run(&self, start: u64, count: u32) -> Result<Ran, ScreenError> {
        let (ctx, b) = (&self.ctx, &self.b);
        let params = Params {
            base: split64(start),
            total: split64(set_count(self.n)),
            count,
            n: self.n as u32,
            sin_alpha: self.sin_alpha,
            capacity: b.capacity,
        };
        ctx.queue.write_buffer(&b.params, 0, bytemuck::bytes_of(&params));
        ctx.queue.write_buffer(&b.counter, 0, &[0u8; 4]);
        let groups = count.div_ceil(PER_THREAD).div_ceil(WORKGROUP);
        let (gx, gy) = ctx.grid(groups);
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ranks") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("ranks"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &b.bind, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        enc.copy_buffer_to_buffer(&b.counter, 0, &b.counter_read, 0, 4);
        ctx.queue.submit([enc.finish()]);
        let found = u32::from_le_bytes(ctx.read(&b.counter_read, 4)?.try_into().expect("4 bytes"));
        if found > b.capacity {
            return Ok(Ran::Overflow(found));
        }
        if found == 0 {
            return Ok(Ran::Done(Vec::new()));
        }
        let size = found as u64 * 8;
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read") });
        enc.copy_buffer_to_buffer(&b.out, 0, &b.out_read, 0, size);
        ctx.queue.submit([enc.finish()]);
        let bytes = ctx.read(&b.out_read, size)?;
        let words: &[[u32; 2]] = bytemuck::cast_slice(&bytes);
        Ok(Ran::Done(
            words.iter().map(|w| RawSurvivor::decode(w[0], w[1])).collect(),
        ))
    }

    /// Kernel output for ranks `start..end` (any size: chunked, overflow handled), ascending, with
    /// the kernel's classification words. `on_chunk` gets each chunk's sets; `Break` stops.
    pub fn survivors(
        &mut self,
        start: u64,
        end: u64,
        on_chunk: &mut dyn FnMut(u64, &[RawSurvivor]) -> ControlFlow<()>,
    ) -> Result<(), ScreenError> {
        let end = end.min(set_count(self.n));
        let mut pending: VecDeque<(u64, u32)> = VecDeque::new();
        let mut next = start;
        loop {
            let (first, count) = match pending.pop_front() {
                Some(w) => w,
                None if next < end => {
                    let count = (end - next).min(self.config.chunk_sets as u64) as u32;
                    next += count as u64;
                    (next - count as u64, count)
                }
                None => return Ok(()),
            };
            match self.run(first, count)? {
                Ran::Overflow(found) => {
                    self.retries += 1;
                    if found <= self.config.max_capacity {
                        self.grow(found);
                        pending.push_front((first, count));
                    } else {
                        // count ≥ found > capacity ≥ 1, so both halves are non-empty
                        let half = count / 2;
                        pending.push_front((first + half as u64, count - half));
                        pending.push_front((first, half));
                    }
                }
                Ran::Done(mut raw) => {
                    raw.sort_unstable_by_key(|r| r.set);
                    if let ControlFlow::Break(()) = on_chunk(count as u64, &raw) {
                        return Ok(());
                    }
                }
            }
        }
    }
}

/// The orientation screen on a wgpu device.
pub struct GpuScreen {
    ctx: Arc<GpuContext>,
    pipeline: wgpu::ComputePipeline,
    config: GpuConfig,
    progress: Option<Progress>,
    retries: u64,
}

impl GpuScreen {
    /// The screen on `ctx`'s device with the default `GpuConfig`.
    pub fn new(ctx: &Arc<GpuContext>) -> Result<GpuScreen, ScreenError> {
        GpuScreen::with_config(ctx, GpuConfig::default())
    }

    /// The screen on `ctx`'s device with `config`.
    pub fn with_config(ctx: &Arc<GpuContext>, config: GpuConfig) -> Result<GpuScreen, ScreenError> {
        Ok(GpuScreen {
            ctx: ctx.clone(),
            pipeline: ctx.pipeline(orientation_source(), "screen")?,
            config,
            progress: None,
            retries: 0,
        })
    }

    /// Overflows met so far (each one reran a chunk with a larger buffer or in halves).
    pub fn retries(&self) -> u64 {
        self.retries
    }

    /// Kernel output for ranks `start..end` (any size: chunked, overflow handled), ascending, with
    /// the kernel's classification words. `on_chunk` gets each chunk's sets; `Break` stops.
    pub fn raw_survivors(
        &mut self,
        normals: &[Vec3],
        friction: &Friction,
        start: u64,
        end: u64,
        on_chunk: &mut dyn FnMut(u64, &[RawSurvivor]) -> ControlFlow<()>,
    ) -> Result<(), ScreenError> {
        let mut kernel = RankKernel::new(&self.ctx, &self.pipeline, self.config, normals, friction, Vec::new())?;
        let result = kernel.survivors(start, end, on_chunk);
        self.retries += kernel.retries;
        result
    }

    /// Runs the rank round-trip kernel: for each rank in `start..start+count`, the set, its rank
    /// again and its successor's first and last face — all computed on the device.
    pub fn unrank_check(&self, n: usize, start: u64, count: u32) -> Result<Vec<UnrankRow>, ScreenError> {
        let ctx = &self.ctx;
        let pipeline = ctx.pipeline(combin_debug_source(), "unrank_check")?;
        let params = DebugParams {
            base: split64(start),
            total: split64(set_count(n)),
            count,
            n: n as u32,
            pad: [0; 2],
        };
        let params = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("debug_params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let size = count as u64 * 32;
        let out = ctx.buffer(
            "debug_out",
            size,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let read = ctx.buffer(
            "debug_read",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("debug"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let (gx, gy) = ctx.grid(count.div_ceil(64));
        assert_eq!(gy, 1, "the debug kernel is 1-D");
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("debug") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("debug"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(gx, 1, 1);
        }
        enc.copy_buffer_to_buffer(&out, 0, &read, 0, size);
        ctx.queue.submit([enc.finish()]);
        let bytes = ctx.read(&read, size)?;
        let words: &[[u32; 8]] = bytemuck::cast_slice(&bytes);
        Ok(words
            .iter()
            .map(|w| {
                (
                    [w[0], w[1], w[2], w[3]],
                    w[4] as u64 | (w[5] as u64) << 32,
                    [w[6], w[7]],
                )
            })
            .collect())
    }
}

impl OrientationScreen for GpuScreen {
    fn name(&self) -> String {
        format!("gpu ({})", self.ctx.info.name)
    }

    fn set_progress(&mut self, progress: Progress) {
        self.progress = Some(progress);
    }

    fn device(&self) -> Option<&Arc<GpuContext>> {
        Some(&self.ctx)
    }

    fn screen(
        &mut self,
        normals: &[Vec3],
        friction: &Friction,
        sink: &mut Sink<'_>,
    ) -> Result<ScreenStats, ScreenError> {
        let total = set_count(normals.len());
        let mut stats = ScreenStats::default();
        let mut progress = self.progress.take();
        let result = self.raw_survivors(normals, friction, 0, total, &mut |count, raw| {
            let survivors: Vec<FaceSet> = raw
                .par_chunks(RECHECK_BLOCK)
                .flat_map_iter(|block| {
                    let mut memo = TripleMemo::default();
                    block
                        .iter()
                        .filter(move |r| {
                            debug_assert_ne!(r.word & 3, CLASS_FAIL);
                            memo.passes(normals, friction, r.set, (r.word >> 2) & 15)
                        })
                        .map(|r| r.set)
                })
                .collect();
            stats.examined += count;
            stats.rechecked += raw.len() as u64;
            stats.survivors += survivors.len() as u64;
            if let Some(p) = progress.as_mut() {
                p(stats.examined, total);
            }
            sink(&survivors)
        });
        self.progress = progress;
        result.map(|()| stats)
    }
}
