//! The derived fields a VTU carries for ParaView (docs/paraview.md): porosity, displacement,
//! the pore pressure and effective stress at the soil, hydraulic head and gradient, and the
//! accumulated shear strain. Computed from a state on the CPU when a file is written, so
//! both backends write the same fields; none of them feeds back into the solver.

use crate::physics::{is_porous, is_soil_phase, KIND_GRID, KIND_WATER};
use crate::state::State;
use glam::Vec2;
use rayon::prelude::*;

/// The case's constants the fields need, stored in the VTU's FieldData too; NaN where the
/// case has no such thing (no water: no head; no soil: no porosity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldConsts {
    /// Smoothing length h [m]: the interpolations reach 2h.
    pub h: f64,
    /// Water density [kg/m^3] and gravity [m/s^2], for the head y + p / (rho_w g).
    pub water_density: f64,
    pub gravity: f64,
    /// The soil's porosity n0 at its density of zero effective stress `soil_density`
    /// [kg/m^3] (`physics::skeleton_porosity`).
    pub porosity: f64,
    pub soil_density: f64,
}

impl FieldConsts {
    /// No constants: the fields that need them are written as NaN.
    pub fn unknown() -> FieldConsts {
        FieldConsts {
            h: f64::NAN,
            water_density: f64::NAN,
            gravity: f64::NAN,
            porosity: f64::NAN,
            soil_density: f64::NAN,
        }
    }

    pub fn for_case(case: &crate::case::CaseFile, h: f64) -> FieldConsts {
        FieldConsts {
            h,
            water_density: case.water.as_ref().map_or(f64::NAN, |w| w.density),
            gravity: case.gravity,
            porosity: case.soil.as_ref().map_or(f64::NAN, |s| s.porosity),
            soil_density: case.soil.as_ref().map_or(f64::NAN, |s| s.density),
        }
    }
}

/// The derived point arrays, one value (or vector) per particle of the state given.
pub struct Fields {
    pub porosity: Vec<f32>,
    /// The pores' volume fraction a water particle sees (1 in free water).
    pub water_porosity: Vec<f32>,
    pub displacement: Vec<Vec2>,
    pub pore_pressure: Vec<f32>,
    /// Effective stress (tension positive) in VTK's symmetric order xx, yy, zz, xy, yz, xz.
    pub effective_stress: Vec<[f32; 6]>,
    /// Mean effective stress p' = -tr(sigma')/3 (compression positive).
    pub mean_effective_stress: Vec<f32>,
    pub hydraulic_head: Vec<f32>,
    pub hydraulic_gradient: Vec<Vec2>,
    pub shear_strain: Vec<f32>,
}

impl FieldConsts {
    /// `physics::skeleton_porosity` from the constants (no `Params` in an output file).
    fn skeleton_porosity(&self, rho_kin: f32) -> f32 {
        let n0 = self.porosity as f32;
        (1.0 - (1.0 - n0) * (rho_kin / self.soil_density as f32))
            .clamp(crate::physics::POROSITY_MIN, 1.0)
    }
}

/// Every derived field of `st`.
pub fn fields(st: &State, dx: f64, c: &FieldConsts) -> Fields {
    let n = st.len();
    let nan = f32::NAN;
    let water = KindGrid::new(st, 2.0 * c.h as f32, |k| k == KIND_WATER);
    let soil = KindGrid::new(st, 2.0 * c.h as f32, is_porous);
    let porosity: Vec<f32> = (0..n)
        .map(|i| {
            if is_porous(st.kind[i]) {
                c.skeleton_porosity(st.rho_kin[i])
            } else {
                nan
            }
        })
        .collect();
    let water_porosity = (0..n)
        .into_par_iter()
        .map(|i| match st.kind[i] {
            KIND_WATER if c.porosity.is_finite() => {
                water_porosity_at(st, i, &water, &soil, &porosity, c)
            }
            _ => nan,
        })
        .collect();
    let displacement = (0..n).map(|i| st.pos[i] - st.pos0[i]).collect();
    let (mut effective_stress, mut mean_effective_stress) = (vec![[nan; 6]; n], vec![nan; n]);
    for i in (0..n).filter(|&i| is_soil_phase(st.kind[i])) {
        // The soil's stress is its effective stress (the pore water is a phase of its own):
        // the deviatoric part plus the Hooke pressure (eq. 19), sigma' = s - P I.
        let (s, p) = (st.stress[i], st.pressure[i]);
        effective_stress[i] = [s[0] - p, s[1] - p, s[3] - p, s[2], 0.0, 0.0];
        mean_effective_stress[i] = p - (s[0] + s[1] + s[3]) / 3.0;
    }
    let pore_pressure: Vec<f32> = (0..n)
        .into_par_iter()
        .map(|i| match st.kind[i] {
            KIND_WATER => st.pressure[i],
            k if is_soil_phase(k) || k == KIND_GRID => water.shepard(st, i, c.h as f32),
            _ => nan,
        })
        .collect();
    let rg = (c.water_density * c.gravity) as f32;
    let hydraulic_head: Vec<f32> = (0..n)
        .map(|i| st.pos[i].y + pore_pressure[i] / rg)
        .collect();
    let hydraulic_gradient = (0..n)
        .into_par_iter()
        .map(|i| {
            if pore_pressure[i].is_finite() {
                water.gradient(st, i, &hydraulic_head, c.h as f32)
            } else {
                Vec2::NAN
            }
        })
        .collect();
    Fields {
        porosity,
        water_porosity,
        displacement,
        pore_pressure,
        effective_stress,
        mean_effective_stress,
        hydraulic_head,
        hydraulic_gradient,
        shear_strain: crate::render::fields::shear_strain(st, dx),
    }
}

/// The porosity the water particle i sees (`solver::transport`): the share of its water's
/// support that the soil covers, c = Σ_soil dx² W / Σ_water V W with V = m/ρ = dx² ρw/ρ (the
/// kernel's factor cancels), n = 1 - (1 - n̄) min(c / FULL_COVER, 1), n̄ the soil's
/// porosity there (the Shepard mean of its solids' fraction).
fn water_porosity_at(
    st: &State,
    i: usize,
    water: &KindGrid,
    soil: &KindGrid,
    porosity: &[f32],
    c: &FieldConsts,
) -> f32 {
    let (h, rho_w) = (c.h as f32, c.water_density as f32);
    let sw: f32 = water
        .near(st, i, h)
        .map(|(j, w)| w * rho_w / st.rho[j])
        .sum();
    let (mut ss, mut solid) = (0.0f32, 0.0f32);
    for (j, w) in soil.near(st, i, h) {
        ss += w;
        solid += w * (1.0 - porosity[j]);
    }
    use crate::solver::transport::{porosity_of_cover, FULL_COVER};
    if ss <= 0.0 {
        return 1.0;
    }
    porosity_of_cover((ss / (sw * FULL_COVER)).min(1.0), 1.0 - solid / ss)
}

/// The particles of some kinds (water; or the porous soil) in cells of the kernel's support
/// 2h, for the interpolations.
struct KindGrid {
    cell: f32,
    cells: std::collections::HashMap<(i32, i32), Vec<usize>>,
}

impl KindGrid {
    fn new(st: &State, cell: f32, of: impl Fn(u32) -> bool) -> KindGrid {
        let mut cells: std::collections::HashMap<(i32, i32), Vec<usize>> = Default::default();
        if cell.is_finite() && cell > 0.0 {
            for i in (0..st.len()).filter(|&i| of(st.kind[i])) {
                cells.entry(key(st.pos[i], cell)).or_default().push(i);
            }
        }
        KindGrid { cell, cells }
    }

    /// The water neighbours j of particle i within 2h, with their Wendland weight: the shape
    /// of `physics::kernel::wendland_w` (eq. 5) without its factor alpha_d, which cancels in
    /// the Shepard average and the least-squares fit (and needs the solver's `Params`, which
    /// an output file does not have).
    fn near<'a>(
        &'a self,
        st: &'a State,
        i: usize,
        h: f32,
    ) -> impl Iterator<Item = (usize, f32)> + 'a {
        let (cx, cy) = key(st.pos[i], self.cell);
        let pi = st.pos[i];
        let pos = &st.pos;
        (cx - 1..=cx + 1)
            .flat_map(move |x| (cy - 1..=cy + 1).map(move |y| (x, y)))
            .filter_map(|k| self.cells.get(&k))
            .flatten()
            .filter_map(move |&j| {
                let q = (pos[j] - pi).length() / h;
                (q < 2.0).then(|| {
                    let t = 1.0 - 0.5 * q;
                    (j, t * t * t * t * (2.0 * q + 1.0))
                })
            })
    }

    /// The pore pressure at particle i: the Shepard average of the water pressure around it
    /// (NaN without water within 2h: dry soil).
    fn shepard(&self, st: &State, i: usize, h: f32) -> f32 {
        let (mut sw, mut swp) = (0.0f64, 0.0f64);
        for (j, w) in self.near(st, i, h) {
            // Weights by volume m/rho: every water particle has the same mass.
            let w = w as f64 / st.rho[j] as f64;
            sw += w;
            swp += w * st.pressure[j] as f64;
        }
        if sw > 0.0 {
            (swp / sw) as f32
        } else {
            f32::NAN
        }
    }

    /// The hydraulic gradient -grad H at particle i: the weighted least-squares plane
    /// H ~ a + g . (x - x_i) through the heads of the water within 2h (as `validate quick`
    /// fits the head); NaN with fewer than three water neighbours or when they lie on a line.
    fn gradient(&self, st: &State, i: usize, head: &[f32], h: f32) -> Vec2 {
        // Normal equations of (a, gx, gy): sums of w [1, x, y]^T [1, x, y] and w H [1, x, y].
        let (mut m, mut r, mut count) = ([0.0f64; 6], [0.0f64; 3], 0);
        for (j, w) in self.near(st, i, h) {
            let d = st.pos[j] - st.pos[i];
            let (w, x, y, hj) = (w as f64, d.x as f64, d.y as f64, head[j] as f64);
            m[0] += w;
            m[1] += w * x;
            m[2] += w * y;
            m[3] += w * x * x;
            m[4] += w * x * y;
            m[5] += w * y * y;
            r[0] += w * hj;
            r[1] += w * hj * x;
            r[2] += w * hj * y;
            count += 1;
        }
        if count < 3 {
            return Vec2::NAN;
        }
        let a = [[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]];
        match solve3(a, r) {
            Some(s) if s[1].is_finite() && s[2].is_finite() => {
                Vec2::new(-s[1] as f32, -s[2] as f32)
            }
            _ => Vec2::NAN,
        }
    }
}

fn key(p: Vec2, cell: f32) -> (i32, i32) {
    ((p.x / cell).floor() as i32, (p.y / cell).floor() as i32)
}

/// Solve a 3 x 3 system by Cramer's rule; None when it is (nearly) singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a[0][0] * a[1][1] * a[2][2];
    if d.is_nan() || d.abs() <= 1e-9 * scale.abs() {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for row in 0..3 {
            m[row][k] = b[row];
        }
        *xk = det(m) / d;
    }
    Some(x)
}
