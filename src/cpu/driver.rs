//! `Solver` for the CPU: the run loop's view of `CpuSolver` (steps towards a target, the
//! snapshot and restore of a checkpoint), the twin of `gpu::solver::driver`.

use super::solver::CpuSolver;
use crate::output::checkpoint::SolverSnapshot;
use crate::output::Adapter;
use crate::solver::{InflowState, Solver, StepError};
use crate::state::State;

fn cpu_restore(s: &mut CpuSolver, snap: &SolverSnapshot) -> Result<(), String> {
    if snap.backend != "cpu" {
        return Err(format!(
            "the checkpoint was written by the {} backend; resume it there",
            snap.backend
        ));
    }
    s.restore_parts(
        snap.state.clone(),
        snap.time,
        snap.steps,
        &snap.clock,
        &snap.carried,
    )?;
    s.inflow = InflowState::from_counters(&snap.counters)?;
    Ok(())
}

/// Steps of a CPU solver towards `target` (see `Solver::advance`).
pub fn cpu_advance(s: &mut CpuSolver, target: f64, max_steps: u64) -> Result<(), StepError> {
    while s.time < target && s.steps < max_steps && !crate::interrupt::requested() {
        s.step(target - s.time)?;
    }
    Ok(())
}

impl Solver for CpuSolver {
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError> {
        cpu_advance(self, target, max_steps)
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn steps(&self) -> u64 {
        self.steps
    }
    fn dt_stats(&self) -> (f64, f64, f64) {
        (self.dt_min as f64, self.dt_max as f64, self.last_dt as f64)
    }
    fn dt_min_landing(&self) -> Option<f64> {
        self.dt_min_landing
            .is_finite()
            .then_some(self.dt_min_landing as f64)
    }
    fn state(&mut self) -> &State {
        &self.state
    }
    fn check(&mut self) -> Result<(), StepError> {
        CpuSolver::check(self)
    }
    fn flow(&mut self) -> InflowState {
        self.inflow
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn adapter(&self) -> Adapter {
        Adapter {
            name: format!("cpu (rayon, {} threads)", rayon::current_num_threads()),
            backend: "cpu".into(),
        }
    }
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        Ok(CpuSolver::pass_times(self, reps))
    }
    fn snapshot(&mut self) -> SolverSnapshot {
        SolverSnapshot {
            backend: "cpu".into(),
            state: self.state.clone(),
            time: self.time,
            steps: self.steps,
            clock: self.clock_bytes(),
            counters: bytemuck::cast_slice(&[self.inflow]).to_vec(),
            carried: self.carried_bytes(),
        }
    }
    fn restore(&mut self, snap: &SolverSnapshot) -> Result<(), String> {
        cpu_restore(self, snap)
    }
}
