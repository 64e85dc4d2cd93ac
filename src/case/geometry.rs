//! Geometry -> particles. Water and soil fill their regions on a square lattice at cell
//! centres ((i + 1/2) dx, (j + 1/2) dx); where they overlap the soil is saturated: a water
//! particle and a soil particle share the site, as in the paper's superposed two-phase model.
//! Walls are `boundary_layers` rows of fixed particles behind each side and the floor, every
//! other row shifted by dx/2 (the staggered layout of the paper's fig. 2). The sheet pile is
//! whole staggered columns on the lattice (`simulated_pile`). Initial densities follow
//! hydrostatic water and geostatic (K0 = 1 - sin phi) soil so that a case starts close to rest
//! (`seepage::initial_pore_water` then puts a pile problem's pore water in steady seepage).
//! Fully deterministic.

use super::{CaseFile, Region};
use crate::physics::{
    tait_density, Params, KIND_GRID, KIND_IDLE, KIND_PILE, KIND_SOIL, KIND_WALL, KIND_WATER,
};
use crate::state::State;
use glam::Vec2;

fn inside(r: &Region, x: f64, y: f64) -> bool {
    x >= r.x[0] && x < r.x[1] && y >= r.y[0] && y < r.y[1]
}

/// The sheet pile as the lattice represents it: `columns` whole particle columns, each dx
/// wide and on the fluid's lattice sites, so the gap it leaves in the soil is `thickness` =
/// columns dx (round(t/dx), within dx/2 of the stated t); its tip on the lattice row edge
/// nearest the stated tip, so no row under it is dropped and no pocket is left. The centre
/// moves by at most dx/2 to put the columns on sites (odd columns: a site centre, even: a site
/// edge). `check` and summary.json report this geometry; Terzaghi's head is computed for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulatedPile {
    pub x: f64,
    pub thickness: f64,
    pub columns: usize,
    /// The soil surface at the pile: the top edge of the highest soil site [m].
    pub surface: f64,
    pub tip: f64,
    pub top: f64,
    /// surface - tip [m].
    pub embedment: f64,
}

/// `SimulatedPile` of a case with a pile in soil.
pub fn simulated_pile(case: &CaseFile) -> Option<SimulatedPile> {
    let p = case.sheet_pile.as_ref()?;
    let stated_surface = case.soil_surface_at(p.x)?;
    let dx = case.resolution.dx;
    let columns = pile_columns(p.thickness, dx);
    // Counted in whole half-sites and rows, so that the lengths are n dx, not differences.
    let half_sites = if columns % 2 == 1 {
        2.0 * (p.x / dx - 0.5).round() + 1.0
    } else {
        2.0 * (p.x / dx).round()
    };
    // Soil sites have centres (j + 1/2) dx < the region's top.
    let surface_rows = (stated_surface / dx - 0.5).ceil();
    let tip_rows = ((stated_surface - p.embedment) / dx).round();
    Some(SimulatedPile {
        x: half_sites * 0.5 * dx,
        thickness: columns as f64 * dx,
        columns,
        surface: surface_rows * dx,
        tip: tip_rows * dx,
        top: p.top,
        embedment: (surface_rows - tip_rows) * dx,
    })
}

/// The simulated pile's solid rectangle (x0, x1, y_bottom, y_top), if any.
pub fn pile_rect(case: &CaseFile) -> Option<[f64; 4]> {
    let s = simulated_pile(case)?;
    Some([
        s.x - 0.5 * s.thickness,
        s.x + 0.5 * s.thickness,
        s.tip,
        s.top,
    ])
}

/// The pile's rectangle as the case states it.
fn stated_pile_rect(case: &CaseFile) -> Option<[f64; 4]> {
    let p = case.sheet_pile.as_ref()?;
    let surface = case.soil_surface_at(p.x)?;
    Some([
        p.x - 0.5 * p.thickness,
        p.x + 0.5 * p.thickness,
        surface - p.embedment,
        p.top,
    ])
}

/// A region's edges that lie on the stated pile's faces or tip follow the pile as
/// simulated, so that moving the pile by up to dx/2 leaves no empty column beside it and no
/// empty row under it (the water beside the pile, the pore water under its tip).
fn follow_pile(r: &Region, stated: Option<[f64; 4]>, sim: Option<[f64; 4]>) -> Region {
    let mut r = *r;
    if let (Some(a), Some(b)) = (stated, sim) {
        let on = |u: f64, v: f64| (u - v).abs() < 1e-9;
        for e in r.x.iter_mut() {
            if on(*e, a[0]) {
                *e = b[0];
            } else if on(*e, a[1]) {
                *e = b[1];
            }
        }
        if on(r.y[1], a[2]) && r.x[0] >= b[0] - 1e-9 && r.x[1] <= b[1] + 1e-9 {
            r.y[1] = b[2];
        }
    }
    r
}

/// Free-surface level of the water region holding (x, y), if any.
fn water_level(case: &CaseFile, x: f64, y: f64) -> Option<f64> {
    let w = case.water.as_ref()?;
    w.regions.iter().find(|r| inside(r, x, y)).map(|r| r.y[1])
}

fn in_soil(case: &CaseFile, x: f64, y: f64) -> bool {
    case.soil
        .as_ref()
        .map(|s| s.regions.iter().any(|r| inside(r, x, y)))
        .unwrap_or(false)
}

/// Hydrostatic pore/free-water pressure at (x, y) [Pa].
pub fn hydrostatic_pressure(case: &CaseFile, x: f64, y: f64) -> f64 {
    let rho_w = case.water.as_ref().map(|w| w.density).unwrap_or(0.0);
    water_level(case, x, y)
        .map(|lvl| rho_w * case.gravity * (lvl - y).max(0.0))
        .unwrap_or(0.0)
}

/// Vertical effective stress at (x, y) from the soil above it [Pa, compression positive]:
/// the dry weight above the water table, the submerged weight below it.
pub fn vertical_effective_stress(case: &CaseFile, x: f64, y: f64, p: &Params) -> f64 {
    let Some(s) = case.soil.as_ref() else {
        return 0.0;
    };
    let g = case.gravity;
    let dry = s.density * g;
    let submerged = dry - p.buoyancy_fraction as f64 * p.rho0_w as f64 * g;
    let step = case.resolution.dx / 8.0;
    let mut sv = 0.0;
    let mut yy = y + 0.5 * step;
    while in_soil(case, x, yy) {
        let wet = water_level(case, x, yy).is_some();
        sv += if wet { submerged } else { dry } * step;
        yy += step;
    }
    sv
}

/// Geostatic soil state at (x, y): (mean pressure P, deviatoric stress) with K0 = 1 - sin phi.
fn geostatic(case: &CaseFile, x: f64, y: f64, p: &Params) -> (f64, [f32; 4]) {
    let Some(s) = case.soil.as_ref() else {
        return (0.0, [0.0; 4]);
    };
    let sv = vertical_effective_stress(case, x, y, p);
    let k0 = 1.0 - s.friction_angle.to_radians().sin();
    let sh = k0 * sv;
    let mean = (sv + 2.0 * sh) / 3.0;
    // sigma = -P I + S (tension positive): syy = -sv, sxx = szz = -sh.
    let sxx = (-sh + mean) as f32;
    let syy = (-sv + mean) as f32;
    (mean, [sxx, syy, 0.0, sxx])
}

fn soil_density_for(mean: f64, p: &Params) -> f32 {
    if p.bulk_k > 0.0 {
        (p.rho0_s as f64 * (1.0 + mean / p.bulk_k as f64)) as f32
    } else {
        p.rho0_s
    }
}

/// Number of particle columns of a pile: its thickness in dx, rounded. The case validation
/// refuses fewer than `MIN_PILE_COLUMNS`.
pub fn pile_columns(thickness: f64, dx: f64) -> usize {
    (thickness / dx).round() as usize
}

/// The fewest particle columns a pile may have. Measured at dx = 1 cm on a 1 cm pile
/// (2026-12-18): one column of fixed particles lets water through under 25 cm of head
/// difference, and drawn denser (two sub-columns dx/2 apart) it holds the water but drives a
/// 3-5 cm/s circulation beside it; two columns hold both still (the tests
/// `pile_geometry::the_pile_does_not_leak` and `runs::thin_pile_holds_two_levels_without_circulation`,
/// run on one-column scratch builds, not kept). A pile thinner than the kernel support (3 dx)
/// leaves each side's kernel short of wall, which one column cannot make up for.
pub const MIN_PILE_COLUMNS: usize = 2;

/// Build all particles of a case. `p` must come from the same case (densities, EOS).
pub fn build_particles(case: &CaseFile, p: &Params) -> State {
    let mut st = State::default();
    let dx = case.resolution.dx;
    let pile = pile_rect(case);
    let stated = stated_pile_rect(case);
    // Fluid sites within the pile's columns, from its tip up, are left out.
    let in_pile = |x: f64, y: f64| -> bool {
        match pile {
            Some([x0, x1, yb, yt]) => x > x0 && x < x1 && y > yb && y < yt + 0.5 * dx,
            _ => false,
        }
    };
    let lattice = |r: &Region, f: &mut dyn FnMut(f64, f64)| {
        let r = &follow_pile(r, stated, pile);
        let i0 = (r.x[0] / dx).floor() as i64;
        let i1 = (r.x[1] / dx).ceil() as i64;
        let j0 = (r.y[0] / dx).floor() as i64;
        let j1 = (r.y[1] / dx).ceil() as i64;
        for j in j0..j1 {
            for i in i0..i1 {
                let x = (i as f64 + 0.5) * dx;
                let y = (j as f64 + 0.5) * dx;
                if inside(r, x, y) && !in_pile(x, y) {
                    f(x, y);
                }
            }
        }
    };
    if let Some(s) = &case.soil {
        for r in &s.regions {
            lattice(r, &mut |x, y| {
                let (mean, dev) = geostatic(case, x, y, p);
                let rho = soil_density_for(mean, p);
                let kind = if r.held { KIND_GRID } else { KIND_SOIL };
                st.push(Vec2::new(x as f32, y as f32), kind, rho, dev);
                // The case's porosity is that of the soil as placed: the kinematic density
                // starts at rho0_s whatever the geostatic compression, so that it measures
                // the skeleton's volume change from here (`physics::skeleton_porosity`).
                *st.rho_kin.last_mut().unwrap() = p.rho0_s;
            });
        }
    }
    if let Some(w) = &case.water {
        for r in &w.regions {
            lattice(r, &mut |x, y| {
                let pr = hydrostatic_pressure(case, x, y);
                let rho = tait_density(pr, p) as f32;
                st.push(Vec2::new(x as f32, y as f32), KIND_WATER, rho, [0.0; 4]);
            });
        }
    }
    let (w, hgt) = (case.tank.width, case.tank.height);
    let layers = case.resolution.boundary_layers as i64;
    // Walls carry no state of their own (they mirror the particle they meet).
    let push_wall = |st: &mut State, x: f64, y: f64| {
        st.push(Vec2::new(x as f32, y as f32), KIND_WALL, p.rho0_w, [0.0; 4]);
    };
    // Floor: rows spanning the side walls too, so the corners are closed.
    for k in 0..layers {
        let y = -(k as f64 + 0.5) * dx;
        let shift = 0.5 * (k % 2) as f64 * dx;
        let mut x = -(layers as f64 - 0.5) * dx + shift;
        while x <= w + (layers as f64 - 0.5) * dx + 1e-9 {
            push_wall(&mut st, x, y);
            x += dx;
        }
    }
    // Side walls up to the tank height.
    for k in 0..layers {
        let shift = 0.5 * (k % 2) as f64 * dx;
        for side in [-(k as f64 + 0.5) * dx, w + (k as f64 + 0.5) * dx] {
            let mut y = 0.5 * dx + shift;
            while y <= hgt + 1e-9 {
                push_wall(&mut st, side, y);
                y += dx;
            }
        }
    }
    if let Some(sp) = simulated_pile(case) {
        // Columns on the lattice sites, from the tip up, every other one shifted by dx/2 in
        // y: each particle stands for dx^2 like the wall layers, and nothing leaks through.
        let n = sp.columns;
        for c in 0..n {
            let x = sp.x + (c as f64 - 0.5 * (n - 1) as f64) * dx;
            let mut y = sp.tip + 0.5 * dx + 0.5 * (c % 2) as f64 * dx;
            while y <= sp.top + 1e-9 {
                st.push(Vec2::new(x as f32, y as f32), KIND_PILE, p.rho0_w, [0.0; 4]);
                y += dx;
            }
        }
    }
    // Pressures from the densities (eqs. 16, 19).
    crate::solver::eos_all(&mut st, p);
    // The inflow's spare particles come last, idle, so that they are taken in index order
    // (cpu::inflow) and reordering leaves them in place.
    if let Some(f) = case.inflow_spec() {
        let parked = Vec2::new((f.x0 + 0.5 * dx) as f32, hgt as f32);
        for _ in 0..f.capacity {
            st.push(parked, KIND_IDLE, p.rho0_w, [0.0; 4]);
        }
    }
    st
}

/// Soil sites without pore water that have pore water on both sides in the same row: a gap
/// between two water regions that the soil spans, e.g. under a sheet pile's tip when the
/// water regions stop at the pile's faces. Such a seam is dry soil inside saturated ground,
/// on the very path the seepage takes; `sim::setup` warns about it (so `check`, `run`,
/// `validate` and `bench` do). Returns the sites.
pub fn dry_seams(st: &State, dx: f64) -> Vec<Vec2> {
    use std::collections::HashSet;
    let site = |v: Vec2| -> (i64, i64) {
        (
            (v.x as f64 / dx - 0.5).round() as i64,
            (v.y as f64 / dx - 0.5).round() as i64,
        )
    };
    let water: HashSet<(i64, i64)> = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER)
        .map(|i| site(st.pos[i]))
        .collect();
    (0..st.len())
        .filter(|&i| st.kind[i] == KIND_SOIL || st.kind[i] == KIND_GRID)
        .filter(|&i| {
            let (a, b) = site(st.pos[i]);
            !water.contains(&(a, b))
                && (1..=3).any(|k| water.contains(&(a - k, b)))
                && (1..=3).any(|k| water.contains(&(a + k, b)))
        })
        .map(|i| st.pos[i])
        .collect()
}
