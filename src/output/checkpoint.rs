//! Checkpoints: the whole solver state of a run, written atomically, checksummed, exact.
//!
//! File `DIR/checkpoint.SSSSSSSSSSSS.bin` (S = the step, twelve digits), little endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SEEPCKPT` |
//! | 4 | format version (`VERSION`) |
//! | 8 | body length L |
//! | L | body: run spec (JSON), frame cursor (JSON), backend, time (f64 bits), step, particle arrays in solver order (pos, vel, rho, stress, pressure, kind, id, pos0, vel_adv, rho_kin, residual; version 4 has no residual), the backend's clock bytes, solver counters (u32), the integrator's carried rates (`solver::Carried`, empty for the predictor-corrector), the run loop's cursor |
//! | 4 | CRC-32 (crc32fast) of everything before it |
//!
//! Floating-point values are stored as their bits, so a restored run continues bit for bit.
//! Written through `write_atomic` (temporary file, fsync, rename); the last `KEEP` are kept.
//! A damaged file (cut, flipped bytes) fails its length or checksum test and the previous
//! checkpoint is used, with a warning.

use crate::state::State;
use glam::Vec2;
use std::path::{Path, PathBuf};

pub const MAGIC: &[u8; 8] = b"SEEPCKPT";
pub const VERSION: u32 = 5;
/// The oldest version read: 4 lacks the residuals of the compensated sums (read as zero,
/// so a v4 run continues, no longer bit for bit with the binary that wrote it).
pub const OLDEST_READ: u32 = 4;
/// Checkpoints kept in a run folder (the newest ones).
pub const KEEP: usize = 2;
/// Default wall-clock interval between checkpoints, s (`run --checkpoint-every`).
pub const DEFAULT_EVERY_S: f64 = 600.0;

/// Everything a backend needs to continue exactly where it stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSnapshot {
    /// "cpu" or "gpu": a checkpoint resumes on the backend that wrote it.
    pub backend: String,
    /// Particles in the solver's own order (the CPU reorders them into cell order).
    pub state: State,
    pub time: f64,
    pub steps: u64,
    /// The backend's clock, opaque here: CPU `[last_dt, dt_min, dt_max]` as f32; GPU the
    /// 64-byte `Clock` followed by the f64 landing target.
    pub clock: Vec<u8>,
    /// Solver counters (e.g. inflow/outflow state); empty for solvers without any.
    pub counters: Vec<u32>,
    /// The rates the integrator carries from one step to the next (`solver::Carried` as
    /// bytes: the leapfrog's); empty for the predictor-corrector.
    pub carried: Vec<u8>,
}

/// Where the run loop stood at the checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopCursor {
    pub next_out: f64,
    pub next_frame: f64,
    pub k_frame: u64,
    pub last_row_step: u64,
    /// Bytes of series.csv that belong to the run up to here (resume truncates to it).
    pub series_len: u64,
    /// Wall time of the time loop so far, s.
    pub wall_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The run's options (JSON; `RunSpec` of the binary): enough to rebuild the run.
    pub spec: String,
    /// The frame/VTK output cursor (JSON), empty without frame output.
    pub frames: String,
    pub solver: SolverSnapshot,
    pub cursor: LoopCursor,
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    Damaged { path: String, reason: String },
    #[error(
        "no checkpoint in {0} (a run writes DIR/checkpoint.*.bin; was it run with this version?)"
    )]
    None(String),
    #[error("no valid checkpoint in {dir}: {reasons}")]
    AllDamaged { dir: String, reasons: String },
}

struct W(Vec<u8>);

impl W {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn pod<T: bytemuck::Pod>(&mut self, v: &[T]) {
        self.bytes(bytemuck::cast_slice(v));
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> R<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.b.len() - self.at {
            return Err(format!("truncated at byte {}", self.at));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.u64()?;
        let n = usize::try_from(n).map_err(|_| "length out of range".to_string())?;
        self.take(n)
    }
    fn string(&mut self) -> Result<String, String> {
        String::from_utf8(self.bytes()?.to_vec()).map_err(|_| "text is not UTF-8".into())
    }
    /// `n` elements of T (the stored length must match).
    fn pod<T: bytemuck::Pod>(&mut self, n: usize) -> Result<Vec<T>, String> {
        let b = self.bytes()?;
        if b.len() != n * std::mem::size_of::<T>() {
            return Err(format!("array of {} bytes, expected {n} elements", b.len()));
        }
        Ok(bytemuck::pod_collect_to_vec(b))
    }
}

impl Checkpoint {
    pub fn to_bytes(&self) -> Vec<u8> {
        self.encode(VERSION)
    }

    /// The file in format `version` (`OLDEST_READ..=VERSION`; older than 5: no residuals).
    fn encode(&self, version: u32) -> Vec<u8> {
        let s = &self.solver;
        let st = &s.state;
        let mut w = W(Vec::new());
        w.bytes(self.spec.as_bytes());
        w.bytes(self.frames.as_bytes());
        w.bytes(s.backend.as_bytes());
        w.f64(s.time);
        w.u64(s.steps);
        w.u64(st.len() as u64);
        w.pod::<Vec2>(&st.pos);
        w.pod::<Vec2>(&st.vel);
        w.pod(&st.rho);
        w.pod::<[f32; 4]>(&st.stress);
        w.pod(&st.pressure);
        w.pod(&st.kind);
        w.pod(&st.id);
        w.pod::<Vec2>(&st.pos0);
        w.pod::<Vec2>(&st.vel_adv);
        w.pod(&st.rho_kin);
        if version >= 5 {
            w.pod::<[f32; 4]>(&st.residual);
        }
        w.bytes(&s.clock);
        w.pod(&s.counters);
        w.bytes(&s.carried);
        let c = &self.cursor;
        w.f64(c.next_out);
        w.f64(c.next_frame);
        w.u64(c.k_frame);
        w.u64(c.last_row_step);
        w.u64(c.series_len);
        w.f64(c.wall_s);
        let body = w.0;
        let mut out = Vec::with_capacity(body.len() + 24);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&version.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&body);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Parse and verify (magic, version, length, checksum, then every array's length).
    pub fn from_bytes(b: &[u8]) -> Result<Checkpoint, String> {
        if b.len() < 24 {
            return Err(format!("{} bytes: too short for a checkpoint", b.len()));
        }
        if &b[..8] != MAGIC {
            return Err("not a seepsph checkpoint (bad magic)".into());
        }
        let version = u32::from_le_bytes(b[8..12].try_into().unwrap());
        if !(OLDEST_READ..=VERSION).contains(&version) {
            return Err(format!(
                "checkpoint format version {version}, this seepsph reads {OLDEST_READ} to \
                 {VERSION}"
            ));
        }
        let len = u64::from_le_bytes(b[12..20].try_into().unwrap());
        if len != (b.len() - 24) as u64 {
            return Err(format!(
                "truncated or padded: body of {} bytes, header says {len}",
                b.len() - 24
            ));
        }
        let (data, crc) = b.split_at(b.len() - 4);
        let crc = u32::from_le_bytes(crc.try_into().unwrap());
        if crc32fast::hash(data) != crc {
            return Err("checksum mismatch (the file is damaged)".into());
        }
        let mut r = R {
            b: &data[20..],
            at: 0,
        };
        let spec = r.string()?;
        let frames = r.string()?;
        let backend = r.string()?;
        let time = r.f64()?;
        let steps = r.u64()?;
        let n = r.u64()? as usize;
        if n > data.len() {
            return Err(format!("particle count {n} larger than the file"));
        }
        let state = State {
            pos: r.pod(n)?,
            vel: r.pod(n)?,
            rho: r.pod(n)?,
            stress: r.pod(n)?,
            pressure: r.pod(n)?,
            kind: r.pod(n)?,
            id: r.pod(n)?,
            pos0: r.pod(n)?,
            vel_adv: r.pod(n)?,
            rho_kin: r.pod(n)?,
            residual: if version >= 5 {
                r.pod(n)?
            } else {
                vec![[0.0; 4]; n]
            },
        };
        let clock = r.bytes()?.to_vec();
        let cb = r.bytes()?;
        if cb.len() % 4 != 0 {
            return Err("counters are not whole u32s".into());
        }
        let counters: Vec<u32> = bytemuck::pod_collect_to_vec(cb);
        let carried = r.bytes()?.to_vec();
        let cursor = LoopCursor {
            next_out: r.f64()?,
            next_frame: r.f64()?,
            k_frame: r.u64()?,
            last_row_step: r.u64()?,
            series_len: r.u64()?,
            wall_s: r.f64()?,
        };
        if r.at != r.b.len() {
            return Err(format!("{} bytes left over", r.b.len() - r.at));
        }
        Ok(Checkpoint {
            spec,
            frames,
            solver: SolverSnapshot {
                backend,
                state,
                time,
                steps,
                clock,
                counters,
                carried,
            },
            cursor,
        })
    }

    /// Write `DIR/checkpoint.<step>.bin` atomically, then keep it and the newest `KEEP - 1`
    /// others. The one just written is never removed, even when the folder holds files of a
    /// higher step (a damaged newer checkpoint skipped on resume).
    pub fn write(&self, dir: &Path) -> std::io::Result<PathBuf> {
        let path = path_for(dir, self.solver.steps);
        super::write_atomic(&path, &self.to_bytes())?;
        let others: Vec<PathBuf> = list(dir)
            .into_iter()
            .map(|(_, p)| p)
            .filter(|p| *p != path)
            .collect();
        let keep_others = KEEP.saturating_sub(1);
        if others.len() > keep_others {
            for p in &others[..others.len() - keep_others] {
                let _ = std::fs::remove_file(p);
            }
        }
        Ok(path)
    }

    pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let b = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Checkpoint::from_bytes(&b).map_err(|reason| CheckpointError::Damaged {
            path: path.display().to_string(),
            reason,
        })
    }
}

pub fn path_for(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("checkpoint.{step:012}.bin"))
}

/// The checkpoints in `dir`, oldest first, with their steps.
pub fn list(dir: &Path) -> Vec<(u64, PathBuf)> {
    let mut v: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name();
            let step = name
                .to_str()?
                .strip_prefix("checkpoint.")?
                .strip_suffix(".bin")?
                .parse::<u64>()
                .ok()?;
            Some((step, e.path()))
        })
        .collect();
    v.sort();
    v
}

/// The newest valid checkpoint of `dir`; damaged newer ones are skipped with a warning
/// (returned as text, one per skipped file, for the caller to print).
pub fn newest_valid(dir: &Path) -> Result<(PathBuf, Checkpoint, Vec<String>), CheckpointError> {
    let list = list(dir);
    if list.is_empty() {
        return Err(CheckpointError::None(dir.display().to_string()));
    }
    let mut warnings = Vec::new();
    for (_, p) in list.iter().rev() {
        match Checkpoint::read(p) {
            Ok(c) => return Ok((p.clone(), c, warnings)),
            Err(e) => warnings.push(format!("warning: skipping damaged checkpoint {e}")),
        }
    }
    Err(CheckpointError::AllDamaged {
        dir: dir.display().to_string(),
        reasons: warnings.join("; "),
    })
}

#[cfg(test)]
#[path = "checkpoint_tests.rs"]
mod tests;
