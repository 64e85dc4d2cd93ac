//! The CPU step: `CpuSolver` runs the passes of `cpu::*` in the order of the module doc of
//! `cpu` (the twin of `gpu::solver::GpuSolver`) for the case's integrator
//! (`solver::schedule`), checks every state, and implements the backend-neutral `Solver`
//! for the run loop.

use super::{
    density, density_gradient, drag, filter, inflow, integrate, momentum, pore_transport, stress,
    timestep, Rates,
};
use crate::physics::{Params, KIND_NAMES};
use crate::solver::grid::Grid;
use crate::solver::{
    check_state, dt_floor, flow, has_pass, is_filter_step, is_reorder_step, leapfrog, phases,
    renormalised_delta, staggered, Carried, InflowState, Phases, Stage, StepError, PASSES,
};
use crate::state::State;
use glam::Vec2;

mod leapfrog;

pub struct CpuSolver {
    pub params: Params,
    pub state: State,
    /// State at the start of the step (y^n), kept for the corrector; the leapfrog keeps its
    /// half kick there.
    start: State,
    pub rates: Rates,
    /// Leapfrog: `rates` hold F^n for the next step (false before the first step and after
    /// a restore without carried rates: the step evaluates them first).
    rates_ready: bool,
    pub grid: Grid,
    pub time: f64,
    pub steps: u64,
    pub last_dt: f32,
    /// Smallest dt of the steps not shortened to land on an output time.
    pub dt_min: f32,
    pub dt_max: f32,
    /// Smallest dt of the steps shortened to land on an output time or the end.
    pub dt_min_landing: f32,
    /// Inflow/outflow counters.
    pub inflow: InflowState,
    phases: Phases,
}

impl CpuSolver {
    pub fn new(params: Params, state: State) -> CpuSolver {
        let n = state.len();
        let phases = phases(&state);
        let inflow = InflowState::new(&state);
        CpuSolver {
            params,
            start: state.clone(),
            state,
            rates: Rates::new(n),
            rates_ready: false,
            grid: Grid::default(),
            time: 0.0,
            steps: 0,
            last_dt: 0.0,
            dt_min: f32::INFINITY,
            dt_max: 0.0,
            dt_min_landing: f32::INFINITY,
            inflow,
            phases,
        }
    }

    /// All rates of `state` (grid, the water's transport and u, density, strain rate, stress
    /// rate, momentum, the implicit drag).
    pub fn compute_rates(state: &mut State, grid: &mut Grid, p: &Params, rates: &mut Rates) {
        grid.build(&state.pos, &state.kind, p);
        pore_transport::pore_transport(state, grid, p, rates);
        Self::rates_on_grid(state, [&state.vel, &state.vel], grid, p, rates);
    }

    /// The rates of `state` with `grid` already built on its positions and the water's
    /// transport and u of them (`pore_transport`); the momentum pass's drag on the
    /// velocities `drag_vel[0]`, the implicit drag pass's on `drag_vel[1]`.
    fn rates_on_grid(
        state: &State,
        drag_vel: [&[Vec2]; 2],
        grid: &Grid,
        p: &Params,
        rates: &mut Rates,
    ) {
        if renormalised_delta(p) {
            density_gradient::density_gradient(state, grid, p, rates);
        }
        density::density_strain_rate(state, grid, p, rates);
        stress::stress_rate(state, p, rates);
        momentum::momentum(state, drag_vel[0], grid, p, rates);
        drag::drag(state, drag_vel[1], grid, p, rates);
    }

    /// Mean wall time [s] of each pass of a step (`passes`), each run alone `reps` times on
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
        // On the copy: the pass writes the water's u.
        let t_transport = timed(&mut || pore_transport::pore_transport(&mut out, grid, &p, rates));
        let t_gradient = if renormalised_delta(&p) {
            timed(&mut || density_gradient::density_gradient(st, grid, &p, rates))
        } else {
            0.0
        };
        let t_density = timed(&mut || density::density_strain_rate(st, grid, &p, rates));
        let t_stress = timed(&mut || stress::stress_rate(st, &p, rates));
        let t_momentum = timed(&mut || momentum::momentum(st, &st.vel, grid, &p, rates));
        let t_drag = timed(&mut || drag::drag(st, &st.vel, grid, &p, rates));
        let mut dt = 0.0;
        let t_dt = timed(&mut || dt = timestep::time_step(st, rates, &p, self.phases));
        let dt = if dt.is_finite() { dt } else { 0.0 };
        let t_int =
            timed(&mut || integrate::integrate(st, rates, dt, Stage::Predictor, &p, &mut out));
        let t = [
            t_grid,
            t_transport,
            t_gradient,
            t_density,
            t_stress,
            t_momentum,
            t_drag,
            t_dt,
            t_int,
        ];
        PASSES
            .iter()
            .zip(t)
            .filter(|((name, _), _)| has_pass(&p, name))
            .map(|(_, t)| t)
            .collect()
    }

    /// One step of the case's integrator; the time step is chosen from the rates at y^n
    /// (the leapfrog's carried F^n), capped by `dt_cap` (to land on output times). Returns
    /// the dt used.
    pub fn step(&mut self, dt_cap: f64) -> Result<f32, StepError> {
        let p = self.params;
        if flow::active(&p) {
            inflow::inflow(&mut self.state, &p, self.time as f32, &mut self.inflow);
            if self.inflow.exhausted != 0 {
                return Err(StepError::InflowExhausted {
                    step: self.steps,
                    time: self.time,
                    capacity: self.inflow.capacity(&p),
                });
            }
        }
        if is_reorder_step(self.steps) {
            // Particles in cell order: neighbours sit close in memory. Deterministic.
            self.grid.build_cells(&self.state.pos, &self.state.kind, &p);
            let order = self.grid.cell_order();
            self.state.permute(&order);
            if self.rates_ready {
                self.rates.permute(&order);
            }
        }
        let (dt, capped) = if staggered(&p) {
            self.staggered_stages(dt_cap)?
        } else if leapfrog(&p) {
            self.leapfrog_stages(dt_cap)?
        } else {
            self.predictor_corrector_stages(dt_cap)?
        };
        self.time += if capped { dt_cap } else { dt as f64 };
        self.steps += 1;
        self.last_dt = dt;
        if capped {
            self.dt_min_landing = self.dt_min_landing.min(dt);
        } else {
            self.dt_min = self.dt_min.min(dt);
        }
        self.dt_max = self.dt_max.max(dt);
        // Not `self.check()`: with `Solver` in scope that resolves to the trait method.
        CpuSolver::check(self)?;
        Ok(dt)
    }

    /// The time step from the rates `rates` hold, capped by `dt_cap`: (dt, whether capped).
    pub(super) fn choose_dt(&self, dt_cap: f64) -> Result<(f32, bool), StepError> {
        let dt_limit = timestep::time_step(&self.state, &self.rates, &self.params, self.phases);
        self.check_dt(dt_limit)?;
        // A step shortened to land on an output time or t_end advances the clock by exactly
        // the remaining time (f64), so no sliver of f32 rounding is left for another step.
        let capped = (dt_cap as f32) < dt_limit;
        Ok((if capped { dt_cap as f32 } else { dt_limit }, capped))
    }

    /// Filter the soil on the steps `is_filter_step` picks. The filter moves no particle:
    /// the grid stays valid for the rates.
    fn filter_if_due(&mut self) {
        if is_filter_step(self.steps, &self.params) {
            filter::soil_filter(&mut self.state, &self.grid, &self.params);
        }
    }

    /// Predictor and corrector: y^n -> y^{n+1}, two evaluations of the rates.
    fn predictor_corrector_stages(&mut self, dt_cap: f64) -> Result<(f32, bool), StepError> {
        let p = self.params;
        self.grid.build(&self.state.pos, &self.state.kind, &p);
        self.filter_if_due();
        pore_transport::pore_transport(&mut self.state, &self.grid, &p, &mut self.rates);
        let v = &self.state.vel;
        Self::rates_on_grid(&self.state, [v, v], &self.grid, &p, &mut self.rates);
        let (dt, capped) = self.choose_dt(dt_cap)?;
        // y^n is kept in `start`; `state` becomes y^{n+1/2}, then y^{n+1}. Fields a stage
        // does not write (boundary positions, held soil) keep their y^n values.
        self.start.copy_from(&self.state);
        integrate::integrate(
            &self.start,
            &self.rates,
            dt,
            Stage::Predictor,
            &p,
            &mut self.state,
        );
        // The implicit drag on v^n (`cpu::drag`).
        self.grid.build(&self.state.pos, &self.state.kind, &p);
        pore_transport::pore_transport(&mut self.state, &self.grid, &p, &mut self.rates);
        let v = [&self.state.vel[..], &self.start.vel[..]];
        Self::rates_on_grid(&self.state, v, &self.grid, &p, &mut self.rates);
        integrate::integrate(
            &self.start,
            &self.rates,
            dt,
            Stage::Corrector,
            &p,
            &mut self.state,
        );
        Ok((dt, capped))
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

    /// The rates the leapfrog carries, for a checkpoint (empty for the predictor-corrector
    /// and before the first step).
    pub fn carried_bytes(&self) -> Vec<u8> {
        if leapfrog(&self.params) && self.rates_ready {
            self.rates.carried().to_bytes()
        } else {
            Vec::new()
        }
    }

    /// The clock of this solver for a checkpoint: [last_dt, dt_min, dt_max, dt_min_landing]
    /// as f32 bytes.
    pub fn clock_bytes(&self) -> Vec<u8> {
        bytemuck::cast_slice(&[self.last_dt, self.dt_min, self.dt_max, self.dt_min_landing])
            .to_vec()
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
        carried: &[u8],
    ) -> Result<(), String> {
        // 12 bytes: a checkpoint from before dt_min_landing was kept apart.
        if clock.len() != 16 && clock.len() != 12 {
            return Err(format!(
                "CPU clock of {} bytes in the checkpoint, expected 16",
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
        self.dt_min_landing = c.get(3).copied().unwrap_or(f32::INFINITY);
        self.phases = phases(&state);
        self.start = state.clone();
        self.rates_ready = !carried.is_empty();
        self.rates = if self.rates_ready {
            Rates::from_carried(Carried::from_bytes(carried, state.len())?)
        } else {
            Rates::new(state.len())
        };
        self.state = state;
        self.time = time;
        self.steps = steps;
        Ok(())
    }
}
