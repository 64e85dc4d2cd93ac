//! What a validation case function gets (`Ctx`): its options and output folder, case files
//! loaded (and edited) under the repository root, and runs sampled at extra times.

use super::{Options, RunInfo};
use crate::case::{self, CaseFile};
use crate::output::Adapter;
use crate::sim::{self, RunLimits, RunOptions, RunResult};
use crate::solver::{InflowState, Solver, StepError};
use crate::state::State;
use std::path::PathBuf;

/// What a case function gets: the options and its own output folder.
pub struct Ctx<'a> {
    pub opts: &'a Options,
    pub name: &'a str,
    /// `opts.out/<name>`.
    pub dir: PathBuf,
}

impl Ctx<'_> {
    pub fn quick(&self) -> bool {
        self.opts.quick
    }

    /// `--fine`: the finer resolutions of the convergence runs.
    pub fn fine(&self) -> bool {
        self.opts.fine && !self.opts.quick
    }

    /// Where a case file is: `root/file`.
    pub fn path(&self, file: &str) -> PathBuf {
        self.opts.root.join(file)
    }

    /// A case file under the root, with `edit` applied before validation.
    pub fn load(&self, file: &str, edit: impl FnOnce(&mut CaseFile)) -> Result<CaseFile, String> {
        let path = self.path(file);
        let mut c = case::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        edit(&mut c);
        self.apply_overrides(&mut c);
        case::validate(&c).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(c)
    }

    /// A case file edited as TOML before it is parsed (for keys the case schema may not have
    /// in this build, e.g. `[inflow]`), then validated.
    pub fn load_toml(
        &self,
        file: &str,
        edit: impl FnOnce(&mut toml::Table) -> Result<(), String>,
    ) -> Result<CaseFile, String> {
        let path = self.path(file);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        let mut t: toml::Table = text
            .parse()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        edit(&mut t)?;
        let text = toml::to_string(&t).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut c = case::parse(&text, &path.display().to_string())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        self.apply_overrides(&mut c);
        case::validate(&c).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(c)
    }

    /// `--integrator`, `--drag`, `--cfl` and `--soil-gradient` on a loaded case (validated
    /// with it).
    fn apply_overrides(&self, c: &mut CaseFile) {
        if let Some(i) = &self.opts.integrator {
            c.run.integrator = i.clone();
        }
        if let Some(d) = &self.opts.drag {
            c.run.drag = d.clone();
        }
        if let Some(cfl) = self.opts.cfl {
            c.run.cfl = cfl;
        }
        if let (Some(g), Some(s)) = (&self.opts.soil_gradient, c.soil.as_mut()) {
            s.gradient = g.clone();
        }
        if let (Some(f), Some(w)) = (&self.opts.delta_form, c.water.as_mut()) {
            w.delta_form = f.clone();
        }
    }

    pub fn reference(&self, file: &str) -> PathBuf {
        self.opts.root.join("reference").join(file)
    }

    /// Run `case` to `t_end` with `sim::run` into `dir/sub`, calling `sample(t, state)` at
    /// each of `times` (ascending; extra landing targets of the solver) and at the end.
    /// Returns the run's result and the solver (its final state).
    pub fn run_sampled(
        &self,
        case: &CaseFile,
        file: &str,
        sub: &str,
        times: &[f64],
        sample: &mut dyn FnMut(f64, &State),
    ) -> Result<(RunResult, Box<dyn Solver>, RunInfo), String> {
        let setup = sim::setup(case);
        let params = setup.params;
        let mut solver =
            crate::backend::make_solver(self.opts.backend, &self.opts.gpu, params, setup.state)?;
        if let Some(on) = self.opts.reorder {
            solver.set_reorder(on);
        }
        let dir = self.dir.join(sub);
        let result = {
            let mut wrapped = Sampled {
                inner: solver.as_mut(),
                times: times.to_vec(),
                next: 0,
                sample,
            };
            let limits = RunLimits {
                t_end: case.run.t_end,
                max_steps: 0,
            };
            let path = self.path(file);
            let opts = RunOptions::new(case, &path, setup.derived, &params, limits, &dir);
            sim::run(&mut wrapped, opts).map_err(|e| format!("writing {}: {e}", dir.display()))?
        };
        let s = &result.summary;
        let info = RunInfo {
            dir: dir.display().to_string(),
            dx: s.dx,
            t_end: s.t_end,
            steps: s.steps,
            particles: s.particles.total,
            wall_s: s.wall_s,
            backend: s.backend.clone(),
            adapter: s.adapter.name.clone(),
            gpu_reorder: s.gpu_reorder,
            status: s.status.clone(),
        };
        if let Some(e) = &result.error {
            return Err(format!("run {} failed: {e}", dir.display()));
        }
        Ok((result, solver, info))
    }
}

/// A solver that stops at extra times to hand its state to a closure.
struct Sampled<'a, 'b> {
    inner: &'a mut dyn Solver,
    times: Vec<f64>,
    next: usize,
    sample: &'b mut dyn FnMut(f64, &State),
}

impl Solver for Sampled<'_, '_> {
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError> {
        while self.next < self.times.len() && self.times[self.next] <= target {
            let ts = self.times[self.next];
            if self.inner.time() < ts {
                self.inner.advance(ts, max_steps)?;
                if self.inner.time() < ts {
                    return Ok(()); // step cap reached
                }
            }
            self.inner.check()?;
            let t = self.inner.time();
            (self.sample)(t, self.inner.state());
            self.next += 1;
        }
        self.inner.advance(target, max_steps)
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    fn dt_stats(&self) -> (f64, f64, f64) {
        self.inner.dt_stats()
    }
    fn dt_min_landing(&self) -> Option<f64> {
        self.inner.dt_min_landing()
    }
    fn state(&mut self) -> &State {
        self.inner.state()
    }
    fn check(&mut self) -> Result<(), StepError> {
        self.inner.check()
    }
    fn flow(&mut self) -> InflowState {
        self.inner.flow()
    }
    fn snapshot(&mut self) -> crate::output::checkpoint::SolverSnapshot {
        self.inner.snapshot()
    }
    fn restore(&mut self, snap: &crate::output::checkpoint::SolverSnapshot) -> Result<(), String> {
        self.inner.restore(snap)
    }
    fn backend(&self) -> &'static str {
        self.inner.backend()
    }
    fn adapter(&self) -> Adapter {
        self.inner.adapter()
    }
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        self.inner.pass_times(reps)
    }
    fn reorders(&self) -> Option<bool> {
        self.inner.reorders()
    }
    fn set_reorder(&mut self, on: bool) {
        self.inner.set_reorder(on)
    }
    fn batch_stats(&self) -> Option<crate::solver::BatchStats> {
        self.inner.batch_stats()
    }
    fn set_look_ahead(&mut self, on: bool) {
        self.inner.set_look_ahead(on)
    }
}
