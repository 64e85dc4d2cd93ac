//! The neighbour grid on the GPU: the passes of `cpu::grid` (hash/count here, the scan in
//! `gpu::scan`, scatter here), one type each owning its pipeline(s) and bind-group
//! layout(s), and `GpuGrid`, the buffers of one grid with their bind groups built once.

use super::scan::{Scan, ScanPlan};
use super::shader::{self, compose};
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_buffer, storage_entry,
    uniform_entry, Readback,
};
use crate::physics::Params;

/// Bytes of the Params uniform (padded to 16).
pub fn params_uniform_size() -> u64 {
    (std::mem::size_of::<Params>() as u64).next_multiple_of(16)
}

/// Pass 1: `cell_of` and atomic `count` (shaders/hash_count.wgsl).
pub struct HashCount {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl HashCount {
    pub fn new(device: &wgpu::Device, wg: u32) -> HashCount {
        let module = shader_module(device, "hash_count", compose(shader::HASH_COUNT, wg));
        let (layout, pipeline) = compute_pipeline(
            device,
            &module,
            "hash_count",
            &[
                uniform_entry(0, params_uniform_size()),
                storage_entry(1, true),
                storage_entry(2, false),
                storage_entry(3, false),
                storage_entry(4, true),
            ],
        );
        HashCount {
            wg,
            layout,
            pipeline,
        }
    }

    pub fn bind(
        &self,
        device: &wgpu::Device,
        params: &wgpu::Buffer,
        pos: &wgpu::Buffer,
        cell_of: &wgpu::Buffer,
        count: &wgpu::Buffer,
        kind: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        bind_group(
            device,
            "hash_count",
            &self.layout,
            &[(0, params), (1, pos), (2, cell_of), (3, count), (4, kind)],
        )
    }

    /// `count` must have been cleared in the same encoder before the pass.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}

/// Pass 3: scatter into cell order with a deterministic order inside each cell
/// (shaders/scatter.wgsl: the scan's last add and atomic slots counted down from `count`,
/// then each particle's rank among its cell, which also writes the slot's candidate record
/// `cand`).
pub struct Scatter {
    pub wg: u32,
    pub atomic_layout: wgpu::BindGroupLayout,
    pub atomic_pipeline: wgpu::ComputePipeline,
    pub rank_layout: wgpu::BindGroupLayout,
    pub rank_pipeline: wgpu::ComputePipeline,
}

impl Scatter {
    /// `wg_scan`: the block length of the scan whose last add scatter_atomic does.
    pub fn new(device: &wgpu::Device, wg: u32, wg_scan: u32) -> Scatter {
        let module = shader_module(device, "scatter", scatter_source(wg, wg_scan));
        let (atomic_layout, atomic_pipeline) = compute_pipeline(
            device,
            &module,
            "scatter_atomic",
            &[
                uniform_entry(0, params_uniform_size()),
                storage_entry(1, true),
                storage_entry(3, false),
                storage_entry(4, false),
                storage_entry(10, false),
                storage_entry(11, true),
                storage_entry(12, true),
            ],
        );
        let (rank_layout, rank_pipeline) = compute_pipeline(
            device,
            &module,
            "scatter_rank",
            &[
                uniform_entry(0, params_uniform_size()),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(5, true),
                storage_entry(6, false),
                storage_entry(7, true),
                storage_entry(8, true),
                storage_entry(9, false),
            ],
        );
        Scatter {
            wg,
            atomic_layout,
            atomic_pipeline,
            rank_layout,
            rank_pipeline,
        }
    }

    /// Bind groups (atomic, rank); `pos` and `kind` of the particles, `cand` written.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        params: &wgpu::Buffer,
        b: &ScatterBuffers<'_>,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let ScatterBuffers {
            cell_of,
            start,
            count,
            local_start,
            block_start,
            unsorted,
            sorted,
            pos,
            kind,
            cand,
        } = *b;
        (
            bind_group(
                device,
                "scatter_atomic",
                &self.atomic_layout,
                &[
                    (0, params),
                    (1, cell_of),
                    (3, count),
                    (4, unsorted),
                    (10, start),
                    (11, local_start),
                    (12, block_start),
                ],
            ),
            bind_group(
                device,
                "scatter_rank",
                &self.rank_layout,
                &[
                    (0, params),
                    (1, cell_of),
                    (2, start),
                    (5, unsorted),
                    (6, sorted),
                    (7, pos),
                    (8, kind),
                    (9, cand),
                ],
            ),
        )
    }

    /// `n` particles in `cells` cells; `count` holds the counts of this build (hash_count)
    /// and is zero again after it.
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        atomic_bg: &wgpu::BindGroup,
        rank_bg: &wgpu::BindGroup,
        n: u32,
        cells: u32,
    ) {
        pass.set_pipeline(&self.atomic_pipeline);
        pass.set_bind_group(0, atomic_bg, &[]);
        dispatch_items(pass, n.max(cells + 1), self.wg);
        pass.set_pipeline(&self.rank_pipeline);
        pass.set_bind_group(0, rank_bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}

/// scatter.wgsl as compiled: the scan's block length, then the composed pass.
pub fn scatter_source(wg: u32, wg_scan: u32) -> String {
    format!(
        "const SCAN_BLOCK: u32 = {wg_scan}u;\n{}",
        compose(shader::SCATTER, wg)
    )
}

/// The buffers the scatter binds: `start` written by scatter_atomic from the scan's
/// `local_start` and `block_start` (`ScanPlan::block_start`), read by scatter_rank.
#[derive(Clone, Copy)]
pub struct ScatterBuffers<'a> {
    pub cell_of: &'a wgpu::Buffer,
    pub start: &'a wgpu::Buffer,
    pub count: &'a wgpu::Buffer,
    pub local_start: &'a wgpu::Buffer,
    pub block_start: &'a wgpu::Buffer,
    pub unsorted: &'a wgpu::Buffer,
    pub sorted: &'a wgpu::Buffer,
    pub pos: &'a wgpu::Buffer,
    pub kind: &'a wgpu::Buffer,
    pub cand: &'a wgpu::Buffer,
}

/// The three grid passes.
pub struct GridPasses {
    pub hash_count: HashCount,
    pub scan: Scan,
    pub scatter: Scatter,
}

impl GridPasses {
    pub fn new(device: &wgpu::Device) -> GridPasses {
        GridPasses::with_workgroups(device, shader::WG_PARTICLES, shader::WG_SCAN)
    }

    pub fn with_workgroups(device: &wgpu::Device, wg_particles: u32, wg_scan: u32) -> GridPasses {
        GridPasses {
            hash_count: HashCount::new(device, wg_particles),
            scan: Scan::new(device, wg_scan),
            scatter: Scatter::new(device, wg_particles, wg_scan),
        }
    }
}

/// The buffers of one grid (`cpu::grid::Grid` on the GPU) for a fixed particle and cell
/// count, with every bind group built once. Positions are read from `pos`
/// (array<vec2<f32>>) and `kind` (idle particles are in no cell), the constants from
/// `params` (the Params uniform).
pub struct GpuGrid {
    pub n_particles: u32,
    pub cells: u32,
    pub cell_of: wgpu::Buffer,
    /// The particles per cell while a build runs; zero between builds (scatter_atomic
    /// counts it down).
    pub count: wgpu::Buffer,
    /// cells + 1 entries: the exclusive scan of the counts with the total appended.
    pub start: wgpu::Buffer,
    /// The scan within each block of the scan (scatter_atomic adds the blocks' starts).
    pub local_start: wgpu::Buffer,
    pub unsorted: wgpu::Buffer,
    pub sorted: wgpu::Buffer,
    /// Per slot of `sorted`: (bits of x, bits of y, kind, particle index) as vec4<u32>,
    /// what the gathers read of each candidate.
    pub cand: wgpu::Buffer,
    hash_bg: wgpu::BindGroup,
    scan_plan: ScanPlan,
    scatter_bgs: (wgpu::BindGroup, wgpu::BindGroup),
}

impl GpuGrid {
    pub fn new(
        device: &wgpu::Device,
        passes: &GridPasses,
        p: &Params,
        params: &wgpu::Buffer,
        pos: &wgpu::Buffer,
        kind: &wgpu::Buffer,
    ) -> GpuGrid {
        let n = p.n_particles;
        let cells = p.grid_nx * p.grid_ny;
        let cell_of = storage_buffer(device, "cell_of", n as u64 * 4);
        let count = storage_buffer(device, "count", cells as u64 * 4);
        let start = storage_buffer(device, "start", (cells as u64 + 1) * 4);
        let local_start = storage_buffer(device, "local start", (cells as u64 + 1) * 4);
        let unsorted = storage_buffer(device, "unsorted", n as u64 * 4);
        let sorted = storage_buffer(device, "sorted", n as u64 * 4);
        let cand = storage_buffer(device, "cand", n as u64 * 16);
        let hash_bg = passes
            .hash_count
            .bind(device, params, pos, &cell_of, &count, kind);
        let scan_plan =
            passes
                .scan
                .plan_leaving_last_add(device, &count, cells, &local_start, cells + 1);
        let scatter_bgs = passes.scatter.bind(
            device,
            params,
            &ScatterBuffers {
                cell_of: &cell_of,
                start: &start,
                count: &count,
                local_start: &local_start,
                block_start: scan_plan.block_start().expect("planned so"),
                unsorted: &unsorted,
                sorted: &sorted,
                pos,
                kind,
                cand: &cand,
            },
        );
        GpuGrid {
            n_particles: n,
            cells,
            cell_of,
            count,
            start,
            local_start,
            unsorted,
            sorted,
            cand,
            hash_bg,
            scan_plan,
            scatter_bgs,
        }
    }

    /// Record a full grid build (the three passes in one compute pass; no clear: `count`
    /// is zero between builds).
    pub fn encode(&self, passes: &GridPasses, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("grid"),
            timestamp_writes: None,
        });
        passes
            .hash_count
            .encode(&mut pass, &self.hash_bg, self.n_particles);
        passes.scan.encode(&mut pass, &self.scan_plan);
        passes.scatter.encode(
            &mut pass,
            &self.scatter_bgs.0,
            &self.scatter_bgs.1,
            self.n_particles,
            self.cells,
        );
    }

    /// Read the candidate records back, one per filled slot of `sorted` (tests).
    pub fn read_cand(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> Vec<[u32; 4]> {
        rb.read(device, queue, &self.cand, self.n_particles as usize)
    }

    /// Read the grid back as a `solver::grid::Grid` (tests, diagnostics); the counts from
    /// `start` (`count` is zero after a build).
    pub fn read(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rb: &mut Readback,
    ) -> crate::solver::grid::Grid {
        let n = self.n_particles as usize;
        let cells = self.cells as usize;
        let start: Vec<u32> = rb.read(device, queue, &self.start, cells + 1);
        crate::solver::grid::Grid {
            cell_of: rb.read(device, queue, &self.cell_of, n),
            count: start.windows(2).map(|w| w[1] - w[0]).collect(),
            start,
            sorted: rb.read(device, queue, &self.sorted, n),
            ..Default::default()
        }
    }
}
