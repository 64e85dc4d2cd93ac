//! Momentum of water and soil (shaders/momentum.wgsl), the GPU twin of
//! `cpu::momentum::momentum`: reads the state, the grid and the density pass's `grad_v` and
//! `pore_p`, writes `acc` (gravity included, zero for fixed kinds) and `seep` (the upward local
//! hydraulic gradient on soil-phase particles, for the erosion law). The drag reads the
//! velocities of `drag` (the leapfrog's half kick, `solver::schedule`), else of `st`.
//!
//! `drag_rate` (each particle's total drag rate). With `run.drag = "implicit"` the drag is
//! left to `gpu::drag` and the acceleration goes to `acc_free`.
//!
//! Fifteen storage bindings (twelve read, three written), the Params uniform and the gate.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::GpuGrid;
use super::shader;
use super::util::ParticlePass;

/// Storage buffers the momentum pass binds (thirteen read, three written).
pub const STORAGE_BINDINGS: u32 = 16;

/// Bindings: 0 params (uniform); 1 pos, 2 vel, 3 rho, 4 pressure, 5 stress, 6 kind, 7 start,
/// 8 cand, 9 grad_v, 10 pore_p, 11 transport, 12 the drag's vel, 13 pos0 (the load's rows)
/// (read); 14 acc (acc_free with the implicit drag), 15 seep (.y of `drho_seep`), 16
/// drag_rate (write); 17 the gate (`util::ParticlePass`).
pub struct Momentum {
    pub pass: ParticlePass,
}

impl Momentum {
    pub fn new(device: &wgpu::Device, wg: u32) -> Momentum {
        Momentum {
            pass: ParticlePass::new(device, shader::MOMENTUM, "momentum", wg, 13, 3),
        }
    }

    /// `drag`: the set whose velocities the drag reads (None: `st`'s).
    #[allow(clippy::too_many_arguments)]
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
                &st.vel,
                &st.rho,
                &st.pressure,
                &st.stress,
                &st.kind,
                &grid.start,
                &grid.cand,
                &rates.grad_v,
                &rates.pore_p,
                &rates.transport,
                &drag.unwrap_or(st).vel,
                &st.pos0,
                if implicit_drag(st) {
                    &rates.acc_free
                } else {
                    &rates.acc
                },
                &rates.drho_seep,
                &rates.drag_rate,
            ],
            gate,
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        self.pass.encode(pass, bg, n);
    }
}

/// Whether the case of `st` takes the implicit drag (`physics::drag`).
fn implicit_drag(st: &GpuParticles) -> bool {
    st.drag == crate::physics::DRAG_IMPLICIT
}
