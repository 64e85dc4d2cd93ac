//! The defaults of the case file's optional fields (`schema`'s `#[serde(default = ...)]`),
//! one function per default, each documented with its field in docs/case-format.md.

use super::BulkModulus;

pub(super) fn default_failure_uplift() -> f64 {
    0.5
}
pub(super) fn default_failure_sustain() -> f64 {
    0.1
}
pub(super) fn default_gravity() -> f64 {
    9.81
}
pub(super) fn default_h_over_dx() -> f64 {
    1.5
}
pub(super) fn default_boundary_layers() -> u32 {
    3
}
pub(super) fn default_water_density() -> f64 {
    1000.0
}
pub(super) fn default_water_viscosity() -> f64 {
    1.0e-3
}
pub(super) fn default_tait_exponent() -> f64 {
    7.0
}
pub(super) fn default_speed_factor() -> f64 {
    10.0
}
pub(super) fn default_water_alpha() -> f64 {
    0.05
}
pub(super) fn default_delta() -> f64 {
    0.1
}
pub(super) fn default_delta_form() -> String {
    "renormalised_in_soil".into()
}
pub(super) fn default_porosity() -> f64 {
    0.35
}
pub(super) fn default_permeability() -> f64 {
    5.0e-4
}
pub(super) fn default_bulk_modulus() -> BulkModulus {
    BulkModulus::Named("elastic".into())
}
pub(super) fn one() -> f64 {
    1.0
}
pub(super) fn default_soil_alpha() -> f64 {
    0.1
}
pub(super) fn default_soil_beta() -> f64 {
    0.1
}
pub(super) fn default_coupling() -> String {
    "mixture".into()
}
pub(super) fn default_permeability_law() -> String {
    "constant".into()
}
pub(super) fn default_soil_gradient() -> String {
    "plain".into()
}

pub(super) fn default_soil_walls() -> String {
    "no_slip".into()
}
pub(super) fn default_output_interval() -> f64 {
    0.01
}
/// The staggered leapfrog since 2026-12-25 (docs/model.md "The default scheme").
pub(super) fn default_integrator() -> String {
    "staggered".into()
}
pub(super) fn default_drag() -> String {
    "explicit".into()
}
/// 0.4 since 2026-12-25 (0.2 before): the flagship's onset head is the same as at 0.2, and
/// every integrator holds a column at rest there (the leapfrog to 0.5).
pub(super) fn default_cfl() -> f64 {
    0.4
}
pub(super) fn default_max_particles() -> u64 {
    4_000_000
}
