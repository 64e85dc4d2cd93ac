//! Darcy's law on the water that actually crosses a held soil layer, two ways:
//!
//! - **Steady seepage** (`cases/darcy_steady.toml`): water held at a fixed level above the
//!   layer by `[inflow]`, removed below it by `[outflow]`. The flux of the water crossing the
//!   layer, q = Σ V u_y / (W H) over the water in its interior band (u the transport velocity
//!   the particles move with, `solver::transport`: particles crossing the band's lines), must
//!   equal k i within 5 %, i the least-squares slope of the measured pore-pressure head
//!   p/γw + y over the same band; at two gradients and three permeabilities, the sand's
//!   5e-4 m/s among them. The outflow counters' flux is reported beside it.
//! - **Falling head** (`cases/darcy_column.toml`): a column of water drains through the layer,
//!   whose bottom face is at atmospheric pressure; the head over the face falls as
//!   H(t) = H0 exp(-k t / L). The fitted rate of ln H against time must be k/L within 5 %.

use super::plot::{Plot, Style};
use super::{set_toml, CaseOutcome, Check, Ctx, ErrorKind};
use crate::physics::KIND_WATER;
use crate::state::State;

pub const FILE: &str = "cases/darcy_steady.toml";
pub const FALLING: &str = "cases/darcy_column.toml";
pub const CASE_FILES: &[&str] = &[FILE, FALLING];
pub const TOLERANCE: f64 = 0.05;
/// (inflow level m, permeability m/s): i = 2 and 3 at each k, and i = 3 at the sand's k
/// and at a silt's 1e-5.
pub const RUNS: &[(f64, f64)] = &[
    (0.30, 1.0e-2),
    (0.40, 1.0e-2),
    (0.30, 2.5e-3),
    (0.40, 2.5e-3),
    (0.40, 5.0e-4),
    (0.40, 1.0e-5),
];
/// Runs at a permeability below this take the implicit drag (`run.drag`) whatever
/// `--drag` says: the explicit drag's step limit falls with k (2.4e-6 s at 1e-5 m/s, 17 times
/// below this case's CFL step).
pub const IMPLICIT_BELOW: f64 = 1.0e-4;
/// The falling head is fitted after this start (the column starts at rest).
pub const FALLING_FROM: f64 = 0.1;

/// The water in the band y0 + margin < y < y1 - margin.
fn band(st: &State, y0: f64, y1: f64, margin: f64) -> impl Iterator<Item = usize> + '_ {
    (0..st.len()).filter(move |&i| {
        let y = st.pos[i].y as f64;
        st.kind[i] == KIND_WATER && y > y0 + margin && y < y1 - margin
    })
}

/// Downward flux [m/s] of the water crossing the band y0 + margin < y < y1 - margin of a
/// column of width `width`: Σ V_i (-u_y,i) / (width × band height), V = m/ρ (`mass_w`).
pub fn crossing_flux(st: &State, mass_w: f64, width: f64, y0: f64, y1: f64, margin: f64) -> f64 {
    let h = (y1 - y0) - 2.0 * margin;
    let q: f64 = band(st, y0, y1, margin)
        .map(|i| mass_w / st.rho[i] as f64 * -(st.vel_adv[i].y as f64))
        .sum();
    q / (width * h)
}

/// The hydraulic gradient i = d(p/γw + y)/dy (positive for downward flow) over the band,
/// by least squares; NaN with fewer than two heights.
pub fn head_gradient(st: &State, gamma_w: f64, y0: f64, y1: f64, margin: f64) -> f64 {
    let pts: Vec<(f64, f64)> = band(st, y0, y1, margin)
        .map(|i| {
            let y = st.pos[i].y as f64;
            (y, st.pressure[i] as f64 / gamma_w + y)
        })
        .collect();
    slope(&pts)
}

/// Least-squares slope of (x, y) points; NaN when the x do not vary.
pub fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mx).powi(2), a.1 + (p.0 - mx) * (p.1 - my))
    });
    if n < 2.0 || sxx <= 0.0 {
        f64::NAN
    } else {
        sxy / sxx
    }
}

/// Free-surface level above `y1`: highest water particle above it + dx/2.
pub fn level_above(st: &State, y1: f64, dx: f64) -> f64 {
    (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER && st.pos[i].y as f64 > y1)
        .map(|i| st.pos[i].y as f64 + 0.5 * dx)
        .fold(f64::NAN, f64::max)
}

/// The outflow counters' flux [m/s] between t0 and t1 from a run's series.csv: the water
/// mass removed over the window, per unit width and time, over ρw.
fn counter_flux(dir: &str, rho_w: f64, width: f64, t0: f64, t1: f64) -> Result<f64, String> {
    let (head, rows) = super::io::read_series(&std::path::Path::new(dir).join("series.csv"))?;
    let col = |name: &str| head.iter().position(|h| h == name);
    let (ct, cm) = match (col("t"), col("mass_out")) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(format!("{dir}/series.csv lacks t or mass_out")),
    };
    let at = |t: f64| {
        rows.iter()
            .rfind(|r| r[ct] <= t + 1e-9)
            .map(|r| (r[ct], r[cm]))
    };
    match (at(t0), at(t1)) {
        (Some((ta, ma)), Some((tb, mb))) if tb > ta => Ok((mb - ma) / (rho_w * width * (tb - ta))),
        _ => Ok(f64::NAN),
    }
}

pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    let mut checks = Vec::new();
    let mut runs = Vec::new();
    let mut pts = Vec::new();
    let mut notes = Vec::new();
    for (k_run, &(level, k)) in RUNS.iter().enumerate() {
        let case = ctx.load_toml(FILE, |t| {
            set_toml(t, &["inflow", "level"], toml::Value::Float(level))?;
            set_toml(t, &["soil", "permeability"], toml::Value::Float(k))?;
            // The water column up to the held level.
            let regions = toml::Value::Array(vec![toml::Value::Table({
                let mut r = toml::Table::new();
                r.insert("x".into(), toml::Value::try_from([0.0, 0.1]).unwrap());
                r.insert("y".into(), toml::Value::try_from([0.1, level]).unwrap());
                r
            })]);
            set_toml(t, &["water", "regions"], regions)?;
            // No --quick reduction: at dx = 1 cm (ten particles across the layer) the flux
            // came out 4-8 % high (measured with the full-volume pore water, 2026-12-15).
            Ok(())
        })?;
        let mut case = case;
        if k < IMPLICIT_BELOW {
            case.run.drag = "implicit".into();
        }
        let layer = held_layer(&case)?;
        let (y0, y1) = (layer.y[0], layer.y[1]);
        let width = layer.x[1] - layer.x[0];
        let dx = case.resolution.dx;
        let water = case.water.as_ref().ok_or("darcy case has no water")?;
        let (rho_w, mass_w) = (water.density, water.density * dx * dx);
        let gamma_w = water.density * case.gravity;
        let t_end = case.run.t_end;
        // Steady state: the second half of the run, every output interval.
        let dt = case.run.output_interval;
        let times: Vec<f64> = (1..)
            .map(|j| j as f64 * dt)
            .take_while(|&t| t <= t_end + 1e-9)
            .filter(|&t| t >= 0.5 * t_end)
            .collect();
        let (mut qs, mut is) = (Vec::new(), Vec::new());
        let margin = 2.0 * dx;
        let (_r, _s, info) = ctx.run_sampled(
            &case,
            FILE,
            &format!("run{k_run}_level{level}_k{k}"),
            &times,
            &mut |_, st| {
                qs.push(crossing_flux(st, mass_w, width, y0, y1, margin));
                is.push(head_gradient(st, gamma_w, y0, y1, margin));
            },
        )?;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let (q, i) = (mean(&qs), mean(&is));
        let q_out = counter_flux(&info.dir, rho_w, width, 0.5 * t_end, t_end)?;
        let drag = if case.run.drag == "implicit" {
            ", implicit drag"
        } else {
            ""
        };
        checks.push(Check::new(
            format!("crossing flux / k i, k = {k} m/s, i = {i:.2}{drag}"),
            q,
            k * i,
            ErrorKind::Relative,
            Some(TOLERANCE),
            "m/s",
        ));
        pts.push((k * i, q));
        notes.push(format!(
            "level {level} m, k = {k}{drag}: q = {q:.4e} m/s (outflow counters {q_out:.4e}), i = \
             {i:.3} fitted over {} samples, mean dt {:.3e} s",
            qs.len(),
            info.t_end / info.steps.max(1) as f64
        ));
        runs.push(info);
    }
    let (rate, want, info) = falling_head(ctx)?;
    checks.push(Check::new(
        "falling head: rate of ln H / (k/L)".to_string(),
        rate,
        want,
        ErrorKind::Relative,
        Some(TOLERANCE),
        "1/s",
    ));
    runs.push(info);
    let mut plot = Plot::new(
        "Darcy column, steady seepage",
        "k i (m/s)",
        "flux crossing the layer (m/s)",
    );
    let max = pts.iter().map(|p| p.0.max(p.1)).fold(0.0, f64::max) * 1.1;
    plot.add("SPH", pts, Style::Points, 0);
    plot.add(
        "Darcy: q = k i",
        vec![(0.0, 0.0), (max, max)],
        Style::Line,
        1,
    );
    Ok(CaseOutcome {
        checks,
        plot,
        runs,
        notes: format!(
            "flux = Σ V u_y of the water crossing the layer's interior (2 dx from its faces) over \
             its width and height, u the velocity the particles move with; i = least-squares \
             slope of the pore-pressure head p/γw + y there; the bottom face drains freely; {}; \
             falling head fitted over t ≥ {FALLING_FROM} s: rate {rate:.4} 1/s against k/L = \
             {want:.4} 1/s",
            notes.join("; ")
        ),
    })
}

/// The held soil layer of a Darcy case.
fn held_layer(case: &crate::case::CaseFile) -> Result<&crate::case::Region, String> {
    let soil = case
        .soil
        .as_ref()
        .ok_or(format!("{}: no soil", case.name))?;
    soil.regions
        .iter()
        .find(|r| r.held)
        .ok_or(format!("{}: no held soil layer", case.name))
}

/// The falling-head column: (fitted rate of ln H, k/L, run).
fn falling_head(ctx: &Ctx) -> Result<(f64, f64, super::RunInfo), String> {
    let case = ctx.load(FALLING, |_| {})?;
    let layer = held_layer(&case)?;
    let (y0, y1) = (layer.y[0], layer.y[1]);
    let k = case.soil.as_ref().map_or(f64::NAN, |s| s.permeability);
    let (l, dx) = (y1 - y0, case.resolution.dx);
    let dt = case.run.output_interval;
    let times: Vec<f64> = (1..)
        .map(|j| j as f64 * dt)
        .take_while(|&t| t <= case.run.t_end + 1e-9)
        .filter(|&t| t >= FALLING_FROM - 1e-9)
        .collect();
    let mut pts = Vec::new();
    let (_r, _s, info) =
        ctx.run_sampled(&case, FALLING, "falling_head", &times, &mut |t, st| {
            let h = level_above(st, y1, dx) - y0;
            if h > 0.0 {
                pts.push((t, h.ln()));
            }
        })?;
    Ok((-slope(&pts), k / l, info))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::KIND_GRID;
    use glam::Vec2;

    #[test]
    fn flux_and_gradient_of_a_uniform_downward_flow() {
        let mut st = State::default();
        for j in 0..10 {
            let y = 0.105 + 0.01 * j as f32;
            st.push(Vec2::new(0.05, y), KIND_WATER, 1000.0, [0.0; 4]);
            // Moving at the flux, pore velocity q/n; head rising 3 per m.
            st.vel[j] = Vec2::new(0.0, -0.1);
            st.vel_adv[j] = Vec2::new(0.0, -0.035);
            st.pressure[j] = 9810.0 * (2.0 * (y - 0.1));
        }
        st.push(Vec2::new(0.05, 0.15), KIND_GRID, 1540.0, [0.0; 4]);
        // Water above the layer does not count.
        st.push(Vec2::new(0.05, 0.3), KIND_WATER, 1000.0, [0.0; 4]);
        st.vel_adv[11] = Vec2::new(0.0, -5.0);
        // Ten particles of 1e-4 m^2 (m = 0.1 kg/m at 1000) in a band 0.1 m high, 0.01 wide.
        let q = crossing_flux(&st, 0.1, 0.01, 0.1, 0.2, 0.0);
        assert!((q - 0.035).abs() < 1e-6, "{q}");
        let i = head_gradient(&st, 9810.0, 0.1, 0.2, 0.0);
        assert!((i - 3.0).abs() < 1e-5, "{i}");
        assert!((level_above(&st, 0.2, 0.01) - 0.305).abs() < 1e-6);
        assert!(slope(&[(1.0, 2.0)]).is_nan());
    }
}
