//! Time integration (eqs. 31-35) in the two schemes of `solver::schedule`, with the EOS and
//! the caps after each stage. The predictor-corrector in the standard form of Monaghan
//! (1989, J. Comput. Phys. 82, the paper's ref. 23), since eq. 33's position update is
//! garbled in the text:
//!   predictor:  phi^{n+1/2} = phi^n + dt/2 F(y^n),         x^{n+1/2} = x^n + dt/2 u^n
//!   corrector:  phi^{n+1}   = phi^n + dt F(y^{n+1/2}),     x^{n+1}   = x^n + dt u^{n+1/2}
//! for phi in (v, rho, S); the leapfrog's KickDrift writes the corrector's formula with F^n
//! (the predicted state) and `keep_half` keeps phi^n + dt/2 F^n in the start state, which
//! its Kick finishes with dt/2 F* (the GPU's integrate does both of KickDrift in one pass).
//! The staggered leapfrog's Drift writes v^{n+1/2} and x^{n+1} (rho, rho_kin, S as they
//! were), its Update phi^{n+1} = phi^n + dt F for phi in (rho, rho_kin, S) (x, v as they
//! were), its StaggeredKick v^{n+1} = v^{n+1/2} + dt/2 a^{n+1} (the rest as it was).
//! u is the velocity a particle moves with: v, or for water its
//! transport velocity from the stage's n and v_s (`solver::transport`), stored as `vel_adv`
//! (the next evaluation's `cpu::pore_transport` renews the water's at its own positions).
//! After each stage the EOS gives the pressures (32, 35) and the soil stress is returned to
//! the Mohr-Coulomb cap. The kinematic density `rho_kin` takes the same rate as rho and
//! neither cap below (the porosity follows it, `physics::skeleton_porosity`). x, rho and
//! rho_kin are summed compensated (`solver::compensated`) with the residuals in
//! `State::residual`: the predictor's and KickDrift's predicted values use them without
//! keeping new ones; the corrector, KickDrift's position, `keep_half` and the Kick keep
//! theirs. A cap that moves rho drops its residual (the capped value is exact). Walls, pile and held soil do not move
//! and carry no state of their own (see momentum.rs: they mirror the particle they meet).

use super::Rates;
use crate::physics::{erosion_step, is_mobile, is_soil_phase, Params, KIND_SEDIMENT, KIND_SOIL};
use crate::solver::eos::eos_particle;
use crate::solver::transport::transport_velocity;
use crate::solver::{compensated_add, Stage};
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

/// x + dt u(v_half) for a particle at x with transport t, summed compensated with the
/// residuals lo[0..2] of x: (the new x, its residuals).
#[inline]
fn drift(x: Vec2, v_half: Vec2, t: [f32; 4], dt: f32, lo: [f32; 4]) -> (Vec2, [f32; 2]) {
    let dx = transport_velocity(v_half, t) * dt;
    let (xx, lx) = compensated_add(x.x, dx.x, lo[0]);
    let (xy, ly) = compensated_add(x.y, dx.y, lo[1]);
    (Vec2::new(xx, xy), [lx, ly])
}

/// Advance `out` from `n` (the state at the start of the step) with rates `r`.
pub fn integrate(n: &State, r: &Rates, dt: f32, stage: Stage, p: &Params, out: &mut State) {
    let half = 0.5 * dt;
    // The step's last stage: the erosion law there, on the final density and the gradient
    // of the corrector's rates (integrate.wgsl's `last`).
    let last = matches!(stage, Stage::Corrector | Stage::Kick | Stage::StaggeredKick);
    // One loop per particle: its stage, its erosion, its EOS (one parallel region, not three).
    out.pos
        .par_iter_mut()
        .zip(out.vel.par_iter_mut())
        .zip(out.vel_adv.par_iter_mut())
        .zip(out.rho.par_iter_mut())
        .zip(out.rho_kin.par_iter_mut())
        .zip(out.stress.par_iter_mut())
        .zip(out.residual.par_iter_mut())
        .zip(out.kind.par_iter_mut())
        .zip(out.pressure.par_iter_mut())
        .enumerate()
        .for_each(
            |(i, ((((((((x, v), u), rho), rho_k), s), lo), k_out), pr))| {
                let k = n.kind[i];
                if !is_mobile(k) {
                    return;
                }
                let a = r.acc[i];
                let ds = r.dstress[i];
                let sn = n.stress[i];
                let ln = n.residual[i];
                // Water moves with its transport velocity (solver::transport), from this
                // stage's n and v_s; other kinds with their velocity.
                let t = r.transport[i];
                match stage {
                    Stage::Predictor => {
                        *v = n.vel[i] + a * half;
                        let dx = n.vel_adv[i] * half;
                        *x = Vec2::new(
                            compensated_add(n.pos[i].x, dx.x, ln[0]).0,
                            compensated_add(n.pos[i].y, dx.y, ln[1]).0,
                        );
                        *rho = compensated_add(n.rho[i], half * r.drho[i], ln[2]).0;
                        *rho_k = compensated_add(n.rho_kin[i], half * r.drho[i], ln[3]).0;
                        for c in 0..4 {
                            s[c] = sn[c] + half * ds[c];
                        }
                    }
                    Stage::Corrector | Stage::KickDrift => {
                        let v_half = n.vel[i] + a * half;
                        let (lx, ly);
                        (*x, [lx, ly]) = drift(n.pos[i], v_half, t, dt, ln);
                        *v = n.vel[i] + a * dt;
                        let (r1, lr) = compensated_add(n.rho[i], dt * r.drho[i], ln[2]);
                        let (k1, lk) = compensated_add(n.rho_kin[i], dt * r.drho[i], ln[3]);
                        *rho = r1;
                        *rho_k = k1;
                        *lo = if stage == Stage::Corrector {
                            [lx, ly, lr, lk]
                        } else {
                            // KickDrift's x is final; its rho is a prediction, whose residual
                            // the Kick does not read (it finishes keep_half's).
                            [lx, ly, ln[2], ln[3]]
                        };
                        for c in 0..4 {
                            s[c] = sn[c] + dt * ds[c];
                        }
                    }
                    Stage::Drift => {
                        // x^{n+1} on v^{n+1/2}; rho, rho_kin and S stay at step n.
                        *v = n.vel[i] + a * half;
                        let (lx, ly);
                        (*x, [lx, ly]) = drift(n.pos[i], *v, t, dt, ln);
                        (*rho, *rho_k, *s) = (n.rho[i], n.rho_kin[i], sn);
                        *lo = [lx, ly, ln[2], ln[3]];
                    }
                    Stage::Update => {
                        // phi^{n+1} = phi^n + dt F(x^{n+1}, v^{n+1/2}); x and v stay.
                        (*x, *v) = (n.pos[i], n.vel[i]);
                        let (r1, lr) = compensated_add(n.rho[i], dt * r.drho[i], ln[2]);
                        let (k1, lk) = compensated_add(n.rho_kin[i], dt * r.drho[i], ln[3]);
                        (*rho, *rho_k) = (r1, k1);
                        *lo = [ln[0], ln[1], lr, lk];
                        for c in 0..4 {
                            s[c] = sn[c] + dt * ds[c];
                        }
                    }
                    Stage::StaggeredKick => {
                        // v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}; the rest is final.
                        *v = n.vel[i] + a * half;
                        (*x, *rho, *rho_k, *s) = (n.pos[i], n.rho[i], n.rho_kin[i], sn);
                        *lo = ln;
                    }
                    Stage::Kick => {
                        // From the half kick at x^{n+1}: the position stays.
                        *v = n.vel[i] + a * half;
                        *x = n.pos[i];
                        let (r1, lr) = compensated_add(n.rho[i], half * r.drho[i], ln[2]);
                        let (k1, lk) = compensated_add(n.rho_kin[i], half * r.drho[i], ln[3]);
                        *rho = r1;
                        *rho_k = k1;
                        *lo = [ln[0], ln[1], lr, lk];
                        for c in 0..4 {
                            s[c] = sn[c] + half * ds[c];
                        }
                    }
                }
                *u = transport_velocity(*v, t);
                let capped = if k == KIND_SOIL {
                    // Tension cut-off: soil expanded past the apex of the yield cone has cracked;
                    // it restarts from the apex density so that recompression loads it at once
                    // (the rate-form cut-off of Bui et al. 2008 written for the EOS of eq. 19).
                    rho.max(p.rho_apex_s)
                } else if k == KIND_SEDIMENT {
                    // Loose grains carry no tension at all.
                    rho.max(p.rho0_s)
                } else {
                    *rho
                };
                if capped != *rho {
                    *rho = capped;
                    if matches!(stage, Stage::Corrector | Stage::Kick | Stage::Update) {
                        // The capped value is exact: its residual goes.
                        lo[2] = 0.0;
                    }
                }
                if last && is_soil_phase(*k_out) {
                    *k_out = erosion_step(*k_out, *rho, r.seep[i], p);
                }
                eos_particle(*k_out, *rho, pr, s, p);
            },
        );
}

/// The leapfrog's half kick, kept in the start state `n` after `integrate(KickDrift)` read
/// it: phi^{n+1/2} = phi^n + dt/2 F^n at x^{n+1} (the same x as KickDrift's), no EOS, no
/// caps (it is no state; the Kick finishes it).
pub fn keep_half(n: &mut State, r: &Rates, dt: f32) {
    let half = 0.5 * dt;
    n.pos
        .par_iter_mut()
        .zip(n.vel.par_iter_mut())
        .zip(n.vel_adv.par_iter_mut())
        .zip(n.rho.par_iter_mut())
        .zip(n.rho_kin.par_iter_mut())
        .zip(n.stress.par_iter_mut())
        .zip(n.residual.par_iter_mut())
        .zip(n.kind.par_iter())
        .enumerate()
        .for_each(|(i, (((((((x, v), u), rho), rho_k), s), lo), &k))| {
            if !is_mobile(k) {
                return;
            }
            let t = r.transport[i];
            let v_half = *v + r.acc[i] * half;
            let (lx, ly);
            (*x, [lx, ly]) = drift(*x, v_half, t, dt, *lo);
            *v = v_half;
            *u = transport_velocity(v_half, t);
            let (r1, lr) = compensated_add(*rho, half * r.drho[i], lo[2]);
            let (k1, lk) = compensated_add(*rho_k, half * r.drho[i], lo[3]);
            *rho = r1;
            *rho_k = k1;
            *lo = [lx, ly, lr, lk];
            for (sc, dc) in s.iter_mut().zip(r.dstress[i]) {
                *sc += half * dc;
            }
        });
}
