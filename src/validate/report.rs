//! The result of `validate`: one `Check` per compared quantity, a `CaseReport` per case,
//! the `Report` written as validation.json, and its terminal table and Markdown table.

use super::{plot, Backend};
use serde::Serialize;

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
    /// GPU only: whether the run put its particles in cell order by phase (`--reorder`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_reorder: Option<bool>,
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
    /// `--integrator`, or "as in the case files".
    pub integrator: String,
    /// `--drag`, or "as in the case files".
    pub drag: String,
    /// `--cfl`; null: as in the case files.
    pub cfl: Option<f64>,
    /// `--soil-gradient`, or "as in the case files".
    pub soil_gradient: String,
    /// `--delta-form`, or "as in the case files".
    pub delta_form: String,
    pub backend: Backend,
    pub seepsph_version: String,
    pub cases: Vec<CaseReport>,
    pub passed: usize,
    pub failed: usize,
    pub pass: bool,
    pub wall_s: f64,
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

/// The same rows as a Markdown table (for docs/validation.md).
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
