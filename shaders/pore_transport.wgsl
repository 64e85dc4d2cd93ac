// The water's transport at the positions of the evaluation, the same computation and
// neighbour order as cpu::pore_transport::pore_transport (the first pass of every evaluation
// after the grid; docs/model.md "δ-SPH and the pore water" says why):
//   transport = [n, v_s.x, v_s.y, f/n_soil] at a water particle (solver::transport), the
//               free [1, 0, 0, 1] at every other kind;
//   vel.zw    = u = v_s + n (v - v_s) of a water particle, which density.wgsl's continuity
//               reads.
// Only porous neighbours' vel.xy are read and only water particles' vel.zw written: no
// invocation reads a value another writes.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pos: array<vec2<f32>>;
// (rho, rho_kin) (state::State::rho_kin).
@group(0) @binding(2) var<storage, read> rho: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> kind: array<u32>;
@group(0) @binding(4) var<storage, read> start: array<u32>;
// The candidates in cell order (gpu::grid::GpuGrid::cand): position bits, kind, index.
@group(0) @binding(5) var<storage, read> cand: array<vec4<u32>>;
// (v, u): the velocity and the transport velocity; u of the water written.
@group(0) @binding(6) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> transport_out: array<vec4<f32>>;
// The gate (gpu::util::ParticlePass): with dt = 0 the pass writes nothing.
@group(0) @binding(8) var<uniform> gate: Clock;

@compute @workgroup_size(WG_SIZE)
fn pore_transport(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || gate.dt <= 0.0 {
        return;
    }
    if kind[i] != KIND_WATER {
        transport_out[i] = FREE;
        return;
    }
    let xi = pos[i];
    var soil_cover = 0.0;
    var soil_vel = vec2<f32>(0.0);
    var soil_solid = 0.0;
    var water_cover = 0.0;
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
            if r2 >= s2 {
                continue;
            }
            let kj = c.z;
            let j = c.w;
            if kj == KIND_WATER {
                water_cover = water_cover + wendland_w(r2, params) * (params.mass_w / rho[j].x);
            } else if is_porous(kj) {
                let w = wendland_w(r2, params) * (params.dx * params.dx);
                soil_cover = soil_cover + w;
                soil_vel = soil_vel + vel[j].xy * w;
                soil_solid = soil_solid + w * (1.0 - skeleton_porosity(rho[j].y, params));
            }
        }
    }
    let t = water_transport(soil_cover, soil_vel, soil_solid, water_cover);
    transport_out[i] = t;
    let u = transport_velocity(vel[i].xy, t);
    vel[i].z = u.x;
    vel[i].w = u.y;
}
