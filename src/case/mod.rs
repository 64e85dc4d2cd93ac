//! Case files: loading and parsing (here), the TOML schema (`schema`), command-line
//! overrides (`overrides`), the queries the solver setup asks of a case (`queries`), field
//! validation with errors that name the field, the bad value and the allowed range
//! (`validation`, `validation_flow`, `validation_pile`), the derived constants (`derive`),
//! the particles (`geometry`) and the surface load (`load`).

mod bulk;
mod defaults;
pub mod derive;
pub mod geometry;
pub mod load;
mod overrides;
pub mod problem;
mod queries;
pub mod schema;
pub mod settings;
mod validation;
mod validation_flow;
mod validation_pile;

pub use derive::Derived;
pub use overrides::Overrides;
pub use queries::{estimate_particles, InflowSpec};
pub use schema::*;
pub use settings::{apply_sets, read_with_sets};
use std::path::Path;
pub use validation::validate;
pub use validation_flow::{MAX_STEPS, MIN_DT0};

/// A bad case file. Every variant names what to fix; the CLI maps all of them to exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {msg}")]
    Io { path: String, msg: String },
    #[error("malformed case file {path}: {msg}")]
    Parse { path: String, msg: String },
    #[error("invalid case: `{field}` = {value}: {expected}")]
    Field {
        field: String,
        value: String,
        expected: String,
    },
}

pub(crate) fn bad(
    field: &str,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> CaseError {
    CaseError::Field {
        field: field.to_string(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// Read and parse a case file (no validation).
pub fn load(path: &Path) -> Result<CaseFile, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| CaseError::Io {
        path: path.display().to_string(),
        msg: e.to_string(),
    })?;
    parse(&text, &path.display().to_string())
}

/// Parse case text; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<CaseFile, CaseError> {
    let mut case: CaseFile = toml::from_str(text).map_err(|e| CaseError::Parse {
        path: origin.to_string(),
        msg: e.to_string().trim_end().to_string(),
    })?;
    problem::derive(&mut case)?;
    Ok(case)
}

/// A case from its text (`origin` names it in errors) with the command line's overrides
/// applied, validated: what `check`, `run`, `bench` and `sweep` run.
pub fn parse_validated(text: &str, origin: &str, o: &Overrides) -> Result<CaseFile, CaseError> {
    let mut case = parse(text, origin)?;
    case.apply(o)?;
    validate(&case)?;
    Ok(case)
}

/// Parse and validate in one go.
pub fn load_validated(path: &Path) -> Result<CaseFile, CaseError> {
    let case = load(path)?;
    validate(&case)?;
    Ok(case)
}
