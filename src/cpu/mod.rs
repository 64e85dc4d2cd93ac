//! The CPU reference solver: the same passes, with the same names and in the same order, as
//! the WGSL shaders. Parallel over particles with rayon; every sum is a gather in a fixed
//! neighbour order, so results do not depend on the thread count.
//!
//! One step (predictor-corrector, eqs. 31-35):
//!   [grid -> soil_filter, every `filter_every` steps ->]
//!   grid -> density_strain_rate -> stress_rate -> momentum -> time_step ->
//!   integrate(Predictor) -> grid -> density_strain_rate -> stress_rate -> momentum ->
//!   integrate(Corrector)
//! with the EOS and the Mohr-Coulomb return at the end of each integrate.

pub mod density;
pub mod filter;
pub mod grid;
pub mod inflow;
pub mod integrate;
pub mod momentum;
pub mod stress;
pub mod timestep;

use crate::physics::{Params, KIND_IDLE, KIND_NAMES, KIND_WATER};
use crate::state::State;
use glam::Vec2;
use integrate::Stage;

/// The passes of a step as `pass_times` (both backends) reports them, with the number of
/// calls one step makes of each (the module doc's order).
pub const PASSES: [(&str, u32); 6] = [
    ("grid", 2),
    ("density_strain_rate", 2),
    ("stress_rate", 2),
    ("momentum", 2),
    ("time_step", 1),
    ("integrate", 2),
];

/// Rates and per-stage auxiliaries of every particle.
#[derive(Debug, Clone, Default)]
pub struct Rates {
    pub drho: Vec<f32>,
    /// Velocity gradient [dvx/dx, dvx/dy, dvy/dx, dvy/dy].
    pub grad_v: Vec<[f32; 4]>,
    /// Pore-water pressure interpolated at soil particles.
    pub pore_p: Vec<f32>,
    pub dstress: Vec<[f32; 4]>,
    pub acc: Vec<Vec2>,
    /// Upward local hydraulic gradient on soil-phase particles (momentum pass), for the
    /// erosion law.
    pub seep: Vec<f32>,
}

impl Rates {
    pub fn new(n: usize) -> Rates {
        Rates {
            drho: vec![0.0; n],
            grad_v: vec![[0.0; 4]; n],
            pore_p: vec![0.0; n],
            dstress: vec![[0.0; 4]; n],
            acc: vec![Vec2::ZERO; n],
            seep: vec![0.0; n],
        }
    }
}

/// A run that must stop: the state became non-physical.
#[derive(Debug, Clone, thiserror::Error)]
pub enum StepError {
    #[error("step {step}, t = {time:.6} s: {kind} particle {id} has a non-finite {field} (the run blew up; try a smaller run.cfl or dx)")]
    NonFinite {
        step: u64,
        time: f64,
        id: usize,
        kind: &'static str,
        field: &'static str,
    },
    #[error(
        "step {step}, t = {time:.6} s: {kind} particle {id} left the tank at ({x:.4}, {y:.4}) m"
    )]
    LeftTank {
        step: u64,
        time: f64,
        id: usize,
        kind: &'static str,
        x: f32,
        y: f32,
    },
    #[error("step {step}, t = {time:.6} s: the inflow has used all its spare particles: raise inflow.capacity (it is {capacity}), or lower inflow.max_level or run.t_end")]
    InflowExhausted { step: u64, time: f64, capacity: u64 },
    #[error("step {step}, t = {time:.6} s: {kind} particle {id} has density {rho:.2} kg/m^3, outside the sane range [{lo:.1}, {hi:.1}] (0.8 to 1.25 times its rest density; the run blew up: try a smaller run.cfl or dx)")]
    Density {
        step: u64,
        time: f64,
        id: usize,
        kind: &'static str,
        rho: f32,
        lo: f32,
        hi: f32,
    },
    #[error("step {step}, t = {time:.6} s: the time step collapsed to {dt:.3e} s, below the floor {floor:.3e} s (1/1000 of the step at rest), driven by {kind} particle {id} (|v| = {speed:.3e} m/s, |a| = {accel:.3e} m/s^2; the run blew up: try a smaller run.cfl or dx)")]
    DtCollapse {
        step: u64,
        time: f64,
        id: usize,
        kind: &'static str,
        dt: f32,
        floor: f32,
        speed: f32,
        accel: f32,
    },
    #[error("{message} (adapter {adapter}; at step {step}, t = {time:.6} s). Try a smaller case (coarser dx), another adapter (`seepsph adapters`, --adapter), or `--backend cpu`")]
    Gpu {
        step: u64,
        time: f64,
        adapter: String,
        message: String,
    },
}

/// Sane density range of water and soil particles, as fractions of their rest density.
/// Weakly compressible SPH keeps |rho/rho0 - 1| near the Mach number squared (about 1%
/// with c0 = 10 V): at 1.25 rho0 the Tait pressure is 3.8 B = 0.54 rho0 c0^2, a hundred
/// times any pressure of the flow (hydrostatic rho0 g H = rho0 c0^2/200 with speed_factor
/// 10); below 0.8 rho0 the water is under a tension of 0.79 B that WC-SPH cannot carry.
/// For soil a 25% volumetric compression is far outside an elastic sand. Reaching either
/// bound means the run is blowing up, usually steps before a value turns non-finite.
pub const DENSITY_RANGE: (f32, f32) = (0.8, 1.25);

/// Fraction of the step at rest below which the time step has collapsed (`dt_floor`).
pub const DT_FLOOR_FRACTION: f32 = 1e-3;

/// The smallest acceptable uncapped time step: `DT_FLOOR_FRACTION` times the step of the
/// case at rest, min(cfl h / c_max, viscous and drag limits). A healthy run keeps dt within
/// a few tens of per cent of it (|v| << c0); a thousandfold drop means |v| ~ 1000 c0 or an
/// acceleration 10^6 times the one at rest, i.e. a blow-up, and a run that would crawl.
pub fn dt_floor(p: &Params, ph: timestep::Phases) -> f32 {
    let c = if ph.water { p.c_w } else { 0.0 }.max(if ph.soil { p.c_s } else { 0.0 });
    let cfl = if c > 0.0 {
        p.cfl * p.h / c
    } else {
        f32::INFINITY
    };
    let rest = cfl.min(timestep::constant_limit(p, ph));
    if rest.is_finite() {
        DT_FLOOR_FRACTION * rest
    } else {
        0.0
    }
}

/// Steps between reorderings of the particles into cell order.
pub const REORDER_EVERY: u64 = 50;

pub struct CpuSolver {
    pub params: Params,
    pub state: State,
    /// State at the start of the step (y^n), kept for the corrector.
    start: State,
    pub rates: Rates,
    pub grid: grid::Grid,
    pub time: f64,
    pub steps: u64,
    pub last_dt: f32,
    pub dt_min: f32,
    pub dt_max: f32,
    /// Inflow/outflow counters.
    pub inflow: inflow::InflowState,
    phases: timestep::Phases,
}

impl CpuSolver {
    pub fn new(params: Params, state: State) -> CpuSolver {
        let n = state.len();
        let phases = timestep::phases(&state);
        let inflow = inflow::InflowState::new(&state);
        CpuSolver {
            params,
            start: state.clone(),
            state,
            rates: Rates::new(n),
            grid: grid::Grid::default(),
            time: 0.0,
            steps: 0,
            last_dt: 0.0,
            dt_min: f32::INFINITY,
            dt_max: 0.0,
            inflow,
            phases,
        }
    }

    /// All rates of `state` (grid, density, strain rate, stress rate, momentum).
    pub fn compute_rates(state: &State, grid: &mut grid::Grid, p: &Params, rates: &mut Rates) {
        grid.build(&state.pos, &state.kind, p);
        Self::rates_on_grid(state, grid, p, rates);
    }

    /// The rates of `state` with `grid` already built on its positions.
    fn rates_on_grid(state: &State, grid: &grid::Grid, p: &Params, rates: &mut Rates) {
        density::density_strain_rate(state, grid, p, rates);
        stress::stress_rate(state, p, rates);
        momentum::momentum(state, grid, p, rates);
    }

    /// Mean wall time [s] of each pass of a step (`PASSES`), each run alone `reps` times on
    /// the current state, in that order: where a step's time goes. Overwrites the grid and
    /// the rates only (the next step recomputes both); the state is untouched.
    pub fn pass_times(&mut self, reps: u32) -> Vec<f64> {
        let p = self.params;
        let reps = reps.max(1);
        let (st, grid, rates) = (&self.state, &mut self.grid, &mut self.rates);
        let mut out = st.clone();
        let timed = |f: &mut dyn FnMut()| {
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                f();
            }
            t0.elapsed().as_secs_f64() / reps as f64
        };
        let t_grid = timed(&mut || grid.build(&st.pos, &st.kind, &p));
        let t_density = timed(&mut || density::density_strain_rate(st, grid, &p, rates));
        let t_stress = timed(&mut || stress::stress_rate(st, &p, rates));
        let t_momentum = timed(&mut || momentum::momentum(st, grid, &p, rates));
        let mut dt = 0.0;
        let t_dt = timed(&mut || dt = timestep::time_step(st, rates, &p, self.phases));
        let dt = if dt.is_finite() { dt } else { 0.0 };
        let t_int =
            timed(&mut || integrate::integrate(st, rates, dt, Stage::Predictor, &p, &mut out));
        vec![t_grid, t_density, t_stress, t_momentum, t_dt, t_int]
    }

    /// One predictor-corrector step; the time step is chosen from the rates at y^n, capped
    /// by `dt_cap` (to land on output times). Returns the dt used.
    pub fn step(&mut self, dt_cap: f64) -> Result<f32, StepError> {
        let p = self.params;
        if inflow::active(&p) {
            inflow::inflow(&mut self.state, &p, self.time as f32, &mut self.inflow);
            if self.inflow.exhausted != 0 {
                return Err(StepError::InflowExhausted {
                    step: self.steps,
                    time: self.time,
                    capacity: self.inflow.capacity(&p),
                });
            }
        }
        if self.steps.is_multiple_of(REORDER_EVERY) {
            // Particles in cell order: neighbours sit close in memory. Deterministic.
            self.grid.build(&self.state.pos, &self.state.kind, &p);
            let order = self.grid.cell_order();
            self.state.permute(&order);
        }
        self.grid.build(&self.state.pos, &self.state.kind, &p);
        if filter::is_filter_step(self.steps, &p) {
            // The filter moves no particle: the grid stays valid for the rates.
            filter::soil_filter(&mut self.state, &self.grid, &p);
        }
        Self::rates_on_grid(&self.state, &self.grid, &p, &mut self.rates);
        let dt_limit = timestep::time_step(&self.state, &self.rates, &p, self.phases);
        self.check_dt(dt_limit)?;
        // A step shortened to land on an output time or t_end advances the clock by exactly
        // the remaining time (f64), so no sliver of f32 rounding is left for another step.
        let capped = (dt_cap as f32) < dt_limit;
        let dt = if capped { dt_cap as f32 } else { dt_limit };
        // y^n is kept in `start`; `state` becomes y^{n+1/2}, then y^{n+1}. Fields a stage
        // does not write (boundary positions, held soil) keep their y^n values.
        self.start.clone_from(&self.state);
        integrate::integrate(
            &self.start,
            &self.rates,
            dt,
            Stage::Predictor,
            &p,
            &mut self.state,
        );
        Self::compute_rates(&self.state, &mut self.grid, &p, &mut self.rates);
        integrate::integrate(
            &self.start,
            &self.rates,
            dt,
            Stage::Corrector,
            &p,
            &mut self.state,
        );
        self.time += if capped { dt_cap } else { dt as f64 };
        self.steps += 1;
        self.last_dt = dt;
        self.dt_min = self.dt_min.min(dt);
        self.dt_max = self.dt_max.max(dt);
        self.check()?;
        Ok(dt)
    }

    /// Stop at the first non-finite value or particle outside the tank (plus its walls).
    pub fn check(&self) -> Result<(), StepError> {
        check_state(&self.state, &self.params, self.steps, self.time)
    }

    /// Stop when the uncapped time step fell below `dt_floor`, naming the particle with the
    /// largest |a| (or |v|) that drives it. The state is still y^n (nothing integrated).
    fn check_dt(&self, dt_limit: f32) -> Result<(), StepError> {
        let floor = dt_floor(&self.params, self.phases);
        if dt_limit >= floor || dt_limit.is_nan() {
            return Ok(()); // NaN: the non-finite check names it after the step
        }
        let (st, r, p) = (&self.state, &self.rates, &self.params);
        let c = if self.phases.water { p.c_w } else { 0.0 }.max(if self.phases.soil {
            p.c_s
        } else {
            0.0
        });
        // The particle whose own CFL or force limit is the smallest.
        let own_dt = |i: usize| {
            let a = r.acc[i].length();
            let force = if a > 0.0 {
                0.25 * (p.h / a).sqrt()
            } else {
                f32::INFINITY
            };
            (p.cfl * p.h / (c + st.vel[i].length())).min(force)
        };
        let i = (0..st.len())
            .filter(|&i| crate::physics::is_mobile(st.kind[i]))
            .min_by(|&a, &b| {
                own_dt(a)
                    .partial_cmp(&own_dt(b))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(0);
        Err(StepError::DtCollapse {
            step: self.steps,
            time: self.time,
            id: st.id.get(i).copied().unwrap_or(0) as usize,
            kind: KIND_NAMES
                .get(st.kind.get(i).copied().unwrap_or(0) as usize)
                .copied()
                .unwrap_or("?"),
            dt: dt_limit,
            floor,
            speed: st.vel.get(i).map_or(0.0, |v| v.length()),
            accel: r.acc.get(i).map_or(0.0, |a| a.length()),
        })
    }

    /// The clock of this solver for a checkpoint: [last_dt, dt_min, dt_max] as f32 bytes.
    pub fn clock_bytes(&self) -> Vec<u8> {
        bytemuck::cast_slice(&[self.last_dt, self.dt_min, self.dt_max]).to_vec()
    }

    /// Continue from a checkpointed state (in the order it was saved), time, step count and
    /// `clock_bytes`. Everything else of a step (`start`, rates, grid) is recomputed from
    /// the state before use, so the continuation is bit-identical.
    pub fn restore_parts(
        &mut self,
        state: State,
        time: f64,
        steps: u64,
        clock: &[u8],
    ) -> Result<(), String> {
        if clock.len() != 12 {
            return Err(format!(
                "CPU clock of {} bytes in the checkpoint, expected 12",
                clock.len()
            ));
        }
        if state.len() != self.state.len() {
            return Err(format!(
                "the checkpoint holds {} particles, the case {}",
                state.len(),
                self.state.len()
            ));
        }
        let c: Vec<f32> = bytemuck::pod_collect_to_vec(clock);
        (self.last_dt, self.dt_min, self.dt_max) = (c[0], c[1], c[2]);
        self.phases = timestep::phases(&state);
        self.start = state.clone();
        self.rates = Rates::new(state.len());
        self.state = state;
        self.time = time;
        self.steps = steps;
        Ok(())
    }
}

/// The checks of `CpuSolver::check`, usable on any backend's read-back state.
pub fn check_state(st: &State, p: &Params, step: u64, time: f64) -> Result<(), StepError> {
    // The grid spans the tank, its walls and a margin; outside it a particle has left.
    let x1 = p.grid_x0 + p.grid_nx as f32 * p.cell_size;
    let y1 = p.grid_y0 + p.grid_ny as f32 * p.cell_size;
    for i in 0..st.len() {
        if st.kind[i] == KIND_IDLE {
            continue;
        }
        let kind = KIND_NAMES[st.kind[i] as usize];
        let x = st.pos[i];
        let bad_field = if !x.is_finite() {
            Some("position")
        } else if !st.vel[i].is_finite() {
            Some("velocity")
        } else if !st.rho[i].is_finite() || !st.pressure[i].is_finite() {
            Some("density")
        } else if !st.stress[i].iter().all(|v| v.is_finite()) {
            Some("stress")
        } else {
            None
        };
        let k = st.kind[i];
        if bad_field.is_none() && crate::physics::is_mobile(k) {
            let rho0 = if k == KIND_WATER { p.rho0_w } else { p.rho0_s };
            let (lo, hi) = (DENSITY_RANGE.0 * rho0, DENSITY_RANGE.1 * rho0);
            let rho = st.rho[i];
            if !(lo..=hi).contains(&rho) {
                return Err(StepError::Density {
                    step,
                    time,
                    id: st.id[i] as usize,
                    kind,
                    rho,
                    lo,
                    hi,
                });
            }
        }
        if let Some(field) = bad_field {
            let id = st.id[i] as usize;
            return Err(StepError::NonFinite {
                step,
                time,
                id,
                kind,
                field,
            });
        }
        if x.x < p.grid_x0 || x.x > x1 || x.y < p.grid_y0 || x.y > y1 {
            let id = st.id[i] as usize;
            return Err(StepError::LeftTank {
                step,
                time,
                id,
                kind,
                x: x.x,
                y: x.y,
            });
        }
    }
    Ok(())
}
