//! Small helpers shared by the passes: bind-group layout entries, folded dispatches,
//! buffers and read-back.

use bytemuck::Pod;
use wgpu::util::DeviceExt;

/// The most workgroups one dispatch dimension is guaranteed to take.
pub const MAX_GROUPS_PER_DIM: u32 = 65535;

/// Workgroups (x, y) covering `groups` workgroups: x <= 65535, y as needed. Shaders take
/// the linear index as `wid.x + wid.y * num_workgroups.x` and skip indices past their count.
pub fn fold(groups: u32) -> (u32, u32) {
    if groups <= MAX_GROUPS_PER_DIM {
        (groups, 1)
    } else {
        let y = groups.div_ceil(MAX_GROUPS_PER_DIM);
        (groups.div_ceil(y), y)
    }
}

/// Dispatch enough workgroups of `wg` invocations for `items` items (none for 0 items).
pub fn dispatch_items(pass: &mut wgpu::ComputePass<'_>, items: u32, wg: u32) {
    let groups = items.div_ceil(wg);
    if groups > 0 {
        let (x, y) = fold(groups);
        dispatch(pass, x, y);
    }
}

thread_local! {
    /// Dispatches recorded on this thread (`dispatch`): what `bench` reports per step.
    /// Per thread, because a solver records on the thread that steps it and tests run
    /// solvers side by side.
    static RECORDED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Record one dispatch of (x, y, 1) workgroups and count it. Every pass dispatches
/// through here.
pub fn dispatch(pass: &mut wgpu::ComputePass<'_>, x: u32, y: u32) {
    RECORDED.with(|c| c.set(c.get() + 1));
    pass.dispatch_workgroups(x, y, 1);
}

/// Dispatches recorded on this thread so far.
pub fn recorded_dispatches() -> u64 {
    RECORDED.with(|c| c.get())
}

pub fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub fn uniform_entry(binding: u32, size: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(size),
        },
        count: None,
    }
}

/// Bind group with buffers bound whole at bindings `(binding, buffer)`.
pub fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    entries: &[(u32, &wgpu::Buffer)],
) -> wgpu::BindGroup {
    let e: Vec<wgpu::BindGroupEntry> = entries
        .iter()
        .map(|&(binding, b)| wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &e,
    })
}

/// Layout + pipeline of one entry point of a composed shader.
pub fn compute_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    entry: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> (wgpu::BindGroupLayout, wgpu::ComputePipeline) {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(entry),
        entries,
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(entry),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(&pl),
        module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    });
    (layout, pipeline)
}

/// One bind-group layout and one pipeline per entry point of `module`, all sharing the
/// layout (passes with several entry points: timestep, inflow).
pub fn shared_layout_pipelines<const N: usize>(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
    entry_points: [&str; N],
) -> (wgpu::BindGroupLayout, [wgpu::ComputePipeline; N]) {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries,
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipelines = entry_points.map(|entry| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&pl),
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    });
    (layout, pipelines)
}

pub fn shader_module(device: &wgpu::Device, label: &str, source: String) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// A storage buffer of `bytes` bytes (at least 16, so empty arrays still bind).
pub fn storage_buffer(device: &wgpu::Device, label: &str, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16).next_multiple_of(4),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A storage buffer holding `data` (padded to at least 16 bytes).
pub fn storage_init<T: Pod>(device: &wgpu::Device, label: &str, data: &[T]) -> wgpu::Buffer {
    let mut bytes = bytemuck::cast_slice::<T, u8>(data).to_vec();
    bytes.resize(bytes.len().max(16).next_multiple_of(4), 0);
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: &bytes,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
    })
}

/// A uniform buffer holding `value`, padded to a multiple of 16 bytes.
pub fn uniform_init<T: Pod>(device: &wgpu::Device, label: &str, value: &T) -> wgpu::Buffer {
    let mut bytes = bytemuck::bytes_of(value).to_vec();
    bytes.resize(bytes.len().next_multiple_of(16), 0);
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: &bytes,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    })
}

/// A reusable staging buffer for reading storage buffers back (output frames, tests).
pub struct Readback {
    staging: wgpu::Buffer,
    size: u64,
}

impl Readback {
    pub fn new(device: &wgpu::Device, size: u64) -> Readback {
        let size = size.max(16).next_multiple_of(4);
        Readback {
            staging: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            size,
        }
    }

    /// The first `len` elements of `src`. Blocks until the GPU is done; grows if needed.
    /// Panics when the device is lost; the solver uses `try_read`.
    pub fn read<T: Pod>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        src: &wgpu::Buffer,
        len: usize,
    ) -> Vec<T> {
        self.try_read(device, queue, src, len)
            .unwrap_or_else(|e| panic!("GPU read-back failed: {e}"))
    }

    /// `read`, with a failed poll or mapping (device lost, out of memory) as an error.
    pub fn try_read<T: Pod>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        src: &wgpu::Buffer,
        len: usize,
    ) -> Result<Vec<T>, String> {
        let bytes = (len * std::mem::size_of::<T>()) as u64;
        if bytes == 0 {
            return Ok(Vec::new());
        }
        if bytes > self.size {
            *self = Readback::new(device, bytes);
        }
        let copy = bytes.next_multiple_of(4);
        let mut enc = device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &self.staging, 0, copy);
        queue.submit([enc.finish()]);
        let slice = self.staging.slice(..copy);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| format!("waiting for the GPU failed: {e}"))?;
        rx.recv()
            .map_err(|_| "the GPU never answered the read-back".to_string())?
            .map_err(|e| format!("reading GPU memory back failed: {e}"))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| format!("reading GPU memory back failed: {e}"))?;
            bytemuck::pod_collect_to_vec::<u8, T>(&view[..bytes as usize])
        };
        self.staging.unmap();
        Ok(out)
    }
}

/// The pipeline of a gather or per-particle pass: binding 0 the Params uniform, then `reads`
/// read-only storage buffers, then `writes` read-write ones, in binding order, then the gate
/// (a `Clock` uniform: the pass writes nothing when its dt is 0). The pass types (density,
/// stress, momentum) wrap one and name their buffers in `bind`.
///
/// Why the gate: the leapfrog carries its rates from one step to the next, and the steps a
/// batch records past the clock's target (dt = 0, `gpu::solver`) must leave them as they
/// are; the leapfrog's evaluation binds the clock as its gate. Every other binding takes
/// `open_gate` (dt = 1), so the pass always runs.
pub struct ParticlePass {
    pub wg: u32,
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
    label: &'static str,
    open_gate: wgpu::Buffer,
}

/// Byte offset of `dt` in the WGSL `Clock` (t_hi, t_lo, target_hi, target_lo, dt, ...).
const CLOCK_DT_OFFSET: usize = 16;

impl ParticlePass {
    /// `pass_source` is the pass's own WGSL, composed with common.wgsl here; `entry` is its
    /// entry point.
    pub fn new(
        device: &wgpu::Device,
        pass_source: &str,
        entry: &'static str,
        wg: u32,
        reads: u32,
        writes: u32,
    ) -> ParticlePass {
        let module = shader_module(device, entry, super::shader::compose(pass_source, wg));
        let mut entries = vec![uniform_entry(0, super::grid::params_uniform_size())];
        entries.extend((1..=reads).map(|b| storage_entry(b, true)));
        entries.extend((reads + 1..=reads + writes).map(|b| storage_entry(b, false)));
        let clock_size = super::timestep::clock_size();
        entries.push(uniform_entry(reads + writes + 1, clock_size));
        let (layout, pipeline) = compute_pipeline(device, &module, entry, &entries);
        let mut open = vec![0u8; clock_size as usize];
        open[CLOCK_DT_OFFSET..CLOCK_DT_OFFSET + 4].copy_from_slice(&1.0f32.to_le_bytes());
        let open_gate = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("open gate"),
            contents: &open,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        ParticlePass {
            wg,
            layout,
            pipeline,
            label: entry,
            open_gate,
        }
    }

    /// Bind `buffers` at bindings 0, 1, 2, ... (the Params uniform first), then `gate` (the
    /// clock) or, with None, the open gate.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        buffers: &[&wgpu::Buffer],
        gate: Option<&wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        let mut entries: Vec<(u32, &wgpu::Buffer)> = buffers
            .iter()
            .enumerate()
            .map(|(k, &b)| (k as u32, b))
            .collect();
        entries.push((buffers.len() as u32, gate.unwrap_or(&self.open_gate)));
        bind_group(device, self.label, &self.layout, &entries)
    }

    /// Dispatch one invocation per particle.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, bg: &wgpu::BindGroup, n: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        dispatch_items(pass, n, self.wg);
    }
}
