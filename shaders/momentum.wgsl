// Momentum of water (eq. 30) and soil (eq. 29) with the cross-phase sums: one gather per
// particle, the same functions, operations and neighbour order as cpu::momentum::momentum
// (rows cy-1..cy+1, each row's cells contiguous in `cand`, ascending particle index inside
// a cell). Walls mirror the particle they meet, per pair (see src/cpu/momentum.rs):
//   water: P_b = max(P_a + rho_a g (y_a - y_b), 0), tau_b = 0, rho_b = rho_a
//   soil:  sigma_b = (min(sigma_xx,i, -p_apex), min(sigma_yy,i - gamma' (y_i - y_b), -p_apex),
//          sigma_xy,i), rho_b = rho_i; the pore pressure continued hydrostatically into walls.
// acc = the acceleration including gravity; zero for walls, pile and held soil. seep = the
// upward local hydraulic gradient (n_i/k_i) [sum_a V_a (v_a - v_i) W_ia]_y on soil-phase
// particles, for the erosion law; zero for the other kinds. Sediment moves as soil.
// drag_rate = each water and soil-phase particle's total drag rate Lambda (physics::drag);
// with the implicit drag acc leaves the drag out and drag.wgsl adds it.
// The drag reads its velocities from `vel_drag`: `vel` itself, except in the leapfrog's
// evaluation, where it is the half kick's v^{n+1/2} (solver::schedule: the drag then stays
// stable up to twice the explicit limit, as in the predictor-corrector).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pos: array<vec2<f32>>;
// (v, u): the pore velocity, on which the drag acts, and the transport velocity.
@group(0) @binding(2) var<storage, read> vel: array<vec4<f32>>;
// (rho, rho_kin): the density and the kinematic density, from which the soil's porosity.
@group(0) @binding(3) var<storage, read> rho: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> pressure: array<f32>;
@group(0) @binding(5) var<storage, read> stress: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> kind: array<u32>;
@group(0) @binding(7) var<storage, read> start: array<u32>;
// The candidates in cell order (gpu::grid::GpuGrid::cand): position bits, kind, index.
@group(0) @binding(8) var<storage, read> cand: array<vec4<u32>>;
@group(0) @binding(9) var<storage, read> grad_v: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> pore_p: array<f32>;
// [n, v_s.x, v_s.y, f/n_soil] at water particles (solver::transport).
@group(0) @binding(11) var<storage, read> transport: array<vec4<f32>>;
// (v, u) of the velocities the drag acts on (see above).
@group(0) @binding(12) var<storage, read> vel_drag: array<vec4<f32>>;
// The initial positions, by which the surface load finds its rows (physics::load_acceleration).
@group(0) @binding(13) var<storage, read> pos0: array<vec2<f32>>;
// The acceleration: with the implicit drag (params.drag = 1) without the drag, into the
// rates' acc_free, which drag.wgsl reads.
@group(0) @binding(14) var<storage, read_write> acc_out: array<vec2<f32>>;
// (drho, seep): this pass writes seep (.y); drho (.x) is the density pass's.
@group(0) @binding(15) var<storage, read_write> seep_out: array<vec2<f32>>;
// Each water and soil-phase particle's total drag rate Lambda (physics::drag), else 0.
@group(0) @binding(16) var<storage, read_write> drag_rate_out: array<f32>;
// The gate (gpu::util::ParticlePass): with dt = 0 (a step past the clock's target) the pass
// writes nothing, so the rates the leapfrog carries stay.
@group(0) @binding(17) var<uniform> gate: Clock;


// Monaghan artificial viscosity (eq. 28) of a pair: (-alpha c phi + beta phi^2) / rho_bar
// when approaching (v_ij . x_ij < 0), else 0; phi = h v_ij . x_ij / (r^2 + 0.01 h^2)
// (cpu::momentum::artificial_viscosity).
fn artificial_viscosity(
    vr: f32,
    r2: f32,
    rho_bar: f32,
    c: f32,
    alpha: f32,
    beta: f32,
    h: f32,
) -> f32 {
    if vr >= 0.0 {
        return 0.0;
    }
    let phi = h * vr / (r2 + 0.01 * h * h);
    // Fenced: the two products must not share the factor phi.
    let phi_b = fence(phi, params);
    return (-alpha * c * phi + beta * phi_b * phi_b) / rho_bar;
}

// Viscous stress tau = mu eps of water (eqs. 11, 12) in plane strain, as (xx, yy, xy)
// (cpu::momentum::viscous_stress); l = [dvx/dx, dvx/dy, dvy/dx, dvy/dy].
fn viscous_stress(l: vec4<f32>, mu: f32) -> vec3<f32> {
    let div = l.x + l.w;
    return vec3<f32>(
        mu * (2.0 * l.x - 2.0 / 3.0 * div),
        mu * (2.0 * l.w - 2.0 / 3.0 * div),
        mu * (l.y + l.z),
    );
}

fn water_acc(i: u32) -> vec2<f32> {
    let p = params;
    let xi = pos[i];
    let vi = vel[i].xy;
    let vdi = vel_drag[i].xy;
    let rho_i = rho[i].x;
    let p_i = pressure[i];
    let ir2 = 1.0 / (rho_i * rho_i);
    let tau_i = viscous_stress(grad_v[i], p.mu_w);
    var a = vec2<f32>(0.0);
    var drag = vec2<f32>(0.0);
    var rate = 0.0;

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
            if r2 >= s2 {
                continue;
            }
            let kj = c.z;
            if kj == KIND_WATER || is_boundary(kj) {
                let g = d * wendland_grad_factor(r2, p);
                var rho_j: f32;
                var p_j: f32;
                var tau_j: vec3<f32>;
                if kj == KIND_WATER {
                    rho_j = rho[j].x;
                    p_j = pressure[j];
                    tau_j = viscous_stress(grad_v[j], p.mu_w);
                } else {
                    // Mirror: d.y = y_i - y_wall.
                    rho_j = rho_i;
                    p_j = max(p_i + rho_i * p.gravity * d.y, 0.0);
                    tau_j = vec3<f32>(0.0);
                }
                let jr2 = 1.0 / (rho_j * rho_j);
                let dvel = vi - vel[j].xy;
                let pij = artificial_viscosity(
                    dvel.x * d.x + dvel.y * d.y,
                    r2,
                    0.5 * (rho_i + rho_j),
                    p.c_w,
                    p.alpha_w,
                    p.beta_w,
                    p.h,
                );
                let iso = fence(p_i * ir2 + p_j * jr2, params) + pij;
                let txx = tau_i.x * ir2 + tau_j.x * jr2;
                let tyy = tau_i.y * ir2 + tau_j.y * jr2;
                let txy = tau_i.z * ir2 + tau_j.z * jr2;
                a = a + p.mass_w * (fence2(vec2<f32>(txx * g.x + txy * g.y, txy * g.x + tyy * g.y), params) - iso * g);
            } else if is_porous(kj) {
                // eq. 25 with soil particle j's own n/k.
                let rj = rho[j];
                let d_j = drag_coefficient(skeleton_porosity(rj.y, p), p);
                let vol = p.mass_s / rj.y;
                let wd = vol * wendland_w(r2, p) * d_j;
                drag = drag + (vdi - vel_drag[j].xy) * wd;
                rate = rate + wd;
            }
        }
    }
    let sc = drag_scale(transport[i]) / rho_i;
    drag_rate_out[i] = rate * sc;
    if p.drag == DRAG_IMPLICIT {
        return a;
    }
    return a - drag * sc;
}

fn soil_acc(i: u32) -> vec2<f32> {
    let p = params;
    let xi = pos[i];
    let vi = vel[i].xy;
    let vdi = vel_drag[i].xy;
    let rho_i = rho[i].y;
    let n_i = skeleton_porosity(rho[i].y, p);
    let d_i = drag_coefficient(n_i, p);
    let p_i = pressure[i];
    let s_i = stress[i];
    let ir2 = 1.0 / (rho_i * rho_i);
    // Effective stress of i, sigma = -P I + S (eq. 18), as (xx, yy, xy).
    let sig_i = vec3<f32>(s_i.x - p_i, s_i.y - p_i, s_i.z);
    let pbar = pore_p[i];
    let wall_limit = -p.p_apex;
    var a = vec2<f32>(0.0);
    var pore = vec2<f32>(0.0);
    var drag = vec2<f32>(0.0);
    var rate = 0.0;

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
            if r2 >= s2 {
                continue;
            }
            let kj = c.z;
            let g = d * wendland_grad_factor(r2, p);
            if is_soil_phase(kj) || is_soil_wall(kj) {
                var rho_j: f32;
                var sig_j: vec3<f32>;
                if is_soil_phase(kj) {
                    let s = stress[j];
                    let pj = pressure[j];
                    rho_j = rho[j].y;
                    sig_j = vec3<f32>(s.x - pj, s.y - pj, s.z);
                } else {
                    // Mirror with the weight of the soil between, compression only.
                    rho_j = rho_i;
                    sig_j = vec3<f32>(
                        min(sig_i.x, wall_limit),
                        min(sig_i.y - p.soil_weight * d.y, wall_limit),
                        sig_i.z * soil_wall_shear_sign(kj, p),
                    );
                }
                let jr2 = 1.0 / (rho_j * rho_j);
                let dvel = vi - vel[j].xy;
                let pij = artificial_viscosity(
                    dvel.x * d.x + dvel.y * d.y,
                    r2,
                    0.5 * (rho_i + rho_j),
                    p.c_s,
                    p.alpha_s,
                    p.beta_s,
                    p.h,
                );
                let sxx = fence(sig_i.x * ir2 + sig_j.x * jr2, params) - pij;
                let syy = fence(sig_i.y * ir2 + sig_j.y * jr2, params) - pij;
                let sxy = sig_i.z * ir2 + sig_j.z * jr2;
                a = a + p.mass_s * vec2<f32>(sxx * g.x + sxy * g.y, sxy * g.x + syy * g.y);
            }
            if kj == KIND_WATER {
                let vol = p.mass_w / rho[j].x;
                pore = pore + g * (vol * (pressure[j] - pbar));
                // Equal and opposite to the water's drag on its water mass n_a m.
                let t = transport[j];
                let s_a = drag_scale(t) * soil_drag_share(t.x, n_i, p);
                let wd = vol * wendland_w(r2, p) * s_a;
                drag = drag + (vel_drag[j].xy - vdi) * wd;
                rate = rate + wd;
            } else if is_boundary(kj) {
                // The pore pressure continued hydrostatically into the wall.
                pore = pore + g * (p.mass_w * p.gravity * d.y);
            }
        }
    }
    // Darcy: i = d_i (v - v_s) / gamma_w; the drag sum is n (v - v_s) inside the soil.
    seep_out[i].y = drag.y / soil_drag_share(n_i, n_i, p) * (d_i / (p.rho0_w * p.gravity));
    let sc = d_i / rho_i;
    drag_rate_out[i] = rate * sc;
    let buoyancy = pore * (buoyancy_share(n_i, p) / rho_i);
    if p.drag == DRAG_IMPLICIT {
        return a - buoyancy;
    }
    return fence2(a + drag * sc, params) - buoyancy;
}

@compute @workgroup_size(WG_SIZE)
fn momentum(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || gate.dt <= 0.0 {
        return;
    }
    let gvec = vec2<f32>(0.0, -params.gravity);
    let ki = kind[i];
    var a = vec2<f32>(0.0);
    if ki == KIND_WATER {
        a = fence2(water_acc(i), params) + gvec;
    } else if is_soil_phase(ki) {
        // The surface load on the soil's top rows (physics::load_acceleration).
        let load = vec2<f32>(0.0, -load_acceleration(ki, pos0[i], params));
        a = fence2(fence2(soil_acc(i), params) + gvec, params) + load;
    }
    if !is_soil_phase(ki) {
        seep_out[i].y = 0.0;
    }
    if ki != KIND_WATER && !is_soil_phase(ki) {
        drag_rate_out[i] = 0.0;
    }
    acc_out[i] = a;
}
