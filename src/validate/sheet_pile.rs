//! Sheet-pile heave (`cases/kodaka2001.toml` with a rising head and a `[failure]` table):
//! the simulated onset head difference (summary.json `failure.head_difference_m`) against
//! Terzaghi's prism head computed from the case's own parameters for the pile as simulated
//! (`geometry::simulated_pile`): an onset must be detected, and lie within ±20 % of it.
//!
//! Terzaghi (1943): the D/2-wide, D-deep prism of soil behind the pile heaves when the uplift
//! of the pore water on its base, γw h̄ D/2, equals its submerged weight γ' D D/2, h̄ the mean
//! excess head over the prism base. h̄ = (h̄/Δh) Δh with h̄/Δh from a seepage solution, so
//! FS = 1 at Δh_c = γ' D / (γw h̄/Δh). The seepage solution is Laplace's equation for the head
//! in the soil rectangle, solved here by finite differences: the pile an impermeable cut of
//! its thickness t and embedment D, the soil surface at head Δh upstream and 0 downstream,
//! the base and the side walls impermeable.

use super::plot::{Plot, Style};
use super::{CaseOutcome, Check, Ctx, ErrorKind};
use crate::case::CaseFile;
pub use crate::seepage::{deep_layer_head, terzaghi, HeadField, Seepage, CELL};

pub const FILE: &str = "cases/kodaka2001.toml";

/// The run at each level. The flagship run up to 5 s, past the onset (3.4 s), without frames:
/// the onset is that of the whole run, which is deterministic. --quick: the head rises twice as
/// fast (4 cm/s) and the run stops at 3 s (docs/flagship.md measures the rate's effect).
/// --fine: the paper's resolution, dx = 5 mm (about an hour here), with the paper's 1 cm pile
/// (two columns there; the case states 2 cm, the thinnest pile at its dx = 1 cm), to 5 s as
/// the standard level.
pub fn level(c: &mut CaseFile, quick: bool, fine: bool) {
    c.run.frame_every = 0.0;
    c.run.t_end = c.run.t_end.min(5.0);
    if fine {
        c.resolution.dx = 0.005;
        if let Some(p) = c.sheet_pile.as_mut() {
            p.thickness = 0.01;
        }
    }
    if quick {
        if let Some(f) = c.inflow.as_mut() {
            f.rise_rate = 0.04;
        }
        c.run.t_end = 3.0;
    }
}

pub fn run(ctx: &Ctx) -> Result<CaseOutcome, String> {
    // The heave onset needs the case's [failure] detection (and a rising head); without it
    // the run could not give the measure, so do not spend minutes on it.
    let text = std::fs::read_to_string(ctx.opts.root.join(FILE))
        .map_err(|e| format!("reading {FILE}: {e}"))?;
    let t: toml::Table = text.parse().map_err(|e| format!("{FILE}: {e}"))?;
    if !t.contains_key("failure") {
        return Err(format!(
            "{FILE} has no [failure] table (the flagship issue adds it with the rising head): \
             the heave onset cannot be measured"
        ));
    }
    let (quick, fine) = (ctx.quick(), ctx.fine());
    let case = ctx.load(FILE, |c| level(c, quick, fine))?;
    let dx = case.resolution.dx;
    let (dh_c, ratio, seep) = terzaghi(&case, CELL)?;
    let (res, _s, info) = ctx.run_sampled(&case, FILE, "run", &[], &mut |_, _| {})?;
    let f = res
        .summary
        .failure
        .as_ref()
        .ok_or("summary.json has no `failure` (the case needs the [failure] detection)")?;
    let onset = if f.detected {
        f.head_difference_m.unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    let t_on = f.time_s.unwrap_or(f64::NAN);
    let criterion = f.criterion.clone();
    // An onset that was not detected, or has no head, fails (1 = measured, NaN = not); the
    // onset must lie within ±20 % of Terzaghi's head for the pile as simulated (#19).
    let checks = vec![
        Check::new(
            "heave onset detected, with its head difference",
            if onset.is_finite() { 1.0 } else { f64::NAN },
            1.0,
            ErrorKind::Absolute,
            Some(0.0),
            "",
        ),
        Check::new(
            "onset Δh / Terzaghi Δh_c",
            onset,
            dh_c,
            ErrorKind::Ratio,
            Some(0.2),
            "m",
        ),
    ];
    // Plot: the head along the prism base and the pile line (the seepage solution), with the
    // series' head difference against time and the onset.
    let field = seep.solve(1e-10);
    let mut plot = Plot::new(
        &format!("Sheet-pile heave: seepage solution and onset, dx = {dx} m"),
        "x from the pile's downstream face / D",
        "h / Δh",
    );
    let x0 = seep.pile_x + 0.5 * seep.pile_t;
    let yb = seep.depth - seep.pile_d;
    plot.add(
        "FD head on the prism base (depth D)",
        (0..=40)
            .map(|k| {
                let u = k as f64 / 40.0 * 2.0;
                (u, field.at(x0 + u * seep.pile_d, yb))
            })
            .collect(),
        Style::Line,
        0,
    );
    plot.add(
        &format!("prism mean h̄/Δh = {ratio:.3}"),
        vec![(0.0, ratio), (0.5, ratio)],
        Style::Line,
        1,
    );
    Ok(CaseOutcome {
        checks,
        plot,
        runs: vec![info],
        notes: format!(
            "Terzaghi: h̄/Δh = {ratio:.4} (FD on a {} m cell grid), Δh_c = γ' D/(γw h̄/Δh) = {dh_c:.4} m; \
             simulated onset at t = {t_on:.3} s, Δh = {onset:.4} m, criterion {criterion}; the pile as simulated: D = {:.4} m, thickness {:.4} m",
            CELL,
            seep.pile_d,
            seep.pile_t
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Derived;

    #[test]
    fn levels_set_the_documented_runs() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FILE);
        let base = crate::case::load(&path).unwrap();
        assert_eq!(base.resolution.dx, 0.01);
        assert_eq!(base.run.t_end, 10.0);
        let at = |quick, fine| {
            let mut c = base.clone();
            level(&mut c, quick, fine);
            let rise = c.inflow.as_ref().unwrap().rise_rate;
            let t = c.sheet_pile.as_ref().unwrap().thickness;
            (c.resolution.dx, c.run.t_end, c.run.frame_every, rise, t)
        };
        // Standard: the case's dx, pile and rate, to 5 s, no frames.
        assert_eq!(at(false, false), (0.01, 5.0, 0.0, 0.02, 0.02));
        // Quick: 4 cm/s to 3 s.
        assert_eq!(at(true, false), (0.01, 3.0, 0.0, 0.04, 0.02));
        // Fine: the paper's 5 mm and 1 cm pile, to 5 s.
        assert_eq!(at(false, true), (0.005, 5.0, 0.0, 0.02, 0.01));
    }

    #[test]
    fn symmetric_pile_tip_is_at_half_the_head() {
        // A pile in the middle of a symmetric box: h(tip) = 1/2 by antisymmetry.
        let s = Seepage {
            width: 0.6,
            depth: 0.3,
            pile_x: 0.3,
            pile_t: 0.01,
            pile_d: 0.1,
            cell: 0.005,
        };
        let f = s.solve(1e-11);
        let tip = f.at(0.3, 0.3 - 0.1 - 0.0025);
        assert!((tip - 0.5).abs() < 1e-6, "{tip}");
        // Upstream above downstream everywhere off the axis.
        assert!(f.at(0.2, 0.1) > 0.5 && f.at(0.4, 0.1) < 0.5);
    }

    #[test]
    fn analytic_deep_layer_tip_and_far_field() {
        assert!((deep_layer_head(0.0, 1.0, 1.0) - 0.5).abs() < 1e-12);
        // Far downstream at the surface: 0; directly below the tip, deep: 1/2.
        assert!(deep_layer_head(100.0, 0.0, 1.0) < 0.01);
        assert!((deep_layer_head(0.0, 50.0, 1.0) - 0.5).abs() < 1e-12);
        // Downstream face of the pile (x → 0+, depth < D): between 0 and 1/2.
        let h = deep_layer_head(1e-9, 0.5, 1.0);
        assert!(h > 0.0 && h < 0.5, "{h}");
    }

    #[test]
    fn fd_matches_the_deep_layer_solution_on_the_prism_base() {
        // A thin pile (D/20) in a layer 6 D deep and 12 D wide approaches the infinite layer.
        let d = 0.04;
        let s = Seepage {
            width: 12.0 * d,
            depth: 6.0 * d,
            pile_x: 6.0 * d,
            pile_t: 0.002,
            pile_d: d,
            cell: 0.001,
        };
        let f = s.solve(1e-10);
        let fd = s.prism_base_mean(&f);
        let n = 400;
        let exact = (0..n)
            .map(|k| deep_layer_head((k as f64 + 0.5) / n as f64 * 0.5 * d, d, d))
            .sum::<f64>()
            / n as f64;
        // The finite box (impermeable walls 6 D away) and the pile's finite thickness shift
        // the mean by about 1 % of the head.
        println!("prism-base mean head: FD {fd:.4}, deep layer {exact:.4}");
        assert!((fd - exact).abs() < 0.02, "fd {fd} exact {exact}");
        assert!(exact > 0.3 && exact < 0.5, "{exact}");
    }

    #[test]
    fn kodaka_prism_head() {
        // The flagship's layer (15 cm, pile 5 cm, tank 90 cm) is shallow: the impermeable base
        // 2 D below the tip squeezes the flow under the tip, where more of the head is lost, so
        // the prism base sees less than in a deep layer (0.354); grid-converged to 0.01.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/kodaka2001.toml");
        let c = crate::case::load_validated(std::path::Path::new(path)).unwrap();
        let (dh_c, ratio, _) = terzaghi(&c, CELL).unwrap();
        println!("kodaka2001: h/dh = {ratio:.4}, Terzaghi dh_c = {dh_c:.4} m");
        assert!(ratio > 0.2 && ratio < 0.354, "{ratio}");
        let (_, fine, _) = terzaghi(&c, 0.00125).unwrap();
        assert!(
            (fine - ratio).abs() < 0.01,
            "{ratio} vs {fine} on a grid twice as fine"
        );
        let d = Derived::from_case(&c);
        let expect = d.submerged_unit_weight * 0.05 / (1000.0 * 9.81 * ratio);
        assert!((dh_c - expect).abs() < 1e-9);
    }
}
