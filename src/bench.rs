//! `seepsph bench`: particle-steps per second of each backend on the same case and
//! resolutions, measured in one run, warm-up excluded.

use crate::case::CaseFile;
use crate::sim::Solver;
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub backend: String,
    pub adapter: String,
    pub dx: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
}

/// Steps excluded from the timing (pipeline compilation, first allocations, caches).
pub const WARMUP_STEPS: u64 = 5;

/// Time `steps` steps of `solver` after the warm-up.
pub fn measure(
    solver: &mut dyn Solver,
    dx: f64,
    particles: usize,
    steps: u64,
) -> Result<BenchResult, crate::cpu::StepError> {
    solver.advance(f64::INFINITY, WARMUP_STEPS)?;
    let _ = solver.state(); // drain queued work before the clock starts
    let start = solver.steps();
    let t0 = Instant::now();
    solver.advance(f64::INFINITY, start + steps)?;
    let _ = solver.state(); // and wait for all of it
    let wall_s = t0.elapsed().as_secs_f64();
    let done = solver.steps() - start;
    let a = solver.adapter();
    Ok(BenchResult {
        backend: solver.backend().to_string(),
        adapter: format!("{} ({})", a.name, a.backend),
        dx,
        particles,
        steps: done,
        wall_s,
        particle_steps_per_s: particles as f64 * done as f64 / wall_s,
    })
}

/// The case at spacing `dx`, validated.
pub fn case_at(case: &CaseFile, dx: f64) -> Result<CaseFile, crate::case::CaseError> {
    let mut c = case.clone();
    c.resolution.dx = dx;
    crate::case::validate(&c)?;
    Ok(c)
}

/// The table `bench` prints: one row per run, and the GPU/CPU ratio of each resolution.
pub fn table(results: &[BenchResult]) -> String {
    let mut out = format!(
        "{:<5} {:<44} {:>8} {:>9} {:>6} {:>9} {:>15} {:>9}\n",
        "back", "adapter", "dx", "particles", "steps", "wall s", "particle-steps/s", "gpu/cpu"
    );
    for r in results {
        let cpu = results
            .iter()
            .find(|c| c.backend == "cpu" && c.dx == r.dx)
            .map(|c| c.particle_steps_per_s);
        let ratio = match (r.backend.as_str(), cpu) {
            ("gpu", Some(c)) => format!("{:.2}", r.particle_steps_per_s / c),
            _ => "-".into(),
        };
        let mut name = r.adapter.clone();
        name.truncate(44);
        out += &format!(
            "{:<5} {:<44} {:>8} {:>9} {:>6} {:>9.3} {:>15.4e} {:>9}\n",
            r.backend, name, r.dx, r.particles, r.steps, r.wall_s, r.particle_steps_per_s, ratio
        );
    }
    out
}
