//! Density rate by continuity (eq. 13): D rho_i / Dt = sum_j m_j (v_i - v_j) . grad_i W_ij,
//! over the particle's own phase and the boundary particles (v = 0, mass of the particle's
//! phase). A boundary particle is a dynamic boundary for the water: its density is driven
//! by the water around it.

use super::{grid::Grid, Rates};
use crate::physics::{
    is_boundary, is_soil_wall, kernel::wendland_grad_factor, Params, KIND_SOIL, KIND_WATER,
};
use crate::state::State;
use rayon::prelude::*;

/// delta-SPH diffusion of one water pair (Molteni & Colagrossi 2009) with the hydrostatic
/// part of the density difference removed (Fourtakas et al. 2019), so that a column at rest
/// is not diffused away from rho0 g (H - y):
/// 2 delta h c0 V_j (rho_i - rho_j - rho0 g (y_j - y_i)/c0^2) F r^2 / (r^2 + 0.01 h^2),
/// with grad_i W_ij = F (x_i - x_j).
#[inline]
pub fn delta_diffusion(rho_i: f32, rho_j: f32, d: glam::Vec2, r2: f32, p: &Params) -> f32 {
    let hydro = p.rho0_w * p.gravity * d.y / (p.c_w * p.c_w); // d.y = y_i - y_j
    let psi = rho_i - rho_j + hydro;
    let f = wendland_grad_factor(r2, p);
    2.0 * p.delta_w * p.h * p.c_w * (p.mass_w / rho_j) * psi * f * r2 / (r2 + 0.01 * p.h * p.h)
}

pub fn density_rate(st: &State, grid: &Grid, p: &Params, out: &mut Rates) {
    out.drho
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, drho)| {
            let ki = st.kind[i];
            let vi = st.vel[i];
            let mut acc = 0.0f32;
            grid.for_each_neighbour(st.pos[i], &st.pos, p, |j, d, r2| {
                let kj = st.kind[j];
                let g = d * wendland_grad_factor(r2, p);
                let dv = (vi - st.vel[j]).dot(g);
                if ki == KIND_WATER {
                    if kj == KIND_WATER || is_boundary(kj) {
                        acc += p.mass_w * dv;
                    }
                    if kj == KIND_WATER && p.delta_w > 0.0 {
                        acc += delta_diffusion(st.rho[i], st.rho[j], d, r2, p);
                    }
                } else if ki == KIND_SOIL {
                    if kj == KIND_SOIL || is_soil_wall(kj) {
                        acc += p.mass_s * dv;
                    }
                } else if is_boundary(ki) && kj == KIND_WATER {
                    acc += p.mass_w * dv;
                }
            });
            *drho = acc;
        });
}
