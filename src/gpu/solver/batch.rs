//! Batches of steps: recorded into one command buffer and submitted, each with its clock and
//! inflow counters copied at its end into one of two staging buffers, and absorbed (the
//! host waits for that submission only and reads them). With two slots the host can record
//! and submit the next batch before it waits for the one in flight (`driver`'s look-ahead),
//! so that a hardware GPU does not sit idle while the host records.

use super::GpuSolver;
use crate::gpu::timestep::{clock_size, Clock};
use crate::solver::{is_filter_step, is_reorder_step, leapfrog, InflowState, StepError};
use std::sync::mpsc::Receiver;

/// Byte offset of the inflow counters in a staging buffer (after the clock).
const FLOW_OFFSET: u64 = 128;
/// Bytes of one staging buffer.
const STAGING_BYTES: u64 = 256;

/// The two staging buffers of the batches in flight.
pub(super) fn staging_buffers(device: &wgpu::Device) -> [wgpu::Buffer; 2] {
    assert!(clock_size() <= FLOW_OFFSET);
    assert!(FLOW_OFFSET + std::mem::size_of::<InflowState>() as u64 <= STAGING_BYTES);
    [0, 1].map(|k| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(["batch clock 0", "batch clock 1"][k]),
            size: STAGING_BYTES,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    })
}

/// A batch submitted and not yet absorbed.
pub(super) struct InFlight {
    /// The step count the batch starts from (exact while the clock runs), its steps, and
    /// the steps still needed after it by the dt of the last absorbed clock (u64::MAX for
    /// an unbounded target).
    pub first: u64,
    pub count: u64,
    pub remaining: u64,
    slot: usize,
    submission: wgpu::SubmissionIndex,
    mapped: Receiver<Result<(), wgpu::BufferAsyncError>>,
}

impl GpuSolver {
    /// Record and submit `count` steps from step `first` (the clock stops them at its
    /// target), their clock and counters copied into the next staging slot.
    pub(super) fn submit_batch(&mut self, first: u64, count: u64, remaining: u64) -> InFlight {
        let t0 = std::time::Instant::now();
        let d0 = crate::gpu::util::recorded_dispatches();
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("steps"),
            });
        // The steps of the batch are first + i while the clock runs: the filter and the
        // reorder are recorded for those `solver::is_filter_step` and `is_reorder_step` pick
        // (the shaders check again on the GPU's clock, so a step past the target filters
        // nothing and reorders nothing: its permute copies set k into set o as it is).
        for i in 0..count {
            let filter = is_filter_step(first + i, &self.params);
            let prologue = leapfrog(&self.params) && !self.rates_ready;
            let reorder = self.reorder_on && is_reorder_step(first + i);
            self.current = self.record_step(&mut encoder, self.current, filter, prologue, reorder);
            self.rates_ready = true;
        }
        let slot = self.next_slot;
        self.next_slot = 1 - slot;
        let staging = &self.staging[slot];
        encoder.copy_buffer_to_buffer(&self.clock_buf, 0, staging, 0, clock_size());
        if let Some(f) = &self.passes.inflow {
            let bytes = std::mem::size_of::<InflowState>() as u64;
            encoder.copy_buffer_to_buffer(&f.state, 0, staging, FLOW_OFFSET, bytes);
        }
        let commands = encoder.finish();
        // The recording alone: on lavapipe the submit can wait for the batch before it.
        let record_s = t0.elapsed().as_secs_f64();
        let submission = self.ctx.queue.submit([commands]);
        let (tx, mapped) = std::sync::mpsc::channel();
        staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.host_fresh = false;
        let b = &mut self.batch_stats;
        b.record_s += record_s;
        b.batches += 1;
        b.steps_recorded += count;
        b.dispatches += crate::gpu::util::recorded_dispatches() - d0;
        InFlight {
            first,
            count,
            remaining,
            slot,
            submission,
            mapped,
        }
    }

    /// Wait for `batch` (only: a batch submitted after it may still run) and take its clock
    /// and counters. A lost device, an out-of-memory or a validation error is returned.
    pub(super) fn absorb(&mut self, batch: InFlight) -> Result<(), StepError> {
        let device = &self.ctx.device;
        // A submission to a lost device has an index that was never returned: then wait
        // for everything, which reports the loss.
        let wait = device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(batch.submission),
                timeout: None,
            })
            .or_else(|_| device.poll(wgpu::PollType::wait_indefinitely()));
        let read = wait
            .map_err(|e| format!("waiting for the GPU failed: {e}"))
            .and_then(|_| {
                batch
                    .mapped
                    .recv()
                    .map_err(|_| "the GPU never answered the read-back".to_string())?
                    .map_err(|e| format!("reading GPU memory back failed: {e}"))
            });
        self.fault_check(read.err())?;
        let staging = &self.staging[batch.slot];
        let view = staging.slice(..).get_mapped_range().map(|view| {
            let clock_bytes = clock_size() as usize;
            let clock = bytemuck::pod_read_unaligned::<Clock>(&view[..clock_bytes]);
            let at = FLOW_OFFSET as usize;
            let bytes = std::mem::size_of::<InflowState>();
            let flow: InflowState = bytemuck::pod_read_unaligned(&view[at..at + bytes]);
            (clock, flow)
        });
        staging.unmap();
        match view {
            Ok((clock, flow)) => {
                self.clock = clock;
                // Short of its target the batch's last step was not shortened to land: its dt
                // is the one to guess the next batches' lengths from.
                // (`self.target`, the f64 one: the clock's pair of an unbounded target is NaN.)
                if clock.dt_last > 0.0 && clock.time() < self.target {
                    self.dt_guess = clock.dt_last;
                }
                if self.passes.inflow.is_some() {
                    self.flow = flow;
                }
            }
            Err(e) => self.fault_check(Some(format!("reading GPU memory back failed: {e}")))?,
        }
        self.fault_check(None)
    }

    /// Record the next batch before waiting for the one in flight (the default): a hardware
    /// GPU then runs one batch while the host records the next. Off, the host waits for
    /// each batch before recording the next, as before 2026-12-25; both give the same
    /// steps bit for bit (test `look_ahead_changes_no_bit`).
    pub fn set_look_ahead(&mut self, on: bool) {
        self.look_ahead = on;
    }

    /// Put the particles in cell order by phase every `solver::REORDER_EVERY` steps
    /// (`gpu::reorder`). The default is on for a hardware adapter and off for a software
    /// one (lavapipe, llvmpipe): there it gains nothing measurable and slows the water's
    /// transport pass 1.6–2.9 × (lavapipe hands each thread one block of a dispatch, and the
    /// water, in one block, falls to one thread; docs/performance.md), and off it leaves the
    /// software adapter's results as they were.
    pub fn set_reorder(&mut self, on: bool) {
        self.reorder_on = on;
    }

    /// Whether the particles are put in cell order by phase (`set_reorder`).
    pub fn reorders(&self) -> bool {
        self.reorder_on
    }
}
