//! Unit checks of the physics and of each CPU pass against analytic expectations.

mod common;
use common::Lcg;
use glam::Vec2;
use seepsph::case;
use seepsph::cpu::{stress::jaumann_rate, CpuSolver, Rates};
use seepsph::physics::{
    drucker_prager_plane_strain, hooke_pressure, kernel::*, mohr_coulomb_return, sqrt_j2,
    tait_density, tait_pressure, Params, KIND_SOIL, KIND_WALL, KIND_WATER,
};
use seepsph::sim;
use seepsph::solver::grid::{Grid, GridSpec, CELL_REACH, CELL_SPLIT};
use seepsph::state::State;

const BASE: &str = r#"
name = "unit"
[tank]
width = 1.0
height = 1.0
[resolution]
dx = 0.01
h_over_dx = 1.5
[water]
regions = [ { x = [0.0, 1.0], y = [0.0, 0.5] } ]
[soil]
density = 1540.0
young_modulus = 1.5e6
poisson_ratio = 0.3
friction_angle = 30.0
porosity = 0.35
permeability = 5e-4
regions = [ { x = [0.0, 1.0], y = [0.0, 0.2] } ]
[run]
t_end = 1.0
"#;

fn base_params(h_over_dx: f64) -> Params {
    let mut c = case::parse(BASE, "unit").unwrap();
    c.resolution.h_over_dx = h_over_dx;
    case::validate(&c).unwrap();
    Params::from_case(&c, GridSpec::for_case(&c), 0)
}

fn lattice(n: i32, dx: f32, kind: u32, rho: f32) -> State {
    let mut st = State::default();
    for j in 0..n {
        for i in 0..n {
            st.push(
                Vec2::new((i as f32 + 0.5) * dx, (j as f32 + 0.5) * dx),
                kind,
                rho,
                [0.0; 4],
            );
        }
    }
    st
}

#[test]
fn kernel_normalises_on_a_lattice() {
    // The normalisation constant alpha_d = 7/(4 pi h^2) of eq. 5: on a lattice fine against h
    // the sum of W V over an interior particle's neighbours is 1.
    let p = base_params(1.5);
    let dx = p.dx;
    let mut fine = p;
    fine.h = 4.0 * dx;
    fine.support = 8.0 * dx;
    fine.alpha_d = 7.0 / (4.0 * std::f32::consts::PI * fine.h * fine.h);
    for (pp, tol) in [(fine, 1e-3f32)] {
        let mut sum = 0.0f32;
        let mut grad = Vec2::ZERO;
        let mut moment = 0.0f32;
        for j in -20..=20 {
            for i in -20..=20 {
                let d = Vec2::new(i as f32 * dx, j as f32 * dx);
                let r2 = d.dot(d);
                sum += wendland_w(r2, &pp) * dx * dx;
                grad += -d * wendland_grad_factor(r2, &pp) * dx * dx;
                moment += -(d.x * d.x) * wendland_grad_factor(r2, &pp) * dx * dx;
            }
        }
        assert!((sum - 1.0).abs() < tol, "sum W V = {sum}");
        assert!(grad.length() * pp.h < 1e-6, "sum grad W V = {grad}");
        // First moment: -sum x (x) grad W V = I (the gradient of a linear field is exact).
        assert!((moment - 1.0).abs() < tol, "moment = {moment}");
    }
    // At the solver's h/dx = 1.5 the lattice sum is within 1% (reported in docs/model.md).
    let mut sum = 0.0f32;
    for j in -5..=5 {
        for i in -5..=5 {
            let d = Vec2::new(i as f32 * dx, j as f32 * dx);
            sum += wendland_w(d.dot(d), &p) * dx * dx;
        }
    }
    assert!((sum - 1.0).abs() < 0.01, "h/dx=1.5 lattice sum {sum}");
}

#[test]
fn kernel_gradient_is_antisymmetric_and_compact() {
    let p = base_params(1.5);
    let mut rng = Lcg(7);
    for _ in 0..1000 {
        let d = Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * (2.5 * p.support);
        let r2 = d.dot(d);
        let gij = d * wendland_grad_factor(r2, &p);
        let gji = -d * wendland_grad_factor(r2, &p);
        assert_eq!(gij, -gji);
        if r2.sqrt() >= p.support {
            assert_eq!(wendland_w(r2, &p), 0.0);
            assert_eq!(wendland_grad_factor(r2, &p), 0.0);
        } else {
            // dW/dr < 0 inside the support: the gradient points from j to i... times -1.
            assert!(wendland_grad_factor(r2, &p) <= 0.0);
        }
        // Numerical derivative of W agrees with the analytic gradient.
        let r = r2.sqrt();
        if r > 0.05 * p.h && r < p.support * 0.95 {
            let e = 1e-4 * p.h;
            let dw =
                (wendland_w((r + e) * (r + e), &p) - wendland_w((r - e) * (r - e), &p)) / (2.0 * e);
            let analytic = wendland_grad_factor(r2, &p) * r;
            assert!(
                (dw - analytic).abs() <= 2e-3 * analytic.abs().max(1.0),
                "dW/dr {dw} vs {analytic} at r = {r}"
            );
        }
    }
}

#[test]
fn tait_and_hooke_equations_of_state() {
    let p = base_params(1.5);
    assert_eq!(tait_pressure(p.rho0_w, &p), 0.0);
    // P = B ((rho/rho0)^7 - 1), eq. 16
    let rho = 1.01 * p.rho0_w;
    let expect = p.tait_b as f64 * (1.01f64.powi(7) - 1.0);
    assert!(((tait_pressure(rho, &p) as f64) - expect).abs() < 1e-4 * expect);
    // Inverse of eq. 16.
    for pr in [0.0, 100.0, 5000.0] {
        let r = tait_density(pr, &p) as f32;
        assert!((tait_pressure(r, &p) as f64 - pr).abs() < 1e-3 * pr.max(1.0) + 0.5);
    }
    // Hooke (eq. 19): P = K (rho/rho0 - 1), no tension for c = 0.
    let r = 1.001 * p.rho0_s;
    assert!((hooke_pressure(r, &p) - p.bulk_k * 0.001).abs() < 1e-3 * p.bulk_k * 0.001 + 1e-3);
    assert_eq!(hooke_pressure(0.99 * p.rho0_s, &p), 0.0);
    // K of the "elastic" choice: E / (3 (1 - 2 nu)) with E = 1.5 MPa, nu = 0.3.
    assert!((p.bulk_k - 1.25e6).abs() < 1.0);
    assert!((p.shear_g - 1.5e6 / 2.6).abs() < 1.0);
}

#[test]
fn jaumann_rate_rotates_stress_under_pure_rotation() {
    // Rigid rotation v = Omega x r: L = [[0, -W], [W, 0]]. The Jaumann rate must turn S like
    // R S R^T with no elastic change.
    let omega = 2.0f32;
    let l = [0.0, -omega, omega, 0.0];
    let s0 = [300.0f32, -200.0, 50.0, -100.0];
    let mut s = s0;
    let t_end = 0.5f32;
    let n = 20000;
    let dt = t_end / n as f32;
    for _ in 0..n {
        // midpoint rule, as the solver integrates
        let k1 = jaumann_rate(s, l, 1e6);
        let mid: [f32; 4] = std::array::from_fn(|c| s[c] + 0.5 * dt * k1[c]);
        let k2 = jaumann_rate(mid, l, 1e6);
        for c in 0..4 {
            s[c] += dt * k2[c];
        }
    }
    let th = omega * t_end;
    let (c, sn) = (th.cos(), th.sin());
    // R S R^T for in-plane components
    let (a, b, d) = (s0[0], s0[2], s0[1]);
    let xx = c * c * a - 2.0 * c * sn * b + sn * sn * d;
    let yy = sn * sn * a + 2.0 * c * sn * b + c * c * d;
    let xy = c * sn * (a - d) + (c * c - sn * sn) * b;
    for (got, want) in [(s[0], xx), (s[1], yy), (s[2], xy), (s[3], s0[3])] {
        assert!((got - want).abs() < 0.05, "got {got}, want {want}");
    }
    // Invariant preserved.
    assert!((sqrt_j2(s) - sqrt_j2(s0)).abs() < 0.05);
    // Pure volumetric compression: only the deviatoric parts of eq. 20 change.
    let ds = jaumann_rate([0.0; 4], [-1.0, 0.0, 0.0, -1.0], 10.0);
    assert!(
        (ds[0] + ds[1] + ds[3]).abs() < 1e-4,
        "trace of dS = {:?}",
        ds
    );
}

#[test]
fn mohr_coulomb_return_stays_on_or_inside_the_cap() {
    let mut p = base_params(1.5);
    let mut rng = Lcg(11);
    for c in [0.0f32, 2000.0] {
        let (a3, kc) = drucker_prager_plane_strain(30.0, c as f64);
        p.mc_alpha3 = a3 as f32;
        p.mc_kc = kc as f32;
        p.p_apex = -(kc / a3) as f32;
        for _ in 0..5000 {
            let s: [f32; 4] = std::array::from_fn(|_| (rng.next() - 0.5) * 2e4);
            // make it traceless
            let tr = (s[0] + s[1] + s[3]) / 3.0;
            let s = [s[0] - tr, s[1] - tr, s[2], s[3] - tr];
            let pr = (rng.next() - 0.2) * 1e4;
            let pr = pr.max(p.p_apex);
            let r = mohr_coulomb_return(s, pr, &p);
            let cap = (p.mc_kc + p.mc_alpha3 * pr).max(0.0);
            assert!(sqrt_j2(r) <= cap * (1.0 + 1e-5) + 1e-3, "{:?} at P={pr}", r);
            // Inside points are untouched; outside ones are scaled radially (same direction).
            if sqrt_j2(s) <= cap {
                assert_eq!(r, s);
            } else if sqrt_j2(r) > 0.0 {
                let k = r[0] / s[0];
                for cpt in 0..4 {
                    assert!((r[cpt] - k * s[cpt]).abs() < 1e-2 * s[cpt].abs().max(1.0));
                }
            }
        }
    }
    // Plane-strain match of eq. cap S_f = c + P tan(phi) (Drucker-Prager constants).
    let (a3, kc) = drucker_prager_plane_strain(30.0, 1000.0);
    assert!((a3 - 3.0 * 30f64.to_radians().tan() / 13f64.sqrt()).abs() < 1e-12);
    assert!((kc - 3000.0 / 13f64.sqrt()).abs() < 1e-9);
}

#[test]
fn neighbour_search_equals_brute_force() {
    let mut p = base_params(1.5);
    // A random cloud over the tank, with coincident particles and particles on the edges.
    let mut rng = Lcg(3);
    let mut st = State::default();
    for _ in 0..3000 {
        let x = Vec2::new(rng.next() * 1.0, rng.next() * 1.0);
        st.push(x, KIND_WATER, 1000.0, [0.0; 4]);
    }
    for k in 0..50 {
        let x = st.pos[k];
        st.push(x, KIND_SOIL, 1540.0, [0.0; 4]); // coincident
    }
    // A clump of 70 at one point: more neighbours than the neighbour list's first stride.
    for _ in 0..70 {
        st.push(Vec2::new(0.5, 0.5), KIND_SOIL, 1540.0, [0.0; 4]);
    }
    for k in 0..40 {
        let t = k as f32 / 40.0;
        st.push(Vec2::new(t, 0.0), KIND_WALL, 1000.0, [0.0; 4]);
        st.push(Vec2::new(0.0, t), KIND_WALL, 1000.0, [0.0; 4]);
        st.push(Vec2::new(p.grid_x0, t), KIND_WALL, 1000.0, [0.0; 4]); // on the grid edge
    }
    p.n_particles = st.len() as u32;
    let mut grid = Grid::default();
    grid.build(&st.pos, &st.kind, &p);
    // The counting sort: counts sum to N, starts are the exclusive scan, cells in order.
    assert_eq!(grid.count.iter().sum::<u32>() as usize, st.len());
    assert_eq!(*grid.start.last().unwrap() as usize, st.len());
    for c in 0..grid.count.len() {
        let slice = &grid.sorted[grid.start[c] as usize..grid.start[c + 1] as usize];
        assert!(
            slice.windows(2).all(|w| w[0] < w[1]),
            "cell {c} not ascending"
        );
        assert!(slice
            .iter()
            .all(|&i| grid.cell_of[i as usize] as usize == c));
    }
    let s2 = p.support * p.support;
    for i in (0..st.len()).step_by(7) {
        let mut got = Vec::new();
        grid.for_each_neighbour(st.pos[i], &st.pos, &p, |j, _, _| got.push(j));
        got.sort();
        let want: Vec<usize> = (0..st.len())
            .filter(|&j| (st.pos[i] - st.pos[j]).length_squared() < s2)
            .collect();
        assert_eq!(got, want, "neighbours of {i}");
    }
    // The CPU's neighbour list: for every water and soil particle the cell scan's neighbours
    // in the scan's order with the kernel's W and F; none for walls. The soil
    // clump holds more neighbours than the first stride, so the list has grown.
    let first_stride = (1.25 * std::f32::consts::PI * (p.support / p.dx).powi(2)) as usize + 8;
    assert!(
        grid.stride > first_stride,
        "stride {} not grown",
        grid.stride
    );
    for i in 0..st.len() {
        let mut scan = Vec::new();
        grid.for_each_neighbour(st.pos[i], &st.pos, &p, |j, d, r2| scan.push((j, d, r2)));
        let mut list = Vec::new();
        grid.for_each_pair(i, &st.pos, |j, d, r2, w, f| list.push((j, d, r2, w, f)));
        if st.kind[i] == KIND_WALL {
            assert!(list.is_empty(), "wall {i} has a list");
            continue;
        }
        assert!(list.len() <= grid.stride);
        assert_eq!(list.len(), scan.len(), "list of {i}");
        for (&(j, d, r2), &(lj, ld, lr2, w, f)) in scan.iter().zip(&list) {
            assert_eq!((j, d, r2), (lj, ld, lr2), "pair ({i}, {j})");
            assert_eq!(w.to_bits(), wendland_w(r2, &p).to_bits());
            assert_eq!(f.to_bits(), wendland_grad_factor(r2, &p).to_bits());
        }
    }
    // The census of the cost model: brute-force neighbour counts by class, and the
    // candidates of the 3 rows of 2 CELL_SPLIT + 1 cells of every water and soil particle.
    let c = grid.census(&st.pos, &st.kind, &p);
    let (mut nb, mut cand, mut rows) = ([[0usize; 4]; 2], 0usize, 0usize);
    let (mut water, mut soil) = (0usize, 0usize);
    for i in 0..st.len() {
        if st.kind[i] == KIND_WALL {
            continue;
        }
        let g = usize::from(st.kind[i] == KIND_SOIL);
        if g == 0 {
            water += 1
        } else {
            soil += 1
        }
        for j in 0..st.len() {
            if (st.pos[i] - st.pos[j]).length_squared() < s2 {
                nb[g][match st.kind[j] {
                    KIND_WATER => 0,
                    KIND_SOIL => 1,
                    _ => 2,
                }] += 1;
            }
        }
        let (cx, cy) = seepsph::cpu::grid::cell_coords(st.pos[i], &p);
        for j in 0..st.len() {
            let (jx, jy) = seepsph::cpu::grid::cell_coords(st.pos[j], &p);
            cand += usize::from((jx - cx).abs() <= CELL_SPLIT && (jy - cy).abs() <= CELL_REACH);
        }
        rows += (cy + CELL_REACH).min(p.grid_ny as i32 - 1) as usize + 1
            - (cy - CELL_REACH).max(0) as usize;
    }
    assert_eq!((c.water, c.soil, c.in_cells), (water, soil, st.len()));
    for g in 0..2 {
        let n = [water, soil][g] as f64;
        for k in 0..4 {
            let want = [nb[g][0], nb[g][1], nb[g][2], 0][k] as f64 / n;
            assert!((c.neighbours[g][k] - want).abs() < 1e-9, "class {g} {k}");
        }
    }
    assert!((c.candidates - cand as f64 / (water + soil) as f64).abs() < 1e-9);
    assert!((c.rows - rows as f64 / (water + soil) as f64).abs() < 1e-9);
    let own: usize = (0..st.len())
        .map(|i| grid.count[grid.cell_of[i] as usize] as usize)
        .sum();
    assert!((c.own_cell - own as f64 / st.len() as f64).abs() < 1e-9);
}

/// A uniform block of water over a uniform block of soil (both on one lattice), no walls.
fn two_phase_block(p: &Params, n: i32) -> State {
    let dx = p.dx;
    let mut st = lattice(n, dx, KIND_SOIL, p.rho0_s);
    let w = lattice(n, dx, KIND_WATER, p.rho0_w);
    for i in 0..w.len() {
        st.push(w.pos[i], KIND_WATER, p.rho0_w, [0.0; 4]);
    }
    st
}

fn rates_of(st: &mut State, p: &mut Params) -> Rates {
    p.n_particles = st.len() as u32;
    seepsph::solver::eos_all(st, p);
    let mut grid = Grid::default();
    let mut r = Rates::new(st.len());
    CpuSolver::compute_rates(st, &mut grid, p, &mut r);
    r
}

#[test]
fn velocity_gradient_of_a_linear_field_is_exact_inside() {
    let mut p = base_params(1.5);
    let mut st = lattice(30, p.dx, KIND_WATER, p.rho0_w);
    // v = A x with A = [[0.3, -0.2], [0.5, 0.1]]
    for i in 0..st.len() {
        let x = st.pos[i];
        st.vel[i] = Vec2::new(0.3 * x.x - 0.2 * x.y, 0.5 * x.x + 0.1 * x.y);
    }
    // Free water moves with its velocity.
    st.vel_adv = st.vel.clone();
    let r = rates_of(&mut st, &mut p);
    let centre = (15 * 30 + 15) as usize;
    let l = r.grad_v[centre];
    // The lattice moment at h/dx = 1.5 is 0.997 (kernel test): exact to 0.5%.
    for (got, want) in l.iter().zip([0.3, -0.2, 0.5, 0.1]) {
        assert!((got - want).abs() < 5e-3, "grad v = {:?}", l);
    }
    // Continuity (eq. 13): D rho / Dt = -rho div v.
    let div = 0.4;
    assert!(
        (r.drho[centre] + p.rho0_w * div).abs() < 5e-3 * p.rho0_w * div,
        "{}",
        r.drho[centre]
    );
}

#[test]
fn darcy_drag_on_water_and_soil_matches_the_continuum() {
    let mut p = base_params(1.5);
    let mut st = two_phase_block(&p, 24);
    let dv = Vec2::new(0.002, -0.001);
    for i in 0..st.len() {
        if st.kind[i] == KIND_WATER {
            st.vel[i] = dv;
        }
    }
    p.gravity = 0.0;
    let r = rates_of(&mut st, &mut p);
    let n = p.porosity;
    let gamma_w = p.rho0_w * 9.81;
    let k = 5e-4f32;
    let centre = (12 * 24 + 12) as usize;
    let water_centre = centre + 24 * 24;
    // Water: -R/(n rho_w) = -n gamma_w (v_w - v_s) / (k rho_w), the paper's f/rho_w.
    let want_w = -dv * (n * gamma_w / (k * p.rho0_w));
    let got_w = r.acc[water_centre];
    assert!(
        (got_w - want_w).length() < 0.01 * want_w.length(),
        "{got_w} vs {want_w}"
    );
    // Soil: +R/rho_s with R = n^2 gamma_w (v_w - v_s)/k (mixture coupling).
    let want_s = dv * (n * n * gamma_w / (k * p.rho0_s));
    let got_s = r.acc[centre];
    assert!(
        (got_s - want_s).length() < 0.01 * want_s.length(),
        "{got_s} vs {want_s}"
    );
    // Physical momentum is exchanged, not created: water particles stand for n m_w of pore
    // water, so n m_w a_w + m_s a_s sums to zero over the block.
    let total = exchange(&st, &r, &p);
    let scale = (want_s * p.mass_s).length() * st.len() as f32;
    assert!(total.length() < 1e-4 * scale, "net exchange {total}");
}

/// Σ n_a m_w a_a over the water (n_a the porosity each particle sees, its water mass n_a m_w:
/// solver::transport) plus Σ m_s a_s over the soil.
fn exchange(st: &State, r: &Rates, p: &Params) -> Vec2 {
    let mut total = Vec2::ZERO;
    for i in 0..st.len() {
        total += if st.kind[i] == KIND_WATER {
            r.acc[i] * (r.transport[i][0] * p.mass_w)
        } else {
            r.acc[i] * p.mass_s
        };
    }
    total
}

/// Free water over a block of soil: the drag is equal and opposite on the actual masses pair
/// by pair also where the water's porosity passes from n to 1 across the soil's surface, and
/// its drag there follows the soil's cover (`solver::transport::drag_scale`).
#[test]
fn drag_is_equal_and_opposite_across_a_soil_surface() {
    let mut p = base_params(1.5);
    let dx = p.dx;
    let mut st = lattice(24, dx, KIND_SOIL, p.rho0_s);
    for j in 0..32 {
        for i in 0..24 {
            let x = Vec2::new((i as f32 + 0.5) * dx, (j as f32 + 0.5) * dx);
            st.push(x, KIND_WATER, p.rho0_w, [0.0; 4]);
        }
    }
    let dv = Vec2::new(0.0, 0.002);
    for i in 0..st.len() {
        if st.kind[i] == KIND_WATER {
            st.vel[i] = dv;
        }
    }
    p.gravity = 0.0;
    let r = rates_of(&mut st, &mut p);
    let water: Vec<usize> = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER)
        .collect();
    let between = water
        .iter()
        .filter(|&&i| r.transport[i][0] > p.porosity && r.transport[i][0] < 1.0)
        .count();
    assert!(
        between >= 24,
        "only {between} water particles in the surface layer"
    );
    let total = exchange(&st, &r, &p);
    let one = (r.acc[water[12 * 24 + 12]] * (p.porosity * p.mass_w)).length();
    assert!(
        total.length() < 1e-3 * one * water.len() as f32,
        "net exchange {total} (one pore-water particle's drag {one})"
    );
    // Above the soil's reach the water is free: n = 1, no drag.
    let top = water[31 * 24 + 12];
    assert_eq!(r.transport[top], [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(r.acc[top], Vec2::ZERO);
}

/// The water's continuity reads the transport velocity of the evaluation's own positions
/// and velocities (`cpu::pore_transport`), whatever u the state came with: inside a soil
/// block moving at v_s, pore water at v moves with the mixture's flux v_s + n (v - v_s).
#[test]
fn pore_water_moves_with_the_mixture_flux_of_the_evaluation() {
    let mut p = base_params(1.5);
    let mut st = two_phase_block(&p, 24);
    let (v_s, v) = (Vec2::new(0.001, -0.003), Vec2::new(0.004, 0.002));
    for i in 0..st.len() {
        st.vel[i] = if st.kind[i] == KIND_WATER { v } else { v_s };
        // A stale u, as a stage formed it from the transport of the evaluation before.
        st.vel_adv[i] = Vec2::new(-0.5, 0.5);
    }
    p.gravity = 0.0;
    let r = rates_of(&mut st, &mut p);
    let n = p.porosity;
    let want = v_s + (v - v_s) * n;
    let centre = (12 * 24 + 12) as usize + 24 * 24;
    assert_eq!(st.kind[centre], KIND_WATER);
    let got = st.vel_adv[centre];
    assert!(
        (got - want).length() < 1e-4 * want.length(),
        "u {got} vs v_s + n (v - v_s) = {want}"
    );
    assert!((r.transport[centre][0] - n).abs() < 1e-6);
    // The soil moves with its own velocity; its u is not the pass's to change.
    assert_eq!(st.vel_adv[(12 * 24 + 12) as usize], Vec2::new(-0.5, 0.5));
}

/// The hosts skip the water's transport pass exactly where the case has no porous particle
/// (`Params::no_porous`): there every transport is the free one and u = v without it.
#[test]
fn the_transport_pass_runs_where_there_is_soil() {
    for (name, none) in [
        ("hydrostatic", 1),
        ("dam_break", 1),
        ("column_collapse", 0),
        ("quick_condition", 0),
        ("kodaka2001", 0),
    ] {
        let path = common::root().join(format!("cases/{name}.toml"));
        let c = case::load(&path).unwrap();
        let s = sim::setup(&c);
        assert_eq!(s.params.no_porous, none, "{name}");
        assert_eq!(
            seepsph::solver::has_pass(&s.params, "pore_transport"),
            none == 0,
            "{name}"
        );
    }
}

/// `water.delta_form = "renormalised_in_soil"` where the case has no soil is the hydrostatic
/// form itself, without the gradient pass: all its water is free.
#[test]
fn the_renormalised_form_in_the_soil_needs_soil() {
    for (name, soil) in [
        ("hydrostatic", false),
        ("dam_break", false),
        ("kodaka2001", true),
    ] {
        let path = common::root().join(format!("cases/{name}.toml"));
        let mut c = case::load(&path).unwrap();
        c.water.as_mut().unwrap().delta_form = "renormalised_in_soil".into();
        let s = sim::setup(&c);
        let want = if soil {
            seepsph::physics::DELTA_RENORMALISED_IN_SOIL
        } else {
            seepsph::physics::DELTA_HYDROSTATIC
        };
        assert_eq!(s.params.delta_form, want, "{name}");
        assert_eq!(
            seepsph::solver::has_pass(&s.params, "density_gradient"),
            soil,
            "{name}"
        );
    }
}

#[test]
fn pair_forces_conserve_momentum_in_an_isolated_cluster() {
    let mut p = base_params(1.5);
    p.gravity = 0.0;
    let mut rng = Lcg(5);
    for kind in [KIND_WATER, KIND_SOIL] {
        let rho0 = if kind == KIND_WATER {
            p.rho0_w
        } else {
            p.rho0_s
        };
        let mut st = State::default();
        for j in 0..20 {
            for i in 0..20 {
                let jitter = Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * (0.3 * p.dx);
                let x = Vec2::new(0.3 + i as f32 * p.dx, 0.3 + j as f32 * p.dx) + jitter;
                let s: [f32; 4] = [
                    rng.next() * 50.0,
                    -rng.next() * 50.0,
                    rng.next() * 20.0,
                    0.0,
                ];
                st.push(x, kind, rho0 * (1.0 + 0.002 * rng.next()), s);
                let last = st.len() - 1;
                st.vel[last] = Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * 0.1;
            }
        }
        let r = rates_of(&mut st, &mut p);
        let mass = if kind == KIND_WATER {
            p.mass_w
        } else {
            p.mass_s
        };
        let total: Vec2 = r.acc.iter().map(|a| *a * mass).sum();
        let scale: f32 = r.acc.iter().map(|a| a.length() * mass).sum();
        assert!(scale > 0.0);
        assert!(
            total.length() < 1e-4 * scale,
            "kind {kind}: net force {total} of {scale}"
        );
    }
}

#[test]
fn saturated_soil_at_rest_carries_only_its_submerged_weight() {
    // A soil layer under water, initialised geostatic with gamma' = (1 - n)(rho_g - rho_w) g.
    // If the model's buoyancy and drag were inconsistent with that (e.g. the full pore
    // pressure gradient on the skeleton), the layer would start to move.
    let text = r#"
name = "rest"
[tank]
width = 0.2
height = 0.4
[resolution]
dx = 0.01
[water]
regions = [ { x = [0.0, 0.2], y = [0.0, 0.25] } ]
[soil]
density = 1540.0
young_modulus = 1.5e6
poisson_ratio = 0.3
friction_angle = 30.0
porosity = 0.35
permeability = 5e-4
regions = [ { x = [0.0, 0.2], y = [0.0, 0.12] } ]
[run]
t_end = 0.3
"#;
    let c = case::parse(text, "rest").unwrap();
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let mut solver = CpuSolver::new(s.params, s.state);
    while solver.time < 0.3 {
        solver.step(1.0).unwrap();
    }
    let st = solver.state.by_id();
    let gamma_sub = s.derived.submerged_unit_weight as f32;
    let mut max_disp = 0.0f32;
    let (mut sig, mut want) = (0.0f32, 0.0f32);
    for i in 0..st.len() {
        if st.kind[i] == KIND_SOIL {
            max_disp = max_disp.max((st.pos[i] - st.pos0[i]).length());
            let x = st.pos0[i];
            if x.y < 0.06 && x.x > 0.05 && x.x < 0.15 {
                sig += -(st.stress[i][1] - st.pressure[i]);
                want += gamma_sub * (0.12 - x.y);
            }
        }
    }
    assert!(
        max_disp < 0.1 * c.resolution.dx as f32,
        "soil moved {max_disp} m"
    );
    assert!(
        (sig / want - 1.0).abs() < 0.1,
        "sigma'_yy / gamma' depth = {}",
        sig / want
    );
}

#[test]
fn sliding_block_decelerates_by_its_friction() {
    // A dry block sliding at 1 m/s on the floor: Coulomb friction with the plane-strain
    // Drucker-Prager match mu = 3 alpha (~ tan phi_mob) stops it at about mu g.
    let text = r#"
name = "slide"
[tank]
width = 0.5
height = 0.2
[resolution]
dx = 0.004
[soil]
density = 2650.0
young_modulus = 0.84e6
poisson_ratio = 0.3
friction_angle = 19.8
regions = [ { x = [0.05, 0.15], y = [0.0, 0.04] } ]
[run]
t_end = 0.2
"#;
    let c = case::parse(text, "slide").unwrap();
    case::validate(&c).unwrap();
    let s = sim::setup(&c);
    let mu = s.params.mc_alpha3;
    let mut solver = CpuSolver::new(s.params, s.state);
    for i in 0..solver.state.len() {
        if solver.state.kind[i] == KIND_SOIL {
            solver.state.vel[i].x = 1.0;
        }
    }
    let mean_u = |st: &State| {
        let (mut u, mut n) = (0.0, 0);
        for i in 0..st.len() {
            if st.kind[i] == KIND_SOIL {
                u += st.vel[i].x;
                n += 1;
            }
        }
        u / n as f32
    };
    while solver.time < 0.15 {
        solver.step(1.0).unwrap();
    }
    let decel = (1.0 - mean_u(&solver.state)) / solver.time as f32;
    let want = mu * 9.81;
    assert!(
        decel > 0.7 * want && decel < 1.3 * want,
        "deceleration {decel} m/s^2 against mu g = {want}"
    );
}

/// The pore water fills saturated ground: no shipped case leaves a dry seam of soil between
/// water regions (at its own dx and the flagship's presets), and the detector finds the seam
/// under the pile's tip that the flagship had while its water regions stopped at the pile's
/// faces (one column at dx = 1 cm, two at 5 mm, the sand the seepage passes under the tip).
#[test]
fn saturated_ground_has_no_dry_seams() {
    use seepsph::case::geometry::dry_seams;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for entry in std::fs::read_dir(root.join("cases")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let c = case::load_validated(&path).unwrap();
        let st = sim::setup(&c).state;
        let seams = dry_seams(&st, c.resolution.dx);
        assert!(
            seams.is_empty(),
            "{}: dry seam at {:?}",
            path.display(),
            &seams[..seams.len().min(4)]
        );
    }
    let flagship = case::load_validated(&root.join("cases/kodaka2001.toml")).unwrap();
    for dx in [0.02, 0.01, 0.005] {
        let mut c = flagship.clone();
        c.resolution.dx = dx;
        assert!(
            dry_seams(&sim::setup(&c).state, dx).is_empty(),
            "kodaka2001 at dx = {dx}"
        );
        // The water regions as they were: only the free water on either side of the pile,
        // each stopping at its face.
        {
            let pile = c.sheet_pile.as_ref().unwrap();
            let (x0, x1) = (pile.x - 0.5 * pile.thickness, pile.x + 0.5 * pile.thickness);
            let w = c.water.as_mut().unwrap();
            w.regions[0].x[1] = x0;
            w.regions[1].x[0] = x1;
        }
        let seams = dry_seams(&sim::setup(&c).state, dx);
        let pile = c.sheet_pile.as_ref().unwrap();
        let tip = c.soil.as_ref().unwrap().regions[0].y[1] - pile.embedment;
        assert!(
            !seams.is_empty(),
            "the old regions at dx = {dx} have a seam"
        );
        for s in &seams {
            assert!(
                (s.x as f64 - pile.x).abs() < dx && (s.y as f64) < tip,
                "seam site {s:?} is not under the pile's tip (x = {}, y < {tip})",
                pile.x
            );
        }
    }
}

/// The piping diagnostics of series.csv on the flagship's initial state, moved by hand:
/// `mass_under_pile` counts exactly the soil that went from upstream of the pile to
/// downstream of it, `uplift_upstream` is the mean displacement of the upstream prism, and
/// neither is touched by soil that moves on one side only.
#[test]
fn piping_probes_count_the_soil_carried_under_the_pile() {
    use seepsph::physics::{KIND_SEDIMENT, KIND_SOIL};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let c = case::load_validated(&root.join("cases/kodaka2001.toml")).unwrap();
    let s = sim::setup(&c);
    let probes = sim::Probes::new(&c, &s.params);
    let mut st = s.state;
    let r0 = probes.row(&st, 0.0, 0.0, 0);
    assert_eq!(r0.mass_under_pile, 0.0);
    assert_eq!(r0.uplift_upstream, 0.0);
    assert_eq!(r0.uplift, 0.0);
    let [up, down] = probes.pile_faces().unwrap();
    let [ux0, ux1, uy0, uy1] = probes.prism_up.unwrap();
    assert!((ux1 - up).abs() < 1e-12 && (ux1 - ux0 - 0.025).abs() < 1e-9);
    assert!((uy1 - 0.15).abs() < 1e-9 && (uy1 - uy0 - 0.05).abs() < 1e-9);
    let soil: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    // Three upstream grains carried under the tip (one of them eroded), one that moved
    // downstream but stays upstream of the pile, and one downstream grain that moved on.
    let upstream: Vec<usize> = soil
        .iter()
        .copied()
        .filter(|&i| (st.pos[i].x as f64) < up - 0.05)
        .take(4)
        .collect();
    for &i in &upstream[..3] {
        st.pos[i].x = (down + 0.02) as f32;
    }
    st.kind[upstream[1]] = KIND_SEDIMENT;
    st.pos[upstream[3]].x = (up - 0.001) as f32;
    let behind = soil
        .iter()
        .copied()
        .find(|&i| (st.pos[i].x as f64) > down + 0.1)
        .unwrap();
    st.pos[behind].x += 0.05;
    // At dx = 1 cm two columns of sites lie under the 2 cm pile, between its faces: soil from
    // them that comes out behind the pile did not start upstream and does not count; soil
    // from the last column upstream of the face does.
    let started_at = |x: f64| {
        soil.iter()
            .copied()
            .find(|&i| ((st.pos0[i].x as f64) - x).abs() < 1e-6)
            .unwrap()
    };
    let (last_up, under) = (started_at(up - 0.005), started_at(up + 0.005));
    st.pos[last_up].x = (down + 0.001) as f32;
    st.pos[under].x = (down + 0.03) as f32;
    // The upstream prism settles: every particle in it drops by 4 mm.
    let mut n_prism = 0;
    for &i in &soil {
        let o = st.pos0[i];
        let (ox, oy) = (o.x as f64, o.y as f64);
        // As the probe counts: a site centre on an edge (within dx/1000) is out.
        let e = 1e-5;
        if ox > ux0 + e && ox < ux1 - e && oy > uy0 + e && oy < uy1 - e {
            st.pos[i].y -= 0.004;
            n_prism += 1;
        }
    }
    assert_eq!(
        n_prism,
        2 * 5,
        "the 2.5 cm x 5 cm prism holds 2 x 5 sites at dx = 1 cm"
    );
    let r = probes.row(&st, 1.0, 0.0, 1);
    let m = s.params.mass_s as f64;
    assert!(
        (r.mass_under_pile - 4.0 * m).abs() < 1e-9,
        "{}",
        r.mass_under_pile
    );
    assert!(
        (r.uplift_upstream + 0.004).abs() < 1e-6,
        "{}",
        r.uplift_upstream
    );
    assert_eq!(r.uplift, 0.0, "the heave prism did not move");
    // summary.json `piping` from a series: first crossing, largest and final values.
    let mut rows = vec![r0, r];
    rows[1].head_difference = 0.17;
    let mut later = rows[1];
    later.t = 2.0;
    later.mass_under_pile = m;
    rows.push(later);
    let p = sim::piping_summary(&probes, &rows).unwrap();
    assert_eq!(p.first_time_s, Some(1.0));
    assert_eq!(p.first_head_difference_m, Some(0.17));
    assert!((p.max_mass_kg_per_m - 4.0 * m).abs() < 1e-9);
    assert!((p.final_mass_kg_per_m - m).abs() < 1e-9);
    assert!((p.final_uplift_upstream_m + 0.004).abs() < 1e-6);
    // Without a sheet pile there is nothing to pass under.
    let mut flat = c.clone();
    flat.sheet_pile = None;
    flat.inflow = None;
    flat.outflow = None;
    flat.failure = None;
    let fs = sim::setup(&flat);
    let fp = sim::Probes::new(&flat, &fs.params);
    let fr = fp.row(&fs.state, 0.0, 0.0, 0);
    assert!(fr.mass_under_pile.is_nan() && fr.uplift_upstream.is_nan());
    assert!(sim::piping_summary(&fp, &[fr]).is_none());
}

/// `[load]` (case::load): the loaded particles are the soil's top rows (within the kernel's
/// reach 2h of the surface) under the span, found by their initial positions, and carry q
/// times the span's width between them (force per unit depth), the top row the most, each
/// column the same; nothing else.
#[test]
fn a_surface_load_carries_q_over_its_span() {
    use seepsph::physics::{load_acceleration, KIND_SOIL};
    let text = std::fs::read_to_string("cases/consolidation.toml").unwrap();
    let mut c = seepsph::case::parse(&text, "test").unwrap();
    c.load.as_mut().unwrap().x = Some([0.05, 0.15]);
    seepsph::case::validate(&c).unwrap();
    let s = seepsph::sim::setup(&c);
    let (p, st) = (s.params, &s.state);
    let q = c.load.as_ref().unwrap().pressure;
    let top = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_SOIL)
        .map(|i| st.pos[i].y)
        .fold(f32::MIN, f32::max);
    let mut force = 0.0f64;
    let mut by_row = std::collections::BTreeMap::<i32, (f64, usize)>::new();
    for i in 0..st.len() {
        let a = load_acceleration(st.kind[i], st.pos0[i], &p);
        if a > 0.0 {
            assert_eq!(st.kind[i], KIND_SOIL);
            let depth = top - st.pos0[i].y + 0.5 * p.dx;
            assert!(depth < 2.0 * p.h, "a loaded particle {depth} m deep");
            assert!(st.pos0[i].x >= 0.05 && st.pos0[i].x < 0.15);
            force += (a * p.mass_s) as f64;
            let row = by_row.entry((depth / p.dx) as i32).or_default();
            (row.0, row.1) = (row.0 + (a * p.mass_s) as f64, row.1 + 1);
        }
    }
    // The rows' shares fall with depth; every column of the span carries the same.
    let shares: Vec<f64> = by_row.values().map(|&(f, _)| f / (q * 0.1)).collect();
    eprintln!("rows' shares of the load: {shares:?}");
    assert!(
        shares.len() >= 2 && shares.windows(2).all(|w| w[0] > w[1]),
        "{shares:?}"
    );
    let columns: Vec<usize> = by_row.values().map(|&(_, n)| n).collect();
    assert!(columns.iter().all(|&n| n == columns[0]), "{columns:?}");
    // The momentum pass finds the load by the initial positions, not the current ones: the
    // same positions with the loaded rows' pos0 moved up by 3h lose exactly their load.
    let accel = |s: &State| {
        let mut g = Grid::default();
        g.build(&s.pos, &s.kind, &p);
        let mut r = Rates::new(s.len());
        seepsph::cpu::momentum::momentum(s, &s.vel, &g, &p, &mut r);
        r.acc
    };
    let loaded: Vec<usize> = (0..st.len())
        .filter(|&i| load_acceleration(st.kind[i], st.pos0[i], &p) > 0.0)
        .collect();
    let (base, mut relabelled) = (accel(st), st.clone());
    for &i in &loaded {
        relabelled.pos0[i].y += 3.0 * p.h;
    }
    let unloaded = accel(&relabelled);
    for &i in &loaded {
        let want = load_acceleration(st.kind[i], st.pos0[i], &p);
        let got = unloaded[i].y - base[i].y;
        assert!(
            (got - want).abs() <= 1e-5 * want,
            "particle {i}: {got} vs {want}"
        );
    }

    assert!(
        (force / (q * 0.1) - 1.0).abs() < 1e-4,
        "force {force} N/m, q W = {}",
        q * 0.1
    );
}

#[test]
fn a_free_slip_wall_is_the_soil_particles_mirror_image() {
    use seepsph::physics::{
        soil_wall_shear_sign, soil_wall_velocity, KIND_PILE, KIND_WALL, SOIL_WALLS_FREE_SLIP,
    };
    let mut p: Params = bytemuck::Zeroable::zeroed();
    p.tank_w = 1.0;
    let v = Vec2::new(0.3, -0.2);
    // No slip (the default): every wall at rest, shear mirrored as it is.
    assert_eq!(
        soil_wall_velocity(KIND_WALL, Vec2::new(-0.01, 0.5), v, &p),
        Vec2::ZERO
    );
    assert_eq!(soil_wall_shear_sign(KIND_WALL, &p), 1.0);
    p.soil_walls = SOIL_WALLS_FREE_SLIP;
    // The image across the wall: left and right walls keep the vertical part and reverse
    // the horizontal one, the floor the other way round.
    assert_eq!(
        soil_wall_velocity(KIND_WALL, Vec2::new(-0.01, 0.5), v, &p),
        Vec2::new(-0.3, -0.2)
    );
    assert_eq!(
        soil_wall_velocity(KIND_WALL, Vec2::new(1.01, 0.5), v, &p),
        Vec2::new(-0.3, -0.2)
    );
    assert_eq!(
        soil_wall_velocity(KIND_WALL, Vec2::new(0.5, -0.01), v, &p),
        Vec2::new(0.3, 0.2)
    );
    // A corner: the part along the diagonal reversed.
    let c = soil_wall_velocity(KIND_WALL, Vec2::new(-0.01, -0.01), v, &p);
    assert!((c - Vec2::new(0.2, -0.3)).length() < 1e-6, "{c}");
    assert_eq!(soil_wall_shear_sign(KIND_WALL, &p), -1.0);
    // The pile stays a no-slip wall.
    assert_eq!(
        soil_wall_velocity(KIND_PILE, Vec2::new(0.5, 0.5), v, &p),
        Vec2::ZERO
    );
    assert_eq!(soil_wall_shear_sign(KIND_PILE, &p), 1.0);
}

/// `soil.gradient = "corrected"` (physics::kernel::gradient_correction): under a linear
/// velocity field the soil's velocity gradient and density rate are exact at the top row,
/// where the plain kernel sums miss the neighbours above and give about half the normal
/// compression; inside the column both agree with the field.
#[test]
fn the_corrected_soil_gradient_is_exact_at_the_free_surface() {
    use seepsph::physics::{SOIL_GRADIENT_CORRECTED, SOIL_GRADIENT_PLAIN};
    let text = std::fs::read_to_string("cases/consolidation.toml").unwrap();
    let c = seepsph::case::parse(&text, "test").unwrap();
    let s = sim::setup(&c);
    let (mut p, mut st) = (s.params, s.state);
    // The soil's rates do not see the water's delta-SPH form; the hydrostatic one needs no
    // gradient pass before the density pass called alone here.
    p.delta_form = seepsph::physics::DELTA_HYDROSTATIC;
    let rate = -1e-3f32; // v_y = rate (y - y0): uniform vertical compression
    for i in 0..st.len() {
        if st.kind[i] == KIND_SOIL {
            st.vel[i] = Vec2::new(0.0, rate * st.pos[i].y);
            st.vel_adv[i] = st.vel[i];
        }
    }
    let soil: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    let top = soil.iter().map(|&i| st.pos[i].y).fold(f32::MIN, f32::max);
    let (xmin, xmax) = soil.iter().fold((f32::MAX, f32::MIN), |(a, b), &i| {
        (a.min(st.pos[i].x), b.max(st.pos[i].x))
    });
    // Away from the walls and the floor: 4h from each.
    let away = |i: usize| st.pos[i].x > xmin + 4.0 * p.h && st.pos[i].x < xmax - 4.0 * p.h;
    let top_row: Vec<usize> = soil
        .iter()
        .copied()
        .filter(|&i| away(i) && st.pos[i].y > top - 0.5 * p.dx)
        .collect();
    let inside: Vec<usize> = soil
        .iter()
        .copied()
        .filter(|&i| away(i) && st.pos[i].y < top - 4.0 * p.h && st.pos[i].y > 0.5 * top)
        .collect();
    assert!(top_row.len() > 5 && inside.len() > 20);
    let mut g = Grid::default();
    g.build(&st.pos, &st.kind, &p);
    let rates = |p: &Params| {
        let mut r = Rates::new(st.len());
        seepsph::cpu::density::density_strain_rate(&st, &g, p, &mut r);
        r
    };
    // Exact: drho = -rho_kin div v, dv_y/dy = rate.
    let ratio = |r: &Rates, idx: &[usize]| -> (f32, f32) {
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for &i in idx {
            let want = -st.rho_kin[i] * rate;
            for q in [r.drho[i] / want, r.grad_v[i][3] / rate] {
                (lo, hi) = (lo.min(q), hi.max(q));
            }
        }
        (lo, hi)
    };
    p.soil_gradient = SOIL_GRADIENT_CORRECTED;
    let rc = rates(&p);
    p.soil_gradient = SOIL_GRADIENT_PLAIN;
    let rp = rates(&p);
    let (top_c, in_c, top_p, in_p) = (
        ratio(&rc, &top_row),
        ratio(&rc, &inside),
        ratio(&rp, &top_row),
        ratio(&rp, &inside),
    );
    eprintln!("measured / exact: top row corrected {top_c:?}, plain {top_p:?}; inside corrected {in_c:?}, plain {in_p:?}");
    for (what, (lo, hi), tol) in [
        ("top corrected", top_c, 1e-3),
        ("inside corrected", in_c, 1e-3),
        ("inside plain", in_p, 1e-2),
    ] {
        assert!(lo > 1.0 - tol && hi < 1.0 + tol, "{what}: {lo}..{hi}");
    }
    assert!(top_p.1 < 0.7, "plain top row: {top_p:?}");
}

/// The renormalised delta-SPH (`water.delta_form = "renormalised"`, Antuono et al. 2010)
/// diffuses a density field only through its deviation from a linear one: a quadratic field
/// (the shape of a consolidating layer's excess pore pressure) is left alone inside the
/// water, where the hydrostatic form diffuses it by delta h c0 laplacian(rho); a linear
/// field along x is left alone next to the side walls too, where the hydrostatic form's
/// sums miss the neighbours beyond the wall, and the gradient pass gives its slope there.
/// At rest the density rate is the diffusion alone.
#[test]
fn renormalised_delta_sph_leaves_smooth_fields_alone() {
    use seepsph::cpu::density::density_strain_rate;
    use seepsph::cpu::density_gradient::density_gradient;
    use seepsph::physics::{DELTA_HYDROSTATIC, DELTA_RENORMALISED, KIND_WATER};
    let text = std::fs::read_to_string("cases/hydrostatic.toml").unwrap();
    let c = case::parse(&text, "test").unwrap();
    let s = sim::setup(&c);
    let (p, mut st) = (s.params, s.state);
    let water: Vec<usize> = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER)
        .collect();
    let (x0, x1, top) = water
        .iter()
        .fold((f32::MAX, f32::MIN, f32::MIN), |(a, b, t), &i| {
            let x = st.pos[i];
            (a.min(x.x), b.max(x.x), t.max(x.y))
        });
    let (xc, yc) = (0.5 * (x0 + x1), 0.5 * top);
    let hydro = |y: f32| tait_density((p.rho0_w * p.gravity * (top - y)) as f64, &s.params) as f32;
    let rates = |st: &State, p: &Params| {
        let mut g = Grid::default();
        g.build(&st.pos, &st.kind, p);
        let mut r = Rates::new(st.len());
        density_gradient(st, &g, p, &mut r);
        density_strain_rate(st, &g, p, &mut r);
        r
    };
    let worst = |r: &Rates, idx: &[usize]| idx.iter().map(|&i| r.drho[i].abs()).fold(0.0, f32::max);
    let band = |lo: f32, hi: f32| -> Vec<usize> {
        water
            .iter()
            .copied()
            .filter(|&i| {
                let x = st.pos[i];
                let from_wall = (x.x - x0).min(x1 - x.x);
                from_wall >= lo && from_wall < hi && x.y > 4.0 * p.h && x.y < top - 4.0 * p.h
            })
            .collect()
    };
    // Inside: 4h from walls, floor and surface; the wall rows: the two next to a side wall.
    let inside = band(4.0 * p.h, f32::MAX);
    let wall_rows = band(0.0, 1.5 * p.dx);
    assert!(
        inside.len() > 50 && wall_rows.len() > 10,
        "{} {}",
        inside.len(),
        wall_rows.len()
    );
    let mut field = |f: &dyn Fn(Vec2) -> f32| {
        for &i in &water {
            st.rho[i] = hydro(st.pos[i].y) + f(st.pos[i]);
        }
        let (mut ph, mut pr) = (p, p);
        ph.delta_form = DELTA_HYDROSTATIC;
        pr.delta_form = DELTA_RENORMALISED;
        (rates(&st, &ph), rates(&st, &pr))
    };
    let rho0 = p.rho0_w;
    let scale = 1e-3 * rho0 / (yc * yc);
    let (hq, rq) = field(&|x: Vec2| scale * ((x.x - xc).powi(2) + 2.0 * (x.y - yc).powi(2)));
    let (hq_in, rq_in) = (worst(&hq, &inside), worst(&rq, &inside));
    // A linear field along x: its slope from the gradient pass, inside and at the walls.
    let slope = 1e-3 * rho0 / (x1 - x0);
    let (hl, rl) = field(&|x: Vec2| slope * (x.x - xc));
    let (hl_w, rl_w) = (worst(&hl, &wall_rows), worst(&rl, &wall_rows));
    let slope_err = inside
        .iter()
        .chain(&wall_rows)
        .map(|&i| (rl.grad_rho[i].x / slope - 1.0).abs())
        .fold(0.0, f32::max);
    eprintln!(
        "quadratic inside: hydrostatic {hq_in:.3e}, renormalised {rq_in:.3e} kg/m3/s; \
         linear in x at the wall rows: {hl_w:.3e}, {rl_w:.3e}; its slope within {slope_err:.2e}"
    );
    // The hydrostatic form's inside value is delta h c0 laplacian(rho) within the kernel's
    // second moment: 6 scale delta h c0 to a factor of two.
    let expect = 6.0 * scale * p.delta_w * p.h * p.c_w;
    assert!(
        hq_in > 0.5 * expect && hq_in < 2.0 * expect,
        "{hq_in} vs {expect}"
    );
    assert!(rq_in < 0.02 * hq_in, "quadratic inside: {rq_in} vs {hq_in}");
    assert!(
        hl_w > 0.1 * expect,
        "the hydrostatic form at the walls: {hl_w}"
    );
    assert!(rl_w < 0.02 * hl_w, "linear at the walls: {rl_w} vs {hl_w}");
    assert!(slope_err < 1e-2, "d rho/dx: {slope_err}");
}

#[test]
fn split_columns_span_the_support_and_the_grid_the_tank() {
    // At every dx the CELL_SPLIT columns either side of a particle's own reach at least one
    // support as f32 rounds the cell width, and the split grid is as wide as the unsplit
    // one (support-wide columns) would be.
    for dx in [0.001, 0.00154, 0.0025, 0.003, 0.005, 0.0071, 0.01, 0.013] {
        let c = common::kodaka(dx);
        let g = GridSpec::for_case(&c);
        let p = Params::from_case(&c, g, 0);
        assert!(
            p.cell_width as f64 * CELL_SPLIT as f64 >= p.support as f64,
            "dx {dx}"
        );
        assert!(
            p.cell_width < p.cell_height && p.cell_height == p.support,
            "dx {dx}"
        );
        assert_eq!(g.nx % CELL_SPLIT as u32, 0, "dx {dx}");
        let width = g.nx as f64 * p.cell_width as f64;
        let unsplit = (g.nx / CELL_SPLIT as u32) as f64 * p.cell_height as f64;
        assert!(
            (width - unsplit).abs() < 1e-5 * unsplit,
            "dx {dx}: {width} {unsplit}"
        );
        assert!(width >= c.tank.width, "dx {dx}");
    }
}
