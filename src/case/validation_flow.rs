//! Validation of a case's `[inflow]`, `[outflow]`, `[failure]` and `[erosion]`, and of its
//! initial time step and step count.

use super::schema::*;
use super::validation::{approx, num};
use super::{bad, CaseError};
use crate::case::BulkModulus;

/// Smallest initial time step a case may have [s]: below it the parameters are far outside
/// any soil or water (1 mm particles of soil with an unscaled E of 1 GPa step at 3e-7 s).
pub const MIN_DT0: f64 = 1e-12;
/// Most steps a run to `t_end` may need at dt0: beyond it no run finishes, and the clock's
/// landing on output times (f64 on the CPU, a double-single pair of ~48 bits on the GPU)
/// would lose the step in the time's rounding.
pub const MAX_STEPS: f64 = 1e12;

/// The initial time step (the smallest of the CFL, viscous and drag limits) must be a usable
/// number and `t_end` reachable with it; an error names the field that sets it.
pub(super) fn check_time_step(case: &CaseFile) -> Result<(), CaseError> {
    let d = crate::case::Derived::from_case(case);
    let dt = d.dt_initial;
    let speed = |c: f64| {
        if c < 1e5 {
            format!("{c:.1} m/s")
        } else {
            format!("{c:.3e} m/s")
        }
    };
    let (field, value, limit) = if dt == d.dt_viscous {
        let mu = case.water.as_ref().map_or(0.0, |w| w.viscosity);
        let limit = "the viscous limit 0.125 h^2 rho / mu".to_string();
        ("water.viscosity", num(mu), limit)
    } else if dt == d.dt_drag {
        let k = case.soil.as_ref().map_or(0.0, |s| s.permeability);
        let limit = "the drag limit of the Darcy coupling, proportional to k".to_string();
        ("soil.permeability", num(k), limit)
    } else if d.c_soil > d.c_water {
        let e = case.soil.as_ref().map_or(0.0, |s| s.young_modulus);
        let limit = format!(
            "the CFL limit of the soil's P-wave speed, {}, from soil.young_modulus x \
             soil.stiffness_scale, soil.bulk_modulus and soil.density",
            speed(d.c_soil)
        );
        ("soil.young_modulus", num(e), limit)
    } else {
        let limit = format!(
            "the CFL limit of the water's sound speed, {}",
            speed(d.c_water)
        );
        match case.water.as_ref().and_then(|w| w.sound_speed) {
            Some(c) => ("water.sound_speed", num(c), limit),
            None => {
                let f = case.water.as_ref().map_or(0.0, |w| w.speed_factor);
                ("water.speed_factor", num(f), limit)
            }
        }
    };
    if dt.is_nan() || dt < MIN_DT0 {
        return Err(bad(
            field,
            value,
            format!(
                "gives an initial time step dt0 = {dt:.3e} s ({limit}), below {MIN_DT0:e} s: \
                 the parameters are far outside soil or water; use physical values, a \
                 larger resolution.dx or a larger run.cfl"
            ),
        ));
    }
    let steps = case.run.t_end / dt;
    if steps > MAX_STEPS {
        return Err(bad(
            "run.t_end",
            num(case.run.t_end),
            format!(
                "would need about {steps:.2e} steps at dt0 = {dt:.3e} s (set by {field}: \
                 {limit}), more than {MAX_STEPS:e}: shorten run.t_end or change {field}"
            ),
        ));
    }
    Ok(())
}

/// `[inflow]`, `[outflow]`, `[failure]` and `[erosion]`.
pub(super) fn validate_inflow_outflow(case: &CaseFile) -> Result<(), CaseError> {
    let dx = case.resolution.dx;
    let (w, h) = (case.tank.width, case.tank.height);
    let inside_x = |field: &str, x: [f64; 2]| -> Result<(), CaseError> {
        if x.iter().all(|v| v.is_finite()) && 0.0 <= x[0] && x[0] < x[1] && x[1] <= w {
            Ok(())
        } else {
            Err(bad(
                field,
                format!("[{}, {}]", num(x[0]), num(x[1])),
                format!(
                    "must be [x0, x1] with 0 <= x0 < x1 <= tank.width = {}",
                    num(w)
                ),
            ))
        }
    };
    if let Some(f) = &case.inflow {
        if case.water.is_none() {
            return Err(bad("inflow", "[inflow]", "an inflow needs a [water] table"));
        }
        inside_x("inflow.x", f.x)?;
        if f.x[1] - f.x[0] < dx {
            return Err(bad(
                "inflow.x",
                format!("[{}, {}]", num(f.x[0]), num(f.x[1])),
                format!("must be at least one particle (dx = {}) wide", num(dx)),
            ));
        }
        let spec = case.inflow_spec().expect("inflow present");
        let in_tank = |field: &str, v: f64| -> Result<(), CaseError> {
            if v.is_finite() && v > 0.0 && v <= h - dx {
                Ok(())
            } else {
                Err(bad(
                    field,
                    num(v),
                    format!(
                        "must lie in the tank below its top less dx, 0 < level <= {}",
                        approx(h - dx)
                    ),
                ))
            }
        };
        in_tank("inflow.level", spec.level)?;
        in_tank("inflow.max_level", spec.max_level)?;
        if spec.max_level < spec.level {
            return Err(bad(
                "inflow.max_level",
                num(spec.max_level),
                format!("must be at least inflow.level = {}", num(spec.level)),
            ));
        }
        if !(f.rise_rate.is_finite() && (0.0..=1.0).contains(&f.rise_rate)) {
            return Err(bad(
                "inflow.rise_rate",
                num(f.rise_rate),
                "must be in [0, 1] m/s (0 holds the level; a head rise faster than 1 m/s is not seepage)",
            ));
        }
        if spec.capacity < spec.cols as u64 {
            return Err(bad(
                "inflow.capacity",
                spec.capacity,
                format!(
                    "must hold at least one row of {} particles (inflow.x / dx)",
                    spec.cols
                ),
            ));
        }
    }
    if let Some(o) = &case.outflow {
        inside_x("outflow.x", o.x)?;
        if !(o.y.iter().all(|v| v.is_finite()) && o.y[0] < o.y[1]) {
            return Err(bad(
                "outflow.y",
                format!("[{}, {}]", num(o.y[0]), num(o.y[1])),
                "must be [y0, y1] with y0 < y1",
            ));
        }
        if let (Some(f), Some(spec)) = (&case.inflow, case.inflow_spec()) {
            // A box that swallows the inflow's own new rows would drain it at once.
            let overlap_x = o.x[0] < f.x[1] && f.x[0] < o.x[1];
            if overlap_x && o.y[0] < spec.max_level + dx && spec.level < o.y[1] {
                return Err(bad(
                    "outflow",
                    format!(
                        "x = [{}, {}], y = [{}, {}]",
                        num(o.x[0]),
                        num(o.x[1]),
                        num(o.y[0]),
                        num(o.y[1])
                    ),
                    "must not overlap the inflow's columns between inflow.level and inflow.max_level",
                ));
            }
        }
    }
    if let Some(f) = &case.failure {
        if case.sheet_pile.is_none() || case.soil.is_none() {
            return Err(bad(
                "failure",
                "[failure]",
                "heave detection watches the soil prism behind a sheet pile: the case needs [soil] and [sheet_pile]",
            ));
        }
        if !(f.uplift.is_finite() && f.uplift > 0.0 && f.uplift <= 100.0) {
            return Err(bad(
                "failure.uplift",
                num(f.uplift),
                "must be in (0, 100] (a fraction of dx)",
            ));
        }
        if !(f.speed.is_finite() && f.speed >= 0.0) {
            return Err(bad(
                "failure.speed",
                num(f.speed),
                "must be >= 0 m/s (0 = not used)",
            ));
        }
        if !(f.sustain.is_finite() && f.sustain >= 0.0) {
            return Err(bad("failure.sustain", num(f.sustain), "must be >= 0 s"));
        }
        if let Some(s) = f.stop_after {
            if !(s.is_finite() && s >= 0.0) {
                return Err(bad(
                    "failure.stop_after",
                    num(s),
                    "must be >= 0 s (simulated time after the onset)",
                ));
            }
        }
    }
    if let Some(e) = &case.erosion {
        if case.soil.is_none() || case.water.is_none() {
            return Err(bad(
                "erosion",
                "[erosion]",
                "erosion is soil washed out by seepage: the case needs [soil] and [water]",
            ));
        }
        if let Some(i) = e.critical_gradient {
            if !(i.is_finite() && i > 0.0 && i <= 100.0) {
                return Err(bad(
                    "erosion.critical_gradient",
                    num(i),
                    "must be in (0, 100] (leave it out for the case's i_c = gamma'/gamma_w)",
                ));
            }
        }
        if let Some(pd) = e.contact_pressure {
            if !(pd.is_finite() && pd >= 0.0) {
                return Err(bad(
                    "erosion.contact_pressure",
                    num(pd),
                    "must be >= 0 Pa (leave it out for gamma' dx, one layer of grains)",
                ));
            }
        }
    }
    Ok(())
}

/// The constants the solver holds as f32 (`Params`) must be finite there. Each is checked
/// against the f32 range with the input field that sets it, and the largest value that field
/// may take with the others as given.
pub(super) fn check_f32_range(case: &CaseFile) -> Result<(), CaseError> {
    let d = crate::case::Derived::from_case(case);
    let max = f32::MAX as f64;
    // (constant, its name, the input field, the field's value, the power it enters with)
    let mut checks: Vec<(f64, &str, &str, f64, f64)> = Vec::new();
    let dx2 = case.resolution.dx * case.resolution.dx;
    if let Some(w) = &case.water {
        checks.push((
            d.tait_b,
            "the Tait constant B",
            "water.density",
            w.density,
            1.0,
        ));
        checks.push((
            w.density * dx2,
            "the particle mass",
            "water.density",
            w.density,
            1.0,
        ));
        if let Some(c0) = w.sound_speed {
            checks.push((
                d.tait_b,
                "the Tait constant B",
                "water.sound_speed",
                c0,
                2.0,
            ));
        }
        checks.push((
            w.viscosity,
            "the viscosity",
            "water.viscosity",
            w.viscosity,
            1.0,
        ));
    }
    if let Some(s) = &case.soil {
        let (k_field, k_value) = match &s.bulk_modulus {
            BulkModulus::Value(v) => ("soil.bulk_modulus", *v),
            BulkModulus::Named(n) if n == "paper" => ("soil.density", s.density),
            _ => ("soil.young_modulus", s.young_modulus),
        };
        checks.push((d.bulk_modulus, "the bulk modulus K", k_field, k_value, 1.0));
        checks.push((
            d.shear_modulus,
            "the shear modulus G",
            "soil.young_modulus",
            s.young_modulus,
            1.0,
        ));
        checks.push((
            s.density * dx2,
            "the particle mass",
            "soil.density",
            s.density,
            1.0,
        ));
        let (a3, kc) = crate::physics::drucker_prager_plane_strain(s.friction_angle, s.cohesion);
        if a3 > 0.0 {
            checks.push((
                kc / a3,
                "the apex pressure",
                "soil.cohesion",
                s.cohesion,
                1.0,
            ));
        }
    }
    for (v, what, field, value, power) in checks {
        // Not finite counts as beyond the range too.
        let within = v.abs() <= max;
        if !within && value.is_finite() && value != 0.0 {
            let largest = value * (max / v.abs()).powf(1.0 / power);
            return Err(bad(
                field,
                num(value),
                format!(
                    "gives {what} = {v:.3e}, beyond the f32 range of the solver's constants \
                     (3.4e38): at most {} with the other values as given",
                    approx(largest)
                ),
            ));
        }
    }
    Ok(())
}
