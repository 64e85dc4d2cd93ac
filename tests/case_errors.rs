//! Every class of bad case input must give a clear error that names the field, the bad value
//! and what is allowed; the CLI must map it to exit code 2, never panic, and write nothing.
//!
//! Each test starts from `BASE` (a valid case with water, soil, a sheet pile and probes) and
//! changes exactly one thing, so that the error seen is the one the change provokes.

mod common;
use seepsph::case::{self, CaseError};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------------
// Allocation counting (per thread, so parallel tests do not disturb each other): proves that a
// huge case is refused from its geometry alone, without allocating particle arrays.

struct Counting;

thread_local! {
    static ALLOCATED: Cell<usize> = const { Cell::new(0) };
}

fn count(bytes: usize) {
    let _ = ALLOCATED.try_with(|c| c.set(c.get().saturating_add(bytes)));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count(l.size());
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        count(l.size());
        System.alloc_zeroed(l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        System.realloc(p, l, new_size)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Run `f` and return its result with the bytes this thread allocated meanwhile.
fn allocated_by<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = ALLOCATED.with(|c| c.get());
    let out = f();
    let after = ALLOCATED.with(|c| c.get());
    (out, after - before)
}

// ---------------------------------------------------------------------------------------------
// The valid base case and one-change edits of it.

const BASE: &str = r#"
name = "base"
description = "valid base case; every test changes exactly one thing"

[tank]
width = 0.8
height = 0.5

[resolution]
dx = 0.01
h_over_dx = 1.3
boundary_layers = 3

[water]
density = 1000.0
viscosity = 1.0e-3
regions = [
    { x = [0.0, 0.4], y = [0.0, 0.35] },
    { x = [0.4, 0.8], y = [0.0, 0.22] },
]

[soil]
density = 1700.0
young_modulus = 1.0e6
poisson_ratio = 0.3
cohesion = 0.0
friction_angle = 30.0
porosity = 0.35
permeability = 5.0e-4
regions = [ { x = [0.0, 0.8], y = [0.0, 0.2] } ]

[sheet_pile]
x = 0.4
thickness = 0.02
top = 0.45
embedment = 0.1

[run]
t_end = 0.1
output_interval = 0.01
max_particles = 100000

[diagnostics]
level_probes = [0.2, 0.6]
"#;

fn base() -> toml::Table {
    BASE.parse().expect("BASE is valid TOML")
}

/// A TOML value written as in a case file, e.g. `"nan"`, `"[0.0, 0.9]"`, `"\"paper\""`.
fn value(src: &str) -> toml::Value {
    let t: toml::Table = format!("v = {src}")
        .parse()
        .unwrap_or_else(|e| panic!("bad test value {src:?}: {e}"));
    t["v"].clone()
}

/// The parent table of dotted `path` (numeric segments index arrays), creating missing tables,
/// and the last segment.
fn parent<'a>(root: &'a mut toml::Table, path: &'a str) -> (&'a mut toml::Value, &'a str) {
    let mut segs: Vec<&str> = path.split('.').collect();
    let last = segs.pop().unwrap();
    assert!(
        !segs.is_empty(),
        "top-level keys are handled by the callers"
    );
    let mut cur = root
        .entry(segs[0])
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for s in &segs[1..] {
        cur = match s.parse::<usize>() {
            Ok(i) => &mut cur.as_array_mut().expect("array")[i],
            Err(_) => cur
                .as_table_mut()
                .expect("table")
                .entry(*s)
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
        };
    }
    (cur, last)
}

fn render(t: &toml::Table) -> String {
    toml::to_string(t).expect("serialise case")
}

/// The base case with `path` set to the TOML value `src`.
fn set(path: &str, src: &str) -> String {
    let mut t = base();
    set_in(&mut t, path, src);
    render(&t)
}

fn set_in(t: &mut toml::Table, path: &str, src: &str) {
    let v = value(src);
    if !path.contains('.') {
        t.insert(path.to_string(), v);
        return;
    }
    let (p, last) = parent(t, path);
    match last.parse::<usize>() {
        Ok(i) => p.as_array_mut().expect("array")[i] = v,
        Err(_) => {
            p.as_table_mut().expect("table").insert(last.to_string(), v);
        }
    }
}

/// The base case without `path`.
fn remove(path: &str) -> String {
    let mut t = base();
    if !path.contains('.') {
        assert!(t.remove(path).is_some(), "{path} not in BASE");
        return render(&t);
    }
    let (p, last) = parent(&mut t, path);
    assert!(
        p.as_table_mut().expect("table").remove(last).is_some(),
        "{path} not in BASE"
    );
    render(&t)
}

/// The base text with `from` replaced (once) by `to`, for edits `toml::Value` cannot express
/// (syntax errors, duplicate keys).
fn replace(from: &str, to: &str) -> String {
    assert_eq!(
        BASE.matches(from).count(),
        1,
        "{from:?} must occur once in BASE"
    );
    BASE.replacen(from, to, 1)
}

// ---------------------------------------------------------------------------------------------
// Library-level assertions.

fn check(text: &str) -> Result<case::CaseFile, CaseError> {
    let c = case::parse(text, "case.toml")?;
    case::validate(&c)?;
    Ok(c)
}

#[track_caller]
fn assert_valid(text: &str) {
    if let Err(e) = check(text) {
        panic!("expected a valid case, got: {e}\n--- case ---\n{text}");
    }
}

/// The validation error of a case that parses; asserts it is a `Field` error.
#[track_caller]
fn invalid(text: &str) -> String {
    let c = case::parse(text, "case.toml")
        .unwrap_or_else(|e| panic!("expected the case to parse, got: {e}\n--- case ---\n{text}"));
    match case::validate(&c) {
        Ok(()) => panic!("expected a validation error\n--- case ---\n{text}"),
        Err(e @ CaseError::Field { .. }) => e.to_string(),
        Err(e) => panic!("expected a field error, got: {e}"),
    }
}

/// Asserts the validation error reads "invalid case: `field` = value: ..." and that the part
/// after it contains `expected` (the allowed range or the reason).
#[track_caller]
fn assert_bad(text: &str, field: &str, value: &str, expected: &str) -> String {
    let msg = invalid(text);
    let head = format!("invalid case: `{field}` = {value}: ");
    assert!(
        msg.starts_with(&head),
        "message should start with {head:?}, got:\n{msg}"
    );
    assert!(
        msg[head.len()..].contains(expected),
        "message should contain {expected:?}, got:\n{msg}"
    );
    assert!(!msg.contains('\n'), "a field error is one line: {msg}");
    msg
}

/// The parse error of a case; asserts it names the origin, a line and contains `needle`.
#[track_caller]
fn assert_malformed(text: &str, needle: &str) -> String {
    let msg = match case::parse(text, "case.toml") {
        Ok(_) => panic!("expected a parse error\n--- case ---\n{text}"),
        Err(e @ CaseError::Parse { .. }) => e.to_string(),
        Err(e) => panic!("expected a parse error, got: {e}"),
    };
    assert!(
        msg.starts_with("malformed case file case.toml: TOML parse error at line "),
        "got:\n{msg}"
    );
    assert!(
        msg.contains(needle),
        "should contain {needle:?}, got:\n{msg}"
    );
    msg
}

// ---------------------------------------------------------------------------------------------
// CLI-level assertions.

fn run_cli(args: &[&str], cwd: &Path) -> Output {
    common::bin()
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("spawn seepsph")
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[track_caller]
fn assert_exit2(out: &Output, what: &str, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what}: exit code should be 2\nstderr:\n{stderr}\nstdout:\n{stdout}"
    );
    assert!(
        !stderr.contains("panicked"),
        "{what}: must not panic:\n{stderr}"
    );
    assert!(
        stderr.starts_with("error: "),
        "{what}: stderr should start with `error: `:\n{stderr}"
    );
    for n in needles {
        assert!(
            stderr.contains(n),
            "{what}: stderr should name {n:?}:\n{stderr}"
        );
    }
    assert!(
        stdout.trim().is_empty(),
        "{what}: nothing on stdout:\n{stdout}"
    );
    stderr
}

/// Writes `text` to a fresh temp dir and asserts that `check`, `run --out DIR` and `run`
/// (default output folder) all refuse it with exit code 2, naming `needles`, without a panic
/// and without creating any output. Returns the `check` stderr.
#[track_caller]
fn assert_cli_rejects(text: &str, needles: &[&str]) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let case_path = tmp.path().join("case.toml");
    std::fs::write(&case_path, text).unwrap();
    let out_dir = tmp.path().join("out");
    let c = case_path.to_str().unwrap();
    let o = out_dir.to_str().unwrap();

    let stderr = assert_exit2(&run_cli(&["check", c], tmp.path()), "check", needles);
    assert_exit2(
        &run_cli(&["run", c, "--out", o], tmp.path()),
        "run --out",
        needles,
    );
    assert!(!out_dir.exists(), "run --out must not create {o}");
    assert_exit2(&run_cli(&["run", c], tmp.path()), "run", needles);
    assert_eq!(
        listing(tmp.path()),
        vec!["case.toml".to_string()],
        "no output of any kind may be written"
    );
    stderr
}

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("cases")
}

fn case_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(cases_dir())
        .expect("cases/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "cases/ holds no *.toml");
    v
}

// =============================================================================================
// The base case and the shipped cases are valid.

#[test]
fn base_case_is_valid() {
    assert_valid(BASE);
    // Rendering through toml::Value keeps it valid, so the edits below change one thing only.
    assert_valid(&render(&base()));
}

#[test]
fn shipped_cases_validate() {
    for p in case_files() {
        if let Err(e) = case::load_validated(&p) {
            panic!("{} must be valid: {e}", p.display());
        }
    }
}

#[test]
fn cli_check_accepts_every_shipped_case() {
    let tmp = tempfile::tempdir().unwrap();
    for p in case_files() {
        let out = run_cli(&["check", p.to_str().unwrap()], tmp.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(0),
            "seepsph check {} failed:\n{stderr}",
            p.display()
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("particles"));
    }
    assert!(listing(tmp.path()).is_empty(), "check writes nothing");
}

#[test]
fn cli_check_accepts_base_case() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("base.toml");
    std::fs::write(&p, BASE).unwrap();
    let out = run_cli(&["check", p.to_str().unwrap()], tmp.path());
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

// =============================================================================================
// Parse errors: unknown keys, missing fields, syntax, types.

#[test]
fn unknown_key_top_level() {
    let msg = assert_malformed(&set("bogus", "1"), "unknown field `bogus`");
    assert!(msg.contains("expected one of `name`"), "{msg}");
    assert_malformed(&set("solid.density", "1.0"), "unknown field `solid`");
}

#[test]
fn unknown_key_inside_tables() {
    let msg = assert_malformed(&set("soil.permeabilty", "1"), "unknown field `permeabilty`");
    // The list of allowed keys shows the intended spelling.
    assert!(msg.contains("`permeability`"), "{msg}");
    assert!(
        msg.contains("permeabilty = 1"),
        "the snippet shows the line: {msg}"
    );
    for path in [
        "tank.depth",
        "resolution.spacing",
        "water.densty",
        "sheet_pile.height",
        "run.t_stop",
        "diagnostics.probes",
    ] {
        let key = path.rsplit('.').next().unwrap();
        assert_malformed(&set(path, "1"), &format!("unknown field `{key}`"));
    }
    let msg = assert_malformed(&set("soil.regions.0.z", "[0.0, 1.0]"), "unknown field `z`");
    assert!(msg.contains("expected one of `x`, `y`, `held`"), "{msg}");
}

#[test]
fn missing_required_fields() {
    for path in [
        "name",
        "tank",
        "resolution",
        "run",
        "tank.width",
        "tank.height",
        "resolution.dx",
        "soil.density",
        "soil.young_modulus",
        "soil.poisson_ratio",
        "soil.friction_angle",
        "sheet_pile.x",
        "sheet_pile.thickness",
        "sheet_pile.top",
        "sheet_pile.embedment",
        "run.t_end",
    ] {
        let key = path.rsplit('.').next().unwrap();
        let msg = assert_malformed(&remove(path), &format!("missing field `{key}`"));
        if let Some((table, _)) = path.split_once('.') {
            // The snippet points at the table that lacks the key.
            assert!(msg.contains(&format!("[{table}]")), "{path}: {msg}");
        }
    }
    // Regions may be left out for `[sheet_pile_problem]` to derive; without it they are
    // required by validation, naming the field.
    for path in ["water.regions", "soil.regions"] {
        assert_bad(&remove(path), path, "[]", "needs at least one region");
    }
    let mut t = base();
    t["soil"]["regions"][0].as_table_mut().unwrap().remove("y");
    assert_malformed(&render(&t), "missing field `y`");
    assert_malformed("", "missing field `name`");
}

#[test]
fn malformed_syntax() {
    assert_malformed(
        &replace("width = 0.8", "width = 0.8 0.2"),
        "expected newline",
    );
    assert_malformed(&replace("[tank]", "[tank"), "line 5");
    assert_malformed(&replace("name = \"base\"", "name = \"base"), "line 2");
    assert_malformed(&replace("dx = 0.01", "dx ="), "line 10");
    assert_malformed(
        &replace("dx = 0.01", "dx = 0.01\ndx = 0.02"),
        "duplicate key `dx`",
    );
    assert_malformed(
        &replace("x = 0.4\n", "x = 0.4\n[sheet_pile]\n"),
        "invalid table header",
    );
    assert_malformed(
        &replace("level_probes = [0.2, 0.6]", "level_probes = [0.2, 0.6"),
        "line ",
    );
}

#[test]
fn wrong_types() {
    let msg = assert_malformed(
        &set("tank.width", "\"0.8\""),
        "invalid type: string \"0.8\"",
    );
    assert!(msg.contains("expected f64"), "{msg}");
    assert!(
        msg.contains("width = \"0.8\""),
        "snippet names the key: {msg}"
    );
    assert_malformed(
        &set("resolution.dx", "true"),
        "invalid type: boolean `true`",
    );
    assert_malformed(
        &set("soil.friction_angle", "[30.0]"),
        "invalid type: sequence",
    );
    assert_malformed(&set("name", "42"), "expected a string");
    assert_malformed(&set("resolution.boundary_layers", "\"3\""), "expected u32");
    assert_malformed(&set("resolution.boundary_layers", "3.5"), "expected u32");
    assert_malformed(&set("resolution.boundary_layers", "-1"), "expected u32");
    assert_malformed(&set("run.max_particles", "-5"), "expected u64");
    assert_malformed(&set("soil.regions.0.held", "\"yes\""), "expected a boolean");
    assert_malformed(&set("water", "1.0"), "invalid type: floating point");
    assert_malformed(
        &set("soil.regions", "{ x = [0.0, 0.8], y = [0.0, 0.2] }"),
        "expected a sequence",
    );
    assert_malformed(
        &set("soil.regions.0.x", "[0.0, 0.4, 0.8]"),
        "expected an array of exactly 2 numbers",
    );
    assert_malformed(
        &set("soil.regions.0.x", "[0.0]"),
        "expected an array of exactly 2 numbers",
    );
    assert_malformed(
        &set("diagnostics.level_probes", "[0.2]"),
        "expected an array of exactly 2 numbers",
    );
    // A third number is an error, not silently dropped.
    let msg = assert_malformed(
        &set("diagnostics.level_probes", "[0.2, 0.6, 0.7]"),
        "invalid length 3, expected an array of exactly 2 numbers",
    );
    assert!(msg.contains("level_probes = [0.2, 0.6, 0.7]"), "{msg}");
    assert_malformed(
        &set("water.regions.1.y", "[0.0, 0.1, 0.22]"),
        "invalid length 3",
    );
    // bulk_modulus is a string or a number: a wrong type says so (not "no variant matched").
    let msg = assert_malformed(
        &set("soil.bulk_modulus", "true"),
        "invalid type: boolean `true`",
    );
    assert!(
        msg.contains("expected \"paper\", \"elastic\" or a bulk modulus in Pa"),
        "{msg}"
    );
    assert!(msg.contains("bulk_modulus = true"), "{msg}");
}

#[test]
fn integers_are_accepted_where_floats_are_expected() {
    assert_valid(&set("tank.width", "1"));
    assert_valid(&set("soil.bulk_modulus", "5000000"));
    assert_valid(&set("soil.bulk_modulus", "5.0e6"));
    assert_valid(&set("soil.bulk_modulus", "\"paper\""));
    assert_valid(&set("soil.bulk_modulus", "\"elastic\""));
    assert_bad(
        &set("soil.bulk_modulus", "\"stiff\""),
        "soil.bulk_modulus",
        "\"stiff\"",
        "must be \"paper\", \"elastic\" or a number of Pa > 0",
    );
    assert_bad(
        &set("soil.coupling", "\"full\""),
        "soil.coupling",
        "\"full\"",
        "must be \"mixture\" or \"paper\"",
    );
    assert_valid(&set("soil.permeability_law", "\"kozeny_carman\""));
    assert_bad(
        &set("soil.permeability_law", "\"carman\""),
        "soil.permeability_law",
        "\"carman\"",
        "must be \"constant\" or \"kozeny_carman\"",
    );
    assert_valid(&set("soil.gradient", "\"corrected\""));
    assert_bad(
        &set("soil.gradient", "\"bonet_lok\""),
        "soil.gradient",
        "\"bonet_lok\"",
        "must be \"corrected\" or \"plain\"",
    );
    assert_valid(&set("water.delta_form", "\"renormalised\""));
    assert_valid(&set("water.delta_form", "\"renormalised_in_soil\""));
    assert_bad(
        &set("water.delta_form", "\"antuono\""),
        "water.delta_form",
        "\"antuono\"",
        "must be \"hydrostatic\", \"renormalised\" or \"renormalised_in_soil\"",
    );
    assert_valid(&set("soil.walls", "\"free_slip\""));
    assert_bad(
        &set("soil.walls", "\"slip\""),
        "soil.walls",
        "\"slip\"",
        "must be \"no_slip\" or \"free_slip\"",
    );
    assert_valid(&set("run.integrator", "\"leapfrog\""));
    assert_valid(&set("run.integrator", "\"predictor_corrector\""));
    assert_valid(&set("run.integrator", "\"staggered\""));
    assert_bad(
        &set("run.integrator", "\"verlet\""),
        "run.integrator",
        "\"verlet\"",
        "must be \"predictor_corrector\", \"leapfrog\" or \"staggered\"",
    );
    assert_valid(&set("run.drag", "\"implicit\""));
    assert_valid(&set("run.drag", "\"explicit\""));
    assert_bad(
        &set("run.drag", "\"exact\""),
        "run.drag",
        "\"exact\"",
        "must be \"explicit\" or \"implicit\"",
    );
}

#[test]
fn a_surface_load_is_checked() {
    assert_valid(&set("load.pressure", "150.0"));
    for bad in ["0.0", "-5.0"] {
        assert_bad(
            &set("load.pressure", bad),
            "load.pressure",
            bad.trim_end_matches(".0"),
            "must be a finite number > 0",
        );
    }
    let mut t = base();
    set_in(&mut t, "load.pressure", "150.0");
    set_in(&mut t, "load.x", "[0.5, 0.4]");
    assert_bad(
        &render(&t),
        "load.x",
        "[0.5, 0.4]",
        "must lie in [0, tank.width",
    );
}

// =============================================================================================
// Range checks.

#[test]
fn non_positive_values() {
    for path in [
        "tank.width",
        "tank.height",
        "resolution.dx",
        "gravity",
        "water.density",
        "water.sound_speed",
        "soil.density",
        "soil.young_modulus",
        "soil.permeability",
        "soil.bulk_modulus",
        "sheet_pile.thickness",
        "sheet_pile.embedment",
        "run.t_end",
        "run.output_interval",
    ] {
        for (src, shown) in [
            ("0.0", "0"),
            ("-1.0", "-1"),
            ("-0.0", "-0"),
            ("-2.5e-3", "-0.0025"),
        ] {
            assert_bad(&set(path, src), path, shown, "must be a finite number > 0");
        }
    }
}

#[test]
fn negative_values_where_zero_is_allowed() {
    for path in ["water.viscosity", "soil.cohesion", "run.frame_every"] {
        assert_valid(&set(path, "0.0"));
        assert_bad(
            &set(path, "-1.0"),
            path,
            "-1",
            "must be a finite number >= 0",
        );
    }
}

#[test]
fn friction_angle_outside_open_0_90() {
    for (src, shown) in [
        ("0.0", "0"),
        ("90.0", "90"),
        ("-5.0", "-5"),
        ("120.0", "120"),
    ] {
        assert_bad(
            &set("soil.friction_angle", src),
            "soil.friction_angle",
            shown,
            "must lie in the open interval (0, 90) degrees",
        );
    }
    assert_valid(&set("soil.friction_angle", "0.5"));
    assert_valid(&set("soil.friction_angle", "89.5"));
}

#[test]
fn poisson_ratio_outside_open_0_half() {
    for (src, shown) in [
        ("0.0", "0"),
        ("0.5", "0.5"),
        ("0.7", "0.7"),
        ("-0.1", "-0.1"),
    ] {
        assert_bad(
            &set("soil.poisson_ratio", src),
            "soil.poisson_ratio",
            shown,
            "must lie in the open interval (0, 0.5)",
        );
    }
    assert_valid(&set("soil.poisson_ratio", "0.49"));
}

#[test]
fn porosity_outside_open_0_1() {
    for (src, shown) in [("0.0", "0"), ("1.0", "1"), ("-0.2", "-0.2"), ("1.5", "1.5")] {
        assert_bad(
            &set("soil.porosity", src),
            "soil.porosity",
            shown,
            "must lie in the open interval (0, 1)",
        );
    }
}

#[test]
fn h_over_dx_outside_closed_1_2() {
    for (src, shown) in [
        ("0.99", "0.99"),
        ("2.01", "2.01"),
        ("0.0", "0"),
        ("-1.3", "-1.3"),
    ] {
        assert_bad(
            &set("resolution.h_over_dx", src),
            "resolution.h_over_dx",
            shown,
            "must lie in [1, 2]",
        );
    }
    assert_valid(&set("resolution.h_over_dx", "1.0"));
    assert_valid(&set("resolution.h_over_dx", "1.5"));
}

#[test]
fn boundary_layers_too_few_or_too_many() {
    for n in ["0", "1", "2"] {
        assert_bad(
            &set("resolution.boundary_layers", n),
            "resolution.boundary_layers",
            n,
            "must cover the kernel support 2h = 2.60 dx: use 3 to 8 layers",
        );
    }
    assert_bad(
        &set("resolution.boundary_layers", "9"),
        "resolution.boundary_layers",
        "9",
        "use 3 to 8 layers",
    );
    // A wider kernel needs more layers than the base case has.
    assert_bad(
        &set("resolution.h_over_dx", "2.0"),
        "resolution.boundary_layers",
        "3",
        "2h = 4.00 dx: use 4 to 8 layers",
    );
}

#[test]
fn dx_too_coarse_for_the_tank() {
    assert_bad(
        &set("resolution.dx", "0.2"),
        "resolution.dx",
        "0.2",
        "must be at most a quarter of the smaller tank side (0.5 m), i.e. <= 0.125 m",
    );
}

#[test]
fn other_ranges() {
    assert_bad(
        &set("run.cfl", "1.0"),
        "run.cfl",
        "1",
        "open interval (0, 1)",
    );
    assert_bad(
        &set("run.cfl", "0.0"),
        "run.cfl",
        "0",
        "open interval (0, 1)",
    );
    assert_bad(
        &set("water.tait_exponent", "0.5"),
        "water.tait_exponent",
        "0.5",
        "[1, 10]",
    );
    assert_bad(
        &set("water.speed_factor", "200.0"),
        "water.speed_factor",
        "200",
        "[1, 100]",
    );
    assert_bad(
        &set("water.alpha", "-0.1"),
        "water.alpha",
        "-0.1",
        "[0, 10]",
    );
    assert_bad(&set("soil.beta", "11.0"), "soil.beta", "11", "[0, 10]");
    assert_bad(
        &set("water.delta", "-0.1"),
        "water.delta",
        "-0.1",
        "must lie in [0, 1]",
    );
    assert_valid(&set("water.delta", "0.0"));
    assert_bad(
        &set("soil.stiffness_scale", "2.0"),
        "soil.stiffness_scale",
        "2",
        "must lie in [1e-6, 1]",
    );
    assert_bad(&set("name", "\"  \""), "name", "\"\"", "must not be empty");
    for probe in ["[0.0, 0.6]", "[0.2, 0.8]", "[0.2, 1.5]"] {
        let msg = invalid(&set("diagnostics.level_probes", probe));
        assert!(msg.contains("`diagnostics.level_probes["), "{msg}");
        assert!(
            msg.contains("must lie inside the tank, 0 < x < 0.8"),
            "{msg}"
        );
    }
    // Without water the soil still validates; without both there is nothing to simulate.
    assert_valid(&remove("water"));
    let mut t = base();
    t.remove("water");
    t.remove("soil");
    t.remove("sheet_pile");
    t.remove("diagnostics");
    assert_bad(
        &render(&t),
        "water/soil",
        "none",
        "a case needs a [water] or a [soil] table",
    );
}

#[test]
fn case_name_must_not_escape_the_output_folder() {
    for (src, shown) in [
        ("\"../escape\"", "\"../escape\""),
        ("\"/tmp/abs\"", "\"/tmp/abs\""),
        ("\"a\\\\b\"", "\"a\\\\b\""),
        ("\"..\"", "\"..\""),
    ] {
        assert_bad(
            &set("name", src),
            "name",
            shown,
            "must be a plain folder name",
        );
    }
    assert_valid(&set("name", "\"kodaka_2001-v2.1\""));
}

// =============================================================================================
// Regions.

#[test]
fn regions_outside_the_tank() {
    for (path, src, shown) in [
        (
            "soil.regions.0.x",
            "[0.0, 0.9]",
            "x = [0, 0.9], y = [0, 0.2]",
        ),
        (
            "soil.regions.0.x",
            "[-0.1, 0.8]",
            "x = [-0.1, 0.8], y = [0, 0.2]",
        ),
        (
            "water.regions.1.y",
            "[0.0, 0.6]",
            "x = [0.4, 0.8], y = [0, 0.6]",
        ),
        (
            "water.regions.0.y",
            "[-0.05, 0.35]",
            "x = [0, 0.4], y = [-0.05, 0.35]",
        ),
    ] {
        let field = if path.starts_with("soil") {
            "soil.regions[0]"
        } else if path.contains(".1.") {
            "water.regions[1]"
        } else {
            "water.regions[0]"
        };
        assert_bad(
            &set(path, src),
            field,
            shown,
            "lies outside the tank x = [0, 0.8], y = [0, 0.5]",
        );
    }
}

#[test]
fn regions_of_one_material_must_not_overlap() {
    assert_bad(
        &set("water.regions.0.x", "[0.0, 0.5]"),
        "water.regions[1]",
        "x = [0.4, 0.8], y = [0, 0.22]",
        "overlaps water.regions[0] (x = [0, 0.5], y = [0, 0.35]); regions of one material must not overlap",
    );
    assert_bad(
        &set(
            "soil.regions",
            "[{ x = [0.0, 0.8], y = [0.0, 0.2] }, { x = [0.3, 0.5], y = [0.1, 0.25] }]",
        ),
        "soil.regions[1]",
        "x = [0.3, 0.5], y = [0.1, 0.25]",
        "overlaps soil.regions[0]",
    );
    // Touching is not overlapping (the base water regions share x = 0.4), and water may
    // overlap soil (saturated soil): the base case has both.
    assert_valid(BASE);
}

#[test]
fn regions_too_thin_to_hold_a_particle() {
    // Particles sit at (i + 1/2) dx: y = [0.451, 0.454] holds none at dx = 0.01, so the case
    // would run with a [water] table and no water.
    assert_bad(
        &set("water.regions.1.y", "[0.451, 0.454]"),
        "water.regions[1]",
        "x = [0.4, 0.8], y = [0.451, 0.454]",
        "holds no particle at dx = 0.01 (particles sit at ((i + 1/2) dx, (j + 1/2) dx)): make it at least dx wide and high",
    );
    assert_bad(
        &set("soil.regions.0.x", "[0.001, 0.004]"),
        "soil.regions[0]",
        "x = [0.001, 0.004], y = [0, 0.2]",
        "holds no particle",
    );
    // Thinner than dx but over a site: one row of particles.
    assert_valid(&set("water.regions.1.y", "[0.0, 0.006]"));
}

#[test]
fn degenerate_regions() {
    for (src, shown) in [
        ("[0.5, 0.5]", "x = [0.5, 0.5], y = [0, 0.2]"),
        ("[0.6, 0.2]", "x = [0.6, 0.2], y = [0, 0.2]"),
    ] {
        assert_bad(
            &set("soil.regions.0.x", src),
            "soil.regions[0]",
            shown,
            "needs finite bounds with x0 < x1 and y0 < y1",
        );
    }
    assert_bad(
        &set("water.regions.0.y", "[0.35, 0.1]"),
        "water.regions[0]",
        "x = [0, 0.4], y = [0.35, 0.1]",
        "needs finite bounds with x0 < x1 and y0 < y1",
    );
    assert_bad(
        &set("soil.regions", "[]"),
        "soil.regions",
        "[]",
        "needs at least one region",
    );
    assert_bad(
        &set("water.regions", "[]"),
        "water.regions",
        "[]",
        "needs at least one region",
    );
}

// =============================================================================================
// Sheet pile.

#[test]
fn sheet_pile_outside_the_tank() {
    for (src, shown) in [
        ("0.9", "0.9"),
        ("-0.1", "-0.1"),
        ("0.0", "0"),
        ("0.799", "0.799"),
    ] {
        assert_bad(
            &set("sheet_pile.x", src),
            "sheet_pile.x",
            shown,
            "the pile (thickness 0.02) must lie inside the tank, 0 < x -/+ thickness/2 < 0.8",
        );
    }
    assert_bad(
        &set("sheet_pile.thickness", "0.9"),
        "sheet_pile.x",
        "0.4",
        "must lie inside the tank",
    );
}

#[test]
fn sheet_pile_not_embedded_in_soil() {
    assert_bad(
        &set("soil.regions.0.x", "[0.0, 0.3]"),
        "sheet_pile.x",
        "0.4",
        "no soil region spans the pile: a sheet pile must be embedded in soil",
    );
    let mut t = base();
    t.remove("soil");
    assert_bad(
        &render(&t),
        "sheet_pile.x",
        "0.4",
        "a sheet pile must be embedded in soil",
    );
}

#[test]
fn sheet_pile_embedment_deeper_than_the_soil() {
    for (src, shown) in [("0.2", "0.2"), ("0.19", "0.19"), ("0.5", "0.5")] {
        assert_bad(
            &set("sheet_pile.embedment", src),
            "sheet_pile.embedment",
            shown,
            "must be < 0.18 m: the pile tip must leave at least 2 dx of soil under it (the soil at x = 0.4 is 0.2 m deep, y = [0, 0.2])",
        );
    }
    assert_valid(&set("sheet_pile.embedment", "0.17"));
}

#[test]
fn sheet_pile_embedment_counts_from_the_soil_bottom() {
    // A soil layer that does not reach the floor is only 0.1 m deep: the base embedment of
    // 0.1 m would put the tip below it (it used to be measured from the tank floor).
    assert_bad(
        &set("soil.regions", "[{ x = [0.0, 0.8], y = [0.1, 0.2] }]"),
        "sheet_pile.embedment",
        "0.1",
        "must be < 0.08 m",
    );
    // Two stacked layers are one soil column.
    assert_valid(&set(
        "soil.regions",
        "[{ x = [0.0, 0.8], y = [0.0, 0.1] }, { x = [0.0, 0.8], y = [0.1, 0.2] }]",
    ));
    // A gap breaks the column: only the upper layer counts.
    assert_bad(
        &set(
            "soil.regions",
            "[{ x = [0.0, 0.8], y = [0.0, 0.05] }, { x = [0.0, 0.8], y = [0.08, 0.2] }]",
        ),
        "sheet_pile.embedment",
        "0.1",
        "y = [0.08, 0.2]",
    );
}

#[test]
fn sheet_pile_top_below_the_soil_surface_or_above_the_tank() {
    for (src, shown) in [
        ("0.15", "0.15"),
        ("0.2", "0.2"),
        ("0.6", "0.6"),
        ("-1.0", "-1"),
    ] {
        assert_bad(
            &set("sheet_pile.top", src),
            "sheet_pile.top",
            shown,
            "must lie above the soil surface (0.2 m) and at most the tank height (0.5 m)",
        );
    }
    assert_valid(&set("sheet_pile.top", "0.5"));
}

#[test]
fn sheet_pile_of_fewer_than_two_columns() {
    for (t, cols) in [("0.004", 0), ("0.01", 1), ("0.0149", 1)] {
        assert_bad(
            &set("sheet_pile.thickness", t),
            "sheet_pile.thickness",
            t,
            &format!("is {cols} particle column(s) at dx = 0.01 m (round(thickness/dx)); a pile needs at least 2"),
        );
    }
    assert_valid(&set("sheet_pile.thickness", "0.016"));
}

// =============================================================================================
// Soil that would float.

#[test]
fn soil_grain_density_not_above_water() {
    // density / (1 - porosity) = 600 / 0.65 = 923 kg/m^3 < 1000.
    let msg = assert_bad(
        &set("soil.density", "600.0"),
        "soil.density",
        "600",
        "must be > (1 - porosity) * water.density = 650 kg/m^3",
    );
    assert!(msg.contains("grain density 923.1 kg/m^3"), "{msg}");
    assert!(msg.contains("the soil would float"), "{msg}");
    // Heavier water makes the same soil float.
    assert_bad(
        &set("water.density", "3000.0"),
        "soil.density",
        "1700",
        "the soil would float",
    );
    // Without water nothing can float.
    let mut t = base();
    t.remove("water");
    set_in(&mut t, "soil.density", "600.0");
    assert_valid(&render(&t));
}

#[test]
fn soil_lighter_than_water_with_paper_coupling() {
    // With the paper's full buoyancy the submerged weight is (density - rho_w) g: a soil of
    // density 900 (grain 1385 kg/m^3, fine for the mixture form) would float.
    let mut t = base();
    set_in(&mut t, "soil.coupling", "\"paper\"");
    assert_valid(&render(&t));
    set_in(&mut t, "soil.density", "900.0");
    assert_bad(
        &render(&t),
        "soil.density",
        "900",
        "must be > water.density = 1000 kg/m^3 with soil.coupling = \"paper\"",
    );
    assert_valid(&set("soil.density", "900.0"));
}

// =============================================================================================
// Too many particles: refused from the geometry, quickly, without allocating.

fn particle_count(msg: &str) -> f64 {
    let rest = msg
        .split("would need about ")
        .nth(1)
        .expect("count in message");
    rest.split(' ').next().unwrap().parse().expect("a number")
}

#[test]
fn tiny_dx_exceeds_max_particles() {
    let text = set("resolution.dx", "1.0e-5");
    let c = case::parse(&text, "case.toml").unwrap();
    let t0 = Instant::now();
    let (r, bytes) = allocated_by(|| case::validate(&c));
    let elapsed = t0.elapsed();
    let msg = r.expect_err("must be refused").to_string();
    assert!(elapsed < Duration::from_millis(100), "took {elapsed:?}");
    assert!(bytes < 64 * 1024, "validate allocated {bytes} bytes");
    assert!(
        msg.starts_with("invalid case: `resolution.dx` = 1e-5: would need about "),
        "{msg}"
    );
    assert!(
        msg.ends_with("particles, over run.max_particles = 100000: use a larger dx or raise run.max_particles"),
        "{msg}"
    );
    // Water 0.228 m^2 + soil 0.16 m^2 at 1e10 sites per m^2, plus walls and pile.
    let n = particle_count(&msg);
    assert!((3.88e9..4.2e9).contains(&n), "count {n} in: {msg}");

    // Just raising the limit accepts it (the check is the count, nothing else).
    let mut t: toml::Table = text.parse().unwrap();
    set_in(&mut t, "run.max_particles", "10000000000");
    assert_valid(&render(&t));
}

#[test]
fn big_tank_exceeds_default_max_particles() {
    let text = r#"
name = "ocean"
[tank]
width = 1000.0
height = 100.0
[resolution]
dx = 1.0e-3
[water]
regions = [ { x = [0.0, 1000.0], y = [0.0, 80.0] } ]
[run]
t_end = 1.0
"#;
    let c = case::parse(text, "case.toml").unwrap();
    let t0 = Instant::now();
    let (r, bytes) = allocated_by(|| case::validate(&c));
    assert!(t0.elapsed() < Duration::from_millis(100));
    assert!(bytes < 64 * 1024, "validate allocated {bytes} bytes");
    let msg = r.unwrap_err().to_string();
    assert!(msg.contains("`resolution.dx` = 0.001"), "{msg}");
    assert!(msg.contains("over run.max_particles = 4000000"), "{msg}");
    let n = particle_count(&msg);
    assert!((8.0e10..8.1e10).contains(&n), "count {n} in: {msg}");
}

#[test]
fn absurd_dx_is_reported_readably() {
    for src in ["1.0e-300", "5e-324"] {
        let msg = invalid(&set("resolution.dx", src));
        assert!(msg.starts_with("invalid case: `resolution.dx` = "), "{msg}");
        assert!(
            msg.contains("e-3"),
            "exponent notation, not 300 zeros: {msg}"
        );
        assert!(msg.len() < 250, "{msg}");
        assert!(msg.contains("particles, over run.max_particles"), "{msg}");
    }
    let msg = invalid(&set("tank.width", "1.0e300"));
    assert!(msg.len() < 250, "{msg}");
}

// =============================================================================================
// NaN and infinities, everywhere TOML allows them.

/// Every float field but region coordinates and probes (reported with their index, below).
const FLOAT_FIELDS: &[&str] = &[
    "gravity",
    "tank.width",
    "tank.height",
    "resolution.dx",
    "resolution.h_over_dx",
    "water.density",
    "water.viscosity",
    "water.tait_exponent",
    "water.sound_speed",
    "water.speed_factor",
    "water.alpha",
    "water.beta",
    "water.delta",
    "soil.density",
    "soil.young_modulus",
    "soil.poisson_ratio",
    "soil.cohesion",
    "soil.friction_angle",
    "soil.porosity",
    "soil.permeability",
    "soil.bulk_modulus",
    "soil.stiffness_scale",
    "soil.alpha",
    "soil.beta",
    "sheet_pile.x",
    "sheet_pile.thickness",
    "sheet_pile.top",
    "sheet_pile.embedment",
    "run.t_end",
    "run.output_interval",
    "run.frame_every",
    "run.cfl",
];

/// Parameters that make the initial time step absurdly small, or `t_end` unreachable with it,
/// are refused naming the field that sets the step (and the limit), not left to run forever.
#[test]
fn unusable_time_steps_name_the_field_that_sets_them() {
    let cases = [
        ("soil.young_modulus", "1e35", "soil's P-wave speed"),
        ("soil.permeability", "1e-30", "drag limit"),
        ("water.viscosity", "1e30", "viscous limit"),
        ("water.sound_speed", "1e20", "water's sound speed"),
    ];
    for (field, v, limit) in cases {
        let msg = assert_bad(&set(field, v), field, v, "below 1e-12 s");
        assert!(msg.contains(limit), "{field}: should name {limit:?}: {msg}");
    }
    let msg = assert_bad(
        &set("run.t_end", "1e12"),
        "run.t_end",
        "1e12",
        "more than 1e12",
    );
    // At the default cfl 0.4 the base case's step is its drag limit (at 0.2 it was the CFL
    // step of the soil's P-wave speed).
    assert!(msg.contains("set by soil.permeability"), "{msg}");
    // The base case and a stiff but physical soil (E = 1 GPa, unscaled) are fine.
    assert_valid(&set("soil.young_modulus", "1e9"));
}

#[test]
fn nan_and_inf_in_every_float_field() {
    for path in FLOAT_FIELDS {
        for (src, shown) in [("nan", "NaN"), ("inf", "inf"), ("-inf", "-inf")] {
            let msg = invalid(&set(path, src));
            let head = format!("invalid case: `{path}` = {shown}: ");
            assert!(msg.starts_with(&head), "{path} = {src}: got {msg}");
        }
    }
    for (src, shown) in [("+nan", "NaN"), ("-nan", "NaN"), ("+inf", "inf")] {
        assert_bad(
            &set("soil.friction_angle", src),
            "soil.friction_angle",
            shown,
            "open interval (0, 90) degrees",
        );
    }
}

#[test]
fn nan_and_inf_in_regions_and_probes() {
    for (src, shown) in [("nan", "NaN"), ("inf", "inf"), ("-inf", "-inf")] {
        for (path, field, value) in [
            (
                "soil.regions.0.x",
                "soil.regions[0]",
                format!("x = [0, {shown}], y = [0, 0.2]"),
            ),
            (
                "water.regions.1.y",
                "water.regions[1]",
                format!("x = [0.4, 0.8], y = [0, {shown}]"),
            ),
        ] {
            let arr = format!("[0.0, {src}]");
            assert_bad(&set(path, &arr), field, &value, "needs finite bounds");
        }
        assert_bad(
            &set("diagnostics.level_probes", &format!("[0.2, {src}]")),
            "diagnostics.level_probes[1]",
            shown,
            "must lie inside the tank, 0 < x < 0.8",
        );
    }
}

#[test]
fn nan_and_inf_in_integer_fields_are_type_errors() {
    for path in [
        "resolution.boundary_layers",
        "run.max_particles",
        "run.max_steps",
    ] {
        for src in ["nan", "inf"] {
            assert_malformed(&set(path, src), "invalid type: floating point");
        }
    }
}

// =============================================================================================
// The binary: exit code 2, the field on stderr, no panic, no output.

#[test]
fn cli_unknown_key() {
    assert_cli_rejects(
        &set("soil.permeabilty", "1"),
        &["unknown field `permeabilty`"],
    );
}

#[test]
fn cli_missing_table_and_field() {
    assert_cli_rejects(&remove("run"), &["missing field `run`"]);
    assert_cli_rejects(&remove("tank.width"), &["missing field `width`", "[tank]"]);
}

#[test]
fn cli_malformed_and_wrong_type() {
    assert_cli_rejects(
        &replace("width = 0.8", "width = 0.8 0.2"),
        &["malformed case file", "line 6"],
    );
    assert_cli_rejects(
        &set("tank.width", "\"wide\""),
        &["invalid type: string \"wide\""],
    );
}

#[test]
fn cli_out_of_range_values() {
    assert_cli_rejects(
        &set("soil.friction_angle", "120.0"),
        &["`soil.friction_angle` = 120", "(0, 90) degrees"],
    );
    assert_cli_rejects(
        &set("soil.poisson_ratio", "0.5"),
        &["`soil.poisson_ratio` = 0.5", "(0, 0.5)"],
    );
    assert_cli_rejects(
        &set("resolution.dx", "-0.01"),
        &["`resolution.dx` = -0.01", "> 0"],
    );
    assert_cli_rejects(
        &set("soil.density", "600.0"),
        &["`soil.density` = 600", "the soil would float"],
    );
    assert_cli_rejects(&set("gravity", "nan"), &["`gravity` = NaN"]);
}

#[test]
fn cli_regions_and_sheet_pile() {
    assert_cli_rejects(
        &set("soil.regions.0.x", "[0.0, 0.9]"),
        &["`soil.regions[0]`", "outside the tank"],
    );
    assert_cli_rejects(
        &set("sheet_pile.embedment", "0.3"),
        &["`sheet_pile.embedment` = 0.3", "must be < 0.18 m"],
    );
    assert_cli_rejects(
        &set("sheet_pile.top", "0.1"),
        &["`sheet_pile.top` = 0.1", "above the soil surface (0.2 m)"],
    );
}

#[test]
fn cli_too_many_particles_is_refused_quickly() {
    let t0 = Instant::now();
    let stderr = assert_cli_rejects(
        &set("resolution.dx", "1.0e-5"),
        &[
            "`resolution.dx` = 1e-5",
            "particles, over run.max_particles = 100000",
        ],
    );
    // Three invocations; allocating 4e9 particles would take far longer (or abort).
    assert!(t0.elapsed() < Duration::from_secs(20), "{:?}", t0.elapsed());
    let n = particle_count(&stderr);
    assert!(n > 3.8e9, "{stderr}");
}

#[test]
fn cli_command_line_overrides_are_validated() {
    let tmp = tempfile::tempdir().unwrap();
    let dam = cases_dir().join("dam_break.toml");
    let dam = dam.to_str().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    for (flag, v, needles) in [
        ("--dx", "0", vec!["`--dx` = 0", "resolution.dx"]),
        ("--dx", "nan", vec!["`--dx` = NaN", "resolution.dx"]),
        (
            "--dx",
            "1e-6",
            vec![
                "`resolution.dx` = 1e-6",
                "particles, over run.max_particles",
            ],
        ),
        ("--t-end", "-1", vec!["`--t-end` = -1", "run.t_end"]),
        ("--t-end", "inf", vec!["`--t-end` = inf", "run.t_end"]),
    ] {
        let arg = format!("{flag}={v}");
        assert_exit2(&run_cli(&["check", dam, &arg], tmp.path()), flag, &needles);
        assert_exit2(
            &run_cli(&["run", dam, &arg, "--out", o], tmp.path()),
            flag,
            &needles,
        );
        assert!(!out.exists());
    }
    assert!(listing(tmp.path()).is_empty());
}

#[test]
fn cli_unreadable_case_file() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("nope.toml");
    let m = missing.to_str().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    assert_exit2(
        &run_cli(&["check", m], tmp.path()),
        "missing file",
        &["cannot read case file", "nope.toml"],
    );
    assert_exit2(
        &run_cli(&["run", m, "--out", o], tmp.path()),
        "missing file",
        &["cannot read case file"],
    );
    let binary = tmp.path().join("binary.toml");
    std::fs::write(&binary, [0xff, 0xfe, b'n', b'a', 0x00, 0x80]).unwrap();
    let b = binary.to_str().unwrap();
    assert_exit2(
        &run_cli(&["check", b], tmp.path()),
        "non-UTF-8 file",
        &["binary.toml"],
    );
    assert_exit2(
        &run_cli(&["run", b, "--out", o], tmp.path()),
        "non-UTF-8 file",
        &["binary.toml"],
    );
    assert!(!out.exists());
    assert_eq!(listing(tmp.path()), vec!["binary.toml".to_string()]);
}

// ---------------------------------------------------------------------------------------------
// [inflow], [outflow], [failure].

/// BASE with a valid inflow (left side), weir (right side) and failure criterion, then the
/// edits `(path, value)`.
fn with_flow(edits: &[(&str, &str)]) -> String {
    let mut t = base();
    for (p, v) in [
        ("inflow.x", "[0.0, 0.39]"),
        ("inflow.level", "0.35"),
        ("inflow.rise_rate", "0.02"),
        ("inflow.max_level", "0.45"),
        ("outflow.x", "[0.41, 0.8]"),
        ("outflow.y", "[0.22, 0.5]"),
        ("failure.uplift", "0.5"),
    ] {
        set_in(&mut t, p, v);
    }
    for (p, v) in edits {
        set_in(&mut t, p, v);
    }
    render(&t)
}

#[test]
fn inflow_outflow_and_failure_tables_are_accepted() {
    assert_valid(&with_flow(&[]));
    let c = check(&with_flow(&[])).unwrap();
    let f = c.inflow_spec().unwrap();
    assert_eq!(f.cols, 39);
    // Spares: twice the rows from 0.35 to 0.45 (10 + 1) over 39 columns.
    assert_eq!(f.capacity, 2 * 11 * 39);
}

#[test]
fn inflow_fields_out_of_range_name_the_field() {
    assert_bad(
        &with_flow(&[("inflow.x", "[0.5, 0.9]")]),
        "inflow.x",
        "[0.5, 0.9]",
        "tank.width = 0.8",
    );
    assert_bad(
        &with_flow(&[("inflow.x", "[0.1, 0.105]")]),
        "inflow.x",
        "[0.1, 0.105]",
        "at least one particle",
    );
    assert_bad(
        &with_flow(&[("inflow.rise_rate", "-0.01")]),
        "inflow.rise_rate",
        "-0.01",
        "[0, 1] m/s",
    );
    assert_bad(
        &with_flow(&[("inflow.rise_rate", "nan")]),
        "inflow.rise_rate",
        "NaN",
        "[0, 1] m/s",
    );
    assert_bad(
        &with_flow(&[("inflow.level", "0.6")]),
        "inflow.level",
        "0.6",
        "0 < level <= 0.49",
    );
    assert_bad(
        &with_flow(&[("inflow.max_level", "0.3")]),
        "inflow.max_level",
        "0.3",
        "at least inflow.level = 0.35",
    );
    assert_bad(
        &with_flow(&[("inflow.capacity", "10")]),
        "inflow.capacity",
        "10",
        "one row of 39 particles",
    );
}

#[test]
fn outflow_and_failure_fields_name_the_field() {
    assert_bad(
        &with_flow(&[("outflow.y", "[0.3, 0.2]")]),
        "outflow.y",
        "[0.3, 0.2]",
        "y0 < y1",
    );
    assert_bad(
        &with_flow(&[("outflow.x", "[-0.1, 0.3]")]),
        "outflow.x",
        "[-0.1, 0.3]",
        "0 <= x0 < x1",
    );
    // A weir box over the inflow's own columns would drain every new row.
    let msg = invalid(&with_flow(&[("outflow.x", "[0.0, 0.8]")]));
    assert!(
        msg.contains("`outflow`") && msg.contains("must not overlap the inflow"),
        "{msg}"
    );
    assert_bad(
        &with_flow(&[("failure.uplift", "0")]),
        "failure.uplift",
        "0",
        "(0, 100]",
    );
    assert_bad(
        &with_flow(&[("failure.speed", "-1")]),
        "failure.speed",
        "-1",
        ">= 0 m/s",
    );
    let mut t = base();
    t.remove("sheet_pile");
    t.remove("diagnostics");
    set_in(&mut t, "failure.uplift", "0.5");
    let msg = invalid(&render(&t));
    assert!(
        msg.contains("`failure`") && msg.contains("[sheet_pile]"),
        "{msg}"
    );
}

#[test]
fn unknown_keys_in_the_new_tables_are_refused() {
    let msg = assert_malformed(
        &with_flow(&[("inflow.rate", "0.1")]),
        "unknown field `rate`",
    );
    assert!(
        msg.contains("rise_rate"),
        "the message should list the known fields: {msg}"
    );
    assert_malformed(
        &with_flow(&[("outflow.level", "0.1")]),
        "unknown field `level`",
    );
}

#[test]
fn inflow_without_water_is_refused() {
    let mut t = base();
    t.remove("water");
    t.remove("diagnostics");
    set_in(&mut t, "inflow.x", "[0.0, 0.3]");
    set_in(&mut t, "inflow.level", "0.3");
    let msg = invalid(&render(&t));
    assert!(msg.contains("`inflow`") && msg.contains("[water]"), "{msg}");
}

#[test]
fn rise_rate_override_needs_an_inflow() {
    let mut c = case::parse(BASE, "case.toml").unwrap();
    let o = case::Overrides {
        rise_rate: Some(0.01),
        ..Default::default()
    };
    let e = c.apply(&o).unwrap_err().to_string();
    assert!(e.contains("--rise-rate") && e.contains("[inflow]"), "{e}");
    let mut c = case::parse(&with_flow(&[]), "case.toml").unwrap();
    c.apply(&o).unwrap();
    assert_eq!(c.inflow.unwrap().rise_rate, 0.01);
}
