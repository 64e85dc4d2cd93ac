//! The sheet pile as simulated (#19 item 4): the open gap it leaves in the soil equals the
//! stated thickness within dx/2 at every dx, its tip lies on a lattice row with the row under
//! it filled, the water beside it leaves no empty column, a pile of fewer than two columns is
//! refused, and the flagship's two-column pile holds a head difference without leaking.

mod common;

use common::root;
use seepsph::case::{self, geometry, CaseFile, Overrides};
use seepsph::physics::{KIND_GRID, KIND_PILE, KIND_SOIL, KIND_WATER};
use seepsph::sim;

/// A case file's text with `key = old` lines replaced, parsed and validated.
fn case_with(file: &str, sets: &[(&str, &str)]) -> CaseFile {
    let mut text = std::fs::read_to_string(root().join(file)).unwrap();
    for (key, value) in sets {
        let line = text
            .lines()
            .find(|l| l.split('=').next().map(str::trim) == Some(*key))
            .unwrap_or_else(|| panic!("{file} has no `{key} =` line"))
            .to_string();
        text = text.replace(&line, &format!("{key} = {value}"));
    }
    case::parse_validated(&text, file, &Overrides::default()).unwrap()
}

#[test]
fn the_gap_equals_the_thickness_and_the_tip_row_is_filled() {
    // (case, its thickness key, the thicknesses to try (an explicit case's regions end on
    // its own pile's faces), the coarsest dx that represents its embedment, soil on both
    // sides of the pile)
    let any: &[&str] = &["0.01", "0.015", "0.02", "0.03"];
    for (file, t_key, thicknesses, dx_max, soil_both) in [
        ("cases/kodaka2001.toml", "pile_thickness", any, 0.02, true),
        (
            "cases/quick_condition.toml",
            "thickness",
            &["0.02"][..],
            0.01,
            false,
        ),
    ] {
        for dx in [0.02, 0.01, 0.0075, 0.005, 0.004] {
            if dx > dx_max {
                continue;
            }
            for &t in thicknesses {
                let tf: f64 = t.parse().unwrap();
                if geometry::pile_columns(tf, dx) < geometry::MIN_PILE_COLUMNS {
                    continue;
                }
                let c = case_with(file, &[("dx", &dx.to_string()), (t_key, t)]);
                let what = format!("{file} dx = {dx} t = {t}");
                let sp = geometry::simulated_pile(&c).unwrap();
                let (pile, d_stated) = {
                    let p = c.sheet_pile.as_ref().unwrap();
                    (p.clone(), p.embedment)
                };
                assert!(
                    (sp.thickness - tf).abs() <= 0.5 * dx + 1e-12,
                    "{what}: {sp:?}"
                );
                assert!(
                    (sp.embedment - d_stated).abs() <= 0.5 * dx + 1e-12,
                    "{what}: {sp:?}"
                );
                assert!((sp.x - pile.x).abs() <= 0.5 * dx + 1e-12, "{what}");
                let st = sim::setup(&c).state;
                let near = |a: f64, b: f64| (a - b).abs() < 1e-4 * dx;
                let (x0, x1) = (sp.x - 0.5 * sp.thickness, sp.x + 0.5 * sp.thickness);
                // The pile particles: `columns` columns of width dx filling [x0, x1].
                let mut cols: Vec<f64> = (0..st.len())
                    .filter(|&i| st.kind[i] == KIND_PILE)
                    .map(|i| st.pos[i].x as f64)
                    .collect();
                cols.sort_by(f64::total_cmp);
                cols.dedup_by(|a, b| near(*a, *b));
                assert_eq!(cols.len(), sp.columns, "{what}: {cols:?}");
                assert!(near(cols[0] - 0.5 * dx, x0), "{what}: {cols:?} x0 {x0}");
                assert!(near(cols[sp.columns - 1] + 0.5 * dx, x1), "{what}");
                let lowest = (0..st.len())
                    .filter(|&i| st.kind[i] == KIND_PILE)
                    .map(|i| st.pos[i].y as f64)
                    .fold(f64::INFINITY, f64::min);
                assert!(near(lowest, sp.tip + 0.5 * dx), "{what}: {lowest}");
                // The fluid sites in the pile's band (each column of sites dx wide) end
                // just under the tip: the row at tip - dx/2 is there, nothing above it.
                let sites: Vec<f64> = (0..sp.columns)
                    .map(|c| x0 + (c as f64 + 0.5) * dx)
                    .collect();
                let fluid = |i: usize| [KIND_WATER, KIND_SOIL, KIND_GRID].contains(&st.kind[i]);
                for &cx in &sites {
                    let ys: Vec<f64> = (0..st.len())
                        .filter(|&i| fluid(i) && near(st.pos[i].x as f64, cx))
                        .map(|i| st.pos[i].y as f64)
                        .collect();
                    let top = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    assert!(
                        near(top, sp.tip - 0.5 * dx),
                        "{what}: column {cx} top {top}"
                    );
                }
                // The soil's open gap at mid-embedment, and the water beside the pile
                // above the soil on both sides: nothing empty next to the faces.
                let y_mid = sp.surface - 0.5 * sp.embedment;
                let mut rows = vec![(KIND_WATER, sp.surface + 0.5 * dx)];
                if soil_both {
                    rows.push((KIND_SOIL, y_mid));
                }
                for (kind, y) in rows {
                    let row: Vec<f64> = (0..st.len())
                        .filter(|&i| st.kind[i] == kind)
                        .filter(|&i| (st.pos[i].y as f64 - y).abs() < 0.5 * dx)
                        .map(|i| st.pos[i].x as f64)
                        .collect();
                    let left = row
                        .iter()
                        .copied()
                        .filter(|&x| x < sp.x)
                        .fold(f64::MIN, f64::max);
                    let right = row
                        .iter()
                        .copied()
                        .filter(|&x| x > sp.x)
                        .fold(f64::MAX, f64::min);
                    assert!(near(left + 0.5 * dx, x0), "{what}: kind {kind} left {left}");
                    assert!(
                        near(right - 0.5 * dx, x1),
                        "{what}: kind {kind} right {right}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_case_refuses_a_pile_it_cannot_represent() {
    // Kodaka's 1 cm pile at dx = 1 cm would be one column.
    let text = std::fs::read_to_string(root().join("cases/kodaka2001.toml")).unwrap();
    let text = text.replace("pile_thickness = 0.02", "pile_thickness = 0.01");
    let e = case::parse_validated(&text, "k", &Overrides::default())
        .unwrap_err()
        .to_string();
    for needle in [
        "sheet_pile_problem.pile_thickness",
        "0.01",
        "1 particle column",
        "dx <= 0.005 m",
        "at least 0.02 m",
    ] {
        assert!(e.contains(needle), "lacks {needle:?}: {e}");
    }
    let o = common::seepsph(&[
        "check",
        "cases/kodaka2001.toml",
        "--set",
        "sheet_pile_problem.pile_thickness=0.01",
    ]);
    common::assert_code(&o, 2, "one-column pile");
    let o = common::seepsph(&[
        "check",
        "cases/kodaka2001.toml",
        "--set",
        "sheet_pile_problem.pile_thickness=0.01",
        "--dx",
        "0.005",
    ]);
    common::assert_code(&o, 0, "the same pile at dx = 5 mm");
}

/// The flagship's pile, two columns at dx = 1 cm, holds 25 cm of head difference above the
/// soil: no water passes through it, none gets into it. (With one column, 1 cm at dx = 1 cm,
/// this failed: 7 particles through and 6 inside after 0.3 s; drawn as two sub-columns dx/2
/// apart it held but `tests/runs.rs`'s water beside it moved at 5 cm/s.)
#[test]
fn the_pile_does_not_leak() {
    let c = case_with(
        "cases/kodaka2001.toml",
        &[
            ("upstream_level", "0.45"),
            ("rise_rate", "0.0"),
            ("max_level", "0.45"),
        ],
    );
    let sp = geometry::simulated_pile(&c).unwrap();
    assert_eq!(sp.columns, 2);
    let s = sim::setup(&c);
    let dx = c.resolution.dx;
    let (x0, x1) = (sp.x - 0.5 * sp.thickness, sp.x + 0.5 * sp.thickness);
    let upstream: std::collections::HashSet<u32> = (0..s.state.len())
        .filter(|&i| s.state.kind[i] == KIND_WATER && (s.state.pos[i].x as f64) < x0)
        .map(|i| s.state.id[i])
        .collect();
    let mut solver = seepsph::cpu::CpuSolver::new(s.params, s.state);
    while solver.time < 0.3 {
        solver.step(f64::INFINITY).unwrap();
    }
    let st = &solver.state;
    let above_tip = |i: usize| st.pos[i].y as f64 > sp.tip + 0.5 * dx;
    let crossed = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER && upstream.contains(&st.id[i]))
        .filter(|&i| st.pos[i].x as f64 > x1 && above_tip(i))
        .count();
    let inside = (0..st.len())
        .filter(|&i| st.kind[i] == KIND_WATER || st.kind[i] == KIND_SOIL)
        .filter(|&i| {
            let x = st.pos[i].x as f64;
            x > x0 + 0.25 * dx && x < x1 - 0.25 * dx && above_tip(i)
        })
        .count();
    assert_eq!((crossed, inside), (0, 0), "water through or into the pile");
}

/// The flagship's pore water starts in the steady seepage of its initial head difference
/// (`seepage::initial_pore_water`): under the tip the head is half the difference (the pile
/// stands in the middle of the tank), and it changes smoothly from one side of the pile to the
/// other instead of jumping by the whole difference between the two columns under the tip.
#[test]
fn the_pore_water_starts_in_steady_seepage() {
    let c = case_with("cases/kodaka2001.toml", &[]);
    let sp = geometry::simulated_pile(&c).unwrap();
    let st = sim::setup(&c).state;
    let dx = c.resolution.dx;
    let (g, rho) = (c.gravity, 1000.0);
    let (up, down) = (0.30, 0.20);
    let y = sp.tip - 0.5 * dx;
    let at = |x: f64| -> f64 {
        let i = (0..st.len())
            .find(|&i| {
                st.kind[i] == KIND_WATER
                    && (st.pos[i].x as f64 - x).abs() < 1e-4
                    && (st.pos[i].y as f64 - y).abs() < 1e-4
            })
            .unwrap_or_else(|| panic!("no water site at ({x}, {y})"));
        // Excess head over the downstream level, over the head difference.
        (st.pressure[i] as f64 / (rho * g) - (down - y)) / (up - down)
    };
    let (left, right) = (at(sp.x - 0.5 * dx), at(sp.x + 0.5 * dx));
    println!("h/dh under the tip: {left:.4} | {right:.4}");
    assert!((0.5 * (left + right) - 0.5).abs() < 0.02, "{left} {right}");
    assert!(left - right > 0.0 && left - right < 0.3, "{left} {right}");
    // Far from the pile the ground holds each side's level.
    let (far_up, far_down) = (at(0.055), at(0.845));
    assert!(
        (far_up - 1.0).abs() < 0.05 && far_down.abs() < 0.05,
        "{far_up} {far_down}"
    );
}
