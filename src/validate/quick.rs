//! Quick condition with a rising head (`cases/quick_condition.toml`): upward seepage through a
//! free sand layer on a held filter, the upstream level raised slowly by `[inflow] rise_rate`,
//! the downstream level held by an `[outflow]` weir. Measured: the gradient i across the
//! layer (from the pore pressure of the water in it) that the layer sustains before it lifts:
//! the largest gradient reached before its mean uplift first exceeds dx/2, against
//! i_c = γ'/γw from the case's densities (`Derived`), within 10 % (no lift by the end: NaN,
//! a failure); and the layer's uplift when i first reaches 0.8 i_c, which must stay below
//! dx/2. The gradient at the dx/2 crossing itself is reported too: it is read while the layer
//! is already lifting, when the gradient has fallen from its peak because water reaches the
//! widening gap under the layer only through the filter (docs/validation.md).

use super::plot::{Plot, Style};
use super::{CaseOutcome, Check, Ctx, ErrorKind};
use crate::case::Derived;
use crate::physics::{KIND_SOIL, KIND_WATER};
use crate::state::State;

pub const FILE: &str = "cases/quick_condition.toml";
pub const TOLERANCE: f64 = 0.10;
/// Lift onset: mean uplift of the free layer above this fraction of dx.
pub const ONSET_UPLIFT: f64 = 0.5;
/// Smoothing window of the measured gradient, s.
pub const WINDOW: f64 = 0.1;

/// Upward hydraulic gradient from a least-squares line of the head h = p/(ρw g) + y against
/// y over the water particles in the box [x0, x1] × [y0, y1]: i = −dh/dy.
pub fn gradient(st: &State, rho_w: f64, g: f64, b: [f64; 4]) -> f64 {
    let (mut n, mut sy, mut sh, mut syy, mut syh) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..st.len() {
        if st.kind[i] != KIND_WATER {
            continue;
        }
        let (x, y) = (st.pos[i].x as f64, st.pos[i].y as f64);
        if x < b[0] || x > b[1] || y < b[2] || y > b[3] {
            continue;
        }
        let h = st.pressure[i] as f64 / (rho_w * g) + y;
        n += 1.0;
        sy += y;
        sh += h;
        syy += y * y;
        syh += y * h;
    }
    let den = n * syy - sy * sy;
    if n < 3.0 || den <= 0.0 {
        return f64::NAN;
    }
    -(n * syh - sy * sh) / den
}

/// Mean vertical displacement of the free soil (held soil is `KIND_GRID`, not counted).
pub fn mean_uplift(st: &State) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for i in 0..st.len() {
        if st.kind[i] == KIND_SOIL {
            s += (st.pos[i].y - st.pos0[i].y) as f64;
            n += 1;
        }
    }
    if n > 0 {
        s / n as f64
    } else {
        f64::NAN
    }
}

/// What `onset` reads from the samples.
#[derive(Debug, Clone, Copy)]
pub struct Onset {
    /// Time of the first sample whose uplift exceeds the onset uplift (NaN: none).
    pub t: f64,
    /// The largest smoothed gradient up to that sample: the gradient the layer sustains.
    pub i_peak: f64,
    /// The uplift at the sample of `i_peak` (NaN: none).
    pub u_peak: f64,
    /// The smoothed gradient at that sample.
    pub i_cross: f64,
    /// The uplift at the first sample whose smoothed gradient reaches `i08`.
    pub u08: f64,
}

/// From samples (t, i, uplift): the largest smoothed gradient up to the first sample whose
/// uplift exceeds `onset` and the smoothed gradient there, and the uplift at the first sample
/// whose smoothed gradient reaches `i08`. Without such a sample the gradients are NaN.
pub fn onset(samples: &[(f64, f64, f64)], window: f64, onset: f64, i08: f64) -> Onset {
    let smooth = |k: usize| {
        let t = samples[k].0;
        let v: Vec<f64> = samples[..=k]
            .iter()
            .rev()
            .take_while(|s| s.0 > t - window)
            .map(|s| s.1)
            .filter(|v| v.is_finite())
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let k_on = samples.iter().position(|s| s.2 > onset);
    let (t, i_peak, u_peak, i_cross) = match k_on {
        Some(k) => {
            let peak = (0..=k)
                .map(|j| (smooth(j), samples[j].2))
                .filter(|v| v.0.is_finite())
                .fold((f64::NAN, f64::NAN), |a, b| {
                    if b.0 > a.0 || a.0.is_nan() {
                        b
                    } else {
                        a
                    }
                });
            (samples[k].0, peak.0, peak.1, smooth(k))
        }
        None => (f64::NAN, f64::NAN, f64::NAN, f64::NAN),
    };
    let u08 = (0..samples.len())
        .find(|&k| smooth(k) >= i08)
        .map(|k| samples[k].2)
        .unwrap_or(f64::NAN);
    Onset {
        t,
        i_peak,
        u_peak,
        i_cross,
        u08,
    }
}

pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    // --fine: the case's dx = 5 mm (66 min for the 5 s it ran until 2026-12-18); standard and
    // quick: dx = 1 cm.
    let fine = ctx.fine();
    let case = ctx.load(FILE, |c| {
        if !fine {
            c.resolution.dx = 0.01;
        }
    })?;
    let d = Derived::from_case(&case);
    let ic = d.critical_gradient;
    let soil = case
        .soil
        .as_ref()
        .ok_or("quick_condition case has no soil")?;
    let layer = soil
        .regions
        .iter()
        .find(|r| !r.held)
        .ok_or("quick_condition case has no free soil layer")?;
    let rho_w = case.water.as_ref().map(|w| w.density).unwrap_or(1000.0);
    let dx = case.resolution.dx;
    let m = 2.0 * dx;
    let bx = [
        layer.x[0] + m,
        layer.x[1] - m,
        layer.y[0] + m,
        layer.y[1] - m,
    ];
    let dt = case.run.output_interval;
    let times: Vec<f64> = (1..)
        .map(|j| j as f64 * dt)
        .take_while(|&t| t <= case.run.t_end + 1e-9)
        .collect();
    let mut samples = Vec::new();
    let g = case.gravity;
    let (_r, _s, info) = ctx.run_sampled(&case, FILE, "run", &times, &mut |t, st| {
        samples.push((t, gradient(st, rho_w, g, bx), mean_uplift(st)));
    })?;
    let on = onset(&samples, WINDOW, ONSET_UPLIFT * dx, 0.8 * ic);
    let checks = vec![
        Check::new(
            "largest gradient i before the layer lifts vs i_c = γ'/γw",
            on.i_peak,
            ic,
            ErrorKind::Relative,
            Some(TOLERANCE),
            "",
        ),
        Check::new(
            // The name this gradient was gated under until 2026-12-24 (kept for scripts).
            "gradient i at lift onset vs i_c = γ'/γw",
            on.i_cross,
            ic,
            ErrorKind::Relative,
            None,
            "",
        ),
        Check::new(
            "layer uplift / dx when i reaches 0.8 i_c",
            on.u08 / dx,
            0.0,
            ErrorKind::Absolute,
            Some(ONSET_UPLIFT),
            "",
        ),
    ];
    let mut plot = Plot::new(
        &format!("Quick condition, rising head, dx = {dx} m"),
        "gradient across the layer i (smoothed over 0.1 s)",
        "mean uplift of the layer / dx",
    );
    let mut curve = Vec::new();
    for k in 0..samples.len() {
        let t = samples[k].0;
        let w: Vec<f64> = samples[..=k]
            .iter()
            .rev()
            .take_while(|s| s.0 > t - WINDOW)
            .map(|s| s.1)
            .collect();
        curve.push((w.iter().sum::<f64>() / w.len() as f64, samples[k].2 / dx));
    }
    plot.add("SPH", curve, Style::Line, 0);
    plot.add("i_c = γ'/γw", vec![(ic, -0.5), (ic, 3.0)], Style::Line, 1);
    plot.add(
        "0.8 i_c",
        vec![(0.8 * ic, -0.5), (0.8 * ic, 3.0)],
        Style::Line,
        3,
    );
    if on.i_peak.is_finite() {
        plot.add(
            "largest i before the lift (measured)",
            vec![(on.i_peak, on.u_peak / dx)],
            Style::Points,
            2,
        );
    }
    Ok(CaseOutcome {
        checks,
        plot,
        runs: vec![info],
        notes: format!(
            "i = −dh/dy, least-squares over the water in the layer 2 dx inside its edges, \
             h = p/(ρw g) + y, averaged over {WINDOW} s; the largest i up to the first output \
             time with the free layer's mean uplift > {ONSET_UPLIFT} dx (t = {:.3} s); \
             i_c = {ic:.4}",
            on.t
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn gradient_of_a_linear_head() {
        // Upward flow with i = 0.8: p = ρ g ((H0 − i y) − y).
        let mut st = State::default();
        for j in 0..20 {
            let y = 0.1 + 0.005 * j as f32;
            st.push(Vec2::new(0.2, y), KIND_WATER, 1000.0, [0.0; 4]);
            let h = 0.5 - 0.8 * y as f64;
            st.pressure[j] = (1000.0 * 9.81 * (h - y as f64)) as f32;
        }
        let i = gradient(&st, 1000.0, 9.81, [0.0, 0.4, 0.0, 1.0]);
        assert!((i - 0.8).abs() < 1e-3, "{i}");
    }

    #[test]
    fn onset_and_uplift_at_08() {
        // i rises 0.1 per 0.1 s; uplift starts when i > 0.9.
        let s: Vec<(f64, f64, f64)> = (0..200)
            .map(|k| {
                let t = 0.01 * k as f64;
                let i = t;
                (t, i, if i > 0.9 { (i - 0.9) * 0.1 } else { 0.0 })
            })
            .collect();
        let on = onset(&s, 0.1, 0.0025, 0.8 * 0.9);
        assert!((on.t - 0.93).abs() < 0.011, "{}", on.t);
        // Smoothing over 0.1 s lags the gradient by about half the window.
        assert!((on.i_cross - 0.885).abs() < 0.01, "{}", on.i_cross);
        // A rising gradient peaks where the uplift crosses.
        assert_eq!(on.i_peak, on.i_cross);
        assert_eq!(on.u08, 0.0);
    }

    #[test]
    fn the_peak_gradient_before_a_lift_that_lowers_it() {
        // i rises to 0.85 at t = 0.85 s, the layer starts to lift there, and while it lifts i
        // falls to 0.75 by the time the uplift passes 0.0025.
        let s: Vec<(f64, f64, f64)> = (0..200)
            .map(|k| {
                let t = 0.01 * k as f64;
                let (i, u) = if t <= 0.85 {
                    (t, 0.0)
                } else {
                    ((0.85 - (t - 0.85)).max(0.75), (t - 0.85) * 0.01)
                };
                (t, i, u)
            })
            .collect();
        let on = onset(&s, 0.1, 0.0025, 0.8 * 0.9);
        assert!((on.t - 1.1).abs() < 0.011, "{}", on.t);
        assert!((on.i_peak - 0.83).abs() < 0.02, "{}", on.i_peak);
        // The peak comes before the layer has moved.
        assert!(on.u_peak < 0.001, "{}", on.u_peak);
        assert!(on.i_cross < 0.8, "{}", on.i_cross);
    }

    #[test]
    fn no_lift_is_not_measured() {
        let s: Vec<(f64, f64, f64)> = (0..100).map(|k| (0.01 * k as f64, 1.0, 0.0)).collect();
        let on = onset(&s, 0.1, 0.0025, 0.8 * 0.9);
        assert!(on.t.is_nan() && on.i_peak.is_nan() && on.i_cross.is_nan() && on.u_peak.is_nan());
        assert_eq!(on.u08, 0.0);
    }
}
