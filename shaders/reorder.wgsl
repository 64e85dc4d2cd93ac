// The particles put in cell order by phase (cpu::grid::Grid::cell_order stably sorted by
// solver::grid::order_class: solver::grid::phase_cell_order), at the start of every
// REORDER_EVERY-th step after the inflow, as the CPU path puts them in cell order: the
// neighbours of a particle then sit near it in memory, so a gather's reads of them coalesce
// on a hardware GPU, and the water, the soil phase and the walls each fill whole SIMD groups
// (in the soil the pore water shares the cells: mixed, every group would run both phases'
// branches). Three entry points, run after the grid of set k is built:
//   class_flags: per slot of the cell order, 1 for water, 1 for the soil phase; per
//                particle, 1 for an idle slot; their exclusive scans (gpu::scan) are the
//                ranks within each class
//   phase_cell_order: order[s] = the particle that goes to slot s: the water in cell
//                order, the soil phase in cell order, the walls, pile and held soil in
//                cell order, then the idle slots in index order (so the inflow's spare
//                slots stay at the end). Not a reorder step by the GPU's clock (a step
//                past the target): order[s] = s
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
@group(0) @binding(15) var<storage, read_write> water_flag: array<u32>;
@group(0) @binding(16) var<storage, read_write> soil_flag: array<u32>;
@group(0) @binding(17) var<storage, read> water_before: array<u32>;
@group(0) @binding(18) var<storage, read> soil_before: array<u32>;

// solver::grid::order_class: 0 water, 1 the soil phase, 2 walls, pile and held soil, 3 idle
// slots (which are in no cell: `class_flags` gives every slot past the cells' class 3).
fn order_class(k: u32) -> u32 {
    if k == KIND_WATER {
        return 0u;
    }
    if k == KIND_SOIL || k == KIND_SEDIMENT {
        return 1u;
    }
    if k == KIND_IDLE {
        return 3u;
    }
    return 2u;
}

// cpu::CpuSolver::step's test, on the steps the GPU's clock has taken.
fn is_reorder_step(c: Clock) -> bool {
    return c.steps % REORDER_EVERY == 0u && clock_running(c);
}

@compute @workgroup_size(WG_SIZE)
fn class_flags(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if t >= params.n_particles {
        return;
    }
    idle_flag[t] = select(0u, 1u, kind[t] == KIND_IDLE);
    var c = 3u;
    if t < start[params.grid_nx * params.grid_ny] {
        c = order_class(kind[sorted[t]]);
    }
    water_flag[t] = select(0u, 1u, c == 0u);
    soil_flag[t] = select(0u, 1u, c == 1u);
}

@compute @workgroup_size(WG_SIZE)
fn phase_cell_order(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if t >= params.n_particles {
        return;
    }
    if !is_reorder_step(clock) {
        order_out[t] = t;
        return;
    }
    // Slot t of the cell order goes to its class's block, and idle particle t to its own
    // slot after them: every slot is written once.
    let total = start[params.grid_nx * params.grid_ny];
    if t < total {
        let i = sorted[t];
        let c = order_class(kind[i]);
        let w = water_before[t];
        let s = soil_before[t];
        var dst = w;
        if c == 1u {
            dst = water_before[total] + s;
        } else if c == 2u {
            dst = water_before[total] + soil_before[total] + (t - w - s);
        }
        order_out[dst] = i;
    }
    if kind[t] == KIND_IDLE {
        order_out[total + idle_before[t]] = t;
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
