//! The whole GPU step schedule (`GpuSolver`) against the CPU reference (`CpuSolver`) through
//! `seepsph::sim::Solver`, with both integrators: one step field by field, 200 steps in
//! aggregate (mass, kinetic energy, positions, time), bit-determinism of GPU runs (library
//! and `seepsph run`), the leapfrog's carried rates through the dt = 0 steps of a batch,
//! landing on output times, and the command line's adapter choice and CPU fallback.
//! Needs a wgpu adapter: without one every test fails with a message naming
//! mesa-vulkan-drivers. Backend: WGPU_BACKEND=vulkan (lavapipe) or gl (llvmpipe); set
//! XDG_RUNTIME_DIR=/tmp in a container.
//!
//! States are compared by particle id (`State::by_id`): both backends reorder their
//! particles into cell order every 50 steps, and a particle within rounding of a cell edge
//! can take a different slot on each.

mod common;
use seepsph::case;
use seepsph::cpu::CpuSolver;
use seepsph::gpu::solver::GpuSolver;
use seepsph::gpu::{ContextOptions, GpuContext};
use seepsph::physics::{
    Params, DRAG_IMPLICIT, INTEGRATOR_LEAPFROG, INTEGRATOR_PREDICTOR_CORRECTOR, KIND_IDLE,
    KIND_NAMES, KIND_SEDIMENT, KIND_SOIL, KIND_WATER,
};
use seepsph::sim;
use seepsph::solver::grid::{phase_cell_order, Grid};
use seepsph::solver::{Solver, REORDER_EVERY};
use seepsph::state::State;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Instant;

const INF: f64 = f64::INFINITY;

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

/// Parameters and initial particles of a case at its default dx.
fn setup(name: &str) -> (Params, State, f64) {
    let c = case::load_validated(&case_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let s = sim::setup(&c);
    (s.params, s.state, c.resolution.dx)
}

/// A GPU solver with the reorder on, whatever the adapter (on a software one it is off by
/// default: `GpuSolver::set_reorder`), so that every comparison here runs it.
fn gpu_solver(params: Params, state: State) -> GpuSolver {
    match GpuSolver::new(ContextOptions::default(), params, state) {
        Ok(mut s) => {
            eprintln!("adapter: {}", s.ctx.summary);
            s.set_reorder(true);
            s
        }
        Err(e) => panic!("GPU test needs an adapter: {e}"),
    }
}

/// The case's setup with the leapfrog (`leapfrog`) or the predictor-corrector, whatever the
/// default.
fn setup_with(name: &str, leapfrog: bool) -> (Params, State, f64) {
    let (mut params, state, dx) = setup(name);
    params.integrator = if leapfrog {
        INTEGRATOR_LEAPFROG
    } else {
        INTEGRATOR_PREDICTOR_CORRECTOR
    };
    (params, state, dx)
}

/// The integrator and the drag of a comparison.
#[derive(Clone, Copy)]
struct Scheme {
    leapfrog: bool,
    /// The staggered leapfrog (`run.integrator = "staggered"`) instead of `leapfrog`'s.
    staggered: bool,
    implicit_drag: bool,
    /// `water.delta_form = "renormalised"` (the density gradient pass before each density).
    renormalised_delta: bool,
}

const PC: Scheme = Scheme {
    leapfrog: false,
    staggered: false,
    implicit_drag: false,
    renormalised_delta: false,
};
const LEAPFROG: Scheme = Scheme {
    leapfrog: true,
    staggered: false,
    implicit_drag: false,
    renormalised_delta: false,
};

/// Both solvers from the same initial state of a case.
fn both(name: &str, scheme: Scheme) -> (CpuSolver, GpuSolver, Params, f64) {
    let (mut params, state, dx) = setup_with(name, scheme.leapfrog);
    if scheme.staggered {
        params.integrator = seepsph::physics::INTEGRATOR_STAGGERED;
    }
    if scheme.implicit_drag {
        params.drag = DRAG_IMPLICIT;
    }
    if scheme.renormalised_delta {
        params.delta_form = seepsph::physics::DELTA_RENORMALISED;
    }
    let cpu = CpuSolver::new(params, state.clone());
    let gpu = gpu_solver(params, state);
    (cpu, gpu, params, dx)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// Worst |gpu - cpu| over particles and components of one field, relative to the field's
/// scale (max |cpu| over particles and components); fails above 1e-5 of the scale plus
/// `floor` (the part of the difference that the EOS's `pow` rounding explains, see
/// `eos_floors`), with the worst index.
fn check_field<const N: usize>(
    case: &str,
    what: &str,
    gpu: &[[f32; N]],
    cpu: &[[f32; N]],
    st: &State,
    floor: f64,
) {
    assert_eq!(gpu.len(), cpu.len(), "{case} {what}: lengths");
    let scale = cpu
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f32, |m, x| m.max(x.abs())) as f64;
    let (mut worst, mut wi) = (0.0f64, 0usize);
    for i in 0..cpu.len() {
        for c in 0..N {
            let d = (gpu[i][c] as f64 - cpu[i][c] as f64).abs();
            // NaN compares false: count it as the worst.
            if d > worst || d.is_nan() {
                worst = if d.is_nan() { INF } else { d };
                wi = i;
            }
        }
    }
    let r = if scale > 0.0 { worst / scale } else { worst };
    eprintln!("{case} {what}: scale {scale:.4e}, worst {worst:.3e} = {r:.2e} of scale at id {wi} (floor {floor:.2e})");
    assert!(
        worst <= 1e-5 * scale + floor,
        "{case} {what}: particle id {wi} ({}) gpu {:?} vs cpu {:?}: |diff| {worst:.4e} = \
         {r:.3e} of the field's scale {scale:.4e} (limit 1e-5 of it + {floor:.3e})",
        KIND_NAMES[st.kind[wi] as usize],
        gpu[wi],
        cpu[wi]
    );
}

fn v2(v: &[glam::Vec2]) -> Vec<[f32; 2]> {
    v.iter().map(|p| [p.x, p.y]).collect()
}

fn s1(v: &[f32]) -> Vec<[f32; 1]> {
    v.iter().map(|&x| [x]).collect()
}

/// (pressure, velocity) differences one step can owe to the shader's `pow` alone. Tait's
/// p = B ((rho/rho0)^7 - 1) with pow = exp2(7 log2 x): the Vulkan precision rules allow log2
/// an absolute error of 2^-21 near 1 and exp2 3 ulp, so p may differ by B (7 ln2 2^-21 +
/// 3 2^-23), however small p is. A pressure difference dp changes an acceleration by at
/// most about (2 dp / rho0) sum_j dx^2 |grad W_ij| = 5.6 dp / (rho0 h) (the 2D Wendland
/// integral of |grad W| is 2.8 / h), and the velocity by dt times that.
fn eos_floors(p: &Params, dt: f64) -> (f64, f64) {
    let pow_rel = 7.0 * std::f64::consts::LN_2 * 2f64.powi(-21) + 3.0 * 2f64.powi(-23);
    let dp = p.tait_b as f64 * pow_rel * 1.01;
    (dp, dt * 5.6 * dp / (p.rho0_w as f64 * p.h as f64))
}

fn one_step(name: &str, scheme: Scheme) {
    let (mut cpu, mut gpu, params, _) = both(name, scheme);
    let t0 = Instant::now();
    cpu.advance(INF, 1).unwrap();
    let tc = t0.elapsed();
    gpu.advance(INF, 1).unwrap();
    eprintln!(
        "{name}: one step, cpu {tc:.2?}, gpu {:.2?}",
        t0.elapsed() - tc
    );
    assert_eq!(cpu.steps(), 1, "{name}: cpu steps");
    assert_eq!(gpu.steps(), cpu.steps(), "{name}: steps");
    assert!(
        rel(gpu.time(), cpu.time()) <= 1e-12,
        "{name}: gpu time {:e} vs cpu {:e}",
        gpu.time(),
        cpu.time()
    );
    let c = cpu.state().by_id();
    let g = gpu.state().by_id();
    assert_eq!(g.id, c.id, "{name}: ids");
    assert_eq!(g.kind, c.kind, "{name}: kinds by id");
    let (dp, dv) = eos_floors(&params, cpu.dt_stats().2);
    check_field(name, "pos", &v2(&g.pos), &v2(&c.pos), &c, 0.0);
    check_field(name, "vel", &v2(&g.vel), &v2(&c.vel), &c, dv);
    check_field(name, "rho", &s1(&g.rho), &s1(&c.rho), &c, 0.0);
    check_field(name, "rho_kin", &s1(&g.rho_kin), &s1(&c.rho_kin), &c, 0.0);
    check_field(name, "pressure", &s1(&g.pressure), &s1(&c.pressure), &c, dp);
    check_field(name, "stress", &g.stress, &c.stress, &c, 0.0);
}

#[test]
fn one_step_matches_cpu_dam_break() {
    one_step("dam_break.toml", PC);
}

#[test]
fn one_leapfrog_step_matches_cpu_kodaka() {
    one_step("kodaka2001.toml", LEAPFROG);
}

#[test]
fn one_step_matches_cpu_kodaka() {
    one_step("kodaka2001.toml", PC);
}

/// The kinds read back with the state are the GPU's own also in a case whose only
/// kind-changing pass is erosion (no inflow or outflow): the flagship without `[inflow]` and
/// `[outflow]`, the water lifted upward as in `erosion_matches_cpu`. The state is read
/// through `check` (the run loop's path) and then `state`; its sediment must be the CPU's.
#[test]
fn erosion_without_inflow_reads_back_the_kinds() {
    let mut c = case::load(&case_path("kodaka2001.toml")).unwrap();
    c.inflow = None;
    c.outflow = None;
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let mut state = s.state.clone();
    for i in 0..state.len() {
        if state.kind[i] == KIND_WATER {
            state.vel[i] = glam::Vec2::new(0.0, 0.02);
        }
    }
    let mut cpu = CpuSolver::new(s.params, state.clone());
    let mut gpu = gpu_solver(s.params, state);
    cpu.advance(INF, 10).unwrap();
    gpu.advance(INF, 10).unwrap();
    gpu.check().unwrap();
    let (cs, gs) = (cpu.state().by_id(), gpu.state().by_id());
    let (nc, ng) = (cs.count(KIND_SEDIMENT), gs.count(KIND_SEDIMENT));
    eprintln!("after 10 steps: {nc} sediment particles on the CPU, {ng} on the GPU");
    assert!(nc > 0, "the CPU eroded nothing: the test case is wrong");
    let differ = (0..cs.len()).filter(|&i| cs.kind[i] != gs.kind[i]).count();
    assert!(
        differ <= 2,
        "{differ} particles differ in kind (CPU {nc} sediment, GPU {ng})"
    );
}

/// The erosion law on both backends: the flagship's first state with the water given an
/// upward 2 cm/s (a local gradient near 14 in the sand, far above i_c), so that the free
/// sand at the top of the bed washes out within a few steps. The kinds must agree particle by
/// particle after each of 40 steps (a rounding tie at the threshold may switch one particle
/// a step apart, never for two steps), with sediment present, and the positions stay close.
#[test]
fn erosion_matches_cpu() {
    let (params, mut state, dx) = setup("kodaka2001.toml");
    assert!(
        params.erosion_gradient > 0.0,
        "kodaka2001.toml has [erosion]"
    );
    for i in 0..state.len() {
        if state.kind[i] == KIND_WATER {
            state.vel[i] = glam::Vec2::new(0.0, 0.02);
        }
    }
    let mut cpu = CpuSolver::new(params, state.clone());
    let mut gpu = gpu_solver(params, state);
    let mut first = None;
    let (mut previous, mut ties) = (Vec::<usize>::new(), 0usize);
    for step in 1..=40u64 {
        // max_steps is the solver's total step count, not a count per call.
        cpu.advance(INF, step).unwrap();
        gpu.advance(INF, step).unwrap();
        assert_eq!((cpu.steps(), gpu.steps()), (step, step), "steps taken");
        let (c, g) = (cpu.state().by_id(), gpu.state().by_id());
        // The law is a switch at a threshold: a particle whose gradient or pressure lies
        // within rounding of it may switch one step apart on the two backends (measured:
        // one particle at one of the 40 steps). A particle that differs at two steps in a
        // row, or any difference at the first or last step, is a wrong law.
        let differ: Vec<usize> = (0..c.len()).filter(|&i| c.kind[i] != g.kind[i]).collect();
        if let Some(&i) = differ
            .iter()
            .find(|i| step == 1 || step == 40 || previous.contains(i))
        {
            panic!(
                "step {step}: particle id {i} is {} on the CPU and {} on the GPU{}",
                KIND_NAMES[c.kind[i] as usize],
                KIND_NAMES[g.kind[i] as usize],
                if previous.contains(&i) {
                    ", two steps in a row"
                } else {
                    ""
                }
            );
        }
        ties += differ.len();
        previous = differ;
        let n_sed = c.count(KIND_SEDIMENT);
        if n_sed > 0 && first.is_none() {
            first = Some(step);
        }
        if step == 40 {
            eprintln!("erosion: first sediment at step {first:?}, {n_sed} sediment particles after 40 steps, {ties} particle-steps of a one-step tie");
            assert!(
                n_sed > 0,
                "no sediment after 40 steps of strong upward seepage"
            );
            let rms = ((0..c.len())
                .map(|i| (g.pos[i] - c.pos[i]).length_squared() as f64)
                .sum::<f64>()
                / c.len() as f64)
                .sqrt();
            eprintln!("erosion: rms position difference {rms:.3e} m");
            assert!(
                rms < 0.01 * dx,
                "rms position difference {rms:e} m >= 1% of dx"
            );
        }
    }
}

/// The soil filter (`[soil] filter_every`) on the GPU against the CPU: the dry column
/// collapse filtered every 2 steps, compared field by field after each of 6 steps (3
/// filters), then after 10 more in one batch (4 filters, picked inside the batch). The filter must have acted: the unfiltered CPU run differs from the filtered
/// one by far more than the GPU does.
#[test]
fn soil_filter_matches_cpu() {
    let (mut params, state, _) = setup("column_collapse.toml");
    let mut plain = CpuSolver::new(params, state.clone());
    params.filter_every = 2;
    let mut cpu = CpuSolver::new(params, state.clone());
    let mut gpu = gpu_solver(params, state);
    for step in 1..=6u64 {
        cpu.advance(INF, step).unwrap();
        gpu.advance(INF, step).unwrap();
        plain.advance(INF, step).unwrap();
        assert_eq!((cpu.steps(), gpu.steps()), (step, step), "steps taken");
        let (c, g) = (cpu.state().by_id(), gpu.state().by_id());
        let name = format!("column_collapse, filter every 2, step {step}");
        check_field(&name, "pos", &v2(&g.pos), &v2(&c.pos), &c, 0.0);
        check_field(&name, "vel", &v2(&g.vel), &v2(&c.vel), &c, 0.0);
        check_field(&name, "rho", &s1(&g.rho), &s1(&c.rho), &c, 0.0);
        check_field(&name, "rho_kin", &s1(&g.rho_kin), &s1(&c.rho_kin), &c, 0.0);
        check_field(
            &name,
            "pressure",
            &s1(&g.pressure),
            &s1(&c.pressure),
            &c,
            0.0,
        );
        check_field(&name, "stress", &g.stress, &c.stress, &c, 0.0);
    }
    // Then 10 steps in one batch (the host picks the filter steps inside it: 8, 10, 12, 14).
    cpu.advance(INF, 16).unwrap();
    gpu.advance(INF, 16).unwrap();
    plain.advance(INF, 16).unwrap();
    assert_eq!((cpu.steps(), gpu.steps()), (16, 16), "steps taken");
    let (c, g) = (cpu.state().by_id(), gpu.state().by_id());
    let name = "column_collapse, filter every 2, steps 7-16 in one batch";
    check_field(name, "rho", &s1(&g.rho), &s1(&c.rho), &c, 0.0);
    check_field(name, "rho_kin", &s1(&g.rho_kin), &s1(&c.rho_kin), &c, 0.0);
    check_field(
        name,
        "pressure",
        &s1(&g.pressure),
        &s1(&c.pressure),
        &c,
        0.0,
    );
    check_field(name, "stress", &g.stress, &c.stress, &c, 0.0);
    check_field(name, "vel", &v2(&g.vel), &v2(&c.vel), &c, 0.0);
    let (c, u) = (cpu.state().by_id(), plain.state().by_id());
    let scale = c.pressure.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    let worst = (0..c.len())
        .map(|i| (c.pressure[i] - u.pressure[i]).abs())
        .fold(0.0f32, f32::max);
    eprintln!("filtered vs unfiltered CPU pressure: worst {worst:.3e} of scale {scale:.3e}");
    assert!(
        worst > 1e-3 * scale,
        "the filter changed the pressure by only {worst:e} (scale {scale:e}): did it run?"
    );
}

/// (count, mass, kinetic energy) of water and soil.
fn phase_sums(st: &State, p: &Params) -> [(usize, f64, f64); 2] {
    let mut out = [(0usize, 0.0f64, 0.0f64); 2];
    for i in 0..st.len() {
        let (k, m) = match st.kind[i] {
            KIND_WATER => (0, p.mass_w as f64),
            KIND_SOIL | KIND_SEDIMENT => (1, p.mass_s as f64),
            _ => continue,
        };
        out[k].0 += 1;
        out[k].1 += m;
        out[k].2 += 0.5 * m * st.vel[i].length_squared() as f64;
    }
    out
}

fn many_steps(name: &str, steps: u64, scheme: Scheme) {
    let (mut cpu, mut gpu, params, dx) = both(name, scheme);
    let t0 = Instant::now();
    cpu.advance(INF, steps).unwrap();
    let tc = t0.elapsed();
    gpu.advance(INF, steps).unwrap();
    eprintln!(
        "{name}: {steps} steps, cpu {tc:.2?}, gpu {:.2?}",
        t0.elapsed() - tc
    );
    gpu.check()
        .unwrap_or_else(|e| panic!("{name}: gpu state: {e}"));
    assert_eq!(cpu.steps(), steps, "{name}: cpu steps");
    assert_eq!(gpu.steps(), cpu.steps(), "{name}: steps");
    let (tc, tg) = (cpu.time(), gpu.time());
    eprintln!(
        "{name}: t cpu {tc:.9e}, gpu {tg:.9e}, rel {:.2e}",
        rel(tg, tc)
    );
    assert!(
        rel(tg, tc) <= 1e-3,
        "{name}: time after {steps} steps: gpu {tg:e} vs cpu {tc:e}"
    );
    let c = cpu.state().by_id();
    let g = gpu.state().by_id();
    assert_eq!(g.kind, c.kind, "{name}: kinds by id");
    let (sc, sg) = (phase_sums(&c, &params), phase_sums(&g, &params));
    for (ph, (a, b)) in ["water", "soil"].iter().zip(sc.iter().zip(sg.iter())) {
        eprintln!(
            "{name} {ph}: n {} / {}, mass {:.6e} / {:.6e}, ke cpu {:.6e} gpu {:.6e} (rel {:.2e})",
            a.0,
            b.0,
            a.1,
            b.1,
            a.2,
            b.2,
            rel(a.2, b.2)
        );
        assert_eq!(a.0, b.0, "{name} {ph}: particle count");
        assert_eq!(a.1, b.1, "{name} {ph}: total mass");
        if a.0 > 0 {
            assert!(
                rel(a.2, b.2) <= 0.01 || (a.2 == 0.0 && b.2 == 0.0),
                "{name} {ph}: kinetic energy gpu {:e} vs cpu {:e} (rel {:.3e}, limit 1%)",
                b.2,
                a.2,
                rel(a.2, b.2)
            );
        }
    }
    let (mut sum, mut n, mut worst, mut wi) = (0.0f64, 0usize, 0.0f64, 0usize);
    for i in 0..c.len() {
        if c.kind[i] != KIND_WATER && c.kind[i] != KIND_SOIL {
            continue;
        }
        let d2 = (g.pos[i] - c.pos[i]).length_squared() as f64;
        sum += d2;
        n += 1;
        if d2 > worst {
            worst = d2;
            wi = i;
        }
    }
    let rms = (sum / n.max(1) as f64).sqrt();
    eprintln!(
        "{name}: rms position difference {rms:.3e} m = {:.2e} dx (worst {:.3e} m at id {wi})",
        rms / dx,
        worst.sqrt()
    );
    assert!(
        rms < 0.01 * dx,
        "{name}: rms position difference after {steps} steps {rms:.4e} m >= 1% of dx = {dx} \
         (worst id {wi}: gpu {:?} cpu {:?})",
        g.pos[wi],
        c.pos[wi]
    );
}

#[test]
fn two_hundred_steps_dam_break() {
    many_steps("dam_break.toml", 200, PC);
}

#[test]
fn two_hundred_steps_kodaka() {
    many_steps("kodaka2001.toml", 200, PC);
}

#[test]
fn two_hundred_leapfrog_steps_dam_break() {
    many_steps("dam_break.toml", 200, LEAPFROG);
}

#[test]
fn two_hundred_leapfrog_steps_kodaka() {
    many_steps("kodaka2001.toml", 200, LEAPFROG);
}

/// The implicit drag (`gpu::drag`), its pass bound on the start set's velocities in the
/// corrector and on the half kick in the leapfrog.
#[test]
fn one_step_with_the_implicit_drag_matches_cpu_kodaka() {
    for leapfrog in [false, true] {
        one_step(
            "kodaka2001.toml",
            Scheme {
                leapfrog,
                staggered: false,
                implicit_drag: true,
                renormalised_delta: false,
            },
        );
    }
}

/// The renormalised delta-SPH (`gpu::density_gradient` before each density pass; gated in
/// the leapfrog's evaluation), both integrators.
#[test]
fn one_step_with_the_renormalised_delta_matches_cpu_kodaka() {
    for leapfrog in [false, true] {
        let scheme = Scheme {
            leapfrog,
            staggered: false,
            implicit_drag: false,
            renormalised_delta: true,
        };
        one_step("kodaka2001.toml", scheme);
    }
}

#[test]
fn two_hundred_leapfrog_steps_with_the_renormalised_delta_kodaka() {
    let scheme = Scheme {
        leapfrog: true,
        staggered: false,
        implicit_drag: false,
        renormalised_delta: true,
    };
    many_steps("kodaka2001.toml", 200, scheme);
}

const STAGGERED: Scheme = Scheme {
    leapfrog: true,
    staggered: true,
    implicit_drag: false,
    renormalised_delta: false,
};

/// The staggered leapfrog (`gpu::solver::leapfrog`): its drift, update and kick, the
/// momentum of one set on the other's grid; with the implicit drag and the renormalised
/// delta-SPH too.
#[test]
fn one_staggered_step_matches_cpu_kodaka() {
    one_step("kodaka2001.toml", STAGGERED);
    for (implicit_drag, renormalised_delta) in [(true, false), (false, true)] {
        let scheme = Scheme {
            implicit_drag,
            renormalised_delta,
            ..STAGGERED
        };
        one_step("kodaka2001.toml", scheme);
    }
}

#[test]
fn two_hundred_staggered_steps_dam_break_and_kodaka() {
    many_steps("dam_break.toml", 200, STAGGERED);
    let scheme = Scheme {
        implicit_drag: true,
        ..STAGGERED
    };
    many_steps("kodaka2001.toml", 200, scheme);
}

#[test]
fn two_hundred_steps_with_the_implicit_drag_kodaka() {
    for leapfrog in [false, true] {
        many_steps(
            "kodaka2001.toml",
            200,
            Scheme {
                leapfrog,
                staggered: false,
                implicit_drag: true,
                renormalised_delta: false,
            },
        );
    }
}

/// The leapfrog carries its rates from step to step; a batch records steps past the clock's
/// target (dt = 0) whose evaluation must leave them alone (the gate of
/// `gpu::util::ParticlePass`). Run A lands on t1 from a first batch of 64 recorded steps
/// (most of them dt = 0); run B takes exactly the steps A needed, none past the target.
/// Both then go on 150 steps: bit for bit the same.
#[test]
fn leapfrog_rates_survive_the_steps_past_the_target() {
    let (params, state, _) = setup_with("kodaka2001.toml", true);
    let mut a = gpu_solver(params, state.clone());
    let t1 = 1e-3;
    a.advance(t1, u64::MAX).unwrap();
    let s1 = a.steps();
    assert!(
        s1 > 2 && s1 < 50,
        "{s1} steps to t1: the first batch must record steps past it"
    );
    let mut b = gpu_solver(params, state);
    b.advance(t1, s1).unwrap();
    assert_eq!(b.steps(), s1);
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    for g in [&mut a, &mut b] {
        g.advance(INF, s1 + 150).unwrap();
    }
    let (sa, sb) = (a.snapshot(), b.snapshot());
    assert!(
        !sa.carried.is_empty(),
        "the leapfrog's snapshot carries its rates"
    );
    let d = first_diff(&bits2(&sa.state.pos), &bits2(&sb.state.pos));
    assert!(d.is_none(), "positions differ at index {d:?}");
    assert!(
        sa.carried == sb.carried,
        "carried rates differ at byte {:?}",
        first_diff(&sa.carried, &sb.carried)
    );
}

fn bits2(v: &[glam::Vec2]) -> Vec<[u32; 2]> {
    v.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
}

fn first_diff<T: PartialEq>(a: &[T], b: &[T]) -> Option<usize> {
    if a.len() != b.len() {
        return Some(a.len().min(b.len()));
    }
    a.iter().zip(b).position(|(x, y)| x != y)
}

#[test]
fn gpu_runs_are_bit_identical() {
    let name = "dam_break.toml";
    let (params, state, _) = setup(name);
    let run = || {
        let mut g = gpu_solver(params, state.clone());
        g.advance(INF, 100).unwrap();
        assert_eq!(g.steps(), 100);
        (g.time(), g.state().clone())
    };
    let (ta, a) = run();
    let (tb, b) = run();
    assert_eq!(ta.to_bits(), tb.to_bits(), "time: {ta:e} vs {tb:e}");
    let fields: [(&str, Option<usize>); 4] = [
        ("pos", first_diff(&bits2(&a.pos), &bits2(&b.pos))),
        ("vel", first_diff(&bits2(&a.vel), &bits2(&b.vel))),
        (
            "rho",
            first_diff(
                &a.rho.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                &b.rho.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            ),
        ),
        (
            "stress",
            first_diff(
                &a.stress
                    .iter()
                    .map(|s| s.map(f32::to_bits))
                    .collect::<Vec<_>>(),
                &b.stress
                    .iter()
                    .map(|s| s.map(f32::to_bits))
                    .collect::<Vec<_>>(),
            ),
        ),
    ];
    for (what, d) in fields {
        assert!(
            d.is_none(),
            "{name}: two GPU runs differ in {what} at index {d:?}"
        );
    }
}

/// `bench --passes` times every pass alone between the bench's steps: afterwards the run
/// must go on bit for bit as if it had not (the snapshot it restores), on both backends.
#[test]
fn pass_timing_leaves_the_run_unchanged() {
    let name = "kodaka2001.toml";
    let (params, state, _) = setup(name);
    let make_on = |backend: &str| -> Box<dyn Solver> {
        match backend {
            "cpu" => Box::new(CpuSolver::new(params, state.clone())),
            _ => Box::new(gpu_solver(params, state.clone())),
        }
    };
    for backend in ["cpu", "gpu"] {
        let make = || make_on(backend);
        let mut timed = make();
        timed.advance(INF, 30).unwrap();
        let passes = seepsph::bench::pass_times(timed.as_mut(), &params, 3, 1.0).unwrap();
        let names: Vec<&str> = passes.iter().map(|p| p.pass.as_str()).collect();
        let expected: Vec<&str> = seepsph::solver::passes(&params)
            .iter()
            .map(|p| p.0)
            .collect();
        assert_eq!(names, expected, "{backend}: the passes timed");
        for p in &passes {
            assert!(
                p.ms_per_call.is_finite() && p.ms_per_call > 0.0,
                "{backend}: {} took {} ms per call",
                p.pass,
                p.ms_per_call
            );
        }
        assert_eq!(timed.steps(), 30, "{backend}: the timing took no step");
        timed.advance(INF, 60).unwrap();
        let mut plain = make();
        plain.advance(INF, 60).unwrap();
        assert_eq!(
            timed.time().to_bits(),
            plain.time().to_bits(),
            "{backend}: time {} against {}",
            timed.time(),
            plain.time()
        );
        let (a, b) = (timed.state().by_id(), plain.state().by_id());
        let bits_rho = |s: &State| s.rho.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let bits_stress = |s: &State| {
            s.stress
                .iter()
                .map(|v| v.map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        for (what, d) in [
            ("pos", first_diff(&bits2(&a.pos), &bits2(&b.pos))),
            ("vel", first_diff(&bits2(&a.vel), &bits2(&b.vel))),
            ("rho", first_diff(&bits_rho(&a), &bits_rho(&b))),
            ("stress", first_diff(&bits_stress(&a), &bits_stress(&b))),
        ] {
            assert!(
                d.is_none(),
                "{backend}: after the pass timing the run differs in {what} at index {d:?}"
            );
        }
    }
}

fn seepsph(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = common::bin();
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("seepsph runs")
}

fn describe(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn summary(dir: &Path) -> serde_json::Value {
    let p = dir.join("summary.json");
    let s = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&s).unwrap_or_else(|e| panic!("{}: not JSON: {e}\n{s}", p.display()))
}

#[test]
fn cli_gpu_runs_are_byte_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let mut series = Vec::new();
    for k in 0..2 {
        let out = tmp.path().join(format!("run{k}"));
        let o = seepsph(
            &[
                "run",
                "cases/dam_break.toml",
                "--backend",
                "gpu",
                "--t-end",
                "0.02",
                "--out",
                out.to_str().unwrap(),
            ],
            &[],
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "seepsph run --backend gpu: {}",
            describe(&o)
        );
        let s = summary(&out);
        assert_eq!(s["backend"], "gpu", "summary backend: {s:#}");
        let name = s["adapter"]["name"].as_str().unwrap_or("");
        let backend = s["adapter"]["backend"].as_str().unwrap_or("");
        assert!(!name.is_empty(), "summary adapter name empty: {s:#}");
        assert!(!backend.is_empty(), "summary adapter backend empty: {s:#}");
        assert_eq!(s["t_end"].as_f64(), Some(0.02), "summary t_end: {s:#}");
        series.push(std::fs::read(out.join("series.csv")).unwrap());
    }
    assert!(!series[0].is_empty());
    if series[0] != series[1] {
        let (a, b) = (
            String::from_utf8_lossy(&series[0]).to_string(),
            String::from_utf8_lossy(&series[1]).to_string(),
        );
        let line = a
            .lines()
            .zip(b.lines())
            .position(|(x, y)| x != y)
            .unwrap_or(a.lines().count().min(b.lines().count()));
        panic!(
            "two GPU runs wrote different series.csv, first at line {}:\n{}\n{}",
            line + 1,
            a.lines().nth(line).unwrap_or("<none>"),
            b.lines().nth(line).unwrap_or("<none>")
        );
    }
}

#[test]
fn gpu_lands_on_output_times() {
    let (params, state, _) = setup("dam_break.toml");
    let mut cpu = CpuSolver::new(params, state.clone());
    let mut g = gpu_solver(params, state);
    g.advance(0.013, u64::MAX).unwrap();
    assert_eq!(g.time(), 0.013, "advance(0.013) landed at {:e}", g.time());
    let n = g.steps();
    assert!(n > 0);
    // The surplus steps of a batch (dt = 0 no-ops past the target) are not counted.
    cpu.advance(0.013, u64::MAX).unwrap();
    assert_eq!(cpu.time(), 0.013);
    assert_eq!(
        n,
        cpu.steps(),
        "steps to 0.013: gpu {n}, cpu {}",
        cpu.steps()
    );
    g.advance(0.013, u64::MAX).unwrap();
    assert_eq!(g.steps(), n, "a second advance(0.013) took steps");
    assert_eq!(g.time(), 0.013);
    g.advance(0.02, u64::MAX).unwrap();
    assert!(g.steps() > n, "advance(0.02) after 0.013 took no step");
    assert_eq!(g.time(), 0.02, "advance(0.02) landed at {:e}", g.time());
    cpu.advance(0.02, u64::MAX).unwrap();
    assert_eq!(g.steps(), cpu.steps(), "steps to 0.02");
    g.check().unwrap();
}

#[test]
fn cli_unknown_adapter_lists_adapters() {
    // The adapter the library picks by default must appear in the listing.
    let ctx = GpuContext::new(&ContextOptions::default())
        .unwrap_or_else(|e| panic!("GPU test needs an adapter: {e}"));
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = seepsph(
        &[
            "run",
            "cases/dam_break.toml",
            "--backend",
            "gpu",
            "--adapter",
            "nonexistent-xyz",
            "--steps",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", describe(&o));
    assert!(
        err.contains("nonexistent-xyz") && err.contains("adapters"),
        "stderr does not name the selector and the adapters: {}",
        describe(&o)
    );
    assert!(
        err.contains(&ctx.summary.name),
        "stderr does not list adapter {:?}: {}",
        ctx.summary.name,
        describe(&o)
    );
    assert!(
        !out.join("summary.json").exists(),
        "a refused run wrote a summary"
    );
}

/// `seepsph run cases/dam_break.toml --backend auto --steps 2 --out OUT EXTRA...` with `env`:
/// it must succeed; returns its `notice:` lines and its summary.json.
fn run_auto(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> (Vec<String>, serde_json::Value) {
    let mut args = vec![
        "run",
        "cases/dam_break.toml",
        "--backend",
        "auto",
        "--steps",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = seepsph(&args, env);
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    let notices = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.starts_with("notice:"))
        .map(String::from)
        .collect();
    (notices, summary(out))
}

#[test]
fn cli_auto_falls_back_to_cpu() {
    let tmp = tempfile::tempdir().unwrap();
    let (notices, s) = run_auto(&tmp.path().join("run"), &[], &[("WGPU_BACKEND", "metal")]);
    assert_eq!(notices.len(), 1, "one notice line expected: {notices:?}");
    assert!(
        notices[0].contains("CPU"),
        "the notice does not say it runs on the CPU: {}",
        notices[0]
    );
    assert_eq!(s["backend"], "cpu", "summary: {s:#}");
    assert_eq!(s["steps"].as_u64(), Some(2), "summary: {s:#}");
}

/// `--backend auto` takes the CPU path, with one notice, when the adapter it would pick is a
/// software one (lavapipe/llvmpipe: slower than the CPU path on the same cores), and the GPU
/// on a hardware adapter; naming the adapter (`--adapter`) runs the shaders on it.
#[test]
fn cli_auto_leaves_a_software_adapter_for_the_cpu() {
    let picked = seepsph::gpu::adapters::list_adapters(&ContextOptions::default())
        .unwrap_or_else(|e| panic!("GPU test needs an adapter: {e}"));
    let (list, Some(i)) = picked else {
        panic!("GPU test needs an adapter: none found (install mesa-vulkan-drivers)");
    };
    let a = list.iter().find(|a| a.index == i).unwrap().clone();
    let software = a.device_type == "Cpu";
    assert_eq!(
        seepsph::gpu::adapters::software_pick(&ContextOptions::default()).is_some(),
        software,
        "software_pick against the listed type of {a}"
    );
    // `adapters` says so too (on stderr: stdout stays the listing).
    let o = seepsph(&["adapters"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    let said = String::from_utf8_lossy(&o.stderr).contains("notice: * is a software adapter");
    assert_eq!(said, software, "adapters on {a}: {}", describe(&o));
    let tmp = tempfile::tempdir().unwrap();
    let run = |out: &Path, extra: &[&str]| {
        let (notices, s) = run_auto(out, extra, &[]);
        (s["backend"].clone(), notices)
    };
    let (backend, notices) = run(&tmp.path().join("auto"), &[]);
    if software {
        assert_eq!(backend, "cpu", "auto on {a}");
        assert_eq!(notices.len(), 1, "one notice expected: {notices:?}");
        assert!(
            notices[0].contains("software") && notices[0].contains(&a.name),
            "the notice names neither the software adapter nor why: {}",
            notices[0]
        );
        let index = a.index.to_string();
        let (backend, notices) = run(&tmp.path().join("named"), &["--adapter", &index]);
        assert_eq!(backend, "gpu", "auto with --adapter {index} ({a})");
        assert!(notices.is_empty(), "no notice expected: {notices:?}");
    } else {
        assert_eq!(backend, "gpu", "auto on the hardware adapter {a}");
        assert!(notices.is_empty(), "no notice expected: {notices:?}");
    }
}

/// A non-finite velocity stops the GPU clock at once (the dt reduction sees it) and the run
/// fails naming the particle, instead of stepping on with garbage until the next output.
#[test]
fn gpu_stops_at_a_non_finite_state() {
    let (params, mut state, _) = setup("dam_break.toml");
    let i = state.kind.iter().position(|&k| k == KIND_WATER).unwrap() + 7;
    state.vel[i].x = f32::NAN;
    let id = state.id[i];
    let mut g = gpu_solver(params, state);
    let err = g
        .advance(0.05, u64::MAX)
        .expect_err("a NaN velocity must stop the run");
    let msg = err.to_string();
    assert!(msg.contains(&format!("water particle {id}")), "{msg}");
    assert!(msg.contains("non-finite"), "{msg}");
    assert!(
        g.time() < 0.001,
        "the clock stopped at once, t = {}",
        g.time()
    );
}

/// The GPU puts its particles in cell order by phase (`gpu::reorder`,
/// `solver::grid::phase_cell_order`) at the steps the CPU reorders: at the first step into
/// exactly the phase order of the CPU's grid of the initial state (the idle slots last in
/// index order), from a dam break shuffled with idle slots among the others and from the
/// flagship, whose pore water shares the soil's cells, with its spare inflow slots; the
/// initial positions and kinds follow their particles. Then, at the first multiple of
/// `REORDER_EVERY` steps at which particles have changed cells, into the phase order of its
/// own state.
#[test]
fn gpu_reorders_into_the_cell_order_by_phase() {
    let expected_order = |s: &State, params: &Params| -> Vec<u32> {
        let mut grid = Grid::default();
        grid.build_cells(&s.pos, &s.kind, params);
        phase_cell_order(&grid.cell_order(), &s.kind)
            .iter()
            .map(|&o| s.id[o as usize])
            .collect()
    };
    for name in ["dam_break.toml", "kodaka2001.toml"] {
        let (mut params, mut init, _) = setup_with(name, true);
        if name == "dam_break.toml" {
            let mut rng = common::Lcg(7);
            let mut order: Vec<u32> = (0..init.len() as u32).collect();
            for i in (1..order.len()).rev() {
                order.swap(i, rng.bits() as usize % (i + 1));
            }
            init.permute(&order);
            for i in (0..init.len()).step_by(7) {
                if init.kind[i] == KIND_WATER {
                    init.kind[i] = KIND_IDLE;
                }
            }
        }
        params.n_particles = init.len() as u32;
        let expected = expected_order(&init, &params);
        let mut gpu = gpu_solver(params, init.clone());
        gpu.advance(INF, 1).unwrap();
        let g = gpu.state().clone();
        let idle = g.kind.iter().filter(|&&k| k == KIND_IDLE).count();
        let soil = g.kind.iter().filter(|&&k| k == KIND_SOIL).count();
        eprintln!("{name}: {} particles, {soil} soil, {idle} idle", g.len());
        assert!(idle > 0, "{name}: no idle slot");
        assert!(
            expected != init.id,
            "{name}: the initial state is already in order"
        );
        assert_eq!(
            first_diff(&g.id, &expected),
            None,
            "{name}: the order after the first step"
        );
        let slot: std::collections::HashMap<u32, usize> =
            init.id.iter().enumerate().map(|(i, &d)| (d, i)).collect();
        for i in 0..g.len() {
            let j = slot[&g.id[i]];
            assert_eq!(
                g.pos0[i], init.pos0[j],
                "{name}: pos0 of particle {}",
                g.id[i]
            );
            assert_eq!(
                g.kind[i], init.kind[j],
                "{name}: kind of particle {}",
                g.id[i]
            );
        }
    }
    let (mut cpu, mut gpu, params, _) = both("dam_break.toml", LEAPFROG);
    let _ = cpu.state();
    let mut steps = REORDER_EVERY;
    let (s, expected) = loop {
        gpu.advance(INF, steps).unwrap();
        let s = gpu.state().clone();
        let order = expected_order(&s, &params);
        if order != s.id {
            break (s, order);
        }
        assert!(
            steps < 20 * REORDER_EVERY,
            "dam break: no particle changed cells"
        );
        steps += REORDER_EVERY;
    };
    gpu.advance(INF, steps + 1).unwrap();
    let after = gpu.state().clone();
    let moved = (0..s.len()).filter(|&i| expected[i] != s.id[i]).count();
    eprintln!(
        "dam break: step {steps}, {moved} of {} particles move",
        s.len()
    );
    assert_eq!(
        first_diff(&after.id, &expected),
        None,
        "the order after step {steps}"
    );
}

/// The look-ahead (`GpuSolver::set_look_ahead`: the next batch recorded and submitted before
/// the last one's clock is read back) changes no bit: the dam break (whose particles change
/// cells, so that a reorder recorded at a wrong step would show) through two output times
/// some hundreds of steps apart, with and without it, gives the same steps, time, counters
/// and state; only the run with it submits batches ahead.
#[test]
fn look_ahead_changes_no_bit() {
    let (params, state, _) = setup("dam_break.toml");
    let mut runs = Vec::new();
    for on in [true, false] {
        let mut g = gpu_solver(params, state.clone());
        g.set_look_ahead(on);
        g.advance(INF, 10).unwrap();
        let dt = g.dt_stats().2;
        let t0 = g.time();
        for k in [1.0, 2.5] {
            g.advance(t0 + k * 300.0 * dt, u64::MAX).unwrap();
        }
        let b = Solver::batch_stats(&g).unwrap();
        eprintln!("look-ahead {on}: {} steps, {b:?}", g.steps());
        assert_eq!(b.ahead > 0, on, "batches submitted ahead: {b:?}");
        let st = g.state().clone();
        runs.push((
            g.steps(),
            g.time().to_bits(),
            g.flow(),
            st,
            b.steps_recorded,
        ));
    }
    let (a, b) = (&runs[0], &runs[1]);
    assert_eq!((a.0, a.1, a.2), (b.0, b.1, b.2), "steps, time, counters");
    // Its guesses renewed from each clock read, the look-ahead records no step past a target.
    assert_eq!(a.4, b.4, "steps recorded with and without the look-ahead");
    assert_eq!(first_diff(&a.3.id, &b.3.id), None, "order");
    assert_eq!(
        first_diff(&bits2(&a.3.pos), &bits2(&b.3.pos)),
        None,
        "positions"
    );
    assert_eq!(
        first_diff(&bits2(&a.3.vel), &bits2(&b.3.vel)),
        None,
        "velocities"
    );
    let rho = |s: &State| s.rho.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
    assert_eq!(first_diff(&rho(&a.3), &rho(&b.3)), None, "densities");
    let stress = |s: &State| {
        s.stress
            .iter()
            .map(|r| r.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(first_diff(&stress(&a.3), &stress(&b.3)), None, "stresses");
}

/// A run with the reorder on resumes from a snapshot bit for bit: the particles' order, ids
/// and carried rates are in the snapshot, and the restored solver reorders at the same steps.
#[test]
fn resume_with_the_reorder_is_bit_identical() {
    let (params, state, _) = setup("dam_break.toml");
    let mut a = gpu_solver(params, state.clone());
    a.advance(INF, 70).unwrap();
    let snap = a.snapshot();
    a.advance(INF, 170).unwrap();
    let mut b = gpu_solver(params, state);
    b.restore(&snap).unwrap();
    b.advance(INF, 170).unwrap();
    let (sa, sb) = (a.state().clone(), b.state().clone());
    assert_eq!(
        (a.steps(), a.time().to_bits()),
        (b.steps(), b.time().to_bits())
    );
    assert!(
        sa.id != snap.state.id,
        "no reorder between the snapshot and the end"
    );
    assert_eq!(first_diff(&sa.id, &sb.id), None, "order");
    assert_eq!(
        first_diff(&bits2(&sa.pos), &bits2(&sb.pos)),
        None,
        "positions"
    );
    assert_eq!(
        first_diff(&bits2(&sa.vel), &bits2(&sb.vel)),
        None,
        "velocities"
    );
}

/// Output times a few steps apart: each batch is sized from the dt of a step that was not
/// shortened to land, so hardly any step is recorded past a target (each such step is a
/// dt = 0 no-op that still costs its dispatches). Sized from the landing step's dt, every
/// batch after a landing would record MAX_BATCH steps.
#[test]
fn close_output_times_record_few_steps_past_them() {
    let (params, state, _) = setup("dam_break.toml");
    for on in [true, false] {
        let mut g = gpu_solver(params, state.clone());
        g.set_look_ahead(on);
        g.advance(INF, 10).unwrap();
        let (dt, t0, s0) = (g.dt_stats().2, g.time(), g.steps());
        let r0 = Solver::batch_stats(&g).unwrap().steps_recorded;
        for k in 1..=20 {
            g.advance(t0 + k as f64 * 6.0 * dt, u64::MAX).unwrap();
        }
        let taken = g.steps() - s0;
        let recorded = Solver::batch_stats(&g).unwrap().steps_recorded - r0;
        eprintln!("look-ahead {on}: {taken} steps taken, {recorded} recorded");
        assert!(taken >= 100, "{taken} steps");
        assert!(
            recorded <= taken + taken / 4,
            "{recorded} steps recorded for {taken} taken"
        );
    }
}

/// `bench --backend gpu` reports the reorder setting and the batches: with `--reorder on`
/// and 150 steps (three batches) some batches go ahead and the host's recording time is
/// counted; with `--no-look-ahead` none goes ahead; `--reorder off` says so. Its table's
/// GPU row ends with the dispatches per step and the cost model's bytes per particle-step.
#[test]
fn cli_bench_reports_the_reorder_and_the_look_ahead() {
    let dir = tempfile::tempdir().unwrap();
    let mut results = Vec::new();
    for extra in [
        &["--reorder", "on"][..],
        &["--reorder", "off", "--no-look-ahead"],
    ] {
        let json = dir.path().join("bench.json");
        let mut args = vec!["bench", "--case", "cases/dam_break.toml", "--steps", "150"];
        args.extend_from_slice(&["--backend", "gpu", "--json", json.to_str().unwrap()]);
        args.extend_from_slice(extra);
        let out = seepsph(&args, &[]);
        assert!(out.status.success(), "{}", describe(&out));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        // Without --passes too, the cost model's bytes per particle-step end the GPU row,
        // after the dispatches recorded per step.
        let r = &v["results"][0];
        let cost = &r["cost"];
        let bytes = format!(
            "{:.0}/{:.0}",
            cost["streamed_bytes"]
                .as_f64()
                .expect("results[0].cost without --passes"),
            cost["cached_bytes"].as_f64().unwrap()
        );
        let dispatches = format!("{:.1}", r["dispatches_per_step"].as_f64().unwrap());
        let stdout = String::from_utf8_lossy(&out.stdout);
        let row: Vec<&str> = stdout
            .lines()
            .find(|l| l.starts_with("gpu "))
            .expect("the GPU row")
            .split_whitespace()
            .collect();
        assert_eq!(
            row[row.len() - 2..],
            [dispatches.as_str(), bytes.as_str()],
            "{stdout}"
        );
        results.push(r.clone());
    }
    let (on, off) = (&results[0], &results[1]);
    assert_eq!(on["gpu_reorder"], true, "{on}");
    assert_eq!(off["gpu_reorder"], false, "{off}");
    assert!(on["batches_ahead_share"].as_f64().unwrap() > 0.0, "{on}");
    assert_eq!(off["batches_ahead_share"].as_f64(), Some(0.0), "{off}");
    for r in [on, off] {
        assert!(r["host_record_us_per_step"].as_f64().unwrap() > 0.0, "{r}");
    }
    // The dispatches as recorded: the staggered step's 13 on the dam break
    // (`recorded_dispatches_match_the_cost_model`), and with the reorder its 29 on the
    // steps it runs.
    assert_eq!(off["dispatches_per_step"].as_f64(), Some(13.0), "{off}");
    let with = on["dispatches_per_step"].as_f64().unwrap();
    assert!(with > 13.0 && with < 13.0 + 29.0 / 25.0, "{on}");
}

#[test]
fn recorded_dispatches_match_the_cost_model() {
    // The dispatches a step records (`gpu::util::dispatch`, `BatchStats::dispatches`) are
    // what the cost model counts (`bench::cost::model`, which `bench --passes` prints):
    // with no soil, with soil and the inflow, under each integrator; the reorder's on its
    // steps. The filter is off (the model leaves it out).
    use seepsph::physics::{INTEGRATOR_LEAPFROG as LF, INTEGRATOR_STAGGERED};
    for (name, integrator) in [
        ("dam_break.toml", INTEGRATOR_STAGGERED),
        ("kodaka2001.toml", INTEGRATOR_STAGGERED),
        ("kodaka2001.toml", LF),
        ("kodaka2001.toml", INTEGRATOR_PREDICTOR_CORRECTOR),
    ] {
        let (mut params, state, _) = setup(name);
        params.integrator = integrator;
        params.filter_every = 0;
        let mut grid = Grid::default();
        grid.build(&state.pos, &state.kind, &params);
        let cost =
            seepsph::bench::cost::model(&grid.census(&state.pos, &state.kind, &params), &params);
        for reorder in [false, true] {
            let mut g = gpu_solver(params, state.clone());
            g.set_reorder(reorder);
            // Each batch exactly what is asked for, so the steps' numbers are known.
            g.set_look_ahead(false);
            // The first step records the leapfrogs' prologue: start after it.
            g.advance(f64::INFINITY, 1).unwrap();
            let a = g.batch_stats().unwrap();
            let steps = 2 * REORDER_EVERY;
            g.advance(f64::INFINITY, 1 + steps).unwrap();
            let b = g.batch_stats().unwrap();
            let recorded = b.steps_recorded - a.steps_recorded;
            let reorders = (1..1 + recorded)
                .filter(|&s| reorder && seepsph::solver::is_reorder_step(s))
                .count() as u64;
            let want = recorded * cost.dispatches_per_step as u64
                + reorders * cost.reorder.dispatches_per_reorder as u64;
            assert_eq!(
                b.dispatches - a.dispatches,
                want,
                "{name}, integrator {integrator}, reorder {reorder}: {recorded} steps, \
                 {reorders} reorders, the model's {} per step and {} per reorder",
                cost.dispatches_per_step,
                cost.reorder.dispatches_per_reorder
            );
            assert_eq!(cost.clears_per_step, 0);
        }
    }
}
