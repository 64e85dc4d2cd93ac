// Grid pass 1 (cpu::grid::count_cells): the cell of every particle and the number of
// particles per cell; idle particles are in no cell (NO_CELL). `count` must be zero before
// the dispatch: scatter_atomic counts it back down to zero (created zeroed).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pos: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> cell_of: array<u32>;
@group(0) @binding(3) var<storage, read_write> count: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> kind: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn hash_count(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles {
        return;
    }
    if kind[i] == KIND_IDLE {
        cell_of[i] = NO_CELL;
        return;
    }
    let cc = cell_coords(pos[i], params);
    let c = u32(cc.y) * params.grid_nx + u32(cc.x);
    cell_of[i] = c;
    atomicAdd(&count[c], 1u);
}
