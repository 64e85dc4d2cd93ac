// Inflow and outflow (cpu::inflow), at the start of every step on y^n, before the grid:
//   outflow_level (n particles)    water inside the outflow box becomes idle (removed);
//                                  the highest water particle over the inflow columns
//                                  (atomicMax on the bits of a non-negative f32)
//   spawn_decide  (1 invocation)   a new row is due when that surface is a dx or more below
//                                  min(level0 + rate t, max); it takes the next spare slots
//   spawn_write   (inflow_cols)    the row: dx apart, one dx above the highest water
//                                  particle, at rest, at the water's rest density
// Spare slots are taken in index order and never reused, so the same slot enters on every
// backend. Nothing happens in a step the clock will not take (clock_running).

struct InflowState {
    top_bits: atomic<u32>,
    removed: atomic<u32>,
    next_free: u32,
    spawned: u32,
    row_first: u32,
    row_count: u32,
    row_y_bits: u32,
    exhausted: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> clock: Clock;
@group(0) @binding(2) var<storage, read_write> flow: InflowState;
@group(0) @binding(3) var<storage, read_write> kind: array<u32>;
@group(0) @binding(4) var<storage, read_write> pos: array<vec2<f32>>;
// (v, u): velocity and transport velocity.
@group(0) @binding(5) var<storage, read_write> vel: array<vec4<f32>>;
// (rho, rho_kin).
@group(0) @binding(6) var<storage, read_write> rho: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read_write> pressure: array<f32>;
@group(0) @binding(8) var<storage, read_write> stress: array<vec4<f32>>;

fn in_outflow(x: vec2<f32>) -> bool {
    return x.x >= params.outflow_x0 && x.x < params.outflow_x1 && x.y >= params.outflow_y0
        && x.y < params.outflow_y1;
}

fn over_inflow(x: vec2<f32>) -> bool {
    return x.x >= params.inflow_x0
        && x.x < params.inflow_x0 + f32(params.inflow_cols) * params.dx;
}

@compute @workgroup_size(WG_SIZE)
fn outflow_level(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || kind[i] != KIND_WATER || !clock_running(clock) {
        return;
    }
    let x = pos[i];
    if in_outflow(x) {
        kind[i] = KIND_IDLE;
        atomicAdd(&flow.removed, 1u);
    } else if over_inflow(x) {
        atomicMax(&flow.top_bits, bitcast<u32>(max(x.y, 0.0)));
    }
}

@compute @workgroup_size(1)
fn spawn_decide() {
    let top = bitcast<f32>(atomicLoad(&flow.top_bits));
    atomicStore(&flow.top_bits, 0u);
    flow.row_count = 0u;
    if params.inflow_cols == 0u || !clock_running(clock) {
        return;
    }
    let t = clock.t_hi + clock.t_lo;
    let goal = min(params.inflow_level0 + params.inflow_rate * t, params.inflow_max);
    if top + params.dx <= goal {
        if flow.next_free + params.inflow_cols <= params.n_particles {
            flow.row_first = flow.next_free;
            flow.row_count = params.inflow_cols;
            flow.row_y_bits = bitcast<u32>(top + params.dx);
            flow.next_free = flow.next_free + params.inflow_cols;
            flow.spawned = flow.spawned + params.inflow_cols;
        } else {
            flow.exhausted = 1u;
        }
    }
}

@compute @workgroup_size(WG_SIZE)
fn spawn_write(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if c >= flow.row_count {
        return;
    }
    let i = flow.row_first + c;
    pos[i] = vec2<f32>(
        params.inflow_x0 + (f32(c) + 0.5) * params.dx,
        bitcast<f32>(flow.row_y_bits),
    );
    vel[i] = vec4<f32>(0.0);
    rho[i] = vec2<f32>(params.rho0_w);
    pressure[i] = 0.0;
    stress[i] = vec4<f32>(0.0);
    kind[i] = KIND_WATER;
}
