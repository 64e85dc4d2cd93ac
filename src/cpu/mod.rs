//! The CPU reference solver: the same passes, with the same names and in the same order, as
//! the WGSL shaders. Parallel over particles with rayon; every sum is a gather in a fixed
//! neighbour order, so results do not depend on the thread count.
//!
//! One step (predictor-corrector, eqs. 31-35):
//!   [grid -> soil_filter, every `filter_every` steps ->]
//!   grid -> pore_transport -> density_strain_rate -> stress_rate -> momentum -> time_step ->
//!   integrate(Predictor) -> grid -> pore_transport -> density_strain_rate -> stress_rate ->
//!   momentum -> integrate(Corrector)
//! (with `water.delta_form = "renormalised"` density_gradient before each
//! density_strain_rate)
//! or (leapfrog, `solver::schedule`, the rates carried from the step before)
//!   [grid -> soil_filter ->] time_step -> integrate(KickDrift), keep_half -> grid ->
//!   pore_transport -> density_strain_rate -> stress_rate -> momentum -> integrate(Kick)
//! or (staggered leapfrog, the same carried rates)
//!   [grid -> soil_filter ->] time_step -> integrate(Drift) -> grid -> pore_transport ->
//!   density_strain_rate -> stress_rate -> integrate(Update) -> momentum ->
//!   integrate(StaggeredKick)
//! with `run.drag = "implicit"` the drag pass (`drag`) after each momentum, and the EOS and
//! the Mohr-Coulomb return at the end of each integrate. The step itself is
//! `solver::CpuSolver::step`; this module owns the per-particle rates the passes write.

pub mod density;
pub mod density_gradient;
pub mod drag;
pub mod driver;
pub mod filter;
pub mod grid;
pub mod inflow;
pub mod integrate;
pub mod momentum;
pub mod pore_transport;
pub mod solver;
pub mod stress;
pub mod timestep;

pub use driver::cpu_advance;
pub use solver::CpuSolver;

use crate::physics::{drag_coefficient, is_porous, skeleton_porosity, Params, KIND_WATER};
use crate::solver::transport::FREE;
use crate::solver::Carried;
use crate::state::{reorder, State};
use glam::Vec2;
use rayon::prelude::*;

/// Rates and per-stage auxiliaries of every particle.
#[derive(Debug, Clone, Default)]
pub struct Rates {
    pub drho: Vec<f32>,
    /// Velocity gradient [dvx/dx, dvx/dy, dvy/dx, dvy/dy].
    pub grad_v: Vec<[f32; 4]>,
    /// Pore-water pressure interpolated at soil particles.
    pub pore_p: Vec<f32>,
    /// At water particles: [n, v_s.x, v_s.y, f/n̄], the porosity and the skeleton's
    /// velocity there, from which the transport velocity follows, and the drag's factor
    /// (`solver::transport`; written by `pore_transport`); `FREE` elsewhere.
    pub transport: Vec<[f32; 4]>,
    pub dstress: Vec<[f32; 4]>,
    pub acc: Vec<Vec2>,
    /// Upward local hydraulic gradient on soil-phase particles (momentum pass), for the
    /// erosion law.
    pub seep: Vec<f32>,
    /// Each water and soil-phase particle's total drag rate Lambda [1/s] (momentum pass;
    /// `physics::drag`), zero elsewhere.
    pub drag_rate: Vec<f32>,
    /// With `run.drag = "implicit"`: the accelerations without the drag, which the drag
    /// pass reads (momentum pass; `acc` then holds the drag pass's sum).
    pub acc_free: Vec<Vec2>,
    /// At water particles, the renormalised density gradient (`density_gradient`, with
    /// `water.delta_form = "renormalised"`; empty otherwise).
    pub grad_rho: Vec<Vec2>,
    /// CPU only, this stage's `particle_terms` (written by the density and the momentum
    /// pass before their gathers).
    pub terms: Vec<[f32; 4]>,
    /// CPU only, the momentum pass's stress over density squared of each particle: water
    /// [P, tau_xx, tau_yy, tau_xy] / rho^2, soil phase [sigma_xx, sigma_yy, sigma_xy, 0] /
    /// rho_kin^2 (`cpu::momentum`).
    pub stress_r2: Vec<[f32; 4]>,
}

/// Per-particle terms that the gathers read for every neighbour, computed once per pass
/// instead of once per pair (the same values, so the same sums): [V, n, D, 0] with the
/// volume V = m / rho of a water particle and m / rho_kin of a porous one (soil phase and
/// held soil), and of a porous particle its skeleton porosity n (`skeleton_porosity`) and
/// drag coefficient D (`drag_coefficient`); zero for walls and idle slots.
pub fn particle_terms(st: &State, p: &Params, out: &mut Vec<[f32; 4]>) {
    out.resize(st.len(), [0.0; 4]);
    out.par_iter_mut()
        .enumerate()
        .for_each(|(i, t)| *t = particle_term(st, i, p));
}

/// `particle_terms` of particle i.
#[inline]
pub fn particle_term(st: &State, i: usize, p: &Params) -> [f32; 4] {
    let k = st.kind[i];
    if k == KIND_WATER {
        [p.mass_w / st.rho[i], 0.0, 0.0, 0.0]
    } else if is_porous(k) {
        let n = skeleton_porosity(st.rho_kin[i], p);
        [p.mass_s / st.rho_kin[i], n, drag_coefficient(n, p), 0.0]
    } else {
        [0.0; 4]
    }
}

impl Rates {
    pub fn new(n: usize) -> Rates {
        Rates {
            drho: vec![0.0; n],
            grad_v: vec![[0.0; 4]; n],
            pore_p: vec![0.0; n],
            transport: vec![FREE; n],
            dstress: vec![[0.0; 4]; n],
            acc: vec![Vec2::ZERO; n],
            seep: vec![0.0; n],
            drag_rate: vec![0.0; n],
            acc_free: vec![Vec2::ZERO; n],
            grad_rho: Vec::new(),
            terms: vec![[0.0; 4]; n],
            stress_r2: vec![[0.0; 4]; n],
        }
    }
}

impl Rates {
    /// Reorder like `State::permute`.
    pub fn permute(&mut self, order: &[u32]) {
        reorder(&mut self.drho, order);
        reorder(&mut self.grad_v, order);
        reorder(&mut self.pore_p, order);
        reorder(&mut self.transport, order);
        reorder(&mut self.dstress, order);
        reorder(&mut self.acc, order);
        reorder(&mut self.seep, order);
    }

    /// The rates the leapfrog carries to the next step.
    pub fn carried(&self) -> Carried {
        Carried {
            acc: self.acc.clone(),
            drho: self.drho.clone(),
            dstress: self.dstress.clone(),
            transport: self.transport.clone(),
        }
    }

    /// Rates holding `c` (the others zero, as the next evaluation rewrites them).
    pub fn from_carried(c: Carried) -> Rates {
        let mut r = Rates::new(c.len());
        (r.acc, r.drho, r.dstress, r.transport) = (c.acc, c.drho, c.dstress, c.transport);
        r
    }
}
