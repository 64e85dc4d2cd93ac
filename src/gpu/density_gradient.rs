//! The water's renormalised density gradient (shaders/density_gradient.wgsl), the GPU twin
//! of `cpu::density_gradient::density_gradient`. Bound only with `water.delta_form`
//! `"renormalised"` or `"renormalised_in_soil"` (`solver::renormalised_delta`); the density
//! pass reads its output.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::GpuGrid;
use super::shader;
use super::util::ParticlePass;

/// Bindings: 0 params (uniform); 1 pos, 2 rho, 3 kind, 4 start, 5 cand, 6 transport (read);
/// 7 grad_rho (write); 8 the gate (`util::ParticlePass`).
pub struct DensityGradient {
    pub pass: ParticlePass,
}

impl DensityGradient {
    pub fn new(device: &wgpu::Device, wg: u32) -> DensityGradient {
        DensityGradient {
            pass: ParticlePass::new(
                device,
                shader::DENSITY_GRADIENT,
                "density_gradient",
                wg,
                6,
                1,
            ),
        }
    }

    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        grid: &GpuGrid,
        out: &GpuRates,
        gate: Option<&wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        self.pass.bind(
            device,
            &[
                &st.params,
                &st.pos,
                &st.rho,
                &st.kind,
                &grid.start,
                &grid.cand,
                &out.transport,
                &out.grad_rho,
            ],
            gate,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }
}
