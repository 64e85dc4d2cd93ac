//! The implicit drag (`run.drag = "implicit"`, `physics::drag`, `cpu::drag`) on the CPU:
//! its pair factors against their closed forms in f64; a single water-soil pair, no other
//! force, relaxes in one predictor-corrector step as the exact exponential at any
//! x = Lambda tau, and step after step by e^{-x} under the leapfrog, the pair's momentum
//! conserved on the masses the mixture coupling weighs; a uniform drag-dominated column at
//! k = 1e-6 m/s, stepped at the CFL step (hundreds of times the explicit drag limit),
//! carries Darcy's flux k i.

mod common;
use glam::Vec2;
use seepsph::case;
use seepsph::cpu::CpuSolver;
use seepsph::physics::{
    drag_factors, drag_horizon, Params, DRAG_IMPLICIT, INTEGRATOR_LEAPFROG,
    INTEGRATOR_PREDICTOR_CORRECTOR, KIND_SOIL, KIND_WATER,
};
use seepsph::sim;
use seepsph::state::State;
use seepsph::validate::darcy::{crossing_flux, head_gradient};

#[test]
fn the_pair_factors_match_their_closed_forms() {
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..=120 {
        let x = 1e-6f64 * 10f64.powf(k as f64 / 10.0);
        let e = (-x).exp();
        // phi = (1 - e^-x)/x, psi = (x - 1 + e^-x)/x^2, from expm1 for small x.
        let phi = -(-x).exp_m1() / x;
        let psi = if x < 1e-3 {
            0.5 - x / 6.0 + x * x / 24.0
        } else {
            (x - 1.0 + e) / (x * x)
        };
        let (p, s) = drag_factors(x as f32);
        worst.0 = worst.0.max((p as f64 / phi - 1.0).abs());
        worst.1 = worst.1.max((s as f64 / psi - 1.0).abs());
    }
    eprintln!(
        "worst relative error: phi {:.2e}, psi {:.2e}",
        worst.0, worst.1
    );
    assert!(worst.0 < 2e-6 && worst.1 < 2e-6, "{worst:?}");
    assert_eq!(drag_factors(0.0), (1.0, 0.5));
}

/// The flagship's constants with one water and one soil particle at the same site (no
/// pressure gradient, no viscosity between them), no gravity, inflow, outflow nor erosion,
/// the soil's sound speed below the water's (so that dt = tau at rest), and the drag scaled
/// by `scale`; the water moving at `w0` relative to the soil.
fn pair(scale: f32, w0: Vec2, leapfrog: bool) -> CpuSolver {
    let s = sim::setup(&common::kodaka(0.01));
    let mut p: Params = s.params;
    p.drag = DRAG_IMPLICIT;
    p.integrator = if leapfrog {
        INTEGRATOR_LEAPFROG
    } else {
        INTEGRATOR_PREDICTOR_CORRECTOR
    };
    p.gravity = 0.0;
    (p.inflow_cols, p.outflow_x0, p.outflow_x1) = (0, 0.0, 0.0);
    (p.erosion_gradient, p.load_acc, p.filter_every) = (0.0, 0.0, 0);
    p.c_s = p.c_s.min(0.5 * p.c_w);
    p.drag_w *= scale;
    p.drag_s *= scale;
    let mut st = State::default();
    let x = Vec2::new(0.5, 0.3);
    st.push(x, KIND_WATER, p.rho0_w, [0.0; 4]);
    st.push(x, KIND_SOIL, p.rho0_s, [0.0; 4]);
    st.vel[0] = w0;
    st.vel_adv[0] = w0;
    p.n_particles = 2;
    CpuSolver::new(p, st)
}

fn rel_velocity(s: &CpuSolver) -> Vec2 {
    let st = &s.state;
    let w = st.kind.iter().position(|&k| k == KIND_WATER).unwrap();
    st.vel[w] - st.vel[1 - w]
}

/// n_a m_w v_w + m_s v_s, the pair's momentum as the mixture coupling weighs it.
fn momentum(s: &CpuSolver) -> Vec2 {
    let (st, p) = (&s.state, &s.params);
    let n_a = s.rates.transport[st.kind.iter().position(|&k| k == KIND_WATER).unwrap()][0];
    (0..2)
        .map(|i| {
            if st.kind[i] == KIND_WATER {
                st.vel[i] * (n_a * p.mass_w)
            } else {
                st.vel[i] * p.mass_s
            }
        })
        .sum()
}

#[test]
fn a_single_pair_relaxes_as_the_exponential() {
    let w0 = Vec2::new(1e-6, -2e-6);
    for scale in [0.1f32, 1.0, 10.0, 100.0, 1000.0] {
        let mut s = pair(scale, w0, false);
        s.step(1.0).unwrap();
        let tau = drag_horizon(&s.params) as f64;
        let lambda = (s.rates.drag_rate[0] + s.rates.drag_rate[1]) as f64;
        let x = lambda * tau;
        let dt = s.last_dt as f64;
        // One step of length dt = tau: the exponential (dt/tau = 1 - |v|/c at most 1e-7 off).
        let want = 1.0 - (dt / tau) * (1.0 - (-x).exp());
        let got = (rel_velocity(&s).x / w0.x) as f64;
        let gy = (rel_velocity(&s).y / w0.y) as f64;
        eprintln!(
            "scale {scale}: x = {x:.4}, dt/tau = {:.9}, w1/w0 = {got:.6e} ({gy:.6e}), \
             exp(-x) = {:.6e}",
            dt / tau,
            (-x).exp()
        );
        assert!((dt / tau - 1.0).abs() < 1e-6, "dt {dt} tau {tau}");
        assert!(x > 0.0, "no drag between the pair");
        for g in [got, gy] {
            assert!(
                (g - want).abs() < 1e-5 + 1e-4 * want,
                "scale {scale}: w1/w0 = {g:e}, the exponential {want:e} (x = {x})"
            );
        }
        let m = momentum(&s);
        let m0 = w0 * (s.rates.transport[0][0] * s.params.mass_w);
        assert!(
            (m - m0).length() <= 1e-5 * m0.length(),
            "momentum {m:?} from {m0:?}"
        );
    }
}

#[test]
fn the_leapfrog_relaxes_a_pair_by_the_exponential_per_step() {
    let w0 = Vec2::new(1e-6, 0.0);
    for scale in [1.0f32, 100.0] {
        let mut s = pair(scale, w0, true);
        let mut w = vec![w0.x as f64];
        for _ in 0..4 {
            s.step(1.0).unwrap();
            w.push(rel_velocity(&s).x as f64);
        }
        let tau = drag_horizon(&s.params) as f64;
        let x = (s.rates.drag_rate[0] + s.rates.drag_rate[1]) as f64 * tau;
        // The scheme's amplification (docs/model.md "Implicit drag"): y = 1 - e^{-x},
        // w^1 = (1 - y/2)^2 w^0, then (1 - y) per step.
        let y = 1.0 - (-x).exp();
        eprintln!("scale {scale}: x = {x:.4}, w = {w:?}");
        let first = (1.0 - 0.5 * y).powi(2);
        assert!(
            (w[1] / w[0] - first).abs() < 1e-4,
            "first step {}",
            w[1] / w[0]
        );
        if x < 5.0 {
            for n in 1..4 {
                let r = w[n + 1] / w[n];
                assert!(
                    (r - (1.0 - y)).abs() < 1e-3,
                    "step {n}: ratio {r} vs e^-x {}",
                    1.0 - y
                );
            }
        } else {
            // Relaxed within two steps to f32 rounding of w0.
            assert!(w[2].abs() < 1e-4 * w[0], "{w:?}");
        }
    }
}

/// A held layer (kind grid) at k = 1e-6 m/s full of water at zero pressure: only gravity
/// drives it, i = 1 through the layer. Stepped at the CFL step (x = Lambda tau is about 200),
/// its flux is k i within 5 % from the first step on under the predictor-corrector, from the
/// second under the leapfrog and the staggered leapfrog (their first half kick takes F(y^0),
/// the rate at rest, so the first step's flux is 0.74 k i; measured).
#[test]
fn a_column_at_k_1e_6_carries_darcys_flux_at_the_cfl_step() {
    for (integrator, first) in [
        ("predictor_corrector", 1),
        ("leapfrog", 2),
        ("staggered", 2),
    ] {
        darcy_at_k_1e_6(integrator, first);
    }
}

fn darcy_at_k_1e_6(integrator: &str, first: u32) {
    let text = std::fs::read_to_string("cases/darcy_column.toml")
        .unwrap()
        .replace("permeability = 1.0e-2", "permeability = 1.0e-6")
        .replace(
            "[run]",
            &format!("[run]\ndrag = \"implicit\"\nintegrator = \"{integrator}\""),
        );
    let c = case::parse(&text, "test").unwrap();
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let mut st = s.state;
    for i in 0..st.len() {
        if st.kind[i] == KIND_WATER {
            (st.rho[i], st.rho_kin[i], st.pressure[i]) = (s.params.rho0_w, s.params.rho0_w, 0.0);
        }
    }
    let explicit_limit = s.derived.dt_drag;
    let mut solver = CpuSolver::new(s.params, st);
    let dx = c.resolution.dx;
    let k = 1e-6;
    for step in 1..=5 {
        solver.step(1.0).unwrap();
        let st = &solver.state;
        let q = crossing_flux(st, 1000.0 * dx * dx, 0.1, 0.1, 0.2, 2.0 * dx);
        let i = head_gradient(st, 1000.0 * c.gravity, 0.1, 0.2, 2.0 * dx);
        let dt = solver.last_dt as f64;
        eprintln!(
            "{integrator} step {step}: dt {dt:.3e} s = {:.0} x the explicit drag limit, q \
             {q:.4e} m/s, i {i:.4}, q / (k i) {:.4}",
            dt / explicit_limit,
            q / (k * i)
        );
        assert!(
            dt > 100.0 * explicit_limit,
            "dt {dt} limit {explicit_limit}"
        );
        if step < first {
            continue;
        }
        assert!(
            (q / (k * i) - 1.0).abs() < 0.05,
            "{integrator} step {step}: flux {q:e} against k i = {:e} (i = {i})",
            k * i
        );
    }
}
