//! What `bench` prints: the table of runs (with the GPU/CPU ratio, the dispatches and the
//! cost model's bytes), the cost-growth and thread-scaling lines, and the `--passes` table.

use super::{BenchResult, Growth};

/// The lines `bench` prints under its table for `growth`.
pub fn growth_lines(g: &[Growth]) -> String {
    g.iter()
        .map(|g| {
            let threads = g.threads.map_or_else(String::new, |t| format!(" ({})", threads(t)));
            format!(
                "cost growth {}{threads}: time per step ∝ N^{:.3} over {} runs, {} to {} particles\n",
                g.backend, g.exponent, g.resolutions, g.particles_min, g.particles_max
            )
        })
        .collect()
}

/// The table `bench` prints: one row per run, the GPU/CPU ratio of each resolution and, on
/// GPU rows, the dispatches recorded per step and the cost model's bytes per particle-step
/// (streamed / cached bound, `cost::model`).
pub fn table(results: &[BenchResult]) -> String {
    let mut out = format!(
        "{:<5} {:<44} {:>8} {:>9} {:>6} {:>5} {:>9} {:>15} {:>9} {:>8} {:>11}\n",
        "back",
        "adapter",
        "dx",
        "particles",
        "steps",
        "F/stp",
        "wall s",
        "particle-steps/s",
        "gpu/cpu",
        "disp/stp",
        "B/p-step"
    );
    for r in results {
        let cpu = reference_cpu(results, r.dx).map(|c| c.particle_steps_per_s);
        let ratio = match (r.backend.as_str(), cpu) {
            ("gpu", Some(c)) => format!("{:.2}", r.particle_steps_per_s / c),
            _ => "-".into(),
        };
        let dispatches = r
            .dispatches_per_step
            .map_or_else(|| "-".into(), |d| format!("{d:.1}"));
        let bytes = match (r.backend.as_str(), &r.cost) {
            ("gpu", Some(c)) => format!("{:.0}/{:.0}", c.streamed_bytes, c.cached_bytes),
            _ => "-".into(),
        };
        let mut name = r.adapter.clone();
        name.truncate(44);
        out += &format!(
            "{:<5} {:<44} {:>8} {:>9} {:>6} {:>5} {:>9.3} {:>15.4e} {:>9} {:>8} {:>11}\n",
            r.backend,
            name,
            r.dx,
            r.particles,
            r.steps,
            r.force_evaluations_per_step,
            r.wall_s,
            r.particle_steps_per_s,
            ratio,
            dispatches,
            bytes
        );
    }
    out
}

/// "1 thread", "2 threads".
fn threads(n: usize) -> String {
    format!("{n} thread{}", if n == 1 { "" } else { "s" })
}

/// The CPU run the GPU's ratios at `dx` are taken against: the one with the most threads
/// (the first of them).
fn reference_cpu(results: &[BenchResult], dx: f64) -> Option<&BenchResult> {
    results
        .iter()
        .filter(|c| c.backend == "cpu" && c.dx == dx)
        .reduce(|best, c| if c.threads > best.threads { c } else { best })
}

/// Per dx with CPU runs at two or more thread counts: each count's rate over the fewest's,
/// and that over the ratio of the counts (the parallel efficiency).
pub fn thread_scaling_lines(results: &[BenchResult]) -> String {
    let mut out = String::new();
    let mut dxs: Vec<f64> = Vec::new();
    for r in results.iter().filter(|r| r.threads.is_some()) {
        if !dxs.contains(&r.dx) {
            dxs.push(r.dx);
        }
    }
    for dx in dxs {
        let cpu: Vec<&BenchResult> = results
            .iter()
            .filter(|r| r.backend == "cpu" && r.dx == dx && r.threads.is_some())
            .collect();
        let Some(base) = cpu.iter().min_by_key(|r| r.threads) else {
            continue;
        };
        let t0 = base.threads.unwrap_or(1);
        for r in cpu.iter().filter(|r| r.threads != base.threads) {
            let t = r.threads.unwrap_or(1);
            let speedup = r.particle_steps_per_s / base.particle_steps_per_s;
            out += &format!(
                "thread scaling cpu at dx = {dx}: {} -> {}: {speedup:.2} x (efficiency {:.2})\n",
                threads(t0),
                threads(t),
                speedup * t0 as f64 / t as f64
            );
        }
    }
    out
}

/// The `--passes` table: ms per call of each pass, its share of a step, and the GPU's time
/// over the CPU's for the same pass and dx.
pub fn pass_table(results: &[BenchResult]) -> String {
    let mut out = format!(
        "{:<5} {:>8} {:<20} {:>10} {:>11} {:>9} {:>9}\n",
        "back", "dx", "pass", "calls/step", "ms/call", "of step", "gpu/cpu"
    );
    // With runs at several thread counts each CPU row says its count: cpu/1, cpu/2.
    let mut counts: Vec<usize> = results.iter().filter_map(|r| r.threads).collect();
    counts.sort_unstable();
    counts.dedup();
    for r in results {
        let cpu = reference_cpu(results, r.dx);
        let backend = match r.threads {
            Some(t) if counts.len() > 1 => format!("{}/{t}", r.backend),
            _ => r.backend.clone(),
        };
        for p in &r.passes {
            let ratio = match (r.backend.as_str(), cpu) {
                ("gpu", Some(c)) => c
                    .passes
                    .iter()
                    .find(|q| q.pass == p.pass)
                    .map(|q| format!("{:.2}", p.ms_per_call / q.ms_per_call))
                    .unwrap_or_else(|| "-".into()),
                _ => "-".into(),
            };
            out += &format!(
                "{:<5} {:>8} {:<20} {:>10} {:>11.3} {:>8.1}% {:>9}\n",
                backend,
                r.dx,
                p.pass,
                p.calls_per_step,
                p.ms_per_call,
                100.0 * p.share_of_step,
                ratio
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::tests::run;

    #[test]
    fn table_gives_the_gpu_rows_their_dispatches_and_bytes() {
        // The GPU row: the dispatches as recorded and the model's two bounds; the CPU row,
        // which has neither, dashes (the model is of the GPU bindings).
        use bytemuck::Zeroable;
        let mut cost =
            crate::bench::cost::model(&Default::default(), &crate::physics::Params::zeroed());
        (cost.streamed_bytes, cost.cached_bytes) = (6975.4, 804.2);
        let mut gpu = run("gpu", 20_000, 1.0);
        (gpu.dispatches_per_step, gpu.cost) = (Some(18.0), Some(cost.clone()));
        let mut cpu = run("cpu", 20_000, 0.2);
        cpu.cost = Some(cost);
        let t = table(&[gpu, cpu]);
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[0].ends_with("gpu/cpu disp/stp    B/p-step"), "{t}");
        let last_two = |k: usize| {
            lines[k]
                .split_whitespace()
                .rev()
                .take(2)
                .collect::<Vec<_>>()
        };
        assert_eq!(last_two(1), ["6975/804", "18.0"], "{t}");
        assert_eq!(last_two(2), ["-", "-"], "{t}");
    }

    #[test]
    fn gpu_ratio_against_the_cpu_run_with_the_most_threads() {
        let rate = |backend: &str, threads: Option<usize>, rate: f64| BenchResult {
            threads,
            particle_steps_per_s: rate,
            ..run(backend, 1000, 1.0)
        };
        let r = [
            rate("cpu", Some(2), 4e6),
            rate("cpu", Some(1), 2.5e6),
            rate("gpu", None, 1e6),
        ];
        let t = table(&r);
        let gpu_row = t.lines().find(|l| l.starts_with("gpu")).unwrap();
        assert!(gpu_row.contains(" 0.25 "), "{t}");
        let lines = thread_scaling_lines(&r);
        assert_eq!(
            lines,
            "thread scaling cpu at dx = 0.001: 1 thread -> 2 threads: 1.60 x (efficiency 0.80)\n"
        );
    }
}
