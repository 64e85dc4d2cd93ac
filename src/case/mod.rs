//! Case files: the TOML schema, loading, and validation with errors that name the field, the
//! bad value and the allowed range. Geometry -> particles lives in `geometry`.

pub mod geometry;
pub mod schema;

pub use schema::*;
use std::path::Path;

/// A bad case file. Every variant names what to fix; the CLI maps all of them to exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {msg}")]
    Io { path: String, msg: String },
    #[error("malformed case file {path}: {msg}")]
    Parse { path: String, msg: String },
    #[error("invalid case: `{field}` = {value}: {expected}")]
    Field {
        field: String,
        value: String,
        expected: String,
    },
}

fn bad(field: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> CaseError {
    CaseError::Field {
        field: field.to_string(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// Read and parse a case file (no validation).
pub fn load(path: &Path) -> Result<CaseFile, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| CaseError::Io {
        path: path.display().to_string(),
        msg: e.to_string(),
    })?;
    parse(&text, &path.display().to_string())
}

/// Parse case text; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<CaseFile, CaseError> {
    toml::from_str(text).map_err(|e| CaseError::Parse {
        path: origin.to_string(),
        msg: e.to_string().trim_end().to_string(),
    })
}

/// Parse and validate in one go.
pub fn load_validated(path: &Path) -> Result<CaseFile, CaseError> {
    let case = load(path)?;
    validate(&case)?;
    Ok(case)
}

/// Command-line overrides of a case (`--t-end`, `--dx`).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub t_end: Option<f64>,
    pub dx: Option<f64>,
    pub frame_every: Option<f64>,
    pub rise_rate: Option<f64>,
}

impl CaseFile {
    /// Apply command-line overrides; `--rise-rate` on a case without `[inflow]` is refused.
    pub fn apply(&mut self, o: &Overrides) -> Result<(), CaseError> {
        if let Some(r) = o.rise_rate {
            match self.inflow.as_mut() {
                Some(f) => f.rise_rate = r,
                None => {
                    return Err(bad(
                        "--rise-rate",
                        num(r),
                        "the case has no [inflow] table whose level could rise",
                    ))
                }
            }
        }
        if let Some(t) = o.t_end {
            self.run.t_end = t;
        }
        if let Some(dx) = o.dx {
            self.resolution.dx = dx;
        }
        if let Some(f) = o.frame_every {
            self.run.frame_every = f;
        }
        Ok(())
    }

    /// Highest water level of the case [m]: of any region, or the inflow's highest target
    /// level (0 without water). Sets the sound speed (eq. 17).
    pub fn water_depth(&self) -> f64 {
        let regions = self
            .water
            .as_ref()
            .map(|w| w.regions.iter().map(|r| r.y[1]).fold(0.0, f64::max))
            .unwrap_or(0.0);
        match self.inflow.as_ref() {
            Some(f) => regions.max(
                f.max_level
                    .unwrap_or(self.tank.height - 2.0 * self.resolution.dx),
            ),
            None => regions,
        }
    }

    /// Highest soil surface of any region [m] (0 without soil).
    pub fn soil_depth(&self) -> f64 {
        self.soil
            .as_ref()
            .map(|s| s.regions.iter().map(|r| r.y[1]).fold(0.0, f64::max))
            .unwrap_or(0.0)
    }

    /// Water surface height at `x` (top of the highest water region spanning x), if any.
    pub fn water_surface_at(&self, x: f64) -> Option<f64> {
        top_at(&self.water.as_ref()?.regions, x)
    }

    /// The inflow with its defaults resolved, if the case has one.
    pub fn inflow_spec(&self) -> Option<InflowSpec> {
        let f = self.inflow.as_ref()?;
        let dx = self.resolution.dx;
        let cols = (((f.x[1] - f.x[0]) / dx) + 1e-6).floor().max(0.0) as u32;
        let mid = 0.5 * (f.x[0] + f.x[1]);
        let level = f
            .level
            .or_else(|| self.water_surface_at(mid))
            .unwrap_or(0.0);
        let max_level = f.max_level.unwrap_or(self.tank.height - 2.0 * dx);
        // Rows from the level to the cap (1e-9: 0.1 / 0.01 is 10.000000000000002 in f64).
        let rows = ((max_level - level).max(0.0) / dx - 1e-9).ceil().max(0.0) as u64 + 1;
        let capacity = f.capacity.unwrap_or(2 * rows * cols as u64);
        Some(InflowSpec {
            x0: f.x[0],
            cols,
            level,
            rise_rate: f.rise_rate,
            max_level,
            capacity,
        })
    }

    /// Soil surface height at `x` (top of the highest soil region spanning x), if any.
    pub fn soil_surface_at(&self, x: f64) -> Option<f64> {
        top_at(&self.soil.as_ref()?.regions, x)
    }
}

/// Top of the highest of `regions` spanning `x`, if any.
fn top_at(regions: &[Region], x: f64) -> Option<f64> {
    regions
        .iter()
        .filter(|r| r.x[0] <= x && x <= r.x[1])
        .map(|r| r.y[1])
        .reduce(f64::max)
}

/// `[inflow]` with its defaults filled in: `cols` columns dx wide from `x0`, and `capacity`
/// spare particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InflowSpec {
    pub x0: f64,
    pub cols: u32,
    pub level: f64,
    pub rise_rate: f64,
    pub max_level: f64,
    pub capacity: u64,
}

/// A number as the user would write it: plain for ordinary magnitudes, exponent notation for
/// very large or small ones (Rust's `Display` would print 1e300 as 301 digits).
fn num(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() || a == 0.0 || (1e-4..1e9).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A computed bound, rounded to 9 significant digits so that float noise (0.2 - 2 * 0.01 =
/// 0.18000000000000002) does not show in messages.
fn approx(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return num(v);
    }
    let scale = 10f64.powi(8 - v.abs().log10().floor() as i32);
    let r = (v * scale).round() / scale;
    num(if r.is_finite() { r } else { v })
}

fn positive(field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, num(v), "must be a finite number > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(field, num(v), "must be a finite number >= 0"))
    }
}

fn in_open(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), CaseError> {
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

fn in_closed(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), CaseError> {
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

fn fmt_region(r: &Region) -> String {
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
fn holds_site(lo: f64, hi: f64, dx: f64) -> bool {
    if hi - lo >= dx {
        return true;
    }
    let i0 = (lo / dx).floor();
    [i0, i0 + 1.0].iter().any(|i| {
        let x = (i + 0.5) * dx;
        x >= lo && x < hi
    })
}

fn check_regions(field: &str, regions: &[Region], tank: &Tank, dx: f64) -> Result<(), CaseError> {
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

/// Bottom of the soil column under the surface at `x`: from the highest soil region spanning
/// `x`, down through the regions that touch or overlap it (stacked layers are one column).
fn soil_bottom_at(case: &CaseFile, x: f64) -> Option<f64> {
    let s = case.soil.as_ref()?;
    let spans: Vec<&Region> = s
        .regions
        .iter()
        .filter(|r| r.x[0] <= x && x <= r.x[1])
        .collect();
    let mut bottom = spans.iter().map(|r| r.y[1]).reduce(f64::max)?;
    // Each step lowers `bottom` to some region's y0 strictly below it, so this ends.
    while let Some(b) = spans
        .iter()
        .filter(|r| r.y[0] < bottom && bottom <= r.y[1])
        .map(|r| r.y[0])
        .reduce(f64::min)
    {
        bottom = b;
    }
    Some(bottom)
}

/// Smallest initial time step a case may have [s]: below it the parameters are far outside
/// any soil or water (1 mm particles of soil with an unscaled E of 1 GPa step at 3e-7 s).
pub const MIN_DT0: f64 = 1e-12;
/// Most steps a run to `t_end` may need at dt0: beyond it no run finishes, and the clock's
/// landing on output times (f64 on the CPU, a double-single pair of ~48 bits on the GPU)
/// would lose the step in the time's rounding.
pub const MAX_STEPS: f64 = 1e12;

/// The initial time step (the smallest of the CFL, viscous and drag limits) must be a usable
/// number and `t_end` reachable with it; an error names the field that sets it.
fn check_time_step(case: &CaseFile) -> Result<(), CaseError> {
    let d = crate::physics::Derived::from_case(case);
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

/// Estimated particle count of a case (fluid lattice + boundary layers), computed from the
/// geometry without allocating anything, so that a tiny `dx` over a big tank is refused.
pub fn estimate_particles(case: &CaseFile) -> f64 {
    let dx = case.resolution.dx;
    let area = |rs: &[Region]| -> f64 {
        rs.iter()
            .map(|r| (r.x[1] - r.x[0]) * (r.y[1] - r.y[0]))
            .sum()
    };
    let mut n = 0.0;
    if let Some(w) = &case.water {
        n += area(&w.regions) / (dx * dx);
    }
    if let Some(s) = &case.soil {
        n += area(&s.regions) / (dx * dx);
    }
    let layers = case.resolution.boundary_layers as f64;
    let perimeter = 2.0 * case.tank.height + case.tank.width;
    n += layers * (perimeter / dx + 4.0 * layers);
    if let Some(p) = &case.sheet_pile {
        n += (p.top / dx + 1.0) * (2.0 * p.thickness / dx).ceil().max(2.0);
    }
    if let Some(f) = case.inflow_spec() {
        n += f.capacity as f64;
    }
    n
}

/// `[inflow]`, `[outflow]`, `[failure]` and `[erosion]`.
fn validate_inflow_outflow(case: &CaseFile) -> Result<(), CaseError> {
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
        if p.thickness < 0.5 * res.dx {
            return Err(bad(
                "sheet_pile.thickness",
                num(p.thickness),
                format!("must be at least dx/2 = {} m", approx(0.5 * res.dx)),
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
    check_time_step(case)
}
