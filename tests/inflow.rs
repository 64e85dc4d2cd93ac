//! Inflow and outflow (cpu::inflow, shaders/inflow.wgsl) and heave detection: the level
//! follows its rising target, the weir holds its crest, water mass balances exactly
//! (held = initial + in - out, in particles), the spare slots running out stops the run with
//! a message naming inflow.capacity, the GPU adds and removes the same particles as the CPU,
//! and the failure detector fires on uplift or on a sustained speed.
//! The GPU tests need a wgpu adapter (they fail naming mesa-vulkan-drivers without one).

mod common;

use seepsph::case::{self, Failure};
use seepsph::cpu::CpuSolver;
use seepsph::gpu::solver::GpuSolver;
use seepsph::gpu::ContextOptions;
use seepsph::output::SeriesRow;
use seepsph::physics::{KIND_IDLE, KIND_WATER};
use seepsph::sim::{self, FailureDetector};
use seepsph::solver::Solver;
use seepsph::solver::StepError;

/// A 0.2 m x 0.5 m tank, water 0.2 m deep, and `extra` tables.
fn tank(extra: &str) -> case::CaseFile {
    let text = format!(
        r#"
name = "inflow_test"
[tank]
width = 0.2
height = 0.5
[resolution]
dx = 0.01
[water]
regions = [ {{ x = [0.0, 0.2], y = [0.0, 0.2] }} ]
[run]
t_end = 1.0
{extra}
"#
    );
    let c = case::parse(&text, "test").unwrap();
    case::validate(&c).unwrap_or_else(|e| panic!("{e}"));
    c
}

fn cpu(c: &case::CaseFile) -> CpuSolver {
    let s = sim::setup(c);
    CpuSolver::new(s.params, s.state)
}

fn water(st: &seepsph::state::State) -> usize {
    st.kind.iter().filter(|&&k| k == KIND_WATER).count()
}

#[test]
fn level_follows_the_rising_target_and_mass_balances() {
    let c = tank("[inflow]\nx = [0.0, 0.2]\nlevel = 0.2\nrise_rate = 0.2\nmax_level = 0.3\n");
    let mut s = cpu(&c);
    let n0 = water(&s.state);
    let cols = s.params.inflow_cols;
    assert_eq!(cols, 20);
    let spec = c.inflow_spec().unwrap();
    assert_eq!(s.state.idle() as u64, spec.capacity);
    let mut worst: f64 = 0.0;
    seepsph::cpu::cpu_advance(&mut s, 0.4, u64::MAX).unwrap();
    // Target 0.2 + 0.2 t, capped at 0.3 from t = 0.5. After 0.4 s it is 0.28; the surface
    // (highest particle + dx/2) may lag a row behind (added when a whole dx is missing)
    // and overshoot by dx/2.
    for _ in 0..10 {
        let next = s.time + 0.02;
        seepsph::cpu::cpu_advance(&mut s, next, u64::MAX).unwrap();
        let t = s.time;
        let target = (0.2 + 0.2 * t).min(0.3);
        let top = (0..s.state.len())
            .filter(|&i| s.state.kind[i] == KIND_WATER)
            .map(|i| s.state.pos[i].y as f64)
            .fold(0.0, f64::max)
            + 0.005;
        worst = worst.max((top - target).abs());
        assert!(
            top > target - 0.015 && top < target + 0.0075,
            "t = {t:.3}: surface {top:.4} m, target {target:.4} m"
        );
    }
    eprintln!("worst surface - target: {worst:.4} m");
    let f = s.inflow;
    assert!(f.spawned > 0 && f.spawned.is_multiple_of(cols), "{f:?}");
    assert_eq!(f.removed, 0);
    // Exact balance, in particles.
    assert_eq!(water(&s.state), n0 + f.spawned as usize);
    assert_eq!(s.state.idle(), spec.capacity as usize - f.spawned as usize);
    // The new particles came from the pool in slot order: ids n0.. are water now.
    let by_id = s.state.by_id();
    let first = by_id.len() - spec.capacity as usize;
    for k in 0..f.spawned as usize {
        assert_eq!(by_id.kind[first + k], KIND_WATER, "slot {k}");
    }
    for k in f.spawned as usize..spec.capacity as usize {
        assert_eq!(by_id.kind[first + k], KIND_IDLE, "slot {k}");
    }
}

#[test]
fn the_weir_removes_water_above_its_crest() {
    // Water 0.2 m deep, crest at 0.15 m: the five rows above go at the first step, and the
    // surface stays at the crest.
    let c = tank("[outflow]\nx = [0.0, 0.2]\ny = [0.15, 0.5]\n");
    let mut s = cpu(&c);
    let n0 = water(&s.state);
    s.step(1.0).unwrap();
    assert_eq!(s.inflow.removed, 5 * 20, "{:?}", s.inflow);
    assert_eq!(water(&s.state), n0 - 100);
    seepsph::cpu::cpu_advance(&mut s, 0.2, u64::MAX).unwrap();
    let top = (0..s.state.len())
        .filter(|&i| s.state.kind[i] == KIND_WATER)
        .map(|i| s.state.pos[i].y)
        .fold(0.0f32, f32::max);
    // (A particle may cross the crest within the last step; it goes at the next.)
    assert!(
        top < 0.151,
        "highest water particle at {top} m above the crest"
    );
    assert_eq!(
        water(&s.state) + s.inflow.removed as usize,
        n0,
        "mass must balance"
    );
}

#[test]
fn running_out_of_spare_particles_stops_the_run_naming_the_field() {
    // Room for one row only; the level must rise by more.
    let c = tank(
        "[inflow]\nx = [0.0, 0.2]\nlevel = 0.2\nrise_rate = 1.0\nmax_level = 0.4\ncapacity = 20\n",
    );
    let mut s = cpu(&c);
    let err = seepsph::cpu::cpu_advance(&mut s, 0.2, u64::MAX).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, StepError::InflowExhausted { capacity: 20, .. }),
        "{msg}"
    );
    assert!(msg.contains("inflow.capacity"), "{msg}");
    assert_eq!(s.inflow.spawned, 20);
}

#[test]
fn the_series_reports_mass_in_and_out_that_balance() {
    let c = tank(
        "[inflow]\nx = [0.0, 0.1]\nlevel = 0.2\nrise_rate = 0.5\nmax_level = 0.3\n[outflow]\nx = [0.1, 0.2]\ny = [0.18, 0.5]\n",
    );
    let mut s = cpu(&c);
    let dir = tempfile::tempdir().unwrap();
    let setup = sim::setup(&c);
    let limits = sim::RunLimits {
        t_end: 0.3,
        max_steps: 0,
    };
    let r = sim::run(
        &mut s,
        sim::RunOptions::new(
            &c,
            std::path::Path::new("test"),
            setup.derived,
            &setup.params,
            limits,
            dir.path(),
        ),
    )
    .unwrap();
    assert!(r.error.is_none(), "{:?}", r.error);
    let text = std::fs::read_to_string(dir.path().join("series.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (mw, mi, mo) = (col("mass_water"), col("mass_in"), col("mass_out"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    let m0 = rows[0][mw];
    let last = rows.last().unwrap();
    assert!(
        last[mi] > 0.0 && last[mo] > 0.0,
        "in {} out {}",
        last[mi],
        last[mo]
    );
    for r in &rows {
        let err = (r[mw] - (m0 + r[mi] - r[mo])).abs();
        assert!(
            err < 1e-9 * m0,
            "held {} != {} + {} - {}",
            r[mw],
            m0,
            r[mi],
            r[mo]
        );
    }
    let flow = r.summary.flow.as_ref().unwrap();
    assert_eq!(flow.particles_added, s.inflow.spawned as u64);
    assert_eq!(flow.particles_removed, s.inflow.removed as u64);
}

#[test]
fn gpu_adds_and_removes_the_same_particles_as_the_cpu() {
    // Inflow over the left half rising fast, a weir box on the right: rows enter and water
    // sloshing over 0.18 m leaves within a few hundred steps.
    let c = tank(
        "[inflow]\nx = [0.0, 0.1]\nlevel = 0.2\nrise_rate = 1.0\nmax_level = 0.3\n[outflow]\nx = [0.1, 0.2]\ny = [0.18, 0.5]\n",
    );
    let s = sim::setup(&c);
    let mut cpu = CpuSolver::new(s.params, s.state.clone());
    let mut gpu = match GpuSolver::new(ContextOptions::default(), s.params, s.state.clone()) {
        Ok(g) => g,
        Err(e) => panic!("GPU test needs an adapter: {e}"),
    };
    let steps = 400;
    Solver::advance(&mut cpu, f64::INFINITY, steps).unwrap();
    gpu.advance(f64::INFINITY, steps).unwrap();
    let (fc, fg) = (cpu.inflow, gpu.flow());
    eprintln!("cpu {fc:?}\ngpu {fg:?}");
    assert!(fc.spawned >= 2 * s.params.inflow_cols, "{fc:?}");
    assert!(fc.removed > 0, "{fc:?}");
    assert_eq!(
        (fc.spawned, fc.removed, fc.next_free),
        (fg.spawned, fg.removed, fg.next_free)
    );
    let a = cpu.state.by_id();
    let b = gpu.state().by_id();
    assert_eq!(a.kind, b.kind, "kinds by particle id");
    let scale = 0.2f32;
    let mut worst = 0.0f32;
    for i in 0..a.len() {
        if a.kind[i] == KIND_WATER {
            worst = worst.max((a.pos[i] - b.pos[i]).length());
        }
    }
    eprintln!("largest position difference after {steps} steps: {worst:e} m");
    assert!(worst < 1e-5 * scale, "positions differ by {worst} m");
}

#[test]
fn gpu_stops_when_the_spare_particles_run_out() {
    let c = tank(
        "[inflow]\nx = [0.0, 0.2]\nlevel = 0.2\nrise_rate = 1.0\nmax_level = 0.4\ncapacity = 20\n",
    );
    let s = sim::setup(&c);
    let mut gpu = GpuSolver::new(ContextOptions::default(), s.params, s.state)
        .unwrap_or_else(|e| panic!("GPU test needs an adapter: {e}"));
    let err = gpu.advance(0.2, u64::MAX).unwrap_err();
    assert!(err.to_string().contains("inflow.capacity"), "{err}");
}

fn row(t: f64, uplift: f64, rate: f64, head: f64) -> SeriesRow {
    SeriesRow {
        t,
        uplift,
        uplift_rate: rate,
        head_difference: head,
        ..Default::default()
    }
}

#[test]
fn failure_detector_fires_on_uplift() {
    let crit = Failure {
        uplift: 0.5,
        speed: 0.0,
        sustain: 0.1,
        stop_after: None,
    };
    let mut d = FailureDetector::new(crit, 0.01);
    let heads: Vec<(f64, f64)> = (0..10)
        .map(|k| (k as f64 * 0.1, 0.05 + 0.01 * k as f64))
        .collect();
    for (k, &(t, head)) in heads.iter().enumerate() {
        let up = 0.001 * k as f64;
        let fired = d.update(&row(t, up, 0.0, head));
        assert_eq!(fired, k == 5, "row {k}: uplift {up}");
    }
    let rows: Vec<SeriesRow> = heads.iter().map(|&(t, h)| row(t, 0.0, 0.0, h)).collect();
    let s = d.summary(&rows);
    assert!(s.detected);
    assert!((s.time_s.unwrap() - 0.5).abs() < 1e-12);
    assert!((s.head_difference_m.unwrap() - 0.10).abs() < 1e-12);
    assert_eq!(s.fired.as_deref(), Some("uplift"));
}

#[test]
fn failure_detector_needs_the_speed_sustained() {
    let crit = Failure {
        uplift: 10.0,
        speed: 0.01,
        sustain: 0.1,
        stop_after: None,
    };
    let mut d = FailureDetector::new(crit, 0.01);
    // A 0.05 s burst does not count; from t = 0.5 the speed stays up and onset is dated to
    // where it began once 0.1 s have passed.
    let speeds = [0.0, 0.02, 0.02, 0.0, 0.0, 0.02, 0.02, 0.02, 0.02, 0.02];
    let heads: Vec<(f64, f64)> = (0..10).map(|k| (k as f64 * 0.05, k as f64)).collect();
    let mut fired_at = None;
    for (k, &v) in speeds.iter().enumerate() {
        if d.update(&row(k as f64 * 0.05, 0.0, v, heads[k].1)) {
            fired_at = Some(k);
        }
    }
    assert_eq!(fired_at, Some(7));
    let rows: Vec<SeriesRow> = heads.iter().map(|&(t, h)| row(t, 0.0, 0.0, h)).collect();
    let s = d.summary(&rows);
    assert!((s.time_s.unwrap() - 0.25).abs() < 1e-12, "{s:?}");
    assert_eq!(s.head_difference_m, Some(5.0));
    assert_eq!(s.fired.as_deref(), Some("speed"));
    // Never on a case that does not heave.
    let mut quiet = FailureDetector::new(d.crit.clone(), 0.01);
    for k in 0..100 {
        assert!(!quiet.update(&row(k as f64 * 0.01, 0.0001, 0.001, 0.1)));
    }
    assert!(!quiet.summary(&[]).detected);
}
