//! `[sheet_pile_problem]`: the sheet-pile problem by its engineering quantities, turned into
//! the explicit case it stands for (water and soil regions, the pile, the inflow and the
//! outflow) right after parsing, so that everything downstream (validation, particles,
//! probes) sees an ordinary case. The pore water under the pile's tip is part of it.

use super::schema::*;
use super::validation::num;
use super::{bad, CaseError};

fn rect(x: [f64; 2], y: [f64; 2]) -> Region {
    Region { x, y, held: false }
}

/// Fill in what `[sheet_pile_problem]` derives; a case with the problem and explicit regions,
/// pile, inflow or outflow as well is refused (one description of the geometry only).
pub fn derive(case: &mut CaseFile) -> Result<(), CaseError> {
    let Some(p) = case.sheet_pile_problem.clone() else {
        return Ok(());
    };
    let both = |what: &str| {
        bad(
            what,
            "given",
            "must not be given with [sheet_pile_problem], which derives it (remove one of the two)",
        )
    };
    let water = case.water.as_mut().ok_or_else(|| {
        bad(
            "water",
            "missing",
            "[sheet_pile_problem] needs a [water] table",
        )
    })?;
    if !water.regions.is_empty() {
        return Err(both("water.regions"));
    }
    let soil = case.soil.as_mut().ok_or_else(|| {
        bad(
            "soil",
            "missing",
            "[sheet_pile_problem] needs a [soil] table",
        )
    })?;
    if !soil.regions.is_empty() {
        return Err(both("soil.regions"));
    }
    for (what, given) in [
        ("sheet_pile", case.sheet_pile.is_some()),
        ("inflow", case.inflow.is_some()),
        ("outflow", case.outflow.is_some()),
    ] {
        if given {
            return Err(both(what));
        }
    }
    let (w, h) = (case.tank.width, case.tank.height);
    let f = "sheet_pile_problem.";
    // `v` in the interval from `lo` to `hi`, each end closed or open.
    let within = |name: &str, v: f64, (lo, lo_in): (f64, bool), (hi, hi_in): (f64, bool)| {
        let above = if lo_in { v >= lo } else { v > lo };
        let below = if hi_in { v <= hi } else { v < hi };
        if v.is_finite() && above && below {
            Ok(())
        } else {
            Err(bad(
                &format!("{f}{name}"),
                num(v),
                format!(
                    "must lie in {}{}, {}{}",
                    if lo_in { '[' } else { '(' },
                    num(lo),
                    num(hi),
                    if hi_in { ']' } else { ')' }
                ),
            ))
        }
    };
    let open = |v: f64| (v, false);
    let closed = |v: f64| (v, true);
    within("soil_depth", p.soil_depth, open(0.0), open(h))?;
    within("embedment", p.embedment, open(0.0), open(p.soil_depth))?;
    within("pile_thickness", p.pile_thickness, open(0.0), open(w))?;
    within("clearance", p.clearance, closed(0.0), open(w))?;
    let (x0, x1) = (
        p.pile_x - 0.5 * p.pile_thickness,
        p.pile_x + 0.5 * p.pile_thickness,
    );
    let margin = 0.5 * p.pile_thickness + p.clearance;
    within("pile_x", p.pile_x, open(margin), open(w - margin))?;
    within(
        "downstream_level",
        p.downstream_level,
        open(p.soil_depth),
        open(h),
    )?;
    within(
        "upstream_level",
        p.upstream_level,
        closed(p.downstream_level),
        open(h),
    )?;
    let top = p.pile_top.unwrap_or(h - 0.1 * h);
    within("pile_top", top, open(p.upstream_level), closed(h))?;
    within("rise_rate", p.rise_rate, closed(0.0), open(f64::INFINITY))?;
    if let Some(m) = p.max_level {
        within("max_level", m, closed(p.upstream_level), open(h))?;
    }
    soil.regions = vec![rect([0.0, w], [0.0, p.soil_depth])];
    // The water on each side, split at the pile's centre: the pile leaves out the sites it
    // holds (`geometry::build_particles`), so the water reaches its faces wherever the
    // lattice puts them, and the pore water under its tip is there too.
    water.regions = vec![
        rect([0.0, p.pile_x], [0.0, p.upstream_level]),
        rect([p.pile_x, w], [0.0, p.downstream_level]),
    ];
    case.sheet_pile = Some(SheetPile {
        x: p.pile_x,
        thickness: p.pile_thickness,
        top,
        embedment: p.embedment,
    });
    case.inflow = Some(Inflow {
        x: [0.0, x0 - p.clearance],
        level: Some(p.upstream_level),
        rise_rate: p.rise_rate,
        max_level: p.max_level,
        capacity: None,
    });
    case.outflow = Some(Outflow {
        x: [x1 + p.clearance, w],
        y: [p.downstream_level, h],
    });
    Ok(())
}
