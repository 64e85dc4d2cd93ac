// Grid pass 3 (cpu::grid::scatter): particle indices in cell order, ascending particle index
// inside each cell, so every gather visits its neighbours in the CPU's order.
//   scatter_atomic: the scan's last add (gpu::scan, level 0: start = the block-local scan
//                   plus its block's scanned sum) folded in, one invocation per cell; and
//                   each particle takes a slot of its cell by counting its cell's `count`
//                   down with atomicSub (any order), which leaves `count` zero for the next
//                   build: neither buffer needs a clear, and the scan one dispatch fewer.
//   scatter_rank:   each slot's particle counts the particles of its cell with a smaller
//                   index (its rank) and writes itself to start + rank. Deterministic.
// Idle particles (cell NO_CELL) take no slot: only the first start[cells] slots are filled.
// scatter_rank also writes each slot's candidate record cand[t] = (bits of x, bits of y,
// kind, particle index): a gather reads its candidates contiguously, one 16-byte load each,
// and goes through the index only for the neighbours inside the support (a third of them).
// u32 bits, not f32, so that no hardware canonicalises them on the way.
// SCAN_BLOCK (the scan's block length, gpu::shader::WG_SCAN) is prepended by gpu::grid.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> cell_of: array<u32>;
@group(0) @binding(2) var<storage, read> start: array<u32>;
@group(0) @binding(3) var<storage, read_write> count: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> unsorted_out: array<u32>;
@group(0) @binding(5) var<storage, read> unsorted: array<u32>;
@group(0) @binding(6) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(7) var<storage, read> pos: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read> kind: array<u32>;
@group(0) @binding(9) var<storage, read_write> cand: array<vec4<u32>>;
// scatter_atomic: the same buffer as `start`, written; the block-local exclusive scan of
// the counts (cells + 1 entries) and the exclusive scan of its block sums.
@group(0) @binding(10) var<storage, read_write> start_out: array<u32>;
@group(0) @binding(11) var<storage, read> local_start: array<u32>;
@group(0) @binding(12) var<storage, read> block_start: array<u32>;

// start[c] (cpu::grid::exclusive_scan) from the scan's two outputs.
fn full_start(c: u32) -> u32 {
    return local_start[c] + block_start[c / SCAN_BLOCK];
}

@compute @workgroup_size(WG_SIZE)
fn scatter_atomic(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i <= params.grid_nx * params.grid_ny {
        start_out[i] = full_start(i);
    }
    if i >= params.n_particles {
        return;
    }
    let c = cell_of[i];
    if c == NO_CELL {
        return;
    }
    let slot = full_start(c) + atomicSub(&count[c], 1u) - 1u;
    unsorted_out[slot] = i;
}

@compute @workgroup_size(WG_SIZE)
fn scatter_rank(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let s = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if s >= start[params.grid_nx * params.grid_ny] {
        return;
    }
    let i = unsorted[s];
    let c = cell_of[i];
    let a = start[c];
    let b = start[c + 1u];
    var rank = 0u;
    for (var t = a; t < b; t = t + 1u) {
        if unsorted[t] < i {
            rank = rank + 1u;
        }
    }
    sorted[a + rank] = i;
    let x = pos[i];
    cand[a + rank] = vec4<u32>(bitcast<u32>(x.x), bitcast<u32>(x.y), kind[i], i);
}
