//! The water's transport and transport velocity at the evaluation's positions
//! (shaders/pore_transport.wgsl), the GPU twin of `cpu::pore_transport::pore_transport`: the
//! first pass of every evaluation after the grid; the density pass reads the u it writes.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::GpuGrid;
use super::shader;
use super::util::ParticlePass;

/// Bindings: 0 params (uniform); 1 pos, 2 rho, 3 kind, 4 start, 5 cand (read); 6 vel (the
/// water's u written into .zw), 7 transport (write); 8 the gate (`util::ParticlePass`).
pub struct PoreTransport {
    pub pass: ParticlePass,
}

impl PoreTransport {
    pub fn new(device: &wgpu::Device, wg: u32) -> PoreTransport {
        PoreTransport {
            pass: ParticlePass::new(device, shader::PORE_TRANSPORT, "pore_transport", wg, 5, 2),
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
                &st.vel,
                &out.transport,
            ],
            gate,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }
}
