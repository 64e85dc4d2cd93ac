//! `seepsph render DIR`: the frames and the animation of a run drawn again from its VTK
//! files (DIR/particles.pvd), with another style if asked; no simulation.

use super::args::RenderArgs;
use std::process::ExitCode;

/// `seepsph render DIR`: frames and the animation from DIR/particles.pvd.
pub fn render(a: &RenderArgs) -> ExitCode {
    let (dir, frame, gpu) = (a.dir.as_path(), &a.frame, &a.gpu);
    let (frames, gif, pvd) = (a.frames.clone(), a.gif.clone(), a.pvd.clone());
    use seepsph::output::vtk::{read_pvd, read_vtu};
    use seepsph::render::{fields, view_of, FrameInfo, Renderer};
    let mut style = match frame.style() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let pvd = pvd.unwrap_or_else(|| dir.join("particles.pvd"));
    let entries = match read_pvd(&pvd) {
        Ok(e) if !e.is_empty() => e,
        Ok(_) => {
            eprintln!("error: {} lists no files", pvd.display());
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!(
                "error: reading {}: {e} (run with --vtk to save particle states)",
                pvd.display()
            );
            return ExitCode::from(2);
        }
    };
    // The case name from summary.json, else the folder name.
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    let case = summary
        .as_ref()
        .and_then(|v| v.get("case").and_then(|c| c.as_str()).map(String::from))
        .unwrap_or_else(|| {
            dir.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
    let mut r = match Renderer::new(&gpu.options()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let fdir = frames.unwrap_or_else(|| dir.join("frames"));
    if let Err(e) = std::fs::create_dir_all(&fdir) {
        eprintln!("error: creating {}: {e}", fdir.display());
        return ExitCode::from(1);
    }
    seepsph::render::output::remove_numbered(&fdir, "frame_", ".png");
    // Field modes: the range over the whole run (all files are there), unless given.
    if style.color_by != seepsph::render::ColorBy::Phase && style.range.is_none() {
        let mut range: Option<(f32, f32)> = None;
        for (_, path) in &entries {
            let Ok((st, meta)) = read_vtu(path) else {
                continue;
            };
            let values = fields::field_values(&st, style.color_by, meta.dx);
            if let Some((lo, hi)) = fields::range_of(&values, style.color_by) {
                range = Some(match range {
                    None => (lo, hi),
                    Some((a, b)) => (a.min(lo), b.max(hi)),
                });
            }
        }
        style.range = range;
    }
    let mut view = None;
    let mut written = Vec::new();
    let t0 = std::time::Instant::now();
    for (k, (t, path)) in entries.iter().enumerate() {
        let (st, meta) = match read_vtu(path) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: reading {}: {e}", path.display());
                return ExitCode::from(1);
            }
        };
        let dx = meta.dx;
        let v = *view.get_or_insert_with(|| view_of(&st, dx));
        let values = if style.color_by == seepsph::render::ColorBy::Phase {
            Vec::new()
        } else {
            fields::field_values(&st, style.color_by, dx)
        };
        if style.color_by != seepsph::render::ColorBy::Phase && style.range.is_none() {
            style.range = fields::range_of(&values, style.color_by);
        }
        let info = FrameInfo {
            case: case.clone(),
            time: *t,
            head_difference: meta
                .head_difference
                .is_finite()
                .then_some(meta.head_difference),
        };
        let img = r.frame(&st, dx, v, &style, &info, &values);
        let out = fdir.join(format!("frame_{k:06}.png"));
        if let Err(e) = seepsph::render::save_png_atomic(&img, &out) {
            eprintln!("error: writing {}: {e}", out.display());
            return ExitCode::from(1);
        }
        written.push(out);
    }
    // The animation of a run that ended well without a heave onset is named after its
    // case; one that failed, heaved, or has no summary.json is `failure.gif`.
    let nothing_failed = summary.as_ref().is_some_and(|s| {
        s["status"] == "ok" && (s["failure"].is_null() || s["failure"]["detected"] == false)
    });
    let gif = gif.unwrap_or_else(|| {
        let name = match nothing_failed && !case.is_empty() {
            true => format!("{case}.gif"),
            false => "failure.gif".into(),
        };
        dir.join(name)
    });
    if let Err(e) = seepsph::render::write_gif(
        &written,
        &gif,
        seepsph::render::output::GIF_WIDTH,
        seepsph::render::output::GIF_DELAY_MS,
    ) {
        eprintln!("error: writing {}: {e}", gif.display());
        return ExitCode::from(1);
    }
    println!(
        "{} frames in {} ({:.0} ms each), {} on {}",
        written.len(),
        fdir.display(),
        t0.elapsed().as_secs_f64() * 1e3 / written.len() as f64,
        gif.display(),
        r.adapter()
    );
    ExitCode::SUCCESS
}
