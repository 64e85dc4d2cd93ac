//! Neighbour search: a uniform grid of cells as high as the kernel support and CELL_SPLIT
//! times narrower (`solver::grid`), built each stage by a counting sort in three passes that
//! the GPU mirrors one for one (hash/count, scan, scatter). Inside a cell particles are in ascending index order, so every gather visits
//! neighbours in one fixed order on every backend.
//!
//! The CPU then lists each gathering particle's neighbours once per stage (`neighbour_list`),
//! with the kernel's W and F of each pair, and the stage's gathers (density, momentum, drag,
//! filter) walk that list instead of scanning the 3 rows of 2 CELL_SPLIT + 1 cells each: one
//! scan of about 62 candidates (dam break) and one square root per pair per stage instead of
//! one per gather. The list keeps the scan's order, so every sum is the same to the bit.

use crate::physics::{
    is_boundary, is_mobile, is_soil_phase, kernel::wendland_block, Params, KIND_GRID, KIND_IDLE,
    KIND_WATER,
};
use crate::solver::grid::{Census, Grid, Pair, CELL_REACH, CELL_SPLIT, NO_CELL};
use glam::Vec2;
use rayon::prelude::*;

/// Cell coordinates of a position, clamped into the grid.
#[inline]
pub fn cell_coords(x: Vec2, p: &Params) -> (i32, i32) {
    let cx = ((x.x - p.grid_x0) / p.cell_width).floor() as i32;
    let cy = ((x.y - p.grid_y0) / p.cell_height).floor() as i32;
    (
        cx.clamp(0, p.grid_nx as i32 - 1),
        cy.clamp(0, p.grid_ny as i32 - 1),
    )
}

/// Rows of cells a gather visits around cell `cc`, first and last.
#[inline]
pub fn neighbour_rows((_, cy): (i32, i32), p: &Params) -> (i32, i32) {
    (
        (cy - CELL_REACH).max(0),
        (cy + CELL_REACH).min(p.grid_ny as i32 - 1),
    )
}

/// The cells of row `yy` around `cc`: the first and one past the last. They are contiguous,
/// so their particles are `sorted[start[first]..start[past]]`.
#[inline]
pub fn row_cells((cx, _): (i32, i32), yy: i32, p: &Params) -> (usize, usize) {
    let nx = p.grid_nx as i32;
    let row = yy * nx;
    (
        (row + (cx - CELL_SPLIT).max(0)) as usize,
        (row + (cx + CELL_SPLIT).min(nx - 1)) as usize + 1,
    )
}

/// Pass 1 (hash/count): the cell of each particle and the number of particles per cell.
pub fn hash_count(pos: &[Vec2], kind: &[u32], p: &Params, grid: &mut Grid) {
    let cells = (p.grid_nx * p.grid_ny) as usize;
    grid.count.clear();
    grid.count.resize(cells, 0);
    grid.cell_of.resize(pos.len(), 0);
    // The cells in parallel, the counts in one serial sweep (the same counts).
    grid.cell_of
        .par_iter_mut()
        .zip(pos.par_iter().zip(kind.par_iter()))
        .for_each(|(c, (&x, &k))| {
            *c = if k == KIND_IDLE {
                NO_CELL
            } else {
                let (cx, cy) = cell_coords(x, p);
                cy as u32 * p.grid_nx + cx as u32
            };
        });
    for &c in &grid.cell_of {
        if c != NO_CELL {
            grid.count[c as usize] += 1;
        }
    }
}

/// Pass 2 (scan): exclusive prefix sum of the counts.
pub fn exclusive_scan(count: &[u32], start: &mut Vec<u32>) {
    start.clear();
    start.reserve(count.len() + 1);
    let mut acc = 0u32;
    for &c in count {
        start.push(acc);
        acc += c;
    }
    start.push(acc);
}

/// Pass 3 (scatter): particle indices into cell order, ascending index inside a cell.
pub fn scatter(grid: &mut Grid) {
    let mut cursor: Vec<u32> = grid.start[..grid.count.len()].to_vec();
    grid.sorted.resize(grid.cell_of.len(), 0);
    for (i, &c) in grid.cell_of.iter().enumerate() {
        if c == NO_CELL {
            continue;
        }
        let slot = &mut cursor[c as usize];
        grid.sorted[*slot as usize] = i as u32;
        *slot += 1;
    }
}

/// The neighbour list of every particle that gathers (water and soil phase), into the
/// grid's `pairs` (`solver::grid::Pair`); `grid.stride` grows to the largest count.
pub fn neighbour_list(pos: &[Vec2], kind: &[u32], p: &Params, grid: &mut Grid) {
    let n = pos.len();
    if grid.stride == 0 {
        // About pi (support / dx)^2 neighbours on the lattice as placed, with room for
        // compression.
        let expected = std::f32::consts::PI * (p.support / p.dx).powi(2);
        grid.stride = (1.25 * expected) as usize + 8;
    }
    loop {
        let stride = grid.stride;
        grid.pair_count.resize(n, 0);
        grid.pairs.resize(n * stride, Pair::default());
        let (start, sorted) = (&grid.start[..], &grid.sorted[..]);
        let most = grid
            .pairs
            .par_chunks_mut(stride)
            .zip(grid.pair_count.par_iter_mut())
            .enumerate()
            .map(|(i, (slots, count))| {
                if !is_mobile(kind[i]) {
                    *count = 0;
                    return 0;
                }
                // Neighbours wait in a block, whose kernel values are computed together
                // (`wendland_block`), before they go to the list.
                let mut block = Block::default();
                let mut c = 0usize;
                scan((start, sorted), pos[i], pos, p, |j, _, r2| {
                    block.j[block.len] = j as u32;
                    block.r2[block.len] = r2;
                    block.len += 1;
                    if block.len == BLOCK {
                        block.flush(slots, c, p);
                        c += BLOCK;
                    }
                });
                let rest = block.len;
                block.flush(slots, c, p);
                c += rest;
                *count = c as u32;
                c
            })
            .max()
            .unwrap_or(0);
        if most <= stride {
            return;
        }
        grid.stride = most + most / 4;
    }
}

/// Neighbours per block of kernel evaluations.
const BLOCK: usize = 32;

/// Neighbours found by the scan whose kernel values are still to be computed.
struct Block {
    j: [u32; BLOCK],
    r2: [f32; BLOCK],
    len: usize,
}

impl Default for Block {
    fn default() -> Block {
        Block {
            j: [0; BLOCK],
            r2: [0.0; BLOCK],
            len: 0,
        }
    }
}

impl Block {
    /// The block's neighbours with their W and F into `slots[c..]` (those that fit), and
    /// the block emptied.
    #[inline]
    fn flush(&mut self, slots: &mut [Pair], c: usize, p: &Params) {
        let (mut w, mut f) = ([0.0; BLOCK], [0.0; BLOCK]);
        wendland_block(&self.r2, &mut w, &mut f, p);
        let room = slots.len().saturating_sub(c).min(self.len);
        for k in 0..room {
            slots[c + k] = Pair {
                j: self.j[k],
                w: w[k],
                f: f[k],
            };
        }
        self.len = 0;
    }
}

/// Call `f(j, x_i - x_j, r^2)` for every particle j within the kernel support of `xi`
/// (including i itself), visiting the cells around it row by row in cell order; `cells`
/// are the grid's (`start`, `sorted`).
#[inline]
fn scan(
    (start, sorted): (&[u32], &[u32]),
    xi: Vec2,
    pos: &[Vec2],
    p: &Params,
    mut f: impl FnMut(usize, Vec2, f32),
) {
    let cc = cell_coords(xi, p);
    let s2 = p.support * p.support;
    let (y0, y1) = neighbour_rows(cc, p);
    for yy in y0..=y1 {
        let (first, past) = row_cells(cc, yy, p);
        for &j in &sorted[start[first] as usize..start[past] as usize] {
            let j = j as usize;
            let d = xi - pos[j];
            let r2 = d.dot(d);
            if r2 < s2 {
                f(j, d, r2);
            }
        }
    }
}

impl Grid {
    /// The three passes of the cells and the neighbour list (`neighbour_list`).
    pub fn build(&mut self, pos: &[Vec2], kind: &[u32], p: &Params) {
        self.build_cells(pos, kind, p);
        neighbour_list(pos, kind, p, self);
    }

    /// The three passes of the cells only (no neighbour list).
    pub fn build_cells(&mut self, pos: &[Vec2], kind: &[u32], p: &Params) {
        hash_count(pos, kind, p, self);
        let mut start = std::mem::take(&mut self.start);
        exclusive_scan(&self.count, &mut start);
        self.start = start;
        scatter(self);
    }

    /// Every particle in cell order, the idle ones last in index order (so that the
    /// inflow's spare slots at the end of the arrays stay where they are).
    pub fn cell_order(&self) -> Vec<u32> {
        let total = *self.start.last().unwrap_or(&0) as usize;
        let mut order = self.sorted[..total].to_vec();
        order.extend(
            (0..self.cell_of.len() as u32).filter(|&i| self.cell_of[i as usize] == NO_CELL),
        );
        order
    }

    /// The neighbour counts of the state this grid and its list were built on
    /// (`solver::grid::Census`), for the cost model.
    pub fn census(&self, pos: &[Vec2], kind: &[u32], p: &Params) -> Census {
        let class = |k: u32| match k {
            KIND_WATER => 0,
            KIND_GRID => 3,
            k if is_soil_phase(k) => 1,
            k if is_boundary(k) => 2,
            _ => 3,
        };
        let mut c = Census {
            particles: pos.len(),
            cells: self.count.len(),
            ..Default::default()
        };
        let (mut own, mut rows, mut cand) = (0u64, 0u64, 0u64);
        let mut nb = [[0u64; 4]; 2];
        for i in 0..pos.len() {
            if self.cell_of[i] == NO_CELL {
                continue;
            }
            c.in_cells += 1;
            own += self.count[self.cell_of[i] as usize] as u64;
            if !is_mobile(kind[i]) {
                continue;
            }
            let g = usize::from(kind[i] != KIND_WATER);
            if g == 0 {
                c.water += 1
            } else {
                c.soil += 1
            }
            let cc = cell_coords(pos[i], p);
            let (y0, y1) = neighbour_rows(cc, p);
            for yy in y0..=y1 {
                let (first, past) = row_cells(cc, yy, p);
                rows += 1;
                cand += (self.start[past] - self.start[first]) as u64;
            }
            self.for_each_pair(i, pos, |j, _, _, _, _| nb[g][class(kind[j])] += 1);
        }
        let per = |x: u64, n: usize| if n > 0 { x as f64 / n as f64 } else { 0.0 };
        let gathering = c.water + c.soil;
        c.own_cell = per(own, c.in_cells);
        (c.rows, c.candidates) = (per(rows, gathering), per(cand, gathering));
        for (g, n) in [c.water, c.soil].into_iter().enumerate() {
            c.neighbours[g] = nb[g].map(|x| per(x, n));
        }
        c
    }

    /// Call `f(j, x_i - x_j, r^2)` for every particle j within the kernel support of `xi`
    /// (including i itself), visiting the cells around it row by row in cell order.
    #[inline]
    pub fn for_each_neighbour(
        &self,
        xi: Vec2,
        pos: &[Vec2],
        p: &Params,
        f: impl FnMut(usize, Vec2, f32),
    ) {
        scan((&self.start, &self.sorted), xi, pos, p, f);
    }

    /// Call `f(j, x_i - x_j, r^2, W, F)` for every neighbour j of particle `i` (a water or
    /// soil-phase particle) from the list `build` made on the positions `pos`: the same
    /// neighbours in the same order as `for_each_neighbour`.
    #[inline]
    pub fn for_each_pair(
        &self,
        i: usize,
        pos: &[Vec2],
        mut f: impl FnMut(usize, Vec2, f32, f32, f32),
    ) {
        let xi = pos[i];
        let list = &self.pairs[i * self.stride..][..self.pair_count[i] as usize];
        for q in list {
            let j = q.j as usize;
            let d = xi - pos[j];
            f(j, d, d.dot(d), q.w, q.f);
        }
    }
}
