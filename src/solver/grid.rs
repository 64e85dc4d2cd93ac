//! The neighbour grid's layout, shared by both grids (`cpu::grid` and `gpu::grid`): the
//! cells' reach and width as fractions of the kernel support, the grid of a case
//! (`GridSpec`), and the arrays of the counting sort; and the CPU's per-stage neighbour list
//! (`cpu::grid::Grid::build`), which the GPU path does not keep (its gathers scan the cells).

/// Rows of cells a gather visits above and below its own; cells are as high as the kernel
/// support. Measured on kodaka2001 (2 threads, when the gathers scanned the cells): reach 1 (3
/// rows of support-high cells) 9.3e5 particle-steps/s, reach 2 (5 x 5 half-support cells, 30%
/// fewer candidates) 8.7e5: the extra rows cost more than the rejected candidates.
pub const CELL_REACH: i32 = 1;

/// Cells per kernel support along x: a gather visits 2 CELL_SPLIT + 1 contiguous cells in each
/// of its rows, a strip 2 + 1/CELL_SPLIT supports wide instead of 3, so 7/9 of the candidates
/// with the same three rows. Measured against 1 (`scripts/paired_bench.sh`, 2026-12-25,
/// docs/performance.md "Narrower cells"): the CPU grid pass 0.76-0.90 x the time and the
/// rate 1.04-1.18 x on the dam break and the flagship, lavapipe's 1.10 x; split 2 no gain.
pub const CELL_SPLIT: i32 = 3;

/// The uniform grid covering the tank and its boundary layers: cells as high as the kernel
/// support and `CELL_SPLIT` times narrower (`GridSpec::for_case` in `case::derive`), the
/// origin and the cells per axis of `Params`.
#[derive(Debug, Clone, Copy)]
pub struct GridSpec {
    pub x0: f32,
    pub y0: f32,
    pub cell_height: f32,
    pub cell_width: f32,
    pub nx: u32,
    pub ny: u32,
}

/// `cell_of` of an idle particle: in no cell, so no gather sees it.
pub const NO_CELL: u32 = u32::MAX;

/// The GPU reorder's phase classes (`gpu::reorder`, `order_class` in shaders/reorder.wgsl): 0
/// water, 1 the soil phase (soil, sediment), 2 walls, pile and held soil, 3 idle slots.
pub fn order_class(kind: u32) -> u32 {
    use crate::physics::{KIND_IDLE, KIND_SEDIMENT, KIND_SOIL, KIND_WATER};
    match kind {
        KIND_WATER => 0,
        KIND_SOIL | KIND_SEDIMENT => 1,
        KIND_IDLE => 3,
        _ => 2,
    }
}

/// The GPU path's particle order (`gpu::reorder`, `phase_cell_order` in
/// shaders/reorder.wgsl): a cell order (`cpu::grid::Grid::cell_order`: the particles in
/// cells, ascending index inside a cell, then the idle slots in index order) stably sorted
/// by `order_class`.
pub fn phase_cell_order(cell_order: &[u32], kind: &[u32]) -> Vec<u32> {
    let mut order = cell_order.to_vec();
    order.sort_by_key(|&i| order_class(kind[i as usize]));
    order
}

#[derive(Debug, Clone, Default)]
pub struct Grid {
    /// Linear cell index of every particle (`NO_CELL` for idle ones).
    pub cell_of: Vec<u32>,
    /// Particles per cell.
    pub count: Vec<u32>,
    /// Exclusive prefix sum of `count`, with the total appended (len = cells + 1).
    pub start: Vec<u32>,
    /// Particle indices in cell order; only the first `start[cells]` entries (the particles
    /// in a cell) are meaningful.
    pub sorted: Vec<u32>,
    /// CPU only: slots per particle in `pairs` (grown when a particle has more neighbours).
    pub stride: usize,
    /// CPU only: neighbours of each particle in `pairs` (0 for particles that gather
    /// nothing: walls, held soil, idle slots).
    pub pair_count: Vec<u32>,
    /// CPU only: the neighbours of particle i in `pairs[i * stride..][..pair_count[i]]`, in
    /// the order of the cell scan, so a gather over the list sums in the same order.
    pub pairs: Vec<Pair>,
}

/// One neighbour j of a particle within the kernel support, with the kernel's W and its
/// gradient factor F at their distance (`physics::kernel`), computed once per stage for
/// every gather of the stage. One record per pair: measured faster than three arrays.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pair {
    pub j: u32,
    pub w: f32,
    pub f: f32,
}

/// Neighbour counts of a state, the input of the cost model (`bench::cost`): what the
/// gathers see on average per gathering particle, split as the shaders branch.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Census {
    /// Particles (idle slots included), those in a cell, and the gathering ones: water, soil
    /// phase.
    pub particles: usize,
    pub in_cells: usize,
    pub water: usize,
    pub soil: usize,
    /// Cells of the grid.
    pub cells: usize,
    /// Mean particles in a particle's own cell (over the particles in a cell).
    pub own_cell: f64,
    /// Mean cell rows and candidates (particles in the scanned cells, itself included) per
    /// gathering particle.
    pub rows: f64,
    pub candidates: f64,
    /// Mean neighbours within the support (itself included) of a [water, soil-phase]
    /// particle by the neighbour's class: [water, soil phase, wall or pile, held soil].
    pub neighbours: [[f64; 4]; 2],
}
