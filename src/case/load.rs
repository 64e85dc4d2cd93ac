//! A surface load on the soil (`[load]`): its schema, its checks and the constants the
//! solver takes from it. A pressure q applied at t = 0 to the top of the soil skeleton
//! (the soil particles of the top lattice row, over x), as Terzaghi's consolidation test
//! loads it (`validate consolidation`). Each loaded particle carries the force q dx (per
//! unit depth) of its column of width dx: an acceleration q / (rho_s dx) in -y
//! (`physics::Params::load_acc`, added by the momentum pass of both backends).
//!
//! The loaded particles are those at or above `load_y0` (half a spacing below the top row
//! as placed) inside [load_x0, load_x1): found by position, so the top row stays loaded
//! while it settles by less than dx/2 (`validate consolidation` checks its settlement
//! against that).

use super::validation::{approx, num, positive};
use super::{bad, CaseError, CaseFile};
use crate::physics::{Params, KIND_SOIL};
use crate::state::State;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// The surface pressure q [Pa] on the soil, applied at t = 0.
    pub pressure: f64,
    /// The loaded span [x0, x1) [m]; default the whole tank.
    #[serde(default, deserialize_with = "super::schema::opt_pair")]
    pub x: Option<[f64; 2]>,
}

/// `[load]` needs soil; q > 0; the span inside the tank, at least one spacing wide.
pub(super) fn check(case: &CaseFile) -> Result<(), CaseError> {
    let Some(l) = &case.load else {
        return Ok(());
    };
    if case.soil.is_none() {
        return Err(bad(
            "load",
            "[load]",
            "needs a [soil] section: it loads the soil",
        ));
    }
    positive("load.pressure", l.pressure)?;
    if let Some([x0, x1]) = l.x {
        let w = case.tank.width;
        if !(x0.is_finite()
            && x1.is_finite()
            && x0 >= 0.0
            && x1 <= w
            && x1 - x0 >= case.resolution.dx)
        {
            return Err(bad(
                "load.x",
                format!("[{}, {}]", num(x0), num(x1)),
                format!(
                    "must lie in [0, tank.width = {}] and span at least resolution.dx = {}",
                    approx(w),
                    approx(case.resolution.dx)
                ),
            ));
        }
    }
    Ok(())
}

/// Fill the load's constants of `p` from the case and the particles as placed: the top row
/// of the free soil over the span. No load, or no soil under the span: load_acc = 0.
pub fn apply(case: &CaseFile, st: &State, p: &mut Params) {
    let Some(l) = &case.load else {
        return;
    };
    let [x0, x1] = l.x.unwrap_or([0.0, case.tank.width]);
    let (x0, x1) = (x0 as f32, x1 as f32);
    let top = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_SOIL && st.pos[i].x >= x0 && st.pos[i].x < x1)
        .map(|i| st.pos[i].y)
        .fold(f32::NEG_INFINITY, f32::max);
    if top.is_finite() && p.rho0_s > 0.0 {
        p.load_acc = (l.pressure / (p.rho0_s as f64 * p.dx as f64)) as f32;
        p.load_y0 = top - 0.5 * p.dx;
        p.load_x0 = x0;
        p.load_x1 = x1;
    }
}
