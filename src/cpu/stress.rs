//! Soil stress rate: Jaumann rate of the deviatoric stress (eq. 20) in plane strain,
//! dS/dt = 2G (eps - tr(eps)/3 I) + S . omega^T + omega . S, with eps and omega from the
//! velocity gradient (eqs. 21, 22). eps_zz = omega_xz = omega_yz = 0 in plane strain, so
//! S_zz changes only through the volumetric term. Local: no neighbours.

use super::Rates;
use crate::physics::{Params, KIND_SOIL};
use crate::state::State;
use rayon::prelude::*;

/// Jaumann stress rate of one particle from its deviatoric stress `s` = (sxx, syy, sxy, szz)
/// and velocity gradient `l` = (dvx/dx, dvx/dy, dvy/dx, dvy/dy).
#[inline]
pub fn jaumann_rate(s: [f32; 4], l: [f32; 4], shear_g: f32) -> [f32; 4] {
    let exx = l[0];
    let eyy = l[3];
    let exy = 0.5 * (l[1] + l[2]); // eq. 21
    let wxy = 0.5 * (l[1] - l[2]); // eq. 22: omega^{xy}; omega^{yx} = -omega^{xy}
    let tr3 = (exx + eyy) / 3.0;
    let two_g = 2.0 * shear_g;
    [
        two_g * (exx - tr3) + 2.0 * s[2] * wxy,
        two_g * (eyy - tr3) - 2.0 * s[2] * wxy,
        two_g * exy + (s[1] - s[0]) * wxy,
        two_g * (-tr3),
    ]
}

pub fn stress_rate(st: &State, p: &Params, out: &mut Rates) {
    out.dstress
        .par_iter_mut()
        .zip(out.grad_v.par_iter())
        .enumerate()
        .for_each(|(i, (ds, l))| {
            *ds = if st.kind[i] == KIND_SOIL {
                jaumann_rate(st.stress[i], *l, p.shear_g)
            } else {
                [0.0; 4]
            };
        });
}
