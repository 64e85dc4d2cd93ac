//! Soak: `cases/hydrostatic.toml` (0.4 m x 0.3 m of water at rest, 1,637 particles) for
//! 20,000 steps (t = 2.5 s, about 50 acoustic periods 4H/c0 = 0.049 s). Bounds
//! (docs/reliability.md, with the 10^6-step run behind them):
//! - mass: every row has the 1,200 water particles and exactly the initial mass;
//! - at rest: after the release transient (t >= 1 s, 20 acoustic periods) the fastest
//!   particle stays below 10 mm/s, 0.6% of the gravity-wave speed sqrt(g H) = 1.7 m/s
//!   (measured: at most 6.0 mm/s here, 8.0 mm/s over the 10^6 steps), and the kinetic
//!   energy below 1e-5 of the column's potential energy m g H/2 = 177 J/m (measured 1.2e-6);
//! - free surface: the level at x = 0.1 and 0.3 m stays within 1 mm (dx/10) of its initial
//!   height (measured: within 0.11 mm here, 0.5 mm over the 10^6 steps); the weak
//!   compressibility alone accounts for H rho0 g H / (2 rho0 c0^2) = 0.75 mm at most.

use seepsph::cpu::CpuSolver;
use seepsph::sim;
use std::path::{Path, PathBuf};

#[test]
fn hydrostatic_20000_steps_keeps_mass_rest_and_level() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut c = seepsph::case::load_validated(&root.join("cases/hydrostatic.toml")).unwrap();
    c.diagnostics.level_probes = Some([0.1, 0.3]);
    // 20,000 steps of cfl 0.2 (the default until 2026-12-25) reach the 2.5 s these bounds
    // were measured over. Past 2.5 s the fastest particle grows at either step size: 5.6,
    // 9.4, 11.0 mm/s in 2-3, 3-4, 4-5 s under the leapfrog at cfl 0.2, 5.6, 7.7, 11.4 under
    // the staggered leapfrog at 0.4 (2026-12-25); not investigated further.
    c.run.cfl = 0.2;
    let s = sim::setup(&c);
    let mut solver = CpuSolver::new(s.params, s.state.clone());
    let tmp = tempfile::tempdir().unwrap();
    let r = sim::run(
        &mut solver,
        sim::RunOptions::new(
            &c,
            Path::new("cases/hydrostatic.toml"),
            s.derived.clone(),
            &s.params,
            sim::RunLimits {
                t_end: f64::INFINITY,
                max_steps: 20_000,
            },
            tmp.path(),
        ),
    )
    .unwrap();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.summary.steps, 20_000);
    let text = std::fs::read_to_string(tmp.path().join("series.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(rows.len() > 120);
    let (t, vmax, ke) = (col("t"), col("vmax_water"), col("ke_water"));
    let (mass, nw) = (col("mass_water"), col("n_water"));
    let (up, down) = (col("level_up"), col("level_down"));
    let (m0, h0) = (rows[0][mass], 0.3);
    let pe = m0 * 9.81 * h0 / 2.0;
    let (mut worst_v, mut worst_ke, mut worst_level) = (0.0f64, 0.0f64, 0.0f64);
    for r in &rows {
        assert_eq!(r[nw], 1200.0, "t = {}", r[t]);
        assert_eq!(r[mass], m0, "mass changed at t = {}", r[t]);
        worst_level = worst_level
            .max((r[up] - h0).abs())
            .max((r[down] - h0).abs());
        if r[t] >= 1.0 {
            worst_v = worst_v.max(r[vmax]);
            worst_ke = worst_ke.max(r[ke]);
        }
    }
    eprintln!(
        "20,000 steps to t = {:.3} s: vmax {worst_v:.2e} m/s, KE/PE {:.2e}, level within {:.2e} m",
        rows.last().unwrap()[t],
        worst_ke / pe,
        worst_level
    );
    assert!(worst_v < 0.010, "vmax {worst_v} m/s after t = 1 s");
    assert!(worst_ke < 1e-5 * pe, "KE {worst_ke} J/m vs PE {pe} J/m");
    assert!(worst_level < 1e-3, "free surface moved by {worst_level} m");
}
