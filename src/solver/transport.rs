//! The transport velocity of the water, shared by both backends (`cpu::pore_transport`
//! gathers the sums at each evaluation's positions and sets u from them, before the
//! continuity reads it, shaders/pore_transport.wgsl the same; `cpu::integrate` and
//! integrate.wgsl move the water with it). docs/model.md "Pore water" says why.
//!
//! A water particle stands for a volume of the mixture, not a parcel of water: it moves
//! with the mixture's volume flux u = v_s + n (v - v_s), the skeleton's velocity plus Darcy's
//! flux, while its `vel` is the pore velocity v, on which the drag, the pressure gradient
//! and gravity act (eqs. 25, 27, 30). Its density is the water's intrinsic density and its
//! water mass is n m. So the particles that cross a soil layer carry Darcy's flux q = n (v -
//! v_s), not q/n, and free water keeps one particle spacing on both sides of a soil surface.
//! In free water n = 1 and v_s = 0: u = v exactly, so a case without soil is unchanged.
//!
//! n and v_s at water particle a come from the soil around it:
//!   c = Σ_soil dx² W_ai / Σ_water V_b W_ab (V_b = m_b/ρ_b),
//!   n̄ = 1 − Σ_soil dx² W_ai (1 − n_i) / Σ_soil dx² W_ai (the soil's porosity there, n_i
//!       following each particle's skeleton, `physics::skeleton_porosity`),
//!   n = 1 − (1 − n̄) min(c/FULL_COVER, 1),
//!   v_s = Σ_soil v_i W_ai / Σ_soil W_ai (Shepard).
//! c is the share of the water's own support that the soil covers: both sums lack what a
//! wall or a free surface takes from the kernel, so pore water at the tank floor or a wall
//! sees c ≈ 1, and free water c = 0. Lattice sums of dx² W ripple by ±0.4 % (h = 1.5 dx),
//! so c is divided by FULL_COVER and capped at 1: inside the soil n is the soil's.

use glam::Vec2;

/// The cover ratio above which a water particle is inside the soil.
pub const FULL_COVER: f32 = 0.95;

/// The transport of free water and of every other kind: n = 1, no skeleton (u = v).
pub const FREE: [f32; 4] = [1.0, 0.0, 0.0, 1.0];

/// [n, v_s.x, v_s.y, f / n̄] of a water particle from its gathered sums: the soil cover
/// Σ dx² W, the soil's Σ dx² W v, its solids' Σ dx² W (1 − n_i) and the water cover
/// Σ V_b W; f = c / Σ dx² W turns the drag's soil sum into c times the Shepard mean
/// (`drag_scale`).
#[inline]
pub fn water_transport(
    soil_cover: f32,
    soil_vel: Vec2,
    soil_solid: f32,
    water_cover: f32,
) -> [f32; 4] {
    if soil_cover <= 0.0 {
        return FREE;
    }
    let c = (soil_cover / (water_cover * FULL_COVER)).min(1.0);
    let vs = soil_vel / soil_cover;
    let n_soil = 1.0 - soil_solid / soil_cover;
    [
        porosity_of_cover(c, n_soil),
        vs.x,
        vs.y,
        c / soil_cover / n_soil,
    ]
}

/// n = 1 - (1 - n_soil) c for the capped cover ratio c: exactly the soil's inside it (c = 1).
/// Also `output::fields` (the VTU's `water_porosity`).
#[inline]
pub fn porosity_of_cover(c: f32, n_soil: f32) -> f32 {
    if c >= 1.0 {
        n_soil
    } else {
        1.0 - (1.0 - n_soil) * c
    }
}

/// The factor on the drag of a water particle with transport t (1 inside the soil; eq. 25
/// takes the soil particles' own n/k, `physics::drag_coefficient`): n_a/n̄, so that with the
/// local porosity the Darcy resistance of the water is proportional to the soil's cover c
/// and a soil surface smoothed over the kernel keeps the layer's resistance L/k (the pore
/// velocity there is q/n_a, not q/n̄); and f, so that the drag's soil sum is c times the
/// Shepard mean of v - v_s: the raw sum is thinned by a wall, the pile or a free face of
/// the soil beside the water, c is not.
#[inline]
pub fn drag_scale(t: [f32; 4]) -> f32 {
    t[0] * t[3]
}

/// u = v_s + n (v - v_s) for the pore velocity v and [n, v_s.x, v_s.y, _].
#[inline]
pub fn transport_velocity(v: Vec2, t: [f32; 4]) -> Vec2 {
    let vs = Vec2::new(t[1], t[2]);
    vs + (v - vs) * t[0]
}
