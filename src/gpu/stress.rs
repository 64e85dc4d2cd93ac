//! Soil stress rate (shaders/stress.wgsl), the GPU twin of `cpu::stress::stress_rate`: the
//! Jaumann rate of every free-soil particle from its stress and velocity gradient, zero for
//! the other kinds.

use super::buffers::{GpuParticles, GpuRates};
use super::shader;
use super::util::ParticlePass;

/// Bindings: 0 params (uniform), 1 stress, 2 kind, 3 grad_v (read), 4 dstress (write), 5 the
/// gate (`util::ParticlePass`).
pub struct StressRate {
    pub pass: ParticlePass,
}

impl StressRate {
    pub fn new(device: &wgpu::Device, wg: u32) -> StressRate {
        StressRate {
            pass: ParticlePass::new(device, shader::STRESS, "stress_rate", wg, 3, 1),
        }
    }

    /// Reads `st` (stress, kind) and `rates.grad_v`; writes `rates.dstress`.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        rates: &GpuRates,
        gate: Option<&wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        self.pass.bind(
            device,
            &[
                &st.params,
                &st.stress,
                &st.kind,
                &rates.grad_v,
                &rates.dstress,
            ],
            gate,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }
}
