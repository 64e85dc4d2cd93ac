//! What a frame says besides its particles: the legend of the phase colours (in the strip
//! under the plot) and a scale bar in metres (in the plot's top right corner, where the air
//! above the tank usually is).

use super::fields::{water_over_soil, GRID, PILE, SEDIMENT, SOIL, WALL, WATER};
use super::{text, Layout, Rect};
use image::RgbaImage;

const TEXT: [u8; 3] = [20, 20, 20];

/// The phase legend: each colour a frame in `phase` mode can show, with what it is.
pub fn legend_entries() -> [([u8; 3], &'static str); 7] {
    let rgb = |c: [u8; 4]| [c[0], c[1], c[2]];
    [
        (rgb(WATER), "water"),
        (water_over_soil(), "saturated soil"),
        (rgb(SOIL), "soil without pore water"),
        (rgb(SEDIMENT), "sediment"),
        (rgb(GRID), "held soil"),
        (rgb(WALL), "wall"),
        (rgb(PILE), "pile"),
    ]
}

/// Draw the legend into the strip under the plot (rows `title_h + plot_h ..`), one row of
/// swatches and labels, the font shrunk until it fits the width.
pub fn legend(img: &mut RgbaImage, layout: &Layout) {
    if layout.bar_h == 0 {
        return;
    }
    let y0 = layout.title_h + layout.plot_h;
    let bh = layout.bar_h as f32;
    let entries = legend_entries();
    let w = layout.width as f32;
    let mut px = bh * 0.36;
    // Per entry: the swatch and its gap (1.4 px), the label, the gap to the next (1.2 px).
    let row_width = |px: f32| -> f32 {
        entries
            .iter()
            .map(|(_, l)| px * 2.6 + text::text_width(l, px))
            .sum::<f32>()
    };
    while px > 6.0 && row_width(px) > w * 0.98 {
        px *= 0.9;
    }
    let mut x = ((w - row_width(px)) * 0.5).max(0.0);
    let sw = px.round() as u32;
    let sy = y0 + ((bh - px) * 0.5) as u32;
    let base = y0 as f32 + bh * 0.5 + text::ascent(px) * 0.4;
    for (c, label) in entries {
        fill(img, x as u32, sy, sw, sw, [60, 60, 60]);
        fill(
            img,
            x as u32 + 1,
            sy + 1,
            sw.saturating_sub(2),
            sw.saturating_sub(2),
            c,
        );
        x += px * 1.4;
        text::draw_text(img, x, base, px, label, TEXT);
        x += text::text_width(label, px) + px * 1.2;
    }
}

/// A round length for the scale bar: 1, 2 or 5 times a power of ten, at most a fifth of
/// the view's width.
pub fn scale_length(view_width: f64) -> f64 {
    let target = view_width / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&l| l <= target)
        .unwrap_or(p)
}

/// "10 cm", "0.5 m", "2 mm".
pub fn scale_label(l: f64) -> String {
    if l >= 1.0 {
        format!("{} m", fmt(l))
    } else if l >= 0.01 {
        format!("{} cm", fmt(l * 100.0))
    } else {
        format!("{} mm", fmt(l * 1000.0))
    }
}

fn fmt(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r == r.round() {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

/// Draw the scale bar in the plot's top right corner on a white box: a bar of
/// `scale_length` with end ticks and its length above it.
pub fn scale_bar(img: &mut RgbaImage, layout: &Layout, view: Rect) {
    let l = scale_length(view.x1 - view.x0);
    let len = (l / (view.x1 - view.x0) * layout.width as f64).round() as u32;
    let px = (layout.width as f32 / 60.0).max(10.0);
    let label = scale_label(l);
    let lw = text::text_width(&label, px);
    let box_w = (len as f32).max(lw) as u32 + 2 * px as u32;
    let box_h = (px * 2.6) as u32;
    let margin = (px * 0.6) as u32;
    if box_w + 2 * margin >= layout.width || box_h + 2 * margin >= layout.plot_h {
        return;
    }
    let bx = layout.width - box_w - margin;
    let by = layout.title_h + margin;
    fill(img, bx, by, box_w, box_h, [255, 255, 255]);
    let x0 = bx + (box_w - len) / 2;
    let thick = (px / 6.0).max(2.0) as u32;
    let y_bar = by + box_h - (px * 0.6) as u32;
    fill(img, x0, y_bar, len, thick, TEXT);
    let tick = (px * 0.5) as u32;
    fill(img, x0, y_bar + thick - tick, thick, tick, TEXT);
    fill(
        img,
        x0 + len - thick,
        y_bar + thick - tick,
        thick,
        tick,
        TEXT,
    );
    let tx = bx as f32 + (box_w as f32 - lw) * 0.5;
    text::draw_text(img, tx, y_bar as f32 - px * 0.35, px, &label, TEXT);
}

fn fill(img: &mut RgbaImage, x: u32, y: u32, w: u32, h: u32, c: [u8; 3]) {
    for yy in y..(y + h).min(img.height()) {
        for xx in x..(x + w).min(img.width()) {
            img.put_pixel(xx, yy, image::Rgba([c[0], c[1], c[2], 255]));
        }
    }
}
