//! `seepsph bench`: particle-steps per second of each backend on the same case and
//! resolutions, measured in one run, warm-up excluded; with `--passes`, the time of each
//! pass of a step alone (`Solver::pass_times`), to show where a step's time goes.

use crate::case::CaseFile;
use crate::physics::Params;
use crate::solver::{force_evaluations, passes, Solver};
use serde::Serialize;
use std::time::Instant;

pub mod cost;
mod report;

pub use report::{growth_lines, pass_table, table, thread_scaling_lines};

#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub backend: String,
    pub adapter: String,
    pub dx: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    /// `run.integrator` of the case, and its force evaluations (momentum passes) per step.
    pub integrator: String,
    pub force_evaluations_per_step: u32,
    /// `run.drag` of the case: "explicit" or "implicit".
    pub drag: String,
    /// Each pass timed alone (`--passes`), empty otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub passes: Vec<PassTime>,
    /// The GPU cost model of the case at this dx (`--passes`), the same for every backend.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<cost::Cost>,
    /// GPU only: the host's time recording the timed steps, per step [us] (what a hardware
    /// GPU would wait for each batch without the look-ahead), and the share of the
    /// timed batches submitted before the previous one was read back (0 with
    /// `--no-look-ahead`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub host_record_us_per_step: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batches_ahead_share: Option<f64>,
    /// GPU only: the compute dispatches recorded per step of the timed batches (counted as
    /// recorded; the reorder's amortised over its steps, `--reorder`), the figure the cost
    /// model's `dispatches_per_step` predicts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dispatches_per_step: Option<f64>,
    /// GPU only: whether the particles were put in cell order by phase (`--reorder`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_reorder: Option<bool>,
    /// CPU only: the threads of the pool the run ran in (`--threads`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
}

/// One pass of a step timed alone on the state the timed steps left.
#[derive(Debug, Clone, Serialize)]
pub struct PassTime {
    /// The CPU function's name (`solver::PASSES`); the GPU pass of the same name.
    pub pass: String,
    pub calls_per_step: u32,
    pub ms_per_call: f64,
    /// calls_per_step x ms_per_call over the mean step time of the timed run.
    pub share_of_step: f64,
}

/// Times each pass is run (one command buffer on the GPU) for `--passes`.
pub const PASS_REPS: u32 = 20;

/// Time each pass of `solver` alone (`Solver::pass_times`), then put the solver back as it
/// was; `step_s` is the mean step time the shares are taken of, `p` the case's parameters
/// (the calls per step follow its integrator).
pub fn pass_times(
    solver: &mut dyn Solver,
    p: &Params,
    reps: u32,
    step_s: f64,
) -> Result<Vec<PassTime>, crate::solver::StepError> {
    let snap = solver.snapshot();
    let times = solver.pass_times(reps)?;
    solver
        .restore(&snap)
        .map_err(|message| crate::solver::StepError::Gpu {
            step: snap.steps,
            time: snap.time,
            adapter: solver.adapter().name,
            message: format!("restoring the state after the pass timing: {message}"),
        })?;
    Ok(passes(p)
        .iter()
        .zip(times)
        .map(|(&(pass, calls), s)| PassTime {
            pass: pass.into(),
            calls_per_step: calls,
            ms_per_call: s * 1e3,
            share_of_step: calls as f64 * s / step_s,
        })
        .collect())
}

/// Steps excluded from the timing (pipeline compilation, first allocations, caches).
pub const WARMUP_STEPS: u64 = 5;

/// Time `steps` steps of `solver` (on the case of `p`) after the warm-up.
pub fn measure(
    solver: &mut dyn Solver,
    p: &Params,
    dx: f64,
    particles: usize,
    steps: u64,
) -> Result<BenchResult, crate::solver::StepError> {
    solver.advance(f64::INFINITY, WARMUP_STEPS)?;
    let _ = solver.state(); // drain queued work before the clock starts
    let start = solver.steps();
    let b0 = solver.batch_stats();
    let t0 = Instant::now();
    solver.advance(f64::INFINITY, start + steps)?;
    let _ = solver.state(); // and wait for all of it
    let wall_s = t0.elapsed().as_secs_f64();
    let done = solver.steps() - start;
    let batches = b0.zip(solver.batch_stats()).map(|(a, b)| {
        let record = (b.record_s - a.record_s) / done.max(1) as f64 * 1e6;
        let ahead = (b.ahead - a.ahead) as f64 / (b.batches - a.batches).max(1) as f64;
        let steps = (b.steps_recorded - a.steps_recorded).max(1) as f64;
        (record, ahead, (b.dispatches - a.dispatches) as f64 / steps)
    });
    let a = solver.adapter();
    Ok(BenchResult {
        backend: solver.backend().to_string(),
        adapter: format!("{} ({})", a.name, a.backend),
        dx,
        particles,
        steps: done,
        wall_s,
        particle_steps_per_s: particles as f64 * done as f64 / wall_s,
        integrator: if crate::solver::staggered(p) {
            "staggered"
        } else if crate::solver::leapfrog(p) {
            "leapfrog"
        } else {
            "predictor_corrector"
        }
        .into(),
        force_evaluations_per_step: force_evaluations(p),
        drag: if p.drag == crate::physics::DRAG_IMPLICIT {
            "implicit"
        } else {
            "explicit"
        }
        .into(),
        passes: Vec::new(),
        cost: None,
        host_record_us_per_step: batches.map(|b| b.0),
        batches_ahead_share: batches.map(|b| b.1),
        dispatches_per_step: batches.map(|b| b.2),
        gpu_reorder: solver.reorders(),
        threads: (solver.backend() == "cpu").then(rayon::current_num_threads),
    })
}

/// The case at spacing `dx`, validated.
pub fn case_at(case: &CaseFile, dx: f64) -> Result<CaseFile, crate::case::CaseError> {
    let mut c = case.clone();
    c.resolution.dx = dx;
    crate::case::validate(&c)?;
    Ok(c)
}

/// How a backend's cost grows with the particle count: the least-squares slope b of
/// ln(wall time per step) against ln(particles) over its runs (time per step ∝ N^b; b = 1
/// is linear).
#[derive(Debug, Clone, Serialize)]
pub struct Growth {
    pub backend: String,
    /// CPU only: the threads of its runs (one fit per thread count).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    pub exponent: f64,
    pub resolutions: usize,
    pub particles_min: usize,
    pub particles_max: usize,
}

/// The cost growth of each backend with runs at two or more particle counts.
pub fn growth(results: &[BenchResult]) -> Vec<Growth> {
    let mut series: Vec<(&str, Option<usize>)> = Vec::new();
    for r in results {
        if !series.contains(&(r.backend.as_str(), r.threads)) {
            series.push((&r.backend, r.threads));
        }
    }
    let several_threads = series.iter().filter(|s| s.1.is_some()).count() > 1;
    series
        .into_iter()
        .filter_map(|(b, threads)| {
            let of = |r: &&BenchResult| r.backend == b && r.threads == threads;
            let pts: Vec<(f64, f64)> = results
                .iter()
                .filter(|r| of(r) && r.steps > 0 && r.particles > 0)
                .map(|r| {
                    let per_step = r.wall_s / r.steps as f64;
                    ((r.particles as f64).ln(), per_step.ln())
                })
                .collect();
            let n = pts.len() as f64;
            let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
            let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
            let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
            let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            // At least two distinct particle counts (sxx > 0) to fit a slope.
            (pts.len() >= 2 && sxx > 1e-12).then(|| {
                let counts = results.iter().filter(of).map(|r| r.particles);
                Growth {
                    backend: b.into(),
                    threads: threads.filter(|_| several_threads),
                    exponent: sxy / sxx,
                    resolutions: pts.len(),
                    particles_min: counts.clone().min().unwrap_or(0),
                    particles_max: counts.max().unwrap_or(0),
                }
            })
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn run(backend: &str, particles: usize, wall_s: f64) -> BenchResult {
        BenchResult {
            backend: backend.into(),
            adapter: String::new(),
            dx: 1.0 / particles as f64,
            particles,
            steps: 10,
            wall_s,
            particle_steps_per_s: 0.0,
            integrator: String::new(),
            force_evaluations_per_step: 1,
            drag: String::new(),
            passes: Vec::new(),
            cost: None,
            host_record_us_per_step: None,
            batches_ahead_share: None,
            dispatches_per_step: None,
            gpu_reorder: None,
            threads: None,
        }
    }

    #[test]
    fn growth_fits_the_exponent_of_time_against_particles() {
        // cpu: time ∝ N (plus a constant factor), gpu: ∝ N^1.5; one run alone: no fit.
        let mut r = Vec::new();
        for n in [6_000, 20_000, 90_000, 500_000] {
            r.push(run("cpu", n, 3e-7 * n as f64));
            r.push(run("gpu", n, 1e-8 * (n as f64).powf(1.5)));
        }
        r.push(run("other", 1000, 1.0));
        let g = growth(&r);
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].backend.as_str(), g[0].resolutions), ("cpu", 4));
        assert!((g[0].exponent - 1.0).abs() < 1e-9, "{}", g[0].exponent);
        assert!((g[1].exponent - 1.5).abs() < 1e-9, "{}", g[1].exponent);
        assert_eq!((g[1].particles_min, g[1].particles_max), (6_000, 500_000));
        assert!(growth_lines(&g).contains("cost growth cpu: time per step ∝ N^1.000 over 4 runs"));
    }
}
