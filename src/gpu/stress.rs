//! Soil stress rate (shaders/stress.wgsl), the GPU twin of `cpu::stress::stress_rate`: the
//! Jaumann rate of every free-soil particle from its stress and velocity gradient, zero for
//! the other kinds.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::params_uniform_size;
use super::shader::{self, compose};
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_entry, uniform_entry,
};

/// Bindings: 0 params (uniform), 1 stress, 2 kind, 3 grad_v (read), 4 dstress (write).
pub struct StressRate {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl StressRate {
    pub fn new(device: &wgpu::Device, wg: u32) -> StressRate {
        let module = shader_module(device, "stress", compose(shader::STRESS, wg));
        let entries = [
            uniform_entry(0, params_uniform_size()),
            storage_entry(1, true),
            storage_entry(2, true),
            storage_entry(3, true),
            storage_entry(4, false),
        ];
        let (layout, pipeline) = compute_pipeline(device, &module, "stress_rate", &entries);
        StressRate {
            wg,
            layout,
            pipeline,
        }
    }

    /// Reads `st` (stress, kind) and `rates.grad_v`; writes `rates.dstress`.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        rates: &GpuRates,
    ) -> wgpu::BindGroup {
        bind_group(
            device,
            "stress_rate",
            &self.layout,
            &[
                (0, &st.params),
                (1, &st.stress),
                (2, &st.kind),
                (3, &rates.grad_v),
                (4, &rates.dstress),
            ],
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}
