//! Field validation of a parsed case: every value in its range, regions inside the tank and
//! holding particles, the pile in the soil; errors name the field, the bad value and the
//! allowed range. The inflow, outflow, failure and erosion sections, and the time step, are
//! checked in `validation_flow`.

use super::queries::soil_bottom_at;
use super::schema::*;
use super::validation_flow::{check_f32_range, check_time_step, validate_inflow_outflow};
use super::{bad, estimate_particles, CaseError};

/// A number as the user would write it: plain for ordinary magnitudes, exponent notation for
/// very large or small ones (Rust's `Display` would print 1e300 as 301 digits).
pub(super) fn num(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() || a == 0.0 || (1e-4..1e9).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A computed bound, rounded to 9 significant digits so that float noise (0.2 - 2 * 0.01 =
/// 0.18000000000000002) does not show in messages.
pub(super) fn approx(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return num(v);
    }
    let scale = 10f64.powi(8 - v.abs().log10().floor() as i32);
    let r = (v * scale).round() / scale;
    num(if r.is_finite() { r } else { v })
}

pub(super) fn positive(field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, num(v), "must be a finite number > 0"))
    }
}

pub(super) fn non_negative(field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(field, num(v), "must be a finite number >= 0"))
    }
}

pub(super) fn in_open(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), CaseError> {
    if v.is_finite() && v > lo && v < hi {
        Ok(())
    } else {
        Err(bad(
            field,
            num(v),
            format!(
                "must lie in the open interval ({}, {}){unit}",
                num(lo),
                num(hi)
            ),
        ))
    }
}

pub(super) fn in_closed(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), CaseError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(bad(
            field,
            num(v),
            format!("must lie in [{}, {}]", num(lo), num(hi)),
        ))
    }
}

pub(super) fn fmt_region(r: &Region) -> String {
    format!(
        "x = [{}, {}], y = [{}, {}]",
        num(r.x[0]),
        num(r.x[1]),
        num(r.y[0]),
        num(r.y[1])
    )
}

/// Whether `[lo, hi)` holds a lattice site (i + 1/2) dx, as `geometry` fills it. Sites are dx
/// apart, so only the first two candidates need a look.
pub(super) fn holds_site(lo: f64, hi: f64, dx: f64) -> bool {
    if hi - lo >= dx {
        return true;
    }
    let i0 = (lo / dx).floor();
    [i0, i0 + 1.0].iter().any(|i| {
        let x = (i + 0.5) * dx;
        x >= lo && x < hi
    })
}

pub(super) fn check_regions(
    field: &str,
    regions: &[Region],
    tank: &Tank,
    dx: f64,
) -> Result<(), CaseError> {
    if regions.is_empty() {
        return Err(bad(field, "[]", "needs at least one region"));
    }
    for (i, r) in regions.iter().enumerate() {
        let f = format!("{field}[{i}]");
        let finite = r.x.iter().chain(r.y.iter()).all(|v| v.is_finite());
        if !finite || r.x[0] >= r.x[1] || r.y[0] >= r.y[1] {
            return Err(bad(
                &f,
                fmt_region(r),
                "needs finite bounds with x0 < x1 and y0 < y1",
            ));
        }
        if r.x[0] < 0.0 || r.x[1] > tank.width || r.y[0] < 0.0 || r.y[1] > tank.height {
            return Err(bad(
                &f,
                fmt_region(r),
                format!(
                    "lies outside the tank x = [0, {}], y = [0, {}]",
                    num(tank.width),
                    num(tank.height)
                ),
            ));
        }
        if !(holds_site(r.x[0], r.x[1], dx) && holds_site(r.y[0], r.y[1], dx)) {
            return Err(bad(
                &f,
                fmt_region(r),
                format!(
                    "holds no particle at dx = {} (particles sit at ((i + 1/2) dx, (j + 1/2) dx)): make it at least dx wide and high",
                    num(dx)
                ),
            ));
        }
        for (j, q) in regions.iter().enumerate().take(i) {
            let overlap = r.x[0] < q.x[1] && q.x[0] < r.x[1] && r.y[0] < q.y[1] && q.y[0] < r.y[1];
            if overlap {
                return Err(bad(
                    &f,
                    fmt_region(r),
                    format!(
                        "overlaps {field}[{j}] ({}); regions of one material must not overlap",
                        fmt_region(q)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Validate a parsed case. The first problem found is returned.
pub fn validate(case: &CaseFile) -> Result<(), CaseError> {
    if case.name.trim().is_empty() {
        return Err(bad("name", "\"\"", "must not be empty"));
    }
    // The name becomes the default output folder runs/<name>: it must not leave runs/.
    let n = case.name.as_str();
    if n.contains(['/', '\\']) || n == "." || n == ".." {
        return Err(bad(
            "name",
            format!("{n:?}"),
            "must be a plain folder name (no '/' or '\\', not \".\" or \"..\"): it names the output folder runs/<name>",
        ));
    }
    positive("tank.width", case.tank.width)?;
    positive("tank.height", case.tank.height)?;
    let res = &case.resolution;
    positive("resolution.dx", res.dx)?;
    let min_side = case.tank.width.min(case.tank.height);
    if res.dx > min_side / 4.0 {
        return Err(bad(
            "resolution.dx",
            num(res.dx),
            format!(
                "must be at most a quarter of the smaller tank side ({} m), i.e. <= {} m",
                num(min_side),
                approx(min_side / 4.0)
            ),
        ));
    }
    in_closed("resolution.h_over_dx", res.h_over_dx, 1.0, 2.0)?;
    let needed = (2.0 * res.h_over_dx).ceil() as u32;
    if res.boundary_layers < needed || res.boundary_layers > 8 {
        return Err(bad(
            "resolution.boundary_layers",
            res.boundary_layers,
            format!(
                "must cover the kernel support 2h = {:.2} dx: use {needed} to 8 layers",
                2.0 * res.h_over_dx
            ),
        ));
    }
    positive("gravity", case.gravity)?;
    if case.water.is_none() && case.soil.is_none() {
        return Err(bad(
            "water/soil",
            "none",
            "a case needs a [water] or a [soil] table",
        ));
    }
    if let Some(w) = &case.water {
        positive("water.density", w.density)?;
        non_negative("water.viscosity", w.viscosity)?;
        in_closed("water.tait_exponent", w.tait_exponent, 1.0, 10.0)?;
        if let Some(c) = w.sound_speed {
            positive("water.sound_speed", c)?;
        }
        in_closed("water.speed_factor", w.speed_factor, 1.0, 100.0)?;
        in_closed("water.alpha", w.alpha, 0.0, 10.0)?;
        in_closed("water.beta", w.beta, 0.0, 10.0)?;
        // delta-SPH is used with delta ~ 0.1; 0 turns it off.
        in_closed("water.delta", w.delta, 0.0, 1.0)?;
        check_regions("water.regions", &w.regions, &case.tank, res.dx)?;
        if let Some(i) = w.regions.iter().position(|r| r.held) {
            return Err(bad(
                &format!("water.regions[{i}].held"),
                true,
                "`held` applies to soil regions only (a porous grid of held soil)",
            ));
        }
    }
    if let Some(s) = &case.soil {
        positive("soil.density", s.density)?;
        positive("soil.young_modulus", s.young_modulus)?;
        in_open("soil.poisson_ratio", s.poisson_ratio, 0.0, 0.5, "")?;
        non_negative("soil.cohesion", s.cohesion)?;
        in_open(
            "soil.friction_angle",
            s.friction_angle,
            0.0,
            90.0,
            " degrees",
        )?;
        in_open("soil.porosity", s.porosity, 0.0, 1.0, "")?;
        positive("soil.permeability", s.permeability)?;
        in_closed("soil.stiffness_scale", s.stiffness_scale, 1e-6, 1.0)?;
        in_closed("soil.alpha", s.alpha, 0.0, 10.0)?;
        in_closed("soil.beta", s.beta, 0.0, 10.0)?;
        match &s.bulk_modulus {
            BulkModulus::Named(n) if n == "paper" || n == "elastic" => {}
            BulkModulus::Named(n) => {
                return Err(bad(
                    "soil.bulk_modulus",
                    format!("\"{n}\""),
                    "must be \"paper\", \"elastic\" or a number of Pa > 0",
                ))
            }
            BulkModulus::Value(v) => positive("soil.bulk_modulus", *v)?,
        }
        if s.coupling != "mixture" && s.coupling != "paper" {
            return Err(bad(
                "soil.coupling",
                format!("\"{}\"", s.coupling),
                "must be \"mixture\" or \"paper\"",
            ));
        }
        check_regions("soil.regions", &s.regions, &case.tank, res.dx)?;
        if let Some(w) = &case.water {
            // The grain density (1-n) rho_grain = density must exceed the water it displaces
            // or the soil floats: the critical gradient would be negative.
            let grain = s.density / (1.0 - s.porosity);
            if grain <= w.density {
                return Err(bad(
                    "soil.density",
                    num(s.density),
                    format!(
                        "must be > (1 - porosity) * water.density = {} kg/m^3: it implies a grain density {grain:.1} kg/m^3 (density / (1 - porosity)) not above water's {}: the soil would float",
                        approx((1.0 - s.porosity) * w.density),
                        num(w.density)
                    ),
                ));
            }
            // The paper's coupling takes the full rho_w g off the soil's weight (buoyancy
            // fraction 1), so there the soil density itself must exceed water's.
            if s.coupling == "paper" && s.density <= w.density {
                return Err(bad(
                    "soil.density",
                    num(s.density),
                    format!(
                        "must be > water.density = {} kg/m^3 with soil.coupling = \"paper\" (full buoyancy): the submerged unit weight would be <= 0 and the soil would float",
                        num(w.density)
                    ),
                ));
            }
        }
    }
    if let Some(p) = &case.sheet_pile {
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
    }
    validate_inflow_outflow(case)?;
    let run = &case.run;
    positive("run.t_end", run.t_end)?;
    positive("run.output_interval", run.output_interval)?;
    non_negative("run.frame_every", run.frame_every)?;
    in_open("run.cfl", run.cfl, 0.0, 1.0, "")?;
    if let Some([a, b]) = case.diagnostics.level_probes {
        for (i, x) in [a, b].into_iter().enumerate() {
            if !(x.is_finite() && x > 0.0 && x < case.tank.width) {
                return Err(bad(
                    &format!("diagnostics.level_probes[{i}]"),
                    num(x),
                    format!("must lie inside the tank, 0 < x < {}", num(case.tank.width)),
                ));
            }
        }
    }
    let n = estimate_particles(case);
    if n > run.max_particles as f64 {
        let count = if n < 1e12 {
            format!("{n:.0}")
        } else if n.is_finite() {
            format!("{n:.3e}")
        } else {
            "more than 1e308".to_string()
        };
        return Err(bad(
            "resolution.dx",
            num(res.dx),
            format!(
                "would need about {count} particles, over run.max_particles = {}: use a larger dx or raise run.max_particles",
                run.max_particles
            ),
        ));
    }
    check_time_step(case)?;
    check_f32_range(case)
}
