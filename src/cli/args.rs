//! The command line's option groups (clap), shared by the subcommands: the case and its
//! overrides, the GPU selection, how frames look, and each subcommand's own options.
//! docs/cli.md documents every option.

use seepsph::backend::Backend;
use std::path::PathBuf;

/// GPU selection flags shared by run, bench, validate and render.
#[derive(clap::Args, Clone, Default)]
pub struct GpuArgs {
    /// Adapter: index or name substring (see `seepsph adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// GPU backend: vulkan, gl, metal or dx12 (default: WGPU_BACKEND, else all).
    #[arg(long)]
    pub gpu_backend: Option<String>,
}

impl GpuArgs {
    pub fn options(&self) -> seepsph::gpu::ContextOptions {
        seepsph::gpu::ContextOptions {
            backend: self
                .gpu_backend
                .clone()
                .or_else(|| std::env::var("WGPU_BACKEND").ok()),
            adapter: self.adapter.clone(),
            ..Default::default()
        }
    }
}

/// Command-line overrides of a case's values (check and run).
#[derive(clap::Args, Clone, Default)]
pub struct CaseOverrides {
    /// Particle spacing [m], overriding resolution.dx (geometry unchanged).
    #[arg(long, allow_negative_numbers = true)]
    pub dx: Option<f64>,
    /// Simulated end time [s], overriding run.t_end.
    #[arg(long, allow_negative_numbers = true)]
    pub t_end: Option<f64>,
    /// Rise of the upstream level [m/s], overriding inflow.rise_rate (the quasi-static
    /// check: halve it and compare the onset head).
    #[arg(long, allow_negative_numbers = true)]
    pub rise_rate: Option<f64>,
    /// Set a case value, KEY=VALUE with a dotted case path (e.g. soil.permeability=2e-4),
    /// validated as if written in the file; any number of times, applied in order.
    #[arg(long = "set", value_name = "KEY=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

/// `seepsph check`.
#[derive(clap::Args, Clone)]
pub struct CheckArgs {
    /// Case file (TOML), e.g. cases/kodaka2001.toml
    pub case: PathBuf,
    #[command(flatten)]
    pub over: CaseOverrides,
}

/// `seepsph adapters`.
#[derive(clap::Args, Clone)]
pub struct AdaptersArgs {
    /// Backends to list: vulkan, gl, metal, dx12 (default: WGPU_BACKEND, else all).
    #[arg(long)]
    pub gpu_backend: Option<String>,
    /// Adapter to mark: index or name substring.
    #[arg(long)]
    pub adapter: Option<String>,
}

/// `seepsph bench`.
#[derive(clap::Args, Clone)]
pub struct BenchArgs {
    /// Case file.
    #[arg(long, default_value = "cases/kodaka2001.toml")]
    pub case: PathBuf,
    /// Particle spacings [m] (default: the case's).
    #[arg(long, num_args = 1.., value_delimiter = ',', allow_negative_numbers = true)]
    pub dx: Vec<f64>,
    /// Set a case value, KEY=VALUE with a dotted case path, as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Timed steps per run (after the warm-up).
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    pub steps: u64,
    /// Backends, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "gpu,cpu")]
    pub backend: Vec<Backend>,
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Also time each pass of a step alone (grid, density, stress, momentum, time
    /// step, integrate; 20 calls each on the state the timed steps left).
    #[arg(long)]
    pub passes: bool,
    /// Also write the results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// GPU: record each batch of steps only after the previous one's clock is read back
    /// (as before 2026-12-25), to measure what the look-ahead gains.
    #[arg(long)]
    pub no_look_ahead: bool,
    /// GPU: put the particles in cell order by phase every 50 steps: auto (on for a
    /// hardware adapter, off for a software one), on, off.
    #[arg(long, value_enum, default_value_t = Reorder::Auto)]
    pub reorder: Reorder,
    /// CPU threads, comma separated: the CPU path runs once per count (default: all cores;
    /// RAYON_NUM_THREADS also works).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub threads: Vec<usize>,
}

/// `bench --reorder`, `validate --reorder`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Reorder {
    Auto,
    On,
    Off,
}

impl Reorder {
    /// On or off as chosen; None for auto (the solver's default for its adapter).
    pub fn choice(self) -> Option<bool> {
        match self {
            Reorder::Auto => None,
            Reorder::On => Some(true),
            Reorder::Off => Some(false),
        }
    }
}

/// `seepsph run`; after `--resume`, the options stored in the run's checkpoint.
#[derive(clap::Args, Clone)]
pub struct RunArgs {
    /// Case file (TOML), e.g. cases/kodaka2001.toml
    #[arg(required_unless_present = "resume")]
    pub case: Option<PathBuf>,
    #[command(flatten)]
    pub over: CaseOverrides,
    /// Wall-clock seconds between checkpoints (DIR/checkpoint.*.bin, taken at the next
    /// series row; 0 = every row). A final one is always written when the run ends.
    #[arg(long, default_value_t = seepsph::output::checkpoint::DEFAULT_EVERY_S,
          allow_negative_numbers = true)]
    pub checkpoint_every: f64,
    /// Continue the run in DIR from its newest valid checkpoint (with --steps N or
    /// --t-end S as the new end, counted from the run's start).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Output folder (default runs/<case name>). A folder that holds another run's files is
    /// refused, unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Remove the files of another run in the output folder (its run.json, summary.json,
    /// series.csv, checkpoints, frames, VTK files and figures) before this run starts.
    #[arg(long)]
    pub force: bool,
    /// Solver backend.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Run exactly this many steps (overrides the end time).
    #[arg(long, allow_negative_numbers = true)]
    pub steps: Option<u64>,
    /// Interval between frames [s], overriding run.frame_every.
    #[arg(long, allow_negative_numbers = true)]
    pub frame_every: Option<f64>,
    /// CPU threads (default: all cores; RAYON_NUM_THREADS also works).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub frame: FrameArgs,
    /// Write DIR/particles/particles_NNNNNN.vtu at every frame time and at the end, and
    /// DIR/particles.pvd (ParaView).
    #[arg(long)]
    pub vtk: bool,
}

/// `seepsph validate`.
#[derive(clap::Args, Clone)]
pub struct ValidateArgs {
    /// Case name or `all` (hydrostatic, dam_break, column_collapse, darcy, consolidation,
    /// quick_condition, sheet_pile).
    #[arg(default_value = "all", num_args = 1..)]
    pub names: Vec<String>,
    /// Solver backend.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Output folder.
    #[arg(long, default_value = "runs/validate")]
    pub out: PathBuf,
    /// Coarser / shorter runs where the measure allows (same tolerances); what CI runs.
    #[arg(long, conflicts_with = "fine")]
    pub quick: bool,
    /// The finer resolution-convergence runs (collapse at dx = 2 mm, quick condition and
    /// sheet pile at 5 mm: about 2.5 h here), beyond the default's 30-minute budget.
    #[arg(long)]
    pub fine: bool,
    /// Run every case with this integrator (`run.integrator`; default: as in the case files).
    #[arg(long, value_parser = ["predictor_corrector", "leapfrog", "staggered"])]
    pub integrator: Option<String>,
    /// Run every case with this drag (`run.drag`; default: as in the case files; darcy's
    /// k = 1e-5 m/s run is implicit either way).
    #[arg(long, value_parser = ["explicit", "implicit"])]
    pub drag: Option<String>,
    /// Run every case with this Courant number (`run.cfl`, 0 < cfl < 1; default: as in the
    /// case files), e.g. to find the largest stable one (scripts/cfl_limit.sh).
    #[arg(long)]
    pub cfl: Option<f64>,
    /// Run every case with soil with this soil gradient (`soil.gradient`; default: as in the
    /// case files).
    #[arg(long, value_parser = ["plain", "corrected"])]
    pub soil_gradient: Option<String>,
    /// Run every case with water with this delta-SPH form (`water.delta_form`; default: as
    /// in the case files).
    #[arg(long, value_parser = seepsph::case::schema::DELTA_FORMS)]
    pub delta_form: Option<String>,
    /// GPU: put the particles in cell order by phase every 50 steps: auto (on for a
    /// hardware adapter, off for a software one), on, off; e.g. to validate on a software
    /// adapter what a hardware one runs.
    #[arg(long, value_enum, default_value_t = Reorder::Auto)]
    pub reorder: Reorder,
}

/// `seepsph render`.
#[derive(clap::Args, Clone)]
pub struct RenderArgs {
    /// Output folder of a run made with --vtk.
    pub dir: PathBuf,
    #[command(flatten)]
    pub frame: FrameArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Folder for the frames (default DIR/frames).
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// The animation (default DIR/failure.gif).
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// The collection to draw (default DIR/particles.pvd; DIR/last_good.pvd after a
    /// failed run).
    #[arg(long)]
    pub pvd: Option<PathBuf>,
}

/// How frames look.
#[derive(clap::Args, Clone)]
pub struct FrameArgs {
    /// Frame width in pixels (the height follows the tank's aspect ratio).
    #[arg(long, default_value_t = seepsph::render::DEFAULT_WIDTH, allow_negative_numbers = true)]
    pub frame_width: u32,
    /// What colours the particles.
    #[arg(long, value_enum, default_value = "phase")]
    pub color_by: seepsph::render::ColorBy,
    /// Fixed colour range MIN,MAX for the field modes (default: `run`, the range of the first
    /// frame whose field is not flat; `render`, the range over the whole run).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub color_range: Option<Vec<f32>>,
}

impl FrameArgs {
    pub fn style(&self) -> Result<seepsph::render::Style, String> {
        if self.frame_width < 64 {
            return Err(format!(
                "`--frame-width` = {}: must be at least 64",
                self.frame_width
            ));
        }
        let range = match &self.color_range {
            None => None,
            Some(v) if v.len() == 2 && v[0].is_finite() && v[1].is_finite() && v[1] > v[0] => {
                Some((v[0], v[1]))
            }
            Some(v) => {
                return Err(format!(
                    "`--color-range` = {v:?}: expected MIN,MAX with MIN < MAX"
                ))
            }
        };
        Ok(seepsph::render::Style {
            width: self.frame_width,
            color_by: self.color_by,
            range,
        })
    }
}

/// `seepsph sweep`.
#[derive(clap::Args, Clone)]
pub struct SweepArgs {
    /// Case file (TOML), e.g. cases/kodaka2001.toml
    pub case: PathBuf,
    /// KEY=V1,V2,...: a dotted case path and its values; any number of times, the runs are the
    /// product of all of them.
    #[arg(long, value_name = "KEY=V1,V2,...", allow_hyphen_values = true)]
    pub vary: Vec<String>,
    /// KEY=VALUE set in every run (before the varied values).
    #[arg(long = "set", value_name = "KEY=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// The sweep's folder: DIR/sweep.json and one run folder per run.
    #[arg(long)]
    pub out: PathBuf,
    /// Runs at a time; the cores are split between them.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Write DIR/sweep.sbatch (a Slurm job array, one task per run) instead of running.
    #[arg(long)]
    pub slurm: bool,
    /// An `#SBATCH` option for the job array (e.g. --sbatch=--partition=short); repeatable.
    #[arg(long, value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// Solver backend of every run (auto, gpu, cpu).
    #[arg(long, default_value = "auto")]
    pub backend: String,
    /// Particle spacing of every run [m].
    #[arg(long, allow_negative_numbers = true)]
    pub dx: Option<f64>,
    /// Simulated end time of every run [s].
    #[arg(long, allow_negative_numbers = true)]
    pub t_end: Option<f64>,
    /// Steps of every run (overrides the end time).
    #[arg(long, allow_negative_numbers = true)]
    pub steps: Option<u64>,
    /// Frame interval of every run [s] (0 = none).
    #[arg(long, allow_negative_numbers = true)]
    pub frame_every: Option<f64>,
    /// Wall-clock seconds between checkpoints of every run.
    #[arg(long, allow_negative_numbers = true)]
    pub checkpoint_every: Option<f64>,
    /// VTK files of every run.
    #[arg(long)]
    pub vtk: bool,
}

/// `seepsph collect`.
#[derive(clap::Args, Clone)]
pub struct CollectArgs {
    /// The folder of a sweep (it holds sweep.json).
    pub dir: PathBuf,
}

/// What `seepsph new` writes.
#[derive(clap::Subcommand, Clone)]
pub enum NewKind {
    /// A sheet pile in a soil layer, by its engineering quantities (`[sheet_pile_problem]`).
    SheetPile(NewArgs),
}

/// `seepsph new sheet-pile`: every value defaults to the flagship's.
#[derive(clap::Args, Clone)]
pub struct NewArgs {
    /// Case name (default sheet_pile).
    #[arg(long)]
    pub name: Option<String>,
    /// Write the case here (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite --out.
    #[arg(long)]
    pub force: bool,
    /// Tank width and height [m].
    #[arg(long, allow_negative_numbers = true)]
    pub tank_width: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    pub tank_height: Option<f64>,
    /// Soil depth T over the whole tank [m].
    #[arg(long, allow_negative_numbers = true)]
    pub soil_depth: Option<f64>,
    /// Pile centre [m] and thickness [m].
    #[arg(long, allow_negative_numbers = true)]
    pub pile_x: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    pub thickness: Option<f64>,
    /// Embedment D below the soil surface [m].
    #[arg(long, allow_negative_numbers = true)]
    pub embedment: Option<f64>,
    /// Top of the pile [m].
    #[arg(long, allow_negative_numbers = true)]
    pub pile_top: Option<f64>,
    /// Initial upstream and downstream (weir) levels [m].
    #[arg(long, allow_negative_numbers = true)]
    pub upstream_level: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    pub downstream_level: Option<f64>,
    /// Rise of the upstream level [m/s] and its highest level [m].
    #[arg(long, allow_negative_numbers = true)]
    pub rise_rate: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    pub max_level: Option<f64>,
    /// Soil permeability [m/s].
    #[arg(long, allow_negative_numbers = true)]
    pub permeability: Option<f64>,
    /// Particle spacing [m].
    #[arg(long, allow_negative_numbers = true)]
    pub dx: Option<f64>,
}
