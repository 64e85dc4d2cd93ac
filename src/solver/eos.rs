//! The equations of state and the Mohr-Coulomb return: per particle at the end of each CPU
//! integrate stage (`eos_particle`; the GPU's integrate pass does the same in
//! shaders/integrate.wgsl), and over a whole state for the initial pressures of a case's
//! particles (`eos_all`).

use crate::physics::{
    hooke_pressure, mohr_coulomb_return, tait_pressure, Params, KIND_SEDIMENT, KIND_SOIL,
    KIND_WATER,
};
use crate::state::State;
use rayon::prelude::*;

/// Equations of state (16, 19) for every particle and the Mohr-Coulomb return of the soil
/// deviatoric stress (none for sediment).
pub fn eos_all(st: &mut State, p: &Params) {
    let kind = &st.kind;
    let rho = &st.rho;
    st.pressure
        .par_iter_mut()
        .zip(st.stress.par_iter_mut())
        .enumerate()
        .for_each(|(i, (pr, s))| eos_particle(kind[i], rho[i], pr, s, p));
}

/// `eos_all` for one particle of kind `kind` and density `rho`: its pressure `pr` and, for
/// soil, the return of its stress `s` (the CPU integrate applies it inside its own loop).
#[inline]
pub fn eos_particle(kind: u32, rho: f32, pr: &mut f32, s: &mut [f32; 4], p: &Params) {
    match kind {
        KIND_WATER => *pr = tait_pressure(rho, p),
        KIND_SOIL => {
            *pr = hooke_pressure(rho, p);
            *s = mohr_coulomb_return(*s, *pr, p);
        }
        KIND_SEDIMENT => {
            // No skeleton: compression only, no shear.
            *pr = hooke_pressure(rho, p).max(0.0);
            *s = [0.0; 4];
        }
        _ => {}
    }
}
