//! `seepsph validate`: runs each validation case of `cases/` through the library, extracts
//! its measure from the run, compares it with its reference (analytic, or published
//! experimental data in `reference/`), and reports a table, `validation.json` and one PNG
//! plot per case. README "Validation" documents every case, measure, reference and field.
//!
//! A case is a function `fn(&Ctx) -> Result<CaseOutcome, String>` in its own file; an `Err`
//! (a case file that does not parse, a run that fails) is reported as a failed case with its
//! message, never skipped.

pub mod column_collapse;
pub mod dam_break;
pub mod darcy;
pub mod hydrostatic;
pub mod plot;
pub mod quick;
pub mod sheet_pile;

use crate::case::{self, CaseFile};
use crate::cpu::{CpuSolver, StepError};
use crate::gpu::solver::GpuSolver;
use crate::output::Adapter;
use crate::sim::{self, RunLimits, RunResult, Solver};
use crate::state::State;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which solver runs the cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The GPU when a hardware adapter exists, else the CPU (with a notice): a software
    /// adapter is slower than the CPU path on the same cores.
    Auto,
    Cpu,
    Gpu,
}

/// What `validate` was asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    pub backend: Backend,
    pub gpu: crate::gpu::ContextOptions,
    /// Output folder: `DIR/validation.json`, `DIR/<case>.png`, `DIR/<case>/` (run outputs).
    pub out: PathBuf,
    /// Coarser / shorter runs where the measure allows; same tolerances.
    pub quick: bool,
    /// The resolution-convergence runs (finer than the default, beyond its 30-minute
    /// budget); same tolerances. Not with `quick`.
    pub fine: bool,
    /// Folder holding `cases/` and `reference/` (the repository root).
    pub root: PathBuf,
}

/// One compared quantity.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What is measured, e.g. "Z/L at T* = 0.381".
    pub measure: String,
    pub measured: f64,
    pub reference: f64,
    /// See `ErrorKind`.
    pub error: f64,
    pub error_kind: ErrorKind,
    /// |error| must not exceed this; `None`: reported only (no pass/fail).
    pub tolerance: Option<f64>,
    /// `None` when reported only.
    pub pass: Option<bool>,
    pub units: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorKind {
    /// measured / reference − 1.
    Relative,
    /// measured − reference (same units).
    Absolute,
    /// The measure is itself an error norm (reference 0): error = measured.
    Norm,
    /// measured / reference (reported; tolerance, if any, on |ratio − 1|).
    Ratio,
}

impl Check {
    pub fn new(
        measure: impl Into<String>,
        measured: f64,
        reference: f64,
        kind: ErrorKind,
        tolerance: Option<f64>,
        units: &str,
    ) -> Check {
        let error = match kind {
            ErrorKind::Relative => measured / reference - 1.0,
            ErrorKind::Absolute => measured - reference,
            ErrorKind::Norm => measured,
            ErrorKind::Ratio => measured / reference,
        };
        let dev = if kind == ErrorKind::Ratio {
            error - 1.0
        } else {
            error
        };
        // A NaN error (no measurement) fails.
        let pass = tolerance.map(|t| dev.abs() <= t);
        Check {
            measure: measure.into(),
            measured,
            reference,
            error,
            error_kind: kind,
            tolerance,
            pass,
            units: units.into(),
        }
    }
}

/// What a case function returns.
pub struct CaseOutcome {
    pub checks: Vec<Check>,
    pub plot: plot::Plot,
    /// The run behind the measure (its summary gives dx, particles, wall time).
    pub runs: Vec<RunInfo>,
    /// Free text: the measure's definition, the reference's source.
    pub notes: String,
}

/// The part of a run's summary the report keeps.
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    pub dir: String,
    pub dx: f64,
    pub t_end: f64,
    pub steps: u64,
    pub particles: usize,
    pub wall_s: f64,
    pub backend: String,
    pub adapter: String,
    pub status: String,
}

/// One case in the report.
#[derive(Debug, Clone, Serialize)]
pub struct CaseReport {
    pub name: String,
    pub title: String,
    pub case_files: Vec<String>,
    /// "ok", or why the case could not be measured (the case then fails).
    pub status: String,
    pub pass: bool,
    pub checks: Vec<Check>,
    pub plot: Option<String>,
    pub runs: Vec<RunInfo>,
    pub notes: String,
    pub wall_s: f64,
}

/// `validation.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub date: String,
    pub quick: bool,
    pub fine: bool,
    pub backend: Backend,
    pub seepsph_version: String,
    pub cases: Vec<CaseReport>,
    pub passed: usize,
    pub failed: usize,
    pub pass: bool,
    pub wall_s: f64,
}

type CaseFn = fn(&Ctx) -> Result<CaseOutcome, String>;

/// The registry: name, title, case files, function. Order = `validate all` order.
pub const CASES: &[(&str, &str, &[&str], CaseFn)] = &[
    (
        "hydrostatic",
        "Hydrostatic water column at rest",
        &["cases/hydrostatic.toml"],
        hydrostatic::run,
    ),
    (
        "dam_break",
        "Dam break surge front (Koshizuka & Oka 1996)",
        &["cases/dam_break.toml"],
        dam_break::run,
    ),
    (
        "column_collapse",
        "Dry granular column collapse (Bui et al. 2008)",
        &["cases/column_collapse.toml"],
        column_collapse::run,
    ),
    (
        "darcy",
        "Darcy flux through a held soil layer, steady seepage",
        darcy::CASE_FILES,
        darcy::run,
    ),
    (
        "quick_condition",
        "Quick condition: onset of lift at i_c = gamma'/gamma_w",
        &["cases/quick_condition.toml"],
        quick::run,
    ),
    (
        "sheet_pile",
        "Sheet-pile heave onset against Terzaghi's prism",
        &["cases/kodaka2001.toml"],
        sheet_pile::run,
    ),
];

pub fn case_names() -> Vec<&'static str> {
    CASES.iter().map(|c| c.0).collect()
}

/// What a case function gets: the options and its own output folder.
pub struct Ctx<'a> {
    pub opts: &'a Options,
    pub name: &'a str,
    /// `opts.out/<name>`.
    pub dir: PathBuf,
}

impl Ctx<'_> {
    pub fn quick(&self) -> bool {
        self.opts.quick
    }

    /// `--fine`: the finer resolutions of the convergence runs.
    pub fn fine(&self) -> bool {
        self.opts.fine && !self.opts.quick
    }

    /// Where a case file is: `root/file`.
    pub fn path(&self, file: &str) -> PathBuf {
        self.opts.root.join(file)
    }

    /// A case file under the root, with `edit` applied before validation.
    pub fn load(&self, file: &str, edit: impl FnOnce(&mut CaseFile)) -> Result<CaseFile, String> {
        let path = self.path(file);
        let mut c = case::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        edit(&mut c);
        case::validate(&c).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(c)
    }

    /// A case file edited as TOML before it is parsed (for keys the case schema may not have
    /// in this build, e.g. `[inflow]`), then validated.
    pub fn load_toml(
        &self,
        file: &str,
        edit: impl FnOnce(&mut toml::Table) -> Result<(), String>,
    ) -> Result<CaseFile, String> {
        let path = self.path(file);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        let mut t: toml::Table = text
            .parse()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        edit(&mut t)?;
        let text = toml::to_string(&t).map_err(|e| format!("{}: {e}", path.display()))?;
        let c = case::parse(&text, &path.display().to_string())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        case::validate(&c).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(c)
    }

    pub fn reference(&self, file: &str) -> PathBuf {
        self.opts.root.join("reference").join(file)
    }

    /// Run `case` to `t_end` with `sim::run` into `dir/sub`, calling `sample(t, state)` at
    /// each of `times` (ascending; extra landing targets of the solver) and at the end.
    /// Returns the run's result and the solver (its final state).
    pub fn run_sampled(
        &self,
        case: &CaseFile,
        file: &str,
        sub: &str,
        times: &[f64],
        sample: &mut dyn FnMut(f64, &State),
    ) -> Result<(RunResult, Box<dyn Solver>, RunInfo), String> {
        let setup = sim::setup(case);
        let params = setup.params;
        let mut solver = make_solver(self.opts, params, setup.state)?;
        let dir = self.dir.join(sub);
        let result = {
            let mut wrapped = Sampled {
                inner: solver.as_mut(),
                times: times.to_vec(),
                next: 0,
                sample,
            };
            sim::run(
                case,
                &self.path(file),
                &mut wrapped,
                setup.derived,
                &params,
                RunLimits {
                    t_end: case.run.t_end,
                    max_steps: 0,
                },
                &dir,
                false,
            )
            .map_err(|e| format!("writing {}: {e}", dir.display()))?
        };
        let s = &result.summary;
        let info = RunInfo {
            dir: dir.display().to_string(),
            dx: s.dx,
            t_end: s.t_end,
            steps: s.steps,
            particles: s.particles.total,
            wall_s: s.wall_s,
            backend: s.backend.clone(),
            adapter: s.adapter.name.clone(),
            status: s.status.clone(),
        };
        if let Some(e) = &result.error {
            return Err(format!("run {} failed: {e}", dir.display()));
        }
        Ok((result, solver, info))
    }
}

/// The solver for the options' backend (`Auto` falls back to the CPU with a notice).
pub fn make_solver(
    opts: &Options,
    params: crate::physics::Params,
    state: State,
) -> Result<Box<dyn Solver>, String> {
    if opts.backend == Backend::Cpu {
        return Ok(Box::new(CpuSolver::new(params, state)));
    }
    match GpuSolver::new(opts.gpu.clone(), params, state.clone()) {
        Ok(s) => Ok(Box::new(s)),
        Err(e) if opts.backend == Backend::Auto => {
            eprintln!("notice: GPU unavailable ({e}); running on the CPU");
            Ok(Box::new(CpuSolver::new(params, state)))
        }
        Err(e) => Err(e.to_string()),
    }
}

/// A solver that stops at extra times to hand its state to a closure.
struct Sampled<'a, 'b> {
    inner: &'a mut dyn Solver,
    times: Vec<f64>,
    next: usize,
    sample: &'b mut dyn FnMut(f64, &State),
}

impl Solver for Sampled<'_, '_> {
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError> {
        while self.next < self.times.len() && self.times[self.next] <= target {
            let ts = self.times[self.next];
            if self.inner.time() < ts {
                self.inner.advance(ts, max_steps)?;
                if self.inner.time() < ts {
                    return Ok(()); // step cap reached
                }
            }
            self.inner.check()?;
            let t = self.inner.time();
            (self.sample)(t, self.inner.state());
            self.next += 1;
        }
        self.inner.advance(target, max_steps)
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    fn dt_stats(&self) -> (f64, f64, f64) {
        self.inner.dt_stats()
    }
    fn state(&mut self) -> &State {
        self.inner.state()
    }
    fn check(&mut self) -> Result<(), StepError> {
        self.inner.check()
    }
    fn flow(&mut self) -> crate::cpu::inflow::InflowState {
        self.inner.flow()
    }
    fn snapshot(&mut self) -> crate::output::checkpoint::SolverSnapshot {
        self.inner.snapshot()
    }
    fn restore(&mut self, snap: &crate::output::checkpoint::SolverSnapshot) -> Result<(), String> {
        self.inner.restore(snap)
    }
    fn backend(&self) -> &'static str {
        self.inner.backend()
    }
    fn adapter(&self) -> Adapter {
        self.inner.adapter()
    }
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        self.inner.pass_times(reps)
    }
}

/// Run the named cases (`["all"]` = every case). `Err` = bad input (exit 2).
pub fn run_cases(names: &[String], opts: &Options) -> Result<Report, String> {
    let mut selected = Vec::new();
    for n in names {
        if n == "all" {
            selected.extend(CASES.iter());
        } else if let Some(c) = CASES.iter().find(|c| c.0 == n) {
            selected.push(c);
        } else {
            return Err(format!(
                "unknown validation case `{n}`: expected all or one of {}",
                case_names().join(", ")
            ));
        }
    }
    // `auto` on a software adapter takes the CPU path, decided once for all the cases.
    let requested = opts.backend;
    let resolved;
    let opts = if opts.backend == Backend::Auto
        && crate::gpu::context::leave_software_adapter(&opts.gpu)
    {
        resolved = Options {
            backend: Backend::Cpu,
            ..opts.clone()
        };
        &resolved
    } else {
        opts
    };
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| format!("creating {}: {e}", opts.out.display()))?;
    plot::register_font();
    let t0 = Instant::now();
    let mut cases = Vec::new();
    for (name, title, files, f) in selected {
        let ctx = Ctx {
            opts,
            name,
            dir: opts.out.join(name),
        };
        eprintln!("validate: {name} ...");
        let tc = Instant::now();
        let r = match f(&ctx) {
            Ok(o) => {
                let png = opts.out.join(format!("{name}.png"));
                let plot = match o.plot.draw(&png) {
                    Ok(()) => Some(png.display().to_string()),
                    Err(e) => {
                        eprintln!("warning: plot {}: {e}", png.display());
                        None
                    }
                };
                let pass = !o.checks.is_empty() && o.checks.iter().all(|c| c.pass != Some(false));
                CaseReport {
                    name: name.to_string(),
                    title: title.to_string(),
                    case_files: files.iter().map(|s| s.to_string()).collect(),
                    status: "ok".into(),
                    pass,
                    checks: o.checks,
                    plot,
                    runs: o.runs,
                    notes: o.notes,
                    wall_s: tc.elapsed().as_secs_f64(),
                }
            }
            Err(e) => CaseReport {
                name: name.to_string(),
                title: title.to_string(),
                case_files: files.iter().map(|s| s.to_string()).collect(),
                status: e,
                pass: false,
                checks: Vec::new(),
                plot: None,
                runs: Vec::new(),
                notes: String::new(),
                wall_s: tc.elapsed().as_secs_f64(),
            },
        };
        eprintln!(
            "validate: {name}: {} ({:.1} s)",
            if r.pass { "pass" } else { "FAIL" },
            r.wall_s
        );
        cases.push(r);
    }
    let passed = cases.iter().filter(|c| c.pass).count();
    let failed = cases.len() - passed;
    let report = Report {
        date: utc_now(),
        quick: opts.quick,
        fine: opts.fine && !opts.quick,
        backend: requested,
        seepsph_version: env!("CARGO_PKG_VERSION").into(),
        passed,
        failed,
        pass: failed == 0,
        cases,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&report).expect("report serialises");
    let path = opts.out.join("validation.json");
    crate::output::write_atomic(&path, json.as_bytes())
        .map_err(|e| format!("writing {}: {e}", path.display()))?;
    Ok(report)
}

fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

fn fmt_err(c: &Check) -> (String, String) {
    let pct = |v: f64| format!("{:+.1}%", v * 100.0);
    match c.error_kind {
        ErrorKind::Relative => (
            pct(c.error),
            c.tolerance
                .map(|t| format!("±{:.0}%", t * 100.0))
                .unwrap_or("-".into()),
        ),
        ErrorKind::Norm => (
            format!("{:.2}%", c.error * 100.0),
            c.tolerance
                .map(|t| format!("≤{:.0}%", t * 100.0))
                .unwrap_or("-".into()),
        ),
        ErrorKind::Absolute => (
            fmt_num(c.error),
            c.tolerance
                .map(|t| format!("≤{}", fmt_num(t)))
                .unwrap_or("-".into()),
        ),
        ErrorKind::Ratio => (
            format!("ratio {:.3}", c.error),
            c.tolerance
                .map(|t| format!("±{:.0}%", t * 100.0))
                .unwrap_or("reported".into()),
        ),
    }
}

/// A status message on one line: its lines that say something, joined, at most 160 chars
/// (the whole message is in validation.json).
fn short(s: &str) -> String {
    let one: Vec<&str> = s
        .lines()
        .map(str::trim)
        .filter(|l| {
            l.chars().any(char::is_alphanumeric) && !l.starts_with(|c: char| c.is_ascii_digit())
        })
        .collect();
    let j = one.join(" ");
    if j.chars().count() > 160 {
        format!("{}…", j.chars().take(159).collect::<String>())
    } else {
        j
    }
}

/// The table, one row per check (a case that could not be measured: one FAIL row).
pub fn table(r: &Report) -> String {
    let mut rows = vec![[
        "case".to_string(),
        "measure".into(),
        "measured".into(),
        "reference".into(),
        "error".into(),
        "tolerance".into(),
        "result".into(),
    ]];
    for c in &r.cases {
        if c.status != "ok" {
            rows.push([
                c.name.clone(),
                format!("not measured: {}", short(&c.status)),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "FAIL".into(),
            ]);
            continue;
        }
        for k in &c.checks {
            let (e, t) = fmt_err(k);
            let unit = if k.units.is_empty() {
                String::new()
            } else {
                format!(" {}", k.units)
            };
            rows.push([
                c.name.clone(),
                k.measure.clone(),
                format!("{}{unit}", fmt_num(k.measured)),
                format!("{}{unit}", fmt_num(k.reference)),
                e,
                t,
                match k.pass {
                    Some(true) => "pass".into(),
                    Some(false) => "FAIL".into(),
                    None => "reported".into(),
                },
            ]);
        }
    }
    let n = rows[0].len();
    let w: Vec<usize> = (0..n)
        .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
        .collect();
    let mut s = String::new();
    for (i, r) in rows.iter().enumerate() {
        let line: Vec<String> = r
            .iter()
            .zip(&w)
            .map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count())))
            .collect();
        s.push_str(line.join("  ").trim_end());
        s.push('\n');
        if i == 0 {
            s.push_str(
                &w.iter()
                    .map(|w| "-".repeat(*w))
                    .collect::<Vec<_>>()
                    .join("  "),
            );
            s.push('\n');
        }
    }
    s.push_str(&format!(
        "{} of {} cases pass ({}, {})\n",
        r.passed,
        r.passed + r.failed,
        if r.quick {
            "quick"
        } else if r.fine {
            "fine"
        } else {
            "standard"
        },
        r.date
    ));
    s
}

/// The same rows as a Markdown table (for the README).
pub fn markdown(r: &Report) -> String {
    let mut s = String::from(
        "| case | measure | measured | reference | error | tolerance | result |\n|---|---|---|---|---|---|---|\n",
    );
    for c in &r.cases {
        if c.status != "ok" {
            s.push_str(&format!(
                "| {} | not measured: {} | | | | | FAIL |\n",
                c.name,
                short(&c.status).replace('|', "/")
            ));
            continue;
        }
        for k in &c.checks {
            let (e, t) = fmt_err(k);
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                c.name,
                k.measure,
                fmt_num(k.measured),
                fmt_num(k.reference),
                e,
                t,
                match k.pass {
                    Some(true) => "pass",
                    Some(false) => "**FAIL**",
                    None => "reported",
                }
            ));
        }
    }
    s
}

/// `YYYY-MM-DD HH:MM UTC` from the system clock (civil-from-days, Howard Hinnant).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        (rem % 3600) / 60
    )
}

/// Rows of a `series.csv` as (header, rows of numbers).
pub fn read_series(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    Ok((header, rows))
}

/// Column `name` of a series.
pub fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Result<Vec<f64>, String> {
    let j = header
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| format!("series.csv has no column `{name}`"))?;
    Ok(rows
        .iter()
        .map(|r| r.get(j).copied().unwrap_or(f64::NAN))
        .collect())
}

/// Two-column numeric CSV with `#` comments and one header line.
pub fn read_xy(path: &Path) -> Result<Vec<(f64, f64)>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let mut out = Vec::new();
    for l in text.lines() {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let v: Vec<&str> = l.split(',').collect();
        match (
            v.first().map(|s| s.trim().parse::<f64>()),
            v.get(1).map(|s| s.trim().parse::<f64>()),
        ) {
            (Some(Ok(a)), Some(Ok(b))) => out.push((a, b)),
            _ if out.is_empty() => continue, // the header
            _ => return Err(format!("{}: bad line `{l}`", path.display())),
        }
    }
    Ok(out)
}

/// Set `table.key = value` in a TOML table, creating the table; `path` = ["inflow", "level"].
pub fn set_toml(t: &mut toml::Table, path: &[&str], value: toml::Value) -> Result<(), String> {
    let (last, head) = path.split_last().ok_or("empty TOML path")?;
    let mut cur = t;
    for k in head {
        cur = cur
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{k}` is not a table"))?;
    }
    cur.insert(last.to_string(), value);
    Ok(())
}
