//! Inflow and outflow on the GPU (shaders/inflow.wgsl), the twin of `cpu::inflow`: at the
//! start of every step, `outflow_level` (n particles), `spawn_decide` (1 invocation) and
//! `spawn_write` (one invocation per inflow column) on the set holding y^n. The counters
//! live in a storage buffer (`cpu::inflow::InflowState`, 32 bytes) that the host reads back
//! with the clock.

use super::buffers::GpuParticles;
use super::grid::params_uniform_size;
use super::shader::{self, compose};
use super::util::storage_init;
use super::util::{bind_group, dispatch, dispatch_items, shader_module, storage_entry};
use super::util::{shared_layout_pipelines, uniform_entry, Readback};
use crate::solver::InflowState;

/// Bindings: 0 params (uniform), 1 clock (read), 2 counters (read_write, owned here), 3 kind,
/// 4 pos, 5 vel, 6 rho, 7 pressure, 8 stress (read_write). One layout, three pipelines.
pub struct Inflow {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    level_pipeline: wgpu::ComputePipeline,
    decide_pipeline: wgpu::ComputePipeline,
    write_pipeline: wgpu::ComputePipeline,
    /// The counters.
    pub state: wgpu::Buffer,
    /// Particles per new row (Params::inflow_cols).
    cols: u32,
}

impl Inflow {
    pub fn new(device: &wgpu::Device, wg: u32, initial: &InflowState, cols: u32) -> Inflow {
        let module = shader_module(device, "inflow", compose(shader::INFLOW, wg));
        let mut entries = vec![uniform_entry(0, params_uniform_size())];
        entries.push(storage_entry(1, true));
        entries.extend((2..=8).map(|b| storage_entry(b, false)));
        let (layout, [level_pipeline, decide_pipeline, write_pipeline]) = shared_layout_pipelines(
            device,
            &module,
            "inflow",
            &entries,
            ["outflow_level", "spawn_decide", "spawn_write"],
        );
        Inflow {
            wg,
            level_pipeline,
            decide_pipeline,
            write_pipeline,
            layout,
            state: storage_init(device, "inflow state", std::slice::from_ref(initial)),
            cols,
        }
    }

    /// Acts on the set `st` (y^n) and its (shared) kind buffer; reads `clock`.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        st: &GpuParticles,
        clock: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        bind_group(
            device,
            "inflow",
            &self.layout,
            &[
                (0, &st.params),
                (1, clock),
                (2, &self.state),
                (3, &st.kind),
                (4, &st.pos),
                (5, &st.vel),
                (6, &st.rho),
                (7, &st.pressure),
                (8, &st.stress),
            ],
        )
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_bind_group(0, bg, &[]);
        pass.set_pipeline(&self.level_pipeline);
        dispatch_items(pass, n, self.wg);
        pass.set_pipeline(&self.decide_pipeline);
        dispatch(pass, 1, 1);
        pass.set_pipeline(&self.write_pipeline);
        dispatch_items(pass, self.cols, self.wg);
    }

    /// Overwrite the counters (restarts, tests).
    pub fn write(&self, queue: &wgpu::Queue, value: &InflowState) {
        queue.write_buffer(&self.state, 0, bytemuck::bytes_of(value));
    }

    pub fn read(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> InflowState {
        rb.read::<InflowState>(device, queue, &self.state, 1)[0]
    }
}
