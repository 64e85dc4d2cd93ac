//! `seepsph sweep CASE --vary KEY=V1,V2,... --out DIR` (the runs of a study, `--jobs` at a
//! time, or a Slurm job array with `--slurm`) and `seepsph collect DIR` (sweep.csv and the
//! design chart). Each run is this binary run as a child process into its own run folder, so
//! it behaves, checkpoints and resumes exactly as `seepsph run`.

use super::args::{CollectArgs, SweepArgs};
use seepsph::case;
use seepsph::sweep::{self, Manifest, RunState, Vary};
use std::path::Path;
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::Instant;

/// The plan, checked before anything runs or is written: every run's case is validated.
fn plan(a: &SweepArgs) -> Result<Manifest, String> {
    if a.vary.is_empty() {
        return Err("`--vary` is required: KEY=V1,V2,... at least once".into());
    }
    if a.jobs == 0 {
        return Err("`--jobs` = 0: must be at least 1".into());
    }
    let vary: Vec<Vary> = a
        .vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<_, _>>()?;
    let mut options = vec!["--backend".to_string(), a.backend.clone()];
    let mut push = |name: &str, v: Option<String>| {
        if let Some(v) = v {
            options.extend([name.to_string(), v]);
        }
    };
    push("--dx", a.dx.map(|v| v.to_string()));
    push("--t-end", a.t_end.map(|v| v.to_string()));
    push("--steps", a.steps.map(|v| v.to_string()));
    push("--frame-every", a.frame_every.map(|v| v.to_string()));
    push(
        "--checkpoint-every",
        a.checkpoint_every.map(|v| v.to_string()),
    );
    if a.vtk {
        options.push("--vtk".into());
    }
    let m = sweep::plan(&a.case.display().to_string(), &vary, &a.set, &options);
    for r in &m.runs {
        let sets: Vec<String> = m.set.iter().chain(&r.set).cloned().collect();
        let over = case::Overrides {
            t_end: a.t_end,
            dx: a.dx,
            frame_every: a.frame_every,
            rise_rate: None,
        };
        case::read_with_sets(&a.case, &sets)
            .and_then(|t| case::parse_validated(&t, &a.case.display().to_string(), &over))
            .map_err(|e| format!("run {}: {e}", r.name))?;
    }
    Ok(m)
}

pub fn sweep(a: &SweepArgs) -> ExitCode {
    let m = match plan(a) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let dir = &a.out;
    match sweep::read_manifest(dir) {
        Some(Ok(old)) if old != m => {
            eprintln!(
                "error: `--out` = {}: it holds another sweep (its {} differs: case {}, {} runs); \
                 give another --out",
                dir.display(),
                sweep::MANIFEST,
                old.case,
                old.runs.len()
            );
            return ExitCode::from(2);
        }
        Some(Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        _ => {}
    }
    if let Err(e) = super::folder::writable(dir).and_then(|_| {
        sweep::write_manifest(dir, &m).map_err(|e| format!("writing {}: {e}", dir.display()))
    }) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let bin = std::env::current_exe().unwrap_or_else(|_| "seepsph".into());
    if a.slurm {
        let dir_abs = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.clone());
        let cwd = std::env::current_dir().unwrap_or_default();
        let text = sweep::sbatch(&m, &dir_abs, &bin, &cwd, &a.sbatch);
        let path = dir.join("sweep.sbatch");
        if let Err(e) = seepsph::output::write_atomic(&path, text.as_bytes()) {
            eprintln!("error: writing {}: {e}", path.display());
            return ExitCode::from(1);
        }
        println!(
            "{}: a job array of {} runs; submit it with `sbatch {}`, then `seepsph collect {}`",
            path.display(),
            m.runs.len(),
            path.display(),
            dir.display()
        );
        return ExitCode::SUCCESS;
    }
    run_all(&m, dir, &bin, a.jobs)
}

/// Run the sweep's runs, `jobs` at a time, the cores split between them.
fn run_all(m: &Manifest, dir: &Path, bin: &Path, jobs: usize) -> ExitCode {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs).max(1).to_string();
    let total = m.runs.len();
    let mut queue: Vec<usize> = (0..total).collect();
    queue.reverse();
    let mut running: Vec<(usize, Child, Instant)> = Vec::new();
    let (mut failed, mut interrupted) = (0usize, 0usize);
    let t0 = Instant::now();
    loop {
        while running.len() < jobs {
            let Some(k) = queue.pop() else { break };
            let r = &m.runs[k];
            let state = sweep::state(&dir.join(&r.name));
            let Some(mut args) = sweep::run_args(m, r, dir, state) else {
                println!("sweep [{}/{total}] {}: done already", k + 1, r.name);
                continue;
            };
            let how = if state == RunState::Resume {
                "resumed from its checkpoint"
            } else {
                "started"
            };
            args.extend(["--threads".into(), threads.clone()]);
            let log = dir.join(format!("{}.log", r.name));
            let files = std::fs::File::create(&log).and_then(|f| Ok((f.try_clone()?, f)));
            let Ok((o, e)) = files else {
                eprintln!("error: creating {}", log.display());
                return ExitCode::from(1);
            };
            match Command::new(bin)
                .args(&args)
                .stdout(Stdio::from(o))
                .stderr(Stdio::from(e))
                .spawn()
            {
                Ok(child) => {
                    println!(
                        "sweep [{}/{total}] {}: {how} (log {})",
                        k + 1,
                        r.name,
                        log.display()
                    );
                    running.push((k, child, Instant::now()));
                }
                Err(e) => {
                    eprintln!("error: starting {}: {e}", bin.display());
                    return ExitCode::from(1);
                }
            }
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
        let mut i = 0;
        while i < running.len() {
            let Ok(Some(status)) = running[i].1.try_wait() else {
                i += 1;
                continue;
            };
            let (k, _, start) = running.remove(i);
            let r = &m.runs[k];
            let took = start.elapsed().as_secs_f64();
            let line = match status.code() {
                Some(0) => result_line(&dir.join(&r.name)),
                Some(3) => {
                    interrupted += 1;
                    "interrupted (checkpoint written; run the sweep again to resume)".into()
                }
                c => {
                    failed += 1;
                    format!(
                        "failed (exit {c:?}), see {}.log",
                        dir.join(&r.name).display()
                    )
                }
            };
            println!(
                "sweep [{}/{total}] {}: {line} in {took:.1} s",
                k + 1,
                r.name
            );
        }
    }
    println!(
        "sweep: {total} runs, {failed} failed, {interrupted} interrupted, {:.1} s; `seepsph collect {}` for the table and chart",
        t0.elapsed().as_secs_f64(),
        dir.display()
    );
    ExitCode::from(if interrupted > 0 {
        3
    } else if failed > 0 {
        1
    } else {
        0
    })
}

/// The finished run's answer in a few words.
fn result_line(run: &Path) -> String {
    let s: serde_json::Value = std::fs::read_to_string(run.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    let mut l = s["status"].as_str().unwrap_or("?").to_string();
    if let Some(h) = s["failure"]["head_difference_m"].as_f64() {
        l += &format!(", onset at dh = {h:.4} m");
    } else if !s["failure"].is_null() {
        l += ", no onset";
    }
    if let Some(h) = s["sheet_pile"]["terzaghi_head_m"].as_f64() {
        l += &format!(" (Terzaghi {h:.4} m)");
    }
    l
}

pub fn collect(a: &CollectArgs) -> ExitCode {
    match sweep::collect::collect(&a.dir) {
        Ok(c) => {
            for w in &c.warnings {
                eprintln!("warning: {w}");
            }
            println!("{} and {}", c.csv.display(), c.chart.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
