//! The implicit drag (shaders/drag.wgsl), the GPU twin of `cpu::drag::drag`: reads the
//! evaluated set's positions and densities, the drag's velocities (`vel`, possibly the
//! other set's: `gpu::solver`), the grid, the transport and the momentum pass's `acc_free`
//! and `drag_rate`; writes `acc` (acc_free plus the drag). Bound only with
//! `run.drag = "implicit"`.
//!
//! Ten storage bindings (nine read, one written), the Params uniform and the gate.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::GpuGrid;
use super::shader;
use super::util::ParticlePass;

/// Storage buffers the drag pass binds (nine read, one written).
pub const STORAGE_BINDINGS: u32 = 10;

/// Bindings: 0 params (uniform); 1 pos, 2 the drag's vel, 3 rho, 4 kind, 5 start, 6 cand,
/// 7 transport, 8 acc_free, 9 drag_rate (read); 10 acc (write); 11 the gate
/// (`util::ParticlePass`).
pub struct Drag {
    pub pass: ParticlePass,
}

impl Drag {
    pub fn new(device: &wgpu::Device, wg: u32) -> Drag {
        Drag {
            pass: ParticlePass::new(device, shader::DRAG, "drag", wg, 9, 1),
        }
    }

    /// `drag`: the set whose velocities the drag reads (None: `st`'s).
    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        grid: &GpuGrid,
        rates: &GpuRates,
        drag: Option<&GpuParticles>,
        gate: Option<&wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        self.pass.bind(
            device,
            &[
                &st.params,
                &st.pos,
                &drag.unwrap_or(st).vel,
                &st.rho,
                &st.kind,
                &grid.start,
                &grid.cand,
                &rates.transport,
                &rates.acc_free,
                &rates.drag_rate,
                &rates.acc,
            ],
            gate,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }
}
