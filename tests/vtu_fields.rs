//! The VTU's derived fields (`output::fields`) against fields known in closed form: a
//! linear hydraulic head through water and soil lattices, a uniform soil stress and shift.

use glam::Vec2;
use seepsph::output::fields::{fields, FieldConsts};
use seepsph::output::vtk::{read_vtu, write_vtu, VtuMeta};
use seepsph::physics::{KIND_IDLE, KIND_SOIL, KIND_WATER};
use seepsph::state::State;

const RHO: f32 = 1000.0;
const G: f32 = 9.81;
const DX: f32 = 0.01;

/// The head H = 0.4 - 0.2 x - 0.3 y: the hydraulic gradient -grad H is (0.2, 0.3).
fn head(p: Vec2) -> f32 {
    0.4 - 0.2 * p.x - 0.3 * p.y
}

/// Water on a lattice over 0.4 m x 0.3 m at the pressure of that head, soil on the
/// staggered lattice in its lower half shifted by (1, -2) mm, one dry soil particle far
/// away, one idle slot.
fn state() -> State {
    let mut st = State::default();
    for i in 0..40 {
        for j in 0..30 {
            let p = Vec2::new((i as f32 + 0.5) * DX, (j as f32 + 0.5) * DX);
            st.push(p, KIND_WATER, RHO, [0.0; 4]);
            let k = st.len() - 1;
            st.pressure[k] = RHO * G * (head(p) - p.y);
        }
    }
    for i in 0..40 {
        for j in 0..15 {
            let p = Vec2::new(i as f32 * DX, j as f32 * DX);
            st.push(p, KIND_SOIL, 1540.0, [10.0, -4.0, 3.0, -6.0]);
            let k = st.len() - 1;
            st.pressure[k] = 500.0;
            st.pos[k] += Vec2::new(1e-3, -2e-3);
        }
    }
    // Loosened by 10 % (its kinematic density): its porosity follows the skeleton.
    st.push(Vec2::new(2.0, 2.0), KIND_SOIL, 1540.0, [0.0; 4]);
    *st.rho_kin.last_mut().unwrap() = 0.9 * 1540.0;
    st.push(Vec2::new(3.0, 3.0), KIND_IDLE, RHO, [0.0; 4]);
    st
}

fn consts() -> FieldConsts {
    FieldConsts {
        h: 1.5 * DX as f64,
        water_density: RHO as f64,
        gravity: G as f64,
        porosity: 0.35,
        soil_density: 1540.0,
    }
}

#[test]
fn head_gradient_and_pore_pressure_of_a_linear_head() {
    let st = state();
    let f = fields(&st, DX as f64, &consts());
    let (mut soil, mut water) = (0, 0);
    for i in 0..st.len() {
        let p = st.pos[i];
        // Interior: the kernel's support 2h = 3 cm inside the water block.
        let inside = (0.04..0.36).contains(&p.x) && (0.04..0.11).contains(&p.y);
        if !inside {
            continue;
        }
        let want_p = RHO * G * (head(p) - p.y);
        let dp = (f.pore_pressure[i] - want_p).abs();
        assert!(
            dp < 0.5,
            "pore pressure at {p}: {} for {want_p}",
            f.pore_pressure[i]
        );
        assert!((f.hydraulic_head[i] - head(p)).abs() < 1e-4, "head at {p}");
        let g = f.hydraulic_gradient[i];
        assert!(
            (g - Vec2::new(0.2, 0.3)).length() < 1e-3,
            "gradient at {p}: {g}"
        );
        match st.kind[i] {
            KIND_SOIL => soil += 1,
            _ => water += 1,
        }
    }
    assert!(
        soil > 100 && water > 100,
        "{soil} soil, {water} water inside"
    );
}

#[test]
fn stress_porosity_displacement_and_strain_of_the_soil() {
    let st = state();
    let f = fields(&st, DX as f64, &consts());
    let dry = st.len() - 2;
    for i in 0..st.len() - 1 {
        if i == dry {
            // 1 - n = (1 - n0) rho_kin / rho0_s.
            assert!((f.porosity[i] - (1.0 - 0.65 * 0.9)).abs() < 1e-6);
            assert_eq!(f.effective_stress[i], [0.0; 6]);
        } else if st.kind[i] == KIND_SOIL {
            assert!((f.porosity[i] - 0.35).abs() < 1e-6, "{}", f.porosity[i]);
            assert_eq!(
                f.effective_stress[i],
                [10.0 - 500.0, -4.0 - 500.0, -6.0 - 500.0, 3.0, 0.0, 0.0]
            );
            assert_eq!(f.mean_effective_stress[i], 500.0);
            assert!((f.displacement[i] - Vec2::new(1e-3, -2e-3)).length() < 1e-6);
            // A rigid shift strains nothing.
            assert!(f.shear_strain[i].abs() < 1e-5, "{}", f.shear_strain[i]);
        } else {
            assert!(f.porosity[i].is_nan() && f.effective_stress[i][0].is_nan());
            assert!(f.shear_strain[i].is_nan());
        }
        if st.kind[i] != KIND_WATER {
            assert!(f.water_porosity[i].is_nan());
        }
    }
    // The water's porosity: the soil's well inside it, 1 well above it, in between at its
    // surface (the soil's top row at y = 14 DX - 2 mm, the kernel reaching 2h = 3 DX).
    let (mut inside, mut above, mut between) = (0, 0, 0);
    for i in (0..st.len()).filter(|&i| st.kind[i] == KIND_WATER) {
        let (x, y, n) = (st.pos[i].x, st.pos[i].y, f.water_porosity[i]);
        // Away from the blocks' open edges (the two lattices end differently there).
        let interior = x > 4.0 * DX && x < 36.0 * DX;
        if y < 10.0 * DX && y > 4.0 * DX && interior {
            assert!((n - 0.35).abs() < 1e-6, "{n} at y = {y}");
            inside += 1;
        } else if y > 18.0 * DX {
            assert_eq!(n, 1.0, "at y = {y}");
            above += 1;
        } else if y > 10.0 * DX && interior && n > 0.35 + 1e-6 && n < 1.0 {
            between += 1;
        }
    }
    assert!(
        inside > 150 && above > 300 && between >= 64,
        "{inside} {above} {between}"
    );
    // Dry soil has no pore pressure, head or gradient.
    assert!(f.pore_pressure[dry].is_nan() && f.hydraulic_head[dry].is_nan());
    assert!(f.hydraulic_gradient[dry].x.is_nan());
}

#[test]
fn the_vtu_leaves_the_idle_slots_out_and_keeps_the_constants() {
    let st = state();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.vtu");
    let meta = VtuMeta {
        time: 0.5,
        dx: DX as f64,
        head_difference: 0.1,
        consts: consts(),
    };
    write_vtu(&path, &st, &meta).unwrap();
    let (back, m) = read_vtu(&path).unwrap();
    assert_eq!(back.len(), st.len() - 1);
    assert_eq!(back.idle(), 0);
    assert_eq!(m, meta);
    // The ids of what is written are those of the live particles.
    assert!(back.id.iter().all(|&id| (id as usize) < st.len() - 1));
}
