//! The case file as written by the user (TOML, SI units). Every field is documented in the
//! docs/case-format.md; unknown keys are refused (`deny_unknown_fields`) so that a
//! misspelt key is an error rather than a silently ignored default.

pub use super::bulk::BulkModulus;
use super::defaults::*;
use serde::Deserialize;

/// The values of `water.delta_form`.
pub const DELTA_FORMS: [&str; 3] = ["hydrostatic", "renormalised", "renormalised_in_soil"];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Short name, used in outputs.
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub tank: Tank,
    pub resolution: Resolution,
    /// Magnitude of gravity [m/s^2], acting along -y.
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    pub water: Option<Water>,
    pub soil: Option<Soil>,
    pub sheet_pile: Option<SheetPile>,
    pub inflow: Option<Inflow>,
    pub outflow: Option<Outflow>,
    /// The sheet-pile problem by its engineering quantities: the water and soil regions, the
    /// pile, the inflow and the outflow are derived from it (`case::problem`).
    pub sheet_pile_problem: Option<SheetPileProblem>,
    pub failure: Option<Failure>,
    pub erosion: Option<Erosion>,
    /// A surface load on the soil (`case::load`).
    pub load: Option<super::load::Load>,
    pub run: Run,
    #[serde(default)]
    pub diagnostics: Diagnostics,
}

/// Interior of the tank: x in [0, width], y in [0, height]. Walls are outside it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    pub width: f64,
    pub height: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Initial particle spacing [m].
    pub dx: f64,
    /// Smoothing length over spacing; kernel support is 2h.
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    /// Number of staggered boundary-particle layers behind each wall.
    #[serde(default = "default_boundary_layers")]
    pub boundary_layers: u32,
}

/// An axis-aligned rectangle `x = [x0, x1]`, `y = [y0, y1]` [m].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    #[serde(deserialize_with = "pair")]
    pub x: [f64; 2],
    #[serde(deserialize_with = "pair")]
    pub y: [f64; 2],
    /// Soil regions only: hold this soil in place (a porous grid or filter the water flows
    /// through; it never moves and supports the free soil like a wall).
    #[serde(default)]
    pub held: bool,
}

/// Exactly two numbers. serde's `[f64; 2]` through `toml` reads the first two elements of a
/// longer array and silently drops the rest (`x = [0.0, 0.4, 0.8]` became `[0.0, 0.4]`).
fn pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 2]>::try_from(v.as_slice())
        .map_err(|_| serde::de::Error::invalid_length(v.len(), &"an array of exactly 2 numbers"))
}

pub(super) fn opt_pair<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<[f64; 2]>, D::Error> {
    pair(d).map(Some)
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Water {
    /// Reference density rho_0 [kg/m^3] (eq. 16).
    #[serde(default = "default_water_density")]
    pub density: f64,
    /// Dynamic viscosity mu [Pa s] (eq. 11).
    #[serde(default = "default_water_viscosity")]
    pub viscosity: f64,
    /// Tait exponent lambda (eq. 16).
    #[serde(default = "default_tait_exponent")]
    pub tait_exponent: f64,
    /// Explicit speed of sound c0 [m/s]; if absent, B follows eq. 17 with `speed_factor`.
    pub sound_speed: Option<f64>,
    /// c0 = speed_factor * sqrt(2 g H) (eq. 17 has 100 V^2, i.e. a factor 10).
    #[serde(default = "default_speed_factor")]
    pub speed_factor: f64,
    /// Monaghan artificial viscosity alpha and beta (eq. 28) for water pairs.
    #[serde(default = "default_water_alpha")]
    pub alpha: f64,
    #[serde(default)]
    pub beta: f64,
    /// delta-SPH density diffusion (Molteni & Colagrossi 2009, with the hydrostatic
    /// correction of Fourtakas et al. 2019); 0 turns it off. Not in the paper: see docs/model.md.
    #[serde(default = "default_delta")]
    pub delta: f64,
    /// What the delta-SPH diffusion leaves alone (`DELTA_FORMS`): "hydrostatic" (the
    /// hydrostatic profile, Fourtakas et al. 2019), "renormalised" (any linear profile, from the
    /// renormalised density gradient, Antuono et al. 2010; one more gather) or
    /// "renormalised_in_soil" (the latter for water that sees soil, the former for free
    /// water); see docs/model.md.
    #[serde(default = "default_delta_form")]
    pub delta_form: String,
    /// Rectangles filled with water (may overlap soil: saturated soil); derived from
    /// `[sheet_pile_problem]` when the case has one.
    #[serde(default)]
    pub regions: Vec<Region>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Soil {
    /// Density of the soil phase [kg/m^3]: mass of grains per unit total volume, (1 - n) rho_grain.
    pub density: f64,
    /// Young's modulus E [Pa].
    pub young_modulus: f64,
    /// Poisson's ratio nu, in (0, 0.5).
    pub poisson_ratio: f64,
    /// Cohesion c [Pa].
    #[serde(default)]
    pub cohesion: f64,
    /// Angle of internal friction phi [degrees], in (0, 90).
    pub friction_angle: f64,
    /// Porosity n, in (0, 1).
    #[serde(default = "default_porosity")]
    pub porosity: f64,
    /// Permeability (hydraulic conductivity) k [m/s] (eq. 25).
    #[serde(default = "default_permeability")]
    pub permeability: f64,
    #[serde(default = "default_bulk_modulus")]
    pub bulk_modulus: BulkModulus,
    /// Multiplies E (and K when K is "elastic") to soften the soil: the usual, documented
    /// acceleration of SPH soil models. 1 = the given stiffness.
    #[serde(default = "one")]
    pub stiffness_scale: f64,
    /// Monaghan artificial viscosity alpha and beta (eq. 28) for soil pairs.
    #[serde(default = "default_soil_alpha")]
    pub alpha: f64,
    #[serde(default = "default_soil_beta")]
    pub beta: f64,
    /// Every this many steps, replace each soil particle's density and deviatoric stress by
    /// their linear moving-least-squares fit over the soil around it (cpu::filter); 0
    /// (default) = never.
    #[serde(default)]
    pub filter_every: u32,
    /// Coupling form: "mixture" (default) or "paper"; see docs/model.md.
    #[serde(default = "default_coupling")]
    pub coupling: String,
    /// How k follows the porosity: "constant" or "kozeny_carman" (k0 (n^3/(1-n)^2) /
    /// (n0^3/(1-n0)^2)), default "constant"; see docs/model.md.
    #[serde(default = "default_permeability_law")]
    pub permeability_law: String,
    /// How the tank's walls and floor hold the soil in its strain rate: "no_slip" (default)
    /// or "free_slip" (the wall moves with the soil along it); see docs/model.md.
    #[serde(default = "default_soil_walls")]
    pub walls: String,
    /// The soil's velocity gradient and density rate: "plain" (default, the paper's) or
    /// "corrected" (the kernel gradient corrected by M^-1, exact for linear fields at the
    /// free surface too; unstable in a collapsing column); see docs/model.md.
    #[serde(default = "default_soil_gradient")]
    pub gradient: String,
    /// Rectangles filled with soil; derived from `[sheet_pile_problem]` when the case has one.
    #[serde(default)]
    pub regions: Vec<Region>,
}

/// A rigid sheet pile: a vertical plate centred on `x`, from `top` down to `embedment` below
/// the soil surface.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetPile {
    pub x: f64,
    pub thickness: f64,
    pub top: f64,
    pub embedment: f64,
}

/// A sheet pile in a soil layer across the tank, by its engineering quantities [m, m/s]: the
/// soil `soil_depth` deep over the whole tank, the pile centred on `pile_x`, `pile_thickness`
/// thick, from `pile_top` down to `embedment` below the soil surface, the water at
/// `upstream_level` and `downstream_level` (the weir crest downstream), the upstream level
/// rising at `rise_rate` up to `max_level`. `clearance` is the gap between the pile and the
/// inflow and outflow columns.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetPileProblem {
    pub soil_depth: f64,
    pub pile_x: f64,
    pub pile_thickness: f64,
    pub embedment: f64,
    pub pile_top: Option<f64>,
    pub upstream_level: f64,
    pub downstream_level: f64,
    #[serde(default)]
    pub rise_rate: f64,
    pub max_level: Option<f64>,
    #[serde(default = "default_clearance")]
    pub clearance: f64,
}

fn default_clearance() -> f64 {
    0.005
}

/// Upstream inflow: water particles are added from above, one row of columns dx apart
/// across `x`, whenever the free surface there is below the target level
/// `min(level + rise_rate * t, max_level)`, so that the level follows the target however
/// much water seeps away.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inflow {
    #[serde(deserialize_with = "pair")]
    pub x: [f64; 2],
    /// Target free-surface level at t = 0 [m]; default: the initial water surface at the
    /// middle of `x`.
    pub level: Option<f64>,
    /// Rise of the target level [m/s]; 0 holds the level.
    #[serde(default)]
    pub rise_rate: f64,
    /// Highest target level [m]; default: the tank height less 2 dx.
    pub max_level: Option<f64>,
    /// Spare particles reserved for the inflow; default: enough to fill `x` from the initial
    /// level to `max_level` twice over (see docs/case-format.md).
    pub capacity: Option<u64>,
}

/// Outflow (a weir or a drain): water particles that enter the box are removed.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outflow {
    #[serde(deserialize_with = "pair")]
    pub x: [f64; 2],
    #[serde(deserialize_with = "pair")]
    pub y: [f64; 2],
}

/// Heave detection on the soil prism behind the sheet pile (D/2 wide, D deep, where D is the
/// embedment): onset when the prism's mean uplift exceeds `uplift` dx, or when its mean
/// upward speed exceeds `speed` for `sustain` seconds in a row, whichever comes first.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// Mean uplift of the prism at onset, as a fraction of dx.
    #[serde(default = "default_failure_uplift")]
    pub uplift: f64,
    /// Mean upward speed of the prism [m/s] that, sustained, marks onset; 0 = not used.
    #[serde(default)]
    pub speed: f64,
    /// How long [s] the speed must be exceeded.
    #[serde(default = "default_failure_sustain")]
    pub sustain: f64,
    /// End the run this many simulated seconds after the onset (the failure developing);
    /// absent: run to `run.t_end`. Saves a study the time after its answer.
    #[serde(default)]
    pub stop_after: Option<f64>,
}

/// Erosion law (docs/model.md "Erosion", `physics::erosion_step`): a free soil grain (carrying less
/// effective pressure than `contact_pressure`) under an upward local hydraulic gradient of at
/// least `critical_gradient` detaches from the skeleton and becomes sediment: no shear
/// strength, carried by the water's drag. Sediment pressed back into contact with the
/// gradient below critical is deposited (rejoins the skeleton).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Erosion {
    /// Upward local hydraulic gradient that detaches a free grain; default: the case's
    /// critical gradient i_c = gamma'/gamma_w.
    pub critical_gradient: Option<f64>,
    /// Effective pressure [Pa] below which a grain is free (out of contact); default:
    /// gamma' dx, the weight of one layer of grains.
    pub contact_pressure: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Simulated end time [s].
    pub t_end: f64,
    /// Interval between rows of series.csv [s].
    #[serde(default = "default_output_interval")]
    pub output_interval: f64,
    /// Interval between rendered frames [s]; 0 = none.
    #[serde(default)]
    pub frame_every: f64,
    /// Courant number of the CFL time-step limit.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// "staggered" (one force evaluation per step, the density and stress updated on the
    /// half-step velocity: `solver::schedule`; the default since 2026-12-25), "leapfrog"
    /// (one; the default 2026-12-23 to 12-25) or "predictor_corrector" (two; before).
    #[serde(default = "default_integrator")]
    pub integrator: String,
    /// "explicit" (the drag in the momentum pass; its rate limits dt) or "implicit" (each
    /// water-soil pair's exact mean drag over the step, `physics::drag`).
    #[serde(default = "default_drag")]
    pub drag: String,
    /// Refuse cases with more particles than this.
    #[serde(default = "default_max_particles")]
    pub max_particles: u64,
    /// Optional cap on the number of steps (0 = none).
    #[serde(default)]
    pub max_steps: u64,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Diagnostics {
    /// x positions [m] of the upstream and downstream water-level probes. Defaults: the middle
    /// of each side of the sheet pile when there is one, none otherwise.
    #[serde(default, deserialize_with = "opt_pair")]
    pub level_probes: Option<[f64; 2]>,
}
