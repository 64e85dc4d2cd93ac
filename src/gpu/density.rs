//! Density rate, velocity gradient and pore pressure (shaders/density.wgsl), the GPU twin of
//! `cpu::density::density_strain_rate`.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::GpuGrid;
use super::shader;
use super::util::ParticlePass;

/// Bindings: 0 params (uniform); 1 pos, 2 vel, 3 rho, 4 pressure, 5 kind, 6 start, 7 cand,
/// 8 grad_rho (read; only with the renormalised delta-SPH, `gpu::density_gradient`); 9 drho
/// (.x of `drho_seep`), 10 grad_v, 11 pore_p (write); 12 the gate (`util::ParticlePass`).
/// `vel` holds (v, u), u of this evaluation's transport (`gpu::pore_transport`).
pub struct DensityStrainRate {
    pub pass: ParticlePass,
}

impl DensityStrainRate {
    pub fn new(device: &wgpu::Device, wg: u32) -> DensityStrainRate {
        DensityStrainRate {
            pass: ParticlePass::new(device, shader::DENSITY, "density_strain_rate", wg, 8, 3),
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
                &st.vel,
                &st.rho,
                &st.pressure,
                &st.kind,
                &grid.start,
                &grid.cand,
                &out.grad_rho,
                &out.drho_seep,
                &out.grad_v,
                &out.pore_p,
            ],
            gate,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }
}
