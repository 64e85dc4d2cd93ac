//! Integration in both schemes of `solver::schedule` with the equations of state and the
//! Mohr-Coulomb return in the same pass (shaders/integrate.wgsl), the GPU twin of
//! `cpu::integrate::integrate` with its per-particle `solver::eos::eos_particle` (and, in
//! the leapfrog's KickDrift, `cpu::integrate::keep_half`, written into `start`). Reads y^n (`start`) and
//! the rates, writes `out` (another `GpuParticles`: ping-pong); dt comes from the clock
//! (`timestep::Clock`, bound as a uniform). Every particle's out fields are written: walls,
//! pile and held soil (and every particle when dt = 0) are copied from `start`.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::params_uniform_size;
use super::shader::{self, compose};
use super::timestep::clock_size;
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_entry, uniform_entry,
    uniform_init,
};
pub use crate::solver::Stage;

/// The stages in the order of their WGSL codes (`Stage` uniform: 0 predictor, 1
/// corrector, 2 kick-drift, 3 kick, 4 drift, 5 update, 6 staggered kick).
pub const STAGES: [Stage; 7] = [
    Stage::Predictor,
    Stage::Corrector,
    Stage::KickDrift,
    Stage::Kick,
    Stage::Drift,
    Stage::Update,
    Stage::StaggeredKick,
];

/// The position of `stage` in `STAGES` (and its WGSL code).
pub fn stage_index(stage: Stage) -> usize {
    match stage {
        Stage::Predictor => 0,
        Stage::Corrector => 1,
        Stage::KickDrift => 2,
        Stage::Kick => 3,
        Stage::Drift => 4,
        Stage::Update => 5,
        Stage::StaggeredKick => 6,
    }
}

/// Bindings: 0 params, 1 stage, 2 clock (uniforms); start 3 pos, 4 vel, 5 rho, 6 pressure,
/// 7 stress (read; pos, vel, rho and stress written by KickDrift: the half kick), 8 kind
/// (read and written: the erosion law); rates 9 (drho, seep), 10 dstress, 11 acc, 18
/// transport (read); out 12 pos, 13 vel, 14 rho, 15 pressure, 16 stress (write); 17 the
/// residuals of the compensated sums (`state::State::residual`; one buffer for both sets,
/// read and written). 16 storage buffers.
pub struct Integrate {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
    /// Stage uniforms, in the order of `STAGES`.
    pub stages: [wgpu::Buffer; 7],
}

/// Storage buffers the pass binds (the most of any pass).
pub const INTEGRATE_STORAGE_BUFFERS: u32 = 16;

impl Integrate {
    pub fn new(device: &wgpu::Device, wg: u32) -> Integrate {
        let module = shader_module(device, "integrate", compose(shader::INTEGRATE, wg));
        let mut entries = vec![
            uniform_entry(0, params_uniform_size()),
            uniform_entry(1, 16),
            uniform_entry(2, clock_size()),
        ];
        entries.extend((3..=7).map(|b| storage_entry(b, b == 6)));
        entries.push(storage_entry(8, false));
        entries.extend((9..=11).map(|b| storage_entry(b, true)));
        entries.extend((12..=16).map(|b| storage_entry(b, false)));
        entries.push(storage_entry(17, false));
        entries.push(storage_entry(18, true));
        let (layout, pipeline) = compute_pipeline(device, &module, "integrate", &entries);
        let stages = STAGES.map(|stage| {
            let code = [stage_index(stage) as u32, 0, 0, 0];
            uniform_init(device, &format!("stage {stage:?}"), &code)
        });
        Integrate {
            wg,
            layout,
            pipeline,
            stages,
        }
    }

    /// One bind group per stage and ping-pong direction: `start` (y^n) and `rates` in,
    /// `out` written; `clock` is the `Clock::buffer` that `TimeStep` advances; `residual`
    /// the compensated sums' residuals (`GpuResidual`).
    #[allow(clippy::too_many_arguments)]
    pub fn bind(
        &self,
        device: &wgpu::Device,
        stage: Stage,
        clock: &wgpu::Buffer,
        start: &GpuParticles,
        rates: &GpuRates,
        out: &GpuParticles,
        residual: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        let stage_buf = &self.stages[stage_index(stage)];
        bind_group(
            device,
            "integrate",
            &self.layout,
            &[
                (0, &start.params),
                (1, stage_buf),
                (2, clock),
                (3, &start.pos),
                (4, &start.vel),
                (5, &start.rho),
                (6, &start.pressure),
                (7, &start.stress),
                (8, &start.kind),
                (9, &rates.drho_seep),
                (10, &rates.dstress),
                (11, &rates.acc),
                (12, &out.pos),
                (13, &out.vel),
                (14, &out.rho),
                (15, &out.pressure),
                (16, &out.stress),
                (17, residual),
                (18, &rates.transport),
            ],
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}
