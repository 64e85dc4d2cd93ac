//! Pass 2 of the neighbour grid on the GPU (shaders/scan.wgsl), the twin of
//! `cpu::grid::exclusive_scan`: a multi-level exclusive prefix sum of the cell counts, with
//! the per-level uniforms and buffers of one grid size (`ScanPlan`). The grid's plan leaves
//! its last add to its consumer (`Scan::plan_leaving_last_add`, folded into
//! `scatter_atomic`): one dispatch fewer per grid build.

use super::shader::{self, compose};
use super::util::{
    bind_group, compute_pipeline, dispatch_items, shader_module, storage_buffer, storage_entry,
    uniform_entry, uniform_init,
};
use bytemuck::{Pod, Zeroable};

/// Uniform of one scan level (ScanLevel in scan.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Eq)]
pub struct ScanLevel {
    pub n_src: u32,
    pub n: u32,
    pub n_blocks: u32,
    pub _pad: u32,
}

/// Pass 2: multi-level exclusive scan (shaders/scan.wgsl), block length = workgroup size.
pub struct Scan {
    pub wg: u32,
    pub scan_layout: wgpu::BindGroupLayout,
    pub scan_pipeline: wgpu::ComputePipeline,
    pub add_layout: wgpu::BindGroupLayout,
    pub add_pipeline: wgpu::ComputePipeline,
}

/// The buffers and bind groups of one scan (a fixed length, src and dst).
pub struct ScanPlan {
    /// Per level: uniform, block sums, and (level >= 1) the scanned output.
    levels: Vec<ScanLevelBuffers>,
    /// `Some` when level 0's add is left to the consumer: dst then holds the scan within
    /// each block, and this buffer the scan of the block sums (level 1's output, or one 0
    /// when there is one block), to be added as dst[i] + it[i / wg].
    block_start: Option<wgpu::Buffer>,
}

struct ScanLevelBuffers {
    level: ScanLevel,
    _uniform: wgpu::Buffer,
    sums: wgpu::Buffer,
    _dst: Option<wgpu::Buffer>,
    scan_bg: wgpu::BindGroup,
    /// Adds the scanned sums of the level above (none for the top level).
    add_bg: Option<wgpu::BindGroup>,
}

impl Scan {
    pub fn new(device: &wgpu::Device, wg: u32) -> Scan {
        assert!(
            wg.is_power_of_two(),
            "scan workgroup size must be a power of two"
        );
        let module = shader_module(device, "scan", compose(shader::SCAN, wg));
        let level_size = std::mem::size_of::<ScanLevel>() as u64;
        let (scan_layout, scan_pipeline) = compute_pipeline(
            device,
            &module,
            "scan_blocks",
            &[
                uniform_entry(0, level_size),
                storage_entry(1, true),
                storage_entry(2, false),
                storage_entry(3, false),
            ],
        );
        let (add_layout, add_pipeline) = compute_pipeline(
            device,
            &module,
            "scan_add",
            &[
                uniform_entry(0, level_size),
                storage_entry(1, true),
                storage_entry(2, false),
            ],
        );
        Scan {
            wg,
            scan_layout,
            scan_pipeline,
            add_layout,
            add_pipeline,
        }
    }

    /// Plan `dst[0..n] = exclusive scan of src[0..n_src]` (elements past n_src read as 0).
    /// `dst` must hold n u32.
    pub fn plan(
        &self,
        device: &wgpu::Device,
        src: &wgpu::Buffer,
        n_src: u32,
        dst: &wgpu::Buffer,
        n: u32,
    ) -> ScanPlan {
        assert!(n >= 1);
        let mut levels: Vec<ScanLevelBuffers> = Vec::new();
        let (mut cur_n_src, mut cur_n) = (n_src, n);
        loop {
            let n_blocks = cur_n.div_ceil(self.wg);
            let level = ScanLevel {
                n_src: cur_n_src,
                n: cur_n,
                n_blocks,
                _pad: 0,
            };
            let k = levels.len();
            let uniform = uniform_init(device, &format!("scan level {k}"), &level);
            let sums = storage_buffer(device, &format!("scan sums {k}"), n_blocks as u64 * 4);
            let (own_dst, scan_bg) = if k == 0 {
                let bg = bind_group(
                    device,
                    "scan 0",
                    &self.scan_layout,
                    &[(0, &uniform), (1, src), (2, dst), (3, &sums)],
                );
                (None, bg)
            } else {
                let d = storage_buffer(device, &format!("scan out {k}"), cur_n as u64 * 4);
                let bg = bind_group(
                    device,
                    &format!("scan {k}"),
                    &self.scan_layout,
                    &[(0, &uniform), (1, &levels[k - 1].sums), (2, &d), (3, &sums)],
                );
                (Some(d), bg)
            };
            levels.push(ScanLevelBuffers {
                level,
                _uniform: uniform,
                sums,
                _dst: own_dst,
                scan_bg,
                add_bg: None,
            });
            if n_blocks <= 1 {
                break;
            }
            cur_n_src = n_blocks;
            cur_n = n_blocks;
        }
        // Level k (not the top) adds the scanned output of level k + 1.
        for k in 0..levels.len().saturating_sub(1) {
            let above = levels[k + 1]
                ._dst
                .as_ref()
                .expect("levels >= 1 own their output");
            let this_dst = if k == 0 {
                dst
            } else {
                levels[k]._dst.as_ref().unwrap()
            };
            let bg = bind_group(
                device,
                &format!("scan add {k}"),
                &self.add_layout,
                &[(0, &levels[k]._uniform), (1, above), (2, this_dst)],
            );
            levels[k].add_bg = Some(bg);
        }
        ScanPlan {
            levels,
            block_start: None,
        }
    }

    /// As `plan`, but level 0's add is left to the consumer (`ScanPlan::block_start`):
    /// dst[i] + block_start[i / wg] is the exclusive scan.
    pub fn plan_leaving_last_add(
        &self,
        device: &wgpu::Device,
        src: &wgpu::Buffer,
        n_src: u32,
        dst: &wgpu::Buffer,
        n: u32,
    ) -> ScanPlan {
        let mut plan = self.plan(device, src, n_src, dst, n);
        plan.levels[0].add_bg = None;
        plan.block_start = Some(match plan.levels.get(1) {
            Some(above) => above._dst.clone().expect("levels >= 1 own their output"),
            None => super::util::storage_init(device, "scan block start", &[0u32]),
        });
        plan
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, plan: &ScanPlan) {
        pass.set_pipeline(&self.scan_pipeline);
        for l in &plan.levels {
            pass.set_bind_group(0, &l.scan_bg, &[]);
            dispatch_items(pass, l.level.n, self.wg);
        }
        pass.set_pipeline(&self.add_pipeline);
        for l in plan.levels.iter().rev() {
            if let Some(bg) = &l.add_bg {
                pass.set_bind_group(0, bg, &[]);
                dispatch_items(pass, l.level.n, self.wg);
            }
        }
    }
}

impl ScanPlan {
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The scan of the block sums the consumer adds (`Scan::plan_leaving_last_add`).
    pub fn block_start(&self) -> Option<&wgpu::Buffer> {
        self.block_start.as_ref()
    }
}
