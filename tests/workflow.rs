//! The engineer's workflow, first part (issue "The engineer's workflow"): `--set KEY=VALUE`
//! validated as if written in the file and recorded in summary.json; the classical answers
//! printed by `check` and the result in words at the end of `run`; progress lines when
//! stderr is not a terminal.

mod common;
use common::{assert_code, seepsph, text};
use serde_json::Value;

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn set_is_validated_as_the_file_and_recorded() {
    let o = seepsph(&[
        "check",
        "cases/kodaka2001.toml",
        "--set",
        "soil.permeability=2e-4",
        "--set",
        "sheet_pile_problem.embedment = 0.07",
    ]);
    assert_code(&o, 0, "check --set");
    let out = text(&o.stdout);
    assert!(out.contains("k = 0.0002 m/s"), "{out}");
    assert!(out.contains("embedment D = 0.07 m"), "{out}");
    for (set, needle) in [
        ("soil.permeabilty=2e-4", "unknown field `permeabilty`"),
        ("soil.permeability=-1", "`soil.permeability` = -1"),
        ("soil.permeability", "`--set` = soil.permeability"),
        ("soil..x=1", "dotted case path"),
    ] {
        let o = seepsph(&["check", "cases/kodaka2001.toml", "--set", set]);
        assert_code(&o, 2, set);
        assert!(
            text(&o.stderr).contains(needle),
            "{set}: {}",
            text(&o.stderr)
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("o");
    let o = seepsph(&[
        "run",
        "cases/hydrostatic.toml",
        "--steps",
        "20",
        "--backend",
        "cpu",
        "--set",
        "water.viscosity=2e-3",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_code(&o, 0, "run --set");
    let s = summary(&d);
    assert_eq!(s["set"], serde_json::json!(["water.viscosity=2e-3"]));
    // The viscous limit follows the set viscosity (0.125 h^2 rho / mu with mu = 2e-3).
    let dt_v = s["derived"]["dt_viscous"].as_f64().unwrap();
    let h = s["h"].as_f64().unwrap();
    assert!(
        (dt_v - 0.125 * h * h * 1000.0 / 2e-3).abs() < 1e-9 * dt_v,
        "{dt_v}"
    );
    // A resumed run keeps them, and refuses new ones.
    let o = seepsph(&["run", "--resume", d.to_str().unwrap(), "--steps", "30"]);
    assert_code(&o, 0, "resume");
    assert_eq!(
        summary(&d)["set"],
        serde_json::json!(["water.viscosity=2e-3"])
    );
    let o = seepsph(&[
        "run",
        "--resume",
        d.to_str().unwrap(),
        "--set",
        "run.cfl=0.1",
    ]);
    assert_code(&o, 2, "resume --set");
}

#[test]
fn check_and_run_print_the_answer() {
    let o = seepsph(&["check", "cases/kodaka2001.toml"]);
    assert_code(&o, 0, "check");
    let out = text(&o.stdout);
    for needle in [
        "Terzaghi's D/2 x D prism heaves (FS = 1) at dh_c = 0.16",
        "exit gradient",
    ] {
        assert!(out.contains(needle), "lacks {needle:?}: {out}");
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("o");
    let o = seepsph(&[
        "run",
        "cases/kodaka2001.toml",
        "--dx",
        "0.02",
        // a pile of two columns at this dx
        "--set",
        "sheet_pile_problem.pile_thickness=0.04",
        "--t-end",
        "0.5",
        "--frame-every",
        "0",
        "--backend",
        "cpu",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_code(&o, 0, "run");
    let out = text(&o.stdout);
    for needle in [
        "no heave onset by t = 0.500 s",
        // At dx = 2 cm the 15 cm layer is 7 rows (14 cm) and the tip 4 cm below its top:
        // Terzaghi's head for the pile as simulated (4 cm thick).
        "Terzaghi's dh_c = 0.15",
        "(D = 0.04 m as simulated)",
        "largest prism uplift",
    ] {
        assert!(out.contains(needle), "lacks {needle:?}: {out}");
    }
    let s = summary(&d);
    let dh_c = s["sheet_pile"]["terzaghi_head_m"].as_f64().unwrap();
    assert!((0.12..0.17).contains(&dh_c), "{dh_c}");
    assert!(s["sheet_pile"]["onset_to_terzaghi"].is_null());
    assert!(s["piping"]["max_uplift_m"].is_number());
}

/// `failure.stop_after` ends the run that long after the onset, says so, and records it; a
/// bad value is refused by name.
#[test]
fn a_run_stops_after_the_onset() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("o");
    let run = |stop: &str, d: &std::path::Path| {
        seepsph(&[
            "run",
            "cases/kodaka2001.toml",
            "--dx",
            "0.02",
            "--set",
            "sheet_pile_problem.pile_thickness=0.04",
            "--t-end",
            "3",
            "--frame-every",
            "0",
            "--backend",
            "cpu",
            // Well past Terzaghi's head from the start: the prism heaves at once.
            "--set",
            "sheet_pile_problem.upstream_level=0.48",
            "--set",
            &format!("failure.stop_after={stop}"),
            "--out",
            d.to_str().unwrap(),
        ])
    };
    let o = run("0.1", &d);
    assert_code(&o, 0, "run");
    let out = text(&o.stdout);
    assert!(out.contains("failure.stop_after past the onset"), "{out}");
    let s = summary(&d);
    let onset = s["failure"]["time_s"].as_f64().unwrap();
    let t_end = s["t_end"].as_f64().unwrap();
    assert_eq!(s["failure"]["stopped_after_onset"], true);
    assert!(
        t_end >= onset + 0.1 - 1e-9 && t_end < 1.0,
        "onset {onset}, end {t_end}"
    );
    let bad = tmp.path().join("bad");
    let o = run("-1", &bad);
    assert_code(&o, 2, "stop_after -1");
    assert!(text(&o.stderr).contains("failure.stop_after"));
    assert!(!bad.exists());
}

#[test]
fn progress_lines_without_a_terminal() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("o");
    let o = seepsph(&[
        "run",
        "cases/hydrostatic.toml",
        "--steps",
        "400",
        "--backend",
        "cpu",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_code(&o, 0, "run");
    let err = text(&o.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert!(!lines.is_empty(), "{err}");
    assert!(lines.len() <= 21, "at most one line per 5 %: {err}");
    assert!(
        lines
            .iter()
            .all(|l| l.contains("steps/s") && l.contains("ETA")),
        "{err}"
    );
    assert!(lines.last().unwrap().contains("(100 %)"), "{err}");
}

/// `seepsph new sheet-pile`: a case of the problem by its quantities, checked and run, its
/// derived regions saturating the soil under the pile's tip (no dry seam).
#[test]
fn new_sheet_pile_case_with_a_7_cm_embedment() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("pile7.toml");
    let cs = case.to_str().unwrap();
    let o = seepsph(&[
        "new",
        "sheet-pile",
        "--embedment",
        "0.07",
        "--name",
        "pile7",
        "--out",
        cs,
    ]);
    assert_code(&o, 0, "new");
    let c = seepsph::case::load_validated(&case).unwrap();
    let p = c.sheet_pile.as_ref().unwrap();
    assert_eq!((p.embedment, p.x, p.thickness), (0.07, 0.45, 0.02));
    // The water on each side, split at the pile's centre, so the ground under the tip is
    // saturated: no dry seam.
    let w = &c.water.as_ref().unwrap().regions;
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].x[1] == 0.45 && w[1].x[0] == 0.45, "{w:?}");
    let st = seepsph::sim::setup(&c).state;
    assert!(seepsph::case::geometry::dry_seams(&st, c.resolution.dx).is_empty());
    let o = seepsph(&["check", cs]);
    assert_code(&o, 0, "check");
    assert!(!text(&o.stderr).contains("dry seam"), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("embedment D = 0.07 m"));
    // The file exists: refused without --force; a bad value is refused and nothing written.
    assert_code(&seepsph(&["new", "sheet-pile", "--out", cs]), 2, "exists");
    let bad = tmp.path().join("bad.toml");
    let o = seepsph(&[
        "new",
        "sheet-pile",
        "--embedment",
        "0.3",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_code(&o, 2, "too deep");
    assert!(
        text(&o.stderr).contains("sheet_pile_problem.embedment"),
        "{}",
        text(&o.stderr)
    );
    assert!(!bad.exists());
    // Explicit regions with the problem: one description only.
    let both = std::fs::read_to_string(&case).unwrap()
        + "\n[sheet_pile]\nx = 0.45\nthickness = 0.01\ntop = 0.5\nembedment = 0.05\n";
    let both_path = tmp.path().join("both.toml");
    std::fs::write(&both_path, both).unwrap();
    let o = seepsph(&["check", both_path.to_str().unwrap()]);
    assert_code(&o, 2, "both");
    assert!(text(&o.stderr).contains("must not be given with [sheet_pile_problem]"));
}
