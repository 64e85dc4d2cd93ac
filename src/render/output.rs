//! The frame and VTK outputs of a run: DIR/frames/frame_NNNNNN.png at the frame times,
//! DIR/failure.gif at the end, and with `--vtk` DIR/particles/particles_NNNNNN.vtu at the
//! frame times and at the end, listed in DIR/particles.pvd. One index numbers both.

use super::{fields, view_of, ColorBy, FrameInfo, Rect, Renderer, Style};
use crate::gpu::ContextOptions;
use crate::output::vtk::{write_pvd, write_vtu, VtuMeta};
use crate::state::State;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Width of the frames in failure.gif (frames are scaled down to it).
pub const GIF_WIDTH: u32 = 800;
/// Delay between GIF frames.
pub const GIF_DELAY_MS: u32 = 100;

#[derive(Debug, Clone, Default)]
pub struct FrameOptions {
    /// Frame interval, s; 0 = no frames (VTK, if asked, at the start and the end only).
    pub every: f64,
    pub style: Style,
    pub vtk: bool,
    /// Adapter for the renderer.
    pub gpu: ContextOptions,
}

/// Where the frame/VTK output stood at a checkpoint: enough to continue numbering, the
/// PVD collection, the GIF's frame list, the fixed view and the fixed colour range.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameCursor {
    pub index: usize,
    pub last_time: Option<f64>,
    pub pvd: Vec<(f64, String)>,
    pub frames: Vec<PathBuf>,
    /// Simulated time of each frame (the montage picks frames by time).
    #[serde(default)]
    pub frame_times: Vec<f64>,
    /// View rectangle (x0, y0, x1, y1), m, once the first frame fixed it.
    pub view: Option<[f64; 4]>,
    pub range: Option<(f32, f32)>,
}

pub struct FrameOutput {
    dir: PathBuf,
    case: String,
    dx: f64,
    /// The derived VTU fields' constants (`with_consts`; NaN fields without).
    consts: crate::output::fields::FieldConsts,
    pub opts: FrameOptions,
    renderer: Option<Renderer>,
    view: Option<Rect>,
    index: usize,
    last_time: Option<f64>,
    pvd: Vec<(f64, String)>,
    pub frames: Vec<PathBuf>,
    /// Simulated time of each frame.
    pub frame_times: Vec<f64>,
    /// Wall time of each frame (render + read-back + PNG), ms.
    pub frame_ms: Vec<f64>,
}

impl FrameOutput {
    /// Prepare the outputs in `dir`. When frames are asked for but no adapter exists, the
    /// frames are skipped with a one-line notice (the run, and VTK, go on).
    pub fn new(dir: &Path, case: &str, dx: f64, opts: FrameOptions) -> FrameOutput {
        let renderer = Self::make_renderer(&opts);
        FrameOutput::with_renderer(dir, case, dx, opts, renderer)
    }

    /// The constants of the VTU's derived fields (pore pressure, head, porosity).
    pub fn with_consts(mut self, consts: crate::output::fields::FieldConsts) -> FrameOutput {
        self.consts = consts;
        self
    }

    fn make_renderer(opts: &FrameOptions) -> Option<Renderer> {
        if opts.every > 0.0 {
            match Renderer::new(&opts.gpu) {
                Ok(r) => {
                    log::info!("frames on {}", r.adapter());
                    Some(r)
                }
                Err(e) => {
                    eprintln!("notice: no frames: renderer unavailable ({e})");
                    None
                }
            }
        } else {
            None
        }
    }

    /// Like `new` with a given renderer (None: no frames). Frames and VTU files left in
    /// `dir` by an earlier run are removed, so the folders hold this run only.
    pub fn with_renderer(
        dir: &Path,
        case: &str,
        dx: f64,
        opts: FrameOptions,
        renderer: Option<Renderer>,
    ) -> FrameOutput {
        if renderer.is_some() {
            remove_numbered(&dir.join("frames"), "frame_", ".png");
        }
        if opts.vtk {
            remove_numbered(&dir.join("particles"), "particles_", ".vtu");
        }
        FrameOutput {
            dir: dir.to_path_buf(),
            case: case.to_string(),
            dx,
            consts: crate::output::fields::FieldConsts::unknown(),
            opts,
            renderer,
            view: None,
            index: 0,
            last_time: None,
            pvd: Vec::new(),
            frames: Vec::new(),
            frame_times: Vec::new(),
            frame_ms: Vec::new(),
        }
    }

    /// Like `new`, continuing a run from `cursor` (a checkpoint): nothing before the
    /// cursor is removed; numbered files after it (written after the checkpoint) are.
    pub fn resumed(
        dir: &Path,
        case: &str,
        dx: f64,
        opts: FrameOptions,
        cursor: FrameCursor,
    ) -> std::io::Result<FrameOutput> {
        let renderer = Self::make_renderer(&opts);
        let mut f = FrameOutput {
            dir: dir.to_path_buf(),
            case: case.to_string(),
            dx,
            consts: crate::output::fields::FieldConsts::unknown(),
            opts,
            renderer: None,
            view: cursor.view.map(|[x0, y0, x1, y1]| Rect { x0, y0, x1, y1 }),
            index: cursor.index,
            last_time: cursor.last_time,
            pvd: cursor.pvd,
            frames: cursor.frames,
            frame_times: cursor.frame_times,
            frame_ms: Vec::new(),
        };
        f.renderer = renderer;
        if f.opts.style.range.is_none() {
            f.opts.style.range = cursor.range;
        }
        remove_numbered_from(&dir.join("frames"), "frame_", ".png", f.index);
        remove_numbered_from(&dir.join("particles"), "particles_", ".vtu", f.index);
        if f.opts.vtk {
            write_pvd(&f.dir.join("particles.pvd"), &f.pvd)?;
        }
        Ok(f)
    }

    /// The cursor to store in a checkpoint.
    pub fn cursor(&self) -> FrameCursor {
        FrameCursor {
            index: self.index,
            last_time: self.last_time,
            pvd: self.pvd.clone(),
            frames: self.frames.clone(),
            frame_times: self.frame_times.clone(),
            view: self.view.map(|r| [r.x0, r.y0, r.x1, r.y1]),
            range: self.opts.style.range,
        }
    }

    pub fn every(&self) -> f64 {
        self.opts.every
    }

    /// The state at a frame time: PNG (when rendering) and VTU (with `--vtk`).
    pub fn frame(&mut self, st: &State, t: f64, head: Option<f64>) -> std::io::Result<()> {
        if self.opts.every > 0.0 {
            if let Some(r) = self.renderer.as_mut() {
                let t0 = Instant::now();
                let view = *self.view.get_or_insert_with(|| view_of(st, self.dx));
                let by = self.opts.style.color_by;
                let values = if by == ColorBy::Phase {
                    Vec::new()
                } else {
                    fields::field_values(st, by, self.dx)
                };
                if by != ColorBy::Phase && self.opts.style.range.is_none() {
                    self.opts.style.range = fields::range_of(&values, by);
                }
                let info = FrameInfo {
                    case: self.case.clone(),
                    time: t,
                    head_difference: head,
                };
                let img = r.frame(st, self.dx, view, &self.opts.style, &info, &values);
                let dir = self.dir.join("frames");
                std::fs::create_dir_all(&dir)?;
                let path = dir.join(format!("frame_{:06}.png", self.index));
                super::save_png_atomic(&img, &path)?;
                self.frames.push(path);
                self.frame_times.push(t);
                self.frame_ms.push(t0.elapsed().as_secs_f64() * 1e3);
            }
        }
        if self.opts.vtk {
            self.vtk(st, t, head)?;
        }
        self.index += 1;
        self.last_time = Some(t);
        Ok(())
    }

    /// The final state, when it was not a frame time: VTU only.
    pub fn end(&mut self, st: &State, t: f64, head: Option<f64>) -> std::io::Result<()> {
        if self.opts.vtk && self.last_time != Some(t) {
            self.vtk(st, t, head)?;
            self.index += 1;
            self.last_time = Some(t);
        }
        Ok(())
    }

    fn vtk(&mut self, st: &State, t: f64, head: Option<f64>) -> std::io::Result<()> {
        let dir = self.dir.join("particles");
        std::fs::create_dir_all(&dir)?;
        let name = format!("particles_{:06}.vtu", self.index);
        write_vtu(
            &dir.join(&name),
            st,
            &VtuMeta {
                time: t,
                dx: self.dx,
                head_difference: head.unwrap_or(f64::NAN),
                consts: self.consts,
            },
        )?;
        self.pvd.push((t, format!("particles/{name}")));
        write_pvd(&self.dir.join("particles.pvd"), &self.pvd)
    }

    /// DIR/failure.gif of the frames written.
    pub fn finish(&mut self) -> std::io::Result<()> {
        if !self.frames.is_empty() {
            super::write_gif(
                &self.frames,
                &self.dir.join("failure.gif"),
                GIF_WIDTH,
                GIF_DELAY_MS,
            )
            .map_err(std::io::Error::other)?;
        }
        Ok(())
    }
}

/// Remove `PREFIXNNNNNN.EXT` files (six digits) from `dir`, if any: the numbered outputs of
/// an earlier run. Other files are left alone.
pub fn remove_numbered(dir: &Path, prefix: &str, ext: &str) {
    remove_numbered_from(dir, prefix, ext, 0)
}

/// `remove_numbered` for the numbers `from` and above only.
pub fn remove_numbered_from(dir: &Path, prefix: &str, ext: &str, from: usize) {
    let Ok(list) = std::fs::read_dir(dir) else {
        return;
    };
    for e in list.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let digits = name.strip_prefix(prefix).and_then(|r| r.strip_suffix(ext));
        if matches!(digits, Some(d) if d.len() == 6 && d.bytes().all(|b| b.is_ascii_digit())
            && d.parse::<usize>().is_ok_and(|k| k >= from))
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}
