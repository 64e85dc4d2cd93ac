//! The water's transport at the positions of the evaluation (the GPU's pore_transport.wgsl
//! does the same), the first pass of every evaluation after the grid:
//!
//! - at a water particle, [n, v_s, f/n̄] from the soil's and the water's cover of its support
//!   and the soil particles' porosity (`solver::transport::water_transport`), written to
//!   `Rates::transport`; every other kind gets the free transport [1, 0, 0, 1];
//! - the water's transport velocity u = v_s + n (v - v_s) from it, written to
//!   `State::vel_adv`, which the continuity (eq. 13, `cpu::density`) then reads.
//!
//! Why a pass of its own, before the density pass: u was formed by the integrator's stage
//! from the transport of the evaluation before (the positions a step earlier under the
//! one-evaluation schemes), and that lag grew a mode in the consolidating column at
//! dx = 2.5 mm (docs/model.md "δ-SPH and the pore water"); with u from the transport at the
//! evaluation's own positions the column stays at rest. The drift of the next stage keeps
//! reading the transport of the evaluation before it (that of the positions it starts from).
//! Only porous neighbours' velocities are read and only water particles' u written, so the
//! GPU's one dispatch reads no value it writes.

use super::Rates;
use crate::physics::{is_porous, skeleton_porosity, Params, KIND_WATER};
use crate::solver::grid::Grid;
use crate::solver::has_pass;
use crate::solver::transport::{transport_velocity, water_transport, FREE};
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

// CPU only: the per-particle body that the shader runs inline in pore_transport.
/// The transport of particle i: the sums of `solver::transport` over its neighbours.
#[inline]
fn particle(i: usize, st: &State, grid: &Grid, p: &Params) -> [f32; 4] {
    if st.kind[i] != KIND_WATER {
        return FREE;
    }
    let (mut soil_cover, mut soil_vel, mut soil_solid) = (0.0f32, Vec2::ZERO, 0.0f32);
    let mut water_cover = 0.0f32;
    grid.for_each_pair(i, &st.pos, |j, _d, _r2, w_ij, _f| {
        let kj = st.kind[j];
        if kj == KIND_WATER {
            water_cover += w_ij * (p.mass_w / st.rho[j]);
        } else if is_porous(kj) {
            let w = w_ij * (p.dx * p.dx);
            soil_cover += w;
            soil_vel += st.vel[j] * w;
            soil_solid += w * (1.0 - skeleton_porosity(st.rho_kin[j], p));
        }
    });
    water_transport(soil_cover, soil_vel, soil_solid, water_cover)
}

pub fn pore_transport(st: &mut State, grid: &Grid, p: &Params, out: &mut Rates) {
    out.transport.resize(st.len(), FREE);
    if !has_pass(p, "pore_transport") {
        // No soil: the transport stays the free one it was made with and u = v (the
        // integrator's stages set it so).
        return;
    }
    let view: &State = st;
    out.transport
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, t)| *t = particle(i, view, grid, p));
    // u of the water from its new transport (the other kinds' u is v already).
    st.vel_adv
        .par_iter_mut()
        .zip(st.vel.par_iter())
        .zip(st.kind.par_iter())
        .zip(out.transport.par_iter())
        .for_each(|(((u, &v), &k), &t)| {
            if k == KIND_WATER {
                *u = transport_velocity(v, t);
            }
        });
}
