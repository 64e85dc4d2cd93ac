//! Inflow and outflow (shaders/inflow.wgsl): the rising upstream head and the downstream weir
//! of the flagship (DESIGN.md §6), and any reservoir held at a level. Run once at the start
//! of every step, on y^n, in three passes that the GPU mirrors one for one:
//!   outflow_level (per particle)  water inside the outflow box becomes idle (removed);
//!                                 the highest water particle over the inflow columns
//!   spawn_decide  (once)          a new row is due when that surface lies a dx or more
//!                                 below the target level min(level0 + rate t, max);
//!                                 it takes the next `inflow_cols` spare slots
//!   spawn_write   (per column)    the row's particles, dx apart, one dx above the highest
//!                                 water particle, at rest and at the water's rest density
//! Spare slots are taken in index order from a pool at the end of the particle arrays and are
//! never reused (removed water stays idle), so the particle that enters is the same slot on
//! every backend and the run repeats exactly. The counters are integers: the water mass held
//! is always (initial + spawned - removed) particle masses.

use crate::physics::{Params, KIND_IDLE, KIND_WATER};
use crate::solver::InflowState;
use crate::state::State;
use glam::Vec2;

fn in_outflow(x: Vec2, p: &Params) -> bool {
    x.x >= p.outflow_x0 && x.x < p.outflow_x1 && x.y >= p.outflow_y0 && x.y < p.outflow_y1
}

fn over_inflow(x: Vec2, p: &Params) -> bool {
    x.x >= p.inflow_x0 && x.x < p.inflow_x0 + p.inflow_cols as f32 * p.dx
}

/// Pass 1: remove the water in the outflow box; the top of the water over the inflow.
pub fn outflow_level(st: &mut State, p: &Params, f: &mut InflowState) {
    for i in 0..st.len() {
        if st.kind[i] != KIND_WATER {
            continue;
        }
        let x = st.pos[i];
        if in_outflow(x, p) {
            st.kind[i] = KIND_IDLE;
            f.removed += 1;
        } else if over_inflow(x, p) {
            f.top_bits = f.top_bits.max(x.y.max(0.0).to_bits());
        }
    }
}

/// Pass 2: is a row due at time `t` (the start of the step)? Takes its slots.
pub fn spawn_decide(p: &Params, t: f32, f: &mut InflowState) {
    let top = f32::from_bits(f.top_bits);
    f.top_bits = 0;
    f.row_count = 0;
    if p.inflow_cols == 0 {
        return;
    }
    let target = (p.inflow_level0 + p.inflow_rate * t).min(p.inflow_max);
    // The surface is at top + dx/2; a new row lifts it to top + 3dx/2, at most dx/2 past
    // the target.
    if top + p.dx <= target {
        if f.next_free + p.inflow_cols <= p.n_particles {
            f.row_first = f.next_free;
            f.row_count = p.inflow_cols;
            f.row_y_bits = (top + p.dx).to_bits();
            f.next_free += p.inflow_cols;
            f.spawned += p.inflow_cols;
        } else {
            f.exhausted = 1;
        }
    }
}

/// Pass 3: write the new row into its slots.
pub fn spawn_write(st: &mut State, p: &Params, f: &InflowState) {
    let y = f32::from_bits(f.row_y_bits);
    for c in 0..f.row_count {
        let i = (f.row_first + c) as usize;
        let x = Vec2::new(p.inflow_x0 + (c as f32 + 0.5) * p.dx, y);
        st.pos[i] = x;
        st.vel[i] = Vec2::ZERO;
        st.rho[i] = p.rho0_w;
        st.rho_kin[i] = p.rho0_w;
        st.pressure[i] = 0.0;
        st.stress[i] = [0.0; 4];
        st.kind[i] = KIND_WATER;
        st.pos0[i] = x;
        st.vel_adv[i] = Vec2::ZERO;
    }
}

// CPU only: the host's sequence of the three passes (gpu::inflow records the same three).
/// The three passes in order.
pub fn inflow(st: &mut State, p: &Params, t: f32, f: &mut InflowState) {
    outflow_level(st, p, f);
    spawn_decide(p, t, f);
    spawn_write(st, p, f);
}
