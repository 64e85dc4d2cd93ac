// The particles put in cell order (cpu::grid::Grid::cell_order, then state::State::permute),
// at the start of every REORDER_EVERY-th step after the inflow, as the CPU path does: the
// neighbours of a particle then sit next to it in memory, so a gather's reads of them
// coalesce on a hardware GPU. Three entry points, run after the grid of set k is built:
//   idle_flags:  flag[i] = 1 for an idle slot, whose exclusive scan (gpu::scan) is each idle
//                slot's rank among the idle ones
//   cell_order:  order[s] = the particle that goes to slot s: the grid's `sorted` (cell order,
//                ascending index inside a cell) for the particles in a cell, then the idle
//                ones in index order (so the inflow's spare slots stay at the end). Not a
//                reorder step by the GPU's clock (a step past the target): order[s] = s
//   permute_*:   dst[s] = src[order[s]] for one field of 4, 8 or 16 bytes
// REORDER_EVERY (solver::REORDER_EVERY) is prepended by gpu::reorder.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> clock: Clock;
@group(0) @binding(2) var<storage, read> kind: array<u32>;
@group(0) @binding(3) var<storage, read_write> idle_flag: array<u32>;
// The grid of set k: start[cells] is the number of particles in a cell.
@group(0) @binding(4) var<storage, read> start: array<u32>;
@group(0) @binding(5) var<storage, read> sorted: array<u32>;
// The exclusive scan of idle_flag.
@group(0) @binding(6) var<storage, read> idle_before: array<u32>;
@group(0) @binding(7) var<storage, read_write> order_out: array<u32>;
@group(0) @binding(8) var<storage, read> order: array<u32>;
@group(0) @binding(9) var<storage, read> src1: array<u32>;
@group(0) @binding(10) var<storage, read_write> dst1: array<u32>;
@group(0) @binding(11) var<storage, read> src2: array<vec2<u32>>;
@group(0) @binding(12) var<storage, read_write> dst2: array<vec2<u32>>;
@group(0) @binding(13) var<storage, read> src4: array<vec4<u32>>;
@group(0) @binding(14) var<storage, read_write> dst4: array<vec4<u32>>;

// cpu::CpuSolver::step's test, on the steps the GPU's clock has taken.
fn is_reorder_step(c: Clock) -> bool {
    return c.steps % REORDER_EVERY == 0u && clock_running(c);
}

@compute @workgroup_size(WG_SIZE)
fn idle_flags(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles {
        return;
    }
    idle_flag[i] = select(0u, 1u, kind[i] == KIND_IDLE);
}

@compute @workgroup_size(WG_SIZE)
fn cell_order(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles {
        return;
    }
    if !is_reorder_step(clock) {
        order_out[i] = i;
        return;
    }
    // Slot i of the cell order, and idle particle i's own slot: every slot is written once.
    let total = start[params.grid_nx * params.grid_ny];
    if i < total {
        order_out[i] = sorted[i];
    }
    if kind[i] == KIND_IDLE {
        order_out[total + idle_before[i]] = i;
    }
}

@compute @workgroup_size(WG_SIZE)
fn permute_1(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let s = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if s < params.n_particles {
        dst1[s] = src1[order[s]];
    }
}

@compute @workgroup_size(WG_SIZE)
fn permute_2(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let s = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if s < params.n_particles {
        dst2[s] = src2[order[s]];
    }
}

@compute @workgroup_size(WG_SIZE)
fn permute_4(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let s = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if s < params.n_particles {
        dst4[s] = src4[order[s]];
    }
}
