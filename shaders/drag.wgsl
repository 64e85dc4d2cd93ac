// The implicit drag (cpu::drag::drag, physics::drag): a gather after momentum.wgsl. On each
// water-soil pair the drag of eq. 25 acts on the pair's effective relative velocity
//   w_eff = phi(x) (v_a - v_i) + tau psi(x) (f_a - f_i),   x = (Lambda_a + Lambda_i) tau,
// the pair's exact mean drag over the horizon tau = cfl h / c_w, f = acc_free (the
// accelerations without the drag) and Lambda = drag_rate, both from momentum.wgsl:
//   water a:  acc_a = f_a - (s_a / rho_a) sum_i D_i V_i w_eff W_ai
//   soil i:   acc_i = f_i + (D_i / rho_i) sum_a s'_a V_a w_eff W_ia
// the same functions, operations and neighbour order as the CPU twin. vel holds the
// velocities the drag acts on: the start set's in the predictor-corrector's corrector and
// the leapfrog's evaluation, the state's own in the predictor (gpu::solver). Held soil is
// porous but fixed (acc_free = 0, drag_rate = 0, vel = 0). Bound only with the implicit drag.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pos: array<vec2<f32>>;
// (v, u) of the velocities the drag acts on (see above).
@group(0) @binding(2) var<storage, read> vel: array<vec4<f32>>;
// (rho, rho_kin): the water's density, the soil's kinematic density and porosity.
@group(0) @binding(3) var<storage, read> rho: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> kind: array<u32>;
@group(0) @binding(5) var<storage, read> start: array<u32>;
// The candidates in cell order (gpu::grid::GpuGrid::cand): position bits, kind, index.
@group(0) @binding(6) var<storage, read> cand: array<vec4<u32>>;
// [n, v_s.x, v_s.y, f/n_soil] at water particles (solver::transport).
@group(0) @binding(7) var<storage, read> transport: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> acc_free: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read> drag_rate: array<f32>;
@group(0) @binding(10) var<storage, read_write> acc_out: array<vec2<f32>>;
// The gate (gpu::util::ParticlePass): with dt = 0 the pass writes nothing.
@group(0) @binding(11) var<uniform> gate: Clock;

// Below this x, psi from its series (physics::drag::DRAG_SERIES_BELOW).
const DRAG_SERIES_BELOW: f32 = 0.5;

// (phi(x), psi(x)) = ((1 - e^-x) / x, (1 - phi) / x) (physics::drag_factors).
fn drag_factors(x: f32) -> vec2<f32> {
    if x < DRAG_SERIES_BELOW {
        let psi = 0.5
            - x * (1.0 / 6.0
                - x * (1.0 / 24.0
                    - x * (1.0 / 120.0 - x * (1.0 / 720.0 - x * (1.0 / 5040.0 - x / 40320.0)))));
        return vec2<f32>(1.0 - x * psi, psi);
    }
    let e = exp(-x);
    return vec2<f32>((1.0 - e) / x, (x - 1.0 + e) / (x * x));
}

// The drag horizon tau (physics::drag_horizon).
fn drag_horizon(p: Params) -> f32 {
    return p.cfl * p.h / p.c_w;
}

// The effective relative velocity of the pair (water a, porous j)
// (cpu::drag::effective_relative_velocity).
fn effective_relative_velocity(a: u32, j: u32, tau: f32) -> vec2<f32> {
    let f = drag_factors((drag_rate[a] + drag_rate[j]) * tau);
    return (vel[a].xy - vel[j].xy) * f.x + (acc_free[a] - acc_free[j]) * (tau * f.y);
}

// The drag acceleration of water particle i.
fn water_drag(i: u32) -> vec2<f32> {
    let p = params;
    let tau = drag_horizon(p);
    let xi = pos[i];
    var drag = vec2<f32>(0.0);
    let cc = cell_coords(xi, p);
    let s2 = p.support * p.support;
    let rows = neighbour_rows(cc, p);
    for (var yy = rows.x; yy <= rows.y; yy = yy + 1) {
        let cells = row_cells(cc, yy, p);
        let end = start[cells.y];
        for (var t = start[cells.x]; t < end; t = t + 1u) {
            let c = cand[t];
            let j = c.w;
            let d = xi - cand_pos(c);
            let r2 = d.x * d.x + d.y * d.y;
            if r2 >= s2 || !is_porous(c.z) {
                continue;
            }
            let rk = rho[j].y;
            let d_j = drag_coefficient(skeleton_porosity(rk, p), p);
            let vol = p.mass_s / rk;
            let w = effective_relative_velocity(i, j, tau);
            drag = drag + w * (vol * wendland_w(r2, p) * d_j);
        }
    }
    return -drag * (drag_scale(transport[i]) / rho[i].x);
}

// The drag acceleration of soil-phase particle i.
fn soil_drag(i: u32) -> vec2<f32> {
    let p = params;
    let tau = drag_horizon(p);
    let xi = pos[i];
    let n_i = skeleton_porosity(rho[i].y, p);
    var drag = vec2<f32>(0.0);
    let cc = cell_coords(xi, p);
    let s2 = p.support * p.support;
    let rows = neighbour_rows(cc, p);
    for (var yy = rows.x; yy <= rows.y; yy = yy + 1) {
        let cells = row_cells(cc, yy, p);
        let end = start[cells.y];
        for (var t = start[cells.x]; t < end; t = t + 1u) {
            let c = cand[t];
            let j = c.w;
            let d = xi - cand_pos(c);
            let r2 = d.x * d.x + d.y * d.y;
            if r2 >= s2 || c.z != KIND_WATER {
                continue;
            }
            let vol = p.mass_w / rho[j].x;
            let tj = transport[j];
            let s_a = drag_scale(tj) * soil_drag_share(tj.x, n_i, p);
            let w = effective_relative_velocity(j, i, tau);
            drag = drag + w * (vol * wendland_w(r2, p) * s_a);
        }
    }
    return drag * (drag_coefficient(n_i, p) / rho[i].y);
}

@compute @workgroup_size(WG_SIZE)
fn drag(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || gate.dt <= 0.0 {
        return;
    }
    let k = kind[i];
    var a = acc_free[i];
    if drag_rate[i] != 0.0 {
        if k == KIND_WATER {
            a = a + water_drag(i);
        } else if is_soil_phase(k) {
            a = a + soil_drag(i);
        }
    }
    acc_out[i] = a;
}
