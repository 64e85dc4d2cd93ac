//! `seepsph bench`: particle-steps/s of the chosen backends on one case at one or more
//! resolutions (`seepsph::bench`), as a table, and as JSON with `--json`.

use super::args::BenchArgs;
use seepsph::backend::{choose, make_solver, Backend};
use seepsph::case;
use seepsph::sim;
use std::process::ExitCode;

pub fn bench(a: &BenchArgs) -> ExitCode {
    let (case_path, dxs, steps, backends) = (&a.case, &a.dx, a.steps, &a.backend);
    let (gpu, passes, json) = (&a.gpu, a.passes, a.json.as_deref());
    let origin = case_path.display().to_string();
    let base = match case::read_with_sets(case_path, &a.set)
        .and_then(|t| case::parse_validated(&t, &origin, &Default::default()))
    {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if steps == 0 {
        eprintln!("error: `--steps` = 0: must be at least 1");
        return ExitCode::from(2);
    }
    if a.threads.contains(&0) {
        eprintln!("error: `--threads` = 0: must be at least 1");
        return ExitCode::from(2);
    }
    // Options of one path with only the other asked for would change nothing (as `validate
    // --reorder` with `--backend cpu`).
    let only = |path: Backend| backends.iter().all(|&b| b == path);
    if !a.threads.is_empty() && only(Backend::Gpu) {
        eprintln!(
            "error: `--threads` applies to the CPU path: with `--backend gpu` it would change \
             nothing; leave it out, or add `cpu` to `--backend`"
        );
        return ExitCode::from(2);
    }
    if a.reorder.choice().is_some() && only(Backend::Cpu) {
        eprintln!(
            "error: `--reorder` = {:?} applies to the GPU path: with `--backend cpu` it would \
             change nothing; leave it out, or add `gpu` to `--backend`",
            a.reorder
        );
        return ExitCode::from(2);
    }
    // The CPU path's thread pools, one per `--threads` count (none: the global pool).
    let pools: Vec<Option<rayon::ThreadPool>> = if a.threads.is_empty() {
        vec![None]
    } else {
        match a
            .threads
            .iter()
            .map(|&n| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map(Some)
            })
            .collect::<Result<_, _>>()
        {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: starting the CPU threads of `--threads`: {e}");
                return ExitCode::from(1);
            }
        }
    };
    // Each backend chosen once (the adapter checked, `auto` off a software adapter).
    let backends: Vec<_> = match backends
        .iter()
        .map(|&b| choose(b, &gpu.options(), None))
        .collect::<Result<_, _>>()
    {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let dxs = if dxs.is_empty() {
        vec![base.resolution.dx]
    } else {
        dxs.to_vec()
    };
    let mut results = Vec::new();
    for &dx in &dxs {
        let c = match seepsph::bench::case_at(&base, dx) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        };
        // One setup per dx, every backend starting from a copy of its state.
        let setup = sim::setup(&c);
        let params = setup.params;
        // The cost model from the neighbour counts of the state the bench starts from: its
        // bytes per particle-step are a column of the table, its passes `--passes`' table.
        let cost = {
            let mut grid = seepsph::solver::grid::Grid::default();
            let st = &setup.state;
            grid.build(&st.pos, &st.kind, &params);
            let census = grid.census(&st.pos, &st.kind, &params);
            seepsph::bench::cost::model(&census, &params)
        };
        // Each backend once, the CPU path once per thread pool.
        let runs = backends.iter().flat_map(|&b| {
            let pools = if b == Backend::Cpu {
                &pools[..]
            } else {
                &pools[..1]
            };
            pools
                .iter()
                .map(move |pool| (b, pool.as_ref().filter(|_| b == Backend::Cpu)))
        });
        for (b, pool) in runs {
            let run = || one_run(a, b, &setup, dx, &cost);
            let measured = match pool {
                Some(pool) => pool.install(run),
                None => run(),
            };
            match measured {
                Ok(r) => {
                    let gpu = (
                        r.host_record_us_per_step,
                        r.batches_ahead_share,
                        r.dispatches_per_step,
                    );
                    let host = match gpu {
                        (Some(us), Some(ahead), Some(dispatches)) => format!(
                            "; reorder {}; {dispatches:.2} dispatches per step; the host \
                             recorded {us:.1} us per step, {:.0} % of the batches ahead",
                            if r.gpu_reorder == Some(true) {
                                "on"
                            } else {
                                "off"
                            },
                            ahead * 100.0
                        ),
                        _ => String::new(),
                    };
                    let threads = r
                        .threads
                        .map_or_else(String::new, |t| format!(", {t} threads"));
                    eprintln!(
                        "{}{threads} dx = {dx}: {:.4e} particle-steps/s{host}",
                        r.backend, r.particle_steps_per_s
                    );
                    results.push(r)
                }
                Err((code, e)) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(code);
                }
            }
        }
    }
    print!("{}", seepsph::bench::table(&results));
    let growth = seepsph::bench::growth(&results);
    print!("{}", seepsph::bench::growth_lines(&growth));
    print!("{}", seepsph::bench::thread_scaling_lines(&results));
    if passes {
        print!("\n{}", seepsph::bench::pass_table(&results));
        let mut shown = Vec::new();
        for r in &results {
            if let (Some(c), false) = (&r.cost, shown.contains(&r.dx.to_bits())) {
                shown.push(r.dx.to_bits());
                print!("\n{}", seepsph::bench::cost::cost_table(r.dx, c));
            }
        }
    }
    if let Some(path) = json {
        let v = serde_json::json!({ "case": base.name, "results": results, "growth": growth });
        let text = serde_json::to_string_pretty(&v).expect("results serialise");
        if let Err(e) = seepsph::output::write_atomic(path, text.as_bytes()) {
            eprintln!("error: writing {}: {e}", path.display());
            return ExitCode::from(1);
        }
    }
    ExitCode::SUCCESS
}

/// One bench run of backend `b` from a copy of `setup`'s state (in the caller's thread
/// pool: the CPU path's threads), or the exit code and message of its failure.
fn one_run(
    a: &BenchArgs,
    b: Backend,
    setup: &sim::Setup,
    dx: f64,
    cost: &seepsph::bench::cost::Cost,
) -> Result<seepsph::bench::BenchResult, (u8, String)> {
    let (params, n) = (setup.params, setup.state.len());
    let mut solver =
        make_solver(b, &a.gpu.options(), params, setup.state.clone()).map_err(|e| (2, e))?;
    solver.set_look_ahead(!a.no_look_ahead);
    if let Some(on) = a.reorder.choice() {
        solver.set_reorder(on);
    }
    let failed = |e: seepsph::solver::StepError| (1, format!("bench run failed: {e}"));
    let mut r =
        seepsph::bench::measure(solver.as_mut(), &params, dx, n, a.steps).map_err(failed)?;
    r.cost = Some(cost.clone());
    if a.passes {
        let step_s = r.wall_s / r.steps.max(1) as f64;
        r.passes =
            seepsph::bench::pass_times(solver.as_mut(), &params, seepsph::bench::PASS_REPS, step_s)
                .map_err(failed)?;
    }
    Ok(r)
}
