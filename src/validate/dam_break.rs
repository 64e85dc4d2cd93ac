//! Dam break (`cases/dam_break.toml`): the surge front Z/L against T* = t √(2g/L), checked
//! against Martin & Moyce (1952), n² = 2 (`reference/dam_break_martin_moyce_1952.csv`), with
//! one release delay fitted per run (0 ≤ s ≤ 0.3 T*: the gate's opening time, which neither
//! experiment reports): every point with T* ≤ 2.6 within 5 %, and a delay at the bound fails.
//! A convergence check: the front at T* = 2 moves by at most 3 % from dx to dx/2. Koshizuka &
//! Oka's experiment (1996, via PySPH's `db_exp_data.py`) and their MPS computation stay on the
//! plot and in the table as reported diagnostics (docs/validation.md, "Dam break").

use super::plot::{Plot, Style};
use super::{read_xy, CaseOutcome, Check, Ctx, ErrorKind, RunInfo};
use crate::case::CaseFile;
use crate::physics::KIND_WATER;
use crate::state::State;

pub const FILE: &str = "cases/dam_break.toml";
/// Koshizuka & Oka's experiment: reported (diagnostics), on the plot.
pub const REFERENCE: &str = "dam_break_koshizuka_oka_1996.csv";
/// The checked reference.
pub const MARTIN_MOYCE: &str = "dam_break_martin_moyce_1952.csv";
/// Koshizuka & Oka's own MPS computation of their experiment: on the plot and in a
/// diagnostic (how far the reference's own model is from the reference's experiment).
pub const KO_MPS: &str = "dam_break_koshizuka_oka_1996_mps.csv";
pub const TOLERANCE: f64 = 0.05;
/// Koshizuka & Oka's points reported up to this T*.
pub const T_STAR_MAX: f64 = 2.5;
/// Martin & Moyce's points checked up to this T*.
pub const MM_T_STAR_MAX: f64 = 2.6;
/// The largest release delay fitted (T*); a fit at it fails.
pub const DELAY_MAX: f64 = 0.3;
/// The range of the delay that best fits Koshizuka & Oka (a reported diagnostic) [T*].
pub const KO_DELAY_MAX: f64 = 0.5;
/// The convergence check: Z/L at this T* from dx to dx/2 within `CONVERGENCE`.
pub const CONVERGENCE_T_STAR: f64 = 2.0;
pub const CONVERGENCE: f64 = 0.03;

/// Leading edge of the water: the largest x of a water particle that has another water
/// particle within 1.5 dx (an isolated droplet ahead of the surge is not the front), plus
/// dx/2 (the particle's own extent, as for the free-surface levels).
pub fn front(st: &State, dx: f64) -> f64 {
    let mut xs: Vec<(f64, f64)> = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER)
        .map(|i| (st.pos[i].x as f64, st.pos[i].y as f64))
        .collect();
    xs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let r2 = (1.5 * dx) * (1.5 * dx);
    for (k, &(x, y)) in xs.iter().enumerate() {
        // Candidates for a neighbour lie within 1.5 dx in x: scan both ways in the sorted list.
        let near = xs[k + 1..]
            .iter()
            .take_while(|q| x - q.0 <= 1.5 * dx)
            .chain(xs[..k].iter().rev().take_while(|q| q.0 - x <= 1.5 * dx))
            .any(|q| (q.0 - x).powi(2) + (q.1 - y).powi(2) <= r2);
        if near {
            return x + 0.5 * dx;
        }
    }
    f64::NAN
}

/// The model's Z/L at `t` (T*), linear between samples of `curve` (T*, Z/L, increasing T*);
/// 1 (the column's edge) before release.
pub fn z_at(curve: &[(f64, f64)], t: f64) -> f64 {
    if t <= 0.0 {
        return 1.0;
    }
    match curve.windows(2).find(|w| w[0].0 <= t && t <= w[1].0) {
        Some(w) => w[0].1 + (w[1].1 - w[0].1) * (t - w[0].0) / (w[1].0 - w[0].0),
        None => f64::NAN,
    }
}

/// The delay s (T*, 0 to `max` in steps of 0.005) that, added to the model's release, best
/// fits an experiment (least squares of the relative error of Z at the reference times,
/// model read at T* - s), and the largest relative error left after it. A real front that
/// only started later (a gate lifted in a finite time) fits with a small residual; a front
/// that moves at another speed does not.
pub fn best_delay(curve: &[(f64, f64)], refs: &[(f64, f64)], max: f64) -> (f64, f64) {
    let errors = |s: f64| -> Vec<f64> {
        refs.iter()
            .map(|&(t, z)| z_at(curve, t - s) / z - 1.0)
            .collect()
    };
    let sse = |s: f64| errors(s).iter().map(|e| e * e).sum::<f64>();
    let s = (0..=(max / 0.005).round() as usize)
        .map(|k| 0.005 * k as f64)
        .min_by(|a, b| sse(*a).total_cmp(&sse(*b)))
        .unwrap_or(0.0);
    let worst = errors(s).iter().fold(0.0f64, |m, e| m.max(e.abs()));
    (s, worst)
}

/// The reference time at which `curve` (T*, Z/L) is farthest from `refs`, relatively:
/// (T*, Z/L of the curve, Z/L of the reference). For the two MPS diagnostics: K&O's MPS
/// computation against their experiment, and the model against that computation.
pub fn worst_point(curve: &[(f64, f64)], refs: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    refs.iter()
        .map(|&(t, z)| (t, z_at(curve, t), z))
        .filter(|p| p.1.is_finite())
        .max_by(|a, b| (a.1 / a.2 - 1.0).abs().total_cmp(&(b.1 / b.2 - 1.0).abs()))
}

/// The points of `data` (T*, Z/L) with 0 < T* <= t_max.
fn within(data: &[(f64, f64)], t_max: f64) -> Vec<(f64, f64)> {
    data.iter()
        .copied()
        .filter(|&(t, _)| t > 0.0 && t <= t_max)
        .collect()
}

pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    let quick = ctx.quick();
    let ko = read_xy(&ctx.reference(REFERENCE))?;
    let mm = read_xy(&ctx.reference(MARTIN_MOYCE))?;
    let mps = read_xy(&ctx.reference(KO_MPS))?;
    // Standard and --fine: dx = 2.5 mm (58 particles across L); quick: the case's 5 mm (29
    // across). The convergence run at dx/2.
    let case = ctx.load(FILE, |c| {
        if !quick {
            c.resolution.dx = 0.0025;
        }
    })?;
    let w = case.water.as_ref().ok_or("dam_break case has no water")?;
    let l = w.regions[0].x[1] - w.regions[0].x[0];
    let ts = (2.0 * case.gravity / l).sqrt();
    let dx = case.resolution.dx;
    let mm_refs = within(&mm, MM_T_STAR_MAX);
    let ko_refs = within(&ko, T_STAR_MAX);
    // Every 0.05 T* (the delayed reading interpolates between samples), plus the times of
    // both experiments.
    let t_max = MM_T_STAR_MAX;
    let mut times: Vec<f64> = (1..=(t_max / 0.05).round() as usize)
        .map(|k| 0.05 * k as f64 / ts)
        .collect();
    times.extend(mm_refs.iter().chain(&ko_refs).map(|r| r.0 / ts));
    times.push(CONVERGENCE_T_STAR / ts);
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let front_curve = |c: &CaseFile, sub: &str| -> Result<(Vec<(f64, f64)>, RunInfo), String> {
        let mut c = c.clone();
        c.run.t_end = t_max / ts;
        let d = c.resolution.dx;
        let mut curve: Vec<(f64, f64)> = vec![(0.0, 1.0)];
        let (_r, _s, info) = ctx.run_sampled(&c, FILE, sub, &times, &mut |t, st| {
            curve.push((t * ts, front(st, d) / l));
        })?;
        Ok((curve, info))
    };
    let (curve, info) = front_curve(&case, "run")?;
    let mut half = case.clone();
    half.resolution.dx = 0.5 * dx;
    let (curve_half, info_half) = front_curve(&half, "run_half_dx")?;
    let mut checks = Vec::new();
    // Martin & Moyce with the fitted release delay.
    let (delay, _) = best_delay(&curve, &mm_refs, DELAY_MAX);
    for &(tr, zr) in &mm_refs {
        checks.push(Check::new(
            format!("Z/L at T* = {tr:.3} (M&M), model at T* - s"),
            z_at(&curve, tr - delay),
            zr,
            ErrorKind::Relative,
            Some(TOLERANCE),
            "",
        ));
    }
    // The delay must lie inside its range: at the bound the fit wanted more (a front that
    // does not move like the experiment's). s >= 0 by construction; the grid's last step
    // below the bound passes.
    checks.push(Check::new(
        format!("fitted release delay s (T*), below {DELAY_MAX}"),
        delay,
        0.0,
        ErrorKind::Absolute,
        Some(DELAY_MAX - 0.0025),
        "",
    ));
    let (z1, z2) = (
        z_at(&curve, CONVERGENCE_T_STAR),
        z_at(&curve_half, CONVERGENCE_T_STAR),
    );
    checks.push(Check::new(
        format!(
            "convergence: Z/L at T* = {CONVERGENCE_T_STAR} at dx/2 = {} m against dx",
            0.5 * dx
        ),
        z2,
        z1,
        ErrorKind::Relative,
        Some(CONVERGENCE),
        "",
    ));
    let reported =
        |label: String, z: f64, zr: f64| Check::new(label, z, zr, ErrorKind::Relative, None, "");
    // Koshizuka & Oka's experiment, the model released at t = 0 (reported).
    for &(tr, zr) in &ko_refs {
        checks.push(reported(
            format!("diagnostic: Z/L at T* = {tr:.3} against K&O's experiment"),
            z_at(&curve, tr),
            zr,
        ));
    }
    let (ko_delay, ko_left) = best_delay(&curve, &ko_refs, KO_DELAY_MAX);
    checks.push(Check::new(
        "diagnostic: release delay that best fits K&O (T*)",
        ko_delay,
        0.0,
        ErrorKind::Absolute,
        None,
        "",
    ));
    // The experimenters' own computation, measured as the model is (reported, not checked).
    let (mps_t, mps_z, mps_ref) = worst_point(&mps, &ko_refs)
        .ok_or("the K&O MPS curve does not cover the reference times")?;
    checks.push(reported(
        format!("diagnostic: K&O's own MPS, Z/L at T* = {mps_t:.3} (its largest error)"),
        mps_z,
        mps_ref,
    ));
    let (t, z, zr) = worst_point(&curve, &within(&mps, T_STAR_MAX))
        .ok_or("the model's curve does not cover K&O's MPS times")?;
    checks.push(reported(
        format!("diagnostic: the model against K&O's MPS, at T* = {t:.3} (largest)"),
        z,
        zr,
    ));
    let mut plot = Plot::new(
        &format!("Dam break surge front, L = {l} m, dx = {dx} m"),
        "T* = t √(2g/L)",
        "Z/L",
    );
    plot.add("SPH (leading edge + dx/2)", curve.clone(), Style::Line, 0);
    plot.add(
        &format!("SPH released s = {delay:.3} T* later (checked)"),
        curve.iter().map(|&(t, z)| (t + delay, z)).collect(),
        Style::Line,
        4,
    );
    plot.add(
        &format!("SPH at dx/2 = {} m", 0.5 * dx),
        curve_half,
        Style::Line,
        5,
    );
    plot.add(
        "Martin & Moyce (1952), n² = 2, a = 2.25 in (checked)",
        mm.into_iter().filter(|p| p.0 <= 3.0).collect(),
        Style::Points,
        2,
    );
    plot.add(
        "Koshizuka & Oka (1996), experiment (reported)",
        ko,
        Style::Points,
        1,
    );
    plot.add(
        "Koshizuka & Oka (1996), their MPS computation (reported)",
        mps.into_iter().filter(|p| p.0 <= 3.0).collect(),
        Style::Line,
        3,
    );
    Ok(CaseOutcome {
        checks,
        plot,
        runs: vec![info, info_half],
        notes: format!(
            "front = largest x of a water particle with another water particle within 1.5 dx, \
             + dx/2; checked against Martin & Moyce (1952, n² = 2, T* <= {MM_T_STAR_MAX}) with \
             the release delay fitted in [0, {DELAY_MAX}] T*: s = {delay:.3} T*; diagnostics \
             (not checked): Koshizuka & Oka's experiment (PySPH db_exp_data.py), fitted best by \
             a delay of {ko_delay:.3} T* leaving at most {:.1} %, and their own MPS computation \
             (PySPH ko_mps_data), {:+.1} % from their experiment at T* = {mps_t:.3}",
            100.0 * ko_left,
            100.0 * (mps_z / mps_ref - 1.0)
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn front_ignores_an_isolated_droplet() {
        let mut st = State::default();
        for i in 0..10 {
            st.push(
                Vec2::new(0.005 + 0.01 * i as f32, 0.005),
                KIND_WATER,
                1000.0,
                [0.0; 4],
            );
        }
        let f = front(&st, 0.01);
        assert!((f - 0.1).abs() < 1e-6, "{f}");
        st.push(Vec2::new(0.2, 0.005), KIND_WATER, 1000.0, [0.0; 4]);
        let g = front(&st, 0.01);
        assert!((g - 0.1).abs() < 1e-6, "droplet counted: {g}");
        // A second particle next to the droplet makes it part of the front.
        st.push(Vec2::new(0.19, 0.005), KIND_WATER, 1000.0, [0.0; 4]);
        let h = front(&st, 0.01);
        assert!((h - 0.205).abs() < 1e-6, "{h}");
    }

    #[test]
    fn worst_point_is_the_largest_relative_error() {
        let curve = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)];
        // At 0.5: 1.5 against 1.5 (0 %); at 1.5: 3.0 against 2.5 (+20 %); at 2.0: 4 against 4.4.
        let refs = [(0.5, 1.5), (1.5, 2.5), (2.0, 4.4)];
        let (t, z, zr) = worst_point(&curve, &refs).unwrap();
        assert_eq!((t, z, zr), (1.5, 3.0, 2.5));
        // A reference time past the curve's end is not read.
        assert_eq!(worst_point(&curve, &[(3.0, 1.0)]), None);
    }

    #[test]
    fn the_shipped_mps_curve_is_read_as_documented() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reference");
        let mps = read_xy(&dir.join(KO_MPS)).unwrap();
        let exp = read_xy(&dir.join(REFERENCE)).unwrap();
        assert_eq!(mps.len(), 18);
        assert!(mps.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 < w[1].1));
        // It starts at the column's edge and covers every checked time.
        assert!((mps[0].1 - 1.0).abs() < 0.01);
        assert!(mps.last().unwrap().0 > T_STAR_MAX);
        let refs: Vec<_> = exp
            .into_iter()
            .filter(|p| p.0 > 0.0 && p.0 <= T_STAR_MAX)
            .collect();
        assert_eq!(refs.len(), 6);
    }

    #[test]
    fn a_late_release_is_found_as_a_delay() {
        // The model's front moves as Z/L = 1 + T*^2; the "experiment" started 0.2 later.
        let curve: Vec<(f64, f64)> = (0..=25)
            .map(|k| 0.1 * k as f64)
            .map(|t| (t, 1.0 + t * t))
            .collect();
        assert!((z_at(&curve, 0.25) - 1.065).abs() < 1e-12);
        assert_eq!(z_at(&curve, -0.1), 1.0);
        let late: Vec<(f64, f64)> = [0.5, 1.0, 1.5, 2.0]
            .iter()
            .map(|&t: &f64| (t, 1.0 + (t - 0.2f64).max(0.0).powi(2)))
            .collect();
        let (s, left) = best_delay(&curve, &late, 0.5);
        assert!((s - 0.2).abs() < 1e-9, "{s}");
        assert!(left < 0.01, "{left}");
        // The same front at 0.8 of the speed is no delay: a residual is left.
        let slow: Vec<(f64, f64)> = [0.5, 1.0, 1.5, 2.0]
            .iter()
            .map(|&t: &f64| (t, 1.0 + 0.8 * t * t))
            .collect();
        let (_, left) = best_delay(&curve, &slow, 0.5);
        assert!(left > 0.02, "{left}");
        // A front that wanted a longer delay than allowed is fitted at the bound, which the
        // delay check (|s| <= DELAY_MAX - 0.0025) fails.
        let later: Vec<(f64, f64)> = [0.8, 1.2, 2.0, 2.5]
            .iter()
            .map(|&t: &f64| (t, 1.0 + (t - 0.45f64).max(0.0).powi(2)))
            .collect();
        let (s, _) = best_delay(&curve, &later, DELAY_MAX);
        assert!((s - DELAY_MAX).abs() < 1e-9, "{s}");
        let c = Check::new(
            "s",
            s,
            0.0,
            ErrorKind::Absolute,
            Some(DELAY_MAX - 0.0025),
            "",
        );
        assert_eq!(c.pass, Some(false));
    }
}
