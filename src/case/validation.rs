//! Field validation of a parsed case: every value in its range, regions inside the tank and
//! holding particles, the pile in the soil; errors name the field, the bad value and the
//! allowed range. The inflow, outflow, failure and erosion sections, and the time step, are
//! checked in `validation_flow`, the sheet pile in `validation_pile`.

use super::schema::*;
use super::validation_flow::{check_f32_range, check_time_step, validate_inflow_outflow};
use super::validation_pile::validate_sheet_pile;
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
        if !DELTA_FORMS.contains(&w.delta_form.as_str()) {
            return Err(bad(
                "water.delta_form",
                format!("\"{}\"", w.delta_form),
                "must be \"hydrostatic\", \"renormalised\" or \"renormalised_in_soil\"",
            ));
        }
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
        if s.permeability_law != "constant" && s.permeability_law != "kozeny_carman" {
            return Err(bad(
                "soil.permeability_law",
                format!("\"{}\"", s.permeability_law),
                "must be \"constant\" or \"kozeny_carman\"",
            ));
        }
        if s.gradient != "corrected" && s.gradient != "plain" {
            return Err(bad(
                "soil.gradient",
                format!("\"{}\"", s.gradient),
                "must be \"corrected\" or \"plain\"",
            ));
        }
        if s.walls != "no_slip" && s.walls != "free_slip" {
            return Err(bad(
                "soil.walls",
                format!("\"{}\"", s.walls),
                "must be \"no_slip\" or \"free_slip\"",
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
    validate_sheet_pile(case)?;
    validate_inflow_outflow(case)?;
    super::load::check(case)?;
    let run = &case.run;
    positive("run.t_end", run.t_end)?;
    positive("run.output_interval", run.output_interval)?;
    non_negative("run.frame_every", run.frame_every)?;
    in_open("run.cfl", run.cfl, 0.0, 1.0, "")?;
    if !["predictor_corrector", "leapfrog", "staggered"].contains(&run.integrator.as_str()) {
        return Err(bad(
            "run.integrator",
            format!("\"{}\"", run.integrator),
            "must be \"predictor_corrector\", \"leapfrog\" or \"staggered\"",
        ));
    }
    if run.drag != "explicit" && run.drag != "implicit" {
        return Err(bad(
            "run.drag",
            format!("\"{}\"", run.drag),
            "must be \"explicit\" or \"implicit\"",
        ));
    }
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
