//! The model's equations and constants, free of any backend and of the case format: the
//! particle kinds, the solver's constants (`Params`, the GPU uniform), the kernel, the
//! equations of state, the Mohr-Coulomb return and the erosion law. No storage and no I/O:
//! the CPU passes and the shaders read these; `case::derive` fills `Params` from a case.

pub mod drag;
pub mod kernel;

pub use drag::{drag_factors, drag_horizon, DRAG_EXPLICIT, DRAG_IMPLICIT};

use bytemuck::{Pod, Zeroable};

/// Particle kinds. Boundaries (walls and the sheet pile) are fixed dynamic particles (§6 of
/// the paper). Grid particles are held soil: a porous filter that the water flows through
/// (with the soil's drag) and that supports the free soil like a wall.
pub const KIND_WATER: u32 = 0;
pub const KIND_SOIL: u32 = 1;
pub const KIND_WALL: u32 = 2;
pub const KIND_PILE: u32 = 3;
pub const KIND_GRID: u32 = 4;
/// A spare slot: a water particle not yet added by the inflow, or one the outflow removed.
/// Idle particles are in no grid cell, so no pass sees them, and they do not move.
pub const KIND_IDLE: u32 = 5;
/// Eroded soil (`[erosion]`): a grain detached from the skeleton by seepage. It keeps the
/// soil's mass, density and drag but carries no shear stress, and it rejoins the skeleton
/// (kind soil again) where it settles (`erosion_step`).
pub const KIND_SEDIMENT: u32 = 6;
pub const KIND_NAMES: [&str; 7] = ["water", "soil", "wall", "pile", "grid", "idle", "sediment"];

/// The soil phase that moves: the skeleton and its eroded grains.
#[inline]
pub fn is_soil_phase(kind: u32) -> bool {
    kind == KIND_SOIL || kind == KIND_SEDIMENT
}

/// Particles that are integrated in time: water and the moving soil phase.
#[inline]
pub fn is_mobile(kind: u32) -> bool {
    kind == KIND_WATER || is_soil_phase(kind)
}

/// Walls and pile: fixed, impermeable, seen by both phases.
#[inline]
pub fn is_boundary(kind: u32) -> bool {
    kind == KIND_WALL || kind == KIND_PILE
}

/// What the soil sees as a wall: boundaries and held soil.
#[inline]
pub fn is_soil_wall(kind: u32) -> bool {
    (KIND_WALL..=KIND_GRID).contains(&kind)
}

/// What the water sees as porous soil (drag): free, eroded and held soil.
#[inline]
pub fn is_porous(kind: u32) -> bool {
    is_soil_phase(kind) || kind == KIND_GRID
}

/// Every constant a pass needs, in f32 as the GPU will see it. `#[repr(C)]`, scalars only, so
/// the WGSL twin has no implicit padding.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct Params {
    // Kernel (eq. 5): h, support 2h, normalisation alpha_d = 7 / (4 pi h^2).
    pub h: f32,
    pub support: f32,
    pub alpha_d: f32,
    pub dx: f32,
    // Grid: origin, cell height (= support) and width (= support / CELL_SPLIT,
    // `solver::grid`), cells per axis.
    pub grid_x0: f32,
    pub grid_y0: f32,
    pub cell_height: f32,
    pub cell_width: f32,
    pub grid_nx: u32,
    pub grid_ny: u32,
    pub n_particles: u32,
    pub gravity: f32,
    pub cfl: f32,
    // Water: Tait EOS (16, 17), viscosity (11), artificial viscosity (28).
    pub rho0_w: f32,
    pub tait_b: f32,
    pub tait_gamma: f32,
    pub c_w: f32,
    pub mu_w: f32,
    pub alpha_w: f32,
    pub beta_w: f32,
    pub mass_w: f32,
    /// delta-SPH density diffusion coefficient (Molteni & Colagrossi 2009), 0 = off.
    pub delta_w: f32,
    // Soil: Hooke pressure (19), shear modulus for (20), Drucker-Prager constants matched to
    // plane-strain Mohr-Coulomb, artificial viscosity (28).
    pub rho0_s: f32,
    pub bulk_k: f32,
    pub shear_g: f32,
    pub c_s: f32,
    pub mc_alpha3: f32,
    pub mc_kc: f32,
    pub p_apex: f32,
    /// Soil density at the apex pressure: the loosest state the skeleton keeps (eq. 19).
    pub rho_apex_s: f32,
    pub alpha_s: f32,
    pub beta_s: f32,
    pub mass_s: f32,
    /// Unit weight of the soil skeleton gamma' [N/m^3] (submerged when the case has water),
    /// for the extrapolation of the soil stress to the walls.
    pub soil_weight: f32,
    // Coupling (25-30): drag coefficients [kg/(m^3 s)] on water (R/n) and on soil (R), and
    // the fraction of the pore-pressure gradient the skeleton carries.
    // drag_w = n0 gamma_w / k0 and drag_s are the coefficients at the case's porosity n0,
    // for the time-step limit (`solver::limits`); the passes take each soil particle's own
    // from its porosity (`drag_coefficient`). buoyancy_fraction is the reference 1 - n0 (1
    // in the paper's coupling) for the initial stresses.
    pub drag_w: f32,
    pub drag_s: f32,
    pub buoyancy_fraction: f32,
    /// The case's porosity n0, at the soil's density at zero effective stress rho0_s.
    pub porosity: f32,
    /// `COUPLING_MIXTURE` or `COUPLING_PAPER` (docs/model.md).
    pub coupling: u32,
    /// `PERMEABILITY_CONSTANT` or `PERMEABILITY_KOZENY_CARMAN` (`drag_coefficient`).
    pub permeability_law: u32,
    /// (n0 / (1 - n0))^2, the Kozeny-Carman factor at the reference porosity.
    pub kc_scale: f32,
    // Tank interior, for the "particle left the tank" check.
    pub tank_w: f32,
    pub tank_h: f32,
    // Inflow (cpu::inflow): water added from above in `inflow_cols` columns of width dx from
    // x0 while the free surface there is below level0 + rate t (at most `inflow_max`); no
    // inflow when inflow_cols = 0.
    pub inflow_x0: f32,
    pub inflow_level0: f32,
    pub inflow_rate: f32,
    pub inflow_max: f32,
    pub inflow_cols: u32,
    // Outflow: water entering this box is removed (x0 >= x1: no outflow).
    pub outflow_x0: f32,
    pub outflow_x1: f32,
    pub outflow_y0: f32,
    pub outflow_y1: f32,
    // Erosion (`erosion_step`): the upward local hydraulic gradient that detaches a free
    // grain (0 = no erosion), and the soil density at the contact pressure (eq. 19).
    pub erosion_gradient: f32,
    pub rho_contact_s: f32,
    /// Steps between soil filters (cpu::filter, a linear MLS fit of density and stress), 0 = off.
    pub filter_every: u32,
    // Surface load (`case::load`): soil particles placed with x in [load_x0, load_x1) within
    // 2h below load_y0 (the soil's surface as placed) are accelerated in -y by load_acc W(d),
    // d their initial depth (0 = no load); `load_acceleration`.
    pub load_acc: f32,
    pub load_y0: f32,
    pub load_x0: f32,
    pub load_x1: f32,
    /// `SOIL_WALLS_NO_SLIP` or `SOIL_WALLS_FREE_SLIP` (`soil_wall_velocity`).
    pub soil_walls: u32,
    /// `INTEGRATOR_PREDICTOR_CORRECTOR`, `INTEGRATOR_LEAPFROG` or `INTEGRATOR_STAGGERED`
    /// (`solver::schedule`); the hosts read it to order a step's passes, no shader does.
    pub integrator: u32,
    /// `DRAG_EXPLICIT` or `DRAG_IMPLICIT` (`drag`).
    pub drag: u32,
    /// `SOIL_GRADIENT_PLAIN` or `SOIL_GRADIENT_CORRECTED` (`kernel::gradient_correction`).
    pub soil_gradient: u32,
    /// `DELTA_HYDROSTATIC`, `DELTA_RENORMALISED`, `DELTA_RENORMALISED_IN_SOIL` (`cpu::density`).
    pub delta_form: u32,
    /// 1: no porous particle (none appears later); the hosts skip pore_transport (`has_pass`).
    pub no_porous: u32,
}

/// The surface load's acceleration on a soil particle placed at x0 (its initial position,
/// `State::pos0`; `case::load`): load_acc W(d), d = load_y0 - x0.y its depth below the
/// surface as placed, under the loaded span. The traction spread over the kernel's depth as
/// a body force, the rows' shares summing to one (`case::load::apply`): on the top row alone
/// it drove an odd-even mode of the rows below. By initial depth, so that the load moves
/// with the rows it was put on however far they settle.
#[inline]
pub fn load_acceleration(k: u32, x0: glam::Vec2, p: &Params) -> f32 {
    let d = p.load_y0 - x0.y;
    if p.load_acc > 0.0 && k == KIND_SOIL && d > 0.0 && x0.x >= p.load_x0 && x0.x < p.load_x1 {
        p.load_acc * kernel::wendland_w(d * d, p)
    } else {
        0.0
    }
}

/// `Params::coupling`: the skeleton takes the drag on the water's mass n m and the share
/// 1 - n of the pore-pressure gradient (mixture theory), or the paper's eqs. 25-26 as
/// printed (the drag per unit volume and the whole gradient).
pub const COUPLING_MIXTURE: u32 = 0;
pub const COUPLING_PAPER: u32 = 1;
/// `Params::permeability_law`: k fixed at the case's value, or k = k0 (n^3/(1-n)^2) /
/// (n0^3/(1-n0)^2) (Kozeny-Carman).
pub const PERMEABILITY_CONSTANT: u32 = 0;
pub const PERMEABILITY_KOZENY_CARMAN: u32 = 1;
/// `Params::soil_walls`: the tank's walls and floor hold the soil still in its strain rate,
/// or only against motion into them (the velocity along them is the soil's own).
pub const SOIL_WALLS_NO_SLIP: u32 = 0;
pub const SOIL_WALLS_FREE_SLIP: u32 = 1;
/// `Params::soil_gradient`: the soil's velocity gradient and density rate from the plain
/// kernel gradient, or corrected by the particle's M⁻¹ (`kernel::gradient_correction`).
pub const SOIL_GRADIENT_PLAIN: u32 = 0;
pub const SOIL_GRADIENT_CORRECTED: u32 = 1;
/// `Params::delta_form`: the water's delta-SPH about the hydrostatic profile (Fourtakas et
/// al. 2019), about its renormalised gradient's (Antuono et al. 2010; `cpu::density_gradient`;
/// a pore pressure's curvature undiffused to O(h^2)), or the latter only where it sees soil.
pub const DELTA_HYDROSTATIC: u32 = 0;
pub const DELTA_RENORMALISED: u32 = 1;
pub const DELTA_RENORMALISED_IN_SOIL: u32 = 2;
/// `Params::integrator`: two force evaluations per step (Monaghan 1989's predictor-corrector)
/// or one (the kick-drift-kick leapfrog, and the staggered leapfrog that updates the density
/// and stress on the half-step velocity), `solver::schedule`.
pub const INTEGRATOR_PREDICTOR_CORRECTOR: u32 = 0;
pub const INTEGRATOR_LEAPFROG: u32 = 1;
pub const INTEGRATOR_STAGGERED: u32 = 2;

/// The velocity a wall particle of kind `kj` at `xj` has in the strain rate of a soil
/// particle moving at `vi`. No slip: at rest. Free slip, for the tank's walls and floor (not
/// the pile nor held soil): the mirror image of the soil particle across the wall,
/// vi - 2 (vi . n) n with n the wall's inward normal: the soil's velocity along the wall is
/// kept, so its strain rate sees no shear from the wall (the wall's mirrored stress then
/// reverses the shear, `soil_wall_shear_sign`, so the wall takes none), and its velocity into
/// the wall is reversed, so a particle closing on the wall is compressed from both sides as
/// by its image (a wall with the normal part at rest halves that rate beside it: measured in
/// `validate consolidation --quick`, the excess pore pressure at T_v = 0.05 was 10.7 % of q
/// off the series with it, 6.3 % with the image, docs/validation.md "Consolidation").
/// With no slip, the strain rate builds shear beside the walls and the mirrored stress
/// carries it into the soil beside: under a surface load the soil within about H of a wall
/// sheds its load onto the middle (measured in a dry column: +40 Pa beside the walls and +175
/// Pa in the middle under 150 Pa; free slip: +143 and +174, docs/validation.md
/// "Consolidation").
#[inline]
pub fn soil_wall_velocity(kj: u32, xj: glam::Vec2, vi: glam::Vec2, p: &Params) -> glam::Vec2 {
    if p.soil_walls != SOIL_WALLS_FREE_SLIP || kj != KIND_WALL {
        return glam::Vec2::ZERO;
    }
    // The tank's inward normal at xj: +x left of the tank, -x right of it, +y below it
    // (the corners take the diagonal).
    let nx = if xj.x < 0.0 {
        1.0
    } else if xj.x > p.tank_w {
        -1.0
    } else {
        0.0
    };
    let ny = if xj.y < 0.0 { 1.0 } else { 0.0 };
    let n0 = glam::Vec2::new(nx, ny);
    let len = (n0.x * n0.x + n0.y * n0.y).sqrt();
    if len == 0.0 {
        return glam::Vec2::ZERO;
    }
    let n = n0 / len;
    vi - n * (2.0 * (vi.x * n.x + vi.y * n.y))
}

/// The sign of the shear stress a wall of kind `kj` mirrors from a soil particle: the same
/// (no slip: the stress continues into the wall) or reversed at the tank's walls and floor
/// with free slip (the mirror image of a shear stress across a wall is its opposite, so the
/// wall's traction along itself is zero).
#[inline]
pub fn soil_wall_shear_sign(kj: u32, p: &Params) -> f32 {
    if p.soil_walls == SOIL_WALLS_FREE_SLIP && kj == KIND_WALL {
        -1.0
    } else {
        1.0
    }
}

/// The least porosity `skeleton_porosity` gives: the drag's n/k(n) is finite.
pub const POROSITY_MIN: f32 = 0.01;

/// Porosity of a soil particle from its kinematic density rho_k (`State::rho_kin`: rho0_s
/// as the case places the soil, then the continuity rate without the tension cap, so
/// rho_k / rho0_s = V0 / V of the skeleton): the solids' volume fraction follows the
/// skeleton's volume, 1 - n = (1 - n0) rho_k / rho0_s, n0 being the case's porosity. Kept
/// in [POROSITY_MIN, 1].
#[inline]
pub fn skeleton_porosity(rho_kin: f32, p: &Params) -> f32 {
    (1.0 - (1.0 - p.porosity) * (rho_kin / p.rho0_s)).clamp(POROSITY_MIN, 1.0)
}

/// Drag coefficient n gamma_w / k(n) [kg/(m^3 s)] of soil of porosity n (eq. 25's
/// f / (v_w - v_s), with drag_w its value at n0): n/n0 drag_w for a constant k; with
/// Kozeny-Carman k(n) = k0 (n^3/(1-n)^2)/(n0^3/(1-n0)^2), so n/k(n) = (n0/k0) (n0/(1-n0))^2
/// ((1-n)/n)^2, which vanishes as the grains disperse (n -> 1).
#[inline]
pub fn drag_coefficient(n: f32, p: &Params) -> f32 {
    if p.permeability_law == PERMEABILITY_KOZENY_CARMAN {
        let r = (1.0 - n) / n;
        p.drag_w * p.kc_scale * r * r
    } else {
        p.drag_w * (n / p.porosity)
    }
}

/// The share of the drag of water a (porosity n_a) that soil particle i (porosity n_i)
/// receives per unit of the water's pair drag on its pore velocity: the water's mass n_a m in
/// the mixture coupling; n_a / n_i in the paper's (the drag per unit volume of soil).
#[inline]
pub fn soil_drag_share(n_a: f32, n_i: f32, p: &Params) -> f32 {
    if p.coupling == COUPLING_PAPER {
        n_a / n_i
    } else {
        n_a
    }
}

/// The share of the pore-pressure gradient the skeleton of porosity n carries (eq. 26): its
/// solids' 1 - n in the mixture coupling, all of it in the paper's.
#[inline]
pub fn buoyancy_share(n: f32, p: &Params) -> f32 {
    if p.coupling == COUPLING_PAPER {
        1.0
    } else {
        1.0 - n
    }
}

/// Drucker-Prager constants matched to Mohr-Coulomb in plane strain (Bui et al. 2008):
/// sqrt(J2) <= k_c + 3 alpha P with alpha = tan(phi)/sqrt(9 + 12 tan^2 phi) and
/// k_c = 3 c / sqrt(9 + 12 tan^2 phi). This is the paper's cap S_f = c + P tan(phi) written
/// for the invariant sqrt(J2), so that sigma_zz enters the check. Returns (3 alpha, k_c).
pub fn drucker_prager_plane_strain(phi_deg: f64, c: f64) -> (f64, f64) {
    let t = phi_deg.to_radians().tan();
    let root = (9.0 + 12.0 * t * t).sqrt();
    (3.0 * t / root, 3.0 * c / root)
}

/// Tait equation of state (16): P = B ((rho/rho0)^lambda - 1).
#[inline]
pub fn tait_pressure(rho: f32, p: &Params) -> f32 {
    p.tait_b * ((rho / p.rho0_w).powf(p.tait_gamma) - 1.0)
}

/// Inverse of eq. 16: the density that gives pressure `pr`.
#[inline]
pub fn tait_density(pr: f64, p: &Params) -> f64 {
    p.rho0_w as f64 * (1.0 + pr / p.tait_b as f64).powf(1.0 / p.tait_gamma as f64)
}

/// Hooke pressure of the soil skeleton (19): P = K (rho/rho0 - 1), with the tension cut-off
/// at the apex of the yield cone (no tension for c = 0).
#[inline]
pub fn hooke_pressure(rho: f32, p: &Params) -> f32 {
    (p.bulk_k * (rho / p.rho0_s - 1.0)).max(p.p_apex)
}

/// The erosion law (`[erosion]`, docs/model.md "Erosion"), applied to each moving soil-phase
/// particle at the end of a step; returns its new kind. A grain is free when it carries
/// less effective pressure than `contact_pressure` (about the weight of one layer of grains:
/// density below `rho_contact_s`, eq. 19): the top layer of the bed, or any grain of soil
/// that seepage has relieved of its load. A free skeleton grain under an upward local
/// hydraulic gradient `i_up` (`cpu::momentum`) of at least `erosion_gradient` detaches: the
/// quick condition of Terzaghi applied grain by grain. Sediment that is pressed into contact
/// again (density at least `rho_contact_s`) while the gradient is below critical is
/// deposited: it rejoins the skeleton, with no stress.
#[inline]
pub fn erosion_step(kind: u32, rho: f32, i_up: f32, p: &Params) -> u32 {
    if p.erosion_gradient <= 0.0 {
        return kind;
    }
    let lifted = i_up >= p.erosion_gradient;
    let free = rho < p.rho_contact_s;
    if kind == KIND_SOIL && lifted && free {
        KIND_SEDIMENT
    } else if kind == KIND_SEDIMENT && !lifted && !free {
        KIND_SOIL
    } else {
        kind
    }
}

/// sqrt(J2) of a plane-strain deviatoric stress (sxx, syy, sxy, szz).
#[inline]
pub fn sqrt_j2(s: [f32; 4]) -> f32 {
    (0.5 * (s[0] * s[0] + s[1] * s[1] + s[3] * s[3]) + s[2] * s[2]).sqrt()
}

/// Mohr-Coulomb return (Drucker-Prager plane-strain match): scale the deviatoric stress back
/// onto the cap S_f = k_c + 3 alpha P when it lies outside. At or below the apex (tension)
/// the soil carries no shear.
#[inline]
pub fn mohr_coulomb_return(s: [f32; 4], pressure: f32, p: &Params) -> [f32; 4] {
    let cap = (p.mc_kc + p.mc_alpha3 * pressure).max(0.0);
    let j = sqrt_j2(s);
    if j > cap {
        let r = if j > 0.0 { cap / j } else { 0.0 };
        [s[0] * r, s[1] * r, s[2] * r, s[3] * r]
    } else {
        s
    }
}
