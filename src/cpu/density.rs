//! Density rate by continuity (eq. 13): D rho_i / Dt = sum_j m_j (v_i - v_j) . grad_i W_ij,
//! over the particle's own phase and the boundary particles. A boundary particle is a
//! dynamic boundary for both phases: its water-phase density is driven by the water
//! around it, its soil-phase density (`rho_s`) by the soil around it.

use super::{grid::Grid, Rates};
use crate::physics::{is_boundary, kernel::wendland_grad_factor, Params, KIND_SOIL, KIND_WATER};
use crate::state::State;
use rayon::prelude::*;

pub fn density_rate(st: &State, grid: &Grid, p: &Params, out: &mut Rates) {
    out.drho
        .par_iter_mut()
        .zip(out.drho_s.par_iter_mut())
        .enumerate()
        .for_each(|(i, (drho, drho_s))| {
            let ki = st.kind[i];
            let vi = st.vel[i];
            let mut acc_w = 0.0f32; // from water (and, for water, boundary) neighbours
            let mut acc_s = 0.0f32; // from soil (and, for soil, boundary) neighbours
            grid.for_each_neighbour(st.pos[i], &st.pos, p, |j, d, r2| {
                let kj = st.kind[j];
                let g = d * wendland_grad_factor(r2, p);
                let dv = (vi - st.vel[j]).dot(g);
                if ki == KIND_WATER {
                    if kj == KIND_WATER || is_boundary(kj) {
                        acc_w += p.mass_w * dv;
                    }
                } else if ki == KIND_SOIL {
                    if kj == KIND_SOIL || is_boundary(kj) {
                        acc_s += p.mass_s * dv;
                    }
                } else if kj == KIND_WATER {
                    acc_w += p.mass_w * dv;
                } else if kj == KIND_SOIL {
                    acc_s += p.mass_s * dv;
                }
            });
            if ki == KIND_SOIL {
                *drho = if p.soil_held != 0 { 0.0 } else { acc_s };
                *drho_s = 0.0;
            } else {
                *drho = acc_w;
                *drho_s = acc_s;
            }
        });
}
