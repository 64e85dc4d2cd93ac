//! Velocity gradient (strain and rotation rates, eqs. 21-24 and 15) and, for soil particles,
//! the pore-water pressure interpolated from the water phase.
//!
//! grad v_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij, V_j = m_j / rho_j, over the particle's
//! own phase and the (fixed, v = 0) boundary particles. Eqs. 23-24 as printed use
//! (v_i - v_j), which is the gradient with the wrong sign for grad_i W; we use the sign that
//! reproduces a linear velocity field (tested). Stored as [dvx/dx, dvx/dy, dvy/dx, dvy/dy].
//!
//! Pore pressure at a soil particle: the Shepard average of the water-phase pressure of the
//! water and boundary particles around it; the soil momentum uses it to take the gradient of
//! the pore pressure in difference form (zeroth-order consistent).
//!
//! Boundary particles, as seen by the soil, carry the effective stress of the soil around
//! them (`wall_stress`), extrapolated to the wall as in the generalised wall boundary of
//! Adami et al. (2012, J. Comput. Phys. 231) written for the stress tensor: the Shepard
//! average of sigma_j = -P_j I + S_j plus the weight of the soil between, sigma_yy -=
//! gamma' (y_j - y_wall). The wall then pushes back with the soil's own stress and carries
//! its shear (a rough wall). A dynamic-boundary pressure alone carried the soil's weight
//! while the soil's own P, and so its friction, fell to a fraction (sliding-block test).

use super::{grid::Grid, Rates};
use crate::physics::{
    is_boundary, is_soil_wall,
    kernel::{wendland_grad_factor, wendland_w},
    Params, KIND_SOIL, KIND_WATER,
};
use crate::state::State;
use rayon::prelude::*;

pub fn strain_rate(st: &State, grid: &Grid, p: &Params, out: &mut Rates) {
    out.grad_v
        .par_iter_mut()
        .zip(out.pore_p.par_iter_mut())
        .zip(out.wall_stress.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((gv, pore), ws))| {
            let ki = st.kind[i];
            *gv = [0.0; 4];
            *pore = 0.0;
            *ws = [0.0; 4];
            if is_soil_wall(ki) {
                let mut acc = [0.0f32; 4];
                let mut w_sum = 0.0f32;
                grid.for_each_neighbour(st.pos[i], &st.pos, p, |j, d, r2| {
                    if st.kind[j] == KIND_SOIL {
                        let w = wendland_w(r2, p) * (p.mass_s / st.rho[j]);
                        let (s, pj) = (st.stress[j], st.pressure[j]);
                        // d = x_wall - x_j, so y_j - y_wall = -d.y
                        acc[0] += w * (s[0] - pj);
                        acc[1] += w * (s[1] - pj + p.soil_weight * d.y);
                        acc[2] += w * s[2];
                        acc[3] += w * (s[3] - pj);
                        w_sum += w;
                    }
                });
                if w_sum > 0.0 {
                    // Compression only: a wall does not pull on cohesionless soil.
                    let lim = -p.p_apex;
                    *ws = [
                        (acc[0] / w_sum).min(lim),
                        (acc[1] / w_sum).min(lim),
                        acc[2] / w_sum,
                        (acc[3] / w_sum).min(lim),
                    ];
                }
                return;
            }
            let vi = st.vel[i];
            let mut l = [0.0f32; 4];
            let mut pw_sum = 0.0f32;
            let mut w_sum = 0.0f32;
            grid.for_each_neighbour(st.pos[i], &st.pos, p, |j, d, r2| {
                let kj = st.kind[j];
                let same = if ki == KIND_WATER {
                    kj == KIND_WATER || is_boundary(kj)
                } else {
                    kj == KIND_SOIL || is_soil_wall(kj)
                };
                if same {
                    let vol = if ki == KIND_WATER {
                        p.mass_w / st.rho[j]
                    } else if is_soil_wall(kj) {
                        p.mass_s / p.rho0_s
                    } else {
                        p.mass_s / st.rho[j]
                    };
                    let g = d * (wendland_grad_factor(r2, p) * vol);
                    let dv = st.vel[j] - vi;
                    l[0] += dv.x * g.x;
                    l[1] += dv.x * g.y;
                    l[2] += dv.y * g.x;
                    l[3] += dv.y * g.y;
                }
                if ki == KIND_SOIL && (kj == KIND_WATER || is_boundary(kj)) {
                    let vol = p.mass_w / st.rho[j];
                    let w = wendland_w(r2, p) * vol;
                    pw_sum += w * st.pressure[j];
                    w_sum += w;
                }
            });
            *gv = l;
            if w_sum > 0.0 {
                *pore = pw_sum / w_sum;
            }
        });
}
