//! Density rate, velocity gradient and pore pressure (shaders/density.wgsl), the GPU twin of
//! `cpu::density::density_strain_rate`.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::{params_uniform_size, GpuGrid};
use super::shader::{self, compose};
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_entry, uniform_entry,
};

pub struct DensityStrainRate {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl DensityStrainRate {
    pub fn new(device: &wgpu::Device, wg: u32) -> DensityStrainRate {
        let module = shader_module(device, "density", compose(shader::DENSITY, wg));
        let mut entries = vec![uniform_entry(0, params_uniform_size())];
        entries.extend((1..=7).map(|b| storage_entry(b, true)));
        entries.extend((8..=10).map(|b| storage_entry(b, false)));
        let (layout, pipeline) = compute_pipeline(device, &module, "density_strain_rate", &entries);
        DensityStrainRate {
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
        out: &GpuRates,
    ) -> wgpu::BindGroup {
        bind_group(
            device,
            "density_strain_rate",
            &self.layout,
            &[
                (0, &st.params),
                (1, &st.pos),
                (2, &st.vel),
                (3, &st.rho),
                (4, &st.pressure),
                (5, &st.kind),
                (6, &grid.start),
                (7, &grid.sorted),
                (8, &out.drho),
                (9, &out.grad_v),
                (10, &out.pore_p),
            ],
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}
