//! Dry granular column collapse (`cases/column_collapse.toml`, the aluminium-bar column of
//! Bui, Fukagawa, Sako & Ohno 2008, 0.2 m × 0.1 m, φ = 19.8°, c = 0): final run-out and final
//! height at the wall against the experiment, within 10 %.
//!
//! The reference values are read from `reference/column_collapse_bui_2008.csv`; a value that
//! is `nan` there (not located in a citable source) is reported without pass/fail.

use super::plot::{Plot, Style};
use super::{read_xy, CaseOutcome, Check, Ctx, ErrorKind};
use crate::physics::KIND_SOIL;
use crate::state::State;

pub const FILE: &str = "cases/column_collapse.toml";
pub const REFERENCE: &str = "column_collapse_bui_2008.csv";
pub const TOLERANCE: f64 = 0.10;
/// The deposit ends where it is thinner than this (m): a layer a few bars thick (the bars are
/// 1 and 1.5 mm) is what the experiment's photographs show as the toe; in particle terms,
/// at least 2 particles per dx-wide column at dx = 4 mm and 3 at dx = 2 mm.
pub const MIN_THICKNESS: f64 = 0.005;

/// The deposit profile: for each column of width dx from the wall, the number of soil
/// particles and the top of the highest one + dx/2 (0 where empty).
pub fn profile(st: &State, dx: f64, width: f64) -> Vec<(usize, f64)> {
    let n = (width / dx).ceil() as usize + 1;
    let mut bins = vec![(0usize, 0.0f64); n];
    for i in 0..st.len() {
        if st.kind[i] != KIND_SOIL {
            continue;
        }
        let x = st.pos[i].x as f64;
        let k = ((x / dx).floor().max(0.0) as usize).min(n - 1);
        bins[k].0 += 1;
        bins[k].1 = bins[k].1.max(st.pos[i].y as f64 + 0.5 * dx);
    }
    bins
}

/// Run-out: the toe of the continuous deposit, i.e. the far edge of the last column of the
/// unbroken run of columns, from the wall, whose mean thickness (particles x dx, the column's
/// area over its width) is at least `min_thickness` (a one-particle-thin tail and isolated
/// particles are not deposit). Independent of the resolution for a resolved deposit.
pub fn run_out(bins: &[(usize, f64)], dx: f64, min_thickness: f64) -> f64 {
    let k = bins
        .iter()
        .take_while(|b| b.0 as f64 * dx >= min_thickness * (1.0 - 1e-9))
        .count();
    k as f64 * dx
}

/// Mean slope (degrees) of the deposit surface from 0.1 to 0.9 of the run-out: the
/// least-squares line through the column tops there.
pub fn surface_slope(bins: &[(usize, f64)], dx: f64, run_out: f64) -> f64 {
    let pts: Vec<(f64, f64)> = bins
        .iter()
        .enumerate()
        .map(|(k, b)| ((k as f64 + 0.5) * dx, b.1))
        .filter(|p| p.0 >= 0.1 * run_out && p.0 <= 0.9 * run_out)
        .collect();
    let n = pts.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (sxx, sxy) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.0 * p.1));
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    (-slope).atan().to_degrees()
}

/// Furthest soil particle + dx/2 (for the notes).
pub fn furthest(st: &State, dx: f64) -> f64 {
    (0..st.len())
        .filter(|&i| st.kind[i] == KIND_SOIL)
        .map(|i| st.pos[i].x as f64 + 0.5 * dx)
        .fold(0.0, f64::max)
}

pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    let fine = ctx.fine();
    // reference rows: (0, run-out m), (1, height at the wall m)
    let r = read_xy(&ctx.reference(REFERENCE))?;
    let get = |k: f64| r.iter().find(|p| p.0 == k).map(|p| p.1).unwrap_or(f64::NAN);
    let (ref_runout, ref_height) = (get(0.0), get(1.0));
    // --fine: dx = 2 mm (5000 soil particles); standard and quick: the case's 4 mm.
    let case = ctx.load(FILE, |c| {
        if fine {
            c.resolution.dx = 0.002;
        }
        c.run.t_end = 1.0;
    })?;
    let dx = case.resolution.dx;
    let width = case.tank.width;
    let friction_angle = case
        .soil
        .as_ref()
        .map(|s| s.friction_angle)
        .unwrap_or(f64::NAN);
    let (res, mut solver, info) = ctx.run_sampled(&case, FILE, "run", &[], &mut |_, _| {})?;
    let _ = res;
    let st = solver.state();
    let bins = profile(st, dx, width);
    let ro = run_out(&bins, dx, MIN_THICKNESS);
    let ro1 = run_out(&bins, dx, dx);
    let far = furthest(st, dx);
    let h_wall = bins[0].1;
    let vmax = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_SOIL)
        .map(|i| st.vel[i].length() as f64)
        .fold(0.0, f64::max);
    let tol = |r: f64| r.is_finite().then_some(TOLERANCE);
    let slope = surface_slope(&bins, dx, ro);
    let checks = vec![
        Check::new(
            "final run-out (toe of the ≥5 mm deposit)",
            ro,
            ref_runout,
            ErrorKind::Relative,
            tol(ref_runout),
            "m",
        ),
        Check::new(
            "final height at the wall",
            h_wall,
            ref_height,
            ErrorKind::Relative,
            tol(ref_height),
            "m",
        ),
        Check::new(
            "mean deposit surface slope (deg) vs φ",
            slope,
            friction_angle,
            ErrorKind::Ratio,
            None,
            "°",
        ),
    ];
    let mut plot = Plot::new(
        &format!(
            "Granular column collapse, t = {:.2} s, dx = {dx} m",
            info.t_end
        ),
        "x (m)",
        "y (m)",
    );
    plot.legend_right = true;
    plot.add(
        "SPH soil particles, final",
        (0..st.len())
            .filter(|&i| st.kind[i] == KIND_SOIL)
            .map(|i| (st.pos[i].x as f64, st.pos[i].y as f64))
            .collect(),
        Style::Points,
        0,
    );
    plot.add(
        "initial column",
        vec![(0.0, 0.1), (0.2, 0.1), (0.2, 0.0)],
        Style::Line,
        3,
    );
    if ref_runout.is_finite() {
        plot.add(
            "experiment: run-out",
            vec![(ref_runout, 0.0), (ref_runout, 0.02)],
            Style::Line,
            1,
        );
    }
    if ref_height.is_finite() {
        plot.add(
            "experiment: height at the wall",
            vec![(0.0, ref_height), (0.03, ref_height)],
            Style::Line,
            1,
        );
    }
    Ok(CaseOutcome {
        checks,
        plot,
        runs: vec![info],
        notes: format!(
            "run-out = far edge of the last dx-wide column, in the unbroken run from the wall, \
             at least {MIN_THICKNESS} m thick (particles x dx); with a one-particle threshold \
             {ro1:.4} m; furthest particle + dx/2 = {far:.4} m; largest soil speed at the end \
             {vmax:.2e} m/s"
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn run_out_stops_at_the_thin_tail() {
        let mut st = State::default();
        let dx = 0.01;
        // 5 columns two particles high, then a one-particle tail of 3, then a gap and one more.
        for i in 0..5 {
            for j in 0..2 {
                let p = Vec2::new(0.005 + 0.01 * i as f32, 0.005 + 0.01 * j as f32);
                st.push(p, KIND_SOIL, 2650.0, [0.0; 4]);
            }
        }
        for i in 5..8 {
            st.push(
                Vec2::new(0.005 + 0.01 * i as f32, 0.005),
                KIND_SOIL,
                2650.0,
                [0.0; 4],
            );
        }
        st.push(Vec2::new(0.105, 0.005), KIND_SOIL, 2650.0, [0.0; 4]);
        let b = profile(&st, dx, 0.2);
        assert!((run_out(&b, dx, 0.02) - 0.05).abs() < 1e-9);
        assert!((run_out(&b, dx, 0.01) - 0.08).abs() < 1e-9);
        assert!((run_out(&b, dx, 0.015) - 0.05).abs() < 1e-9);
        assert!((b[0].1 - 0.02).abs() < 1e-6);
        assert!((furthest(&st, dx) - 0.11).abs() < 1e-6);
        // A 45° ramp of column tops.
        let ramp: Vec<(usize, f64)> = (0..20).map(|k| (5, 0.2 - 0.01 * k as f64)).collect();
        assert!((surface_slope(&ramp, 0.01, 0.2) - 45.0).abs() < 1e-9);
    }
}
