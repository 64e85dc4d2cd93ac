//! A case's particles and constants: the grid, `Params`, the lattice of particles (with a
//! warning for a dry seam in saturated ground) and the derived constants for the reports.

use crate::case::Derived;
use crate::case::{geometry, CaseFile};
use crate::physics::{Params, DELTA_HYDROSTATIC, DELTA_RENORMALISED_IN_SOIL};
use crate::solver::grid::GridSpec;
use crate::state::State;

/// Particles and constants of a case.
pub struct Setup {
    pub params: Params,
    pub state: State,
    pub derived: Derived,
}

pub fn setup(case: &CaseFile) -> Setup {
    let grid = GridSpec::for_case(case);
    let mut params = Params::from_case(case, grid, 0);
    let mut state = geometry::build_particles(case, &params);
    crate::seepage::initial_pore_water(case, &mut state, &params);
    let seams = geometry::dry_seams(&state, case.resolution.dx);
    if let Some(first) = seams.first() {
        log::warn!(
            "{}: {} soil sites have no pore water but water on both sides in their row (the \
             first at x = {:.4} m, y = {:.4} m): the water regions leave a dry seam in \
             saturated ground, e.g. under a sheet pile's tip; add a water region over it \
             (as cases/kodaka2001.toml does)",
            case.name,
            seams.len(),
            first.x,
            first.y
        );
    }
    params.n_particles = state.len() as u32;
    params.no_porous = u32::from(!state.kind.iter().any(|&k| crate::physics::is_porous(k)));
    // Without soil all water is free: the hydrostatic form exactly, without the gradient pass.
    if params.no_porous == 1 && params.delta_form == DELTA_RENORMALISED_IN_SOIL {
        params.delta_form = DELTA_HYDROSTATIC;
    }
    crate::case::load::apply(case, &state, &mut params);
    Setup {
        params,
        state,
        derived: Derived::from_case(case),
    }
}
