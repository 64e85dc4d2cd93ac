//! The GPU path's cost model (`bench --passes`, docs/performance.md "Cost model"): bytes
//! read and written per particle-step by each pass, from the shaders' bindings (what each
//! entry point loads per particle, per cell row, per candidate and per neighbour of each
//! kind, as naga lowers the loads: a whole vec4 for `v[j].xy`) and the neighbour counts of
//! the bench's state (`solver::grid::Census`); the dispatches and clears per step from the
//! step schedule (`gpu::solver`); and the rate those bytes allow on a GPU of a given
//! memory bandwidth.
//!
//! Two bounds: `streamed` counts every load as memory traffic (no reuse between
//! invocations: each candidate and neighbour read goes to memory), `cached` only each
//! particle's own reads and writes (every neighbour read hits the cache). Cell-ordered
//! particles on a hardware GPU sit between the two, near `cached` while neighbours stay
//! close in memory.

use crate::physics::{Params, DELTA_RENORMALISED_IN_SOIL};
use crate::solver::flow;
use crate::solver::grid::Census;
use crate::solver::{leapfrog, passes, renormalised_delta, staggered};
use serde::Serialize;

/// One pass of a step in the model.
#[derive(Debug, Clone, Serialize)]
pub struct PassCost {
    /// `solver::PASSES` name.
    pub pass: String,
    pub calls_per_step: u32,
    /// GPU dispatches and buffer clears per step.
    pub dispatches_per_step: u32,
    pub clears_per_step: u32,
    /// Bytes per particle-step (over all particles, idle slots included), both bounds.
    pub streamed_bytes: f64,
    pub cached_bytes: f64,
}

/// The reorder into cell order (`gpu::reorder`), every `solver::REORDER_EVERY` steps: its
/// own grid build, the class flags and their three scans, the order, 13 permutes and 8
/// copies back.
#[derive(Debug, Clone, Serialize)]
pub struct ReorderCost {
    pub every_steps: u64,
    pub dispatches_per_reorder: u32,
    pub clears_per_reorder: u32,
    pub copies_per_reorder: u32,
    /// Bytes per particle and reorder, and per particle-step amortised over `every_steps`
    /// (a streaming pass: both bounds alike; in the step's totals).
    pub bytes_per_reorder: f64,
    pub bytes_per_particle_step: f64,
}

/// The model of a case at one resolution.
#[derive(Debug, Clone, Serialize)]
pub struct Cost {
    pub census: Census,
    pub passes: Vec<PassCost>,
    pub reorder: ReorderCost,
    /// Totals per step (the inflow's dispatches included when it is active; the reorder's
    /// bytes amortised, its dispatches not: fewer than one per step).
    pub dispatches_per_step: u32,
    pub clears_per_step: u32,
    pub streamed_bytes: f64,
    pub cached_bytes: f64,
    /// Projected particle-steps/s at `PROJECT_PARTICLES` on a GPU of `PROJECT_BANDWIDTH`,
    /// with `PROJECT_DISPATCH_S` per dispatch or clear: [streamed, cached].
    pub projected: [f64; 2],
}

/// The projection's GPU: 3 TB/s of memory bandwidth (an H100's copy rate), 10^6 particles,
/// 4 us per dispatch or clear (a barrier between dependent dispatches in one command buffer).
pub const PROJECT_BANDWIDTH: f64 = 3.0e12;
pub const PROJECT_PARTICLES: f64 = 1.0e6;
pub const PROJECT_DISPATCH_S: f64 = 4.0e-6;

/// Bytes per neighbour of a [water, soil-phase] particle by the neighbour's class [water,
/// soil phase, wall or pile, held soil] (shaders/*.wgsl; the kind comes with the candidate).
const DENSITY_NB: [[f64; 4]; 2] = [[24.0, 0.0, 24.0, 0.0], [8.0, 24.0, 24.0, 24.0]];
/// A water particle's transport: a water neighbour's rho, a porous one's v and rho_kin.
const TRANSPORT_NB: [f64; 4] = [4.0, 20.0, 0.0, 20.0];
const MOMENTUM_NB: [[f64; 4]; 2] = [[40.0, 24.0, 16.0, 24.0], [40.0, 40.0, 16.0, 16.0]];
const DRAG_NB: [[f64; 4]; 2] = [[0.0, 32.0, 0.0, 32.0], [48.0, 0.0, 0.0, 0.0]];
/// Per cell row (two `start` reads) and per candidate (its record `cand[t]`: position bits,
/// kind, index; `gpu::grid::GpuGrid::cand`).
const ROW_B: f64 = 8.0;
const CANDIDATE_B: f64 = 16.0;
/// Per particle and reorder after its grid build (shaders/reorder.wgsl): the class flags
/// (kind, sorted, the slot's kind, three flags written: 24), their three scans (about 16
/// each), the order (sorted, kind, three ranks, order written: 28), the permutes (the
/// order's 4 plus the field read and written: set fields of 8, 16, 8, 4, 16 bytes; shared
/// ones of 4, 8, 4, 16, 8, 8, 16, 16) and the shared ones' copies back.
const REORDER_B: f64 =
    24.0 + 3.0 * 16.0 + 28.0 + (5.0 * 4.0 + 2.0 * 52.0) + (8.0 * 4.0 + 2.0 * 80.0) + 2.0 * 80.0;

/// Levels of the grid's multi-level scan of cells + 1 entries (256 per workgroup).
fn scan_levels(cells: usize) -> u32 {
    let mut n = cells + 1;
    let mut levels = 1;
    while n.div_ceil(256) > 1 {
        n = n.div_ceil(256);
        levels += 1;
    }
    levels
}

/// The cost model of the case `p` with the neighbour counts `c`.
pub fn model(c: &Census, p: &Params) -> Cost {
    let n = c.particles.max(1) as f64;
    let (nw, ns) = (c.water as f64, c.soil as f64);
    let (nm, nc) = (nw + ns, c.in_cells as f64);
    let other = n - nm;
    // The neighbour loop of a gather: rows and candidates, then the branch bytes.
    let scan = nm * (c.rows * ROW_B + c.candidates * CANDIDATE_B);
    let nb = |t: &[[f64; 4]; 2]| -> f64 {
        (0..2)
            .map(|g| {
                let count = if g == 0 { nw } else { ns };
                count * (0..4).map(|k| c.neighbours[g][k] * t[g][k]).sum::<f64>()
            })
            .sum()
    };
    let lf = leapfrog(p);
    let levels = scan_levels(c.cells);
    let cells = c.cells as f64;
    // [own reads + writes, neighbour reads] of one call, all particles; dispatches, clears.
    let call = |pass: &str| -> ([f64; 2], u32, u32) {
        match pass {
            // hash_count, scan_blocks per level (+ scan_add per level above the second: level
            // 0's add is folded into scatter_atomic), scatter_atomic (its cell's start from
            // the scan's two outputs, the count counted down; per cell start written),
            // scatter_rank (which reads its own cell, and its position and kind for the 16-B
            // candidate record it writes). No clears: `count` is zero between builds.
            "grid" => {
                let own = n * 8.0
                    + nc * (8.0 + 8.0)
                    + n * 4.0
                    + nc * (4.0 + 4.0 + 8.0 + 4.0)
                    + nc * (16.0 + 4.0 * c.own_cell + 4.0 + 12.0 + 16.0)
                    + cells * (8.0 + 8.0 + 12.0);
                ([own, 0.0], 3 + levels + levels.saturating_sub(2), 0)
            }
            // Water only (the others write the free transport): pos, kind, v; the transport
            // and u written; a neighbour's rho or (porous) v and rho_kin.
            "pore_transport" => {
                let rows = nw * (c.rows * ROW_B + c.candidates * CANDIDATE_B);
                let nbs: f64 = (0..4).map(|k| c.neighbours[0][k] * TRANSPORT_NB[k]).sum();
                ([nw * 52.0 + (n - nw) * 20.0, rows + nw * nbs], 1, 0)
            }
            // Water only (the others write their zero): pos, rho, kind (and its transport's n
            // with "renormalised_in_soil"); a water neighbour's rho; the gradient written.
            "density_gradient" => {
                let rows = nw * (c.rows * ROW_B + c.candidates * CANDIDATE_B);
                (
                    [
                        nw * if p.delta_form == DELTA_RENORMALISED_IN_SOIL {
                            44.0
                        } else {
                            28.0
                        } + (n - nw) * 12.0,
                        rows + nw * c.neighbours[0][0] * 8.0,
                    ],
                    1,
                    0,
                )
            }
            // 36 B own, 24 B written per mobile particle; kind and the writes otherwise; with
            // the renormalised delta-SPH a water pair also reads both gradients.
            "density_strain_rate" => {
                let (own_g, nb_g) = if renormalised_delta(p) {
                    (nw * 8.0, nw * c.neighbours[0][0] * 8.0)
                } else {
                    (0.0, 0.0)
                };
                let own = nm * 60.0 + other * 28.0 + own_g;
                ([own, scan + nb(&DENSITY_NB) + nb_g], 1, 0)
            }
            "stress_rate" => ([ns * 36.0 + (n - ns) * 4.0 + n * 16.0, 0.0], 1, 0),
            // The leapfrog's evaluation binds the half kick's velocities apart (+16 B; the
            // staggered leapfrog's momentum reads its own).
            "momentum" => {
                let extra = if lf && !staggered(p) { 16.0 } else { 0.0 };
                // A soil particle also reads its pos0 (the surface load's rows): 8 B.
                let own = nw * (68.0 + extra) + ns * (64.0 + extra) + other * 4.0 + n * 16.0;
                ([own, scan + nb(&MOMENTUM_NB)], 1, 0)
            }
            // Every particle reads 16 B, writes 8; one with a drag rate its own fields.
            "drag" => (
                [n * 24.0 + nw * 44.0 + ns * 28.0, scan + nb(&DRAG_NB)],
                1,
                0,
            ),
            // max_speed_accel (28 B per mobile particle), time_step (which zeroes the maxima).
            "time_step" => ([nm * 28.0, 0.0], 2, 0),
            // A mobile particle also reads and writes its 16-B compensation residual (the
            // predictor writes none: 16 B counted too many there).
            "integrate" => ([nm * 184.0 + other * 108.0, 0.0], 1, 0),
            _ => ([0.0; 2], 0, 0),
        }
    };
    let mut out = Vec::new();
    for (pass, calls) in passes(p) {
        let ([own, gather], d, k) = call(pass);
        let f = calls as f64 / n;
        out.push(PassCost {
            pass: pass.into(),
            calls_per_step: calls,
            dispatches_per_step: calls * d,
            clears_per_step: calls * k,
            streamed_bytes: f * (own + gather),
            cached_bytes: f * own,
        });
    }
    // outflow_level and spawn_decide (spawn_write only with inflow columns).
    let inflow = if flow::active(p) {
        2 + u32::from(p.inflow_cols > 0)
    } else {
        0
    };
    let dispatches = out.iter().map(|q| q.dispatches_per_step).sum::<u32>() + inflow;
    let clears = out.iter().map(|q| q.clears_per_step).sum::<u32>();
    let ([grid_own, _], grid_d, grid_k) = call("grid");
    let every = crate::solver::REORDER_EVERY;
    let per_reorder = grid_own / n + REORDER_B;
    let reorder = ReorderCost {
        every_steps: every,
        dispatches_per_reorder: grid_d + 1 + 3 * (2 * scan_levels(c.particles) - 1) + 1 + 13,
        clears_per_reorder: grid_k,
        copies_per_reorder: 8,
        bytes_per_reorder: per_reorder,
        bytes_per_particle_step: per_reorder / every as f64,
    };
    let streamed =
        out.iter().map(|q| q.streamed_bytes).sum::<f64>() + reorder.bytes_per_particle_step;
    let cached = out.iter().map(|q| q.cached_bytes).sum::<f64>() + reorder.bytes_per_particle_step;
    let rate = |b: f64| {
        let t = b * PROJECT_PARTICLES / PROJECT_BANDWIDTH
            + (dispatches + clears) as f64 * PROJECT_DISPATCH_S;
        PROJECT_PARTICLES / t
    };
    Cost {
        census: *c,
        passes: out,
        reorder,
        dispatches_per_step: dispatches,
        clears_per_step: clears,
        streamed_bytes: streamed,
        cached_bytes: cached,
        projected: [rate(streamed), rate(cached)],
    }
}

/// The table `bench --passes` prints for the model of one resolution.
pub fn cost_table(dx: f64, c: &Cost) -> String {
    let s = &c.census;
    let mut out = format!(
        "cost model (GPU bindings), dx {dx}: {} particles, {:.1} candidates and {:.1} + {:.1} \
         neighbours per water and soil particle\n{:<20} {:>10} {:>10} {:>7} {:>14} {:>14}\n",
        s.particles,
        s.candidates,
        s.neighbours[0].iter().sum::<f64>(),
        s.neighbours[1].iter().sum::<f64>(),
        "pass",
        "calls/step",
        "dispatches",
        "clears",
        "B/p-step strm",
        "B/p-step cache"
    );
    for q in &c.passes {
        out += &format!(
            "{:<20} {:>10} {:>10} {:>7} {:>14.0} {:>14.0}\n",
            q.pass,
            q.calls_per_step,
            q.dispatches_per_step,
            q.clears_per_step,
            q.streamed_bytes,
            q.cached_bytes
        );
    }
    let r = &c.reorder;
    out += &format!(
        "{:<20} {:>10} {:>10} {:>7} {:>14.0} {:>14.0}\n",
        format!("reorder (1/{})", r.every_steps),
        "",
        "",
        "",
        r.bytes_per_particle_step,
        r.bytes_per_particle_step
    );
    out += &format!(
        "{:<20} {:>10} {:>10} {:>7} {:>14.0} {:>14.0}\n",
        "step", "", c.dispatches_per_step, c.clears_per_step, c.streamed_bytes, c.cached_bytes
    );
    out += &format!(
        "projected at {:.0e} particles, {:.0} TB/s, {:.0} us per dispatch: {:.3e} (streamed) \
         to {:.3e} (cached) particle-steps/s\n",
        PROJECT_PARTICLES,
        PROJECT_BANDWIDTH / 1e12,
        PROJECT_DISPATCH_S * 1e6,
        c.projected[0],
        c.projected[1]
    );
    out += &format!(
        "the reorder into cell order every {} steps: {} dispatches, {} clears, {} copies and \
         {:.0} bytes per particle\n",
        r.every_steps,
        r.dispatches_per_reorder,
        r.clears_per_reorder,
        r.copies_per_reorder,
        r.bytes_per_reorder
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scan_levels_follow_the_workgroup_of_256() {
        assert_eq!(scan_levels(255), 1);
        assert_eq!(scan_levels(256), 2);
        assert_eq!(scan_levels(65_535), 2);
        assert_eq!(scan_levels(65_536), 3);
    }

    #[test]
    fn gather_bytes_follow_the_neighbour_counts() {
        // 100 water particles alone, 10 water neighbours each, 3 rows, 30 candidates.
        let mut c = Census {
            particles: 100,
            in_cells: 100,
            water: 100,
            cells: 1000,
            own_cell: 3.0,
            rows: 3.0,
            candidates: 30.0,
            ..Default::default()
        };
        c.neighbours[0][0] = 10.0;
        let p: Params = bytemuck::Zeroable::zeroed(); // predictor-corrector, explicit drag
        let m = model(&c, &p);
        let density = m
            .passes
            .iter()
            .find(|q| q.pass == "density_strain_rate")
            .unwrap();
        let calls = density.calls_per_step as f64;
        assert_eq!(density.cached_bytes, calls * 60.0);
        // 60 own, 3 rows of 8, 30 candidates of 16, 10 water neighbours of 24.
        assert_eq!(
            density.streamed_bytes,
            calls * (60.0 + 24.0 + 480.0 + 240.0)
        );
        // The water's transport: 52 own, the same scan, 10 water neighbours' rho of 4.
        let transport = m
            .passes
            .iter()
            .find(|q| q.pass == "pore_transport")
            .unwrap();
        assert_eq!(transport.cached_bytes, calls * 52.0);
        assert_eq!(
            transport.streamed_bytes,
            calls * (52.0 + 24.0 + 480.0 + 40.0)
        );
        // Twice the neighbours: 24 B more per added water neighbour and call.
        c.neighbours[0][0] = 20.0;
        let m2 = model(&c, &p);
        let d2 = m2.passes.iter().find(|q| q.pass == "density_strain_rate");
        assert_eq!(
            d2.unwrap().streamed_bytes - density.streamed_bytes,
            calls * 240.0
        );
        let total: f64 = m.passes.iter().map(|q| q.streamed_bytes).sum();
        assert_eq!(m.streamed_bytes, total + m.reorder.bytes_per_particle_step);
        // The reorder: its grid build's bytes and 576 per particle, over 50 steps.
        let grid = m.passes.iter().find(|q| q.pass == "grid").unwrap();
        let grid_per_call = grid.cached_bytes / grid.calls_per_step as f64;
        assert_eq!(m.reorder.bytes_per_reorder, grid_per_call + 576.0);
        assert_eq!(
            m.reorder.bytes_per_particle_step,
            (grid_per_call + 576.0) / 50.0
        );
        assert!(m.projected[1] > m.projected[0] && m.projected[0] > 0.0);
    }
}
