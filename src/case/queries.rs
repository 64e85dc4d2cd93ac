//! What the setup asks of a case: the deepest water (the sound speed), the soil's depth and
//! surface, the inflow with its defaults filled in, the particle count estimated before
//! anything is allocated, and the warnings on a valid case that `check` and `run` print.

use super::schema::{CaseFile, Region};

/// The largest Courant number at which the leapfrog kept the hydrostatic column within its
/// 2 % pressure tolerance (docs/performance.md "Integrators": 0.6 drifted to 15.9 %, 0.7 blew
/// up; the predictor-corrector held to 0.8).
pub const LEAPFROG_STABLE_CFL: f64 = 0.5;

impl CaseFile {
    /// What a valid case may still get wrong, in words (none for the shipped cases).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.run.integrator == "leapfrog" && self.run.cfl > LEAPFROG_STABLE_CFL {
            w.push(format!(
                "run.cfl = {} is above {LEAPFROG_STABLE_CFL}, the largest at which the leapfrog \
                 (run.integrator) kept a column at rest stable; lower it or set \
                 run.integrator = \"staggered\" (the default)",
                self.run.cfl
            ));
        }
        w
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

/// Bottom of the soil column under the surface at `x`: from the highest soil region spanning
/// `x`, down through the regions that touch or overlap it (stacked layers are one column).
pub(crate) fn soil_bottom_at(case: &CaseFile, x: f64) -> Option<f64> {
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
