//! The GPU solver's host side of the state: reading the particle state back (checked, with
//! faults reported as `StepError::Gpu`), restoring a checkpoint's state, counters and
//! carried rates, and timing each pass alone (`bench --passes`).

use super::GpuSolver;
use crate::gpu::buffers::{GpuParticles, GpuRates};
use crate::gpu::timestep::Clock;
use crate::physics::{KIND_IDLE, KIND_WATER};
use crate::solver::{has_pass, leapfrog, Carried, InflowState, Stage, StepError, PASSES};

use crate::state::State;

impl GpuSolver {
    /// Mean wall time [s] of each pass of a step (`solver::passes`, in order), each recorded
    /// `reps` times on set `current` into one command buffer, submitted and waited for.
    /// Overwrites the rates, the other set and the clock: restore a snapshot after it.
    pub fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        let reps = reps.max(1);
        let (k, n) = (self.current, self.n);
        let g = &self.rate_groups[k];
        let ps = &self.passes;
        let in_pass = |enc: &mut wgpu::CommandEncoder, f: &dyn Fn(&mut wgpu::ComputePass<'_>)| {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("pass timing"),
                timestamp_writes: None,
            });
            f(&mut pass);
        };
        let drag = |enc: &mut wgpu::CommandEncoder| {
            if let (Some(d), Some(groups)) = (&ps.drag, &g.drag) {
                in_pass(enc, &|pass| d.encode(pass, &groups[0], n));
            }
        };
        let transport = |enc: &mut wgpu::CommandEncoder| {
            if let (Some(t), Some(bg)) = (&ps.pore_transport, &g.pore_transport) {
                in_pass(enc, &|pass| t.encode(pass, bg, n));
            }
        };
        let gradient = |enc: &mut wgpu::CommandEncoder| {
            if let (Some(d), Some(bg)) = (&ps.density_gradient, &g.density_gradient) {
                in_pass(enc, &|pass| d.encode(pass, bg, n));
            }
        };
        let records: [&dyn Fn(&mut wgpu::CommandEncoder); 9] = [
            &|enc| self.grids[k].encode(&ps.grid, enc),
            &transport,
            &gradient,
            &|enc| in_pass(enc, &|pass| ps.density.encode(pass, &g.density, n)),
            &|enc| in_pass(enc, &|pass| ps.stress.encode(pass, &g.stress, n)),
            &|enc| in_pass(enc, &|pass| ps.momentum.encode(pass, &g.momentum, n)),
            &drag,
            &|enc| in_pass(enc, &|pass| ps.timestep.encode(pass, &g.timestep, n)),
            &|enc| {
                in_pass(enc, &|pass| {
                    ps.integrate
                        .encode(pass, self.integrate_group(k, Stage::Predictor), n)
                })
            },
        ];
        // In `PASSES` order, those the case's step runs (`solver::passes`).
        let records = PASSES
            .iter()
            .zip(records)
            .filter(|((name, _), _)| has_pass(&self.params, name))
            .map(|(_, r)| r);
        let device = &self.ctx.device;
        let wait = || {
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map(|_| ())
                .map_err(|e| format!("waiting for the GPU failed: {e}"))
        };
        let mut times = Vec::with_capacity(9);
        let mut fault = None;
        for record in records {
            // Drain earlier work so that only this pass is timed.
            if let Err(e) = wait() {
                fault = Some(e);
                break;
            }
            let t0 = std::time::Instant::now();
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("pass timing"),
            });
            for _ in 0..reps {
                record(&mut enc);
            }
            self.ctx.queue.submit([enc.finish()]);
            if let Err(e) = wait() {
                fault = Some(e);
                break;
            }
            times.push(t0.elapsed().as_secs_f64() / reps as f64);
        }
        self.host_fresh = false;
        self.fault_check(fault)?;
        Ok(times)
    }

    /// The inflow/outflow counters of a checkpoint (`counters`, empty for a case without
    /// inflow or outflow).
    pub(super) fn restore_flow(&mut self, counters: &[u32]) -> Result<(), String> {
        let flow = InflowState::from_counters(counters)?;
        let Some(f) = &self.passes.inflow else {
            // No inflow or outflow: the counters are the untouched initial ones.
            if flow.spawned != 0 || flow.removed != 0 {
                return Err(
                    "the checkpoint has inflow counters, the case no inflow or outflow".into(),
                );
            }
            self.flow = flow;
            return Ok(());
        };
        f.write(&self.ctx.queue, &flow);
        self.ctx.queue.submit([]);
        self.flow = flow;
        Ok(())
    }

    /// The particle ids read back (`gpu::reorder` may have moved the particles since the
    /// last read): the host's kinds and initial positions follow their particles, read by
    /// id from the host copy as it was. `kind`, when read back, replaces the kinds, and the
    /// water the inflow added takes its read-back position as its initial one.
    pub(super) fn update_order_and_kinds(&mut self, id: Vec<u32>, kind: Option<Vec<u32>>) {
        let h = &mut self.host;
        if id != h.id {
            // slot[id] = the particle's slot in the host copy before this read.
            let mut slot = vec![0usize; h.id.iter().max().map_or(0, |&m| m as usize + 1)];
            for (i, &d) in h.id.iter().enumerate() {
                slot[d as usize] = i;
            }
            let from: Vec<usize> = id.iter().map(|&d| slot[d as usize]).collect();
            h.pos0 = from.iter().map(|&j| h.pos0[j]).collect();
            h.kind = from.iter().map(|&j| h.kind[j]).collect();
            h.id = id;
        }
        if let Some(kind) = kind {
            for (i, &k) in kind.iter().enumerate() {
                if h.kind[i] == KIND_IDLE && k == KIND_WATER {
                    h.pos0[i] = h.pos[i];
                }
            }
            h.kind = kind;
        }
    }

    /// A GPU fault (the handlers' or `err`) as a `StepError::Gpu` naming the adapter.
    pub(super) fn fault_check(&self, err: Option<String>) -> Result<(), StepError> {
        match self.ctx.take_fault().or(err) {
            None => Ok(()),
            Some(message) => Err(StepError::Gpu {
                step: self.clock.steps as u64,
                time: self.clock.time(),
                adapter: self.ctx.summary.to_string(),
                message,
            }),
        }
    }

    /// The read-back of one particle buffer, faults as `StepError::Gpu`.
    pub(super) fn read_field<T: bytemuck::Pod>(
        &mut self,
        which: fn(&GpuParticles) -> &wgpu::Buffer,
    ) -> Result<Vec<T>, StepError> {
        let set = &self.sets[self.current];
        let r = self.readback.try_read(
            &self.ctx.device,
            &self.ctx.queue,
            which(set),
            self.n as usize,
        );
        match r {
            Ok(v) => Ok(v),
            Err(e) => {
                self.fault_check(Some(e))?;
                unreachable!("fault_check returns the error it is given")
            }
        }
    }

    /// Read the current state back into the host copy, faults as errors.
    pub(super) fn try_read_state(&mut self) -> Result<(), StepError> {
        if self.host_fresh {
            return Ok(());
        }
        self.host.pos = self.read_field(|s| &s.pos)?;
        let vu: Vec<[f32; 4]> = self.read_field(|s| &s.vel)?;
        self.host.vel = vu.iter().map(|r| glam::Vec2::new(r[0], r[1])).collect();
        self.host.vel_adv = vu.iter().map(|r| glam::Vec2::new(r[2], r[3])).collect();
        let rr: Vec<[f32; 2]> = self.read_field(|s| &s.rho)?;
        self.host.rho = rr.iter().map(|r| r[0]).collect();
        self.host.rho_kin = rr.iter().map(|r| r[1]).collect();
        self.host.pressure = self.read_field(|s| &s.pressure)?;
        self.host.stress = self.read_field(|s| &s.stress)?;
        let (device, queue) = (&self.ctx.device, &self.ctx.queue);
        let n = self.n as usize;
        match self.readback.try_read(device, queue, &self.residual, n) {
            Ok(v) => self.host.residual = v,
            Err(e) => self.fault_check(Some(e))?,
        }
        let id = self.read_field(|s| &s.id)?;
        // Kinds change only through the inflow/outflow and the erosion law.
        let kind = if self.passes.inflow.is_some() || self.params.erosion_gradient > 0.0 {
            Some(self.read_field(|s| &s.kind)?)
        } else {
            None
        };
        self.update_order_and_kinds(id, kind);
        self.host_fresh = true;
        self.fault_check(None)
    }

    /// Continue from a checkpointed state: both particle sets get `state`, the clock and
    /// the f64 landing target are restored as they were, and the leapfrog's rates from
    /// `carried` (empty: evaluated first). A step reads only y^n (set `current`), the
    /// clock and the rates it computes itself or carries, so the continuation is
    /// bit-identical to the uninterrupted run.
    pub fn restore_state(
        &mut self,
        state: &State,
        clock: Clock,
        target: f64,
        carried: &[u8],
    ) -> Result<(), String> {
        if state.len() != self.n as usize {
            return Err(format!(
                "the checkpoint holds {} particles, the case {}",
                state.len(),
                self.n
            ));
        }
        let q = &self.ctx.queue;
        for set in &self.sets {
            q.write_buffer(&set.pos, 0, bytemuck::cast_slice(&state.pos));
            let vu = crate::gpu::buffers::pack_velocities(state);
            q.write_buffer(&set.vel, 0, bytemuck::cast_slice(&vu));
            let rr = crate::gpu::buffers::pack_densities(state);
            q.write_buffer(&set.rho, 0, bytemuck::cast_slice(&rr));
            q.write_buffer(&set.pressure, 0, bytemuck::cast_slice(&state.pressure));
            q.write_buffer(&set.stress, 0, bytemuck::cast_slice(&state.stress));
            q.write_buffer(&set.kind, 0, bytemuck::cast_slice(&state.kind));
            q.write_buffer(&set.pos0, 0, bytemuck::cast_slice(&state.pos0));
            q.write_buffer(&set.id, 0, bytemuck::cast_slice(&state.id));
        }
        q.write_buffer(&self.residual, 0, bytemuck::cast_slice(&state.residual));
        self.rates_ready = !carried.is_empty();
        self.dt_guess = 0.0;
        if self.rates_ready {
            let c = Carried::from_bytes(carried, state.len())?;
            let r = &self.rates;
            q.write_buffer(&r.acc, 0, bytemuck::cast_slice(&c.acc));
            // The seepage gradient (.y) is not carried: the kick reads the one its own
            // evaluation writes.
            let ds: Vec<[f32; 2]> = c.drho.iter().map(|&d| [d, 0.0]).collect();
            q.write_buffer(&r.drho_seep, 0, bytemuck::cast_slice(&ds));
            q.write_buffer(&r.dstress, 0, bytemuck::cast_slice(&c.dstress));
            q.write_buffer(&r.transport, 0, bytemuck::cast_slice(&c.transport));
        }
        clock.write(q, &self.clock_buf);
        q.submit([]);
        self.clock = clock;
        self.target = target;
        self.current = 0;
        self.host = state.clone();
        self.host_fresh = true;
        Ok(())
    }

    /// `try_read_state` for `Solver::state`, which cannot return an error (the run loop
    /// reads through `check` first, which reports a fault): one read path for both.
    pub(super) fn read_state(&mut self) {
        if let Err(e) = self.try_read_state() {
            panic!("reading the GPU state back failed: {e}");
        }
    }

    /// The rates the leapfrog carries, as checkpoint bytes (empty for the predictor-corrector
    /// and before the first step).
    pub(super) fn read_carried(&mut self) -> Result<Vec<u8>, StepError> {
        if !(leapfrog(&self.params) && self.rates_ready) {
            return Ok(Vec::new());
        }
        let n = self.n as usize;
        let (device, queue, r) = (&self.ctx.device, &self.ctx.queue, &self.rates);
        let read = |rb: &mut crate::gpu::util::Readback, b: &wgpu::Buffer, size: usize| {
            rb.try_read::<u8>(device, queue, b, n * size)
        };
        let rb = &mut self.readback;
        let parts = [
            read(rb, &r.acc, 8),
            read(rb, &r.drho_seep, 8).map(|b| {
                // drho: the .x of each (drho, seep) record.
                b.chunks_exact(8).flat_map(|r| r[..4].to_vec()).collect()
            }),
            read(rb, &r.dstress, 16),
            read(rb, &r.transport, 16),
        ];
        let mut out = Vec::with_capacity(n * 44);
        for part in parts {
            match part {
                Ok(b) => out.extend_from_slice(&b),
                Err(e) => {
                    self.fault_check(Some(e))?;
                    unreachable!("fault_check returns the error it is given")
                }
            }
        }
        Ok(out)
    }

    /// The rates buffers (tests).
    pub fn rates(&self) -> &GpuRates {
        &self.rates
    }
}
