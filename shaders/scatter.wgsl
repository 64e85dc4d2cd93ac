// Grid pass 3 (cpu::grid::scatter): particle indices in cell order, ascending particle index
// inside each cell, so every gather visits its neighbours in the CPU's order.
//   scatter_atomic: each particle takes a slot of its cell with atomicAdd (any order);
//   scatter_rank:   each slot's particle counts the particles of its cell with a smaller
//                   index (its rank) and writes itself to start + rank. Deterministic.
// Idle particles (cell NO_CELL) take no slot: only the first start[cells] slots are filled.
// `fill` must be zeroed before scatter_atomic.
// scatter_rank also writes each slot's candidate record cand[t] = (bits of x, bits of y,
// kind, particle index): a gather reads its candidates contiguously, one 16-byte load each,
// and goes through the index only for the neighbours inside the support (a third of them).
// u32 bits, not f32, so that no hardware canonicalises them on the way.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> cell_of: array<u32>;
@group(0) @binding(2) var<storage, read> start: array<u32>;
@group(0) @binding(3) var<storage, read_write> fill: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> unsorted_out: array<u32>;
@group(0) @binding(5) var<storage, read> unsorted: array<u32>;
@group(0) @binding(6) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(7) var<storage, read> pos: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read> kind: array<u32>;
@group(0) @binding(9) var<storage, read_write> cand: array<vec4<u32>>;

@compute @workgroup_size(WG_SIZE)
fn scatter_atomic(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles {
        return;
    }
    let c = cell_of[i];
    if c == NO_CELL {
        return;
    }
    let slot = start[c] + atomicAdd(&fill[c], 1u);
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
