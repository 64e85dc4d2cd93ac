//! Dry granular column collapse (`cases/column_collapse.toml`, the aluminium-bar column of
//! Bui, Fukagawa, Sako & Ohno 2008, 0.2 m × 0.1 m, φ = 19.8°, c = 0): final run-out and final
//! height at the wall against the experiment, within 10 %, and the deposit's mean surface
//! slope within 3° of the experiment's.
//!
//! The reference is the experiment's final free surface, digitised (`reference/
//! column_collapse_bui_2008.csv`, which names its source). Its run-out and height at the
//! wall are read off that profile with the same definitions as the model's deposit: the toe
//! is where the deposit becomes thinner than `MIN_THICKNESS`, the height is the surface at
//! the wall.

pub use super::collapse_profile::{
    block_kept, furthest, height_at, profile, run_out, surface, surface_area, surface_rms,
    surface_run_out, surface_slope,
};
use super::plot::{Plot, Style};
use super::{read_xy, CaseOutcome, Check, Ctx, ErrorKind};
use crate::physics::KIND_SOIL;

pub const FILE: &str = "cases/column_collapse.toml";
pub const REFERENCE: &str = "column_collapse_bui_2008.csv";
/// The experiment's failure line, the edge of the block that did not move.
pub const FAILURE_LINE: &str = "column_collapse_bui_2008_failure.csv";
/// A particle "did not move" when its horizontal displacement is at most this (m): one bar's
/// diameter (1 mm).
pub const STILL: f64 = 0.001;
pub const TOLERANCE: f64 = 0.10;
/// The mean surface slope (0.1 to 0.9 of the run-out) within this of the experiment's [deg].
pub const SLOPE_TOLERANCE_DEG: f64 = 3.0;
/// The deposit ends where it is thinner than this (m): a layer a few bars thick (the bars are
/// 1 and 1.5 mm); in particle terms, at least 2 particles per dx-wide column at dx = 4 mm and
/// 3 at dx = 2 mm. The experiment's digitised surface runs on, thinning, to 1.5 mm at
/// 0.44 m, where a single bar is all that is left and the digitising is the least sure.
pub const MIN_THICKNESS: f64 = 0.005;
pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    let fine = ctx.fine();
    // The experiment's final surface (x, y), from the wall out.
    let exp = read_xy(&ctx.reference(REFERENCE))?;
    if exp.len() < 2 || exp.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err(format!(
            "{REFERENCE}: the surface needs at least two points in increasing x"
        ));
    }
    let ref_runout = surface_run_out(&exp, MIN_THICKNESS);
    let ref_height = height_at(&exp, 0.0);
    let ref_slope = surface_slope(&exp, ref_runout);
    let line = read_xy(&ctx.reference(FAILURE_LINE))?;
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
    let top = surface(&bins, dx);
    let slope = surface_slope(&top, ro);
    let rms = surface_rms(&top, &exp);
    let kept = block_kept(st, &line);
    let checks = vec![
        Check::new(
            "final run-out (toe of the ≥5 mm deposit)",
            ro,
            ref_runout,
            ErrorKind::Relative,
            Some(TOLERANCE),
            "m",
        ),
        Check::new(
            "final height at the wall",
            h_wall,
            ref_height,
            ErrorKind::Relative,
            Some(TOLERANCE),
            "m",
        ),
        Check::new(
            "mean deposit surface slope (deg), 0.1-0.9 of the run-out",
            slope,
            ref_slope,
            ErrorKind::Absolute,
            Some(SLOPE_TOLERANCE_DEG),
            "°",
        ),
        Check::new(
            "surface height, RMS difference from the experiment's",
            rms,
            0.0,
            ErrorKind::Absolute,
            None,
            "m",
        ),
        Check::new(
            "soil of the experiment's still block that moved ≤ 1 mm (fraction)",
            kept,
            1.0,
            ErrorKind::Ratio,
            None,
            "",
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
    plot.add(
        "experiment (Bui et al. 2008): final surface",
        exp.clone(),
        Style::Line,
        1,
    );
    plot.add(
        "experiment: failure line (edge of the still block)",
        line.clone(),
        Style::Line,
        2,
    );
    plot.add(
        "experiment: run-out (5 mm thick)",
        vec![(ref_runout, 0.0), (ref_runout, 0.02)],
        Style::Line,
        1,
    );
    Ok(CaseOutcome {
        checks,
        plot,
        runs: vec![info],
        notes: format!(
            "run-out = far edge of the last dx-wide column, in the unbroken run from the wall, \
             at least {MIN_THICKNESS} m thick (particles x dx); with a one-particle threshold \
             {ro1:.4} m; furthest particle + dx/2 = {far:.4} m; largest soil speed at the end \
             {vmax:.2e} m/s; the experiment's digitised surface ({n} points) gives the run-out \
             where it is {MIN_THICKNESS} m high, its height at x = 0, its slope over the same \
             window, and its area {area:.5} m^2 (the column's 0.02 m^2); friction angle \
             {friction_angle}°",
            n = exp.len(),
            area = surface_area(&exp),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::State;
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
        assert!((surface_slope(&surface(&ramp, 0.01), 0.2) - 45.0).abs() < 1e-9);
    }

    #[test]
    fn a_measured_surface_gives_its_run_out_height_and_area() {
        // A 0.1 m high plateau to x = 0.1, then a straight 45° face to the floor at 0.2.
        let s = [(0.0, 0.1), (0.1, 0.1), (0.2, 0.0)];
        assert!((height_at(&s, 0.0) - 0.1).abs() < 1e-12);
        assert!((height_at(&s, 0.15) - 0.05).abs() < 1e-12);
        assert!((height_at(&s, 0.3) - 0.0).abs() < 1e-12);
        assert!((surface_run_out(&s, 0.005) - 0.195).abs() < 1e-12);
        assert!(surface_run_out(&s, 0.2).is_nan());
        assert!((surface_area(&s) - 0.015).abs() < 1e-12);
        // A model 1 cm above the plateau and on the face: RMS of 1 cm and 0.
        let m = [(0.05, 0.11), (0.15, 0.05)];
        assert!((surface_rms(&m, &s) - (0.0001f64 / 2.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_still_block_is_the_soil_behind_the_failure_line_that_did_not_move() {
        // A 45° failure line from (0, 0.1) to (0.1, 0): the block is x0 < 0.1 - y0.
        let line = [(0.0, 0.1), (0.1, 0.0)];
        let mut st = State::default();
        for (x, y) in [(0.02, 0.05), (0.04, 0.02), (0.06, 0.01), (0.09, 0.05)] {
            st.push(Vec2::new(x, y), KIND_SOIL, 2650.0, [0.0; 4]);
        }
        // Three start inside; one of them slides 2 mm, one 0.5 mm; the outside one flows.
        st.pos[1].x += 0.002;
        st.pos[2].x += 0.0005;
        st.pos[3].x += 0.05;
        assert!((block_kept(&st, &line) - 2.0 / 3.0).abs() < 1e-12);
        st.pos[0].x -= 0.003;
        assert!((block_kept(&st, &line) - 1.0 / 3.0).abs() < 1e-12);
        assert!(block_kept(&State::default(), &line).is_nan());
    }

    #[test]
    fn the_shipped_experiment_is_this_columns_deposit() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reference")
            .join(REFERENCE);
        let exp = read_xy(&path).unwrap();
        assert_eq!(exp.len(), 23);
        // Mass: the deposit's area against the column's 0.2 m x 0.1 m (a dense deposit of
        // the same bars; a damaged or wrong file misses it).
        let area = surface_area(&exp);
        assert!((area / 0.02 - 1.0).abs() < 0.03, "area {area}");
        // The undisturbed block keeps the column's height at the wall.
        assert!((height_at(&exp, 0.0) - 0.1).abs() < 0.002);
        let ro = surface_run_out(&exp, MIN_THICKNESS);
        assert!((0.38..0.41).contains(&ro), "run-out {ro}");
        let slope = surface_slope(&exp, ro);
        assert!((10.0..20.0).contains(&slope), "slope {slope}");
        // The failure line runs from the top near the wall to the floor inside the column.
        let line = read_xy(&path.with_file_name(FAILURE_LINE)).unwrap();
        let (top, foot) = (line[0], line[line.len() - 1]);
        assert!(top.0 < 0.05 && (top.1 - 0.1).abs() < 0.002, "{top:?}");
        assert!(foot.0 < 0.2 && foot.1 < 0.002, "{foot:?}");
    }
}
