//! The steady seepage under a sheet pile and the classical heave answers for a case's own
//! geometry: Laplace's equation for the head in the soil rectangle by finite differences (the
//! pile an impermeable cut of its thickness and embedment), Terzaghi's prism head (FS = 1),
//! the exit gradient next to the pile, and the deep-layer solution that checks the solver.
//! Used by `check` and `run` (the answer printed, summary.json `sheet_pile`) and by the
//! `sheet_pile` validation case.

use crate::case::CaseFile;
use crate::case::Derived;

/// The soil rectangle with a pile, for the seepage solution (heads relative to Δh = 1).
#[derive(Debug, Clone, Copy)]
pub struct Seepage {
    pub width: f64,
    pub depth: f64,
    /// Pile centre, thickness and embedment below the surface.
    pub pile_x: f64,
    pub pile_t: f64,
    pub pile_d: f64,
    /// Grid cell size.
    pub cell: f64,
}

/// The head field on the cell-centred grid: `h[j * nx + i]`, j = 0 at the base; NaN in the pile.
pub struct HeadField {
    pub nx: usize,
    pub ny: usize,
    pub cell: f64,
    pub h: Vec<f64>,
    pub iterations: usize,
}

impl HeadField {
    /// Head at (x, y) (y from the base), bilinear between cell centres.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let fx = (x / self.cell - 0.5).clamp(0.0, (self.nx - 1) as f64);
        let fy = (y / self.cell - 0.5).clamp(0.0, (self.ny - 1) as f64);
        let (i0, j0) = (fx.floor() as usize, fy.floor() as usize);
        let (i1, j1) = ((i0 + 1).min(self.nx - 1), (j0 + 1).min(self.ny - 1));
        let (ax, ay) = (fx - i0 as f64, fy - j0 as f64);
        let v = |i: usize, j: usize| self.h[j * self.nx + i];
        let (a, b, c, d) = (v(i0, j0), v(i1, j0), v(i0, j1), v(i1, j1));
        // Skip pile cells (NaN) by weighting only the finite corners.
        let mut s = 0.0;
        let mut w = 0.0;
        for (val, wt) in [
            (a, (1.0 - ax) * (1.0 - ay)),
            (b, ax * (1.0 - ay)),
            (c, (1.0 - ax) * ay),
            (d, ax * ay),
        ] {
            if val.is_finite() && wt > 0.0 {
                s += val * wt;
                w += wt;
            }
        }
        if w > 0.0 {
            s / w
        } else {
            f64::NAN
        }
    }
}

impl Seepage {
    /// The soil rectangle of a case with its pile as simulated, on the lattice's soil surface.
    pub fn for_pile(
        case: &CaseFile,
        sp: &crate::case::geometry::SimulatedPile,
        cell: f64,
    ) -> Seepage {
        Seepage {
            width: case.tank.width,
            depth: sp.surface,
            pile_x: sp.x,
            pile_t: sp.thickness,
            pile_d: sp.embedment,
            cell,
        }
    }

    /// Solve ∇²h = 0 with h = 1 on the upstream surface, 0 downstream (SOR, to a change below
    /// `tol` per sweep).
    pub fn solve(&self, tol: f64) -> HeadField {
        let nx = (self.width / self.cell).round() as usize;
        let ny = (self.depth / self.cell).round() as usize;
        let cell = self.width / nx as f64;
        let xl = self.pile_x - 0.5 * self.pile_t;
        let xr = self.pile_x + 0.5 * self.pile_t;
        let y_tip = self.depth - self.pile_d;
        // The pile's columns: its faces rounded to cell edges, at least one column (a pile
        // thinner than a cell would otherwise vanish from the grid).
        let i_lo = (xl / cell).round() as usize;
        let i_hi = ((xr / cell).round() as usize).max(i_lo + 1);
        let solid: Vec<bool> = (0..nx * ny)
            .map(|k| {
                let (i, j) = (k % nx, k / nx);
                let y = (j as f64 + 0.5) * cell;
                i >= i_lo && i < i_hi && y > y_tip
            })
            .collect();
        // Surface head of the top face of column i (None on the pile's columns).
        let surface: Vec<Option<f64>> = (0..nx)
            .map(|i| {
                if i < i_lo {
                    Some(1.0)
                } else if i >= i_hi {
                    Some(0.0)
                } else {
                    None
                }
            })
            .collect();
        let mut h: Vec<f64> = (0..nx * ny)
            .map(|k| {
                let x = ((k % nx) as f64 + 0.5) * cell;
                if x < self.pile_x {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        // Optimal SOR factor for the larger dimension.
        let n = nx.max(ny) as f64;
        let omega = 2.0 / (1.0 + (std::f64::consts::PI / n).sin());
        let mut it = 0;
        loop {
            it += 1;
            let mut change: f64 = 0.0;
            for j in 0..ny {
                for (i, top) in surface.iter().enumerate() {
                    let k = j * nx + i;
                    if solid[k] {
                        continue;
                    }
                    let (mut s, mut w) = (0.0, 0.0);
                    let mut nb = |kk: usize| {
                        if !solid[kk] {
                            s += h[kk];
                            w += 1.0;
                        }
                    };
                    if i > 0 {
                        nb(k - 1);
                    }
                    if i + 1 < nx {
                        nb(k + 1);
                    }
                    if j > 0 {
                        nb(k - nx);
                    }
                    if j + 1 < ny {
                        nb(k + nx);
                    } else if let Some(hs) = *top {
                        // Dirichlet on the top face, half a cell away.
                        s += 2.0 * hs;
                        w += 2.0;
                    }
                    if w == 0.0 {
                        continue;
                    }
                    let new = s / w;
                    let d = omega * (new - h[k]);
                    h[k] += d;
                    change = change.max(d.abs());
                }
            }
            if change < tol || it > 200_000 {
                break;
            }
        }
        for k in 0..nx * ny {
            if solid[k] {
                h[k] = f64::NAN;
            }
        }
        HeadField {
            nx,
            ny,
            cell,
            h,
            iterations: it,
        }
    }

    /// Mean head over the prism base (depth D, from the pile's downstream face over D/2).
    pub fn prism_base_mean(&self, f: &HeadField) -> f64 {
        let x0 = self.pile_x + 0.5 * self.pile_t;
        let y = self.depth - self.pile_d;
        let n = 200;
        (0..n)
            .map(|k| f.at(x0 + (k as f64 + 0.5) / n as f64 * 0.5 * self.pile_d, y))
            .sum::<f64>()
            / n as f64
    }
}

/// Head (over Δh) at depth `depth` below the surface, `x` downstream of a zero-thickness pile
/// of embedment `d` in an infinitely deep and wide layer (conformal map ζ = √(z² + D²) onto the
/// flow under a flat base of width 2D: h/Δh = (1/π) Re arccos(ζ/D)).
pub fn deep_layer_head(x: f64, depth: f64, d: f64) -> f64 {
    // z = x − i depth; z² + D² = (x² − depth² + D²) − 2 i x depth.
    let (re, im) = (x * x - depth * depth + d * d, -2.0 * x * depth);
    // Principal square root (Re ≥ 0).
    let r = (re * re + im * im).sqrt();
    let (a, b) = (
        ((r + re) / 2.0).sqrt(),
        im.signum() * ((r - re) / 2.0).sqrt(),
    );
    let (a, b) = (a / d, b / d);
    // Re arccos(a + ib) = arccos(½(√((a+1)² + b²) − √((a−1)² + b²))).
    let beta = 0.5 * (((a + 1.0).powi(2) + b * b).sqrt() - ((a - 1.0).powi(2) + b * b).sqrt());
    beta.clamp(-1.0, 1.0).acos() / std::f64::consts::PI
}

/// Terzaghi's critical head difference of a case's pile as simulated
/// (`geometry::simulated_pile`): (Δh_c, h̄/Δh, the solution).
pub fn terzaghi(case: &CaseFile, cell: f64) -> Result<(f64, f64, Seepage), String> {
    terzaghi_field(case, cell, true).map(|(dh_c, ratio, s, _)| (dh_c, ratio, s))
}

/// `terzaghi` with the head field it solved, for the pile as simulated or as stated.
fn terzaghi_field(
    case: &CaseFile,
    cell: f64,
    simulated: bool,
) -> Result<(f64, f64, Seepage, HeadField), String> {
    let pile = case.sheet_pile.as_ref().ok_or("case has no sheet pile")?;
    let s = if simulated {
        let sp = crate::case::geometry::simulated_pile(case).ok_or("no soil at the sheet pile")?;
        Seepage::for_pile(case, &sp, cell)
    } else {
        Seepage {
            width: case.tank.width,
            depth: case
                .soil_surface_at(pile.x)
                .ok_or("no soil at the sheet pile")?,
            pile_x: pile.x,
            pile_t: pile.thickness,
            pile_d: pile.embedment,
            cell,
        }
    };
    let f = s.solve(1e-10);
    let ratio = s.prism_base_mean(&f);
    let d = Derived::from_case(case);
    let gw = case.water.as_ref().map(|w| w.density).unwrap_or(1000.0) * case.gravity;
    let dh_c = d.submerged_unit_weight * s.pile_d / (gw * ratio);
    Ok((dh_c, ratio, s, f))
}

/// Grid cell of the seepage solution [m]: grid-converged to 0.01 in h̄/Δh on the flagship
/// (`validate::sheet_pile` tests it against a grid twice as fine).
pub const CELL: f64 = 0.0025;

/// The classical answers for a sheet-pile case (summary.json `sheet_pile`), for the pile as
/// simulated (`geometry::simulated_pile`: whole particle columns, the tip on a lattice row).
#[derive(Debug, Clone, serde::Serialize)]
pub struct PileAnswer {
    /// Terzaghi's critical head difference (FS = 1 of the D/2 x D prism) [m].
    pub terzaghi_head_m: f64,
    /// Mean excess head on the prism base over the head difference, h̄/Δh.
    pub prism_head_ratio: f64,
    /// The vertical hydraulic gradient next to the pile's downstream face, over the top D/10
    /// of the soil, per metre of head difference [1/m].
    pub exit_gradient_per_m: f64,
    /// The head difference at which that exit gradient reaches i_c = γ'/γw [m].
    pub exit_gradient_head_m: f64,
    /// i_c = γ'/γw of the case.
    pub critical_gradient: f64,
    /// The pile's embedment below the soil surface and thickness, as the case states them [m].
    pub embedment_m: f64,
    pub thickness_m: f64,
    /// The pile as simulated: embedment, thickness (the open gap in the soil), centre [m] and
    /// particle columns.
    pub simulated_embedment_m: f64,
    pub simulated_thickness_m: f64,
    pub simulated_x_m: f64,
    pub simulated_columns: usize,
    /// Terzaghi's head for the pile as the case states it [m], for comparison.
    pub terzaghi_head_stated_m: f64,
}

/// `PileAnswer` of a case with a sheet pile, soil and water; `None` for other cases.
pub fn pile_answer(case: &CaseFile) -> Option<Result<PileAnswer, String>> {
    let pile = case.sheet_pile.as_ref()?;
    case.soil.as_ref()?;
    case.water.as_ref()?;
    let sp = crate::case::geometry::simulated_pile(case)?;
    let stated = match terzaghi_field(case, CELL, false) {
        Ok(t) => t.0,
        Err(e) => return Some(Err(e)),
    };
    Some(terzaghi_field(case, CELL, true).map(|(dh_c, ratio, s, f)| {
        let a = 0.1 * sp.embedment;
        let x = sp.x + 0.5 * sp.thickness + 0.5 * s.cell;
        // Head over Δh at depth a below the surface; the surface downstream is at 0.
        let i_exit = f.at(x, s.depth - a) / a;
        let i_c = Derived::from_case(case).critical_gradient;
        PileAnswer {
            terzaghi_head_m: dh_c,
            prism_head_ratio: ratio,
            exit_gradient_per_m: i_exit,
            exit_gradient_head_m: i_c / i_exit,
            critical_gradient: i_c,
            embedment_m: pile.embedment,
            thickness_m: pile.thickness,
            simulated_embedment_m: sp.embedment,
            simulated_thickness_m: sp.thickness,
            simulated_x_m: sp.x,
            simulated_columns: sp.columns,
            terzaghi_head_stated_m: stated,
        }
    }))
}

/// The pore water of a `[sheet_pile_problem]` case starts in the steady seepage of its initial
/// head difference: in the soil, p = γw (downstream level - y) + γw Δh h(x, y), h the head
/// over Δh of the seepage solution for the pile as simulated (cell dx), which meets the free
/// water's hydrostatic pressure on both sides of the pile, instead of each side's own
/// hydrostatic pressure meeting in a jump of γw Δh between the two columns under the tip.
/// Sets the water densities (eq. 16 inverted) and the pressures; other cases are left as
/// built.
pub fn initial_pore_water(
    case: &CaseFile,
    st: &mut crate::state::State,
    p: &crate::physics::Params,
) {
    let Some(prob) = case.sheet_pile_problem.as_ref() else {
        return;
    };
    let dh = prob.upstream_level - prob.downstream_level;
    let Some(sp) = crate::case::geometry::simulated_pile(case) else {
        return;
    };
    if dh <= 0.0 {
        return;
    }
    let f = Seepage::for_pile(case, &sp, case.resolution.dx).solve(1e-10);
    let gw = p.rho0_w as f64 * case.gravity;
    for i in 0..st.len() {
        let (x, y) = (st.pos[i].x as f64, st.pos[i].y as f64);
        if st.kind[i] != crate::physics::KIND_WATER || y >= sp.surface {
            continue;
        }
        let h = f.at(x, y);
        if h.is_finite() {
            let pr = gw * (prob.downstream_level - y) + gw * dh * h;
            st.rho[i] = crate::physics::tait_density(pr, p) as f32;
        }
    }
    crate::solver::eos_all(st, p);
}
