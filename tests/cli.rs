//! The command line's output contract (summary.json, series.csv) and exit codes (0 ok, 1 failed
//! run, 2 bad input), exercised through the built binary on small, short runs.
//!
//! Every run here is a few tens to a few hundred steps of a small case, so the whole file takes
//! a few seconds in release. Runs start in the crate root so `cases/...` paths resolve as a
//! user would type them.

mod common;
use common::{assert_code, root, seepsph, text};
use seepsph::physics::KIND_WATER;
use seepsph::{case, sim};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The documented columns of series.csv (`seepsph::output::SERIES_COLUMNS`), written out so
/// that a change to the constant is caught here too.
const HEADER: &str = "t,dt,step,ke_water,ke_soil,vmax_water,vmax_soil,mass_water,mass_soil,\
                      n_water,n_soil,level_up,level_down,head_difference,uplift,uplift_rate,\
                      mass_in,mass_out,mass_sediment,uplift_upstream,mass_under_pile";

// ---------------------------------------------------------------------------------------------
// Running the binary.

/// `seepsph run CASE --out DIR EXTRA...`; returns the process output.
fn run(case: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run".to_string(),
        case.display().to_string(),
        "--out".to_string(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    seepsph(&a)
}

/// A run that must succeed; returns (summary.json, series.csv text).
#[track_caller]
fn run_ok(case: &str, out: &Path, extra: &[&str]) -> (Value, String) {
    let o = run(Path::new(case), out, extra);
    assert_code(&o, 0, &format!("run {case} {extra:?}"));
    (summary(out), series_text(out))
}

#[track_caller]
fn summary(dir: &Path) -> Value {
    let p = dir.join("summary.json");
    let s = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&s).unwrap_or_else(|e| panic!("{}: not JSON: {e}\n{s}", p.display()))
}

#[track_caller]
fn series_text(dir: &Path) -> String {
    let p = dir.join("series.csv");
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A shipped case with `edit` applied to its text, written into `dir`.
fn edited_case(dir: &Path, name: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
    let src = std::fs::read_to_string(root().join("cases").join(name)).unwrap();
    let new = edit(src.clone());
    assert_ne!(new, src, "the edit of {name} changed nothing");
    let p = dir.join(name);
    std::fs::write(&p, new).unwrap();
    p
}

/// dam_break with a row of series.csv every 1e-4 s (about every two steps), so that a short
/// run has many rows to compare. The shipped 0.01 s interval gives a 50-step run one row.
fn dense_dam_break(dir: &Path) -> PathBuf {
    edited_case(dir, "dam_break.toml", |s| {
        s.replace("output_interval = 0.01", "output_interval = 1.0e-4")
    })
}

// ---------------------------------------------------------------------------------------------
// series.csv

struct Series {
    header: String,
    rows: Vec<Vec<String>>,
}

impl Series {
    fn col(&self, name: &str) -> usize {
        self.header
            .split(',')
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {}", self.header))
    }
    fn raw(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }
    fn num(&self, row: usize, name: &str) -> f64 {
        let s = self.raw(row, name);
        s.parse()
            .unwrap_or_else(|e| panic!("row {row} {name} = {s:?}: not a number: {e}"))
    }
    fn last(&self) -> usize {
        self.rows.len() - 1
    }
}

/// Parse series.csv and check what holds for every run: the exact header, rows of the same
/// width, numbers in every field, t starting at 0 and non-decreasing, step non-decreasing,
/// constant water and soil mass and counts (particles are never created or destroyed).
#[track_caller]
fn parse_series(csv: &str) -> Series {
    assert!(csv.ends_with('\n'), "series.csv must end with a newline");
    let mut lines = csv.lines();
    let header = lines.next().expect("series.csv has a header").to_string();
    assert_eq!(header, HEADER, "series.csv header");
    assert_eq!(
        header,
        seepsph::output::SERIES_COLUMNS.join(","),
        "header = SERIES_COLUMNS"
    );
    let width = header.split(',').count();
    let rows: Vec<Vec<String>> = lines
        .enumerate()
        .map(|(i, l)| {
            let r: Vec<String> = l.split(',').map(str::to_string).collect();
            assert_eq!(r.len(), width, "row {i} has {} fields: {l:?}", r.len());
            r
        })
        .collect();
    assert!(!rows.is_empty(), "series.csv has no rows:\n{csv}");
    let s = Series { header, rows };
    for i in 0..s.rows.len() {
        for name in HEADER.split(',') {
            let v = s.raw(i, name);
            if name == "step" || name == "n_water" || name == "n_soil" {
                v.parse::<u64>()
                    .unwrap_or_else(|e| panic!("row {i} {name} = {v:?}: not an integer: {e}"));
            } else {
                // `nan` is the documented spelling of an undefined quantity.
                let x: f64 = v
                    .parse()
                    .unwrap_or_else(|e| panic!("row {i} {name} = {v:?}: not a number: {e}"));
                assert!(
                    x.is_finite() || v == "nan",
                    "row {i} {name} = {v:?}: only finite numbers or `nan`"
                );
            }
        }
    }
    assert_eq!(s.num(0, "t"), 0.0, "first row is t = 0");
    assert_eq!(s.raw(0, "step"), "0", "first row is step 0");
    for i in 1..s.rows.len() {
        assert!(
            s.num(i, "t") >= s.num(i - 1, "t"),
            "t decreases at row {i}: {} -> {}",
            s.num(i - 1, "t"),
            s.num(i, "t")
        );
        assert!(
            s.num(i, "step") >= s.num(i - 1, "step"),
            "step decreases at row {i}"
        );
        for c in ["mass_water", "mass_soil", "n_water", "n_soil"] {
            assert_eq!(s.raw(i, c), s.raw(0, c), "{c} changes at row {i}");
        }
    }
    s
}

// ---------------------------------------------------------------------------------------------
// summary.json

#[track_caller]
fn get<'a>(v: &'a Value, key: &str) -> &'a Value {
    v.get(key)
        .unwrap_or_else(|| panic!("summary.json lacks `{key}`:\n{v:#}"))
}

#[track_caller]
fn f(v: &Value, key: &str) -> f64 {
    let x = get(v, key);
    x.as_f64()
        .unwrap_or_else(|| panic!("`{key}` = {x} is not a number"))
}

#[track_caller]
fn u(v: &Value, key: &str) -> u64 {
    let x = get(v, key);
    x.as_u64()
        .unwrap_or_else(|| panic!("`{key}` = {x} is not a non-negative integer"))
}

#[track_caller]
fn s<'a>(v: &'a Value, key: &str) -> &'a str {
    let x = get(v, key);
    x.as_str()
        .unwrap_or_else(|| panic!("`{key}` = {x} is not a string"))
}

/// Every documented field of summary.json with its type; returns nothing, panics on the first
/// missing or mistyped field. Values specific to a run are checked by the callers.
#[track_caller]
fn check_summary_shape(v: &Value) {
    assert!(v.is_object(), "summary.json is an object");
    s(v, "case");
    s(v, "case_file");
    s(v, "backend");
    let a = get(v, "adapter");
    s(a, "name");
    s(a, "backend");
    assert!(u(v, "threads") >= 1, "threads >= 1");
    let p = get(v, "particles");
    let kinds = ["water", "soil", "wall", "pile", "grid", "idle"];
    let sum: u64 = kinds.iter().map(|k| u(p, k)).sum();
    assert_eq!(u(p, "total"), sum, "particles.total = sum of kinds: {p}");
    assert!(f(v, "dx") > 0.0);
    assert!(f(v, "h") > 0.0);
    u(v, "steps");
    let t_end = f(v, "t_end");
    assert!(t_end.is_finite() && t_end >= 0.0, "t_end = {t_end}");
    assert!(f(v, "wall_s") >= 0.0);
    assert!(f(v, "particle_steps_per_s") >= 0.0);
    let (lo, hi) = (f(v, "dt_min"), f(v, "dt_max"));
    assert!(lo >= 0.0 && lo <= hi, "dt_min {lo} <= dt_max {hi}");
    s(v, "status");
    let d = get(v, "derived");
    assert!(d.is_object(), "derived is an object: {d}");
    for k in ["h", "support", "c_water", "tait_b", "dt_cfl", "dt_initial"] {
        f(d, k);
    }
    for k in ["bulk_modulus_rule", "coupling"] {
        s(d, k);
    }
    // Infinite limits (no drag, no viscosity) serialise as null; present either way.
    for k in ["dt_viscous", "dt_drag"] {
        let x = get(d, k);
        assert!(x.is_number() || x.is_null(), "derived.{k} = {x}");
    }
    assert!(v.get("failure").is_some(), "summary.json lacks `failure`");
}

// ---------------------------------------------------------------------------------------------
// 1. A plain run: exit 0, both files, every field.

#[test]
fn run_writes_summary_and_series() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run(
        Path::new("cases/dam_break.toml"),
        &out,
        &["--backend", "cpu", "--steps", "30"],
    );
    assert_code(&o, 0, "dam_break --steps 30");
    assert!(out.join("summary.json").is_file());
    assert!(out.join("series.csv").is_file());
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("dam_break: 30 steps"),
        "stdout reports the run: {stdout}"
    );

    let v = summary(&out);
    check_summary_shape(&v);
    assert_eq!(s(&v, "case"), "dam_break");
    assert_eq!(s(&v, "case_file"), "cases/dam_break.toml");
    assert_eq!(s(&v, "backend"), "cpu");
    assert_eq!(s(get(&v, "adapter"), "backend"), "cpu");
    let threads = u(&v, "threads");
    assert!(
        s(get(&v, "adapter"), "name").contains(&format!("{threads} threads")),
        "adapter name names the thread count: {}",
        get(&v, "adapter")
    );
    let p = get(&v, "particles");
    assert!(u(p, "water") > 0 && u(p, "wall") > 0);
    assert_eq!(u(p, "soil") + u(p, "pile") + u(p, "grid"), 0, "water only");
    assert_eq!(f(&v, "dx"), 0.005);
    assert_eq!(f(&v, "h"), 0.0075);
    assert_eq!(u(&v, "steps"), 30);
    let t_end = f(&v, "t_end");
    assert!(t_end > 0.0 && t_end < 0.4, "t_end = {t_end}");
    assert!(f(&v, "wall_s") > 0.0);
    assert!(f(&v, "particle_steps_per_s") > 0.0);
    let (lo, hi) = (f(&v, "dt_min"), f(&v, "dt_max"));
    assert!(lo > 0.0 && lo <= hi, "dt_min {lo}, dt_max {hi}");
    // 30 steps of dt_min..dt_max make t_end.
    assert!(
        30.0 * lo <= t_end * (1.0 + 1e-9) && t_end <= 30.0 * hi * (1.0 + 1e-9),
        "t_end {t_end} vs 30 x [{lo}, {hi}]"
    );
    assert_eq!(s(&v, "status"), "ok");
    let d = get(&v, "derived");
    assert!(f(d, "c_water") > 0.0);
    assert_eq!(f(d, "h"), 0.0075);
    assert!(get(&v, "failure").is_null(), "failure is null on success");

    let ser = parse_series(&series_text(&out));
    // The shipped interval is 0.01 s and 30 steps reach about 0.002 s: the t = 0 row and
    // the final state.
    assert!(ser.num(ser.last(), "t") <= t_end);
    assert_eq!(ser.raw(0, "n_water"), u(p, "water").to_string());
    assert_eq!(ser.raw(0, "n_soil"), "0");
    // Particle mass rho0 dx^2 is held in f32.
    let m = ser.num(0, "n_water") * 1000.0 * 0.005 * 0.005;
    assert!(
        (ser.num(0, "mass_water") - m).abs() <= 1e-6 * m,
        "mass_water {} vs n_water rho0 dx^2 = {m}",
        ser.num(0, "mass_water")
    );
}

/// The same checks on a run with many rows (dense output), so that "every row" means
/// something: t and step advance, masses stay constant, the water moves.
#[test]
fn series_rows_of_a_longer_run() {
    let dir = tempfile::tempdir().unwrap();
    let case = dense_dam_break(dir.path());
    let out = dir.path().join("out");
    let (v, csv) = run_ok(case.to_str().unwrap(), &out, &["--steps", "60"]);
    check_summary_shape(&v);
    let ser = parse_series(&csv);
    assert!(ser.rows.len() >= 20, "{} rows", ser.rows.len());
    let last = ser.last();
    assert!(ser.num(last, "t") > 0.0);
    assert!(ser.num(last, "t") <= f(&v, "t_end") * (1.0 + 1e-9));
    assert!(ser.num(last, "step") <= u(&v, "steps") as f64);
    assert!(ser.num(last, "ke_water") > 0.0, "the column collapses");
    assert!(ser.num(last, "vmax_water") > 0.0);
    for i in 1..ser.rows.len() {
        assert!(
            ser.num(i, "dt") > 0.0,
            "row {i}: dt of the step that ended there"
        );
        assert!(ser.num(i, "t") > ser.num(i - 1, "t"), "row {i}: t advances");
    }
}

// ---------------------------------------------------------------------------------------------
// 2. --t-end: the run lands on it.

#[test]
fn t_end_override_lands_on_t_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (v, csv) = run_ok("cases/hydrostatic.toml", &out, &["--t-end", "0.02"]);
    check_summary_shape(&v);
    assert_eq!(s(&v, "status"), "ok");
    let ser = parse_series(&csv);
    let t_last = ser.num(ser.last(), "t");
    assert!(
        (t_last - 0.02).abs() <= 1e-9 * 0.02,
        "last row t = {t_last}, want 0.02"
    );
    let t_end = f(&v, "t_end");
    assert!(
        (t_end - 0.02).abs() <= 1e-9 * 0.02,
        "summary t_end = {t_end}, want 0.02"
    );
    // 0.02 is one output interval: rows at 0 and 0.02 only.
    assert_eq!(ser.rows.len(), 2, "{csv}");
}

/// BUG (src/sim.rs `run` with src/cpu/mod.rs `step`): the step that should land on t_end
/// falls short of it by the f32 rounding of the capped dt (`.min(dt_cap as f32)`, a few
/// 1e-12 s), which is more than the loop's `eps = 1e-12`, so the loop takes one more "sliver"
/// step of ~3e-12 s. Seen on `run cases/hydrostatic.toml --t-end 0.02`: the last row is
/// step 162, summary.json says 163 steps and dt_min = 3.2e-12. The same happens at every
/// output time when `1e-9 * output_interval` is below the rounding (e.g. output_interval =
/// 1e-4: dt_min = 1.4e-12).
#[test]
fn landing_on_t_end_takes_no_sliver_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (v, csv) = run_ok("cases/hydrostatic.toml", &out, &["--t-end", "0.02"]);
    let ser = parse_series(&csv);
    let last_step = ser.num(ser.last(), "step") as u64;
    assert_eq!(
        u(&v, "steps"),
        last_step,
        "summary steps vs the step of the row at t_end"
    );
    let (lo, hi) = (f(&v, "dt_min"), f(&v, "dt_max"));
    assert!(lo > 1e-3 * hi, "dt_min {lo} is a sliver of dt_max {hi}");
}

// ---------------------------------------------------------------------------------------------
// 3. Probes: finite in kodaka2001 (a pile gives default probes), nan without them.

#[test]
fn probes_are_finite_with_a_pile_and_nan_without() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("kodaka");
    let (v, csv) = run_ok("cases/kodaka2001.toml", &out, &["--steps", "20"]);
    check_summary_shape(&v);
    assert_eq!(u(&v, "steps"), 20);
    let p = get(&v, "particles");
    assert!(u(p, "water") > 0 && u(p, "soil") > 0 && u(p, "pile") > 0);
    let ser = parse_series(&csv);
    for i in 0..ser.rows.len() {
        for c in ["level_up", "level_down", "head_difference", "uplift"] {
            let raw = ser.raw(i, c);
            assert_ne!(raw, "nan", "kodaka2001 row {i}: {c} is nan");
            assert!(ser.num(i, c).is_finite(), "row {i}: {c} = {raw}");
        }
    }
    // 0.30 m upstream, 0.20 m downstream at t = 0.
    assert!((ser.num(0, "level_up") - 0.30).abs() < 0.005);
    assert!((ser.num(0, "level_down") - 0.20).abs() < 0.005);
    let hd = ser.num(0, "head_difference");
    assert!((hd - 0.10).abs() < 0.005, "head difference at t = 0: {hd}");
    assert_eq!(ser.num(0, "uplift"), 0.0, "no uplift at t = 0");
    let hd_check = ser.num(0, "level_up") - ser.num(0, "level_down");
    assert!((hd - hd_check).abs() < 1e-8, "head_difference = up - down");

    let out = dir.path().join("dam");
    let (_, csv) = run_ok("cases/dam_break.toml", &out, &["--steps", "20"]);
    let ser = parse_series(&csv);
    for i in 0..ser.rows.len() {
        for c in ["level_up", "level_down", "head_difference", "uplift"] {
            assert_eq!(
                ser.raw(i, c),
                "nan",
                "dam_break row {i}: {c} without probes"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 4. --dx changes the particle counts, in `check` and in `run` alike.

/// The counts from `check`'s "particles" line: [water, soil, wall, pile, grid, idle, total].
#[track_caller]
fn check_counts(stdout: &str) -> [u64; 7] {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("particles"))
        .unwrap_or_else(|| panic!("no particles line in:\n{stdout}"));
    let mut c = [0u64; 7];
    for (i, k) in [
        "water ", "soil ", "wall ", "pile ", "grid ", "idle ", "total ",
    ]
    .iter()
    .enumerate()
    {
        let at = line
            .find(k)
            .unwrap_or_else(|| panic!("no `{k}` in {line:?}"))
            + k.len();
        let digits: String = line[at..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        c[i] = digits
            .parse()
            .unwrap_or_else(|e| panic!("{k} in {line:?}: {e}"));
    }
    assert_eq!(c[..6].iter().sum::<u64>(), c[6], "total in {line:?}");
    c
}

#[test]
fn dx_override_changes_particle_counts() {
    let fine = seepsph(&["check", "cases/dam_break.toml"]);
    assert_code(&fine, 0, "check dam_break");
    let coarse = seepsph(&["check", "cases/dam_break.toml", "--dx", "0.01"]);
    assert_code(&coarse, 0, "check dam_break --dx 0.01");
    let (fine, coarse) = (
        check_counts(&text(&fine.stdout)),
        check_counts(&text(&coarse.stdout)),
    );
    // Half the spacing: about four times the water (0.146 x 0.292 m at dx 0.005: 29 x 58).
    assert_eq!(fine[0], 29 * 58);
    assert!(coarse[0] < fine[0], "coarse {coarse:?} vs fine {fine:?}");
    assert!(
        (3.5..4.5).contains(&(fine[0] as f64 / coarse[0] as f64)),
        "water ratio {fine:?} / {coarse:?}"
    );
    assert!(coarse[2] < fine[2], "fewer wall particles too");

    // `run --dx` builds the same particles that `check --dx` reports.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (v, _) = run_ok(
        "cases/dam_break.toml",
        &out,
        &["--dx", "0.01", "--steps", "5"],
    );
    assert_eq!(f(&v, "dx"), 0.01);
    assert_eq!(f(&v, "h"), 0.015);
    let p = get(&v, "particles");
    let got = [
        u(p, "water"),
        u(p, "soil"),
        u(p, "wall"),
        u(p, "pile"),
        u(p, "grid"),
        u(p, "idle"),
        u(p, "total"),
    ];
    assert_eq!(got, coarse, "run --dx 0.01 counts vs check --dx 0.01");
}

// ---------------------------------------------------------------------------------------------
// 5. `check` prints the derived constants.

#[test]
fn check_prints_derived_constants() {
    for case in [
        "cases/dam_break.toml",
        "cases/hydrostatic.toml",
        "cases/kodaka2001.toml",
    ] {
        let o = seepsph(&["check", case]);
        assert_code(&o, 0, &format!("check {case}"));
        let out = text(&o.stdout);
        for needle in ["c0 = ", "dt0 = ", "particles", "h = ", "t_end = "] {
            assert!(
                out.contains(needle),
                "check {case}: no {needle:?} in:\n{out}"
            );
        }
        // The default delta-SPH form, and what it is without soil.
        let form = if case.contains("kodaka") {
            "delta-SPH 0.1 (renormalised_in_soil)"
        } else {
            "delta-SPH 0.1 (hydrostatic: no soil)"
        };
        assert!(out.contains(form), "check {case}: no {form:?} in:\n{out}");
        check_counts(&out);
    }
    let o = seepsph(&["check", "cases/kodaka2001.toml"]);
    let out = text(&o.stdout);
    assert!(
        out.contains("critical gradient i_c = 0.8900"),
        "kodaka2001 i_c:\n{out}"
    );
    assert!(out.contains("c_soil = "), "soil constants:\n{out}");
    assert!(
        !out.contains("warning"),
        "the shipped flagship warns:\n{out}"
    );
}

/// The leapfrog above its largest stable cfl: `check` and `run` warn and name the way out;
/// the staggered leapfrog (the default) and the predictor-corrector at the same cfl do not.
#[test]
fn a_leapfrog_cfl_above_its_stable_range_is_warned_of() {
    let leapfrog = "run.integrator=leapfrog";
    let o = seepsph(&[
        "check",
        "cases/hydrostatic.toml",
        "--set",
        "run.cfl=0.7",
        "--set",
        leapfrog,
    ]);
    assert_code(&o, 0, "check at cfl 0.7");
    let out = text(&o.stdout);
    assert!(
        out.contains("warning         run.cfl = 0.7 is above 0.5")
            && out.contains("run.integrator = \"staggered\""),
        "{out}"
    );
    for quiet in [None, Some("run.integrator=predictor_corrector")] {
        let mut args = vec!["check", "cases/hydrostatic.toml", "--set", "run.cfl=0.7"];
        if let Some(q) = quiet {
            args.extend(["--set", q]);
        }
        let o = seepsph(&args);
        assert!(!text(&o.stdout).contains("warning"), "{}", text(&o.stdout));
    }
    let dir = tempfile::tempdir().unwrap();
    let o = seepsph(&[
        "run",
        "cases/hydrostatic.toml",
        "--set",
        leapfrog,
        "--set",
        "run.cfl=0.7",
        "--steps",
        "2",
        "--backend",
        "cpu",
        "--frame-every",
        "0",
        "--out",
        dir.path().join("r").to_str().unwrap(),
    ]);
    assert_code(&o, 0, "run at cfl 0.7, two steps");
    assert!(
        text(&o.stderr).contains("warning: run.cfl = 0.7 is above 0.5"),
        "{}",
        text(&o.stderr)
    );
}

/// At k = 1e-6 m/s the explicit drag sets dt0 (2.4e-7 s); with `run.drag = "implicit"` the
/// drag's time scale is shown as not limiting and dt0 is the CFL step.
#[test]
fn check_shows_the_implicit_drag_as_not_limiting() {
    let dt0 = |out: &str| -> (f64, f64) {
        let line = out.lines().find(|l| l.starts_with("time step")).unwrap();
        let num = |key: &str| -> f64 {
            let rest = &line[line.find(key).unwrap() + key.len()..];
            rest.split([' ', ',', ')']).next().unwrap().parse().unwrap()
        };
        (num("dt0 = "), num("CFL "))
    };
    let args = [
        "check",
        "cases/darcy_steady.toml",
        "--set",
        "soil.permeability=1e-6",
    ];
    let o = seepsph(&args);
    assert_code(&o, 0, "check explicit");
    let (dt, cfl) = dt0(&text(&o.stdout));
    assert!(dt < 0.01 * cfl, "explicit: dt0 {dt} CFL {cfl}");
    let o = seepsph(&[&args[..], &["--set", "run.drag=implicit"]].concat());
    assert_code(&o, 0, "check implicit");
    let out = text(&o.stdout);
    assert!(out.contains("implicit, not limiting"), "{out}");
    let (dt, cfl) = dt0(&out);
    assert_eq!(dt, cfl, "implicit: dt0 is the CFL step");
}

// ---------------------------------------------------------------------------------------------
// 6. A run that fails: exit 1, the error in stderr and in summary.json, series.csv kept.

/// Water with a sound speed of 1 cm/s barely resists compression: the column sinks through
/// the floor's dynamic boundary particles and leaves the tank in about 30 steps. Every value
/// is a valid case input.
const LEAKY: &str = r#"
name = "leaky"
description = "water too soft to be held by the walls: sinks through the floor"
[tank]
width = 0.2
height = 0.2
[resolution]
dx = 0.01
[water]
sound_speed = 0.01
regions = [ { x = [0.0, 0.1], y = [0.0, 0.1] } ]
[run]
t_end = 10.0
"#;

#[test]
fn failed_run_exits_1_and_reports_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("leaky.toml");
    std::fs::write(&case, LEAKY).unwrap();
    let out = dir.path().join("out");
    let o = run(&case, &out, &["--steps", "500"]);
    assert_code(&o, 1, "leaky run");
    let stderr = text(&o.stderr);
    assert!(stderr.contains("error: run failed: "), "stderr: {stderr}");
    for needle in ["step ", "t = ", "water particle "] {
        assert!(stderr.contains(needle), "stderr lacks {needle:?}: {stderr}");
    }
    // With c0 = 1 cm/s the hydrostatic start is already 3-5 times the rest density, so the
    // density-range check (docs/reliability.md) stops it at the first step.
    assert!(
        stderr.contains("left the tank")
            || stderr.contains("non-finite")
            || stderr.contains("outside the sane range"),
        "stderr names the problem: {stderr}"
    );

    let v = summary(&out);
    check_summary_shape(&v);
    let status = s(&v, "status");
    assert_ne!(status, "ok");
    assert!(
        stderr.contains(status),
        "summary status {status:?} is the error of stderr {stderr:?}"
    );
    let steps = u(&v, "steps");
    assert!(steps > 0 && steps < 500, "failed after {steps} steps");
    assert!(
        status.starts_with(&format!("step {steps}, t = ")),
        "status names the step it failed at ({steps}): {status}"
    );
    // The time in the message is the summary's t_end, to the 6 decimals printed.
    let t_end = f(&v, "t_end");
    assert!(
        status.contains(&format!("t = {t_end:.6} s")),
        "status {status:?} vs t_end {t_end}"
    );

    // series.csv is kept, and its last row is the state that failed.
    let ser = parse_series(&series_text(&out));
    let last = ser.last();
    assert!(ser.rows.len() >= 2);
    assert_eq!(
        ser.num(last, "step") as u64,
        steps,
        "last row is the failed step"
    );
    assert!((ser.num(last, "t") - t_end).abs() <= 1e-9 * t_end);
}

/// The checks behind a failed run, on a state with one bad particle: the error names the
/// step, the time, the kind, the particle and the problem.
#[test]
fn check_state_names_step_time_kind_and_particle() {
    let c = case::parse(LEAKY, "LEAKY").unwrap();
    case::validate(&c).unwrap();
    let mut setup = sim::setup(&c);
    let p = setup.params;
    // LEAKY starts 3-5 times compressed (c0 = 1 cm/s), outside the density range: start
    // these checks from water at its rest density.
    for i in 0..setup.state.len() {
        if setup.state.kind[i] == KIND_WATER {
            setup.state.rho[i] = p.rho0_w;
        }
    }
    seepsph::solver::check_state(&setup.state, &p, 0, 0.0).expect("the initial state is fine");
    let i = setup
        .state
        .kind
        .iter()
        .rposition(|&k| k == KIND_WATER)
        .unwrap();

    let mut st = setup.state.clone();
    st.vel[i].y = f32::NAN;
    let e = seepsph::solver::check_state(&st, &p, 7, 0.0125)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("step 7, t = 0.012500 s: "),
        "names step and time: {e}"
    );
    assert!(
        e.contains(&format!("water particle {i} has a non-finite velocity")),
        "names kind, particle and field: {e}"
    );

    let mut st = setup.state.clone();
    st.pos[i].y = -1.0;
    let e = seepsph::solver::check_state(&st, &p, 12, 0.5)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("step 12, t = 0.500000 s: "), "{e}");
    assert!(
        e.contains(&format!("water particle {i} left the tank at (")),
        "{e}"
    );
}

/// With several bad particles the check (run in parallel) names the first in index order,
/// every time: the message does not depend on which thread found one first.
#[test]
fn check_state_names_the_first_bad_particle_in_index_order() {
    let c = case::parse(LEAKY, "LEAKY").unwrap();
    let mut setup = sim::setup(&c);
    let p = setup.params;
    for i in 0..setup.state.len() {
        if setup.state.kind[i] == KIND_WATER {
            setup.state.rho[i] = p.rho0_w;
        }
    }
    let water: Vec<usize> = (0..setup.state.len())
        .filter(|&i| setup.state.kind[i] == KIND_WATER)
        .collect();
    let (first, last) = (water[water.len() / 3], *water.last().unwrap());
    let mut st = setup.state.clone();
    st.pos[last].x = f32::NAN;
    st.vel[first].x = f32::INFINITY;
    let id = st.id[first];
    for _ in 0..20 {
        let e = seepsph::solver::check_state(&st, &p, 1, 0.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("water particle {id} has a non-finite velocity")),
            "want particle {id} (index {first}), the first bad one: {e}"
        );
    }
}

/// PROBABLE BUG (src/cpu/mod.rs `check_state`): the particle named in a StepError is its
/// current array index `i`, but the solver reorders particles every REORDER_EVERY steps
/// (starting at step 0), so the index is not the particle's stable number `State::id`, and
/// a user cannot match "water particle 57" to anything in the case. Here the particle with
/// id k sits at index n-1-k.
#[test]
fn check_state_names_the_stable_particle_id() {
    let c = case::parse(LEAKY, "LEAKY").unwrap();
    let setup = sim::setup(&c);
    let mut st = setup.state.clone();
    let n = st.len();
    let reversed: Vec<u32> = (0..n as u32).rev().collect();
    st.permute(&reversed);
    let i = st.kind.iter().position(|&k| k == KIND_WATER).unwrap();
    let id = st.id[i];
    assert_ne!(id as usize, i);
    st.pos[i].x = f32::NAN;
    let e = seepsph::solver::check_state(&st, &setup.params, 3, 0.1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("water particle {id} ")),
        "want the stable id {id} (index {i}): {e}"
    );
}

// ---------------------------------------------------------------------------------------------
// 7. Determinism: same inputs, same bytes, whatever the thread count.

#[test]
fn runs_are_deterministic_across_repeats_and_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let case = dense_dam_break(dir.path());
    let case = case.to_str().unwrap();
    let go = |name: &str, extra: &[&str]| {
        let mut args = vec!["--steps", "50"];
        args.extend_from_slice(extra);
        run_ok(case, &dir.path().join(name), &args)
    };
    let (a, csv_a) = go("a", &[]);
    let (b, csv_b) = go("b", &[]);
    let (one, csv_one) = go("one", &["--threads", "1"]);
    let (two, csv_two) = go("two", &["--threads", "2"]);
    assert_eq!(u(&one, "threads"), 1);
    assert_eq!(u(&two, "threads"), 2);
    assert!(
        parse_series(&csv_a).rows.len() >= 15,
        "dense output gives many rows to compare"
    );
    assert!(
        csv_a == csv_b,
        "two default runs differ:\n{csv_a}\n---\n{csv_b}"
    );
    assert!(
        csv_one == csv_two,
        "--threads 1 and --threads 2 differ:\n{csv_one}\n---\n{csv_two}"
    );
    assert!(csv_a == csv_one, "default and --threads 1 differ");
    // The end state's time and the dt range are bitwise equal too.
    for k in ["steps", "t_end", "dt_min", "dt_max"] {
        for (name, v) in [("b", &b), ("one", &one), ("two", &two)] {
            assert_eq!(get(&a, k), get(v, k), "summary {k}: a vs {name}");
        }
    }

    // The shipped case as such (its 0.01 s interval gives the t = 0 row only at 50 steps).
    let (_, x) = run_ok(
        "cases/dam_break.toml",
        &dir.path().join("x"),
        &["--steps", "50"],
    );
    let (_, y) = run_ok(
        "cases/dam_break.toml",
        &dir.path().join("y"),
        &["--steps", "50", "--threads", "1"],
    );
    assert!(x == y, "shipped dam_break: default vs --threads 1");
}

// ---------------------------------------------------------------------------------------------
// 8. Bad command-line values: exit 2 with a message, nothing written.

#[test]
fn zero_steps_or_threads_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, args) in [
        ("--steps", ["--steps", "0"]),
        ("--threads", ["--threads", "0"]),
    ] {
        let out = dir.path().join(flag.trim_start_matches('-'));
        let o = run(Path::new("cases/dam_break.toml"), &out, &args);
        assert_code(&o, 2, &format!("{flag} 0"));
        let stderr = text(&o.stderr);
        assert!(
            stderr.starts_with("error: ")
                && stderr.contains(&format!("`{flag}` = 0"))
                && stderr.contains("at least 1"),
            "{flag} 0: message {stderr:?}"
        );
        assert!(!out.exists(), "{flag} 0 must write nothing");
    }
}

/// `validate --reorder on|off --backend cpu`: the option would change nothing on the CPU
/// path, so it is refused (exit 2, naming it), and nothing is written.
#[test]
fn validate_reorder_with_the_cpu_backend_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    for value in ["on", "off"] {
        let o = seepsph(&[
            "validate",
            "hydrostatic",
            "--quick",
            "--backend",
            "cpu",
            "--reorder",
            value,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_code(&o, 2, &format!("--reorder {value} --backend cpu"));
        let stderr = text(&o.stderr);
        assert!(
            stderr.starts_with("error: ")
                && stderr.contains("`--reorder`")
                && stderr.contains("`--backend cpu`"),
            "message {stderr:?}"
        );
        assert!(
            !out.exists(),
            "--reorder {value} --backend cpu must write nothing"
        );
    }
}

/// `bench --passes --json`: the documented fields, every pass of a step in step order with a
/// positive time, and the pass table on stdout.
#[test]
fn bench_json_has_the_documented_fields_and_passes() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = seepsph(&[
        "bench",
        "--case",
        "cases/hydrostatic.toml",
        "--steps",
        "3",
        "--backend",
        "cpu",
        "--passes",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "bench failed: {}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("calls/step") && stdout.contains("density_strain_rate"),
        "no pass table on stdout:\n{stdout}"
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["case"], "hydrostatic");
    let r = &v["results"][0];
    for key in [
        "backend",
        "adapter",
        "dx",
        "particles",
        "steps",
        "wall_s",
        "particle_steps_per_s",
        "integrator",
        "force_evaluations_per_step",
        "drag",
    ] {
        assert!(!r[key].is_null(), "results[0].{key} missing: {r}");
    }
    assert_eq!(r["steps"], 3);
    assert_eq!(r["drag"], "explicit");
    // The GPU's batch and reorder fields are left out for the CPU.
    for key in [
        "host_record_us_per_step",
        "batches_ahead_share",
        "gpu_reorder",
    ] {
        assert!(r[key].is_null(), "results[0].{key} on the CPU: {r}");
    }
    let passes = r["passes"].as_array().expect("results[0].passes");
    let names: Vec<&str> = passes.iter().map(|p| p["pass"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "grid",
            "density_strain_rate",
            "stress_rate",
            "momentum",
            "time_step",
            "integrate"
        ]
    );
    for p in passes {
        let ms = p["ms_per_call"].as_f64().unwrap();
        let share = p["share_of_step"].as_f64().unwrap();
        assert!(ms > 0.0 && share > 0.0, "pass {p}");
        assert!(p["calls_per_step"].as_u64().unwrap() >= 1, "pass {p}");
    }
    // The cost model: the same passes, bytes per particle-step that add up, a projection.
    assert!(stdout.contains("cost model (GPU bindings)"), "{stdout}");
    let cost = &r["cost"];
    let rows = cost["passes"].as_array().expect("results[0].cost.passes");
    let cost_names: Vec<&str> = rows.iter().map(|p| p["pass"].as_str().unwrap()).collect();
    assert_eq!(cost_names, names);
    // The reorder into cell order by phase (every 50 steps) amortised in the totals.
    let reorder = &cost["reorder"];
    assert_eq!(reorder["every_steps"], 50);
    let amortised = reorder["bytes_per_particle_step"].as_f64().unwrap();
    assert!(amortised > 0.0, "{reorder}");
    let sum: f64 = rows
        .iter()
        .map(|p| p["streamed_bytes"].as_f64().unwrap())
        .sum::<f64>()
        + amortised;
    assert!((sum - cost["streamed_bytes"].as_f64().unwrap()).abs() < 1e-6 * sum);
    assert!(cost["cached_bytes"].as_f64().unwrap() < sum);
    // The default staggered leapfrog's step on the dam break: the grid's 5 (hash_count, a
    // two-level scan whose last add scatter_atomic does, the two scatters), one for each
    // rate pass (no water's transport pass: the case has no soil), 2 for the time step, 3
    // integrations; no clears (counted as recorded: gpu_solver.rs
    // `recorded_dispatches_match_the_cost_model`).
    let dispatches: u64 = rows
        .iter()
        .map(|p| p["dispatches_per_step"].as_u64().unwrap())
        .sum();
    assert_eq!(cost["dispatches_per_step"].as_u64().unwrap(), dispatches);
    assert_eq!(dispatches, 13, "{cost}");
    assert_eq!(cost["clears_per_step"].as_u64(), Some(0), "{cost}");
    assert!(cost["census"]["candidates"].as_f64().unwrap() > 0.0);
    let proj = cost["projected"].as_array().unwrap();
    assert!(proj[0].as_f64().unwrap() > 0.0 && proj[1].as_f64() > proj[0].as_f64());
}

/// `bench --threads 1,2`: the CPU path once per thread count, each run's `threads` in the
/// JSON and its adapter, one cost-growth fit per count, the scaling line per dx and the
/// count on each CPU row of the pass table; a count of 0 refused with exit 2 and nothing
/// written, and `--threads` with only the GPU (`--reorder` with only the CPU) refused.
#[test]
fn bench_runs_the_cpu_path_at_each_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let run = |threads: &str| {
        let j = json.to_str().unwrap();
        let case = [
            "bench",
            "--case",
            "cases/hydrostatic.toml",
            "--dx",
            "0.02,0.01",
        ];
        let cpu = ["--steps", "3", "--backend", "cpu", "--passes", "--json", j];
        seepsph(&[&case[..], &cpu, &["--threads", threads]].concat())
    };
    let out = run("0");
    assert_code(&out, 2, "--threads 0");
    assert!(
        text(&out.stderr).contains("`--threads` = 0"),
        "{}",
        text(&out.stderr)
    );
    assert!(!json.exists(), "--threads 0 wrote {}", json.display());
    // Each path's option refused when only the other path is asked for.
    let bench = ["bench", "--case", "cases/hydrostatic.toml", "--steps", "3"];
    for (extra, option) in [
        (["--backend", "gpu", "--threads", "2"], "`--threads`"),
        (["--backend", "cpu", "--reorder", "on"], "`--reorder`"),
    ] {
        let out = seepsph(&[&bench[..], &extra].concat());
        assert_code(&out, 2, option);
        assert!(text(&out.stderr).contains(option), "{}", text(&out.stderr));
    }
    let out = run("1,2");
    assert!(out.status.success(), "bench failed: {}", text(&out.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let runs: Vec<(u64, String)> = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["threads"].as_u64().unwrap(),
                r["adapter"].as_str().unwrap().into(),
            )
        })
        .collect();
    assert_eq!(runs.len(), 4, "{v}");
    for (k, (threads, adapter)) in runs.iter().enumerate() {
        assert_eq!(*threads, 1 + k as u64 % 2, "{v}");
        assert!(
            adapter.contains(&format!("rayon, {threads} threads")),
            "{adapter}"
        );
    }
    let growth: Vec<u64> = v["growth"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["threads"].as_u64().unwrap())
        .collect();
    assert_eq!(growth, [1, 2], "{v}");
    let stdout = text(&out.stdout);
    assert!(stdout.contains("cost growth cpu (1 thread): "), "{stdout}");
    for dx in ["0.02", "0.01"] {
        let line = format!("thread scaling cpu at dx = {dx}: 1 thread -> 2 threads: ");
        assert!(stdout.contains(&line), "{stdout}");
        // The pass table's CPU rows say their thread count.
        for label in ["cpu/1", "cpu/2"] {
            let row = format!("{label:<5} {dx:>8} grid ");
            assert!(stdout.contains(&row), "no `{row}` in\n{stdout}");
        }
    }
}

/// With the implicit drag `bench --passes` times the drag pass after momentum, twice per
/// predictor-corrector step.
#[test]
fn bench_times_the_implicit_drag_pass() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = seepsph(&[
        "bench",
        "--case",
        "cases/darcy_steady.toml",
        "--steps",
        "3",
        "--backend",
        "cpu",
        "--set",
        "run.drag=implicit",
        "--set",
        "run.integrator=predictor_corrector",
        "--passes",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "bench failed: {}", text(&out.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let r = &v["results"][0];
    assert_eq!(r["drag"], "implicit");
    let passes = r["passes"].as_array().expect("results[0].passes");
    let names: Vec<&str> = passes.iter().map(|p| p["pass"].as_str().unwrap()).collect();
    // The case has soil: the water's transport pass runs, first after the grid, and the
    // default delta-SPH form's density gradient after it.
    assert_eq!(
        names[1..3],
        ["pore_transport", "density_gradient"],
        "{names:?}"
    );
    assert_eq!(names[5..7], ["momentum", "drag"], "{names:?}");
    assert_eq!(passes[6]["calls_per_step"], 2);
    assert!(passes[6]["ms_per_call"].as_f64().unwrap() > 0.0);
}
