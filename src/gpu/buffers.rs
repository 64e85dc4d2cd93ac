//! The particle state on the GPU, structure of arrays as `state::State`, and the rates the
//! passes write (`cpu::Rates`).

use super::util::{storage_buffer, storage_init, uniform_init, Readback};
use crate::physics::Params;
use crate::solver::transport::FREE;
use crate::state::State;

/// Particle fields the passes read (one buffer per field).
pub struct GpuParticles {
    pub n: u32,
    /// Params uniform of the case.
    pub params: wgpu::Buffer,
    pub pos: wgpu::Buffer,
    /// Velocity and transport velocity (v.x, v.y, u.x, u.y) as vec4<f32>: the passes that
    /// read one read the other too (`state::State::vel_adv`).
    pub vel: wgpu::Buffer,
    /// Density and kinematic density (rho, rho_kin) as vec2<f32>: the gathers that read
    /// a soil neighbour's density read its porosity too (`state::State::rho_kin`).
    pub rho: wgpu::Buffer,
    pub pressure: wgpu::Buffer,
    /// Deviatoric stress (sxx, syy, sxy, szz) as vec4<f32>.
    pub stress: wgpu::Buffer,
    /// Kinds change only at the start of a step (inflow/outflow), so the two ping-pong sets
    /// of the solver share one kind buffer (`share_kind_pos0_and_id`).
    pub kind: wgpu::Buffer,
    /// Initial positions (`State::pos0`), by which the momentum pass finds the surface
    /// load's rows; on the GPU only permuted by `gpu::reorder` (a particle the inflow adds
    /// has a stale one: only soil is loaded). Shared by the two sets like `kind`.
    pub pos0: wgpu::Buffer,
    /// The particles' stable numbers (`State::id`): no pass reads them; `gpu::reorder`
    /// permutes them with the rest, and the host reads them back to know which particle
    /// sits in which slot. Shared by the two sets like `kind`.
    pub id: wgpu::Buffer,
    /// The case's `Params::drag`: with the implicit drag the momentum pass writes
    /// `GpuRates::acc_free` and the drag pass `acc` (`gpu::drag`).
    pub drag: u32,
}

impl GpuParticles {
    pub fn upload(device: &wgpu::Device, p: &Params, st: &State) -> GpuParticles {
        assert_eq!(
            p.n_particles as usize,
            st.len(),
            "Params::n_particles != state length"
        );
        GpuParticles {
            n: st.len() as u32,
            params: uniform_init(device, "params", p),
            pos: storage_init(device, "pos", &st.pos),
            vel: storage_init(device, "vel", &pack_velocities(st)),
            rho: storage_init(device, "rho", &pack_densities(st)),
            pressure: storage_init(device, "pressure", &st.pressure),
            stress: storage_init(device, "stress", &st.stress),
            kind: storage_init(device, "kind", &st.kind),
            pos0: storage_init(device, "pos0", &st.pos0),
            id: storage_init(device, "id", &st.id),
            drag: p.drag,
        }
    }

    /// Use `other`'s kind, pos0 and id buffers from now on (the two sets of a solver).
    pub fn share_kind_pos0_and_id(&mut self, other: &GpuParticles) {
        self.kind = other.kind.clone();
        self.pos0 = other.pos0.clone();
        self.id = other.id.clone();
    }
}

/// The GPU's `vel` records of a state: (v, u) per particle.
pub fn pack_velocities(st: &State) -> Vec<[f32; 4]> {
    st.vel
        .iter()
        .zip(&st.vel_adv)
        .map(|(v, u)| [v.x, v.y, u.x, u.y])
        .collect()
}

/// The GPU's `rho` records of a state: (rho, rho_kin) per particle.
pub fn pack_densities(st: &State) -> Vec<[f32; 2]> {
    st.rho
        .iter()
        .zip(&st.rho_kin)
        .map(|(&r, &k)| [r, k])
        .collect()
}

/// Rates of every particle (`cpu::Rates`), written by the gathers.
pub struct GpuRates {
    pub n: u32,
    /// (drho, seep) as vec2<f32>: the density rate (density pass, .x) and the upward local
    /// hydraulic gradient on soil-phase particles (momentum pass, .y), in one record so that
    /// the integrate pass, which reads both, stays within 16 storage bindings.
    pub drho_seep: wgpu::Buffer,
    /// The water's renormalised density gradient as vec2<f32> (density_gradient pass, read
    /// by the density pass; `cpu::density_gradient`).
    pub grad_rho: wgpu::Buffer,
    /// [dvx/dx, dvx/dy, dvy/dx, dvy/dy] as vec4<f32>.
    pub grad_v: wgpu::Buffer,
    pub pore_p: wgpu::Buffer,
    /// [n, v_s.x, v_s.y, f] at water particles as vec4<f32> (density pass;
    /// `solver::transport`).
    pub transport: wgpu::Buffer,
    /// Jaumann stress rate (sxx, syy, sxy, szz) as vec4<f32> (stress pass).
    pub dstress: wgpu::Buffer,
    /// Acceleration as vec2<f32> (momentum pass).
    pub acc: wgpu::Buffer,
    /// Total drag rate Lambda per particle as f32 (momentum pass; `physics::drag`).
    pub drag_rate: wgpu::Buffer,
    /// With the implicit drag: the acceleration without the drag as vec2<f32> (momentum
    /// pass), which the drag pass reads to write `acc`.
    pub acc_free: wgpu::Buffer,
}

impl GpuRates {
    pub fn new(device: &wgpu::Device, n: u32) -> GpuRates {
        let n64 = n as u64;
        GpuRates {
            n,
            drho_seep: storage_buffer(device, "drho_seep", n64 * 8),
            grad_rho: storage_buffer(device, "grad_rho", n64 * 8),
            grad_v: storage_buffer(device, "grad_v", n64 * 16),
            pore_p: storage_buffer(device, "pore_p", n64 * 4),
            // The free transport: what it stays where the case has no soil (no pass writes it).
            transport: storage_init(device, "transport", &vec![FREE; n as usize]),
            dstress: storage_buffer(device, "dstress", n64 * 16),
            acc: storage_buffer(device, "acc", n64 * 8),
            drag_rate: storage_buffer(device, "drag_rate", n64 * 4),
            acc_free: storage_buffer(device, "acc_free", n64 * 8),
        }
    }

    /// (drho, grad_v, pore_p) read back.
    #[allow(clippy::type_complexity)]
    pub fn read_density(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> (Vec<f32>, Vec<[f32; 4]>, Vec<f32>) {
        let n = self.n as usize;
        (
            self.read_drho_seep(device, queue, rb).0,
            rb.read(device, queue, &self.grad_v, n),
            rb.read(device, queue, &self.pore_p, n),
        )
    }

    /// (drho, seep) read back, each as one f32 per particle.
    pub fn read_drho_seep(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> (Vec<f32>, Vec<f32>) {
        let ds: Vec<[f32; 2]> = rb.read(device, queue, &self.drho_seep, self.n as usize);
        (
            ds.iter().map(|r| r[0]).collect(),
            ds.iter().map(|r| r[1]).collect(),
        )
    }

    /// The density gradient pass's output read back.
    pub fn read_grad_rho(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> Vec<[f32; 2]> {
        rb.read(device, queue, &self.grad_rho, self.n as usize)
    }

    /// The transport pass's output ([n, v_s.x, v_s.y, f]) read back.
    pub fn read_transport(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> Vec<[f32; 4]> {
        rb.read(device, queue, &self.transport, self.n as usize)
    }
}
