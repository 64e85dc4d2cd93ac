//! Momentum of water and soil (shaders/momentum.wgsl), the GPU twin of
//! `cpu::momentum::momentum`: reads the state, the grid and the density pass's `grad_v` and
//! `pore_p`, writes `acc` (gravity included, zero for fixed kinds).
//!
//! Eleven storage bindings (ten read, one written) and the Params uniform.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::{params_uniform_size, GpuGrid};
use super::shader::{self, compose};
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_entry, uniform_entry,
};

/// Storage buffers the momentum pass binds (the most of any pass).
pub const STORAGE_BINDINGS: u32 = 11;

pub struct Momentum {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl Momentum {
    pub fn new(device: &wgpu::Device, wg: u32) -> Momentum {
        let module = shader_module(device, "momentum", compose(shader::MOMENTUM, wg));
        let mut entries = vec![uniform_entry(0, params_uniform_size())];
        entries.extend((1..=10).map(|b| storage_entry(b, true)));
        entries.push(storage_entry(11, false));
        let (layout, pipeline) = compute_pipeline(device, &module, "momentum", &entries);
        Momentum {
            wg,
            layout,
            pipeline,
        }
    }

    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        grid: &GpuGrid,
        rates: &GpuRates,
    ) -> wgpu::BindGroup {
        bind_group(
            device,
            "momentum",
            &self.layout,
            &[
                (0, &st.params),
                (1, &st.pos),
                (2, &st.vel),
                (3, &st.rho),
                (4, &st.pressure),
                (5, &st.stress),
                (6, &st.kind),
                (7, &grid.start),
                (8, &grid.sorted),
                (9, &rates.grad_v),
                (10, &rates.pore_p),
                (11, &rates.acc),
            ],
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}
