//! The particles put in cell order by phase on the GPU (shaders/reorder.wgsl): at the start of
//! every `solver::REORDER_EVERY`-th step, after the inflow, on the grid of set k, as the CPU
//! path reorders (`cpu::CpuSolver::step`), into `solver::grid::phase_cell_order`: the cell
//! order stably partitioned into water, soil phase and walls, so that each SIMD group of a
//! gather runs one phase's branch (DualSPHysics likewise keeps boundaries and fluid apart in
//! its cell order). Every field of set k goes permuted into set o = 1 - k, which then holds
//! y^n; the fields both sets share (kind, pos0, id), the compensated sums' residual and the
//! rates the leapfrog carries go through one scratch buffer and are copied back in place.
//! The CPU keeps the plain cell order (`cpu::grid::Grid::cell_order`): its loops run one
//! particle at a time, and its results stay what they were.

use super::buffers::{GpuParticles, GpuRates};
use super::grid::{params_uniform_size, GpuGrid};
use super::scan::{Scan, ScanPlan};
use super::shader;
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_buffer, storage_entry,
    uniform_entry,
};
use crate::solver::REORDER_EVERY;

/// Bindings of the permute entry points by element width (1, 2, 4 words): (src, dst).
const PERMUTE_BINDINGS: [(u32, u32); 3] = [(9, 10), (11, 12), (13, 14)];
const PERMUTE_ENTRIES: [&str; 3] = ["permute_1", "permute_2", "permute_4"];

/// The pipelines of the three steps (class flags, cell order, permute per element width).
pub struct Reorder {
    pub wg: u32,
    flags: (wgpu::BindGroupLayout, wgpu::ComputePipeline),
    order: (wgpu::BindGroupLayout, wgpu::ComputePipeline),
    permute: [(wgpu::BindGroupLayout, wgpu::ComputePipeline); 3],
    /// The ranks within each class (`gpu::scan`, its default block length).
    scan: Scan,
}

/// The WGSL of the pass: `REORDER_EVERY` prepended (tests/gpu_layout.rs validates it).
pub fn source(wg: u32) -> String {
    let pass = format!(
        "const REORDER_EVERY: u32 = {REORDER_EVERY}u;\n\n{}",
        shader::REORDER
    );
    shader::compose(&pass, wg)
}

impl Reorder {
    pub fn new(device: &wgpu::Device, wg: u32) -> Reorder {
        let module = shader_module(device, "reorder", source(wg));
        let params = uniform_entry(0, params_uniform_size());
        let flags = compute_pipeline(
            device,
            &module,
            "class_flags",
            &[
                params,
                storage_entry(2, true),
                storage_entry(3, false),
                storage_entry(4, true),
                storage_entry(5, true),
                storage_entry(15, false),
                storage_entry(16, false),
            ],
        );
        let order = compute_pipeline(
            device,
            &module,
            "phase_cell_order",
            &[
                params,
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(4, true),
                storage_entry(5, true),
                storage_entry(6, true),
                storage_entry(7, false),
                storage_entry(17, true),
                storage_entry(18, true),
            ],
        );
        let permute = [0, 1, 2].map(|w| {
            let (src, dst) = PERMUTE_BINDINGS[w];
            compute_pipeline(
                device,
                &module,
                PERMUTE_ENTRIES[w],
                &[
                    params,
                    storage_entry(8, true),
                    storage_entry(src, true),
                    storage_entry(dst, false),
                ],
            )
        });
        Reorder {
            wg,
            flags,
            order,
            permute,
            scan: Scan::new(device, shader::WG_SCAN),
        }
    }
}

/// One field's permute: its element width index (0: 4 bytes, 1: 8, 2: 16), its bind group
/// and, for a field permuted into the scratch buffer, the field to copy it back into.
struct FieldPermute {
    width: usize,
    group: wgpu::BindGroup,
    copy_back: Option<wgpu::Buffer>,
}

/// The buffers and bind groups of a solver's two sets, built once.
pub struct ReorderGroups {
    n: u32,
    /// The scans of the idle, water and soil-phase flags.
    scan_plans: [ScanPlan; 3],
    /// [k]: the flags from set k's grid.
    flags: [wgpu::BindGroup; 2],
    /// [k]: the order from set k's grid.
    order: [wgpu::BindGroup; 2],
    /// [k]: set k's own fields into set 1 - k.
    own: [Vec<FieldPermute>; 2],
    /// The shared fields, the residual and the carried rates, through `scratch`.
    shared: Vec<FieldPermute>,
    scratch: wgpu::Buffer,
}

impl ReorderGroups {
    pub fn new(
        device: &wgpu::Device,
        reorder: &Reorder,
        sets: &[GpuParticles; 2],
        grids: &[GpuGrid; 2],
        rates: &GpuRates,
        residual: &wgpu::Buffer,
        clock: &wgpu::Buffer,
    ) -> ReorderGroups {
        let n = sets[0].n;
        let params = &sets[0].params;
        let flag = |label| storage_buffer(device, label, n as u64 * 4);
        let [idle_flag, water_flag, soil_flag] = ["idle_flag", "water_flag", "soil_flag"].map(flag);
        let rank = |label| storage_buffer(device, label, (n as u64 + 1) * 4);
        let [idle_before, water_before, soil_before] =
            ["idle_before", "water_before", "soil_before"].map(rank);
        let order = storage_buffer(device, "order", n as u64 * 4);
        let scratch = storage_buffer(device, "reorder scratch", n as u64 * 16);
        let scan_plans = [
            (&idle_flag, &idle_before),
            (&water_flag, &water_before),
            (&soil_flag, &soil_before),
        ]
        .map(|(f, b)| reorder.scan.plan(device, f, n, b, n + 1));
        let flags = [0, 1].map(|k| {
            bind_group(
                device,
                "class_flags",
                &reorder.flags.0,
                &[
                    (0, params),
                    (2, &sets[k].kind),
                    (3, &idle_flag),
                    (4, &grids[k].start),
                    (5, &grids[k].sorted),
                    (15, &water_flag),
                    (16, &soil_flag),
                ],
            )
        });
        let order_groups = [0, 1].map(|k| {
            bind_group(
                device,
                "phase_cell_order",
                &reorder.order.0,
                &[
                    (0, params),
                    (1, clock),
                    (2, &sets[k].kind),
                    (4, &grids[k].start),
                    (5, &grids[k].sorted),
                    (6, &idle_before),
                    (7, &order),
                    (17, &water_before),
                    (18, &soil_before),
                ],
            )
        });
        // w: the element width index (0: 4 bytes, 1: 8, 2: 16).
        let permute = |w: usize, src: &wgpu::Buffer, dst: &wgpu::Buffer, copy_back: bool| {
            let (s, d) = PERMUTE_BINDINGS[w];
            FieldPermute {
                width: w,
                group: bind_group(
                    device,
                    PERMUTE_ENTRIES[w],
                    &reorder.permute[w].0,
                    &[(0, params), (8, &order), (s, src), (d, dst)],
                ),
                copy_back: copy_back.then(|| src.clone()),
            }
        };
        let own = [0, 1].map(|k| {
            let (a, b) = (&sets[k], &sets[1 - k]);
            vec![
                permute(1, &a.pos, &b.pos, false),
                permute(2, &a.vel, &b.vel, false),
                permute(1, &a.rho, &b.rho, false),
                permute(0, &a.pressure, &b.pressure, false),
                permute(2, &a.stress, &b.stress, false),
            ]
        });
        let s = &sets[0];
        // The leapfrog's carried rates (`solver::Carried`: acc, drho, dstress, transport);
        // the others are written before they are read in every step.
        let shared = [
            (0, &s.kind),
            (1, &s.pos0),
            (0, &s.id),
            (2, residual),
            (1, &rates.acc),
            (1, &rates.drho_seep),
            (2, &rates.dstress),
            (2, &rates.transport),
        ]
        .map(|(w, b)| permute(w, b, &scratch, true))
        .into();
        ReorderGroups {
            n,
            scan_plans,
            flags,
            order: order_groups,
            own,
            shared,
            scratch,
        }
    }

    /// Record the reorder of set k into set 1 - k; set k's grid must be built (the caller
    /// records it first).
    pub fn encode(&self, reorder: &Reorder, encoder: &mut wgpu::CommandEncoder, k: usize) {
        let wg = reorder.wg;
        let dispatch = |pass: &mut wgpu::ComputePass<'_>, pl: &wgpu::ComputePipeline, bg| {
            pass.set_pipeline(pl);
            pass.set_bind_group(0, bg, &[]);
            dispatch_items(pass, self.n, wg);
        };
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("reorder"),
                timestamp_writes: None,
            });
            dispatch(&mut pass, &reorder.flags.1, &self.flags[k]);
            for plan in &self.scan_plans {
                reorder.scan.encode(&mut pass, plan);
            }
            dispatch(&mut pass, &reorder.order.1, &self.order[k]);
            for f in &self.own[k] {
                dispatch(&mut pass, &reorder.permute[f.width].1, &f.group);
            }
        }
        for f in &self.shared {
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("reorder shared"),
                    timestamp_writes: None,
                });
                dispatch(&mut pass, &reorder.permute[f.width].1, &f.group);
            }
            if let Some(dst) = &f.copy_back {
                encoder.copy_buffer_to_buffer(&self.scratch, 0, dst, 0, dst.size());
            }
        }
    }
}
