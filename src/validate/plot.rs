//! One PNG per case: measured against reference (plotters, bitmap backend, DejaVu Sans).

use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Register the embedded DejaVu Sans as plotters' "sans-serif" (idempotent).
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    Points,
    /// Line with markers.
    LinePoints,
}

#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Index into the palette: 0 measured (blue), 1 reference (black), 2.. others.
    pub color: usize,
}

#[derive(Debug, Clone, Default)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Legend in the upper right instead of the upper left.
    pub legend_right: bool,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

impl Plot {
    pub fn new(title: &str, x: &str, y: &str) -> Plot {
        Plot {
            title: title.into(),
            x_label: x.into(),
            y_label: y.into(),
            series: Vec::new(),
            legend_right: false,
        }
    }

    pub fn add(&mut self, label: &str, points: Vec<(f64, f64)>, style: Style, color: usize) {
        self.series.push(Series {
            label: label.into(),
            points,
            style,
            color,
        });
    }

    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if x0 > x1 {
            return ((0.0, 1.0), (0.0, 1.0));
        }
        let pad = |a: f64, b: f64| {
            let d = if b > a {
                0.05 * (b - a)
            } else {
                0.5 * a.abs().max(1e-9)
            };
            (a - d, b + d)
        };
        (pad(x0, x1), pad(y0, y1))
    }

    /// Write the plot as a PNG (900 × 600).
    pub fn draw(&self, path: &Path) -> Result<(), String> {
        register_font();
        let ((x0, x1), (y0, y1)) = self.bounds();
        // Drawn into an RGB buffer (plotters' own PNG writer needs its `image` feature), then
        // written with the `image` crate.
        let (w, h) = (900u32, 600u32);
        let mut buf = vec![0u8; (w * h * 3) as usize];
        self.draw_into(&mut buf, (w, h), ((x0, x1), (y0, y1)))?;
        let img = image::RgbImage::from_raw(w, h, buf).ok_or("plot buffer size")?;
        img.save(path).map_err(|e| e.to_string())
    }

    fn draw_into(
        &self,
        buf: &mut [u8],
        size: (u32, u32),
        ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    ) -> Result<(), String> {
        let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
        let e = |e: &dyn std::fmt::Display| e.to_string();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
        for s in &self.series {
            let c = PALETTE[s.color % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            match s.style {
                Style::Line => {
                    chart
                        .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                        .map_err(|x| e(&x))?
                        .label(&s.label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                }
                Style::Points => {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                        .map_err(|x| e(&x))?
                        .label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
                }
                Style::LinePoints => {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                        .map_err(|x| e(&x))?;
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                        .map_err(|x| e(&x))?
                        .label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .position(if self.legend_right {
                SeriesLabelPosition::UpperRight
            } else {
                SeriesLabelPosition::UpperLeft
            })
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
        Ok(())
    }
}
