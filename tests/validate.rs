//! `seepsph validate` through the library: a quick case end to end (table, validation.json,
//! plot), bad input, and a case that cannot be measured reported as a failure.

use seepsph::validate::{self, Backend, Options};
use std::path::PathBuf;

fn opts(out: PathBuf, root: PathBuf) -> Options {
    Options {
        backend: Backend::Cpu,
        gpu: Default::default(),
        out,
        quick: true,
        fine: false,
        root,
        integrator: None,
        drag: None,
        cfl: None,
        soil_gradient: None,
        delta_form: None,
        reorder: None,
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `--integrator predictor_corrector` runs the case with the scheme that is not the default
/// (two force evaluations per step), reports the choice, and the column still settles
/// within the hydrostatic tolerance.
#[test]
fn hydrostatic_quick_with_the_predictor_corrector() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = opts(dir.path().join("v"), root());
    o.integrator = Some("predictor_corrector".into());
    let r = validate::run_cases(&["hydrostatic".into()], &o).expect("runs");
    let c = &r.cases[0];
    assert_eq!(c.status, "ok");
    let l2 = &c.checks[0];
    assert!(l2.measured > 0.0 && l2.measured <= 0.02, "{l2:?}");
    assert!(c.pass, "{:?}", c.checks);
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("v/validation.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(j["integrator"], "predictor_corrector");
    assert_eq!(j["drag"], "as in the case files");
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("v/hydrostatic/run/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        s["integrator"], "predictor_corrector",
        "summary.json names the integrator"
    );
    assert_eq!(s["drag"], "explicit", "summary.json names the drag");
}

#[test]
fn hydrostatic_quick_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let o = opts(dir.path().join("v"), root());
    let r = validate::run_cases(&["hydrostatic".into()], &o).expect("runs");
    assert_eq!(r.cases.len(), 1);
    let c = &r.cases[0];
    assert_eq!(c.status, "ok");
    assert_eq!(c.checks.len(), 2);
    let l2 = &c.checks[0];
    // The measured error is a real number in (0, 2 %]: the pressure is not exact and must be
    // within the tolerance.
    assert!(l2.measured > 0.0 && l2.measured <= 0.02, "{l2:?}");
    assert_eq!(l2.pass, Some(true));
    assert_eq!(c.checks[1].measured, 0.0, "a particle left the tank");
    assert!(c.pass && r.pass && r.passed == 1 && r.failed == 0);
    assert_eq!(c.runs.len(), 1);
    assert!(c.runs[0].particles > 1000 && c.runs[0].steps > 100);
    // The run's own outputs are there.
    assert!(dir.path().join("v/hydrostatic/run/series.csv").is_file());
    assert!(dir.path().join("v/hydrostatic/run/summary.json").is_file());
    // The plot is a PNG of the documented size.
    let png = image::open(dir.path().join("v/hydrostatic.png")).expect("plot");
    assert_eq!((png.width(), png.height()), (900, 600));
    // validation.json has the documented fields.
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("v/validation.json")).unwrap(),
    )
    .unwrap();
    for k in [
        "date", "quick", "fine", "backend", "cases", "passed", "failed", "pass", "wall_s",
    ] {
        assert!(j.get(k).is_some(), "validation.json lacks {k}");
    }
    let jc = &j["cases"][0];
    assert_eq!(jc["name"], "hydrostatic");
    assert_eq!(jc["checks"][0]["error_kind"], "norm");
    assert_eq!(jc["checks"][0]["tolerance"], 0.02);
    assert_eq!(j["backend"], "cpu");
    // The table lists both checks with their result.
    let t = validate::table(&r);
    assert_eq!(t.matches("hydrostatic").count(), 2, "{t}");
    assert!(t.contains("1 of 1 cases pass"), "{t}");
    let md = validate::markdown(&r);
    assert_eq!(md.lines().count(), 4, "{md}");
}

#[test]
fn unknown_case_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let e = validate::run_cases(&["nope".into()], &opts(dir.path().into(), root())).unwrap_err();
    assert!(e.contains("unknown validation case `nope`"), "{e}");
    assert!(e.contains("dam_break"), "{e}");
}

#[test]
fn a_bad_cfl_is_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    for bad in [1.5, 0.0, -0.2, f64::NAN] {
        let mut o = opts(out.clone(), root());
        o.cfl = Some(bad);
        let e = validate::run_cases(&["hydrostatic".into()], &o).unwrap_err();
        assert!(e.contains("`--cfl`") && e.contains("(0, 1)"), "{e}");
        assert!(!out.exists(), "--cfl {bad}: the output folder was created");
    }
}

#[test]
fn a_case_that_cannot_be_measured_fails() {
    // A root whose hydrostatic case file is broken: the case is reported, not skipped.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("cases")).unwrap();
    std::fs::write(dir.path().join("cases/hydrostatic.toml"), "name = 1\n").unwrap();
    let r = validate::run_cases(
        &["hydrostatic".into()],
        &opts(dir.path().join("out"), dir.path().into()),
    )
    .expect("a report");
    assert!(!r.pass && r.failed == 1);
    assert_ne!(r.cases[0].status, "ok");
    assert!(
        r.cases[0].status.contains("hydrostatic.toml"),
        "{}",
        r.cases[0].status
    );
    assert!(validate::table(&r).contains("FAIL"));
}

#[test]
fn check_semantics() {
    use validate::{Check, ErrorKind};
    let c = Check::new("x", 1.04, 1.0, ErrorKind::Relative, Some(0.05), "");
    assert!((c.error - 0.04).abs() < 1e-12 && c.pass == Some(true));
    let c = Check::new("x", 1.06, 1.0, ErrorKind::Relative, Some(0.05), "");
    assert_eq!(c.pass, Some(false));
    let c = Check::new("x", f64::NAN, 1.0, ErrorKind::Relative, Some(0.05), "");
    assert_eq!(c.pass, Some(false), "a missing measurement must fail");
    let c = Check::new("x", 2.0, 1.6, ErrorKind::Ratio, None, "m");
    assert!((c.error - 1.25).abs() < 1e-12 && c.pass.is_none());
}

/// Terzaghi's series against its textbook values (B = 1: U(0.05) = 0.2523, U(0.2) = 0.5041,
/// U(0.5) = 0.7640; u/q = 1 inside at T_v -> 0, 0 at the drained top) and the compressible
/// fluid's load share B at t = 0.
#[test]
fn consolidation_series() {
    use seepsph::validate::consolidation::{excess_pressure, settlement_ratio};
    for (t, u) in [(0.05, 0.2523), (0.2, 0.5041), (0.5, 0.7640)] {
        let got = settlement_ratio(0.0, t, 1.0);
        assert!((got - u).abs() < 5e-4, "U({t}) = {got}, textbook {u}");
    }
    assert!((excess_pressure(0.5, 1e-6, 1.0) - 1.0).abs() < 1e-2);
    assert!(excess_pressure(0.0, 0.2, 1.0).abs() < 1e-12);
    assert!((excess_pressure(0.5, 1e-6, 0.95) - 0.95).abs() < 1e-2);
    assert!((settlement_ratio(0.0, 0.0, 0.95) - 0.05).abs() < 2e-3);
    // Drained at the end: the point at depth z0 sinks by the compression below it, 1 - z0/H.
    assert!((settlement_ratio(0.3, 10.0, 1.0) - 0.7).abs() < 1e-6);
    assert!(excess_pressure(1.0, 3.0, 1.0) < 1e-2);
    // The midplane at T_v = 0.2 (a tabulated isochrone: 0.5 z/H from the top, about 0.47 q...)
    // is checked against the series' own first term instead: 4/pi sin(pi/4) e^(-pi^2/4 0.2).
    let first = 4.0 / std::f64::consts::PI
        * (std::f64::consts::PI / 4.0).sin()
        * (-std::f64::consts::PI.powi(2) / 4.0 * 0.2).exp();
    assert!((excess_pressure(0.5, 0.2, 1.0) - first).abs() < 0.01);
}

/// `validate --reorder on|off` on the GPU: the column settles within the tolerance either
/// way (on a software adapter the reorder is off unless chosen: this is what a hardware
/// adapter runs), and validation.json and summary.json say which ran.
#[test]
fn gpu_hydrostatic_quick_with_the_reorder_on_and_off() {
    for on in [true, false] {
        let dir = tempfile::tempdir().unwrap();
        let mut o = opts(dir.path().join("v"), root());
        o.backend = Backend::Gpu;
        o.reorder = Some(on);
        let r = validate::run_cases(&["hydrostatic".into()], &o).expect("runs");
        let c = &r.cases[0];
        assert_eq!(c.status, "ok");
        assert!(c.pass, "reorder {on}: {:?}", c.checks);
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("v/validation.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(j["cases"][0]["runs"][0]["gpu_reorder"], on, "{j}");
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("v/hydrostatic/run/summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(s["gpu_reorder"], on, "summary.json");
    }
    // The CPU path writes no such field.
    let dir = tempfile::tempdir().unwrap();
    validate::run_cases(&["hydrostatic".into()], &opts(dir.path().join("v"), root())).unwrap();
    let s = std::fs::read_to_string(dir.path().join("v/hydrostatic/run/summary.json")).unwrap();
    assert!(!s.contains("gpu_reorder"), "{s}");
}
