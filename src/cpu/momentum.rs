//! Momentum of water (eq. 30) and soil (eq. 29) with the cross-phase sums, gathered.
//!
//! Water a:  dv/dt = - sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2 + Pi_ab) grad W_ab      (14, 28)
//!                   + sum_b m_b (tau_a/rho_a^2 + tau_b/rho_b^2) . grad W_ab       (14, 15)
//!                   - (s_a / rho_a) sum_i D_i V_i (v_a - v_i) W_ai + g                (25, 27)
//! Soil i:   dv/dt =   sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I) . grad W_ij
//!                   - (f_b / rho_i) sum_a V_a (p_a - pbar_i) grad W_ia                (26)
//!                   + (D_i / rho_i) sum_a s_a m_a V_a (v_a - v_i) W_ia + g            (25, 26)
//! with sigma = -P I + S for soil (18), b over water + walls, j over soil + walls, a over
//! water (+ walls for the pore pressure). D_i = n_i gamma_w / k(n_i) is the paper's
//! f/(v_w - v_s) of eq. 25 at soil particle i's own porosity (`physics::drag_coefficient`,
//! `skeleton_porosity`); s_a = `solver::transport::drag_scale` (1 inside the soil). In the
//! "mixture" coupling the skeleton receives the opposite of the water's drag on its water
//! mass, m_a = n_a (R = n^2 gamma_w (v_w - v_s)/k inside), and the share f_b = 1 - n_i of
//! the pore-pressure gradient; the "paper" coupling uses m_a = n_a/n_i and f_b = 1
//! (`physics::soil_drag_share`, `buoyancy_share`; docs/model.md).
//! The soil's rho in these sums (its volumes m/rho and mass per volume) is its kinematic
//! density `rho_kin`, which starts at rho0_s on the lattice as placed: the EOS density rho
//! starts compressed by the geostatic pressure on the same lattice, and its m/rho^2 made
//! the stress divergence (rho0/rho)^2 short, so the soil sank under its own weight and carried
//! loads with too much stress (docs/model.md "Soil volumes").
//!
//! The drag reads its velocities from `drag_vel`: the state's own, except in the leapfrog's
//! evaluation, where they are the half kick's v^{n+1/2} (`solver::schedule`).
//!
//! The soil pass also gives the upward local hydraulic gradient on each soil-phase particle,
//! i_up = (n / k) [sum_a V_a (v_a - v_i) W_ia]_y (Darcy: n (v_w - v_s) = k i), which the
//! erosion law reads (`physics::erosion_step`). Eroded soil (sediment) moves as soil with
//! no deviatoric stress.
//!
//! Walls (tank, pile, held soil for the soil) are fixed particles in staggered layers that
//! mirror the particle they meet (Adami et al. 2012 written per pair): same density, the
//! particle's pressure or stress continued hydrostatically to the wall particle's height
//! (P_b = P_a + rho_a g (y_a - y_b); sigma_yy,b = sigma_yy,i - gamma' (y_i - y_b)),
//! compression only. Per pair, so that the 1 cm sheet pile, thinner than the kernel
//! support, shows each side its own pressure: a dynamic-boundary particle holds one
//! pressure for both sides and drove a spurious 3 cm/s circulation upstream of the pile.

use super::{particle_term, Rates};
use crate::physics::{
    buoyancy_share, is_boundary, is_porous, is_soil_phase, is_soil_wall, load_acceleration,
    soil_drag_share, soil_wall_shear_sign, Params, DRAG_IMPLICIT, KIND_WATER,
};
use crate::solver::grid::Grid;
use crate::solver::transport::drag_scale;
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

// CPU only: per-particle values the shader computes per pair (the same values).
/// Particle i's stress over its density squared (`Rates::stress_r2`): water
/// [P, tau_xx, tau_yy, tau_xy] / rho^2 (eqs. 14, 15), soil phase [sigma_xx, sigma_yy,
/// sigma_xy, 0] / rho_kin^2 with sigma = -P I + S (eq. 18); its velocity gradient `l`.
#[inline]
fn stress_over_rho2(st: &State, i: usize, l: [f32; 4], p: &Params) -> [f32; 4] {
    let k = st.kind[i];
    let pr = st.pressure[i];
    if k == KIND_WATER {
        let ir2 = 1.0 / (st.rho[i] * st.rho[i]);
        let tau = viscous_stress(l, p.mu_w);
        [pr * ir2, tau[0] * ir2, tau[1] * ir2, tau[2] * ir2]
    } else if is_soil_phase(k) {
        let ir2 = 1.0 / (st.rho_kin[i] * st.rho_kin[i]);
        let s = st.stress[i];
        [(s[0] - pr) * ir2, (s[1] - pr) * ir2, s[2] * ir2, 0.0]
    } else {
        [0.0; 4]
    }
}

/// Each particle's `particle_term` and `stress_over_rho2` into `r.terms` and
/// `r.stress_r2`, in one parallel loop.
fn per_particle(st: &State, p: &Params, r: &mut Rates) {
    let n = st.len();
    let (mut terms, mut sr2) = (
        std::mem::take(&mut r.terms),
        std::mem::take(&mut r.stress_r2),
    );
    terms.resize(n, [0.0; 4]);
    sr2.resize(n, [0.0; 4]);
    terms
        .par_iter_mut()
        .zip(sr2.par_iter_mut())
        .zip(r.grad_v.par_iter())
        .enumerate()
        .for_each(|(i, ((t, s), &l))| {
            *t = particle_term(st, i, p);
            *s = stress_over_rho2(st, i, l, p);
        });
    (r.terms, r.stress_r2) = (terms, sr2);
}

/// Acceleration of water particle i (gravity not included; with the drag when it is
/// explicit) and its total drag rate Lambda_a (`physics::drag`).
fn water_acc(i: usize, st: &State, dv: &[Vec2], grid: &Grid, p: &Params, r: &Rates) -> (Vec2, f32) {
    let vi = st.vel[i];
    let rho_i = st.rho[i];
    let p_i = st.pressure[i];
    let ir2 = 1.0 / (rho_i * rho_i);
    let s_i = r.stress_r2[i];
    let mut a = Vec2::ZERO;
    let mut drag = Vec2::ZERO;
    let mut rate = 0.0;
    grid.for_each_pair(i, &st.pos, |j, d, r2, w_ij, f_ij| {
        let kj = st.kind[j];
        if kj == KIND_WATER || is_boundary(kj) {
            let g = d * f_ij;
            // [P, tau] / rho^2 of j.
            let (rho_j, s_j) = if kj == KIND_WATER {
                (st.rho[j], r.stress_r2[j])
            } else {
                // Mirror: d.y = y_i - y_wall, no viscous stress.
                let p_j = (p_i + rho_i * p.gravity * d.y).max(0.0);
                (rho_i, [p_j * ir2, 0.0, 0.0, 0.0])
            };
            let pij = artificial_viscosity(
                (vi - st.vel[j]).dot(d),
                r2,
                0.5 * (rho_i + rho_j),
                p.c_w,
                p.alpha_w,
                p.beta_w,
                p.h,
            );
            let iso = s_i[0] + s_j[0] + pij;
            let txx = s_i[1] + s_j[1];
            let tyy = s_i[2] + s_j[2];
            let txy = s_i[3] + s_j[3];
            a += p.mass_w * (Vec2::new(txx * g.x + txy * g.y, txy * g.x + tyy * g.y) - iso * g);
        } else if is_porous(kj) {
            // eq. 25 with soil particle j's own n/k (its porosity follows its skeleton).
            let [vol, _, d_j, _] = r.terms[j];
            let c = vol * w_ij * d_j;
            drag += (dv[i] - dv[j]) * c;
            rate += c;
        }
    });
    let s = drag_scale(r.transport[i]) / rho_i;
    let a = if p.drag != DRAG_IMPLICIT {
        a - drag * s
    } else {
        a
    };
    (a, rate * s)
}

/// Acceleration of soil-phase particle i (gravity not included; with the drag when it is
/// explicit), its total drag rate Lambda_i (`physics::drag`) and the upward local
/// hydraulic gradient on it.
fn soil_acc(
    i: usize,
    st: &State,
    dv: &[Vec2],
    grid: &Grid,
    p: &Params,
    r: &Rates,
) -> (Vec2, f32, f32) {
    let vi = st.vel[i];
    let rho_i = st.rho_kin[i];
    let p_i = st.pressure[i];
    let s_i = st.stress[i];
    let ir2 = 1.0 / (rho_i * rho_i);
    // Effective stress of i, sigma = -P I + S (eq. 18), as (xx, yy, xy), and over rho^2.
    let sig_i = [s_i[0] - p_i, s_i[1] - p_i, s_i[2]];
    let sr_i = r.stress_r2[i];
    let pbar = r.pore_p[i];
    let [_, n_i, d_i, _] = r.terms[i];
    let wall_limit = -p.p_apex;
    let mut a = Vec2::ZERO;
    let mut pore = Vec2::ZERO;
    let mut drag = Vec2::ZERO;
    let mut rate = 0.0;
    grid.for_each_pair(i, &st.pos, |j, d, r2, w_ij, f_ij| {
        let kj = st.kind[j];
        let g = d * f_ij;
        if is_soil_phase(kj) || is_soil_wall(kj) {
            // sigma / rho^2 of j.
            let (rho_j, sr_j) = if is_soil_phase(kj) {
                (st.rho_kin[j], r.stress_r2[j])
            } else {
                // Mirror with the weight of the soil between, compression only.
                (
                    rho_i,
                    [
                        sig_i[0].min(wall_limit) * ir2,
                        (sig_i[1] - p.soil_weight * d.y).min(wall_limit) * ir2,
                        sig_i[2] * soil_wall_shear_sign(kj, p) * ir2,
                        0.0,
                    ],
                )
            };
            // Walls at rest for the viscosity in both wall modes: it damps sliding along a
            // free-slip wall but holds nothing at rest.
            let pij = artificial_viscosity(
                (vi - st.vel[j]).dot(d),
                r2,
                0.5 * (rho_i + rho_j),
                p.c_s,
                p.alpha_s,
                p.beta_s,
                p.h,
            );
            let sxx = sr_i[0] + sr_j[0] - pij;
            let syy = sr_i[1] + sr_j[1] - pij;
            let sxy = sr_i[2] + sr_j[2];
            a += p.mass_s * Vec2::new(sxx * g.x + sxy * g.y, sxy * g.x + syy * g.y);
        }
        if kj == KIND_WATER {
            let vol = r.terms[j][0];
            pore += g * (vol * (st.pressure[j] - pbar));
            // Equal and opposite to the water's drag on its water mass n_a m (a's drag
            // scaled by `drag_scale`; `soil_drag_share`).
            let t = r.transport[j];
            let s_a = drag_scale(t) * soil_drag_share(t[0], n_i, p);
            let c = vol * w_ij * s_a;
            drag += (dv[j] - dv[i]) * c;
            rate += c;
        } else if is_boundary(kj) {
            // The pore pressure continued hydrostatically into the wall.
            pore += g * (p.mass_w * p.gravity * d.y);
        }
    });
    // Darcy: i = (n/k)(v - v_s) = d_i (v - v_s) / gamma_w, and the drag sum is n times the
    // relative velocity inside the soil (soil_drag_share with the water's mass).
    let i_up = drag.y / soil_drag_share(n_i, n_i, p) * (d_i / (p.rho0_w * p.gravity));
    let s = d_i / rho_i;
    let buoyancy = pore * (buoyancy_share(n_i, p) / rho_i);
    // The explicit drag in the order of the sums (a + drag) - buoyancy.
    let a = if p.drag != DRAG_IMPLICIT {
        a + drag * s - buoyancy
    } else {
        a - buoyancy
    };
    (a, rate * s, i_up)
}

/// The accelerations and the erosion's gradient of every particle; the drag on the
/// velocities `drag_vel` (module doc).
pub fn momentum(st: &State, drag_vel: &[Vec2], grid: &Grid, p: &Params, r: &mut Rates) {
    let gvec = Vec2::new(0.0, -p.gravity);
    per_particle(st, p, r);
    // The explicit drag adds in here; the implicit drag pass reads the accelerations
    // without it from `acc_free` (`cpu::drag`).
    let explicit = p.drag != DRAG_IMPLICIT;
    let mut acc = std::mem::take(if explicit {
        &mut r.acc
    } else {
        &mut r.acc_free
    });
    let mut seep = std::mem::take(&mut r.seep);
    let mut rate = std::mem::take(&mut r.drag_rate);
    acc.par_iter_mut()
        .zip(seep.par_iter_mut())
        .zip(rate.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((a, s), l))| {
            (*a, *s, *l) = match st.kind[i] {
                KIND_WATER => {
                    let (a, l) = water_acc(i, st, drag_vel, grid, p, r);
                    (a + gvec, 0.0, l)
                }
                k if is_soil_phase(k) => {
                    let (a, l, s) = soil_acc(i, st, drag_vel, grid, p, r);
                    let load = Vec2::new(0.0, -load_acceleration(k, st.pos0[i], p));
                    (a + gvec + load, s, l)
                }
                _ => (Vec2::ZERO, 0.0, 0.0),
            };
        });
    *(if explicit {
        &mut r.acc
    } else {
        &mut r.acc_free
    }) = acc;
    r.seep = seep;
    r.drag_rate = rate;
}
