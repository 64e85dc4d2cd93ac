//! Terzaghi's 1D consolidation (`cases/consolidation.toml`): a saturated column of height H
//! on an impermeable floor, drained at its top, loaded at t = 0 by a surface pressure q on
//! its skeleton (`case::load`). Checked at T_v = c_v t / H² = 0.05, 0.2 and 0.5, c_v =
//! k E_oed / γw from the case's own parameters (E_oed = K + 4G/3):
//! - the excess pore pressure against depth, the mean over bins of H/10 of the water in the
//!   middle half of the width, less the same bin's mean in an unloaded control run of the
//!   same case at the same times, against the series: the largest difference ≤ 10 % of q;
//! - the settlement, the mean sinking of the top row of soil in the middle half, less the
//!   control's, within 10 % of the series at each T_v.
//!
//! Why a control run: the column placed by the case is not exactly the model's own
//! equilibrium, and its pore pressure settles from the hydrostatic one it is placed with by
//! 1–6 % of q, growing with depth, within the first periods and then holds (measured at dx
//! = 5 mm, 2026-12-24); its creep under its own weight is slow but not zero. The difference
//! of the two runs is what the load does, which is what Terzaghi's excess pore pressure is.
//!
//! The pore water is compressible: the water's storage in this model is 1/K_w (it stands for
//! a volume of mixture, `solver::transport`), so the load goes to the water in the share
//! B = K_w / (K_w + E_oed) at once and the pressure diffuses with c_v' = B c_v. The reference
//! is Terzaghi's series for that fluid (for B = 1 it is the textbook solution):
//!   u / q = B Σ_m (2/M) sin(M z/H) exp(−M² B T_v),  M = π (2m + 1) / 2, z from the top,
//!   s / s_∞ = 1 − B Σ_m (2/M²) exp(−M² B T_v),      s_∞ = q H / E_oed
//! at the surface (the top row, dx/2 below it, is compared with the series at its depth).
//! The case chooses its moduli so that B ≥ 0.95 (the check fails below).
//!
//! The load is sudden and the model keeps the mixture's inertia, which Terzaghi's theory
//! drops: the column rings in its first mode (period 4H / c_mix, c_mix = √((E_oed + K_w) /
//! ρ_mix); about ±0.5 q in the pore pressure, slowly damped, measured). Both the measure and
//! the series are therefore means over the same `WINDOW_PERIODS` periods centred on each T_v
//! (`WINDOW_SAMPLES` states each): the quasi-static part, which the theory gives.

use super::plot::{Plot, Style};
use super::{CaseOutcome, Check, Ctx, ErrorKind, RunInfo};
use crate::case::CaseFile;
use crate::physics::{KIND_SOIL, KIND_WATER};
use crate::state::State;

pub const FILE: &str = "cases/consolidation.toml";
/// Profiles: the largest |u − u_ref| as a share of q; settlement: relative.
pub const TOLERANCE: f64 = 0.10;
/// The time factors checked.
pub const TIME_FACTORS: [f64; 3] = [0.05, 0.2, 0.5];
/// Least B = K_w / (K_w + E_oed) the case may have.
pub const MIN_B: f64 = 0.95;
/// Depth bins of the profile.
pub const BINS: usize = 10;
/// The averaging window around each T_v, in periods of the column's first mode.
pub const WINDOW_PERIODS: f64 = 4.0;
/// States sampled in each window.
pub const WINDOW_SAMPLES: usize = 41;

/// One sampled state: the mean water pressure per depth bin and the top row's settlement.
type Sample = (Vec<f64>, f64);

/// The mean of some numbers (NaN if there are none or one is NaN).
fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n as f64
}

/// Excess pore pressure u/q at depth ratio z/H (from the drained top) and time factor t_v
/// for a load share b taken by the water at once (the series to 200 terms).
pub fn excess_pressure(zr: f64, t_v: f64, b: f64) -> f64 {
    (0..200)
        .map(|m| {
            let mm = std::f64::consts::PI * (2 * m + 1) as f64 / 2.0;
            2.0 / mm * (mm * zr).sin() * (-mm * mm * b * t_v).exp()
        })
        .sum::<f64>()
        * b
}

/// Settlement s / s_∞ of the soil at depth ratio zr0 below the top (the sinking of a point
/// there: the compression of the soil under it, ∫ (q − u) dz / E_oed from zr0 H to H) at
/// time factor t_v for load share b; zr0 = 0 is the surface.
pub fn settlement_ratio(zr0: f64, t_v: f64, b: f64) -> f64 {
    let tail: f64 = (0..200)
        .map(|m| {
            let mm = std::f64::consts::PI * (2 * m + 1) as f64 / 2.0;
            2.0 / (mm * mm) * (-mm * mm * b * t_v).exp() * (mm * zr0).cos()
        })
        .sum();
    (1.0 - zr0) - b * tail
}

/// Mean water pressure per depth bin of H/BINS over x in [x0, x1] (NaN for an empty bin).
pub fn pressure_bins(st: &State, h: f64, x0: f64, x1: f64) -> Vec<f64> {
    let mut sum = [0.0f64; BINS];
    let mut n = [0usize; BINS];
    for i in (0..st.len()).filter(|&i| st.kind[i] == KIND_WATER) {
        let (x, y) = (st.pos[i].x as f64, st.pos[i].y as f64);
        if x < x0 || x > x1 || !(0.0..h).contains(&y) {
            continue;
        }
        let b = (((h - y) / h) * BINS as f64).floor() as usize;
        let b = b.min(BINS - 1);
        sum[b] += st.pressure[i] as f64;
        n[b] += 1;
    }
    (0..BINS)
        .map(|b| {
            if n[b] > 0 {
                sum[b] / n[b] as f64
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// Mean sinking of the soil whose initial position is in the top row (y0 ≥ h − dx) over
/// x in [x0, x1].
pub fn settlement(st: &State, h: f64, dx: f64, x0: f64, x1: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for i in (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL) {
        let p0 = st.pos0[i];
        if (p0.y as f64) >= h - dx && (p0.x as f64) >= x0 && (p0.x as f64) <= x1 {
            s += (p0.y - st.pos[i].y) as f64;
            n += 1;
        }
    }
    if n > 0 {
        s / n as f64
    } else {
        f64::NAN
    }
}

pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    let quick = ctx.quick();
    // Quick: twice the spacing (20 particles over H); the same times and tolerances.
    let case = ctx.load(FILE, |c| {
        if quick {
            c.resolution.dx *= 2.0;
        }
    })?;
    let d = crate::case::Derived::from_case(&case);
    let soil = case.soil.as_ref().ok_or("consolidation case has no soil")?;
    let water = case
        .water
        .as_ref()
        .ok_or("consolidation case has no water")?;
    let q = case
        .load
        .as_ref()
        .ok_or("consolidation case has no [load]")?
        .pressure;
    let h = soil
        .regions
        .iter()
        .map(|r| r.y[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let dx = case.resolution.dx;
    let e_oed = d.bulk_modulus + 4.0 / 3.0 * d.shear_modulus;
    let k_w = water.density * d.c_water * d.c_water;
    let b = k_w / (k_w + e_oed);
    let gamma_w = water.density * case.gravity;
    let c_v = soil.permeability * e_oed / gamma_w;
    let s_inf = q * h / e_oed;
    // The middle half of the width: the walls hold the soil beside them (no slip), which
    // reaches about H into the column.
    let (x0, x1) = (0.25 * case.tank.width, 0.75 * case.tank.width);
    // The column's first mode and the windows around each T_v.
    let rho_mix = soil.density + soil.porosity * water.density;
    let period = 4.0 * h / ((e_oed + k_w) / rho_mix).sqrt();
    let window = WINDOW_PERIODS * period;
    let centres: Vec<f64> = TIME_FACTORS.iter().map(|t| t * h * h / c_v).collect();
    let times: Vec<f64> = centres
        .iter()
        .flat_map(|&tc| {
            (0..WINDOW_SAMPLES)
                .map(move |j| tc + window * (j as f64 / (WINDOW_SAMPLES - 1) as f64 - 0.5))
        })
        .collect();
    if times[0] <= 0.0 || centres[0] + 0.5 * window >= centres[1] - 0.5 * window {
        return Err(format!(
            "{FILE}: the averaging window ({window:.3} s) does not fit around the times of \
             T_v = {TIME_FACTORS:?} ({centres:?} s): the consolidation is too fast for the \
             column's period"
        ));
    }
    let t_last = *times.last().unwrap();
    if t_last > case.run.t_end + 1e-9 {
        return Err(format!(
            "{FILE}: run.t_end = {} s ends before the last window ({t_last:.3} s)",
            case.run.t_end
        ));
    }
    // The loaded run and its unloaded twin (the control), sampled at the same times: per
    // state the pressure bins and the settlement.
    let sampled = |c: &CaseFile, sub: &str| -> Result<(Vec<Sample>, RunInfo), String> {
        let mut out = Vec::new();
        let (_res, _solver, info) = ctx.run_sampled(c, FILE, sub, &times, &mut |_, st| {
            out.push((pressure_bins(st, h, x0, x1), settlement(st, h, dx, x0, x1)));
        })?;
        if out.len() != times.len() {
            return Err(format!(
                "the {sub} run stopped before the last window ({} of {} samples)",
                out.len(),
                times.len()
            ));
        }
        Ok((out, info))
    };
    let mut control = case.clone();
    control.load = None;
    let (raw, info) = sampled(&case, "run")?;
    let (base, info_control) = sampled(&control, "control")?;
    let t_v_of = |t: f64| c_v * t / (h * h);
    let mut plot = Plot::new(
        &format!("Terzaghi consolidation, q = {q} Pa, B = {b:.3}, dx = {dx} m"),
        "excess pore pressure u / q (window mean)",
        "depth below the drained top z / H",
    );
    let mut checks = vec![Check::new(
        "water's load share B = K_w / (K_w + E_oed)",
        b,
        MIN_B,
        ErrorKind::Absolute,
        None,
        "",
    )];
    // B below MIN_B fails: the series would be far from Terzaghi's incompressible one.
    checks[0].pass = Some(b >= MIN_B);
    for (k, &t_v) in TIME_FACTORS.iter().enumerate() {
        let w = &raw[k * WINDOW_SAMPLES..(k + 1) * WINDOW_SAMPLES];
        let wc = &base[k * WINDOW_SAMPLES..(k + 1) * WINDOW_SAMPLES];
        let ts = &times[k * WINDOW_SAMPLES..(k + 1) * WINDOW_SAMPLES];
        let mut worst = 0.0f64;
        let mut pts = Vec::new();
        for j in 0..BINS {
            let zr = (j as f64 + 0.5) / BINS as f64;
            let u = (mean(w.iter().map(|r| r.0[j])) - mean(wc.iter().map(|r| r.0[j]))) / q;
            let u_ref = mean(ts.iter().map(|&t| excess_pressure(zr, t_v_of(t), b)));
            // An empty bin (NaN) makes the measure NaN: it fails.
            worst = if u.is_nan() {
                f64::NAN
            } else {
                worst.max((u - u_ref).abs())
            };
            pts.push((u, zr));
        }
        let line: Vec<(f64, f64)> = (0..=50)
            .map(|j| {
                let zr = j as f64 / 50.0;
                (
                    mean(ts.iter().map(|&t| excess_pressure(zr, t_v_of(t), b))),
                    zr,
                )
            })
            .collect();
        plot.add(&format!("SPH, T_v = {t_v}"), pts, Style::Points, k);
        plot.add(&format!("Terzaghi, T_v = {t_v}"), line, Style::Line, k);
        checks.push(Check::new(
            format!("excess pore pressure at T_v = {t_v}: max |u − u_ref| / q"),
            worst,
            0.0,
            ErrorKind::Norm,
            Some(TOLERANCE),
            "",
        ));
        // The top row's centre is dx/2 below the surface.
        let zr0 = 0.5 * dx / h;
        let s_ref = mean(ts.iter().map(|&t| settlement_ratio(zr0, t_v_of(t), b))) * s_inf;
        checks.push(Check::new(
            format!("settlement at T_v = {t_v} (s_∞ = {:.3} mm)", s_inf * 1e3),
            (mean(w.iter().map(|r| r.1)) - mean(wc.iter().map(|r| r.1))) * 1e3,
            s_ref * 1e3,
            ErrorKind::Relative,
            Some(TOLERANCE),
            "mm",
        ));
    }
    plot.legend_right = true;
    Ok(CaseOutcome {
        checks,
        plot,
        runs: vec![info, info_control],
        notes: format!(
            "c_v = k E_oed / γw = {c_v:.4e} m²/s (E_oed = {e_oed:.1} Pa, K_w = {k_w:.4e} Pa); \
             T_v = 0.05, 0.2, 0.5 at t = {:.3}, {:.3}, {:.3} s; means over {WINDOW_PERIODS} \
             periods of {period:.4} s ({WINDOW_SAMPLES} states) around each, less the same \
             means of the unloaded control run",
            centres[0], centres[1], centres[2]
        ),
    })
}
