//! Soil filter (shaders/filter.wgsl), the GPU twin of `cpu::filter::soil_filter`: the
//! linear moving-least-squares fit of the soil density and deviatoric stress (the Shepard
//! average where the neighbourhood is too thin) at the start of every `filter_every`-th
//! step. Recorded only for a case with `filter_every > 0`.

use super::buffers::GpuParticles;
use super::grid::GpuGrid;
use super::shader;
use super::util::ParticlePass;

/// Bindings: 0 params (uniform); 1 clock, 2 pos, 3 rho, 4 pressure, 5 stress, 6 kind,
/// 7 start, 8 cand (read); 9 rho, 10 pressure, 11 stress of the other set (write).
pub struct SoilFilter {
    pub pass: ParticlePass,
}

impl SoilFilter {
    pub fn new(device: &wgpu::Device, wg: u32) -> SoilFilter {
        SoilFilter {
            pass: ParticlePass::new(device, shader::FILTER, "soil_filter", wg, 8, 3),
        }
    }

    /// Reads set `st` and its grid, writes `out`'s rho, pressure and stress.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        clock: &wgpu::Buffer,
        st: &GpuParticles,
        grid: &GpuGrid,
        out: &GpuParticles,
    ) -> wgpu::BindGroup {
        self.pass.bind(
            device,
            &[
                &st.params,
                clock,
                &st.pos,
                &st.rho,
                &st.pressure,
                &st.stress,
                &st.kind,
                &grid.start,
                &grid.cand,
                &out.rho,
                &out.pressure,
                &out.stress,
            ],
            None,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }

    /// After `encode`: copy the filtered fields from `out` back into `st`.
    pub fn copy_back(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        out: &GpuParticles,
        st: &GpuParticles,
    ) {
        for (src, dst) in [
            (&out.rho, &st.rho),
            (&out.pressure, &st.pressure),
            (&out.stress, &st.stress),
        ] {
            encoder.copy_buffer_to_buffer(src, 0, dst, 0, src.size());
        }
    }
}
