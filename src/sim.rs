//! A run from a validated case to its output files: particles, the solver, the diagnostic
//! series, the progress bar and the summary. Backend-agnostic through `Solver`.

use crate::case::{geometry, CaseFile};
use crate::cpu::{CpuSolver, StepError};
use crate::output::checkpoint::{Checkpoint, LoopCursor, SolverSnapshot};
use crate::output::{Adapter, Counts, SeriesRow, SeriesWriter, Summary};
use crate::physics::{
    is_soil_phase, Derived, GridSpec, Params, KIND_SEDIMENT, KIND_SOIL, KIND_WATER,
};
use crate::state::State;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a backend offers the run loop.
pub trait Solver {
    /// Step until the clock reaches `target` exactly (the last step is shortened to land
    /// on it) or `max_steps` steps have been taken in all, whichever comes first. The GPU
    /// backend submits batches of steps and reads back only its clock in between.
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError>;
    fn time(&self) -> f64;
    fn steps(&self) -> u64;
    /// (smallest, largest, last) dt so far.
    fn dt_stats(&self) -> (f64, f64, f64);
    /// The current particle state (a read-back on the GPU).
    fn state(&mut self) -> &State;
    /// Stop on a non-finite value or a particle outside the tank. The CPU checks every
    /// step itself; the GPU checks the state it reads back, at every output time.
    fn check(&mut self) -> Result<(), StepError> {
        Ok(())
    }
    /// Inflow/outflow counters (all zero for a case without them).
    fn flow(&mut self) -> crate::cpu::inflow::InflowState {
        Default::default()
    }
    fn backend(&self) -> &'static str;
    fn adapter(&self) -> Adapter;
    /// Mean wall time [s] of each pass of a step (`cpu::PASSES`, in order), each run alone
    /// `reps` times on the current state. It may overwrite the rates, the predictor's output
    /// and the GPU's clock: `bench::pass_times` restores a snapshot after it.
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError>;
    /// Everything needed to continue exactly from here (a checkpoint).
    fn snapshot(&mut self) -> SolverSnapshot;
    /// Continue from a snapshot taken by the same backend on the same case.
    fn restore(&mut self, snap: &SolverSnapshot) -> Result<(), String>;
}

fn cpu_restore(s: &mut CpuSolver, snap: &SolverSnapshot) -> Result<(), String> {
    if snap.backend != "cpu" {
        return Err(format!(
            "the checkpoint was written by the {} backend; resume it there",
            snap.backend
        ));
    }
    s.restore_parts(snap.state.clone(), snap.time, snap.steps, &snap.clock)?;
    s.inflow = crate::cpu::inflow::InflowState::from_counters(&snap.counters)?;
    Ok(())
}

/// Steps of a CPU solver towards `target` (see `Solver::advance`).
pub fn cpu_advance(s: &mut CpuSolver, target: f64, max_steps: u64) -> Result<(), StepError> {
    while s.time < target && s.steps < max_steps && !crate::interrupt::requested() {
        s.step(target - s.time)?;
    }
    Ok(())
}

impl Solver for CpuSolver {
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError> {
        cpu_advance(self, target, max_steps)
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn steps(&self) -> u64 {
        self.steps
    }
    fn dt_stats(&self) -> (f64, f64, f64) {
        (self.dt_min as f64, self.dt_max as f64, self.last_dt as f64)
    }
    fn state(&mut self) -> &State {
        &self.state
    }
    fn flow(&mut self) -> crate::cpu::inflow::InflowState {
        self.inflow
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn adapter(&self) -> Adapter {
        Adapter {
            name: format!("cpu (rayon, {} threads)", rayon::current_num_threads()),
            backend: "cpu".into(),
        }
    }
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        Ok(CpuSolver::pass_times(self, reps))
    }
    fn snapshot(&mut self) -> SolverSnapshot {
        SolverSnapshot {
            backend: "cpu".into(),
            state: self.state.clone(),
            time: self.time,
            steps: self.steps,
            clock: self.clock_bytes(),
            counters: bytemuck::cast_slice(&[self.inflow]).to_vec(),
        }
    }
    fn restore(&mut self, snap: &SolverSnapshot) -> Result<(), String> {
        cpu_restore(self, snap)
    }
}

/// Particles and constants of a case.
pub struct Setup {
    pub params: Params,
    pub state: State,
    pub derived: Derived,
}

pub fn setup(case: &CaseFile) -> Setup {
    let grid = GridSpec::for_case(case);
    let mut params = Params::from_case(case, grid, 0);
    let state = geometry::build_particles(case, &params);
    let seams = geometry::dry_seams(&state, case.resolution.dx);
    if let Some(first) = seams.first() {
        log::warn!(
            "{}: {} soil sites have no pore water but water on both sides in their row (the \
             first at x = {:.4} m, y = {:.4} m): the water regions leave a dry seam in \
             saturated ground, e.g. under a sheet pile's tip; add a water region over it \
             (as cases/kodaka2001.toml does)",
            case.name,
            seams.len(),
            first.x,
            first.y
        );
    }
    params.n_particles = state.len() as u32;
    Setup {
        params,
        state,
        derived: Derived::from_case(case),
    }
}

/// Where the diagnostics look: level probes and the heave prism behind the pile.
pub struct Probes {
    pub levels: Option<[f64; 2]>,
    /// The D/2-wide, D-deep prism downstream of the pile (x0, x1, y0, y1): soil particles
    /// that started in it are tracked by their initial position (particles may be reordered).
    pub prism: Option<[f64; 4]>,
    /// Its mirror image upstream of the pile (x0, x1, y0, y1), where the ground settles as
    /// sand is carried under the pile.
    pub prism_up: Option<[f64; 4]>,
    pub dx: f64,
    pub mass_w: f64,
    pub mass_s: f64,
}

impl Probes {
    pub fn new(case: &CaseFile, p: &Params) -> Probes {
        let levels = case.diagnostics.level_probes.or_else(|| {
            let pile = case.sheet_pile.as_ref()?;
            Some([
                0.5 * (pile.x - 0.5 * pile.thickness),
                0.5 * (pile.x + 0.5 * pile.thickness + case.tank.width),
            ])
        });
        let prisms = geometry::pile_rect(case).map(|[x0, x1, _, _]| {
            let pl = case.sheet_pile.as_ref().unwrap();
            let surface = case.soil_surface_at(pl.x).unwrap_or(0.0);
            let d = pl.embedment;
            (
                [x1, x1 + 0.5 * d, surface - d, surface],
                [x0 - 0.5 * d, x0, surface - d, surface],
            )
        });
        Probes {
            levels,
            prism: prisms.map(|p| p.0),
            prism_up: prisms.map(|p| p.1),
            dx: case.resolution.dx,
            mass_w: p.mass_w as f64,
            mass_s: p.mass_s as f64,
        }
    }

    /// The pile's faces (upstream x, downstream x), where the two prisms meet it: soil that
    /// started at or upstream of the first and lies downstream of the second has passed
    /// under the tip.
    pub fn pile_faces(&self) -> Option<[f64; 2]> {
        Some([self.prism_up?[1], self.prism?[0]])
    }

    /// Free-surface height at x: the highest water particle within dx of x, plus dx/2.
    fn level(&self, st: &State, x: f64) -> f64 {
        (0..st.len())
            .filter(|&i| st.kind[i] == KIND_WATER && ((st.pos[i].x as f64) - x).abs() < self.dx)
            .map(|i| st.pos[i].y as f64 + 0.5 * self.dx)
            .reduce(f64::max)
            .unwrap_or(f64::NAN)
    }

    pub fn row(&self, st: &State, t: f64, dt: f64, step: u64) -> SeriesRow {
        let mut r = SeriesRow {
            t,
            dt,
            step,
            level_up: f64::NAN,
            level_down: f64::NAN,
            head_difference: f64::NAN,
            uplift: f64::NAN,
            uplift_rate: f64::NAN,
            uplift_upstream: f64::NAN,
            mass_under_pile: f64::NAN,
            ..Default::default()
        };
        for i in 0..st.len() {
            let v2 = st.vel[i].length_squared() as f64;
            match st.kind[i] {
                KIND_WATER => {
                    r.n_water += 1;
                    r.ke_water += 0.5 * self.mass_w * v2;
                    r.vmax_water = r.vmax_water.max(v2.sqrt());
                }
                KIND_SOIL | KIND_SEDIMENT => {
                    r.n_soil += 1;
                    r.ke_soil += 0.5 * self.mass_s * v2;
                    r.vmax_soil = r.vmax_soil.max(v2.sqrt());
                    if st.kind[i] == KIND_SEDIMENT {
                        r.mass_sediment += self.mass_s;
                    }
                }
                _ => {}
            }
        }
        r.mass_water = r.n_water as f64 * self.mass_w;
        r.mass_soil = r.n_soil as f64 * self.mass_s;
        if let Some([a, b]) = self.levels {
            r.level_up = self.level(st, a);
            r.level_down = self.level(st, b);
            r.head_difference = r.level_up - r.level_down;
        }
        if let Some(prism) = self.prism {
            if let Some((u, v)) = prism_motion(st, prism) {
                r.uplift = u;
                r.uplift_rate = v;
            }
        }
        if let Some(prism) = self.prism_up {
            if let Some((u, _)) = prism_motion(st, prism) {
                r.uplift_upstream = u;
            }
        }
        if let Some([up, down]) = self.pile_faces() {
            // A lattice column can lie on the upstream face (at dx = 1 cm the sites under
            // the pile's faces): it counts as upstream, whichever way f32 rounds it.
            let up = up + FACE_TOLERANCE;
            let n = (0..st.len())
                .filter(|&i| {
                    is_soil_phase(st.kind[i])
                        && (st.pos0[i].x as f64) <= up
                        && (st.pos[i].x as f64) > down
                })
                .count();
            r.mass_under_pile = n as f64 * self.mass_s;
        }
        r
    }
}

/// Initial positions within this of the pile's upstream face [m] count as on it (f32
/// positions of metre-scale tanks resolve about 3e-8 m).
const FACE_TOLERANCE: f64 = 1e-6;

/// Mean vertical displacement and mean vertical speed of the soil-phase particles that
/// started in the rectangle (x0, x1, y0, y1) (tracked by initial position, since particles
/// may be reordered); None when none did.
fn prism_motion(st: &State, [x0, x1, y0, y1]: [f64; 4]) -> Option<(f64, f64)> {
    let (mut sum, mut vsum, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..st.len() {
        let o = st.pos0[i];
        let (ox, oy) = (o.x as f64, o.y as f64);
        if is_soil_phase(st.kind[i]) && ox > x0 && ox < x1 && oy > y0 && oy < y1 {
            sum += (st.pos[i].y - o.y) as f64;
            vsum += st.vel[i].y as f64;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64, vsum / n as f64))
}

/// Heave onset from the series rows (`[failure]`): the prism's mean uplift reaches
/// `uplift` dx, or its mean upward speed stays above `speed` for `sustain` seconds.
#[derive(Debug, Clone)]
pub struct FailureDetector {
    pub crit: crate::case::Failure,
    pub dx: f64,
    above_since: Option<f64>,
    pub onset: Option<(f64, SeriesRow, &'static str)>,
}

impl FailureDetector {
    pub fn new(crit: crate::case::Failure, dx: f64) -> FailureDetector {
        FailureDetector {
            crit,
            dx,
            above_since: None,
            onset: None,
        }
    }

    /// Look at one row (in time order); true when onset is detected at this row.
    pub fn update(&mut self, r: &SeriesRow) -> bool {
        if self.onset.is_some() || !r.uplift.is_finite() {
            return false;
        }
        let mut fired = None;
        if r.uplift >= self.crit.uplift * self.dx {
            fired = Some("uplift");
        }
        if self.crit.speed > 0.0 && r.uplift_rate > self.crit.speed {
            let since = *self.above_since.get_or_insert(r.t);
            if fired.is_none() && r.t - since >= self.crit.sustain {
                fired = Some("speed");
            }
        } else {
            self.above_since = None;
        }
        if let Some(f) = fired {
            // A sustained speed marks onset where it began.
            let t = if f == "speed" {
                self.above_since.unwrap_or(r.t)
            } else {
                r.t
            };
            self.onset = Some((t, *r, f));
        }
        fired.is_some()
    }

    pub fn criterion(&self) -> String {
        let mut s = format!(
            "mean uplift of the D/2 x D prism behind the pile >= {} dx ({:.4} m)",
            self.crit.uplift,
            self.crit.uplift * self.dx
        );
        if self.crit.speed > 0.0 {
            s += &format!(
                ", or its mean upward speed > {} m/s for {} s",
                self.crit.speed, self.crit.sustain
            );
        }
        s
    }

    /// summary.json `failure`, with the head difference read from the series `rows`.
    pub fn summary(&self, rows: &[SeriesRow]) -> crate::output::FailureSummary {
        let criterion = self.criterion();
        match &self.onset {
            Some((t, row, fired)) => {
                // The head difference at the onset time (the row where a sustained speed
                // began may be earlier than the row that confirmed it).
                let head = rows
                    .iter()
                    .rev()
                    .find(|r| r.t <= *t + 1e-12)
                    .map(|r| r.head_difference)
                    .unwrap_or(row.head_difference);
                crate::output::FailureSummary {
                    detected: true,
                    time_s: Some(*t),
                    head_difference_m: head.is_finite().then_some(head),
                    uplift_m: Some(row.uplift),
                    fired: Some(fired.to_string()),
                    criterion,
                }
            }
            None => crate::output::FailureSummary {
                detected: false,
                time_s: None,
                head_difference_m: None,
                uplift_m: None,
                fired: None,
                criterion,
            },
        }
    }
}

/// The experiment's head rise, 2 cm/min (Kodaka et al. 2001) [m/s].
pub const EXPERIMENT_RISE_RATE: f64 = 0.02 / 60.0;

/// How long to run.
#[derive(Debug, Clone, Copy)]
pub struct RunLimits {
    pub t_end: f64,
    /// Stop after this many steps (0 = no limit).
    pub max_steps: u64,
}

pub struct RunResult {
    pub summary: Summary,
    pub error: Option<StepError>,
    /// Stopped by Ctrl-C / SIGTERM (`interrupt`), with a checkpoint written.
    pub interrupted: bool,
    /// The last checkpoint written (the final state, or the last good one after a failure).
    pub checkpoint: Option<PathBuf>,
}

/// Checkpoints and resume of a run (README "Reliability").
#[derive(Debug, Clone, Default)]
pub struct Control {
    /// Wall-clock seconds between checkpoints, taken at the next output row; 0 = at every
    /// row; None = no checkpoints at all (library callers, tests). A run that writes
    /// checkpoints also writes one when it ends (done, failed or interrupted).
    pub checkpoint_every: Option<f64>,
    /// The run's options as JSON, stored in every checkpoint (the binary's `RunSpec`).
    pub spec: String,
    /// Continue from this checkpoint (its series.csv length, frames and loop cursor).
    pub resume: Option<Checkpoint>,
}

/// The snapshot of the last state that passed the checks, with the loop cursor then.
struct Good {
    snap: SolverSnapshot,
    cursor: LoopCursor,
    frames: String,
}

fn counts(st: &State) -> Counts {
    let c = st.counts();
    Counts {
        water: c[0],
        soil: c[1],
        wall: c[2],
        pile: c[3],
        grid: c[4],
        idle: st.idle(),
        total: st.len(),
    }
}

/// Run a case with a solver, writing series.csv and summary.json into `out`.
#[allow(clippy::too_many_arguments)]
pub fn run(
    case: &CaseFile,
    case_file: &Path,
    solver: &mut dyn Solver,
    derived: Derived,
    params: &Params,
    limits: RunLimits,
    out: &Path,
    progress: bool,
) -> std::io::Result<RunResult> {
    run_with_frames(
        case, case_file, solver, derived, params, limits, out, progress, None,
    )
}

/// `run`, also writing frames (PNG, GIF) and VTK files through `frames`: at t = 0, at every
/// multiple of its interval (extra landing targets of the solver; series.csv unchanged) and,
/// for VTK, at the end.
#[allow(clippy::too_many_arguments)]
pub fn run_with_frames(
    case: &CaseFile,
    case_file: &Path,
    solver: &mut dyn Solver,
    derived: Derived,
    params: &Params,
    limits: RunLimits,
    out: &Path,
    progress: bool,
    frames: Option<&mut crate::render::output::FrameOutput>,
) -> std::io::Result<RunResult> {
    run_controlled(
        case,
        case_file,
        solver,
        derived,
        params,
        limits,
        out,
        progress,
        frames,
        Control::default(),
    )
}

/// `run_with_frames` with checkpoints, resume and interruption (`Control`).
#[allow(clippy::too_many_arguments)]
pub fn run_controlled(
    case: &CaseFile,
    case_file: &Path,
    solver: &mut dyn Solver,
    derived: Derived,
    params: &Params,
    limits: RunLimits,
    out: &Path,
    progress: bool,
    mut frames: Option<&mut crate::render::output::FrameOutput>,
    control: Control,
) -> std::io::Result<RunResult> {
    std::fs::create_dir_all(out)?;
    let resume = control.resume.as_ref();
    if let Some(ck) = resume {
        solver
            .restore(&ck.solver)
            .map_err(|e| std::io::Error::other(format!("resuming: {e}")))?;
    }
    let mut series = match resume {
        None => SeriesWriter::create(&out.join("series.csv"))?,
        Some(ck) => SeriesWriter::append(&out.join("series.csv"), ck.cursor.series_len)?,
    };
    let probes = Probes::new(case, params);
    let particles = counts(solver.state());
    let n_total = particles.total as f64;
    log::info!(
        "{}: {} particles on {} ({}), dt0 = {:.3e} s",
        case.name,
        particles.total,
        solver.backend(),
        solver.adapter().name,
        derived.dt_initial
    );
    let interval = case.run.output_interval;
    let mut detector = case
        .failure
        .clone()
        .map(|f| FailureDetector::new(f, case.resolution.dx));
    // Every row, for the figures and summary.json `erosion` and `piping`.
    let mut history: Vec<SeriesRow> = Vec::new();
    if resume.is_some() {
        // The rows before the checkpoint (series.csv, cut back to them): the head and uplift
        // history of the figures, and the detector's state, as the uninterrupted run had it.
        for row in read_series_rows(&out.join("series.csv"))? {
            history.push(row);
            if let Some(d) = detector.as_mut() {
                d.update(&row);
            }
        }
    }
    // A series row of the solver's current state, with the inflow/outflow masses; it also
    // feeds the failure detector.
    let mut make_row = |solver: &mut dyn Solver, t: f64, dt: f64, n: u64| -> SeriesRow {
        let flow = solver.flow();
        let mut row = probes.row(solver.state(), t, dt, n);
        row.mass_in = flow.spawned as f64 * probes.mass_w;
        row.mass_out = flow.removed as f64 * probes.mass_w;
        history.push(row);
        if let Some(d) = detector.as_mut() {
            if d.update(&row) {
                log::info!(
                    "heave onset at t = {:.3} s, head difference {:.4} m",
                    t,
                    row.head_difference
                );
            }
        }
        row
    };
    if resume.is_none() {
        series.write(&make_row(solver, 0.0, 0.0, 0))?;
    }
    let mut next_out = interval;
    let head = |probes: &Probes, st: &State| {
        probes
            .levels
            .map(|_| probes.row(st, 0.0, 0.0, 0).head_difference)
    };
    // Frame times k * every; within `eps` of an output time they share its landing.
    let every = frames.as_ref().map(|f| f.every()).unwrap_or(0.0);
    let eps = 1e-6
        * if every > 0.0 {
            every.min(interval)
        } else {
            interval
        };
    let mut k_frame = 1u64;
    let mut next_frame = if every > 0.0 { every } else { f64::INFINITY };
    if resume.is_none() {
        if let Some(f) = frames.as_deref_mut() {
            let st = solver.state();
            f.frame(st, 0.0, head(&probes, st))?;
        }
    }
    let mut last_row_step = 0u64;
    let mut wall_before = 0.0;
    if let Some(ck) = resume {
        let c = ck.cursor;
        (next_out, next_frame, k_frame, last_row_step) =
            (c.next_out, c.next_frame, c.k_frame, c.last_row_step);
        wall_before = c.wall_s;
    }
    let frames_json = |f: &Option<&mut crate::render::output::FrameOutput>| {
        f.as_ref()
            .map(|f| serde_json::to_string(&f.cursor()).expect("frame cursor serialises"))
            .unwrap_or_default()
    };
    let checkpoints = control.checkpoint_every.is_some();
    let ck_every = control.checkpoint_every.unwrap_or(f64::INFINITY);
    let mut last_ck = Instant::now();
    let mut checkpoint: Option<PathBuf> = None;
    let mut good: Option<Good> = None;
    let mut interrupted = false;
    let bar = if progress {
        let b = indicatif::ProgressBar::new(if limits.max_steps > 0 {
            limits.max_steps
        } else {
            (limits.t_end * 1e6) as u64
        });
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30.cyan/blue} {percent:>3}% {msg} ETA {eta}",
            )
            .unwrap(),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let t0 = Instant::now();
    let mut error = None;
    let max_steps = if limits.max_steps > 0 {
        limits.max_steps
    } else {
        u64::MAX
    };
    let t_end = if limits.max_steps > 0 {
        f64::INFINITY
    } else {
        limits.t_end
    };
    let write_ck = |g: &Good| -> std::io::Result<PathBuf> {
        Checkpoint {
            spec: control.spec.clone(),
            frames: g.frames.clone(),
            solver: g.snap.clone(),
            cursor: g.cursor,
        }
        .write(out)
    };
    let cursor_now =
        |next_out, next_frame, k_frame, last_row_step, series: &SeriesWriter| LoopCursor {
            next_out,
            next_frame,
            k_frame,
            last_row_step,
            series_len: series.len(),
            wall_s: wall_before + t0.elapsed().as_secs_f64(),
        };
    while solver.time() < t_end && solver.steps() < max_steps {
        let mut target = next_out.min(t_end);
        if next_frame < target - eps {
            target = next_frame;
        }
        let result = solver.advance(target, max_steps).and_then(|_| {
            if solver.time() >= next_out
                || solver.time() >= next_frame - eps
                || solver.steps() >= max_steps
            {
                solver.check()
            } else {
                Ok(())
            }
        });
        let (t, n) = (solver.time(), solver.steps());
        let last_dt = solver.dt_stats().2;
        if let Err(e) = result {
            // Keep the last state in the series so the user sees where it went wrong.
            let gpu_lost = matches!(e, StepError::Gpu { .. });
            if !gpu_lost {
                let row = make_row(solver, t, last_dt, n);
                series.write(&row)?;
            }
            error = Some(e);
            break;
        }
        if t >= next_out {
            let row = make_row(solver, t, last_dt, n);
            series.write(&row)?;
            last_row_step = n;
            while next_out <= t {
                next_out += interval;
            }
            if checkpoints {
                // The state of this row passed the checks: the last good state. A frame due
                // at this time is drawn first, so the frame cursor stored includes it.
                let due = last_ck.elapsed().as_secs_f64() >= ck_every;
                let frame_now = t >= next_frame - eps;
                if frame_now {
                    if let Some(f) = frames.as_deref_mut() {
                        let st = solver.state();
                        f.frame(st, t, head(&probes, st))?;
                    }
                    while next_frame <= t + eps {
                        k_frame += 1;
                        next_frame = k_frame as f64 * every;
                    }
                }
                let g = Good {
                    snap: solver.snapshot(),
                    cursor: cursor_now(next_out, next_frame, k_frame, last_row_step, &series),
                    frames: frames_json(&frames),
                };
                if due {
                    checkpoint = Some(write_ck(&g)?);
                    last_ck = Instant::now();
                }
                good = Some(g);
            }
        }
        if t >= next_frame - eps {
            if let Some(f) = frames.as_deref_mut() {
                let st = solver.state();
                f.frame(st, t, head(&probes, st))?;
            }
            while next_frame <= t + eps {
                k_frame += 1;
                next_frame = k_frame as f64 * every;
            }
        }
        if progress {
            let el = t0.elapsed().as_secs_f64();
            bar.set_position(if limits.max_steps > 0 {
                n
            } else {
                (t * 1e6) as u64
            });
            bar.set_message(format!(
                "t = {t:.4} s, {n} steps, {:.0} steps/s",
                n as f64 / el.max(1e-9)
            ));
        }
        if crate::interrupt::requested() {
            interrupted = true;
            break;
        }
    }
    // The end state as a checkpoint: with its series length and frame cursor taken before
    // the extra final row and the end VTU below, which a resumed run replaces.
    let mut end_cursor = cursor_now(next_out, next_frame, k_frame, last_row_step, &series);
    let end_frames = frames_json(&frames);
    if interrupted && error.is_none() {
        // The state the interrupted step left has not been checked yet (GPU).
        if let Err(e) = solver.check() {
            error = Some(e);
        }
    }
    if error.is_none() && last_row_step != solver.steps() {
        // The final state, when the run stopped between output times (--steps).
        let (t, n) = (solver.time(), solver.steps());
        let last_dt = solver.dt_stats().2;
        let row = make_row(solver, t, last_dt, n);
        series.write(&row)?;
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    end_cursor.wall_s = wall_before + wall;
    if checkpoints {
        match &error {
            None => {
                let g = Good {
                    snap: solver.snapshot(),
                    cursor: end_cursor,
                    frames: end_frames,
                };
                checkpoint = Some(write_ck(&g)?);
            }
            Some(e) => {
                // The last state that passed the checks (the last series row before the
                // failure; the start of the run when none), for `render` and ParaView.
                let g = good.take().or_else(|| {
                    resume.map(|ck| Good {
                        snap: ck.solver.clone(),
                        cursor: ck.cursor,
                        frames: ck.frames.clone(),
                    })
                });
                // Before the first series row there is no checked state to keep.
                if let Some(g) = g {
                    checkpoint = Some(write_ck(&g)?);
                    let meta = crate::output::vtk::VtuMeta {
                        time: g.snap.time,
                        dx: case.resolution.dx,
                        head_difference: f64::NAN,
                    };
                    crate::output::vtk::write_vtu(
                        &out.join("last_good.vtu"),
                        &g.snap.state.by_id(),
                        &meta,
                    )?;
                    // A one-file collection: `seepsph render DIR --pvd DIR/last_good.pvd`.
                    crate::output::vtk::write_pvd(
                        &out.join("last_good.pvd"),
                        &[(g.snap.time, "last_good.vtu".to_string())],
                    )?;
                    log::warn!("{e}: last good state at t = {} s saved", g.snap.time);
                }
            }
        }
    }
    let onset = detector
        .as_ref()
        .and_then(|d| d.onset.as_ref().map(|o| o.0));
    if let Some(f) = frames {
        // The final (or failed) state for ParaView, and the animation (not in wall_s). A
        // lost GPU has no state left to read.
        if !matches!(error, Some(StepError::Gpu { .. })) {
            let t = solver.time();
            let st = solver.state();
            f.end(st, t, head(&probes, st))?;
        }
        f.finish()?;
        if detector.is_some() && !f.frames.is_empty() {
            let pick = crate::render::figures::pick_frames(&f.frame_times, onset, 6);
            let paths: Vec<PathBuf> = pick.iter().map(|&i| f.frames[i].clone()).collect();
            if let Err(e) =
                crate::render::figures::montage(&paths, &out.join("montage.png"), 3, 800)
            {
                eprintln!("warning: montage.png not written: {e}");
            }
        }
    }
    if detector.is_some() {
        let rows: Vec<[f64; 4]> = history
            .iter()
            .map(|r| [r.t, r.head_difference, r.uplift, r.uplift_upstream])
            .collect();
        let title = format!("{}: head difference and prism uplift", case.name);
        if let Err(e) = crate::render::figures::head_uplift_plot(
            &rows,
            onset,
            &title,
            &out.join("head_uplift.png"),
        ) {
            eprintln!("warning: head_uplift.png not written: {e}");
        }
    }
    let steps = solver.steps();
    let (dt_min, dt_max, _) = solver.dt_stats();
    let summary = Summary {
        case: case.name.clone(),
        case_file: case_file.display().to_string(),
        backend: solver.backend().to_string(),
        adapter: solver.adapter(),
        threads: rayon::current_num_threads(),
        particles,
        dx: case.resolution.dx,
        h: derived.h,
        steps,
        t_end: solver.time(),
        wall_s: wall_before + wall,
        particle_steps_per_s: if wall_before + wall > 0.0 {
            n_total * steps as f64 / (wall_before + wall)
        } else {
            0.0
        },
        dt_min: if steps > 0 { dt_min } else { 0.0 },
        dt_max: if steps > 0 { dt_max } else { 0.0 },
        status: match &error {
            None if interrupted => "interrupted".into(),
            None => "ok".into(),
            Some(e) => e.to_string(),
        },
        flow: flow_summary(case, solver.flow(), params),
        failure: detector.as_ref().map(|d| d.summary(&history)),
        erosion: erosion_summary(case, &derived, params, &history),
        piping: piping_summary(&probes, &history),
        derived,
    };
    summary.write(out)?;
    Ok(RunResult {
        summary,
        error,
        interrupted,
        checkpoint,
    })
}

/// The rows of a series.csv (the columns the figures and the failure detector use).
fn read_series_rows(path: &Path) -> std::io::Result<Vec<SeriesRow>> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let (ct, ch, cu, cr) = (
        col("t"),
        col("head_difference"),
        col("uplift"),
        col("uplift_rate"),
    );
    let (cm, cs) = (col("mass_sediment"), col("mass_soil"));
    let (cuu, cmp) = (col("uplift_upstream"), col("mass_under_pile"));
    let mut rows = Vec::new();
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        let num = |c: Option<usize>| {
            c.and_then(|c| v.get(c))
                .and_then(|s| s.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        rows.push(SeriesRow {
            t: num(ct),
            head_difference: num(ch),
            uplift: num(cu),
            uplift_rate: num(cr),
            mass_sediment: num(cm),
            mass_soil: num(cs),
            uplift_upstream: num(cuu),
            mass_under_pile: num(cmp),
            ..Default::default()
        });
    }
    Ok(rows)
}

/// summary.json `erosion` from the series rows.
fn erosion_summary(
    case: &CaseFile,
    d: &Derived,
    p: &Params,
    rows: &[SeriesRow],
) -> Option<crate::output::ErosionSummary> {
    let e = case.erosion.as_ref()?;
    let first = rows.iter().find(|r| r.mass_sediment > 0.0);
    let max = max_finite(rows.iter().map(|r| r.mass_sediment));
    let soil = rows.last().map(|r| r.mass_soil).unwrap_or(f64::NAN);
    Some(crate::output::ErosionSummary {
        critical_gradient: p.erosion_gradient as f64,
        contact_pressure_pa: e
            .contact_pressure
            .unwrap_or(d.submerged_unit_weight * case.resolution.dx),
        first_time_s: first.map(|r| r.t),
        first_head_difference_m: first.map(|r| r.head_difference).filter(|h| h.is_finite()),
        max_mass_kg_per_m: max,
        max_fraction_of_soil: if soil > 0.0 { max / soil } else { 0.0 },
        final_mass_kg_per_m: rows.last().map(|r| r.mass_sediment).unwrap_or(0.0),
    })
}

/// The largest finite value, 0 for none.
fn max_finite(v: impl Iterator<Item = f64>) -> f64 {
    v.filter(|m| m.is_finite()).fold(0.0, f64::max)
}

/// summary.json `piping` (cases with a sheet pile) from the series rows.
pub fn piping_summary(probes: &Probes, rows: &[SeriesRow]) -> Option<crate::output::PipingSummary> {
    probes.pile_faces()?;
    let first = rows.iter().find(|r| r.mass_under_pile > 0.0);
    let last = rows.last();
    let final_of = |f: fn(&SeriesRow) -> f64| last.map(f).unwrap_or(f64::NAN);
    Some(crate::output::PipingSummary {
        first_time_s: first.map(|r| r.t),
        first_head_difference_m: first.map(|r| r.head_difference).filter(|h| h.is_finite()),
        max_mass_kg_per_m: max_finite(rows.iter().map(|r| r.mass_under_pile)),
        final_mass_kg_per_m: final_of(|r| r.mass_under_pile),
        final_uplift_m: final_of(|r| r.uplift),
        final_uplift_upstream_m: final_of(|r| r.uplift_upstream),
        definition: "mass_under_pile: soil and sediment that started at or upstream of the \
                     pile's upstream face and lie downstream of its downstream face (carried \
                     under the tip); uplift / uplift_upstream: mean vertical displacement of the \
                     soil that started in the D/2 x D prism downstream / upstream of the pile"
            .into(),
    })
}

/// summary.json `flow` for a case with an inflow or outflow.
fn flow_summary(
    case: &CaseFile,
    flow: crate::cpu::inflow::InflowState,
    p: &Params,
) -> Option<crate::output::FlowSummary> {
    if case.inflow.is_none() && case.outflow.is_none() {
        return None;
    }
    let spec = case.inflow_spec();
    let rate = spec.map(|f| f.rise_rate).unwrap_or(0.0);
    Some(crate::output::FlowSummary {
        rise_rate_m_per_s: rate,
        rise_factor_vs_experiment: rate / EXPERIMENT_RISE_RATE,
        stiffness_scale: case.soil.as_ref().map(|s| s.stiffness_scale).unwrap_or(1.0),
        inflow_level_m: spec.map(|f| f.level).unwrap_or(f64::NAN),
        inflow_max_level_m: spec.map(|f| f.max_level).unwrap_or(f64::NAN),
        inflow_capacity: spec.map(|f| f.capacity).unwrap_or(0),
        particles_added: flow.spawned as u64,
        particles_removed: flow.removed as u64,
        mass_in: flow.spawned as f64 * p.mass_w as f64,
        mass_out: flow.removed as f64 * p.mass_w as f64,
    })
}

/// Default output folder for a case: runs/<name>.
pub fn default_out(case: &CaseFile) -> PathBuf {
    PathBuf::from("runs").join(&case.name)
}
