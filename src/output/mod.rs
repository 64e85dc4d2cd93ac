//! Output files of a run (docs/outputs.md): summary.json and series.csv. Files that a
//! reader could take as whole are written atomically (temporary file + rename).

pub mod checkpoint;
pub mod fields;
pub mod identity;
pub mod vtk;
mod vtk_read;

use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    let tmp = path.with_file_name(name);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    // The rename itself reaches the disk with the folder's metadata.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// The columns of series.csv, in order. Kept stable: scripts read them by name.
pub const SERIES_COLUMNS: &[&str] = &[
    "t",
    "dt",
    "step",
    "ke_water",
    "ke_soil",
    "vmax_water",
    "vmax_soil",
    "mass_water",
    "mass_soil",
    "n_water",
    "n_soil",
    "level_up",
    "level_down",
    "head_difference",
    "uplift",
    "uplift_rate",
    "mass_in",
    "mass_out",
    "mass_sediment",
    "uplift_upstream",
    "mass_under_pile",
];

/// One row of series.csv. Quantities a case does not define are NaN (written `nan`).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct SeriesRow {
    pub t: f64,
    pub dt: f64,
    pub step: u64,
    pub ke_water: f64,
    pub ke_soil: f64,
    pub vmax_water: f64,
    pub vmax_soil: f64,
    pub mass_water: f64,
    pub mass_soil: f64,
    pub n_water: u64,
    pub n_soil: u64,
    pub level_up: f64,
    pub level_down: f64,
    pub head_difference: f64,
    pub uplift: f64,
    /// Mean upward speed of the heave prism [m/s].
    pub uplift_rate: f64,
    /// Water mass added by the inflow and removed by the outflow so far [kg/m].
    pub mass_in: f64,
    pub mass_out: f64,
    /// Eroded soil (sediment) in suspension now [kg/m]; part of mass_soil.
    pub mass_sediment: f64,
    /// Mean uplift [m] of the soil that started in the D/2 x D prism upstream of the pile
    /// (negative: the ground there settles as sand is carried away from under it).
    pub uplift_upstream: f64,
    /// Soil (soil and sediment) that started at or upstream of the pile's upstream face and
    /// now lies downstream of its downstream face [kg/m]: sand carried under the pile's tip.
    pub mass_under_pile: f64,
}

impl SeriesRow {
    pub fn csv(&self) -> String {
        let f = |v: f64| {
            if v.is_finite() {
                format!("{v:e}")
            } else {
                "nan".to_string()
            }
        };
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            f(self.t),
            f(self.dt),
            self.step,
            f(self.ke_water),
            f(self.ke_soil),
            f(self.vmax_water),
            f(self.vmax_soil),
            f(self.mass_water),
            f(self.mass_soil),
            self.n_water,
            self.n_soil,
            f(self.level_up),
            f(self.level_down),
            f(self.head_difference),
            f(self.uplift),
            f(self.uplift_rate),
            f(self.mass_in),
            f(self.mass_out),
            f(self.mass_sediment),
            f(self.uplift_upstream),
            f(self.mass_under_pile),
        )
    }
}

/// series.csv, appended one whole line per `write` call (a single `write_all` of the line,
/// unbuffered), so a killed run keeps its rows and leaves at most one cut last line.
pub struct SeriesWriter {
    file: std::fs::File,
    len: u64,
}

impl SeriesWriter {
    pub fn create(path: &Path) -> std::io::Result<SeriesWriter> {
        let mut file = std::fs::File::create(path)?;
        let header = format!("{}\n", SERIES_COLUMNS.join(","));
        file.write_all(header.as_bytes())?;
        Ok(SeriesWriter {
            file,
            len: header.len() as u64,
        })
    }

    /// Continue an existing series.csv after its first `len` bytes (a resumed run: rows
    /// written after the checkpoint are dropped, so none is duplicated).
    pub fn append(path: &Path, len: u64) -> std::io::Result<SeriesWriter> {
        Self::holds_rows(path, len)?;
        let file = std::fs::OpenOptions::new().write(true).open(path)?;
        file.set_len(len)?;
        let mut file = std::fs::OpenOptions::new().append(true).open(path)?;
        file.flush()?;
        Ok(SeriesWriter { file, len })
    }

    /// The series at `path` holds at least `len` bytes and a row ends there: a resumed run
    /// cuts it only at a row boundary (checked before `--resume` starts, and by `append`).
    pub fn holds_rows(path: &Path, len: u64) -> std::io::Result<()> {
        use std::io::{Read, Seek, SeekFrom};
        let mut f = std::fs::File::open(path)?;
        let have = f.metadata()?.len();
        let mut last = [0u8; 1];
        let ends_row = len > 0
            && len <= have
            && f.seek(SeekFrom::Start(len - 1))
                .and_then(|_| f.read_exact(&mut last))
                .is_ok()
            && last[0] == b'\n';
        if ends_row {
            Ok(())
        } else {
            Err(std::io::Error::other(format!(
                "{} ({have} bytes) does not hold the {len} bytes of rows the checkpoint \
                 counted, ending a row: it is not the series of the checkpoint's run",
                path.display()
            )))
        }
    }

    pub fn write(&mut self, row: &SeriesRow) -> std::io::Result<()> {
        let line = row.csv();
        self.file.write_all(line.as_bytes())?;
        self.len += line.len() as u64;
        Ok(())
    }

    /// Bytes written so far (header included).
    pub fn len(&self) -> u64 {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Counts {
    pub water: usize,
    pub soil: usize,
    pub wall: usize,
    pub pile: usize,
    pub grid: usize,
    /// Idle slots: the inflow's spare particles not yet added, and water the outflow took.
    pub idle: usize,
    pub total: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Adapter {
    pub name: String,
    pub backend: String,
}

/// summary.json (docs/outputs.md documents every field).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The run's identity (run.json); null for runs made through the library without one.
    pub run_id: Option<String>,
    pub case: String,
    pub case_file: String,
    /// The `--set KEY=VALUE` options the case was run with, as given.
    pub set: Vec<String>,
    pub backend: String,
    pub adapter: Adapter,
    /// GPU only: whether the particles were put in cell order by phase every 50 steps
    /// (`gpu::reorder`; on for a hardware adapter, off for a software one, unless chosen).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_reorder: Option<bool>,
    pub threads: usize,
    pub particles: Counts,
    pub dx: f64,
    pub h: f64,
    pub steps: u64,
    pub t_end: f64,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    /// wall_s / t_end: what a simulated second costs (0 before the first step).
    pub wall_s_per_simulated_s: f64,
    /// `run.integrator`, and its force evaluations (momentum passes) per step.
    pub integrator: String,
    pub force_evaluations_per_step: u32,
    /// `run.drag`: "explicit" or "implicit".
    pub drag: String,
    /// Smallest and largest dt [s]; `dt_min` leaves out the steps shortened to land on an
    /// output time, whose smallest is `dt_min_landing` (null when none was).
    pub dt_min: f64,
    pub dt_max: f64,
    pub dt_min_landing: Option<f64>,
    pub status: String,
    pub derived: crate::case::Derived,
    /// Inflow/outflow and the time-acceleration factors, for cases with them.
    pub flow: Option<FlowSummary>,
    /// Heave detection, for cases with a `[failure]` table.
    pub failure: Option<FailureSummary>,
    /// The erosion law and what it washed out, for cases with an `[erosion]` table.
    pub erosion: Option<ErosionSummary>,
    /// Sand carried under the pile and the ground settling upstream, for cases with a
    /// sheet pile.
    pub piping: Option<PipingSummary>,
    /// The classical answers for the case's own pile and soil (Terzaghi's prism head, the
    /// exit gradient), and the onset against them, for cases with a sheet pile in wet soil.
    pub sheet_pile: Option<SheetPileSummary>,
}

/// summary.json `sheet_pile`.
#[derive(Debug, Clone, Serialize)]
pub struct SheetPileSummary {
    #[serde(flatten)]
    pub classical: crate::seepage::PileAnswer,
    /// The detected onset head over Terzaghi's head (null without an onset).
    pub onset_to_terzaghi: Option<f64>,
}

/// summary.json `piping`: what the failure does after the heave, from the series rows.
#[derive(Debug, Clone, Serialize)]
pub struct PipingSummary {
    /// First series row with soil carried under the pile: its time and head difference
    /// (null when none).
    pub first_time_s: Option<f64>,
    pub first_head_difference_m: Option<f64>,
    /// Largest and final soil mass carried under the pile [kg/m] (series `mass_under_pile`).
    pub max_mass_kg_per_m: f64,
    pub final_mass_kg_per_m: f64,
    /// Final mean uplift of the prisms downstream (the heave prism) and upstream of the
    /// pile [m], series `uplift` and `uplift_upstream`.
    pub final_uplift_m: f64,
    pub final_uplift_upstream_m: f64,
    /// Largest mean uplift of the heave prism over the run [m].
    pub max_uplift_m: f64,
    /// The measures in words.
    pub definition: String,
}

/// summary.json `erosion`.
#[derive(Debug, Clone, Serialize)]
pub struct ErosionSummary {
    /// Upward local hydraulic gradient that detaches a free grain.
    pub critical_gradient: f64,
    /// Effective pressure [Pa] below which a grain is free.
    pub contact_pressure_pa: f64,
    /// First series row with sediment: its time and head difference (null when none).
    pub first_time_s: Option<f64>,
    pub first_head_difference_m: Option<f64>,
    /// Largest and final sediment mass over the series rows [kg/m], and the largest as a
    /// fraction of the soil mass.
    pub max_mass_kg_per_m: f64,
    pub max_fraction_of_soil: f64,
    pub final_mass_kg_per_m: f64,
}

/// summary.json `flow`.
#[derive(Debug, Clone, Serialize)]
pub struct FlowSummary {
    /// Rise of the upstream target level [m/s] and how much faster that is than the
    /// experiment's 2 cm/min (Kodaka et al. 2001).
    pub rise_rate_m_per_s: f64,
    pub rise_factor_vs_experiment: f64,
    /// Soil stiffness scale (E used / E of the case).
    pub stiffness_scale: f64,
    pub inflow_level_m: f64,
    pub inflow_max_level_m: f64,
    pub inflow_capacity: u64,
    pub particles_added: u64,
    pub particles_removed: u64,
    pub mass_in: f64,
    pub mass_out: f64,
}

/// summary.json `failure`.
#[derive(Debug, Clone, Serialize)]
pub struct FailureSummary {
    pub detected: bool,
    /// Onset time and the head difference and prism uplift then (null when not detected).
    pub time_s: Option<f64>,
    pub head_difference_m: Option<f64>,
    pub uplift_m: Option<f64>,
    /// Which test fired ("uplift" or "speed"), or null.
    pub fired: Option<String>,
    /// True when the run ended `failure.stop_after` seconds after the onset, before
    /// `run.t_end`.
    pub stopped_after_onset: bool,
    /// The criterion in words, with its numbers.
    pub criterion: String,
}

impl Summary {
    pub fn write(&self, dir: &Path) -> std::io::Result<PathBuf> {
        let path = dir.join("summary.json");
        let text = serde_json::to_string_pretty(self).expect("summary serialises");
        write_atomic(&path, text.as_bytes())?;
        Ok(path)
    }
}
