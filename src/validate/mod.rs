//! `seepsph validate`: runs each validation case of `cases/` through the library, extracts
//! its measure from the run, compares it with its reference (analytic, or published
//! experimental data in `reference/`), and reports a table, `validation.json` and one PNG
//! plot per case. docs/validation.md documents every case, measure, reference and field.
//!
//! A case is a function `fn(&Ctx) -> Result<CaseOutcome, String>` in its own file; an `Err`
//! (a case file that does not parse, a run that fails) is reported as a failed case with its
//! message, never skipped. This module owns the registry and the driver; `report` the
//! result types and tables, `context` what a case function gets, `io` the file helpers.

pub mod collapse_profile;
pub mod column_collapse;
pub mod consolidation;
pub mod context;
pub mod dam_break;
pub mod darcy;
pub mod hydrostatic;
pub mod io;
pub mod plot;
pub mod quick;
pub mod report;
pub mod sheet_pile;

pub use crate::backend::Backend;
pub use context::Ctx;
pub use io::{column, read_series, read_xy, set_toml, utc_now};
pub use report::{markdown, table, CaseOutcome, CaseReport, Check, ErrorKind, Report, RunInfo};

use std::path::PathBuf;
use std::time::Instant;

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
    /// `--integrator`: every case's `run.integrator` set to this (None: as in the files).
    pub integrator: Option<String>,
    /// `--drag`: every case's `run.drag` set to this (None: as in the files).
    pub drag: Option<String>,
    /// `--cfl`: every case's `run.cfl` set to this (None: as in the files).
    pub cfl: Option<f64>,
    /// `--soil-gradient`: every case's `soil.gradient` set to this (None: as in the files).
    pub soil_gradient: Option<String>,
    /// `--delta-form`: every case's `water.delta_form` set to this (None: as in the files).
    pub delta_form: Option<String>,
    /// `--reorder`: the GPU's reorder into cell order by phase forced on or off (None: on
    /// for a hardware adapter, off for a software one; `gpu::solver::GpuSolver::set_reorder`).
    pub reorder: Option<bool>,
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
        "consolidation",
        "Terzaghi 1D consolidation under a surface load",
        &["cases/consolidation.toml"],
        consolidation::run,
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
    if let Some(c) = opts.cfl {
        if !(c.is_finite() && c > 0.0 && c < 1.0) {
            return Err(format!(
                "`--cfl` = {c}: must lie in the open interval (0, 1) (it sets run.cfl of every case)"
            ));
        }
    }
    // `auto` on a software adapter takes the CPU path, decided once for all the cases.
    let requested = opts.backend;
    let resolved = Options {
        backend: crate::backend::choose(opts.backend, &opts.gpu, None)?,
        ..opts.clone()
    };
    let opts = &resolved;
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
        integrator: opts
            .integrator
            .clone()
            .unwrap_or_else(|| "as in the case files".into()),
        drag: opts
            .drag
            .clone()
            .unwrap_or_else(|| "as in the case files".into()),
        cfl: opts.cfl,
        soil_gradient: opts
            .soil_gradient
            .clone()
            .unwrap_or_else(|| "as in the case files".into()),
        delta_form: opts
            .delta_form
            .clone()
            .unwrap_or_else(|| "as in the case files".into()),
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
