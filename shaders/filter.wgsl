// Soil filter (cpu::filter::soil_filter): at the start of every `filter_every`-th step, each
// soil particle's density, kinematic density and deviatoric stress become their moving-least-squares fit,
// linear, over the soil around it (cpu::filter::average; V_j = m_s / rho_j, i included;
// Shepard's average where the neighbourhood is too thin, cpu::filter::mls_beta), and the
// Hooke pressure (eq. 19) and Mohr-Coulomb return follow. Reads set k (y^n), writes the
// other set's rho, pressure and stress, which the predictor overwrites anyway; the host then
// copies them back into set k. Every particle is written (the others unchanged) so that the
// copy is complete. The same neighbour order as cpu::filter (rows cy-1..cy+1, ascending
// index inside a cell). The host records the pass only on the steps it expects to filter;
// not a filter step by the GPU's clock (a step past the target): a plain copy.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> clock: Clock;
@group(0) @binding(2) var<storage, read> pos: array<vec2<f32>>;
// (rho, rho_kin): the density and the kinematic density (state::State::rho_kin).
@group(0) @binding(3) var<storage, read> rho: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> pressure: array<f32>;
@group(0) @binding(5) var<storage, read> stress: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> kind: array<u32>;
@group(0) @binding(7) var<storage, read> start: array<u32>;
// The candidates in cell order (gpu::grid::GpuGrid::cand): position bits, kind, index.
@group(0) @binding(8) var<storage, read> cand: array<vec4<u32>>;
@group(0) @binding(9) var<storage, read_write> rho_out: array<vec2<f32>>;
@group(0) @binding(10) var<storage, read_write> pressure_out: array<f32>;
@group(0) @binding(11) var<storage, read_write> stress_out: array<vec4<f32>>;

// cpu::filter::is_filter_step, for the step about to be taken.
fn is_filter_step(c: Clock) -> bool {
    return params.filter_every > 0u && c.steps > 0u && c.steps % params.filter_every == 0u
        && clock_running(c);
}

// cpu::filter::MLS_MIN_DET.
const MLS_MIN_DET: f32 = 1e-3;

// cpu::filter::mls_beta: the first column of A^-1 from A's upper triangle
// (a00, a01, a02, a11) and (a12, a22); Shepard's (1/a00, 0, 0) where A is too thin.
fn mls_beta(a: vec4<f32>, b: vec2<f32>) -> vec3<f32> {
    let a00 = a.x;
    let a01 = a.y;
    let a02 = a.z;
    let a11 = a.w;
    let a12 = b.x;
    let a22 = b.y;
    let c0 = a11 * a22 - a12 * a12;
    let c1 = a02 * a12 - a01 * a22;
    let c2 = a01 * a12 - a02 * a11;
    let det = a00 * c0 + a01 * c1 + a02 * c2;
    if det > MLS_MIN_DET * a00 * a00 * a00 {
        return vec3<f32>(c0 / det, c1 / det, c2 / det);
    }
    return vec3<f32>(1.0 / a00, 0.0, 0.0);
}

@compute @workgroup_size(WG_SIZE)
fn soil_filter(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles {
        return;
    }
    if kind[i] != KIND_SOIL || !is_filter_step(clock) {
        rho_out[i] = rho[i];
        pressure_out[i] = pressure[i];
        stress_out[i] = stress[i];
        return;
    }
    let xi = pos[i];
    let inv_h = 1.0 / params.h;
    // Moment matrix A (upper triangle) and the sums V W p_j phi_j, p = (1, px, py), for
    // phi = rho and the four stress components.
    var a0 = vec4<f32>(0.0); // a00, a01, a02, a11
    var a1 = vec2<f32>(0.0); // a12, a22
    var f_rho = vec3<f32>(0.0);
    var f_rk = vec3<f32>(0.0);
    var f_s0 = vec4<f32>(0.0);
    var f_s1 = vec4<f32>(0.0);
    var f_s2 = vec4<f32>(0.0);
    let cc = cell_coords(xi, params);
    let s2 = params.support * params.support;
    let rows = neighbour_rows(cc, params);
    for (var yy = rows.x; yy <= rows.y; yy = yy + 1) {
        let cells = row_cells(cc, yy, params);
        let end = start[cells.y];
        for (var t = start[cells.x]; t < end; t = t + 1u) {
            let c = cand[t];
            let j = c.w;
            let d = xi - cand_pos(c);
            let r2 = d.x * d.x + d.y * d.y;
            if r2 >= s2 || c.z != KIND_SOIL {
                continue;
            }
            let rr = rho[j];
            let w = wendland_w(r2, params) * (params.mass_s / rr.x);
            let px = -d.x * inv_h;
            let py = -d.y * inv_h;
            a0 = a0 + vec4<f32>(w, w * px, w * py, w * px * px);
            a1 = a1 + vec2<f32>(w * px * py, w * py * py);
            let rj = rr.x;
            let rkj = rr.y;
            let sj = stress[j];
            f_rho = f_rho + vec3<f32>(w * rj, w * px * rj, w * py * rj);
            f_rk = f_rk + vec3<f32>(w * rkj, w * px * rkj, w * py * rkj);
            f_s0 = f_s0 + w * sj;
            f_s1 = f_s1 + w * px * sj;
            f_s2 = f_s2 + w * py * sj;
        }
    }
    // i itself is among its neighbours, so a00 > 0.
    let b = mls_beta(a0, a1);
    let rho_f = b.x * f_rho.x + b.y * f_rho.y + b.z * f_rho.z;
    let rk_f = b.x * f_rk.x + b.y * f_rk.y + b.z * f_rk.z;
    let s_f = b.x * f_s0 + b.y * f_s1 + b.z * f_s2;
    let p_f = hooke_pressure(rho_f, params);
    rho_out[i] = vec2<f32>(rho_f, rk_f);
    pressure_out[i] = p_f;
    stress_out[i] = mohr_coulomb_return(s_f, p_f, params);
}
