//! The order of a step, shared by both backends: the integrators and their stages, the
//! passes a step calls (as `bench --passes` reports them), the steps that filter the soil
//! first, and the rates the leapfrog carries from one step to the next.
//!
//! Predictor-corrector (Monaghan 1989, eqs. 31-35), two force evaluations F per step:
//!   F(y^n) -> dt -> Predictor: y^{n+1/2} -> F(y^{n+1/2}) -> Corrector: y^{n+1}
//! Leapfrog, kick-drift-kick (velocity Verlet; Bui et al. 2008 for soil), one F per step,
//! with F^n = F(y*^n) carried from the end of the previous step:
//!   dt from F^n -> KickDrift: x^{n+1} = x^n + dt u(v^n + dt/2 a^n), and for phi in
//!   (v, rho, rho_kin, S) the half kick phi^{n+1/2} = phi^n + dt/2 F^n kept, the predicted
//!   phi* = phi^n + dt F^n written -> F* = F(x^{n+1}, phi*) -> Kick: phi^{n+1} =
//!   phi^{n+1/2} + dt/2 F*; F* is the next step's F^n.
//! Staggered leapfrog, one F per step, F^n carried the same way: dt from F^n -> Drift:
//!   v^{n+1/2} = v^n + dt/2 a^n, x^{n+1} = x^n + dt u(v^{n+1/2}) -> the density, density
//!   gradient and stress rates at (x^{n+1}, v^{n+1/2}, phi^n) -> Update: phi^{n+1} = phi^n +
//!   dt F for phi in (rho, rho_kin, S), the EOS and the caps -> momentum [and drag] at
//!   (x^{n+1}, v^{n+1/2}, phi^{n+1}) -> StaggeredKick: v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}.
//! The density and the stress are coordinates the velocity drives, updated once per step on
//! the mid-step velocity: a sound wave (rho' = -omega v, v' = omega rho) is integrated by
//! Stormer-Verlet, which does not grow below omega dt = 2, where the leapfrog's grows by
//! about 0.4 (omega dt)^4 per step and needs the artificial viscosity to damp it.
//! The predicted phi* is where the pressure, the artificial viscosity, the viscous stress
//! and the Jaumann rotation are read; the drag reads the half kick's v^{n+1/2}: with the
//! predicted velocity a drag-dominated relative velocity is stable only below the explicit
//! drag limit (its amplification reaches 1 there, and the flagship blew up at cfl 0.3, where
//! that limit sets dt), with v^{n+1/2} below twice it, as in the predictor-corrector
//! (docs/model.md "Time integration"). The EOS, the Mohr-Coulomb return and the caps act on
//! phi* and phi^{n+1}, as on both stages of the predictor-corrector; the half kick is no
//! state and takes none of them.

use crate::physics::{
    Params, DELTA_HYDROSTATIC, DRAG_IMPLICIT, INTEGRATOR_LEAPFROG, INTEGRATOR_STAGGERED,
};
use glam::Vec2;

/// The passes of a step as `pass_times` (both backends) reports them, with the number of
/// calls one predictor-corrector step with the implicit drag makes of each (the module
/// doc's order).
pub const PASSES: [(&str, u32); 9] = [
    ("grid", 2),
    ("pore_transport", 2),
    ("density_gradient", 2),
    ("density_strain_rate", 2),
    ("stress_rate", 2),
    ("momentum", 2),
    ("drag", 2),
    ("time_step", 1),
    ("integrate", 2),
];

/// `PASSES` with the calls per step of the case's integrator and drag: the leapfrog
/// evaluates the rates (grid, density, stress, momentum, drag) once and integrates twice,
/// the staggered leapfrog three times (drift, update, kick); the explicit drag has no drag
/// pass (the momentum pass adds it).
pub fn passes(p: &Params) -> Vec<(&'static str, u32)> {
    PASSES
        .iter()
        .filter(|(name, _)| has_pass(p, name))
        .map(|&(name, calls)| {
            let calls = match (leapfrog(p), name) {
                (false, _) => calls,
                (true, "integrate") if staggered(p) => 3,
                (true, "integrate") => calls,
                (true, _) => 1,
            };
            (name, calls)
        })
        .collect()
}

/// Whether a step of the case runs the pass `name` of `PASSES` (the drag pass only with the
/// implicit drag, the density gradient only for the renormalised delta-SPH, the water's
/// transport only where there is soil).
pub fn has_pass(p: &Params, name: &str) -> bool {
    match name {
        "pore_transport" => p.no_porous == 0,
        "drag" => p.drag == DRAG_IMPLICIT,
        "density_gradient" => renormalised_delta(p),
        _ => true,
    }
}

/// Whether the case's delta-SPH needs the density gradient (`cpu::density_gradient`).
pub fn renormalised_delta(p: &Params) -> bool {
    p.delta_w > 0.0 && p.delta_form != DELTA_HYDROSTATIC
}

/// Force evaluations (momentum passes) per step.
pub fn force_evaluations(p: &Params) -> u32 {
    if leapfrog(p) {
        1
    } else {
        2
    }
}

/// Whether the case's scheme evaluates the rates once per step and carries them (the
/// leapfrog and the staggered leapfrog).
pub fn leapfrog(p: &Params) -> bool {
    p.integrator == INTEGRATOR_LEAPFROG || p.integrator == INTEGRATOR_STAGGERED
}

/// Whether the case runs the staggered leapfrog (`cpu::CpuSolver::staggered_stages`).
pub fn staggered(p: &Params) -> bool {
    p.integrator == INTEGRATOR_STAGGERED
}

/// Which stage: the predictor starts from y^n with F(y^n); the corrector starts from y^n
/// with F(y^{n+1/2}) and finishes the step. The leapfrog's KickDrift starts from y^n with
/// F^n, writes the predicted state and keeps the half kick in its start state; its Kick
/// starts from the half kick with F* and finishes the step (module doc).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Stage {
    Predictor,
    Corrector,
    KickDrift,
    Kick,
    Drift,
    Update,
    StaggeredKick,
}

/// Steps between reorderings of the particles into cell order (both backends, at the start
/// of the step, after the inflow: `cpu::CpuSolver::step`, `gpu::reorder`).
pub const REORDER_EVERY: u64 = 50;

/// Whether the step that starts after `steps` completed steps puts the particles in cell
/// order first.
pub fn is_reorder_step(steps: u64) -> bool {
    steps.is_multiple_of(REORDER_EVERY)
}

/// Whether the step that starts after `steps` completed steps filters first.
pub fn is_filter_step(steps: u64, p: &Params) -> bool {
    p.filter_every > 0 && steps > 0 && steps.is_multiple_of(p.filter_every as u64)
}

/// The rates the leapfrog carries between steps (what its KickDrift and the time step
/// read), per particle in the solver's order; a checkpoint stores them so that a resumed
/// run continues bit for bit. Empty for the predictor-corrector, which recomputes its
/// rates from the state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Carried {
    pub acc: Vec<Vec2>,
    pub drho: Vec<f32>,
    pub dstress: Vec<[f32; 4]>,
    pub transport: Vec<[f32; 4]>,
}

/// f32s per particle in `Carried::to_bytes`.
const CARRIED_F32: usize = 11;

impl Carried {
    pub fn len(&self) -> usize {
        self.drho.len()
    }

    pub fn is_empty(&self) -> bool {
        self.drho.is_empty()
    }

    /// The arrays one after another (acc, drho, dstress, transport), f32 bits.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(self.len() * CARRIED_F32 * 4);
        b.extend_from_slice(bytemuck::cast_slice(&self.acc));
        b.extend_from_slice(bytemuck::cast_slice(&self.drho));
        b.extend_from_slice(bytemuck::cast_slice(&self.dstress));
        b.extend_from_slice(bytemuck::cast_slice(&self.transport));
        b
    }

    /// The inverse of `to_bytes` for `n` particles.
    pub fn from_bytes(b: &[u8], n: usize) -> Result<Carried, String> {
        if b.len() != n * CARRIED_F32 * 4 {
            return Err(format!(
                "carried rates of {} bytes in the checkpoint, expected {} for {n} particles",
                b.len(),
                n * CARRIED_F32 * 4
            ));
        }
        let (acc, rest) = b.split_at(n * 8);
        let (drho, rest) = rest.split_at(n * 4);
        let (dstress, transport) = rest.split_at(n * 16);
        Ok(Carried {
            acc: bytemuck::pod_collect_to_vec(acc),
            drho: bytemuck::pod_collect_to_vec(drho),
            dstress: bytemuck::pod_collect_to_vec(dstress),
            transport: bytemuck::pod_collect_to_vec(transport),
        })
    }
}
