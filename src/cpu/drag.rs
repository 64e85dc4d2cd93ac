//! The implicit drag (`run.drag = "implicit"`; `physics::drag`, docs/model.md "Implicit
//! drag"), a gather after the momentum pass: on each water-soil pair the drag of eq. 25 acts
//! on the pair's effective relative velocity
//!   w_eff = phi(x) (v_a - v_i) + tau psi(x) (f_a - f_i),   x = (Lambda_a + Lambda_i) tau,
//! the pair's exact mean drag over the horizon tau (`physics::drag_horizon`), with f the
//! accelerations without the drag and Lambda the total drag rates the momentum pass wrote
//! (`Rates::acc_free`, `Rates::drag_rate`). The pair coefficients are the momentum pass's:
//!   water a:  acc_a = f_a - (s_a / rho_a) sum_i D_i V_i w_eff W_ai
//!   soil i:   acc_i = f_i + (D_i / rho_i) sum_a s'_a V_a w_eff W_ia
//! (s_a = `drag_scale`, s'_a = s_a `soil_drag_share`), so the pair's forces stay equal and
//! opposite on the masses the coupling weighs. Both ends of a pair compute the same w_eff.
//! Held soil (kind grid) is porous but fixed: f = 0, Lambda = 0, v = 0.
//! The velocities are `drag_vel`: the start of the step's v^n in the predictor-corrector's
//! corrector (so that one step relaxes a pair as the exponential), the half kick in the
//! leapfrog (`solver::schedule`), the state's own in the predictor.
//! With the explicit drag this pass does nothing (the momentum pass added the drag).

use super::Rates;
use crate::physics::{
    drag_factors, drag_horizon, is_porous, is_soil_phase, soil_drag_share, Params, DRAG_IMPLICIT,
    KIND_WATER,
};
use crate::solver::grid::Grid;
use crate::solver::transport::drag_scale;
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

/// The effective relative velocity of the pair (water a, porous j) (module doc).
#[inline]
pub fn effective_relative_velocity(a: usize, j: usize, dv: &[Vec2], r: &Rates, tau: f32) -> Vec2 {
    let (phi, psi) = drag_factors((r.drag_rate[a] + r.drag_rate[j]) * tau);
    (dv[a] - dv[j]) * phi + (r.acc_free[a] - r.acc_free[j]) * (tau * psi)
}

/// The drag acceleration of water particle i.
fn water_drag(i: usize, st: &State, dv: &[Vec2], grid: &Grid, p: &Params, r: &Rates) -> Vec2 {
    let tau = drag_horizon(p);
    let mut drag = Vec2::ZERO;
    grid.for_each_pair(i, &st.pos, |j, _d, _r2, w_ij, _f_ij| {
        if is_porous(st.kind[j]) {
            let [vol, _, d_j, _] = r.terms[j];
            let w = effective_relative_velocity(i, j, dv, r, tau);
            drag += w * (vol * w_ij * d_j);
        }
    });
    -drag * (drag_scale(r.transport[i]) / st.rho[i])
}

/// The drag acceleration of soil-phase particle i.
fn soil_drag(i: usize, st: &State, dv: &[Vec2], grid: &Grid, p: &Params, r: &Rates) -> Vec2 {
    let tau = drag_horizon(p);
    let [_, n_i, d_i, _] = r.terms[i];
    let mut drag = Vec2::ZERO;
    grid.for_each_pair(i, &st.pos, |j, _d, _r2, w_ij, _f_ij| {
        if st.kind[j] == KIND_WATER {
            let vol = r.terms[j][0];
            let t = r.transport[j];
            let s_a = drag_scale(t) * soil_drag_share(t[0], n_i, p);
            let w = effective_relative_velocity(j, i, dv, r, tau);
            drag += w * (vol * w_ij * s_a);
        }
    });
    drag * (d_i / st.rho_kin[i])
}

/// `acc` = `acc_free` plus the implicit drag, for every particle (module doc); nothing with
/// the explicit drag.
pub fn drag(st: &State, drag_vel: &[Vec2], grid: &Grid, p: &Params, r: &mut Rates) {
    if p.drag != DRAG_IMPLICIT {
        return;
    }
    let mut acc = std::mem::take(&mut r.acc);
    acc.par_iter_mut().enumerate().for_each(|(i, a)| {
        let k = st.kind[i];
        let f = r.acc_free[i];
        *a = if r.drag_rate[i] == 0.0 {
            f
        } else if k == KIND_WATER {
            f + water_drag(i, st, drag_vel, grid, p, r)
        } else if is_soil_phase(k) {
            f + soil_drag(i, st, drag_vel, grid, p, r)
        } else {
            f
        };
    });
    r.acc = acc;
}
