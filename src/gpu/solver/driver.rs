//! `Solver` for the GPU: the run loop's view of `GpuSolver`, advancing in batches of steps
//! between clock read-backs, and snapshots for checkpoints.

use super::batch::InFlight;
use super::{GpuSolver, MAX_BATCH};
use crate::gpu::timestep::Clock;
use crate::output::Adapter;
use crate::physics::KIND_NAMES;
use crate::solver::InflowState;
use crate::solver::{check_state, phases, BatchStats, Solver, StepError};

use crate::state::State;

impl Solver for GpuSolver {
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError> {
        Clock::write_target(&self.ctx.queue, &self.clock_buf, target);
        self.clock.set_target(target);
        self.target = target;
        let mut ahead: Option<InFlight> = None;
        loop {
            let batch = match ahead.take() {
                Some(b) => b,
                None => {
                    let (t, steps) = (self.time(), self.clock.steps as u64);
                    if t >= target || steps >= max_steps || crate::interrupt::requested() {
                        break;
                    }
                    let needed = self.steps_needed(target);
                    let count = needed.clamp(1, MAX_BATCH).min(max_steps - steps);
                    self.submit_batch(steps, count, needed.saturating_sub(count))
                }
            };
            // The look-ahead: the next batch recorded and submitted before this one is
            // waited for, when by the last dt this one cannot reach the target, with a
            // quarter's margin (the steps a batch records past the target are dt = 0
            // no-ops that still cost their dispatches), and within the step budget.
            let after = batch.first + batch.count;
            let next = batch
                .remaining
                .min(MAX_BATCH)
                .min(max_steps.saturating_sub(after));
            if self.look_ahead
                && next > 0
                && batch.remaining as f64 >= 1.25 * next as f64
                && !crate::interrupt::requested()
            {
                ahead = Some(self.submit_batch(after, next, batch.remaining - next));
                self.batch_stats.ahead += 1;
            }
            let before = self.clock.steps;
            self.absorb(batch)?;
            if let Some(b) = &mut ahead {
                // The guess renewed from the clock just read (the one it was made from may
                // have been that of a step shortened to land on the last target).
                b.remaining = self.steps_needed(target).saturating_sub(b.count);
            }
            let mut outcome = self.after_batch(target, before);
            if !matches!(outcome, Ok(true)) {
                // Stopping: the batch in flight is taken in first, and checked in its turn.
                if let Some(b) = ahead.take() {
                    let before = self.clock.steps;
                    self.absorb(b)?;
                    outcome = self.after_batch(target, before);
                }
            }
            if !outcome? {
                break;
            }
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        // The clock lands on its target as a double-single pair, which can differ from the
        // f64 target in the last bits: report the target itself once it is reached.
        let (t, target) = (self.clock.time(), self.clock.target());
        if target.is_finite() && (t - target).abs() <= 1e-13 * target.abs().max(1.0) {
            self.target
        } else {
            t
        }
    }

    fn steps(&self) -> u64 {
        self.clock.steps as u64
    }

    fn dt_stats(&self) -> (f64, f64, f64) {
        let (lo, hi) = self.clock.dt_range();
        (lo as f64, hi as f64, self.clock.dt_last as f64)
    }

    fn dt_min_landing(&self) -> Option<f64> {
        self.clock.landing_min().map(f64::from)
    }

    fn state(&mut self) -> &State {
        self.read_state();
        &self.host
    }

    fn check(&mut self) -> Result<(), StepError> {
        self.try_read_state()?;
        check_state(&self.host, &self.params, self.steps(), self.time())
    }

    fn flow(&mut self) -> InflowState {
        self.flow
    }

    fn snapshot(&mut self) -> crate::output::checkpoint::SolverSnapshot {
        self.read_state();
        let carried = match self.read_carried() {
            Ok(c) => c,
            Err(e) => panic!("reading the GPU's carried rates back failed: {e}"),
        };
        let mut clock = bytemuck::bytes_of(&self.clock).to_vec();
        clock.extend_from_slice(&self.target.to_bits().to_le_bytes());
        crate::output::checkpoint::SolverSnapshot {
            backend: "gpu".into(),
            state: self.host.clone(),
            time: self.time(),
            steps: self.steps(),
            clock,
            counters: bytemuck::cast_slice(&[self.flow]).to_vec(),
            carried,
        }
    }

    fn restore(&mut self, snap: &crate::output::checkpoint::SolverSnapshot) -> Result<(), String> {
        if snap.backend != "gpu" {
            return Err(format!(
                "the checkpoint was written by the {} backend; resume it there",
                snap.backend
            ));
        }
        let size = std::mem::size_of::<Clock>();
        if snap.clock.len() != size + 8 {
            return Err(format!(
                "GPU clock of {} bytes in the checkpoint, expected {}",
                snap.clock.len(),
                size + 8
            ));
        }
        let clock: Clock = bytemuck::pod_read_unaligned(&snap.clock[..size]);
        let target = f64::from_bits(u64::from_le_bytes(
            snap.clock[size..].try_into().map_err(|_| "clock target")?,
        ));
        self.restore_state(&snap.state, clock, target, &snap.carried)?;
        self.restore_flow(&snap.counters)
    }

    fn backend(&self) -> &'static str {
        "gpu"
    }

    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        GpuSolver::pass_times(self, reps)
    }

    fn batch_stats(&self) -> Option<BatchStats> {
        Some(self.batch_stats)
    }

    fn set_look_ahead(&mut self, on: bool) {
        GpuSolver::set_look_ahead(self, on)
    }

    fn set_reorder(&mut self, on: bool) {
        GpuSolver::set_reorder(self, on)
    }

    fn reorders(&self) -> Option<bool> {
        Some(GpuSolver::reorders(self))
    }

    fn adapter(&self) -> Adapter {
        Adapter {
            name: self.ctx.summary.name.clone(),
            backend: self.ctx.summary.backend.clone(),
        }
    }
}

impl GpuSolver {
    /// Steps to reach `target` at the dt of the last batch that ended short of its target
    /// (else the last dt; MAX_BATCH without one, u64::MAX for an unbounded target: the clock
    /// turns a surplus into dt = 0 no-ops).
    fn steps_needed(&self, target: f64) -> u64 {
        let t = self.time();
        let last = if self.dt_guess > 0.0 {
            self.dt_guess
        } else {
            self.clock.dt_last
        };
        if !target.is_finite() {
            u64::MAX
        } else if last > 0.0 {
            ((target - t) / last as f64).ceil().max(1.0) as u64
        } else {
            MAX_BATCH
        }
    }

    /// The checks on an absorbed batch's clock (`before`: the steps before it): an
    /// exhausted inflow, a non-finite state, a dt under the floor are errors; Ok(false)
    /// when the clock did not move.
    fn after_batch(&mut self, target: f64, before: u32) -> Result<bool, StepError> {
        if self.flow.exhausted != 0 {
            return Err(StepError::InflowExhausted {
                step: self.steps(),
                time: self.time(),
                capacity: self.flow.capacity(&self.params),
            });
        }
        if self.clock.fault != 0 {
            // The clock stopped at the step that produced a non-finite speed or
            // acceleration: name the particle from the state it left.
            self.check()?;
            let acc: Vec<glam::Vec2> = match self.readback.try_read(
                &self.ctx.device,
                &self.ctx.queue,
                &self.rates.acc,
                self.n as usize,
            ) {
                Ok(a) => a,
                Err(e) => {
                    self.fault_check(Some(e))?;
                    Vec::new()
                }
            };
            let i = acc.iter().position(|a| !a.is_finite()).unwrap_or(0);
            return Err(StepError::NonFinite {
                step: self.steps(),
                time: self.time(),
                id: self.host.id[i] as usize,
                kind: KIND_NAMES[self.host.kind[i] as usize],
                field: "acceleration",
            });
        }
        if self.clock.steps == before {
            return Ok(false); // the clock refused to move (target reached in f32 terms)
        }
        // Short of the target, the batch's last step was not shortened to land: its dt
        // is the uncapped limit, tested against the floor as on the CPU.
        let floor = crate::solver::dt_floor(&self.params, phases(&self.host));
        if self.time() < target && self.clock.dt_last < floor {
            self.try_read_state()?;
            let i = (0..self.host.len())
                .filter(|&i| crate::physics::is_mobile(self.host.kind[i]))
                .max_by(|&a, &b| {
                    let v = |i: usize| self.host.vel[i].length();
                    v(a).partial_cmp(&v(b)).unwrap_or(std::cmp::Ordering::Equal)
                })
                .unwrap_or(0);
            return Err(StepError::DtCollapse {
                step: self.steps(),
                time: self.time(),
                id: self.host.id[i] as usize,
                kind: KIND_NAMES[self.host.kind[i] as usize],
                dt: self.clock.dt_last,
                floor,
                speed: self.host.vel[i].length(),
                accel: f32::NAN,
            });
        }
        Ok(true)
    }
}
