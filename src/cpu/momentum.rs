//! Momentum of water (eq. 30) and soil (eq. 29) with the cross-phase sums, gathered.
//!
//! Water a:  dv/dt = - sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2 + Pi_ab) grad W_ab      (14, 28)
//!                   + sum_b m_b (tau_a/rho_a^2 + tau_b/rho_b^2) . grad W_ab       (14, 15)
//!                   - (drag_w / rho_a) sum_i V_i (v_a - v_i) W_ai + g                 (25, 27)
//! Soil i:   dv/dt =   sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I) . grad W_ij
//!                   - (f_b / rho_i) sum_a V_a (p_a - pbar_i) grad W_ia                (26)
//!                   + (drag_s / rho_i) sum_a V_a (v_a - v_i) W_ia + g                 (25, 26)
//! with sigma = -P I + S for soil (18), b over water + boundary, j over soil + boundary,
//! a over water (+ boundary for the pore pressure). drag_w = n gamma_w / k is the paper's
//! f/(v_w - v_s) of eq. 25; in the "mixture" coupling the skeleton receives drag_s = n drag_w
//! (R = n^2 gamma_w (v_w - v_s)/k) and the fraction f_b = 1 - n of the pore-pressure
//! gradient; the "paper" coupling uses drag_s = drag_w and f_b = 1 (see README).

use super::{grid::Grid, Rates};
use crate::physics::{
    is_boundary, is_porous, is_soil_wall,
    kernel::{wendland_grad_factor, wendland_w},
    Params, KIND_SOIL, KIND_WATER,
};
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

/// Monaghan artificial viscosity (eq. 28) of a pair: (-alpha c phi + beta phi^2) / rho_bar
/// when approaching (v_ij . x_ij < 0), else 0; phi = h v_ij . x_ij / (r^2 + 0.01 h^2).
#[inline]
pub fn artificial_viscosity(
    vr: f32,
    r2: f32,
    rho_bar: f32,
    c: f32,
    alpha: f32,
    beta: f32,
    h: f32,
) -> f32 {
    if vr >= 0.0 {
        return 0.0;
    }
    let phi = h * vr / (r2 + 0.01 * h * h);
    (-alpha * c * phi + beta * phi * phi) / rho_bar
}

/// Viscous stress tau = mu eps of water (eqs. 11, 12) in plane strain, as (xx, yy, xy).
#[inline]
pub fn viscous_stress(l: [f32; 4], mu: f32) -> [f32; 3] {
    let div = l[0] + l[3];
    [
        mu * (2.0 * l[0] - 2.0 / 3.0 * div),
        mu * (2.0 * l[3] - 2.0 / 3.0 * div),
        mu * (l[1] + l[2]),
    ]
}

pub fn momentum(st: &State, grid: &Grid, p: &Params, r: &mut Rates) {
    let grad_v = &r.grad_v;
    let pore_p = &r.pore_p;
    let wall_stress = &r.wall_stress;
    let gvec = Vec2::new(0.0, -p.gravity);
    r.acc.par_iter_mut().enumerate().for_each(|(i, acc)| {
        let ki = st.kind[i];
        *acc = Vec2::ZERO;
        if ki != KIND_WATER && ki != KIND_SOIL {
            return;
        }
        let xi = st.pos[i];
        let vi = st.vel[i];
        let rho_i = st.rho[i];
        let p_i = st.pressure[i];
        let mut a = Vec2::ZERO;
        if ki == KIND_WATER {
            let tau_i = viscous_stress(grad_v[i], p.mu_w);
            let pi_r = p_i / (rho_i * rho_i);
            let mut drag = Vec2::ZERO;
            grid.for_each_neighbour(xi, &st.pos, p, |j, d, r2| {
                let kj = st.kind[j];
                if kj == KIND_WATER || is_boundary(kj) {
                    let rho_j = st.rho[j];
                    let g = d * wendland_grad_factor(r2, p);
                    let vij = vi - st.vel[j];
                    let pij = artificial_viscosity(
                        vij.dot(d),
                        r2,
                        0.5 * (rho_i + rho_j),
                        p.c_w,
                        p.alpha_w,
                        p.beta_w,
                        p.h,
                    );
                    let iso = pi_r + st.pressure[j] / (rho_j * rho_j) + pij;
                    // Boundary particles carry no viscous stress of their own.
                    let tau_j = if kj == KIND_WATER {
                        viscous_stress(grad_v[j], p.mu_w)
                    } else {
                        [0.0; 3]
                    };
                    let ir2 = 1.0 / (rho_i * rho_i);
                    let jr2 = 1.0 / (rho_j * rho_j);
                    let txx = tau_i[0] * ir2 + tau_j[0] * jr2;
                    let tyy = tau_i[1] * ir2 + tau_j[1] * jr2;
                    let txy = tau_i[2] * ir2 + tau_j[2] * jr2;
                    a += p.mass_w
                        * (Vec2::new(txx * g.x + txy * g.y, txy * g.x + tyy * g.y) - iso * g);
                } else if is_porous(kj) {
                    let vol = p.mass_s / st.rho[j];
                    drag += (vi - st.vel[j]) * (vol * wendland_w(r2, p));
                }
            });
            a -= drag * (p.drag_w / rho_i);
        } else {
            let s_i = st.stress[i];
            let ir2 = 1.0 / (rho_i * rho_i);
            let pbar = pore_p[i];
            let mut pore = Vec2::ZERO;
            let mut drag = Vec2::ZERO;
            grid.for_each_neighbour(xi, &st.pos, p, |j, d, r2| {
                let kj = st.kind[j];
                let gf = wendland_grad_factor(r2, p);
                let g = d * gf;
                if kj == KIND_SOIL || is_soil_wall(kj) {
                    // sigma = -P I + S (eq. 18); a wall shows the soil's extrapolated stress.
                    let (rho_j, sj) = if kj == KIND_SOIL {
                        let (s, pj) = (st.stress[j], st.pressure[j]);
                        (st.rho[j], [s[0] - pj, s[1] - pj, s[2]])
                    } else {
                        let w = wall_stress[j];
                        (p.rho0_s, [w[0], w[1], w[2]])
                    };
                    let jr2 = 1.0 / (rho_j * rho_j);
                    let vij = vi - st.vel[j];
                    let pij = artificial_viscosity(
                        vij.dot(d),
                        r2,
                        0.5 * (rho_i + rho_j),
                        p.c_s,
                        p.alpha_s,
                        p.beta_s,
                        p.h,
                    );
                    let sxx = (s_i[0] - p_i) * ir2 + sj[0] * jr2 - pij;
                    let syy = (s_i[1] - p_i) * ir2 + sj[1] * jr2 - pij;
                    let sxy = s_i[2] * ir2 + sj[2] * jr2;
                    a += p.mass_s * Vec2::new(sxx * g.x + sxy * g.y, sxy * g.x + syy * g.y);
                }
                if kj == KIND_WATER || is_boundary(kj) {
                    let vol = p.mass_w / st.rho[j];
                    pore += g * (vol * (st.pressure[j] - pbar));
                    if kj == KIND_WATER {
                        drag += (st.vel[j] - vi) * (vol * wendland_w(r2, p));
                    }
                }
            });
            a += drag * (p.drag_s / rho_i) - pore * (p.buoyancy_fraction / rho_i);
        }
        *acc = a + gvec;
    });
}
