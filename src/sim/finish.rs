//! The end of a run: the final checkpoint (or, after a failure, the last good state as a
//! checkpoint and last_good.vtu/.pvd), the end VTU and the animation, and the flagship's
//! figures (montage.png, head_uplift.png).

use super::run_loop::{head, Ended};
use super::{write_checkpoint, Good, RunOptions};
use crate::seepage::PileAnswer;
use crate::solver::{Solver, StepError};
use std::path::PathBuf;

/// The end's outputs; returns the checkpoint written here, if any.
pub(super) fn finish(
    solver: &mut dyn Solver,
    opts: &mut RunOptions,
    ended: &mut Ended,
    pile: Option<&PileAnswer>,
) -> std::io::Result<Option<PathBuf>> {
    let (case, out) = (opts.case, opts.out);
    let mut checkpoint = None;
    if opts.control.checkpoint_every.is_some() {
        match &ended.error {
            None => {
                let g = Good {
                    snap: solver.snapshot(),
                    cursor: ended.end_cursor,
                    frames: std::mem::take(&mut ended.end_frames),
                };
                checkpoint = Some(write_checkpoint(&opts.control.spec, &g, out)?);
            }
            Some(e) => {
                // The last state that passed the checks (the last series row before the
                // failure; the start of the run when none), for `render` and ParaView.
                let g = ended.good.take().or_else(|| {
                    opts.control.resume.as_ref().map(|ck| Good {
                        snap: ck.solver.clone(),
                        cursor: ck.cursor,
                        frames: ck.frames.clone(),
                    })
                });
                // Before the first series row there is no checked state to keep.
                if let Some(g) = g {
                    checkpoint = Some(write_checkpoint(&opts.control.spec, &g, out)?);
                    let meta = crate::output::vtk::VtuMeta {
                        time: g.snap.time,
                        dx: case.resolution.dx,
                        head_difference: f64::NAN,
                        consts: crate::output::fields::FieldConsts::for_case(case, opts.derived.h),
                    };
                    crate::output::vtk::write_vtu(
                        &out.join("last_good.vtu"),
                        &g.snap.state.by_id(),
                        &meta,
                    )?;
                    // A one-file collection: `seepsph render DIR --pvd DIR/last_good.pvd`.
                    crate::output::vtk::write_pvd(
                        &out.join("last_good.pvd"),
                        &[(g.snap.time, "last_good.vtu".to_string())],
                    )?;
                    log::warn!("{e}: last good state at t = {} s saved", g.snap.time);
                }
            }
        }
    }
    let onset = ended
        .detector
        .as_ref()
        .and_then(|d| d.onset.as_ref().map(|o| o.0));
    if let Some(f) = opts.frames.as_deref_mut() {
        // The final (or failed) state for ParaView, and the animation (not in wall_s). A
        // lost GPU has no state left to read.
        if !matches!(ended.error, Some(StepError::Gpu { .. })) {
            let t = solver.time();
            let st = solver.state();
            f.end(st, t, head(&ended.probes, st))?;
        }
        f.finish()?;
        if ended.detector.is_some() && !f.frames.is_empty() {
            let pick = crate::render::figures::pick_frames(&f.frame_times, onset, 6);
            let paths: Vec<PathBuf> = pick.iter().map(|&i| f.frames[i].clone()).collect();
            // The onset panel: the first picked frame at or after the onset.
            let at_onset =
                onset.and_then(|t| pick.iter().position(|&i| f.frame_times[i] >= t - 1e-9));
            let png = out.join("montage.png");
            if let Err(e) = crate::render::figures::montage(&paths, &png, 3, 800, at_onset) {
                eprintln!("warning: montage.png not written: {e}");
            }
        }
    }
    if ended.detector.is_some() {
        let rows: Vec<[f64; 4]> = ended
            .history
            .iter()
            .map(|r| [r.t, r.head_difference, r.uplift, r.uplift_upstream])
            .collect();
        let title = format!("{}: head difference and prism uplift", case.name);
        let terzaghi = pile.map(|a| a.terzaghi_head_m);
        if let Err(e) = crate::render::figures::head_uplift_plot(
            &rows,
            onset,
            terzaghi,
            &title,
            &out.join("head_uplift.png"),
        ) {
            eprintln!("warning: head_uplift.png not written: {e}");
        }
    }
    Ok(checkpoint)
}
