//! The time step on the GPU (shaders/timestep.wgsl), the twin of `cpu::timestep::time_step`
//! and of the landing rule of `cpu::CpuSolver::step`, with no read-back: the simulated time
//! lives in a `Clock` storage buffer that `time_step` advances once per step.
//!
//! Per step, between the rates at y^n and the predictor, `TimeStep::encode` dispatches
//! `clear` (1 invocation), `max_speed_accel` (n particles: max |v|, |a| over water and soil) and
//! `time_step` (1 invocation):
//!   dt_limit  = min(cfl h / (c_max + vmax), 0.25 sqrt(h / amax) if amax > 0, dt_const)
//!   remaining = target - t (double-single, rounded to f32)
//!   remaining <= 0        -> dt = 0, the clock is unchanged (integrate copies the state)
//!   remaining < dt_limit  -> dt = remaining, t = target exactly
//!   otherwise             -> dt = dt_limit, t += dt (double-single two-sum)
//! and dt_min, dt_max, steps over the steps with dt > 0. After `time_step` the clock holds
//! t^{n+1} and the dt the predictor and corrector of the step read.
//!
//! The host writes `target_*` (`Clock::write_target`) and `dt_const`, `c_max`
//! (`Clock::write_limits`, or `Clock::new`), and reads the clock back (`Clock::read`).

use super::buffers::{GpuParticles, GpuRates};
use super::grid::params_uniform_size;
use super::shader::{self, compose};
use super::util::{bind_group, shared_layout_pipelines, Readback};
use super::util::{
    dispatch, dispatch_items, shader_module, storage_buffer, storage_entry, uniform_entry,
};
use crate::physics::Params;
use crate::solver::limits::{constant_limit, Phases};
use bytemuck::{Pod, Zeroable};
use std::mem::offset_of;
use wgpu::util::DeviceExt;

/// Mirror of the WGSL `Clock` (shaders/common.wgsl), 64 bytes; tests/gpu_layout.rs checks
/// size and offsets. Time t = t_hi + t_lo as a double-single pair.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct Clock {
    pub t_hi: f32,
    pub t_lo: f32,
    pub target_hi: f32,
    pub target_lo: f32,
    /// dt of the current step; 0 once t >= target.
    pub dt: f32,
    /// Smallest dt > 0 so far; f32::MAX before the first step.
    pub dt_min: f32,
    pub dt_max: f32,
    /// Steps taken with dt > 0.
    pub steps: u32,
    /// Constant (viscous, drag) limit; f32::MAX for none.
    pub dt_const: f32,
    /// Sound speed of the phases present (as in `time_step`).
    pub c_max: f32,
    /// Must stay 0: the double-single arithmetic ORs it into its intermediates so that the
    /// shader compiler cannot fold the error terms away (common.wgsl, `ds_keep`).
    pub zero: u32,
    /// dt of the last step with dt > 0 (the series output reports it).
    pub dt_last: f32,
    /// 1 once a speed or acceleration was not finite: the clock has stopped.
    pub fault: u32,
    /// Smallest dt of the steps shortened to land on the target; f32::MAX before any.
    pub dt_min_landing: f32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// (hi, lo) with hi = x rounded to f32 and lo the rest rounded to f32.
pub fn split_f64(x: f64) -> (f32, f32) {
    let hi = x as f32;
    (hi, (x - hi as f64) as f32)
}

/// `constant_limit` with "none" (infinity) as f32::MAX, as the shader takes it.
pub fn dt_const_of(p: &Params, ph: Phases) -> f32 {
    let d = constant_limit(p, ph);
    if d.is_finite() {
        d
    } else {
        f32::MAX
    }
}

/// The sound speed `time_step` uses: the largest of the phases present.
pub fn c_max_of(p: &Params, ph: Phases) -> f32 {
    if ph.water { p.c_w } else { 0.0 }.max(if ph.soil { p.c_s } else { 0.0 })
}

impl Clock {
    /// t = 0, target = 0 (no step until a target is written), limits of the case.
    pub fn new(p: &Params, ph: Phases) -> Clock {
        Clock {
            dt_min: f32::MAX,
            dt_min_landing: f32::MAX,
            dt_const: dt_const_of(p, ph),
            c_max: c_max_of(p, ph),
            ..Clock::zeroed()
        }
    }

    pub fn time(&self) -> f64 {
        self.t_hi as f64 + self.t_lo as f64
    }

    pub fn set_time(&mut self, t: f64) {
        (self.t_hi, self.t_lo) = split_f64(t);
    }

    pub fn target(&self) -> f64 {
        self.target_hi as f64 + self.target_lo as f64
    }

    pub fn set_target(&mut self, target: f64) {
        (self.target_hi, self.target_lo) = split_f64(target);
    }

    /// (dt_min, dt_max) as `Solver::dt_stats` reports them: 0 before the first step (dt_min
    /// 0 too while every step was shortened to land on a target).
    pub fn dt_range(&self) -> (f32, f32) {
        if self.steps == 0 {
            (0.0, 0.0)
        } else {
            let lo = if self.dt_min < f32::MAX {
                self.dt_min
            } else {
                0.0
            };
            (lo, self.dt_max)
        }
    }

    /// The smallest landing dt, `None` before any (a checkpoint from before this field held
    /// 0 in its place).
    pub fn landing_min(&self) -> Option<f32> {
        (self.dt_min_landing > 0.0 && self.dt_min_landing < f32::MAX).then_some(self.dt_min_landing)
    }

    /// A buffer holding this clock: STORAGE (timestep), UNIFORM (integrate), COPY_SRC/DST.
    pub fn buffer(&self, device: &wgpu::Device) -> wgpu::Buffer {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("clock"),
            contents: bytemuck::bytes_of(self),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        })
    }

    /// Overwrite the whole clock (tests, restarts).
    pub fn write(&self, queue: &wgpu::Queue, buf: &wgpu::Buffer) {
        queue.write_buffer(buf, 0, bytemuck::bytes_of(self));
    }

    /// Set the landing time only (t and the statistics stay the GPU's). Ordered before the
    /// next `queue.submit`.
    pub fn write_target(queue: &wgpu::Queue, buf: &wgpu::Buffer, target: f64) {
        let (hi, lo) = split_f64(target);
        queue.write_buffer(
            buf,
            offset_of!(Clock, target_hi) as u64,
            bytemuck::cast_slice(&[hi, lo]),
        );
    }

    /// Set dt_const and c_max only (adjacent fields).
    pub fn write_limits(queue: &wgpu::Queue, buf: &wgpu::Buffer, dt_const: f32, c_max: f32) {
        queue.write_buffer(
            buf,
            offset_of!(Clock, dt_const) as u64,
            bytemuck::cast_slice(&[dt_const, c_max]),
        );
    }

    /// Read the clock back (blocks until the GPU is done with what was submitted).
    pub fn read(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
        buf: &wgpu::Buffer,
    ) -> Clock {
        rb.read::<Clock>(device, queue, buf, 1)[0]
    }
}

/// Bytes of the Clock binding.
pub fn clock_size() -> u64 {
    std::mem::size_of::<Clock>() as u64
}

/// Bindings: 0 params (uniform), 1 kind, 2 vel, 3 acc (read), 4 maxima (2 x atomic<u32>,
/// owned here), 5 clock (read_write). One layout for the two pipelines.
pub struct TimeStep {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub reduce_pipeline: wgpu::ComputePipeline,
    pub choose_pipeline: wgpu::ComputePipeline,
    /// (max |v|, max |a|) as f32 bits, written by max_speed_accel, zeroed by time_step
    /// (created zeroed).
    pub maxima: wgpu::Buffer,
}

impl TimeStep {
    pub fn new(device: &wgpu::Device, wg: u32) -> TimeStep {
        let module = shader_module(device, "timestep", compose(shader::TIMESTEP, wg));
        let mut entries = vec![uniform_entry(0, params_uniform_size())];
        entries.extend((1..=3).map(|b| storage_entry(b, true)));
        entries.push(storage_entry(4, false));
        entries.push(storage_entry(5, false));
        let (layout, [reduce_pipeline, choose_pipeline]) = shared_layout_pipelines(
            device,
            &module,
            "timestep",
            &entries,
            ["max_speed_accel", "time_step"],
        );
        TimeStep {
            wg,
            reduce_pipeline,
            choose_pipeline,
            layout,
            maxima: storage_buffer(device, "dt maxima", 8),
        }
    }

    /// Reads `st.kind`, `st.vel`, `rates.acc`; advances `clock` (a `Clock::buffer`).
    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        rates: &GpuRates,
        clock: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        bind_group(
            device,
            "timestep",
            &self.layout,
            &[
                (0, &st.params),
                (1, &st.kind),
                (2, &st.vel),
                (3, &rates.acc),
                (4, &self.maxima),
                (5, clock),
            ],
        )
    }

    /// max_speed_accel over `n` particles, time_step: one step's dt and clock update.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.encode_reduction(pass, bg, n);
        pass.set_pipeline(&self.choose_pipeline);
        dispatch(pass, 1, 1);
    }

    /// max_speed_accel alone, into `maxima` (tests: `encode` leaves them zero).
    pub fn encode_reduction(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_bind_group(0, bg, &[]);
        pass.set_pipeline(&self.reduce_pipeline);
        dispatch_items(pass, n, self.wg);
    }
}
