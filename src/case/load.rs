//! A surface load on the soil (`[load]`): its schema, its checks and the constants the
//! solver takes from it. A pressure q applied at t = 0 to the top of the soil skeleton
//! (the soil particles of the top lattice row, over x), as Terzaghi's consolidation test
//! loads it (`validate consolidation`). Each column of width dx carries the force q dx (per
//! unit depth), spread over the rows within the kernel's reach 2h of the surface by the
//! kernel's weight of their initial depth, W((r + 1/2) dx) / sum_r W((r + 1/2) dx): an
//! acceleration load_acc W(d) in -y (`physics::load_acceleration`, added by the momentum
//! pass of both backends). At h = 1.5 dx the top row takes 80.8 % of the load, the second
//! 18.8 %, the third 0.4 %.
//!
//! The loaded particles are found by their initial position (`State::pos0`) inside
//! [load_x0, load_x1): the load stays on the rows it was put on however far they settle.

use super::validation::{approx, num, positive};
use super::{bad, CaseError, CaseFile};
use crate::physics::{kernel::wendland_w, Params, KIND_SOIL};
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

/// Fill the load's constants of `p` from the case and the particles as placed: the surface
/// half a spacing above the top row of the free soil over the span, and load_acc = q /
/// (rho_s dx sum_r W((r + 1/2) dx)). No load, or no soil under the span: load_acc = 0.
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
        // The rows' weights, with the same f32 kernel the solver evaluates.
        let mut weights = 0.0f64;
        for r in 0.. {
            let d = (r as f32 + 0.5) * p.dx;
            if d >= 2.0 * p.h {
                break;
            }
            weights += wendland_w(d * d, p) as f64;
        }
        p.load_acc = (l.pressure / (p.rho0_s as f64 * p.dx as f64 * weights)) as f32;
        p.load_y0 = top + 0.5 * p.dx;
        p.load_x0 = x0;
        p.load_x1 = x1;
    }
}
