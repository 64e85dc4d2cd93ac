// Shared by the passes that need the water's transport (density, momentum, integrate):
// prepended after common.wgsl by src/gpu/shader.rs. The twin of src/solver/transport.rs.

// The water's transport (src/solver/transport.rs, same names and operations): the cover
// ratio above which a water particle is inside the soil,
const FULL_COVER: f32 = 0.95;
// and the transport of free water and of every other kind (solver::transport::FREE).
const FREE: vec4<f32> = vec4<f32>(1.0, 0.0, 0.0, 1.0);

// [n, v_s.x, v_s.y, f / n_soil] of a water particle from its soil cover, the soil's sums of
// dx^2 W v and dx^2 W (1 - n_i), and its water cover.
fn water_transport(soil_cover: f32, soil_vel: vec2<f32>, soil_solid: f32, water_cover: f32) -> vec4<f32> {
    if soil_cover <= 0.0 {
        return FREE;
    }
    let c = min(soil_cover / (water_cover * FULL_COVER), 1.0);
    let vs = soil_vel / soil_cover;
    let n_soil = 1.0 - soil_solid / soil_cover;
    return vec4<f32>(porosity_of_cover(c, n_soil), vs.x, vs.y, c / soil_cover / n_soil);
}

// n = 1 - (1 - n_soil) c for the capped cover ratio c: exactly the soil's inside it.
fn porosity_of_cover(c: f32, n_soil: f32) -> f32 {
    if c >= 1.0 {
        return n_soil;
    }
    return 1.0 - (1.0 - n_soil) * c;
}

// The factor on the drag of a water particle with transport t: n_a/n_soil times f.
fn drag_scale(t: vec4<f32>) -> f32 {
    return t.x * t.w;
}

// u = v_s + n (v - v_s).
fn transport_velocity(v: vec2<f32>, t: vec4<f32>) -> vec2<f32> {
    let vs = vec2<f32>(t.y, t.z);
    return vs + (v - vs) * t.x;
}

// The soil's porosity and drag (src/physics/mod.rs, same names and operations).
const COUPLING_PAPER: u32 = 1u;
const PERMEABILITY_KOZENY_CARMAN: u32 = 1u;
const POROSITY_MIN: f32 = 0.01;

// 1 - n = (1 - n0) rho_kin / rho0_s, in [POROSITY_MIN, 1].
fn skeleton_porosity(rho_kin: f32, p: Params) -> f32 {
    return clamp(1.0 - (1.0 - p.porosity) * (rho_kin / p.rho0_s), POROSITY_MIN, 1.0);
}

// n gamma_w / k(n): constant k, or Kozeny-Carman.
fn drag_coefficient(n: f32, p: Params) -> f32 {
    if p.permeability_law == PERMEABILITY_KOZENY_CARMAN {
        let r = (1.0 - n) / n;
        return p.drag_w * p.kc_scale * r * r;
    }
    return p.drag_w * (n / p.porosity);
}

// The skeleton's share of water a's pair drag: its water mass n_a (mixture), n_a / n_i (paper).
fn soil_drag_share(n_a: f32, n_i: f32, p: Params) -> f32 {
    if p.coupling == COUPLING_PAPER {
        return n_a / n_i;
    }
    return n_a;
}

// The skeleton's share of the pore-pressure gradient: 1 - n (mixture), 1 (paper).
fn buoyancy_share(n: f32, p: Params) -> f32 {
    if p.coupling == COUPLING_PAPER {
        return 1.0;
    }
    return 1.0 - n;
}

// The surface load's acceleration on a soil particle placed at x0 (physics::load_acceleration):
// load_acc W(d), d = load_y0 - x0.y its initial depth, under the loaded span.
fn load_acceleration(k: u32, x0: vec2<f32>, p: Params) -> f32 {
    let d = p.load_y0 - x0.y;
    if p.load_acc > 0.0 && k == KIND_SOIL && d > 0.0 && x0.x >= p.load_x0 && x0.x < p.load_x1 {
        return p.load_acc * wendland_w(d * d, p);
    }
    return 0.0;
}

// The wall's velocity in a soil particle's strain rate (physics::soil_wall_velocity): at rest,
// or with free slip at the tank's walls the particle's mirror image, vi - 2 (vi . n) n.
fn soil_wall_velocity(kj: u32, xj: vec2<f32>, vi: vec2<f32>, p: Params) -> vec2<f32> {
    if p.soil_walls != 1u || kj != KIND_WALL {
        return vec2<f32>(0.0);
    }
    var nx = 0.0;
    if xj.x < 0.0 {
        nx = 1.0;
    } else if xj.x > p.tank_w {
        nx = -1.0;
    }
    let ny = select(0.0, 1.0, xj.y < 0.0);
    let n0 = vec2<f32>(nx, ny);
    let len = sqrt(n0.x * n0.x + n0.y * n0.y);
    if len == 0.0 {
        return vec2<f32>(0.0);
    }
    let n = n0 / len;
    return vi - n * (2.0 * (vi.x * n.x + vi.y * n.y));
}

// The sign of the shear stress a wall mirrors (physics::soil_wall_shear_sign).
fn soil_wall_shear_sign(kj: u32, p: Params) -> f32 {
    return select(1.0, -1.0, p.soil_walls == 1u && kj == KIND_WALL);
}
