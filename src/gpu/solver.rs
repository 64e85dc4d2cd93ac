//! The step schedule on the GPU: the same passes in the same order as `cpu::CpuSolver::step`,
//! with the whole state kept on the device.
//!
//! Two particle sets ping-pong: with y^n in set k and o = 1 - k, one predictor-corrector
//! step records
//!   [inflow(k) |] grid(k) | [filter(k -> o), copy o -> k |] density(k) stress(k) momentum(k) timestep(k) integrate(Predictor, k -> o)
//!   grid(o) | density(o) stress(o) momentum(o) integrate(Corrector, k -> o)
//! and a leapfrog step (`solver::schedule`; the rates F^n are those of the step before,
//! evaluated first only in the first step and after a restore without carried rates)
//!   [inflow(k) |] [grid(k) | density(k) stress(k) momentum(k) |] [grid(k) | filter(k -> o), copy o -> k |]
//!   timestep(k) integrate(KickDrift, k -> o, half kick into k) | grid(o) |
//!   density(o) stress(o) momentum(o, its drag on the half kick in k), gated by the clock |
//!   integrate(Kick, k -> o)
//! and y^{n+1} is in set o; the staggered leapfrog's step is in `leapfrog`. With `run.drag = "implicit"` the drag pass follows each momentum
//! (`gpu::drag`): on set k's own velocities in the predictor, on set k's (v^n, the start) in
//! the corrector, on the half kick in k in the leapfrog (`groups::RateGroups`); the water's
//! transport pass (`gpu::pore_transport`) precedes each density pass, and with the
//! renormalised delta-SPH the density gradient pass follows it. The gate
//! (`util::ParticlePass`) keeps the carried rates through the dt = 0 steps a batch records
//! past its target. Every bind group is built once. Steps are recorded in batches into one
//! command encoder; between batches only the 64-byte clock is read back, and the particle
//! state only when the run loop asks for it (output times), through reused staging buffers.
//! The non-finite / left-the-tank check runs on each read-back state. `driver` implements
//! `Solver` on top of this schedule; `readback` holds the state read-backs, the restore from
//! a checkpoint and the per-pass timing; `groups` the bind groups of the rate passes.
//! Every `solver::REORDER_EVERY` steps, after the inflow, the particles of set k are put in
//! cell order by phase into set o (`gpu::reorder`; on a hardware adapter, off by default on
//! a software one), and the step runs from set o; the host reads the particle ids back with
//! the state. Batches are submitted through `batch`, the next one before the host waits for
//! the last (the look-ahead). The two sets share one kind buffer: only the inflow pass
//! changes kinds, at the start of a step.

mod batch;
mod driver;
mod groups;
mod leapfrog;
mod readback;

use super::buffers::{GpuParticles, GpuRates};
use super::context::{ContextOptions, GpuContext, GpuError, Requirements};
use super::density::DensityStrainRate;
use super::density_gradient::DensityGradient;
use super::drag::Drag;
use super::filter::SoilFilter;
use super::grid::{GpuGrid, GridPasses};
use super::inflow::Inflow;
use super::integrate::{stage_index, Integrate, Stage, STAGES};
use super::momentum::Momentum;
use super::pore_transport::PoreTransport;
use super::reorder::{Reorder, ReorderGroups};
use super::shader::WG_PARTICLES;
use super::stress::StressRate;
use super::timestep::{Clock, TimeStep};
use super::util::{storage_init, Readback};
use crate::physics::{Params, DRAG_IMPLICIT};
use crate::solver::InflowState;
use crate::solver::{flow, has_pass, leapfrog, phases, renormalised_delta, staggered};
use crate::state::State;
use groups::RateGroups;

/// Most steps recorded into one command buffer.
pub const MAX_BATCH: u64 = 64;

struct Passes {
    grid: GridPasses,
    /// Only where the case has soil (`solver::has_pass`).
    pore_transport: Option<PoreTransport>,
    /// Only with the renormalised delta-SPH (`solver::renormalised_delta`).
    density_gradient: Option<DensityGradient>,
    density: DensityStrainRate,
    stress: StressRate,
    momentum: Momentum,
    /// Only with the implicit drag.
    drag: Option<Drag>,
    timestep: TimeStep,
    integrate: Integrate,
    /// Only for cases with an inflow or outflow.
    inflow: Option<Inflow>,
    /// Only for cases with `filter_every > 0`.
    filter: Option<SoilFilter>,
    reorder: Reorder,
}

pub struct GpuSolver {
    pub ctx: GpuContext,
    pub params: Params,
    n: u32,
    passes: Passes,
    sets: [GpuParticles; 2],
    grids: [GpuGrid; 2],
    rates: GpuRates,
    /// The compensated sums' residuals (`State::residual`), one buffer for both sets.
    residual: wgpu::Buffer,
    clock_buf: wgpu::Buffer,
    rate_groups: [RateGroups; 2],
    /// integrate bind groups [k][stage, in the order of `STAGES`]: start = set k, out =
    /// set 1 - k.
    integrate_groups: [[wgpu::BindGroup; 7]; 2],
    /// Leapfrog: the rates hold F^n for the next step (`cpu::CpuSolver`'s twin flag).
    rates_ready: bool,
    /// inflow bind groups [k], acting on set k.
    inflow_groups: Option<[wgpu::BindGroup; 2]>,
    /// filter bind groups [k]: reads set k, writes set 1 - k.
    filter_groups: Option<[wgpu::BindGroup; 2]>,
    reorder_groups: ReorderGroups,
    /// Inflow/outflow counters as last read back.
    flow: InflowState,
    /// The set holding y^n.
    current: usize,
    clock: Clock,
    /// The f64 landing time last asked for.
    target: f64,
    readback: Readback,
    /// The clock and counters of the batches in flight (`batch`), and the slot the next
    /// batch takes.
    staging: [wgpu::Buffer; 2],
    next_slot: usize,
    /// Record the next batch before waiting for the last (`batch::set_look_ahead`).
    look_ahead: bool,
    /// Put the particles in cell order by phase every `REORDER_EVERY` steps
    /// (`gpu::reorder`, `batch::set_reorder`): on hardware adapters, off on software ones.
    reorder_on: bool,
    batch_stats: crate::solver::BatchStats,
    /// The dt of the last batch that ended short of its target (0 before one): the steps a
    /// target needs are guessed from it, not from a step shortened to land on an output
    /// time (`driver::steps_needed`).
    dt_guess: f32,
    /// Host copy of the state; its `id`s are read back with it (`gpu::reorder` moves the
    /// particles), its `pos0` follows them by id (a particle the inflow adds gets its
    /// read-back position as `pos0`: `readback::update_order_and_kinds`).
    host: State,
    host_fresh: bool,
}

impl GpuSolver {
    /// Build on the adapter `opts` selects; refuse a case larger than the adapter holds.
    pub fn new(
        mut opts: ContextOptions,
        params: Params,
        state: State,
    ) -> Result<GpuSolver, GpuError> {
        opts.requirements = Requirements {
            particles: state.len(),
            cells: (params.grid_nx * params.grid_ny) as usize + 1,
        };
        let ctx = GpuContext::new(&opts)?;
        let device = &ctx.device;
        // Out-of-memory and validation errors of the allocation are caught here and
        // returned, not left to wgpu's default handler.
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let invalid = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let wg = WG_PARTICLES;
        let flow = InflowState::new(&state);
        let passes = Passes {
            grid: GridPasses::new(device),
            pore_transport: has_pass(&params, "pore_transport")
                .then(|| PoreTransport::new(device, wg)),
            density_gradient: renormalised_delta(&params).then(|| DensityGradient::new(device, wg)),
            density: DensityStrainRate::new(device, wg),
            stress: StressRate::new(device, wg),
            momentum: Momentum::new(device, wg),
            drag: (params.drag == DRAG_IMPLICIT).then(|| Drag::new(device, wg)),
            timestep: TimeStep::new(device, wg),
            integrate: Integrate::new(device, wg),
            inflow: flow::active(&params)
                .then(|| Inflow::new(device, wg, &flow, params.inflow_cols)),
            filter: (params.filter_every > 0).then(|| SoilFilter::new(device, wg)),
            reorder: Reorder::new(device, wg),
        };
        let mut sets = [
            GpuParticles::upload(device, &params, &state),
            GpuParticles::upload(device, &params, &state),
        ];
        let (first, second) = sets.split_at_mut(1);
        second[0].share_kind_pos0_and_id(&first[0]);
        let grids = [0, 1].map(|k| {
            let st = &sets[k];
            GpuGrid::new(device, &passes.grid, &params, &st.params, &st.pos, &st.kind)
        });
        let n = state.len() as u32;
        let rates = GpuRates::new(device, n);
        let residual = storage_init(device, "residual", &state.residual);
        let clock = Clock::new(&params, phases(&state));
        let clock_buf = clock.buffer(device);
        let rate_groups =
            [0, 1].map(|k| RateGroups::new(device, &passes, &sets, &grids, &rates, &clock_buf, k));
        let integrate_groups = [0, 1].map(|k| {
            STAGES.map(|stage| {
                passes.integrate.bind(
                    device,
                    stage,
                    &clock_buf,
                    &sets[k],
                    &rates,
                    &sets[1 - k],
                    &residual,
                )
            })
        });
        let inflow_groups = passes
            .inflow
            .as_ref()
            .map(|f| [0, 1].map(|k| f.bind(device, &sets[k], &clock_buf)));
        let filter_groups = passes
            .filter
            .as_ref()
            .map(|f| [0, 1].map(|k| f.bind(device, &clock_buf, &sets[k], &grids[k], &sets[1 - k])));
        let reorder_groups = ReorderGroups::new(
            device,
            &passes.reorder,
            &sets,
            &grids,
            &rates,
            &residual,
            &clock_buf,
        );
        let readback = Readback::new(device, n as u64 * 16);
        let errors = [
            pollster::block_on(invalid.pop()),
            pollster::block_on(oom.pop()),
        ];
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(GpuError::Allocation {
                adapter: ctx.summary.to_string(),
                particles: n as usize,
                message: match e {
                    wgpu::Error::OutOfMemory { .. } => "out of GPU memory".to_string(),
                    other => other.to_string(),
                },
            });
        }
        Ok(GpuSolver {
            params,
            n,
            passes,
            sets,
            grids,
            rates,
            residual,
            clock_buf,
            rate_groups,
            integrate_groups,
            rates_ready: false,
            inflow_groups,
            filter_groups,
            reorder_groups,
            flow,
            current: 0,
            clock,
            target: 0.0,
            readback,
            staging: batch::staging_buffers(&ctx.device),
            next_slot: 0,
            look_ahead: true,
            reorder_on: ctx.summary.device_type != "Cpu",
            batch_stats: Default::default(),
            dt_guess: 0.0,
            host: state,
            host_fresh: true,
            ctx,
        })
    }

    /// Record the rates of set k: the water's transport and u, [density gradient,] density
    /// and strain rate, stress rate, momentum, the implicit drag (on the other set's
    /// velocities, the start of the step's, when `drag_on_start`: `cpu::drag`).
    pub(super) fn record_rates(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        k: usize,
        drag_on_start: bool,
    ) {
        let g = &self.rate_groups[k];
        if let (Some(t), Some(bg)) = (&self.passes.pore_transport, &g.pore_transport) {
            t.encode(pass, bg, self.n);
        }
        if let (Some(d), Some(bg)) = (&self.passes.density_gradient, &g.density_gradient) {
            d.encode(pass, bg, self.n);
        }
        self.passes.density.encode(pass, &g.density, self.n);
        self.passes.stress.encode(pass, &g.stress, self.n);
        self.passes.momentum.encode(pass, &g.momentum, self.n);
        if let (Some(d), Some(groups)) = (&self.passes.drag, &g.drag) {
            d.encode(pass, &groups[drag_on_start as usize], self.n);
        }
    }

    /// The integrate bind group of `stage` with the start in set k (out in set 1 - k).
    pub(super) fn integrate_group(&self, k: usize, stage: Stage) -> &wgpu::BindGroup {
        &self.integrate_groups[k][stage_index(stage)]
    }

    /// Record the inflow on set k, if the case has one.
    pub(super) fn record_inflow(&self, encoder: &mut wgpu::CommandEncoder, k: usize) {
        if let (Some(f), Some(groups)) = (&self.passes.inflow, &self.inflow_groups) {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("inflow"),
                timestamp_writes: None,
            });
            f.encode(&mut pass, &groups[k], self.n);
        }
    }

    /// Record the soil filter of set k (its grid built), when `filter`.
    pub(super) fn record_filter(&self, encoder: &mut wgpu::CommandEncoder, k: usize, filter: bool) {
        if let (true, Some(f), Some(groups)) = (filter, &self.passes.filter, &self.filter_groups) {
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("soil filter"),
                    timestamp_writes: None,
                });
                f.encode(&mut pass, &groups[k], self.n);
            }
            f.copy_back(encoder, &self.sets[1 - k], &self.sets[k]);
        }
    }

    /// Record one whole step with y^n in set k; `filter`: the step starts with the soil
    /// filter; `prologue`: (leapfrog) the rates of set k are evaluated first; `reorder`: the
    /// particles are put in cell order after the inflow, into set 1 - k, from which the step
    /// then runs. Returns the set that holds y^{n+1}.
    fn record_step(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        k: usize,
        filter: bool,
        prologue: bool,
        reorder: bool,
    ) -> usize {
        self.record_inflow(encoder, k);
        let k = if reorder {
            self.grids[k].encode(&self.passes.grid, encoder);
            self.reorder_groups.encode(&self.passes.reorder, encoder, k);
            1 - k
        } else {
            k
        };
        if staggered(&self.params) {
            self.record_staggered_step(encoder, k, filter, prologue);
        } else if leapfrog(&self.params) {
            self.record_leapfrog_step(encoder, k, filter, prologue);
        } else {
            self.record_predictor_corrector_step(encoder, k, filter);
        }
        1 - k
    }

    /// The predictor-corrector's step after the inflow (module doc).
    fn record_predictor_corrector_step(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        k: usize,
        filter: bool,
    ) {
        let o = 1 - k;
        self.grids[k].encode(&self.passes.grid, encoder);
        self.record_filter(encoder, k, filter);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("predictor"),
                timestamp_writes: None,
            });
            self.record_rates(&mut pass, k, false);
            self.passes
                .timestep
                .encode(&mut pass, &self.rate_groups[k].timestep, self.n);
            self.passes.integrate.encode(
                &mut pass,
                self.integrate_group(k, Stage::Predictor),
                self.n,
            );
        }
        self.grids[o].encode(&self.passes.grid, encoder);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("corrector"),
            timestamp_writes: None,
        });
        self.record_rates(&mut pass, o, true);
        self.passes
            .integrate
            .encode(&mut pass, self.integrate_group(k, Stage::Corrector), self.n);
    }
}
