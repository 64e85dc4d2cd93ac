//! Soil filter (the GPU's filter.wgsl does the same): every `filter_every` steps, at the start
//! of a step, each soil particle's density, kinematic density and deviatoric stress are
//! replaced by their
//! moving-least-squares fit (linear) over the soil skeleton around it (`average`; the
//! Shepard average sum_j phi_j V_j W_ij / sum_j V_j W_ij where the neighbourhood is too thin
//! for a linear fit), V_j = m_s / rho_j, j soil (i included); then the Hooke pressure
//! (eq. 19) and the Mohr-Coulomb return follow from the filtered values.
//!
//! Why: the soil pressure comes from the continuity density (eqs. 13, 19), which in SPH
//! carries particle-to-particle noise (±100 % between neighbours near a free surface). A
//! particle whose pressure the noise lowers sits on the yield cap S_f = c + P tan φ and
//! yields, so a dry column yields almost everywhere and flows as a weaker material (docs/validation.md,
//! column collapse). The fit keeps a linear field (the geostatic stress)
//! everywhere, edges included, and removes the noise at the scale of a particle; Bui et al.
//! and Nguyen et al. (2017) regularise the soil stress with MLS for the same reason. Off (0)
//! unless the case asks.
//!
//! The shader's `is_filter_step` is `solver::is_filter_step` here: the host decides which
//! steps filter on both backends (the shader checks again).

use crate::physics::{hooke_pressure, mohr_coulomb_return, Params, KIND_SOIL};
use crate::solver::grid::Grid;
use crate::state::State;
use rayon::prelude::*;

/// Below this, det(A) / A_00^3 marks a neighbourhood too thin for a linear fit (a particle
/// alone, or neighbours in a line): the filter falls back to the Shepard average there. A
/// full neighbourhood gives about 0.04 (the kernel's second moment squared), a half one at a
/// free surface about a quarter of that.
pub const MLS_MIN_DET: f32 = 1e-3;

/// The first column of A^-1, for the symmetric moment matrix A given as its upper triangle
/// (a00, a01, a02, a11, a12, a22); Shepard's (1/a00, 0, 0) where A is too thin to invert.
#[inline]
pub fn mls_beta(a: [f32; 6]) -> [f32; 3] {
    let [a00, a01, a02, a11, a12, a22] = a;
    let c0 = a11 * a22 - a12 * a12;
    let c1 = a02 * a12 - a01 * a22;
    let c2 = a01 * a12 - a02 * a11;
    let det = a00 * c0 + a01 * c1 + a02 * c2;
    if det > MLS_MIN_DET * a00 * a00 * a00 {
        [c0 / det, c1 / det, c2 / det]
    } else {
        [1.0 / a00, 0.0, 0.0]
    }
}

// CPU only: the per-particle body that the shader runs inline in soil_filter.
/// The filtered (density, deviatoric stress) of soil particle `i`: the moving-least-squares
/// fit, linear in x and y, of each field over the soil around it, evaluated at x_i,
/// phi_i = beta . sum_j V_j W_ij p_j phi_j, p_j = (1, (x_j - x_i)/h, (y_j - y_i)/h),
/// beta = A^-1 e_1, A = sum_j V_j W_ij p_j p_j^T. A linear field is kept exactly, also at a
/// free surface or a wall, where the Shepard average (the zeroth-order fit) would pull the
/// geostatic stress of the top layer towards the deeper soil's.
#[inline]
fn average(i: usize, st: &State, grid: &Grid, p: &Params) -> (f32, f32, [f32; 4]) {
    // Moment matrix A (upper triangle) and the sums V W p_j phi_j, p = (1, px, py), for
    // phi = rho and rho_kin ([p component]) and the four stress components ([p component]
    // [stress]).
    let mut a = [0.0f32; 6];
    let mut f_rho = [0.0f32; 3];
    let mut f_rk = [0.0f32; 3];
    let mut f_s = [[0.0f32; 4]; 3];
    let inv_h = 1.0 / p.h;
    grid.for_each_pair(i, &st.pos, |j, d, _r2, w_ij, _f_ij| {
        if st.kind[j] == KIND_SOIL {
            let w = w_ij * (p.mass_s / st.rho[j]);
            let (px, py) = (-d.x * inv_h, -d.y * inv_h);
            a[0] += w;
            a[1] += w * px;
            a[2] += w * py;
            a[3] += w * px * px;
            a[4] += w * px * py;
            a[5] += w * py * py;
            let (rj, rkj, sj) = (st.rho[j], st.rho_kin[j], st.stress[j]);
            for (k, wk) in [w, w * px, w * py].into_iter().enumerate() {
                f_rho[k] += wk * rj;
                f_rk[k] += wk * rkj;
                for c in 0..4 {
                    f_s[k][c] += wk * sj[c];
                }
            }
        }
    });
    // i itself is among its neighbours, so a[0] > 0.
    let b = mls_beta(a);
    let rho_f = b[0] * f_rho[0] + b[1] * f_rho[1] + b[2] * f_rho[2];
    let rk_f = b[0] * f_rk[0] + b[1] * f_rk[1] + b[2] * f_rk[2];
    let s_f = [0, 1, 2, 3].map(|c| b[0] * f_s[0][c] + b[1] * f_s[1][c] + b[2] * f_s[2][c]);
    (rho_f, rk_f, s_f)
}

/// Filter the soil of `st` in place; `grid` must be built on `st`'s positions.
pub fn soil_filter(st: &mut State, grid: &Grid, p: &Params) {
    let filtered: Vec<Option<(f32, f32, [f32; 4])>> = (0..st.len())
        .into_par_iter()
        .map(|i| (st.kind[i] == KIND_SOIL).then(|| average(i, st, grid, p)))
        .collect();
    for (i, f) in filtered.into_iter().enumerate() {
        if let Some((rho, rho_k, s)) = f {
            let pr = hooke_pressure(rho, p);
            st.rho[i] = rho;
            st.rho_kin[i] = rho_k;
            st.pressure[i] = pr;
            st.stress[i] = mohr_coulomb_return(s, pr, p);
        }
    }
}
