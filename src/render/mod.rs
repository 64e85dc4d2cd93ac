//! Headless frames of a run: the particles drawn as discs by a wgpu render pipeline into an
//! offscreen texture (any adapter, Mesa's lavapipe/llvmpipe included), read back and
//! composed on the CPU with a title strip (case, time, head difference), a scale bar and, in
//! the field modes, a colour bar (in phase mode the legend); written as PNG, gathered into an animated GIF at the end of a run.
//! The CPU solver uses the same renderer (it opens its own wgpu device).

pub mod annotate;
pub mod fields;
pub mod figures;
pub mod gpu;
pub mod output;
pub mod text;

pub use fields::ColorBy;
pub use gpu::{Instance, Rect};

use crate::gpu::{ContextOptions, GpuError};
use crate::physics::{KIND_GRID, KIND_PILE, KIND_SEDIMENT, KIND_SOIL, KIND_WALL, KIND_WATER};
use crate::state::State;
use fields::*;
use image::RgbaImage;
use std::path::Path;

/// Default frame width in pixels (`--frame-width`).
pub const DEFAULT_WIDTH: u32 = 1600;

/// What the title strip says.
#[derive(Debug, Clone, Default)]
pub struct FrameInfo {
    pub case: String,
    pub time: f64,
    /// Upstream minus downstream water level, m (cases with level probes).
    pub head_difference: Option<f64>,
}

/// Frame settings, fixed for a run.
#[derive(Debug, Clone)]
pub struct Style {
    pub width: u32,
    pub color_by: ColorBy,
    /// Colour range; None: from the first frame whose field is not flat.
    pub range: Option<(f32, f32)>,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            width: DEFAULT_WIDTH,
            color_by: ColorBy::Phase,
            range: None,
        }
    }
}

/// The world rectangle of a state: every particle with a margin of one spacing. A run fixes
/// it from its first frame, so the tank does not move between frames.
pub fn view_of(st: &State, dx: f64) -> Rect {
    let mut r = Rect {
        x0: f64::INFINITY,
        y0: f64::INFINITY,
        x1: f64::NEG_INFINITY,
        y1: f64::NEG_INFINITY,
    };
    for p in &st.pos {
        r.x0 = r.x0.min(p.x as f64);
        r.y0 = r.y0.min(p.y as f64);
        r.x1 = r.x1.max(p.x as f64);
        r.y1 = r.y1.max(p.y as f64);
    }
    if !r.x0.is_finite() {
        return Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 1.0,
            y1: 1.0,
        };
    }
    Rect {
        x0: r.x0 - dx,
        y0: r.y0 - dx,
        x1: r.x1 + dx,
        y1: r.y1 + dx,
    }
}

/// Pixel layout of a frame: title strip, plot, colour bar strip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub width: u32,
    pub title_h: u32,
    pub plot_h: u32,
    pub bar_h: u32,
}

impl Layout {
    pub fn new(width: u32, view: Rect, by: ColorBy) -> Layout {
        let aspect = (view.y1 - view.y0) / (view.x1 - view.x0);
        Layout {
            width,
            title_h: (width / 28).max(24),
            plot_h: ((width as f64 * aspect).round() as u32).max(1),
            // The colour bar, or in phase mode the legend (`annotate::legend`).
            bar_h: if by == ColorBy::Phase {
                (width / 32).max(24)
            } else {
                (width / 18).max(36)
            },
        }
    }
    pub fn height(&self) -> u32 {
        self.title_h + self.plot_h + self.bar_h
    }
    /// Pixel (column, row of the whole frame) of world point (x, y) in `view`.
    pub fn pixel_of(&self, view: Rect, x: f64, y: f64) -> (u32, u32) {
        let px = (x - view.x0) / (view.x1 - view.x0) * self.width as f64;
        let py = (view.y1 - y) / (view.y1 - view.y0) * self.plot_h as f64;
        (
            (px.floor().max(0.0) as u32).min(self.width - 1),
            self.title_h + (py.floor().max(0.0) as u32).min(self.plot_h - 1),
        )
    }
}

/// Disc radius over particle spacing: 0.75 covers a square lattice without gaps (> 1/√2).
pub const DISC_RADIUS_OVER_DX: f64 = 0.75;

/// Instances for a state, base group first; returns (instances, number in the base group).
pub fn instances(
    st: &State,
    by: ColorBy,
    values: &[f32],
    range: (f32, f32),
) -> (Vec<Instance>, usize) {
    let color = |i: usize| -> [u8; 4] {
        let v = values.get(i).copied().unwrap_or(f32::NAN);
        if by.colours(st.kind[i]) && v.is_finite() {
            let s = if range.1 > range.0 {
                (v - range.0) / (range.1 - range.0)
            } else {
                0.0
            };
            viridis(s)
        } else {
            match (by, st.kind[i]) {
                (ColorBy::Phase, _) | (ColorBy::Pressure, _) => phase_color(st.kind[i]),
                (_, KIND_WATER) => WATER_PALE,
                (_, k) => phase_color(k),
            }
        }
    };
    let mut out = Vec::with_capacity(st.len());
    let push = |out: &mut Vec<Instance>, kind: u32, alpha: Option<u8>| {
        for i in (0..st.len()).filter(|&i| st.kind[i] == kind) {
            let mut c = color(i);
            if let Some(a) = alpha {
                c[3] = a;
            }
            out.push(Instance {
                pos: [st.pos[i].x, st.pos[i].y],
                color: c,
            });
        }
    };
    match by {
        ColorBy::Phase | ColorBy::Pressure => {
            for k in [KIND_WALL, KIND_PILE, KIND_GRID, KIND_SOIL, KIND_SEDIMENT] {
                push(&mut out, k, None);
            }
            let n_base = out.len();
            let a = if by == ColorBy::Phase {
                WATER_OVER_SOIL_ALPHA
            } else {
                255
            };
            push(&mut out, KIND_WATER, Some(a));
            (out, n_base)
        }
        _ => {
            for k in [
                KIND_WALL,
                KIND_PILE,
                KIND_WATER,
                KIND_GRID,
                KIND_SOIL,
                KIND_SEDIMENT,
            ] {
                push(&mut out, k, None);
            }
            let n = out.len();
            (out, n)
        }
    }
}

/// A number for a label: about four significant digits, scientific outside [0.01, 10^5).
pub fn fmt_num(v: f32) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(0.01..100_000.0).contains(&a) {
        format!("{:.2e}", v)
    } else if a >= 1000.0 {
        format!("{:.0}", v)
    } else if a >= 100.0 {
        format!("{:.1}", v)
    } else if a >= 1.0 {
        format!("{:.2}", v)
    } else {
        format!("{:.4}", v)
    }
}

/// The renderer: GPU pipeline plus the CPU composition.
pub struct Renderer {
    pub gpu: gpu::GpuRenderer,
}

impl Renderer {
    pub fn new(opts: &ContextOptions) -> Result<Renderer, GpuError> {
        Ok(Renderer {
            gpu: gpu::GpuRenderer::new(opts)?,
        })
    }

    /// The adapter the frames are drawn on.
    pub fn adapter(&self) -> String {
        self.gpu.ctx.summary.to_string()
    }

    /// A whole frame of `st` in `view` with `style` (its `range` must be set for the field
    /// modes, see `fields::range_of`), spacing `dx`.
    pub fn frame(
        &mut self,
        st: &State,
        dx: f64,
        view: Rect,
        style: &Style,
        info: &FrameInfo,
        values: &[f32],
    ) -> RgbaImage {
        let width = style.width.min(self.gpu.max_width()).max(64);
        let layout = Layout::new(width, view, style.color_by);
        let range = style.range.unwrap_or((0.0, 0.0));
        let (inst, n_base) = instances(st, style.color_by, values, range);
        let plot = self.gpu.draw(
            &inst,
            n_base,
            view,
            DISC_RADIUS_OVER_DX * dx,
            width,
            layout.plot_h,
            BACKGROUND,
        );
        let mut img = compose(&layout, &plot, style, info);
        annotate::scale_bar(&mut img, &layout, view);
        if style.color_by == ColorBy::Phase {
            annotate::legend(&mut img, &layout);
        }
        img
    }
}

const TITLE_BG: [u8; 4] = [242, 242, 242, 255];
const TEXT: [u8; 3] = [20, 20, 20];

/// Title strip + plot (RGBA rows) + colour bar.
pub fn compose(layout: &Layout, plot: &[u8], style: &Style, info: &FrameInfo) -> RgbaImage {
    let w = layout.width;
    let mut img = RgbaImage::from_pixel(w, layout.height(), image::Rgba(TITLE_BG));
    let row = (w * 4) as usize;
    {
        let buf: &mut [u8] = &mut img;
        let start = layout.title_h as usize * row;
        buf[start..start + plot.len()].copy_from_slice(plot);
    }
    // Title.
    let px = layout.title_h as f32 * 0.55;
    let base = (layout.title_h as f32 + text::ascent(px)) * 0.5 - px * 0.08;
    let mut title = format!("{}    t = {:.3} s", info.case, info.time);
    if let Some(dh) = info.head_difference.filter(|v| v.is_finite()) {
        title.push_str(&format!("    head difference Δh = {:.3} m", dh));
    }
    text::draw_text(&mut img, px * 0.6, base, px, &title, TEXT);
    let right = match style.color_by {
        ColorBy::Phase => "colour: phase".to_string(),
        c => format!("colour: {}", c.name()),
    };
    let tw = text::text_width(&right, px * 0.8);
    text::draw_text(
        &mut img,
        w as f32 - tw - px * 0.6,
        base,
        px * 0.8,
        &right,
        [90, 90, 90],
    );
    // Colour bar (phase mode: the legend, drawn by `annotate`).
    if layout.bar_h > 0 && style.color_by != ColorBy::Phase {
        let y0 = layout.title_h + layout.plot_h;
        let bh = layout.bar_h;
        let px = bh as f32 * 0.38;
        let (lo, hi) = style.range.unwrap_or((0.0, 0.0));
        let label = style.color_by.label();
        let (lo_s, hi_s) = (fmt_num(lo), fmt_num(hi));
        let pad = px * 0.6;
        let label_w = text::text_width(label, px);
        let lo_w = text::text_width(&lo_s, px);
        let hi_w = text::text_width(&hi_s, px);
        let bar_x0 = ((w as f32 * 0.30).max(pad + label_w + 2.0 * pad + lo_w + pad)) as u32;
        let bar_x1 = ((w as f32 * 0.85).min(w as f32 - hi_w - 2.0 * pad) as u32).max(bar_x0 + 2);
        let bar_y0 = y0 + bh / 4;
        let bar_y1 = y0 + bh * 3 / 4;
        for x in bar_x0..bar_x1.min(w) {
            let c = viridis((x - bar_x0) as f32 / (bar_x1 - bar_x0 - 1).max(1) as f32);
            for y in bar_y0..bar_y1 {
                img.put_pixel(x, y, image::Rgba(c));
            }
        }
        let base = (bar_y0 + bar_y1) as f32 * 0.5 + text::ascent(px) * 0.4;
        text::draw_text(&mut img, pad, base, px, label, TEXT);
        text::draw_text(
            &mut img,
            bar_x0 as f32 - lo_w - pad * 0.5,
            base,
            px,
            &lo_s,
            TEXT,
        );
        text::draw_text(&mut img, bar_x1 as f32 + pad * 0.5, base, px, &hi_s, TEXT);
    }
    img
}

/// Write an animated GIF of the PNG `frames` (in order) to `path`, scaled to at most
/// `max_width` px wide, `delay_ms` per frame, looping.
pub fn write_gif(
    frames: &[std::path::PathBuf],
    path: &Path,
    max_width: u32,
    delay_ms: u32,
) -> image::ImageResult<()> {
    use image::codecs::gif::{GifEncoder, Repeat};
    let tmp = path.with_extension("gif.tmp");
    {
        let mut file = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        let mut enc = GifEncoder::new_with_speed(&mut file, 20);
        enc.set_repeat(Repeat::Infinite)?;
        for f in frames {
            let img = image::open(f)?.to_rgba8();
            let img = if img.width() > max_width {
                let h =
                    (img.height() as f64 * max_width as f64 / img.width() as f64).round() as u32;
                image::imageops::resize(
                    &img,
                    max_width,
                    h.max(1),
                    image::imageops::FilterType::Triangle,
                )
            } else {
                img
            };
            let frame =
                image::Frame::from_parts(img, 0, 0, image::Delay::from_numer_denom_ms(delay_ms, 1));
            enc.encode_frame(frame)?;
        }
        drop(enc);
        // Flushed and on disk before the rename: a killed run never leaves a cut GIF.
        let f = file.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Save `img` as a PNG at `path` atomically (encoded in memory, then
/// `output::write_atomic`: temporary file, fsync, rename).
pub fn save_png_atomic(img: &image::RgbaImage, path: &Path) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(std::io::Error::other)?;
    crate::output::write_atomic(path, &bytes)
}
