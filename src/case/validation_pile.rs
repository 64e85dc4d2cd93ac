//! Validation of a case's `[sheet_pile]` (given, or derived by `[sheet_pile_problem]`): inside
//! the tank, embedded in soil with soil under its tip, and representable on the lattice (at
//! least `geometry::MIN_PILE_COLUMNS` columns, its tip on a row; `geometry::simulated_pile`).

use super::queries::soil_bottom_at;
use super::schema::*;
use super::validation::{approx, num, positive};
use super::{bad, CaseError};

pub(super) fn validate_sheet_pile(case: &CaseFile) -> Result<(), CaseError> {
    let res = &case.resolution;
    let Some(p) = &case.sheet_pile else {
        return Ok(());
    };
    positive("sheet_pile.thickness", p.thickness)?;
    positive("sheet_pile.embedment", p.embedment)?;
    let half = p.thickness / 2.0;
    if !(p.x.is_finite() && p.x - half > 0.0 && p.x + half < case.tank.width) {
        return Err(bad(
            "sheet_pile.x",
            num(p.x),
            format!(
                "the pile (thickness {}) must lie inside the tank, 0 < x -/+ thickness/2 < {}",
                num(p.thickness),
                num(case.tank.width)
            ),
        ));
    }
    let surface = case.soil_surface_at(p.x).ok_or_else(|| {
        bad(
            "sheet_pile.x",
            num(p.x),
            "no soil region spans the pile: a sheet pile must be embedded in soil",
        )
    })?;
    if !(p.top.is_finite() && p.top > surface && p.top <= case.tank.height) {
        return Err(bad(
            "sheet_pile.top",
            num(p.top),
            format!(
                "must lie above the soil surface ({} m) and at most the tank height ({} m)",
                num(surface),
                num(case.tank.height)
            ),
        ));
    }
    // The tip must stay in soil: measure from the bottom of the soil column under the
    // pile (stacked regions count as one column), not from the tank floor.
    let bottom = soil_bottom_at(case, p.x).unwrap_or(0.0);
    let depth = surface - bottom;
    let max_embedment = depth - 2.0 * res.dx;
    if p.embedment >= max_embedment {
        return Err(bad(
                "sheet_pile.embedment",
                num(p.embedment),
                format!(
                    "must be < {} m: the pile tip must leave at least 2 dx of soil under it (the soil at x = {} is {} m deep, y = [{}, {}])",
                    approx(max_embedment),
                    num(p.x),
                    approx(depth),
                    num(bottom),
                    num(surface)
                ),
            ));
    }
    // The pile is round(t/dx) particle columns, at least two, and its tip a lattice row
    // edge (`geometry::simulated_pile`).
    let min = super::geometry::MIN_PILE_COLUMNS;
    // A derived pile is named by the key the user wrote.
    let key = |derived: &str, own: &str| {
        if case.sheet_pile_problem.is_some() {
            format!("sheet_pile_problem.{derived}")
        } else {
            format!("sheet_pile.{own}")
        }
    };
    if super::geometry::pile_columns(p.thickness, res.dx) < min {
        return Err(bad(
                &key("pile_thickness", "thickness"),
                num(p.thickness),
                format!(
                    "is {} particle column(s) at dx = {} m (round(thickness/dx)); a pile needs at least {min} (one column leaks or stirs the water beside it): dx <= {} m represents this thickness, or state at least {} m",
                    super::geometry::pile_columns(p.thickness, res.dx),
                    num(res.dx),
                    approx(p.thickness / min as f64),
                    approx(min as f64 * res.dx)
                ),
            ));
    }
    let simulated = super::geometry::simulated_pile(case).map(|s| s.embedment);
    if simulated.is_some_and(|d| d < 0.5 * res.dx) {
        return Err(bad(
                &key("embedment", "embedment"),
                num(p.embedment),
                format!(
                    "is represented by no lattice row at dx = {} m (the tip is put on the row edge nearest it); dx <= {} m represents it",
                    num(res.dx),
                    approx(p.embedment)
                ),
            ));
    }
    Ok(())
}
