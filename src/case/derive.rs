//! The constants a case derives: `Derived` (f64, for `check` and summary.json), the solver's
//! `Params` (f32, the GPU uniform) and the neighbour grid's `GridSpec`. The equations are in
//! `physics`; this is where a case's values meet them.

use super::{BulkModulus, CaseFile};
use crate::physics::{
    drucker_prager_plane_strain, Params, COUPLING_MIXTURE, COUPLING_PAPER, DELTA_HYDROSTATIC,
    DELTA_RENORMALISED, DELTA_RENORMALISED_IN_SOIL, DRAG_EXPLICIT, DRAG_IMPLICIT,
    INTEGRATOR_LEAPFROG, INTEGRATOR_PREDICTOR_CORRECTOR, INTEGRATOR_STAGGERED,
    PERMEABILITY_CONSTANT, PERMEABILITY_KOZENY_CARMAN, SOIL_GRADIENT_CORRECTED,
    SOIL_GRADIENT_PLAIN, SOIL_WALLS_FREE_SLIP, SOIL_WALLS_NO_SLIP,
};
use crate::solver::grid::GridSpec;
use bytemuck::Zeroable;

/// The derived constants of a case in f64, for reports (`seepsph check`, summary.json).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Derived {
    pub h: f64,
    pub support: f64,
    pub c_water: f64,
    pub tait_b: f64,
    pub c_soil: f64,
    pub bulk_modulus: f64,
    pub bulk_modulus_rule: String,
    pub shear_modulus: f64,
    pub young_modulus_used: f64,
    pub stiffness_scale: f64,
    pub grain_density: f64,
    pub submerged_unit_weight: f64,
    pub critical_gradient: f64,
    pub coupling: String,
    pub dt_cfl: f64,
    pub dt_viscous: f64,
    pub dt_drag: f64,
    pub dt_initial: f64,
}

impl Derived {
    pub fn from_case(case: &CaseFile) -> Derived {
        let g = case.gravity;
        let dx = case.resolution.dx;
        let h = case.resolution.h_over_dx * dx;
        let (c_water, tait_b, rho_w, mu_w) = match &case.water {
            Some(w) => {
                // Eq. 17: B = 100 V^2 rho0 / lambda with V = sqrt(2 g H), i.e. c0 = 10 V; the
                // factor 10 is `speed_factor`. H is the deepest water of the case.
                let depth = case.water_depth().max(dx);
                let c0 = w
                    .sound_speed
                    .unwrap_or(w.speed_factor * (2.0 * g * depth).sqrt());
                (
                    c0,
                    c0 * c0 * w.density / w.tait_exponent,
                    w.density,
                    w.viscosity,
                )
            }
            None => (0.0, 0.0, 1000.0, 0.0),
        };
        let mut d = Derived {
            h,
            support: 2.0 * h,
            c_water,
            tait_b,
            c_soil: 0.0,
            bulk_modulus: 0.0,
            bulk_modulus_rule: String::new(),
            shear_modulus: 0.0,
            young_modulus_used: 0.0,
            stiffness_scale: 1.0,
            grain_density: 0.0,
            submerged_unit_weight: 0.0,
            critical_gradient: 0.0,
            coupling: String::new(),
            dt_cfl: 0.0,
            dt_viscous: f64::INFINITY,
            dt_drag: f64::INFINITY,
            dt_initial: 0.0,
        };
        if mu_w > 0.0 {
            // Viscous diffusion limit (Monaghan 1989): dt <= 0.125 h^2 / nu.
            d.dt_viscous = 0.125 * h * h * rho_w / mu_w;
        }
        if let Some(s) = &case.soil {
            let e = s.young_modulus * s.stiffness_scale;
            let nu = s.poisson_ratio;
            let (k, rule) = match &s.bulk_modulus {
                // Eq. 19 with the paper's choice K = 50 rho0 g Hmax.
                BulkModulus::Named(n) if n == "paper" => (
                    50.0 * s.density * g * case.soil_depth(),
                    "paper: 50 rho0 g Hmax".to_string(),
                ),
                BulkModulus::Value(v) => (*v * s.stiffness_scale, "explicit value".to_string()),
                _ => (
                    e / (3.0 * (1.0 - 2.0 * nu)),
                    "elastic: E / (3 (1 - 2 nu))".to_string(),
                ),
            };
            let gmod = e / (2.0 * (1.0 + nu));
            d.young_modulus_used = e;
            d.stiffness_scale = s.stiffness_scale;
            d.bulk_modulus = k;
            d.bulk_modulus_rule = rule;
            d.shear_modulus = gmod;
            // P-wave speed of the skeleton: the fastest signal in the soil.
            d.c_soil = ((k + 4.0 / 3.0 * gmod) / s.density).sqrt();
            d.grain_density = s.density / (1.0 - s.porosity);
            d.coupling = s.coupling.clone();
            if case.water.is_some() {
                // gamma' = (1 - n)(rho_grain - rho_w) g = (rho_d - (1 - n) rho_w) g in the
                // mixture form; the paper's full buoyancy takes rho_w g off instead.
                let buoy = if s.coupling == "paper" {
                    1.0
                } else {
                    1.0 - s.porosity
                };
                d.submerged_unit_weight = (s.density - buoy * rho_w) * g;
                d.critical_gradient = d.submerged_unit_weight / (rho_w * g);
                // Explicit drag is stable for dt * (rate_w + rate_s) < 2 (midpoint rule);
                // keep it at 1. Rates: (R/n)/rho_w and R/rho_s per unit relative velocity.
                let drag_w = s.porosity * rho_w * g / s.permeability;
                let drag_s = if s.coupling == "paper" {
                    drag_w
                } else {
                    s.porosity * drag_w
                };
                d.dt_drag = 1.0 / (drag_w / rho_w + drag_s / s.density);
            } else {
                d.submerged_unit_weight = s.density * g;
            }
        }
        let cmax = d.c_water.max(d.c_soil);
        d.dt_cfl = case.run.cfl * h / cmax;
        // The implicit drag limits no step (`physics::drag`); dt_drag is still reported.
        let drag_limit = if case.run.drag == "implicit" {
            f64::INFINITY
        } else {
            d.dt_drag
        };
        d.dt_initial = d.dt_cfl.min(d.dt_viscous).min(drag_limit);
        d
    }
}

impl Params {
    pub fn from_case(case: &CaseFile, grid: GridSpec, n_particles: u32) -> Params {
        let d = Derived::from_case(case);
        let dx = case.resolution.dx;
        let h = d.h;
        let mut p = Params::zeroed();
        p.h = h as f32;
        p.support = (2.0 * h) as f32;
        p.alpha_d = (7.0 / (4.0 * std::f64::consts::PI * h * h)) as f32;
        p.dx = dx as f32;
        p.grid_x0 = grid.x0;
        p.grid_y0 = grid.y0;
        p.cell_height = grid.cell_height;
        p.cell_width = grid.cell_width;
        p.grid_nx = grid.nx;
        p.grid_ny = grid.ny;
        p.n_particles = n_particles;
        p.gravity = case.gravity as f32;
        p.cfl = case.run.cfl as f32;
        p.integrator = match case.run.integrator.as_str() {
            "leapfrog" => INTEGRATOR_LEAPFROG,
            "staggered" => INTEGRATOR_STAGGERED,
            _ => INTEGRATOR_PREDICTOR_CORRECTOR,
        };
        p.drag = if case.run.drag == "implicit" {
            DRAG_IMPLICIT
        } else {
            DRAG_EXPLICIT
        };
        p.tank_w = case.tank.width as f32;
        p.tank_h = case.tank.height as f32;
        if let Some(f) = case.inflow_spec() {
            p.inflow_x0 = f.x0 as f32;
            p.inflow_cols = f.cols;
            p.inflow_level0 = f.level as f32;
            p.inflow_rate = f.rise_rate as f32;
            p.inflow_max = f.max_level as f32;
        }
        if let Some(o) = &case.outflow {
            p.outflow_x0 = o.x[0] as f32;
            p.outflow_x1 = o.x[1] as f32;
            p.outflow_y0 = o.y[0] as f32;
            p.outflow_y1 = o.y[1] as f32;
        }
        let rho_w = case.water.as_ref().map(|w| w.density).unwrap_or(1000.0);
        p.rho0_w = rho_w as f32;
        p.mass_w = (rho_w * dx * dx) as f32;
        if let Some(w) = &case.water {
            p.tait_b = d.tait_b as f32;
            p.tait_gamma = w.tait_exponent as f32;
            p.c_w = d.c_water as f32;
            p.mu_w = w.viscosity as f32;
            p.alpha_w = w.alpha as f32;
            p.beta_w = w.beta as f32;
            p.delta_w = w.delta as f32;
            p.delta_form = match w.delta_form.as_str() {
                "renormalised" => DELTA_RENORMALISED,
                "renormalised_in_soil" => DELTA_RENORMALISED_IN_SOIL,
                _ => DELTA_HYDROSTATIC,
            };
        }
        if let Some(s) = &case.soil {
            p.rho0_s = s.density as f32;
            p.mass_s = (s.density * dx * dx) as f32;
            p.bulk_k = d.bulk_modulus as f32;
            p.shear_g = d.shear_modulus as f32;
            p.c_s = d.c_soil as f32;
            let (a3, kc) = drucker_prager_plane_strain(s.friction_angle, s.cohesion);
            p.mc_alpha3 = a3 as f32;
            p.mc_kc = kc as f32;
            // Apex of the cone: the mean pressure below which the soil carries no stress
            // (tension cut-off); 0 for cohesionless soil.
            p.p_apex = if a3 > 0.0 { (-kc / a3) as f32 } else { 0.0 };
            p.rho_apex_s = if p.bulk_k > 0.0 {
                p.rho0_s * (1.0 + p.p_apex / p.bulk_k)
            } else {
                p.rho0_s
            };
            p.alpha_s = s.alpha as f32;
            p.beta_s = s.beta as f32;
            p.filter_every = s.filter_every;
            p.porosity = s.porosity as f32;
            let r = s.porosity / (1.0 - s.porosity);
            p.kc_scale = (r * r) as f32;
            p.permeability_law = if s.permeability_law == "kozeny_carman" {
                PERMEABILITY_KOZENY_CARMAN
            } else {
                PERMEABILITY_CONSTANT
            };
            p.soil_gradient = if s.gradient == "corrected" {
                SOIL_GRADIENT_CORRECTED
            } else {
                SOIL_GRADIENT_PLAIN
            };
            p.soil_walls = if s.walls == "free_slip" {
                SOIL_WALLS_FREE_SLIP
            } else {
                SOIL_WALLS_NO_SLIP
            };
            p.soil_weight = d.submerged_unit_weight as f32;
            if case.water.is_some() {
                let drag_w = s.porosity * rho_w * case.gravity / s.permeability;
                let paper = s.coupling == "paper";
                p.drag_w = drag_w as f32;
                p.drag_s = if paper { drag_w } else { s.porosity * drag_w } as f32;
                p.buoyancy_fraction = if paper { 1.0 } else { 1.0 - s.porosity } as f32;
                p.coupling = if paper {
                    COUPLING_PAPER
                } else {
                    COUPLING_MIXTURE
                };
            }
            if let (Some(e), true) = (&case.erosion, case.water.is_some()) {
                p.erosion_gradient = e.critical_gradient.unwrap_or(d.critical_gradient) as f32;
                let pd = e.contact_pressure.unwrap_or(d.submerged_unit_weight * dx);
                // Inverse of eq. 19.
                p.rho_contact_s = (s.density * (1.0 + pd / d.bulk_modulus)) as f32;
            }
        } else {
            p.rho0_s = 1.0;
        }
        p
    }
}

impl GridSpec {
    pub fn for_case(case: &CaseFile) -> GridSpec {
        let dx = case.resolution.dx;
        let support = 2.0 * case.resolution.h_over_dx * dx;
        let split = crate::solver::grid::CELL_SPLIT;
        let margin = (case.resolution.boundary_layers as f64 + 1.0) * dx;
        let x0 = -margin;
        let y0 = -margin;
        // As many support-wide columns as before the split, each split in CELL_SPLIT: the
        // grid spans the same width.
        let nx = (((case.tank.width + 2.0 * margin) / support).ceil() as u32 + 1) * split as u32;
        // Room above the tank so splashes stay in the grid; the out-of-tank check stops a run
        // before a particle can leave it.
        let ny = ((case.tank.height + 2.0 * margin) / support).ceil() as u32 + 1;
        // CELL_SPLIT columns span at least the support as f32 rounds them: no neighbour
        // lies past the columns a gather visits.
        let cell_height = support as f32;
        let mut cell_width = (support / split as f64) as f32;
        while (cell_width as f64) * (split as f64) < cell_height as f64 {
            cell_width = cell_width.next_up();
        }
        GridSpec {
            x0: x0 as f32,
            y0: y0 as f32,
            cell_height,
            cell_width,
            nx,
            ny,
        }
    }
}
