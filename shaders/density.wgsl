// Density rate, velocity gradient and pore pressure: one gather per particle, the same
// computation and neighbour order as cpu::density::density_strain_rate (rows cy-1..cy+1,
// each row's cells contiguous in `cand`, ascending particle index inside a cell).
//   drho   = sum_j m (u_i - u_j) . grad_i W_ij (own phase and its walls) + delta-SPH (water),
//            u the velocity the particles move with (vel.zw; for soil v = vel.xy)
//   grad_v = sum_j V_j (v_j - v_i) (x) grad_i W_ij as [dvx/dx, dvx/dy, dvy/dx, dvy/dy]
//   pore_p = Shepard average of the water pressure around a soil particle
// The water's u (vel.zw) is that of this evaluation's transport (pore_transport.wgsl, first).

// Params::soil_gradient (physics::SOIL_GRADIENT_CORRECTED): the free soil's kernel gradient
// corrected; Params::delta_form other than physics::DELTA_HYDROSTATIC: the water's density
// diffused about the linear profile of density_gradient.wgsl's gradient.
const SOIL_GRADIENT_CORRECTED: u32 = 1u;
const DELTA_HYDROSTATIC: u32 = 0u;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pos: array<vec2<f32>>;
// (v, u): the velocity and the transport velocity (solver::transport).
@group(0) @binding(2) var<storage, read> vel: array<vec4<f32>>;
// (rho, rho_kin): the density and the kinematic density (state::State::rho_kin).
@group(0) @binding(3) var<storage, read> rho: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> pressure: array<f32>;
@group(0) @binding(5) var<storage, read> kind: array<u32>;
@group(0) @binding(6) var<storage, read> start: array<u32>;
// The candidates in cell order (gpu::grid::GpuGrid::cand): position bits, kind, index.
@group(0) @binding(7) var<storage, read> cand: array<vec4<u32>>;
// (drho, seep): this pass writes drho (.x), the momentum pass the seepage gradient (.y), so
// that the integrate pass reads both from one binding (gpu::buffers::GpuRates::drho_seep).
// The water's density gradient (density_gradient.wgsl), read only with
// params.delta_form != DELTA_HYDROSTATIC.
@group(0) @binding(8) var<storage, read> grad_rho: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read_write> drho_out: array<vec2<f32>>;
@group(0) @binding(10) var<storage, read_write> grad_v_out: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> pore_p_out: array<f32>;
// The gate (gpu::util::ParticlePass): with dt = 0 (a step past the clock's target) the pass
// writes nothing, so the rates the leapfrog carries stay.
@group(0) @binding(12) var<uniform> gate: Clock;

// delta-SPH diffusion of one water pair about a linear profile (cpu::density::delta_diffusion):
// the hydrostatic one, or that of the pair's mean renormalised gradient g_mean;
// d = x_i - x_j, grad_i W_ij = f d.
fn delta_diffusion(
    rho_i: f32, rho_j: f32, g_mean: vec2<f32>, d: vec2<f32>, r2: f32, f: f32, p: Params,
) -> f32 {
    var psi = 0.0;
    if p.delta_form != DELTA_HYDROSTATIC {
        psi = rho_i - rho_j - (g_mean.x * d.x + g_mean.y * d.y);
    } else {
        let hydro = p.rho0_w * p.gravity * d.y / (p.c_w * p.c_w);
        psi = rho_i - rho_j + hydro;
    }
    return 2.0 * p.delta_w * p.h * p.c_w * (p.mass_w / rho_j) * psi * f * r2 / (r2 + 0.01 * p.h * p.h);
}

@compute @workgroup_size(WG_SIZE)
fn density_strain_rate(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || gate.dt <= 0.0 {
        return;
    }
    let ki = kind[i];
    if !is_mobile(ki) {
        drho_out[i].x = 0.0;
        grad_v_out[i] = vec4<f32>(0.0);
        pore_p_out[i] = 0.0;
        return;
    }
    let water = ki == KIND_WATER;
    let mass = select(params.mass_s, params.mass_w, water);
    let rho_i = rho[i].x;
    let rho_kin_i = rho[i].y;
    let vui = vel[i];
    let vi = vui.xy;
    let ui = vui.zw;
    let xi = pos[i];
    // The particle's own density gradient, read once (density_gradient.wgsl).
    var grad_rho_i = vec2<f32>(0.0);
    if water && params.delta_form != DELTA_HYDROSTATIC {
        grad_rho_i = grad_rho[i];
    }
    var drho = 0.0;
    var l = vec4<f32>(0.0);
    var pw_sum = 0.0;
    var w_sum = 0.0;
    // The soil's kernel-gradient correction (cpu::density): M and sum_j dv (x) grad W.
    let correct = ki == KIND_SOIL && params.soil_gradient == SOIL_GRADIENT_CORRECTED;
    var m = vec4<f32>(0.0);
    var dvg = vec4<f32>(0.0);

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
            if r2 >= s2 {
                continue;
            }
            let kj = c.z;
            let same = select(is_soil_phase(kj), kj == KIND_WATER, water);
            let wall = select(is_soil_wall(kj), is_boundary(kj), water);
            if same || wall {
                let f = wendland_grad_factor(r2, params);
                let g = d * f;
                let vuj = vel[j];
                var vj = vuj.xy;
                if !water && !same {
                    vj = soil_wall_velocity(kj, xi - d, vi, params);
                }
                let dv = vj - vi;
                // eq. 13 with v_i - v_j = -dv, on the velocities the particles move with (the
                // transport velocity for water; walls do not move).
                var du = dv;
                if water {
                    du = vuj.zw - ui;
                }
                drho = drho - mass * (du.x * g.x + du.y * g.y);
                if same && water && params.delta_w > 0.0 {
                    var g_mean = vec2<f32>(0.0);
                    if params.delta_form != DELTA_HYDROSTATIC {
                        g_mean = 0.5 * (grad_rho_i + grad_rho[j]);
                    }
                    drho = drho + delta_diffusion(rho_i, rho[j].x, g_mean, d, r2, f, params);
                }
                // The soil's volumes from its kinematic density (cpu::density).
                let rj = rho[j];
                var vol = mass / select(rho_i, rj.x, same);
                if !water {
                    vol = mass / select(rho_kin_i, rj.y, same);
                }
                let gv = g * vol;
                if correct {
                    m = m - vec4<f32>(vol * d.x * g.x, vol * d.x * g.y, vol * d.y * g.x, vol * d.y * g.y);
                    dvg = dvg + vec4<f32>(dv.x * g.x, dv.x * g.y, dv.y * g.x, dv.y * g.y);
                }
                l = l + vec4<f32>(dv.x * gv.x, dv.x * gv.y, dv.y * gv.x, dv.y * gv.y);
            } else if !water && kj == KIND_WATER {
                let w = wendland_w(r2, params) * (params.mass_w / rho[j].x);
                pw_sum = pw_sum + w * pressure[j];
                w_sum = w_sum + w;
            }
        }
    }
    var pore = 0.0;
    if !water && w_sum > 0.0 {
        pore = pw_sum / w_sum;
    }
    if correct && gradient_correctable(m) {
        // L M^-1, and eq. 13 on the corrected gradient (cpu::density).
        let inv = gradient_correction(m);
        l = vec4<f32>(
            l.x * inv.x + l.y * inv.z,
            l.x * inv.y + l.y * inv.w,
            l.z * inv.x + l.w * inv.z,
            l.z * inv.y + l.w * inv.w,
        );
        drho = -mass * (dvg.x * inv.x + dvg.y * inv.z + dvg.z * inv.y + dvg.w * inv.w);
    }
    drho_out[i].x = drho;
    grad_v_out[i] = l;
    pore_p_out[i] = pore;
}
