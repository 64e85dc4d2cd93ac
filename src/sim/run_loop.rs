//! The run loop: from the start (or a checkpoint) to the end time or step count, landing on
//! every output time (a series.csv row, the failure detector, a checkpoint when due) and
//! frame time, stopping at the first failed check or an interruption.

use super::failure::FailureDetector;
use super::probes::Probes;
use super::progress::ProgressLog;
use super::summary::{counts, read_series_rows};
use super::{write_checkpoint, Good, RunOptions};
use crate::output::checkpoint::LoopCursor;
use crate::output::{Counts, SeriesRow, SeriesWriter};
use crate::render::output::FrameOutput;
use crate::solver::{Solver, StepError};
use crate::state::State;
use std::path::PathBuf;
use std::time::Instant;

/// Where the loop stopped, and what the end of the run needs of it.
pub(super) struct Ended {
    pub error: Option<StepError>,
    pub interrupted: bool,
    /// The run ended `failure.stop_after` past the onset.
    pub stopped_after_onset: bool,
    /// The last checkpoint the loop wrote.
    pub checkpoint: Option<PathBuf>,
    /// The last state that passed the checks (with checkpoints on).
    pub good: Option<Good>,
    /// The end state's cursor and frame cursor, taken before the extra final row.
    pub end_cursor: LoopCursor,
    pub end_frames: String,
    /// Wall time of the runs before a resume, and of this one [s].
    pub wall_before: f64,
    pub wall: f64,
    /// Every row, for the figures and summary.json `erosion` and `piping`.
    pub history: Vec<SeriesRow>,
    pub detector: Option<FailureDetector>,
    pub probes: Probes,
    pub particles: Counts,
}

/// The head difference of a state, for the frames' captions (None without level probes).
pub(super) fn head(probes: &Probes, st: &State) -> Option<f64> {
    probes
        .levels
        .map(|_| probes.row(st, 0.0, 0.0, 0).head_difference)
}

/// The frame due at `t`, then the frame cursor moved past it: frame times are k * every,
/// and one within `eps` of `t` shares its landing.
fn draw_frame(
    frames: &mut Option<&mut FrameOutput>,
    solver: &mut dyn Solver,
    probes: &Probes,
    t: f64,
    (eps, every): (f64, f64),
    (k_frame, next_frame): (&mut u64, &mut f64),
) -> std::io::Result<()> {
    if let Some(f) = frames.as_deref_mut() {
        let st = solver.state();
        f.frame(st, t, head(probes, st))?;
    }
    while *next_frame <= t + eps {
        *k_frame += 1;
        *next_frame = *k_frame as f64 * every;
    }
    Ok(())
}

pub(super) fn run_loop(solver: &mut dyn Solver, opts: &mut RunOptions) -> std::io::Result<Ended> {
    let RunOptions {
        case,
        params,
        limits,
        out,
        progress,
        frames,
        control,
        derived,
        progress_lines,
        ..
    } = opts;
    let (case, params, limits, out, progress) = (*case, *params, *limits, *out, *progress);
    let progress_lines = *progress_lines && !progress;
    std::fs::create_dir_all(out)?;
    let resume = control.resume.as_ref();
    if let Some(ck) = resume {
        solver
            .restore(&ck.solver)
            .map_err(|e| std::io::Error::other(format!("resuming: {e}")))?;
    }
    let mut series = match resume {
        None => SeriesWriter::create(&out.join("series.csv"))?,
        Some(ck) => SeriesWriter::append(&out.join("series.csv"), ck.cursor.series_len)?,
    };
    let probes = Probes::new(case, params);
    let particles = counts(solver.state());
    log::info!(
        "{}: {} particles on {} ({}), dt0 = {:.3e} s",
        case.name,
        particles.total,
        solver.backend(),
        solver.adapter().name,
        derived.dt_initial
    );
    let interval = case.run.output_interval;
    let mut detector = case
        .failure
        .clone()
        .map(|f| FailureDetector::new(f, case.resolution.dx));
    // Every row, for the figures and summary.json `erosion` and `piping`.
    let mut history: Vec<SeriesRow> = Vec::new();
    if resume.is_some() {
        // The rows before the checkpoint (series.csv, cut back to them): the head and uplift
        // history of the figures, and the detector's state, as the uninterrupted run had it.
        for row in read_series_rows(&out.join("series.csv"))? {
            history.push(row);
            if let Some(d) = detector.as_mut() {
                d.update(&row);
            }
        }
    }
    // Set by a row that ends `failure.stop_after` past the onset.
    let stop_due = std::cell::Cell::new(false);
    // A series row of the solver's current state, with the inflow/outflow masses; it also
    // feeds the failure detector.
    let mut make_row = |solver: &mut dyn Solver, t: f64, dt: f64, n: u64| -> SeriesRow {
        let flow = solver.flow();
        let mut row = probes.row(solver.state(), t, dt, n);
        row.mass_in = flow.spawned as f64 * probes.mass_w;
        row.mass_out = flow.removed as f64 * probes.mass_w;
        history.push(row);
        if let Some(d) = detector.as_mut() {
            if d.update(&row) {
                log::info!(
                    "heave onset at t = {:.3} s, head difference {:.4} m",
                    t,
                    row.head_difference
                );
            }
            stop_due.set(d.stop_due(t));
        }
        row
    };
    if resume.is_none() {
        series.write(&make_row(solver, 0.0, 0.0, 0))?;
    }
    let mut next_out = interval;
    // Frame times k * every; within `eps` of an output time they share its landing.
    let every = frames.as_ref().map(|f| f.every()).unwrap_or(0.0);
    let eps = 1e-6
        * if every > 0.0 {
            every.min(interval)
        } else {
            interval
        };
    let mut k_frame = 1u64;
    let mut next_frame = if every > 0.0 { every } else { f64::INFINITY };
    if resume.is_none() {
        if let Some(f) = frames.as_deref_mut() {
            let st = solver.state();
            f.frame(st, 0.0, head(&probes, st))?;
        }
    }
    let mut last_row_step = 0u64;
    let mut wall_before = 0.0;
    if let Some(ck) = resume {
        let c = ck.cursor;
        (next_out, next_frame, k_frame, last_row_step) =
            (c.next_out, c.next_frame, c.k_frame, c.last_row_step);
        wall_before = c.wall_s;
    }
    let frames_json = |f: &Option<&mut FrameOutput>| {
        f.as_ref()
            .map(|f| serde_json::to_string(&f.cursor()).expect("frame cursor serialises"))
            .unwrap_or_default()
    };
    let checkpoints = control.checkpoint_every.is_some();
    let ck_every = control.checkpoint_every.unwrap_or(f64::INFINITY);
    let mut last_ck = Instant::now();
    let mut checkpoint: Option<PathBuf> = None;
    let mut good: Option<Good> = None;
    let mut interrupted = false;
    let mut stopped_after_onset = false;
    let bar = if progress {
        let b = indicatif::ProgressBar::new(if limits.max_steps > 0 {
            limits.max_steps
        } else {
            (limits.t_end * 1e6) as u64
        });
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30.cyan/blue} {percent:>3}% {msg} ETA {eta}",
            )
            .unwrap(),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    // How far the run is: by steps with a step limit, else by simulated time.
    let fraction = |t: f64, n: u64| {
        if limits.max_steps > 0 {
            n as f64 / limits.max_steps as f64
        } else {
            t / limits.t_end
        }
    };
    let mut lines = progress_lines
        .then(|| ProgressLog::new(fraction(solver.time(), solver.steps()), solver.steps()));
    let t0 = Instant::now();
    let mut error = None;
    let max_steps = if limits.max_steps > 0 {
        limits.max_steps
    } else {
        u64::MAX
    };
    let t_end = if limits.max_steps > 0 {
        f64::INFINITY
    } else {
        limits.t_end
    };
    let cursor_now =
        |next_out, next_frame, k_frame, last_row_step, series: &SeriesWriter| LoopCursor {
            next_out,
            next_frame,
            k_frame,
            last_row_step,
            series_len: series.len(),
            wall_s: wall_before + t0.elapsed().as_secs_f64(),
        };
    while solver.time() < t_end && solver.steps() < max_steps {
        let mut target = next_out.min(t_end);
        if next_frame < target - eps {
            target = next_frame;
        }
        let result = solver.advance(target, max_steps).and_then(|_| {
            if solver.time() >= next_out
                || solver.time() >= next_frame - eps
                || solver.steps() >= max_steps
            {
                solver.check()
            } else {
                Ok(())
            }
        });
        let (t, n) = (solver.time(), solver.steps());
        let last_dt = solver.dt_stats().2;
        if let Err(e) = result {
            // Keep the last state in the series so the user sees where it went wrong.
            let gpu_lost = matches!(e, StepError::Gpu { .. });
            if !gpu_lost {
                let row = make_row(solver, t, last_dt, n);
                series.write(&row)?;
            }
            error = Some(e);
            break;
        }
        if t >= next_out {
            let row = make_row(solver, t, last_dt, n);
            series.write(&row)?;
            last_row_step = n;
            while next_out <= t {
                next_out += interval;
            }
            if checkpoints {
                // The state of this row passed the checks: the last good state. A frame due
                // at this time is drawn first, so the frame cursor stored includes it.
                let due = last_ck.elapsed().as_secs_f64() >= ck_every;
                let frame_now = t >= next_frame - eps;
                if frame_now {
                    let cursor = (&mut k_frame, &mut next_frame);
                    draw_frame(frames, solver, &probes, t, (eps, every), cursor)?;
                }
                let g = Good {
                    snap: solver.snapshot(),
                    cursor: cursor_now(next_out, next_frame, k_frame, last_row_step, &series),
                    frames: frames_json(frames),
                };
                if due {
                    checkpoint = Some(write_checkpoint(&control.spec, &g, out)?);
                    last_ck = Instant::now();
                }
                good = Some(g);
            }
        }
        if t >= next_frame - eps {
            let cursor = (&mut k_frame, &mut next_frame);
            draw_frame(frames, solver, &probes, t, (eps, every), cursor)?;
        }
        if last_row_step == n && stop_due.get() {
            log::info!("run ends at t = {t:.3} s, failure.stop_after past the onset");
            stopped_after_onset = true;
            break;
        }
        if let Some(log) = lines.as_mut() {
            if let Some(l) = log.line(t, n, fraction(t, n)) {
                eprintln!("{l}");
            }
        }
        if progress {
            let el = t0.elapsed().as_secs_f64();
            bar.set_position(if limits.max_steps > 0 {
                n
            } else {
                (t * 1e6) as u64
            });
            bar.set_message(format!(
                "t = {t:.4} s, {n} steps, {:.0} steps/s",
                n as f64 / el.max(1e-9)
            ));
        }
        if crate::interrupt::requested() {
            interrupted = true;
            break;
        }
    }
    // The end state as a checkpoint: with its series length and frame cursor taken before
    // the extra final row and the end VTU below, which a resumed run replaces.
    let mut end_cursor = cursor_now(next_out, next_frame, k_frame, last_row_step, &series);
    let end_frames = frames_json(frames);
    if interrupted && error.is_none() {
        // The state the interrupted step left has not been checked yet (GPU).
        if let Err(e) = solver.check() {
            error = Some(e);
        }
    }
    if error.is_none() && last_row_step != solver.steps() {
        // The final state, when the run stopped between output times (--steps).
        let (t, n) = (solver.time(), solver.steps());
        let last_dt = solver.dt_stats().2;
        let row = make_row(solver, t, last_dt, n);
        series.write(&row)?;
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    end_cursor.wall_s = wall_before + wall;
    Ok(Ended {
        error,
        interrupted,
        stopped_after_onset,
        checkpoint,
        good,
        end_cursor,
        end_frames,
        wall_before,
        wall,
        history,
        detector,
        probes,
        particles,
    })
}
