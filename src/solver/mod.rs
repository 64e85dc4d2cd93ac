//! The backend-neutral solver layer: what a backend offers the run loop (`Solver`), and what
//! both backends share: the step errors and state checks, the dt floor, the inflow
//! counters, the stages and passes of a step, and the grid's layout. `cpu` and `gpu` each
//! implement `Solver` on top of this and never import each other.

pub mod compensated;
pub mod eos;
pub mod error;
pub mod flow;
pub mod grid;
pub mod limits;
pub mod schedule;
pub mod transport;

pub use compensated::compensated_add;
pub use eos::eos_all;
pub use error::StepError;
pub use flow::InflowState;
pub use limits::{check_state, dt_floor, phases, Phases};
pub use schedule::{
    force_evaluations, has_pass, is_filter_step, is_reorder_step, leapfrog, passes,
    renormalised_delta, staggered, Carried, Stage, PASSES, REORDER_EVERY,
};

use crate::output::checkpoint::SolverSnapshot;
use crate::output::Adapter;
use crate::state::State;

/// The GPU's batches of steps so far (`gpu::solver`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BatchStats {
    /// Batches submitted, and of them those submitted before the previous one was read
    /// back (the look-ahead).
    pub batches: u64,
    pub ahead: u64,
    /// Steps recorded, those past a target (dt = 0 no-ops) included.
    pub steps_recorded: u64,
    /// Host seconds spent recording them (the submit not included).
    pub record_s: f64,
    /// Compute dispatches recorded for them (`gpu::util::dispatch`).
    pub dispatches: u64,
}

/// What a backend offers the run loop.
pub trait Solver {
    /// Step until the clock reaches `target` exactly (the last step is shortened to land
    /// on it) or `max_steps` steps have been taken in all, whichever comes first. The GPU
    /// backend submits batches of steps and reads back only its clock in between.
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError>;
    fn time(&self) -> f64;
    fn steps(&self) -> u64;
    /// (smallest, largest, last) dt so far; the smallest excludes the steps shortened to
    /// land on an output time (`dt_min_landing`).
    fn dt_stats(&self) -> (f64, f64, f64);
    /// The smallest dt of the steps shortened to land on an output time or the end; `None`
    /// before the first such step.
    fn dt_min_landing(&self) -> Option<f64> {
        None
    }
    /// The current particle state (a read-back on the GPU).
    fn state(&mut self) -> &State;
    /// Stop on a non-finite value or a particle outside the tank. The CPU checks every
    /// step itself; the GPU checks the state it reads back, at every output time.
    fn check(&mut self) -> Result<(), StepError> {
        Ok(())
    }
    /// Inflow/outflow counters (all zero for a case without them).
    fn flow(&mut self) -> InflowState {
        Default::default()
    }
    fn backend(&self) -> &'static str;
    fn adapter(&self) -> Adapter;
    /// The GPU's batches of steps so far; None on the CPU.
    fn batch_stats(&self) -> Option<BatchStats> {
        None
    }
    /// The GPU's look-ahead (`gpu::solver::GpuSolver::set_look_ahead`); the CPU has none.
    fn set_look_ahead(&mut self, _on: bool) {}
    /// The GPU's reorder into cell order by phase (`gpu::solver::GpuSolver::set_reorder`;
    /// the CPU always reorders into cell order), and whether it is on (None on the CPU).
    fn set_reorder(&mut self, _on: bool) {}
    fn reorders(&self) -> Option<bool> {
        None
    }
    /// Mean wall time [s] of each pass of a step (`PASSES`, in order), each run alone
    /// `reps` times on the current state. It may overwrite the rates, the predictor's output
    /// and the GPU's clock: `bench::pass_times` restores a snapshot after it.
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError>;
    /// Everything needed to continue exactly from here (a checkpoint).
    fn snapshot(&mut self) -> SolverSnapshot;
    /// Continue from a snapshot taken by the same backend on the same case.
    fn restore(&mut self, snap: &SolverSnapshot) -> Result<(), String>;
}
