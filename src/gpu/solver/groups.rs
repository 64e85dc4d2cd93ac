//! The bind groups of the rates computed from one particle set (`gpu::solver`'s schedule):
//! plain for the predictor-corrector and the leapfrog's prologue, gated by the clock for the
//! leapfrog's evaluation, and the implicit drag's on either set's velocities.

use super::Passes;
use crate::gpu::buffers::{GpuParticles, GpuRates};
use crate::gpu::grid::GpuGrid;

/// Bind groups of the rates computed from set k.
pub(super) struct RateGroups {
    /// None where the case has no soil (`solver::has_pass`).
    pub pore_transport: Option<wgpu::BindGroup>,
    /// None unless the case uses the renormalised delta-SPH.
    pub density_gradient: Option<wgpu::BindGroup>,
    pub density: wgpu::BindGroup,
    pub stress: wgpu::BindGroup,
    pub momentum: wgpu::BindGroup,
    /// The implicit drag on set k's own velocities (the predictor, the leapfrog's prologue)
    /// and on the other set's (the corrector: the start of the step's v^n); None with the
    /// explicit drag.
    pub drag: Option<[wgpu::BindGroup; 2]>,
    /// density, stress, momentum gated by the clock (the leapfrog's evaluation).
    pub gated: [wgpu::BindGroup; 3],
    /// The water's transport of the leapfrog's evaluation, gated.
    pub gated_pore_transport: Option<wgpu::BindGroup>,
    /// The density gradient of the leapfrog's evaluation, gated.
    pub gated_density_gradient: Option<wgpu::BindGroup>,
    /// The implicit drag of the leapfrog's evaluation: gated, on the half kick.
    pub gated_drag: Option<wgpu::BindGroup>,
    /// The staggered leapfrog's momentum and implicit drag of set k on the other set's grid
    /// (its positions are the same x^{n+1}), gated, on set k's own velocities v^{n+1/2}.
    pub staggered: (wgpu::BindGroup, Option<wgpu::BindGroup>),
    pub timestep: wgpu::BindGroup,
}

impl RateGroups {
    pub fn new(
        device: &wgpu::Device,
        passes: &Passes,
        sets: &[GpuParticles; 2],
        grids: &[GpuGrid; 2],
        rates: &GpuRates,
        clock: &wgpu::Buffer,
        k: usize,
    ) -> RateGroups {
        let (st, other, grid, gate) = (&sets[k], &sets[1 - k], &grids[k], Some(clock));
        let drag = passes.drag.as_ref();
        let gradient = passes.density_gradient.as_ref();
        let transport = passes.pore_transport.as_ref();
        RateGroups {
            pore_transport: transport.map(|t| t.bind(device, st, grid, rates, None)),
            density_gradient: gradient.map(|d| d.bind(device, st, grid, rates, None)),
            density: passes.density.bind(device, st, grid, rates, None),
            stress: passes.stress.bind(device, st, rates, None),
            momentum: passes.momentum.bind(device, st, grid, rates, None, None),
            drag: drag
                .map(|d| [None, Some(other)].map(|v| d.bind(device, st, grid, rates, v, None))),
            // The leapfrog's evaluation of set k: its drag reads the half kick, which the
            // kick-drift left in the other set.
            gated: [
                passes.density.bind(device, st, grid, rates, gate),
                passes.stress.bind(device, st, rates, gate),
                passes
                    .momentum
                    .bind(device, st, grid, rates, Some(other), gate),
            ],
            gated_pore_transport: transport.map(|t| t.bind(device, st, grid, rates, gate)),
            gated_density_gradient: gradient.map(|d| d.bind(device, st, grid, rates, gate)),
            gated_drag: drag.map(|d| d.bind(device, st, grid, rates, Some(other), gate)),
            staggered: (
                passes
                    .momentum
                    .bind(device, st, &grids[1 - k], rates, None, gate),
                drag.map(|d| d.bind(device, st, &grids[1 - k], rates, None, gate)),
            ),
            timestep: passes.timestep.bind(device, st, rates, clock),
        }
    }
}
