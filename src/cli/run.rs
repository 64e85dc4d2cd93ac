//! `seepsph run CASE` (and `run --resume DIR`): the case with its overrides, the backend
//! chosen, the frames and checkpoints set up, the run, and its one-line result.

use super::args::RunArgs;
use super::resume::RunSpec;
use clap::ValueEnum;
use seepsph::backend;
use seepsph::case::{self, Overrides};
use seepsph::output::checkpoint::Checkpoint;
use seepsph::output::identity;
use seepsph::sim::{self, RunLimits};
use std::io::IsTerminal;
use std::process::ExitCode;

/// `seepsph run`: a new run, or the run in `--resume DIR` continued.
pub fn run(args: RunArgs) -> ExitCode {
    match args.resume.clone() {
        None => run_cmd(args, None),
        Some(dir) => match super::resume::resume_opts(&dir, args) {
            Ok((opts, ck)) => run_cmd(opts, Some(ck)),
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
    }
}

/// `seepsph run` (new, or resumed from `ck`).
fn run_cmd(o: RunArgs, ck: Option<Checkpoint>) -> ExitCode {
    let resumed_spec: Option<RunSpec> =
        ck.as_ref().and_then(|c| serde_json::from_str(&c.spec).ok());
    let case_path = o.case.clone().unwrap_or_default();
    // A resumed run reads the case text stored in its checkpoint, not the file (which may
    // have changed since).
    let case_text = match &resumed_spec {
        None => case::read_with_sets(&case_path, &o.over.set),
        Some(spec) => Ok(spec.case_text.clone()),
    };
    let case_text = match case_text {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let over = Overrides {
        t_end: o.over.t_end,
        dx: o.over.dx,
        frame_every: o.frame_every,
        rise_rate: o.over.rise_rate,
    };
    let c = match case::parse_validated(&case_text, &case_path.display().to_string(), &over) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for w in c.warnings() {
        eprintln!("warning: {w}");
    }
    let style = match o.frame.style() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if !(o.checkpoint_every >= 0.0 && o.checkpoint_every.is_finite()) {
        eprintln!(
            "error: `--checkpoint-every` = {}: must be a number of seconds >= 0 (0 = at every \
             series row)",
            o.checkpoint_every
        );
        return ExitCode::from(2);
    }
    if let Some(n) = o.threads {
        if n == 0 {
            eprintln!("error: `--threads` = 0: must be at least 1");
            return ExitCode::from(2);
        }
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    if o.steps == Some(0) {
        eprintln!("error: `--steps` = 0: must be at least 1");
        return ExitCode::from(2);
    }
    let out = o.out.clone().unwrap_or_else(|| sim::default_out(&c));
    // Decided before the particles are built on the host: a case over the GPU's buffer
    // limits may need gigabytes.
    let grid = seepsph::solver::grid::GridSpec::for_case(&c);
    let req = seepsph::gpu::Requirements {
        particles: case::estimate_particles(&c).ceil() as usize,
        cells: (grid.nx as usize) * (grid.ny as usize) + 1,
    };
    let backend = match backend::choose(o.backend, &o.gpu.options(), Some(&req)) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let setup = sim::setup(&c);
    let params = setup.params;
    let mut solver = match backend::make_solver(backend, &o.gpu.options(), params, setup.state) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let adapter_name = solver.adapter().name;
    if let Some(spec) = &resumed_spec {
        if spec.adapter_name != adapter_name && spec.backend == "gpu" {
            eprintln!(
                "warning: the run started on adapter {:?}, it continues on {adapter_name:?}: \
                 the continuation is not bit-identical to an uninterrupted run",
                spec.adapter_name
            );
        }
    }
    let mut spec = RunSpec {
        case_file: case_path.clone(),
        case_text,
        dx: o.over.dx,
        t_end: o.over.t_end,
        rise_rate: o.over.rise_rate,
        frame_every: o.frame_every,
        steps: o.steps,
        backend: solver.backend().to_string(),
        adapter: o.gpu.adapter.clone(),
        gpu_backend: o.gpu.gpu_backend.clone(),
        adapter_name: resumed_spec
            .as_ref()
            .map(|s| s.adapter_name.clone())
            .unwrap_or(adapter_name),
        frame_width: o.frame.frame_width,
        color_by: o
            .frame
            .color_by
            .to_possible_value()
            .map(|v| v.get_name().to_string())
            .unwrap_or_default(),
        color_range: o.frame.color_range.clone(),
        vtk: o.vtk,
        run_id: resumed_spec.as_ref().and_then(|s| s.run_id.clone()),
        set: o.over.set.clone(),
        integrator: Some(c.run.integrator.clone()),
        cfl: Some(c.run.cfl),
    };
    // A new run takes its folder (refusing another run's files unless --force) and gets its
    // identity; a resumed one keeps the identity its checkpoint has.
    if let Err(e) = super::folder::writable(&out) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    if resumed_spec.is_none() {
        let options = serde_json::to_string(&spec).expect("spec serialises");
        let id = identity::RunIdentity {
            run_id: identity::new_id(&spec.case_text, &options),
            case: c.name.clone(),
            case_file: case_path.display().to_string(),
            started_utc: seepsph::validate::utc_now(),
        };
        if let Err(e) = super::folder::claim(&out, o.force, &id) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        spec.run_id = Some(id.run_id);
    }
    let limits = RunLimits {
        t_end: c.run.t_end,
        max_steps: o.steps.unwrap_or(c.run.max_steps),
    };
    if let Err(e) = seepsph::interrupt::install() {
        eprintln!("warning: {e}; Ctrl-C will stop the run without a checkpoint");
    }
    let progress = std::io::stderr().is_terminal();
    let frame_opts = seepsph::render::output::FrameOptions {
        every: c.run.frame_every,
        style,
        vtk: o.vtk,
        gpu: o.gpu.options(),
    };
    let want_frames = c.run.frame_every > 0.0 || o.vtk;
    let consts = seepsph::output::fields::FieldConsts::for_case(&c, setup.derived.h);
    let mut frames = match (&ck, want_frames) {
        (_, false) => None,
        (None, true) => Some(
            seepsph::render::output::FrameOutput::new(&out, &c.name, c.resolution.dx, frame_opts)
                .with_consts(consts),
        ),
        (Some(ck), true) => {
            let cursor = serde_json::from_str(&ck.frames).unwrap_or_default();
            match seepsph::render::output::FrameOutput::resumed(
                &out,
                &c.name,
                c.resolution.dx,
                frame_opts,
                cursor,
            )
            .map(|f| f.with_consts(consts))
            {
                Ok(f) => Some(f),
                Err(e) => {
                    eprintln!("error: resuming the frames in {}: {e}", out.display());
                    return ExitCode::from(1);
                }
            }
        }
    };
    let control = sim::Control {
        checkpoint_every: Some(o.checkpoint_every),
        spec: serde_json::to_string(&spec).expect("spec serialises"),
        resume: ck,
        run_id: spec.run_id.clone(),
    };
    let mut opts = sim::RunOptions::new(&c, &case_path, setup.derived, &params, limits, &out);
    opts.progress = progress;
    opts.progress_lines = !progress;
    opts.set = spec.set.clone();
    opts.frames = frames.as_mut();
    opts.control = control;
    match sim::run(solver.as_mut(), opts) {
        Ok(r) => {
            if let Some(f) = frames.as_ref().filter(|f| !f.frame_ms.is_empty()) {
                let ms: f64 = f.frame_ms.iter().sum::<f64>() / f.frame_ms.len() as f64;
                println!(
                    "{} frames ({:.0} ms each) in {}",
                    f.frame_ms.len(),
                    ms,
                    out.join("frames").display()
                );
            }
            let s = &r.summary;
            println!(
                "{}: {} steps to t = {:.4} s in {:.2} s ({:.3e} particle-steps/s, {} particles) -> {}",
                s.case,
                s.steps,
                s.t_end,
                s.wall_s,
                s.particle_steps_per_s,
                s.particles.total,
                out.display()
            );
            for line in super::answer::answer(s) {
                println!("  {line}");
            }
            let ck = r
                .checkpoint
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "none".into());
            match r.error {
                None if r.interrupted => {
                    eprintln!(
                        "interrupted at step {}, t = {:.6} s; checkpoint {ck}; continue with \
                         `seepsph run --resume {}`",
                        s.steps,
                        s.t_end,
                        out.display()
                    );
                    ExitCode::from(seepsph::interrupt::EXIT_INTERRUPTED)
                }
                None => ExitCode::SUCCESS,
                Some(e) => {
                    eprintln!("error: run failed: {e}");
                    if r.checkpoint.is_some() {
                        eprintln!(
                            "the last good state is in {ck} and {} (ParaView)",
                            out.join("last_good.vtu").display()
                        );
                    }
                    ExitCode::from(1)
                }
            }
        }
        Err(e) => {
            // ENOSPC, EFBIG (a file-size limit), EDQUOT: the run can go on once there is room.
            let full = matches!(e.raw_os_error(), Some(28 | 27 | 122));
            let hint = if full {
                format!(
                    " (the disk is full or a file-size limit was reached: free space, then \
                     continue with `seepsph run --resume {}`)",
                    out.display()
                )
            } else {
                String::new()
            };
            eprintln!("error: writing outputs in {}: {e}{hint}", out.display());
            ExitCode::from(1)
        }
    }
}
