//! Short whole runs whose outcome physics fixes: water at rest stays at rest with the
//! hydrostatic pressure and inside its walls; a thin pile holds two different water levels
//! without a spurious circulation; the water crossing a soil layer is Darcy's flux.

use seepsph::case;
use seepsph::cpu::CpuSolver;
use seepsph::physics::{KIND_SOIL, KIND_WATER};
use seepsph::sim;

fn solver_for(text: &str) -> (case::CaseFile, CpuSolver) {
    let c = case::parse(text, "test").unwrap();
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    (c, CpuSolver::new(s.params, s.state))
}

/// The hydrostatic case with `run` lines added, run to 0.3 s: (max speed / sqrt(gH),
/// relative L2 pressure error below the top three layers), or the step's error.
fn column_at_rest(run: &str) -> Result<(f64, f64), String> {
    let text = std::fs::read_to_string("cases/hydrostatic.toml")
        .unwrap()
        .replace("[run]", &format!("[run]\n{run}"));
    let (c, mut solver) = solver_for(&text);
    let depth = c.water_depth();
    let g = c.gravity;
    while solver.time < 0.3 {
        solver.step(1.0).map_err(|e| e.to_string())?;
    }
    let st = solver.state.by_id();
    let p = solver.params;
    let (mut vmax, mut e2, mut n2) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..st.len() {
        if st.kind[i] != KIND_WATER {
            continue;
        }
        let x = st.pos[i];
        // No particle through a wall: every water particle is inside the tank interior.
        if !(x.x > 0.0 && x.x < c.tank.width as f32 && x.y > 0.0) {
            return Err(format!("water particle {i} at {x} is outside the tank"));
        }
        vmax = vmax.max(st.vel[i].length() as f64);
        let y = x.y as f64;
        if y < depth - 3.0 * c.resolution.dx {
            let want = p.rho0_w as f64 * g * (depth - y);
            e2 += (st.pressure[i] as f64 - want).powi(2);
            n2 += want * want;
        }
    }
    Ok((vmax / (g * depth).sqrt(), (e2 / n2).sqrt()))
}

#[test]
fn hydrostatic_column_stays_at_rest() {
    let (v, l2) = column_at_rest("").unwrap();
    assert!(v < 0.01, "max speed {v} sqrt(gH)");
    assert!(l2 < 0.03, "relative L2 pressure error {l2}");
}

/// The staggered leapfrog integrates a sound wave by Stormer-Verlet, which does not grow
/// below omega dt = 2; the leapfrog's grows by about 0.4 (omega dt)^4 per step and must be
/// damped (docs/model.md "Time integration"). At cfl 0.8 the column stays at rest under the
/// staggered leapfrog and not under the leapfrog (which blew up at step 73 in `validate
/// hydrostatic --cfl 0.8`): the control that this test runs the scheme it names.
#[test]
fn the_staggered_leapfrog_holds_a_column_at_rest_at_cfl_0_8() {
    let (v, l2) = column_at_rest("cfl = 0.8\nintegrator = \"staggered\"").unwrap();
    eprintln!("staggered, cfl 0.8: max speed {v:.2e} sqrt(gH), pressure error {l2:.4}");
    assert!(v < 0.01, "max speed {v} sqrt(gH)");
    assert!(l2 < 0.03, "relative L2 pressure error {l2}");
    let leapfrog = column_at_rest("cfl = 0.8\nintegrator = \"leapfrog\"");
    eprintln!("leapfrog, cfl 0.8: {leapfrog:?}");
    assert!(
        !matches!(leapfrog, Ok((v, l2)) if v < 0.01 && l2 < 0.03),
        "the leapfrog held the column at cfl 0.8 too: {leapfrog:?}"
    );
}

#[test]
fn thin_pile_holds_two_levels_without_circulation() {
    // 0.25 m of water on one side of a 2 cm pile (two columns, the fewest a pile may have;
    // one column, 1 cm here, drove 5 cm/s drawn as two dx/2 sub-columns, and let water
    // through drawn as one), 0.10 m on the other, over 5 cm of sand.
    // In kodaka2001 a boundary particle with one pressure for both sides drove ~3 cm/s of
    // circulation on the deep side; with walls that mirror the particle they meet the water
    // stays still away from the (slow, ~1 mm/s) seepage through the sand.
    let text = r#"
name = "pile"
[tank]
width = 0.3
height = 0.3
[resolution]
dx = 0.01
[water]
regions = [ { x = [0.0, 0.14], y = [0.0, 0.25] }, { x = [0.16, 0.3], y = [0.0, 0.10] } ]
[soil]
density = 1540.0
young_modulus = 1.5e6
poisson_ratio = 0.3
friction_angle = 30.0
porosity = 0.35
permeability = 5e-4
regions = [ { x = [0.0, 0.3], y = [0.0, 0.05] } ]
[sheet_pile]
x = 0.15
thickness = 0.02
top = 0.28
embedment = 0.03
[run]
t_end = 0.3
"#;
    let (_c, mut solver) = solver_for(text);
    while solver.time < 0.3 {
        solver.step(1.0).unwrap();
    }
    let st = &solver.state;
    let mut vmax = 0.0f32;
    for i in 0..st.len() {
        if st.kind[i] == KIND_WATER && st.pos[i].y > 0.1 {
            vmax = vmax.max(st.vel[i].length());
        }
        if st.kind[i] == KIND_SOIL {
            assert!(st.pos[i].y > 0.0, "soil through the floor");
        }
    }
    assert!(vmax < 0.01, "free water above the sand moves at {vmax} m/s");
}

/// The water that crosses a held soil layer is Darcy's flux: in the falling-head column
/// (dx = 5 mm, 0.3 s) the particles in the layer's interior columns move with q = k i,
/// i fitted to the measured heads, within 5 % (`validate darcy` checks the whole width and
/// the falling head). With the pore water moving
/// at its pore velocity, as before the transport velocity, the layer passed q/n ≈ 2.9 k i.
/// The three columns beside each side wall are left out: they are slower (the walls'
/// hydrostatic mirror, docs/model.md "Known limitations").
#[test]
fn water_crosses_a_soil_layer_at_darcys_flux() {
    let text = std::fs::read_to_string("cases/darcy_column.toml").unwrap();
    let (c, solver) = solver_for(&text);
    let k = c.soil.as_ref().unwrap().permeability;
    darcy_flux_check(&c, solver, k);
}

/// The porosity follows the skeleton (`physics::skeleton_porosity`): the same layer
/// loosened to n = 0.45 through its kinematic density passes Darcy's flux for the
/// permeability of that porosity, k0 (n^3/(1-n)^2)/(n0^3/(1-n0)^2) = 2.97 k0 with
/// Kozeny-Carman, and k0 with a constant k. Fails if the drag or the water's volume fraction
/// keep the case's porosity (the flux would be k0 i for Kozeny-Carman, or 0.35/0.45 k0 i at
/// constant k if only the drag followed). The layer is loosened in place: its particles keep
/// the lattice while their volumes m/rho_kin grow by rho0/rho_k = 1.18, so the drag's sum
/// over them is that much larger and the expected flux that much smaller (a loosening that
/// moves the particles apart keeps the sum at 1).
#[test]
fn a_loosened_layer_passes_the_flux_of_its_porosity() {
    let (n0, n) = (0.35f64, 0.45f64);
    let g = |n: f64| n.powi(3) / (1.0 - n).powi(2);
    for (law, ratio) in [("kozeny_carman", g(n) / g(n0)), ("constant", 1.0)] {
        let text = std::fs::read_to_string("cases/darcy_column.toml")
            .unwrap()
            .replace(
                "porosity = 0.35",
                &format!("porosity = 0.35\npermeability_law = \"{law}\""),
            );
        let (c, mut solver) = solver_for(&text);
        let st = &mut solver.state;
        let rho_k = (solver.params.rho0_s as f64 * (1.0 - n) / (1.0 - n0)) as f32;
        for i in 0..st.len() {
            if st.kind[i] == seepsph::physics::KIND_GRID {
                st.rho_kin[i] = rho_k;
            }
        }
        let overlap = (1.0 - n0) / (1.0 - n);
        let k = c.soil.as_ref().unwrap().permeability * ratio / overlap;
        darcy_flux_check(&c, solver, k);
    }
}

/// The leapfrog at the explicit drag limit: at k = 1e-4 m/s the drag sets dt (2.4e-5 s
/// against the CFL's 4.1e-5 s), where its relaxation rate times dt is 1. With the drag on
/// the predicted velocity the relative velocity's amplification is 1 there and the layer
/// blew up (the flagship at cfl 0.3 did); on the half kick's velocity
/// (`solver::schedule`) it is stable and the flux is Darcy's.
#[test]
fn the_leapfrog_holds_darcys_flux_at_the_drag_limit() {
    let text = std::fs::read_to_string("cases/darcy_column.toml")
        .unwrap()
        .replace("permeability = 1.0e-2", "permeability = 1.0e-4")
        .replace("[run]", "[run]\nintegrator = \"leapfrog\"");
    let (c, solver) = solver_for(&text);
    let p = &solver.params;
    let drag_limit = p.rho0_w / p.drag_w;
    assert!(
        drag_limit < p.cfl * p.h / p.c_w,
        "the drag must set dt: {drag_limit:e}"
    );
    darcy_flux_check(&c, solver, 1e-4);
}

/// Run `solver` (a darcy_column) for 0.3 s and check the flux crossing the layer's interior
/// against k i.
fn darcy_flux_check(c: &case::CaseFile, mut solver: CpuSolver, k: f64) {
    use seepsph::validate::darcy::head_gradient;
    while solver.time < 0.3 {
        solver.step(1.0).unwrap();
    }
    let st = &solver.state;
    let (dx, rho_w) = (c.resolution.dx as f32, 1000.0f32);
    // Σ V (-u_y) / (width × height) over the water of a box of the interior columns.
    let flux = |y0: f32, y1: f32| -> f64 {
        let (x0, x1) = (3.0 * dx, 0.1 - 3.0 * dx);
        let sum: f32 = (0..st.len())
            .filter(|&i| st.kind[i] == KIND_WATER)
            .filter(|&i| {
                let p = st.pos[i];
                p.x > x0 && p.x < x1 && p.y > y0 && p.y < y1
            })
            .map(|i| rho_w * dx * dx / st.rho[i] * -st.vel_adv[i].y)
            .sum();
        (sum / ((x1 - x0) * (y1 - y0))) as f64
    };
    let q = flux(0.1 + 2.0 * dx, 0.2 - 2.0 * dx);
    let i = head_gradient(st, rho_w as f64 * c.gravity, 0.1, 0.2, 2.0 * dx as f64);
    assert!(
        (q / (k * i) - 1.0).abs() < 0.05,
        "flux {q} m/s against k i = {} (i = {i})",
        k * i
    );
}

/// A dry elastic column (the consolidation case without its water, dx = 5 mm) carries its
/// weight and a surface load with the stress they apply: the vertical stress of its lower
/// half, averaged over its ringing (1-2 s), against rho g (H - y) + q within 2 %. With the
/// soil's volumes from its EOS density (compressed by the geostatic pressure on an undeformed
/// lattice) it was 5.3 % high, and the column sank under its own weight (docs/model.md "Soil
/// volumes").
#[test]
fn a_loaded_dry_column_carries_its_weight_and_load() {
    let text = std::fs::read_to_string("cases/consolidation.toml").unwrap();
    let (a, b) = (text.find("[water]").unwrap(), text.find("[soil]").unwrap());
    let text = format!("{}{}", &text[..a], &text[b..]).replace("dx = 0.0025", "dx = 0.005");
    let (c, mut solver) = solver_for(&text);
    let (h, q) = (0.1f64, c.load.as_ref().unwrap().pressure);
    let rho_g = c.soil.as_ref().unwrap().density * c.gravity;
    let (mut measured, mut expected) = (0.0f64, 0.0f64);
    for k in 0..=100 {
        let t = 1.0 + 0.01 * k as f64;
        while solver.time < t {
            solver.step(1.0).unwrap();
        }
        let st = &solver.state;
        for i in (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL) {
            let y0 = st.pos0[i].y as f64;
            if y0 < 0.5 * h && y0 > c.resolution.dx {
                measured += (st.pressure[i] - st.stress[i][1]) as f64;
                expected += rho_g * (h - y0) + q;
            }
        }
    }
    let ratio = measured / expected;
    assert!(
        (ratio - 1.0).abs() < 0.02,
        "lower half's vertical stress {ratio:.4} x its weight above plus the load"
    );
}
