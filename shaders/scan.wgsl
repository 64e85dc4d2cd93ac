// Grid pass 2 (cpu::grid::exclusive_scan): exclusive prefix sum of any length, in levels.
// Level k scans blocks of WG_SIZE elements of `src` into `dst` (exclusive inside the block)
// and writes each block's total to `sums`; the sums are scanned by level k + 1 the same way,
// then `scan_add` adds the scanned block sums back, top level down. Elements of `src` at or
// past `n_src` read as 0, so scanning the cell counts over cells + 1 elements appends the
// total (start has cells + 1 entries). Integers only: exact on every adapter. The grid's scan
// leaves level 0's add to scatter_atomic (gpu::scan::Scan::plan_leaving_last_add).

struct ScanLevel {
    // valid elements of src
    n_src: u32,
    // elements of dst to write
    n: u32,
    // blocks of this level = elements of sums
    n_blocks: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> level: ScanLevel;
@group(0) @binding(1) var<storage, read> src: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;
@group(0) @binding(3) var<storage, read_write> sums: array<u32>;

var<workgroup> tmp: array<u32, WG_SIZE>;

@compute @workgroup_size(WG_SIZE)
fn scan_blocks(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let b = folded_workgroup(wid, nwg);
    let i = b * WG_SIZE + lid;
    var v = 0u;
    if i < level.n_src {
        v = src[i];
    }
    tmp[lid] = v;
    workgroupBarrier();
    // Hillis-Steele inclusive scan in workgroup memory.
    for (var off = 1u; off < WG_SIZE; off = off << 1u) {
        var t = 0u;
        if lid >= off {
            t = tmp[lid - off];
        }
        workgroupBarrier();
        tmp[lid] = tmp[lid] + t;
        workgroupBarrier();
    }
    if i < level.n {
        dst[i] = tmp[lid] - v;
    }
    if lid == WG_SIZE - 1u && b < level.n_blocks {
        sums[b] = tmp[lid];
    }
}

// dst[i] += src[block of i]: src is the exclusive scan of this level's block sums.
@compute @workgroup_size(WG_SIZE)
fn scan_add(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let b = folded_workgroup(wid, nwg);
    let i = b * WG_SIZE + lid;
    if i < level.n {
        dst[i] = dst[i] + src[b];
    }
}
