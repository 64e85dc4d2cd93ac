//! The recordings of the two one-evaluation steps (`gpu::solver`'s module doc): the
//! leapfrog's and the staggered leapfrog's, with y^n in set k and y^{n+1} left in set o.

use super::GpuSolver;
use crate::gpu::integrate::Stage;

impl GpuSolver {
    /// What both one-evaluation steps record first after the inflow
    /// (`cpu::CpuSolver::one_evaluation_start`'s twin): F^n of set k when `prologue`, the soil filter when `filter`, then
    /// timestep(k) integrate(`stage`, k -> o) | grid(o).
    fn record_one_evaluation_start(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        k: usize,
        filter: bool,
        prologue: bool,
        stage: Stage,
    ) {
        if prologue {
            self.grids[k].encode(&self.passes.grid, encoder);
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("one-evaluation prologue"),
                timestamp_writes: None,
            });
            self.record_rates(&mut pass, k, false);
        }
        if filter {
            self.grids[k].encode(&self.passes.grid, encoder);
            self.record_filter(encoder, k, filter);
        }
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("kick-drift"),
                timestamp_writes: None,
            });
            self.passes
                .timestep
                .encode(&mut pass, &self.rate_groups[k].timestep, self.n);
            self.passes
                .integrate
                .encode(&mut pass, self.integrate_group(k, stage), self.n);
        }
        self.grids[1 - k].encode(&self.passes.grid, encoder);
    }

    /// The leapfrog's step (module doc).
    pub(super) fn record_leapfrog_step(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        k: usize,
        filter: bool,
        prologue: bool,
    ) {
        let o = 1 - k;
        self.record_one_evaluation_start(encoder, k, filter, prologue, Stage::KickDrift);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("kick"),
            timestamp_writes: None,
        });
        let g = &self.rate_groups[o];
        let [density, stress, momentum] = &g.gated;
        if let (Some(t), Some(bg)) = (&self.passes.pore_transport, &g.gated_pore_transport) {
            t.encode(&mut pass, bg, self.n);
        }
        if let (Some(d), Some(bg)) = (&self.passes.density_gradient, &g.gated_density_gradient) {
            d.encode(&mut pass, bg, self.n);
        }
        self.passes.density.encode(&mut pass, density, self.n);
        self.passes.stress.encode(&mut pass, stress, self.n);
        self.passes.momentum.encode(&mut pass, momentum, self.n);
        if let (Some(d), Some(drag)) = (&self.passes.drag, &g.gated_drag) {
            d.encode(&mut pass, drag, self.n);
        }
        self.passes
            .integrate
            .encode(&mut pass, self.integrate_group(k, Stage::Kick), self.n);
    }

    /// The staggered leapfrog's step (`solver::schedule`, `cpu::CpuSolver`'s twin):
    ///   timestep(k) integrate(Drift, k -> o) | grid(o) | pore_transport(o) density(o) stress(o), gated |
    ///   integrate(Update, o -> k) momentum(k on grid o) [drag(k)], gated |
    ///   integrate(StaggeredKick, k -> o)
    pub(super) fn record_staggered_step(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        k: usize,
        filter: bool,
        prologue: bool,
    ) {
        let o = 1 - k;
        self.record_one_evaluation_start(encoder, k, filter, prologue, Stage::Drift);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("update and kick"),
            timestamp_writes: None,
        });
        let g = &self.rate_groups[o];
        let [density, stress, _] = &g.gated;
        if let (Some(t), Some(bg)) = (&self.passes.pore_transport, &g.gated_pore_transport) {
            t.encode(&mut pass, bg, self.n);
        }
        if let (Some(d), Some(bg)) = (&self.passes.density_gradient, &g.gated_density_gradient) {
            d.encode(&mut pass, bg, self.n);
        }
        self.passes.density.encode(&mut pass, density, self.n);
        self.passes.stress.encode(&mut pass, stress, self.n);
        self.passes
            .integrate
            .encode(&mut pass, self.integrate_group(o, Stage::Update), self.n);
        let (momentum, drag) = &self.rate_groups[k].staggered;
        self.passes.momentum.encode(&mut pass, momentum, self.n);
        if let (Some(d), Some(drag)) = (&self.passes.drag, drag) {
            d.encode(&mut pass, drag, self.n);
        }
        self.passes.integrate.encode(
            &mut pass,
            self.integrate_group(k, Stage::StaggeredKick),
            self.n,
        );
    }
}
