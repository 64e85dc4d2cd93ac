//! The recordings of the two one-evaluation steps (`gpu::solver`'s module doc): the
//! leapfrog's and the staggered leapfrog's, with y^n in set k and y^{n+1} left in set o.

use super::GpuSolver;

impl GpuSolver {
    /// The leapfrog's step (module doc).
    pub(super) fn record_leapfrog_step(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        k: usize,
        filter: bool,
        prologue: bool,
    ) {
        let o = 1 - k;
        self.record_inflow(encoder, k);
        if prologue {
            self.grids[k].encode(&self.passes.grid, encoder);
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("leapfrog prologue"),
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
                .encode(&mut pass, &self.integrate_groups[k][2], self.n);
        }
        self.grids[o].encode(&self.passes.grid, encoder);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("kick"),
            timestamp_writes: None,
        });
        let g = &self.rate_groups[o];
        let [density, stress, momentum] = &g.gated;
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
            .encode(&mut pass, &self.integrate_groups[k][3], self.n);
    }

    /// The staggered leapfrog's step (`solver::schedule`, `cpu::CpuSolver`'s twin):
    ///   timestep(k) integrate(Drift, k -> o) | grid(o) | density(o) stress(o), gated |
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
        self.record_inflow(encoder, k);
        if prologue {
            self.grids[k].encode(&self.passes.grid, encoder);
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("staggered prologue"),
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
                label: Some("drift"),
                timestamp_writes: None,
            });
            self.passes
                .timestep
                .encode(&mut pass, &self.rate_groups[k].timestep, self.n);
            self.passes
                .integrate
                .encode(&mut pass, &self.integrate_groups[k][4], self.n);
        }
        self.grids[o].encode(&self.passes.grid, encoder);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("update and kick"),
            timestamp_writes: None,
        });
        let g = &self.rate_groups[o];
        let [density, stress, _] = &g.gated;
        if let (Some(d), Some(bg)) = (&self.passes.density_gradient, &g.gated_density_gradient) {
            d.encode(&mut pass, bg, self.n);
        }
        self.passes.density.encode(&mut pass, density, self.n);
        self.passes.stress.encode(&mut pass, stress, self.n);
        self.passes
            .integrate
            .encode(&mut pass, &self.integrate_groups[o][5], self.n);
        let (momentum, drag) = &self.rate_groups[k].staggered;
        self.passes.momentum.encode(&mut pass, momentum, self.n);
        if let (Some(d), Some(drag)) = (&self.passes.drag, drag) {
            d.encode(&mut pass, drag, self.n);
        }
        self.passes
            .integrate
            .encode(&mut pass, &self.integrate_groups[k][6], self.n);
    }
}
