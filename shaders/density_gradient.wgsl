// The water's renormalised density gradient, the same computation and neighbour order as
// cpu::density_gradient::density_gradient (Antuono et al. 2010), for the delta-SPH of
// water.delta_form = "renormalised" and "renormalised_in_soil" (density.wgsl):
//   G_i = M_i^-1 sum_j V_j (rho_j - rho_i) grad_i W_ij,
//   M_i = -sum_j V_j (x_i - x_j) (x) grad_i W_ij
// over the water neighbours; the hydrostatic gradient where M is not invertible
// (gradient_correctable), zero at every other kind. With "renormalised_in_soil"
// (physics::DELTA_RENORMALISED_IN_SOIL) free water (its transport's n = 1) takes the
// hydrostatic gradient.
const DELTA_RENORMALISED_IN_SOIL: u32 = 2u;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pos: array<vec2<f32>>;
// (rho, rho_kin) (state::State::rho_kin); only rho is read.
@group(0) @binding(2) var<storage, read> rho: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> kind: array<u32>;
@group(0) @binding(4) var<storage, read> start: array<u32>;
// The candidates in cell order (gpu::grid::GpuGrid::cand): position bits, kind, index.
@group(0) @binding(5) var<storage, read> cand: array<vec4<u32>>;
// This evaluation's transport (pore_transport.wgsl): [n, v_s.x, v_s.y, f]; only n is read.
@group(0) @binding(6) var<storage, read> transport: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> grad_rho_out: array<vec2<f32>>;
// The gate (gpu::util::ParticlePass): with dt = 0 the pass writes nothing.
@group(0) @binding(8) var<uniform> gate: Clock;

// The hydrostatic density gradient d rho / dy = -rho0 g / c0^2
// (cpu::density_gradient::hydrostatic_gradient).
fn hydrostatic_gradient(p: Params) -> vec2<f32> {
    let c2 = p.c_w * p.c_w;
    return vec2<f32>(0.0, -p.rho0_w * p.gravity / c2);
}

@compute @workgroup_size(WG_SIZE)
fn density_gradient(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || gate.dt <= 0.0 {
        return;
    }
    if kind[i] != KIND_WATER {
        grad_rho_out[i] = vec2<f32>(0.0);
        return;
    }
    if params.delta_form == DELTA_RENORMALISED_IN_SOIL && transport[i].x >= 1.0 {
        grad_rho_out[i] = hydrostatic_gradient(params);
        return;
    }
    let rho_i = rho[i].x;
    let xi = pos[i];
    var m = vec4<f32>(0.0);
    var s = vec2<f32>(0.0);
    let cc = cell_coords(xi, params);
    let s2 = params.support * params.support;
    let rows = neighbour_rows(cc, params);
    for (var yy = rows.x; yy <= rows.y; yy = yy + 1) {
        let cells = row_cells(cc, yy, params);
        let end = start[cells.y];
        for (var t = start[cells.x]; t < end; t = t + 1u) {
            let c = cand[t];
            let d = xi - cand_pos(c);
            let r2 = d.x * d.x + d.y * d.y;
            if r2 >= s2 || c.z != KIND_WATER {
                continue;
            }
            let rho_j = rho[c.w].x;
            let vol = params.mass_w / rho_j;
            let g = d * wendland_grad_factor(r2, params);
            m = m - vec4<f32>(vol * d.x * g.x, vol * d.x * g.y, vol * d.y * g.x, vol * d.y * g.y);
            s = s + g * (vol * (rho_j - rho_i));
        }
    }
    if !gradient_correctable(m) {
        grad_rho_out[i] = hydrostatic_gradient(params);
        return;
    }
    let inv = gradient_correction(m);
    grad_rho_out[i] = vec2<f32>(inv.x * s.x + inv.y * s.y, inv.z * s.x + inv.w * s.y);
}
