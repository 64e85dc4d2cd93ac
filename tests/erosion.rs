//! The erosion law (`physics::erosion_step`, `[erosion]`): its truth table, a sand bed at
//! rest under still water that must not erode, sediment resting in a bed that must be
//! deposited again below its top layer, strong upward seepage that must wash the free sand
//! out, and the case checks. The GPU twin is checked in tests/gpu_solver.rs
//! (`erosion_matches_cpu`).

use seepsph::case;
use seepsph::cpu::CpuSolver;
use seepsph::physics::{erosion_step, Params, KIND_SEDIMENT, KIND_SOIL, KIND_WATER};
use seepsph::sim;
use seepsph::solver::Solver;

/// A 0.2 m x 0.3 m tank: sand 8 cm deep under water 20 cm deep, at rest, with `extra`.
fn bed(extra: &str) -> case::CaseFile {
    let text = format!(
        r#"
name = "erosion_test"
[tank]
width = 0.2
height = 0.3
[resolution]
dx = 0.01
h_over_dx = 1.5
[water]
regions = [ {{ x = [0.0, 0.2], y = [0.0, 0.2] }} ]
[soil]
density = 1540.0
young_modulus = 150.0e6
stiffness_scale = 0.01
poisson_ratio = 0.3
friction_angle = 30.0
porosity = 0.35
permeability = 5.0e-4
regions = [ {{ x = [0.0, 0.2], y = [0.0, 0.08] }} ]
[run]
t_end = 1.0
{extra}
"#
    );
    let c = case::parse(&text, "test").unwrap();
    case::validate(&c).unwrap_or_else(|e| panic!("{e}"));
    c
}

fn params(c: &case::CaseFile) -> Params {
    sim::setup(c).params
}

/// The water rising through the bed at 2 cm/s: a gradient n v / k = 14, far above i_c.
fn upward_pulse(st: &mut seepsph::state::State) {
    // Darcy's flux q = n v through the bed and the free water above it, the pore water in
    // the bed (below 8 cm) at v = q / n: the pore water moves with q (solver::transport).
    let (v, n) = (0.02, 0.35);
    for i in 0..st.len() {
        if st.kind[i] == KIND_WATER {
            let pore = st.pos[i].y < 0.08;
            st.vel[i] = glam::Vec2::new(0.0, if pore { v } else { n * v });
            st.vel_adv[i] = glam::Vec2::new(0.0, n * v);
        }
    }
}

/// `sim::run` of `c` with `solver` to `t_end` into a temporary folder (kept alive with it).
fn run_to(
    c: &case::CaseFile,
    solver: &mut CpuSolver,
    t_end: f64,
) -> (sim::RunResult, tempfile::TempDir) {
    let s = sim::setup(c);
    let dir = tempfile::tempdir().unwrap();
    let limits = sim::RunLimits {
        t_end,
        max_steps: 0,
    };
    let r = sim::run(
        solver,
        sim::RunOptions::new(
            c,
            std::path::Path::new("test"),
            s.derived,
            &s.params,
            limits,
            dir.path(),
        ),
    )
    .unwrap();
    (r, dir)
}

#[test]
fn law_detaches_free_lifted_grains_and_deposits_pressed_ones() {
    let p = params(&bed("[erosion]"));
    let ic = p.erosion_gradient;
    // Default: the case's critical gradient (0.89 for these densities).
    assert!((ic - 0.89).abs() < 0.005, "i_c = {ic}");
    // Default contact pressure: gamma' dx (8731 N/m^3 x 1 cm), through eq. 19.
    let pc = p.bulk_k * (p.rho_contact_s / p.rho0_s - 1.0);
    assert!((pc - 87.3).abs() < 0.5, "contact pressure {pc} Pa");
    let below = p.rho_contact_s * (1.0 - 1e-6);
    let (free, pressed) = (p.rho0_s, p.rho_contact_s);
    // Soil: detaches only when free (below the contact density) and lifted (i >= i_c).
    assert_eq!(erosion_step(KIND_SOIL, free, ic, &p), KIND_SEDIMENT);
    assert_eq!(erosion_step(KIND_SOIL, below, 2.0 * ic, &p), KIND_SEDIMENT);
    assert_eq!(erosion_step(KIND_SOIL, free, 0.99 * ic, &p), KIND_SOIL);
    assert_eq!(erosion_step(KIND_SOIL, pressed, 2.0 * ic, &p), KIND_SOIL);
    assert_eq!(erosion_step(KIND_SOIL, free, -2.0 * ic, &p), KIND_SOIL);
    // Sediment: deposited only when pressed into contact and not lifted.
    assert_eq!(
        erosion_step(KIND_SEDIMENT, pressed, 0.5 * ic, &p),
        KIND_SOIL
    );
    assert_eq!(erosion_step(KIND_SEDIMENT, pressed, ic, &p), KIND_SEDIMENT);
    assert_eq!(erosion_step(KIND_SEDIMENT, below, 0.0, &p), KIND_SEDIMENT);
    // Other kinds never change.
    assert_eq!(erosion_step(KIND_WATER, free, 10.0, &p), KIND_WATER);
    // No [erosion]: nothing changes.
    let off = params(&bed(""));
    assert_eq!(off.erosion_gradient, 0.0);
    assert_eq!(erosion_step(KIND_SOIL, free, 10.0, &off), KIND_SOIL);
    // An explicit gradient and contact pressure are used as given.
    let q = params(&bed(
        "[erosion]\ncritical_gradient = 1.2\ncontact_pressure = 500.0",
    ));
    assert_eq!(q.erosion_gradient, 1.2);
    let pd = q.bulk_k * (q.rho_contact_s / q.rho0_s - 1.0);
    assert!((pd - 500.0).abs() < 1.0, "contact pressure {pd} Pa");
}

#[test]
fn a_bed_at_rest_under_still_water_does_not_erode() {
    let c = bed("[erosion]");
    let s = sim::setup(&c);
    let mut cpu = CpuSolver::new(s.params, s.state);
    let mut worst = 0usize;
    for k in 1..=10 {
        cpu.advance(0.05 * k as f64, u64::MAX).unwrap();
        worst = worst.max(cpu.state.count(KIND_SEDIMENT));
    }
    let i_max = (0..cpu.state.len())
        .filter(|&i| cpu.state.kind[i] == KIND_SOIL)
        .map(|i| cpu.rates.seep[i])
        .fold(f32::MIN, f32::max);
    eprintln!(
        "bed at rest: 0.5 s, largest upward gradient now {i_max:.3}, sediment at most {worst}"
    );
    assert_eq!(worst, 0, "a bed at rest eroded");
}

#[test]
fn sediment_resting_in_a_bed_is_deposited_below_its_top_layer() {
    let c = bed("[erosion]");
    let s = sim::setup(&c);
    let p = s.params;
    let mut st = s.state;
    let dx = c.resolution.dx as f32;
    let sand: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    for &i in &sand {
        st.kind[i] = KIND_SEDIMENT;
        st.stress[i] = [0.0; 4];
    }
    let mut cpu = CpuSolver::new(p, st);
    cpu.advance(0.5, u64::MAX).unwrap();
    let st = cpu.state.by_id();
    // Below the top two layers every grain carries the weight of more than one layer.
    let deep: Vec<usize> = sand
        .iter()
        .copied()
        .filter(|&i| st.pos0[i].y < 0.08 - 2.0 * dx)
        .collect();
    let still = deep
        .iter()
        .filter(|&&i| st.kind[i] == KIND_SEDIMENT)
        .count();
    let total = st.count(KIND_SEDIMENT);
    eprintln!(
        "sediment bed: after 0.5 s {still} of {} deep grains still sediment, {total} of {} in all",
        deep.len(),
        sand.len()
    );
    assert_eq!(
        still, 0,
        "sediment pressed under two layers was not deposited"
    );
    assert!(
        total < sand.len() / 4,
        "{total} of {} still sediment",
        sand.len()
    );
}

/// A pulse of upward flow: the water given 2 cm/s through the bed (a gradient n v / k = 14,
/// far above i_c) is braked by the drag within a few steps, so the gradient passes i_c for a
/// while and then decays (by 0.1 s). The free top of the bed must wash out first (the layers below are
/// still pressed by the soil above; the seepage force relieves them later), and
/// all of it be deposited again once the gradient has fallen below critical.
#[test]
fn a_pulse_of_upward_seepage_washes_the_top_out_and_it_settles_back() {
    let c = bed("[erosion]");
    let s = sim::setup(&c);
    let p = s.params;
    let dx = c.resolution.dx as f32;
    let mut st = s.state;
    upward_pulse(&mut st);
    // The density each grain has at rest (by id): a grain is free when it carries less than
    // the contact pressure (rho < rho_contact_s, physics::erosion_step).
    let rest: std::collections::HashMap<u32, f32> =
        (0..st.len()).map(|i| (st.id[i], st.rho[i])).collect();
    let mut cpu = CpuSolver::new(p, st);
    let (mut most, mut first_deepest, mut rose) = (0usize, f32::NAN, 0.0f32);
    let mut first_pressed = 0usize;
    // Step by step to 0.1 s, a time (not a step count) so that the check does not depend on
    // the step size: the gradient passes back and forth through i_c while the pulse decays
    // (at 0.036 s it is 0.54 with 20 grains still sediment, at cfl 0.2 and 0.4 alike; by
    // 0.1 s below 0.07, 0.022 at cfl 0.2, and none).
    let mut k = 0u64;
    while cpu.time() < 0.1 {
        k += 1;
        cpu.advance(f64::INFINITY, k).unwrap();
        let st = &cpu.state;
        let sed: Vec<usize> = (0..st.len())
            .filter(|&i| st.kind[i] == KIND_SEDIMENT)
            .collect();
        if most == 0 && !sed.is_empty() {
            first_pressed = sed
                .iter()
                .filter(|&&i| rest[&st.id[i]] > p.rho_contact_s)
                .count();
            first_deepest = sed
                .iter()
                .map(|&i| st.pos0[i].y)
                .fold(f32::INFINITY, f32::min);
        }
        most = most.max(sed.len());
        for &i in &sed {
            rose = rose.max(st.pos[i].y - st.pos0[i].y);
        }
    }
    let i_max = (0..cpu.state.len())
        .filter(|&i| cpu.state.kind[i] == KIND_SOIL)
        .map(|i| cpu.rates.seep[i])
        .fold(f32::MIN, f32::max);
    let left = cpu.state.count(KIND_SEDIMENT);
    eprintln!(
        "upward pulse: at most {most} sediment particles, the first from y0 >= {first_deepest:.3} m, \
         risen up to {rose:.2e} m; after {k} steps (t = {:.3} s) largest gradient {i_max:.3}, \
         {left} left",
        cpu.time()
    );
    let per_layer = (0.2 / dx).round() as usize;
    assert!(
        most >= per_layer / 2,
        "only {most} grains washed out under a gradient 15 times critical"
    );
    // The first to go are the grains that carry no more than the contact pressure at rest:
    // the top layer and, with K0 = 0.5, the second, whose mean pressure at rest is exactly
    // the contact pressure (gamma' 1.5 dx (1 + 2 K0)/3 = gamma' dx). None that is pressed more.
    assert!(
        first_pressed == 0,
        "the first grains to erode include {first_pressed} pressed by more than the contact \
         pressure at rest (the deepest from y0 = {first_deepest} m)"
    );
    assert!(first_deepest > 0.08 - 2.0 * dx);
    assert!(rose > 0.0, "the sediment was not lifted");
    assert!(
        i_max < p.erosion_gradient,
        "the pulse has not decayed: i = {i_max}"
    );
    assert_eq!(
        left, 0,
        "sediment not deposited once the gradient fell below critical"
    );
}

/// The same pulse through the run loop: series.csv `mass_sediment` rises and falls while
/// `mass_soil` (skeleton and sediment) stays constant, and summary.json `erosion` reports
/// the first row with sediment and the largest and final sediment masses of the rows.
#[test]
fn the_run_reports_the_sediment_in_series_and_summary() {
    let mut c = bed("[erosion]");
    c.run.output_interval = 0.001;
    let s = sim::setup(&c);
    let mut st = s.state.clone();
    upward_pulse(&mut st);
    let mut cpu = CpuSolver::new(s.params, st);
    let (r, dir) = run_to(&c, &mut cpu, 0.03);
    assert!(r.error.is_none(), "{:?}", r.error);
    let text = std::fs::read_to_string(dir.path().join("series.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (ct, cs, cm) = (col("t"), col("mass_soil"), col("mass_sediment"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let soil0 = rows[0][cs];
    assert!(rows.iter().all(|r| r[cs] == soil0), "soil mass changed");
    let max = rows.iter().map(|r| r[cm]).fold(0.0, f64::max);
    let first = rows.iter().find(|r| r[cm] > 0.0).map(|r| r[ct]);
    let e = r.summary.erosion.as_ref().expect("summary.json erosion");
    eprintln!("run: {e:?}");
    assert!(max > 0.0, "no sediment in series.csv");
    assert_eq!(e.first_time_s, first);
    assert_eq!(e.max_mass_kg_per_m, max);
    assert_eq!(e.final_mass_kg_per_m, rows.last().unwrap()[cm]);
    assert!((e.max_fraction_of_soil - max / soil0).abs() < 1e-12);
    assert!((e.critical_gradient - 0.89).abs() < 0.005);
    assert!((e.contact_pressure_pa - 87.3).abs() < 0.5);
    assert_eq!(rows[0][cm], 0.0);
    // Without [erosion]: no summary entry.
    let c = bed("");
    let s = sim::setup(&c);
    let mut cpu = CpuSolver::new(s.params, s.state);
    let (r, _dir) = run_to(&c, &mut cpu, 0.001);
    assert!(r.summary.erosion.is_none());
}

#[test]
fn erosion_table_is_checked() {
    let bad = |extra: &str, field: &str| {
        let text = format!(
            "name = \"e\"\n[tank]\nwidth = 0.2\nheight = 0.3\n[resolution]\ndx = 0.01\n\
             [water]\nregions = [ {{ x = [0.0, 0.2], y = [0.0, 0.2] }} ]\n\
             [soil]\ndensity = 1540.0\nyoung_modulus = 1e6\npoisson_ratio = 0.3\nfriction_angle = 30.0\n\
             regions = [ {{ x = [0.0, 0.2], y = [0.0, 0.08] }} ]\n[run]\nt_end = 1.0\n{extra}"
        );
        let c = case::parse(&text, "t").unwrap_or_else(|e| panic!("{e}"));
        let e = case::validate(&c).expect_err(extra).to_string();
        assert!(e.contains(field), "{extra}: {e}");
    };
    bad(
        "[erosion]\ncritical_gradient = -1.0",
        "erosion.critical_gradient",
    );
    bad(
        "[erosion]\ncritical_gradient = 0.0",
        "erosion.critical_gradient",
    );
    bad(
        "[erosion]\ncontact_pressure = -5.0",
        "erosion.contact_pressure",
    );
    // Erosion without water.
    let dry = "name = \"e\"\n[tank]\nwidth = 0.2\nheight = 0.3\n[resolution]\ndx = 0.01\n\
               [soil]\ndensity = 1540.0\nyoung_modulus = 1e6\npoisson_ratio = 0.3\nfriction_angle = 30.0\n\
               regions = [ { x = [0.0, 0.2], y = [0.0, 0.08] } ]\n[run]\nt_end = 1.0\n\
               [erosion]\n";
    let c = case::parse(dry, "t").unwrap();
    let e = case::validate(&c).expect_err("dry erosion").to_string();
    assert!(e.contains("erosion") && e.contains("[water]"), "{e}");
    // A misspelt key is refused.
    let text = "name = \"e\"\n[tank]\nwidth = 0.2\nheight = 0.3\n[resolution]\ndx = 0.01\n\
                [run]\nt_end = 1.0\n[erosion]\ncritical_gradiant = 1.0\n";
    assert!(case::parse(text, "t").is_err());
}
