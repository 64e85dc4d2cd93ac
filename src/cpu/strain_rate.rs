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

use super::{grid::Grid, Rates};
use crate::physics::{
    is_boundary,
    kernel::{wendland_grad_factor, wendland_w},
    Params, KIND_SOIL, KIND_WATER,
};
use crate::state::State;
use rayon::prelude::*;

pub fn strain_rate(st: &State, grid: &Grid, p: &Params, out: &mut Rates) {
    out.grad_v
        .par_iter_mut()
        .zip(out.pore_p.par_iter_mut())
        .enumerate()
        .for_each(|(i, (gv, pore))| {
            let ki = st.kind[i];
            *gv = [0.0; 4];
            *pore = 0.0;
            if is_boundary(ki) {
                return;
            }
            let vi = st.vel[i];
            let mut l = [0.0f32; 4];
            let mut pw_sum = 0.0f32;
            let mut w_sum = 0.0f32;
            grid.for_each_neighbour(st.pos[i], &st.pos, p, |j, d, r2| {
                let kj = st.kind[j];
                let same = kj == ki || is_boundary(kj);
                if same {
                    let vol = if ki == KIND_WATER {
                        p.mass_w / st.rho[j]
                    } else if is_boundary(kj) {
                        p.mass_s / st.rho_s[j]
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
