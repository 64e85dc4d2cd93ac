//! The water's renormalised density gradient (the GPU's density_gradient.wgsl does the
//! same), for the delta-SPH diffusion of `water.delta_form = "renormalised"` and
//! `"renormalised_in_soil"` (`cpu::density::delta_diffusion`; Antuono et al. 2010):
//!   G_i = M_i^-1 sum_j V_j (rho_j - rho_i) grad_i W_ij,
//!   M_i = -sum_j V_j (x_i - x_j) (x) grad_i W_ij,
//! over the water neighbours, V_j = m / rho_j. G is exact for a linear density field, at a
//! free surface or a wall too, so the diffusion, which acts on rho_i - rho_j - G.(x_i - x_j)
//! (the two particles' mean G), leaves every smooth field alone to O(h^2): the hydrostatic
//! profile and a consolidating layer's excess pore pressure alike. With the hydrostatic form
//! the consolidation's pore pressure was diffused as by a second permeability
//! delta h gamma_w / (rho0 c0) (docs/model.md). Where M is too ill-conditioned to invert
//! (`kernel::gradient_correctable`: a particle with few water neighbours, a splash) G is the
//! hydrostatic gradient, so that the diffusion there is the hydrostatic form's. Keeping the
//! hydrostatic form in the two rows next to walls and the free surface as well (M's smaller
//! eigenvalue below 0.9) was measured and dropped: where the two forms meet, a pair's mean G
//! mixes them and a non-hydrostatic linear field gets a spurious source (steady seepage at
//! k = 1e-5 m/s read -7.5 % of k i instead of -3.5 %, the quick condition -13.6 %).
//! With `"renormalised_in_soil"` free water (its transport free, n = 1: no soil in its
//! support) takes the hydrostatic gradient: the hydrostatic form's diffusion is a second
//! permeability only in the pore water, and free water, where the forms meet at a soil
//! surface, is near its hydrostatic profile (the steady seepage above a layer moves slowly).

use super::Rates;
use crate::physics::kernel::{gradient_correctable, gradient_correction};
use crate::physics::{Params, DELTA_RENORMALISED_IN_SOIL, KIND_WATER};
use crate::solver::grid::Grid;
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

/// The hydrostatic density gradient d rho / dy = -rho0 g / c0^2 (the EOS linearised at rho0).
#[inline]
pub fn hydrostatic_gradient(p: &Params) -> Vec2 {
    Vec2::new(0.0, -p.rho0_w * p.gravity / (p.c_w * p.c_w))
}

// CPU only: the per-particle body that the shader runs inline in density_gradient.
/// G at particle i (zero for every kind but water); `n_i` its transport's porosity.
#[inline]
fn particle(i: usize, st: &State, grid: &Grid, p: &Params, n_i: f32) -> Vec2 {
    if st.kind[i] != KIND_WATER {
        return Vec2::ZERO;
    }
    if p.delta_form == DELTA_RENORMALISED_IN_SOIL && n_i >= 1.0 {
        return hydrostatic_gradient(p);
    }
    let rho_i = st.rho[i];
    let mut m = [0.0f32; 4];
    let mut s = Vec2::ZERO;
    grid.for_each_pair(i, &st.pos, |j, d, _r2, _w, f| {
        if st.kind[j] == KIND_WATER {
            let vol = p.mass_w / st.rho[j];
            let g = d * f;
            m[0] -= vol * d.x * g.x;
            m[1] -= vol * d.x * g.y;
            m[2] -= vol * d.y * g.x;
            m[3] -= vol * d.y * g.y;
            s += g * (vol * (st.rho[j] - rho_i));
        }
    });
    if !gradient_correctable(m) {
        return hydrostatic_gradient(p);
    }
    let inv = gradient_correction(m);
    Vec2::new(inv[0] * s.x + inv[1] * s.y, inv[2] * s.x + inv[3] * s.y)
}

/// Reads this evaluation's transport (`cpu::pore_transport`, run before).
pub fn density_gradient(st: &State, grid: &Grid, p: &Params, out: &mut Rates) {
    out.grad_rho.resize(st.len(), Vec2::ZERO);
    let Rates {
        grad_rho,
        transport,
        ..
    } = out;
    grad_rho
        .par_iter_mut()
        .zip(transport.par_iter())
        .enumerate()
        .for_each(|(i, (g, t))| *g = particle(i, st, grid, p, t[0]));
}
