//! `run --resume DIR`: what a checkpoint stores of its run (`RunSpec`), and the options of
//! the resumed run rebuilt from it, with only the new end, the threads and the checkpoint
//! interval taken from the command line.

use super::args::{CaseOverrides, FrameArgs, GpuArgs, RunArgs};
use clap::ValueEnum;
use seepsph::backend::Backend;
use seepsph::output::checkpoint::{self, Checkpoint};
use std::path::{Path, PathBuf};

/// What a checkpoint stores to rebuild its run (`run --resume`): the case text and every
/// option that shapes the run's numbers or outputs.
#[derive(serde::Serialize, serde::Deserialize, Clone, Debug)]
pub struct RunSpec {
    pub case_file: PathBuf,
    pub case_text: String,
    pub dx: Option<f64>,
    pub t_end: Option<f64>,
    #[serde(default)]
    pub rise_rate: Option<f64>,
    pub frame_every: Option<f64>,
    pub steps: Option<u64>,
    /// "cpu" or "gpu": the backend that ran (after any `auto` fallback).
    pub backend: String,
    pub adapter: Option<String>,
    pub gpu_backend: Option<String>,
    /// The adapter's name, checked on resume (bit-identical only on the same adapter).
    pub adapter_name: String,
    pub frame_width: u32,
    pub color_by: String,
    pub color_range: Option<Vec<f32>>,
    pub vtk: bool,
    /// The run's identity (run.json); absent in checkpoints from before run identities.
    #[serde(default)]
    pub run_id: Option<String>,
    /// The `--set` options as given (already applied to `case_text`).
    #[serde(default)]
    pub set: Vec<String>,
    /// `run.integrator` as the run resolved it; absent in checkpoints from before the
    /// leapfrog became the default (2026-12-23), whose runs without the key in their case
    /// text ran the predictor-corrector (`pin_defaults`).
    #[serde(default)]
    pub integrator: Option<String>,
    /// `run.cfl` as the run resolved it; absent in checkpoints from before the default
    /// changed to 0.4 (2026-12-25), whose runs without the key in their case text ran at 0.2.
    #[serde(default)]
    pub cfl: Option<f64>,
}

/// The default integrator before 2026-12-23, which an older checkpoint's run took where its
/// case text has no `run.integrator` and the checkpoint records none.
const OLD_DEFAULT_INTEGRATOR: &str = "predictor_corrector";
/// The default Courant number before 2026-12-25, likewise.
const OLD_DEFAULT_CFL: f64 = 0.2;

/// A resumed run keeps the scheme and the Courant number it ran with, whatever today's
/// defaults: where its case text has no `run.integrator` or `run.cfl`, the value the
/// checkpoint records (else the default of its time) is written into the text.
fn pin_defaults(spec: &mut RunSpec, path: &Path) -> Result<(), String> {
    let origin = path.display().to_string();
    let table: toml::Table = spec
        .case_text
        .parse()
        .map_err(|e| format!("{origin}: stored case text: {e}"))?;
    // Each key as the text gives it, else as the checkpoint records it, else as it was.
    let mut sets = Vec::new();
    let mut pin = |key: &str, recorded: Option<toml::Value>, old: toml::Value| match table
        .get("run")
        .and_then(|r| r.get(key))
    {
        Some(v) => v.clone(),
        None => {
            let v = recorded.unwrap_or(old);
            sets.push(format!("run.{key}={v}"));
            v
        }
    };
    let integrator = pin(
        "integrator",
        spec.integrator.clone().map(toml::Value::String),
        toml::Value::String(OLD_DEFAULT_INTEGRATOR.into()),
    );
    let cfl = pin(
        "cfl",
        spec.cfl.map(toml::Value::Float),
        toml::Value::Float(OLD_DEFAULT_CFL),
    );
    if !sets.is_empty() {
        spec.case_text = seepsph::case::apply_sets(&spec.case_text, &origin, &sets)
            .map_err(|e| e.to_string())?;
    }
    spec.integrator = integrator.as_str().map(str::to_string);
    spec.cfl = cfl.as_float();
    Ok(())
}

/// `run --resume DIR`: the newest valid checkpoint of DIR and the options it stores, with
/// the new end (`--steps`, `--t-end`), `--threads` and `--checkpoint-every` from the command
/// line; any other option is refused (the run keeps the options it was started with).
pub fn resume_opts(dir: &Path, cli: RunArgs) -> Result<(RunArgs, Checkpoint), String> {
    let mut fixed = Vec::new();
    if cli.case.is_some() {
        fixed.push("CASE");
    }
    if cli.over.dx.is_some() {
        fixed.push("--dx");
    }
    if cli.over.rise_rate.is_some() {
        fixed.push("--rise-rate");
    }
    if !cli.over.set.is_empty() {
        fixed.push("--set");
    }
    if cli.out.is_some() {
        fixed.push("--out");
    }
    if cli.force {
        fixed.push("--force");
    }
    if cli.backend != Backend::Auto {
        fixed.push("--backend");
    }
    if cli.gpu.adapter.is_some() || cli.gpu.gpu_backend.is_some() {
        fixed.push("--adapter/--gpu-backend");
    }
    if cli.frame_every.is_some() || cli.vtk || cli.frame.color_range.is_some() {
        fixed.push("--frame-every/--vtk/--color-range");
    }
    if !fixed.is_empty() {
        return Err(format!(
            "{} cannot be given with --resume: a resumed run keeps the case and options it was \
             started with (stored in its checkpoint); only --steps, --t-end, --threads and \
             --checkpoint-every may change",
            fixed.join(", ")
        ));
    }
    let (path, ck, warnings) = checkpoint::newest_valid(dir).map_err(|e| e.to_string())?;
    for w in warnings {
        eprintln!("{w}; using an older one");
    }
    let mut spec: RunSpec = serde_json::from_str(&ck.spec)
        .map_err(|e| format!("{}: unreadable run options: {e}", path.display()))?;
    super::folder::check_one_run(dir, &path, &spec, &ck)?;
    pin_defaults(&mut spec, &path)?;
    eprintln!(
        "notice: resuming {} from {} (step {}, t = {:.6} s)",
        spec.case_file.display(),
        path.display(),
        ck.solver.steps,
        ck.solver.time
    );
    if let Some(n) = cli.steps.filter(|&n| n < ck.solver.steps) {
        return Err(format!(
            "`--steps` = {n} is before the checkpoint (step {}): the new end counts from the \
             run's start",
            ck.solver.steps
        ));
    }
    if let Some(t) = cli.over.t_end.filter(|&t| t < ck.solver.time) {
        return Err(format!(
            "`--t-end` = {t} is before the checkpoint (t = {} s): the new end counts from the \
             run's start",
            ck.solver.time
        ));
    }
    let color_by = <seepsph::render::ColorBy as ValueEnum>::from_str(&spec.color_by, false)
        .map_err(|e| format!("{}: colour mode: {e}", path.display()))?;
    let new_end = cli.steps.is_some() || cli.over.t_end.is_some();
    let opts = RunArgs {
        case: Some(spec.case_file.clone()),
        over: CaseOverrides {
            dx: spec.dx,
            t_end: cli.over.t_end.or(spec.t_end),
            rise_rate: spec.rise_rate,
            set: spec.set.clone(),
        },
        resume: None,
        force: false,
        checkpoint_every: cli.checkpoint_every,
        out: Some(dir.to_path_buf()),
        backend: if spec.backend == "gpu" {
            Backend::Gpu
        } else {
            Backend::Cpu
        },
        gpu: GpuArgs {
            adapter: spec.adapter.clone(),
            gpu_backend: spec.gpu_backend.clone(),
        },
        steps: if new_end { cli.steps } else { spec.steps },
        frame_every: spec.frame_every,
        threads: cli.threads,
        frame: FrameArgs {
            frame_width: spec.frame_width,
            color_by,
            color_range: spec.color_range.clone(),
        },
        vtk: spec.vtk,
    };
    Ok((
        opts,
        Checkpoint {
            spec: serde_json::to_string(&spec).expect("spec serialises"),
            ..ck
        },
    ))
}
