//! The limits a healthy state keeps, shared by both backends: the phases a state holds, the
//! constant time-step limits (viscous, drag), the dt floor below which a step has collapsed,
//! and the state check (finite, in the tank, density in range) run on every checked state.

use super::StepError;
use crate::physics::{
    is_porous, Params, DRAG_IMPLICIT, KIND_IDLE, KIND_NAMES, KIND_SOIL, KIND_WATER,
};
use crate::state::State;

/// The constant limits of a case (viscous and drag), from Params.
pub fn constant_limit(p: &Params, ph: Phases) -> f32 {
    let mut dt = f32::INFINITY;
    if ph.water && p.mu_w > 0.0 {
        dt = dt.min(0.125 * p.h * p.h * p.rho0_w / p.mu_w);
    }
    // The implicit drag is stable at any step (`physics::drag`).
    if ph.water && ph.porous && p.drag_w > 0.0 && p.drag != DRAG_IMPLICIT {
        let rate_s = if ph.soil { p.drag_s / p.rho0_s } else { 0.0 };
        dt = dt.min(1.0 / (p.drag_w / p.rho0_w + rate_s));
    }
    dt
}

/// What a state holds: water, free soil, and any porous soil (free or held).
#[derive(Debug, Clone, Copy)]
pub struct Phases {
    pub water: bool,
    pub soil: bool,
    pub porous: bool,
}

pub fn phases(st: &State) -> Phases {
    Phases {
        water: st.kind.contains(&KIND_WATER),
        soil: st.kind.contains(&KIND_SOIL),
        porous: st.kind.iter().any(|&k| is_porous(k)),
    }
}

/// Sane density range of water and soil particles, as fractions of their rest density.
/// Weakly compressible SPH keeps |rho/rho0 - 1| near the Mach number squared (about 1%
/// with c0 = 10 V): at 1.25 rho0 the Tait pressure is 3.8 B = 0.54 rho0 c0^2, a hundred
/// times any pressure of the flow (hydrostatic rho0 g H = rho0 c0^2/200 with speed_factor
/// 10); below 0.8 rho0 the water is under a tension of 0.79 B that WC-SPH cannot carry.
/// For soil a 25% volumetric compression is far outside an elastic sand. Reaching either
/// bound means the run is blowing up, usually steps before a value turns non-finite.
pub const DENSITY_RANGE: (f32, f32) = (0.8, 1.25);

/// Fraction of the step at rest below which the time step has collapsed (`dt_floor`).
pub const DT_FLOOR_FRACTION: f32 = 1e-3;

/// The smallest acceptable uncapped time step: `DT_FLOOR_FRACTION` times the step of the
/// case at rest, min(cfl h / c_max, viscous and drag limits). A healthy run keeps dt within
/// a few tens of per cent of it (|v| << c0); a thousandfold drop means |v| ~ 1000 c0 or an
/// acceleration 10^6 times the one at rest, i.e. a blow-up, and a run that would crawl.
pub fn dt_floor(p: &Params, ph: Phases) -> f32 {
    let c = if ph.water { p.c_w } else { 0.0 }.max(if ph.soil { p.c_s } else { 0.0 });
    let cfl = if c > 0.0 {
        p.cfl * p.h / c
    } else {
        f32::INFINITY
    };
    let rest = cfl.min(constant_limit(p, ph));
    if rest.is_finite() {
        DT_FLOOR_FRACTION * rest
    } else {
        0.0
    }
}

/// The checks of `CpuSolver::check`, run on any backend's read-back state: the error of the
/// first particle (in index order) that fails one, checked in parallel.
pub fn check_state(st: &State, p: &Params, step: u64, time: f64) -> Result<(), StepError> {
    use rayon::prelude::*;
    // The grid spans the tank, its walls and a margin; outside it a particle has left.
    let top_right = (
        p.grid_x0 + p.grid_nx as f32 * p.cell_width,
        p.grid_y0 + p.grid_ny as f32 * p.cell_height,
    );
    match (0..st.len())
        .into_par_iter()
        .find_map_first(|i| check_particle(st, i, p, top_right, (step, time)).err())
    {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The checks of `check_state` on particle i; `(x1, y1)` the grid's top right corner.
fn check_particle(
    st: &State,
    i: usize,
    p: &Params,
    (x1, y1): (f32, f32),
    (step, time): (u64, f64),
) -> Result<(), StepError> {
    if st.kind[i] == KIND_IDLE {
        return Ok(());
    }
    let kind = KIND_NAMES[st.kind[i] as usize];
    let x = st.pos[i];
    let bad_field = if !x.is_finite() {
        Some("position")
    } else if !st.vel[i].is_finite() {
        Some("velocity")
    } else if !st.rho[i].is_finite() || !st.pressure[i].is_finite() {
        Some("density")
    } else if !st.stress[i].iter().all(|v| v.is_finite()) {
        Some("stress")
    } else {
        None
    };
    let k = st.kind[i];
    if bad_field.is_none() && crate::physics::is_mobile(k) {
        let rho0 = if k == KIND_WATER { p.rho0_w } else { p.rho0_s };
        let (lo, hi) = (DENSITY_RANGE.0 * rho0, DENSITY_RANGE.1 * rho0);
        let rho = st.rho[i];
        if !(lo..=hi).contains(&rho) {
            return Err(StepError::Density {
                step,
                time,
                id: st.id[i] as usize,
                kind,
                rho,
                lo,
                hi,
            });
        }
    }
    if let Some(field) = bad_field {
        let id = st.id[i] as usize;
        return Err(StepError::NonFinite {
            step,
            time,
            id,
            kind,
            field,
        });
    }
    if x.x < p.grid_x0 || x.x > x1 || x.y < p.grid_y0 || x.y > y1 {
        let id = st.id[i] as usize;
        return Err(StepError::LeftTank {
            step,
            time,
            id,
            kind,
            x: x.x,
            y: x.y,
        });
    }
    Ok(())
}
