//! Density rate and velocity gradient, one gather (the GPU's density.wgsl does the same):
//!
//! - Continuity (eq. 13): D rho_i / Dt = sum_j m_j (u_i - u_j) . grad_i W_ij over the
//!   particle's own phase and its walls (u = 0, mass of the particle's phase), plus the
//!   delta-SPH diffusion between water particles (`delta_diffusion`); u is the velocity the
//!   particles move with (the transport velocity for water, `solver::transport`; v for soil).
//! - Velocity gradient for the strain and rotation rates (eqs. 21-24) and the viscous stress
//!   (eq. 15): grad v_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij, V_j = m_j / rho_j, over the
//!   same neighbours (walls mirror the particle's volume; the soil's volumes are m/rho_kin,
//!   `cpu::momentum`). Eqs. 23-24 as printed use
//!   (v_i - v_j), which is the gradient with the wrong sign for grad_i W; we use the sign that
//!   reproduces a linear velocity field (tested). Stored as [dvx/dx, dvx/dy, dvy/dx, dvy/dy].
//! - With `soil.gradient = "corrected"` the free soil's L and density rate from the kernel
//!   gradient corrected by M^-1 (`physics::kernel::gradient_correction`).
//! - Pore pressure at a soil particle: the Shepard average of the pressure of the water
//!   particles around it; the soil momentum takes the pore-pressure gradient in difference
//!   form from it (zeroth-order consistent).
//!
//! The water's u is that of this evaluation's transport (`cpu::pore_transport`, run first).

use super::{particle_terms, Rates};
use crate::physics::kernel::{gradient_correctable, gradient_correction};
use crate::physics::{
    is_boundary, is_mobile, is_soil_phase, is_soil_wall, soil_wall_velocity, Params,
    DELTA_HYDROSTATIC, KIND_SOIL, KIND_WATER, SOIL_GRADIENT_CORRECTED,
};
use crate::solver::grid::Grid;
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

/// delta-SPH diffusion of one water pair (Molteni & Colagrossi 2009) about a linear profile:
/// 2 delta h c0 V_j psi F r^2 / (r^2 + 0.01 h^2), with grad_i W_ij = F (x_i - x_j), and psi
/// the density difference less its linear part, so that a column at rest is not diffused
/// away from rho0 g (H - y): `DELTA_HYDROSTATIC`, psi = rho_i - rho_j - rho0 g (y_i - y_j)
/// / c0^2 (Fourtakas et al. 2019); otherwise psi = rho_i - rho_j - G.(x_i - x_j) with G =
/// `g_mean` the pair's mean gradient from `cpu::density_gradient` (renormalised, Antuono et
/// al. 2010; with `DELTA_RENORMALISED_IN_SOIL` the hydrostatic one for free water). `vol_j` =
/// m / rho_j.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn delta_diffusion(
    rho_i: f32,
    rho_j: f32,
    g_mean: Vec2,
    vol_j: f32,
    d: Vec2,
    r2: f32,
    f: f32,
    p: &Params,
) -> f32 {
    let psi = if p.delta_form != DELTA_HYDROSTATIC {
        rho_i - rho_j - g_mean.dot(d)
    } else {
        let hydro = p.rho0_w * p.gravity * d.y / (p.c_w * p.c_w); // d.y = y_i - y_j
        rho_i - rho_j + hydro
    };
    2.0 * p.delta_w * p.h * p.c_w * vol_j * psi * f * r2 / (r2 + 0.01 * p.h * p.h)
}

// CPU only: the per-particle body that the shader runs inline in density_strain_rate.
/// Per particle: (D rho / Dt, velocity gradient, pore pressure). The pore pressure is that
/// at a soil particle. `terms` are `cpu::particle_terms`.
#[inline]
fn particle(
    i: usize,
    st: &State,
    terms: &[[f32; 4]],
    grad_rho: &[Vec2],
    grid: &Grid,
    p: &Params,
) -> (f32, [f32; 4], f32) {
    let ki = st.kind[i];
    if !is_mobile(ki) {
        return (0.0, [0.0; 4], 0.0);
    }
    let water = ki == KIND_WATER;
    let (mass, rho_i, vi, ui) = (
        if water { p.mass_w } else { p.mass_s },
        st.rho[i],
        st.vel[i],
        st.vel_adv[i],
    );
    // The particle's own density gradient (`cpu::density_gradient`), read once.
    let grad_rho_i = if water && p.delta_form != DELTA_HYDROSTATIC {
        grad_rho[i]
    } else {
        Vec2::ZERO
    };
    let mut drho = 0.0f32;
    let mut l = [0.0f32; 4];
    let mut pw_sum = 0.0f32;
    let mut w_sum = 0.0f32;
    // The soil's kernel-gradient correction (physics::kernel::gradient_correction): M, and
    // the velocity differences against the bare gradient for the density rate.
    let correct = ki == KIND_SOIL && p.soil_gradient == SOIL_GRADIENT_CORRECTED;
    let (mut m, mut dvg) = ([0.0f32; 4], [0.0f32; 4]);
    grid.for_each_pair(i, &st.pos, |j, d, r2, w_ij, f_ij| {
        let kj = st.kind[j];
        let same = if water {
            kj == KIND_WATER
        } else {
            is_soil_phase(kj)
        };
        let wall = if water {
            is_boundary(kj)
        } else {
            is_soil_wall(kj)
        };
        if same || wall {
            let f = f_ij;
            let g = d * f;
            let vj = if water || same {
                st.vel[j]
            } else {
                soil_wall_velocity(kj, st.pos[j], vi, p)
            };
            let dv = vj - vi;
            // eq. 13 with v_i - v_j = -dv, on the velocities the particles move with (the
            // transport velocity for water; walls do not move).
            let du = if water { st.vel_adv[j] - ui } else { dv };
            drho -= mass * du.dot(g);
            if same && water && p.delta_w > 0.0 {
                let g_mean = if p.delta_form != DELTA_HYDROSTATIC {
                    0.5 * (grad_rho_i + grad_rho[j])
                } else {
                    Vec2::ZERO
                };
                drho += delta_diffusion(rho_i, st.rho[j], g_mean, terms[j][0], d, r2, f, p);
            }
            // V_j = m / rho_j (m / rho_kin for soil); walls mirror i's.
            let vol = terms[if same { j } else { i }][0];
            let gv = g * vol;
            if correct {
                m[0] -= vol * d.x * g.x;
                m[1] -= vol * d.x * g.y;
                m[2] -= vol * d.y * g.x;
                m[3] -= vol * d.y * g.y;
                dvg[0] += dv.x * g.x;
                dvg[1] += dv.x * g.y;
                dvg[2] += dv.y * g.x;
                dvg[3] += dv.y * g.y;
            }
            l[0] += dv.x * gv.x;
            l[1] += dv.x * gv.y;
            l[2] += dv.y * gv.x;
            l[3] += dv.y * gv.y;
        } else if !water && kj == KIND_WATER {
            let w = w_ij * terms[j][0];
            pw_sum += w * st.pressure[j];
            w_sum += w;
        }
    });
    if water {
        return (drho, l, 0.0);
    }
    let pore = if w_sum > 0.0 { pw_sum / w_sum } else { 0.0 };
    if correct && gradient_correctable(m) {
        // L M^-1, and eq. 13 on the corrected gradient: -m sum_j dv . (M^-T grad W).
        let inv = gradient_correction(m);
        let l = [
            l[0] * inv[0] + l[1] * inv[2],
            l[0] * inv[1] + l[1] * inv[3],
            l[2] * inv[0] + l[3] * inv[2],
            l[2] * inv[1] + l[3] * inv[3],
        ];
        let tr = dvg[0] * inv[0] + dvg[1] * inv[2] + dvg[2] * inv[1] + dvg[3] * inv[3];
        return (-mass * tr, l, pore);
    }
    (drho, l, pore)
}

pub fn density_strain_rate(st: &State, grid: &Grid, p: &Params, out: &mut Rates) {
    let mut terms = std::mem::take(&mut out.terms);
    particle_terms(st, p, &mut terms);
    // Written by `cpu::density_gradient` before this pass where the case uses it.
    let out_grad_rho = std::mem::take(&mut out.grad_rho);
    out.drho
        .par_iter_mut()
        .zip(out.grad_v.par_iter_mut())
        .zip(out.pore_p.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((drho, gv), pore))| {
            (*drho, *gv, *pore) = particle(i, st, &terms, &out_grad_rho, grid, p);
        });
    out.terms = terms;
    out.grad_rho = out_grad_rho;
}
