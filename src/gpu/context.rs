//! The wgpu instance, adapter and device. Backends come from `WGPU_BACKEND`
//! (`vulkan`, `gl`, `metal`, `dx12`, comma lists) unless the caller names them; the adapter
//! is picked by substring of its name or by index, else the best device type. No adapter is
//! an error that says what to install, never a silent fallback: the caller decides.

use super::adapters::{enumerate_and_pick, AdapterSummary};

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found (backends: {backends}). Install a driver; on Debian/Ubuntu the \
         software adapters are `apt-get install mesa-vulkan-drivers libvulkan1` (lavapipe, \
         Vulkan) and libegl1 + libgl1-mesa-dri (llvmpipe, WGPU_BACKEND=gl); in a container \
         without a runtime dir also set XDG_RUNTIME_DIR=/tmp"
    )]
    NoAdapter { backends: String },
    #[error("no adapter matches {selector:?}; adapters: {available}")]
    NoMatch { selector: String, available: String },
    #[error("unknown GPU backend {0:?} (expected vulkan, gl, metal or dx12)")]
    UnknownBackend(String),
    #[error(
        "the case needs {needed} particles but adapter {adapter} holds at most {max_particles} \
         ({limit} = {value} bytes); use a coarser dx or another adapter"
    )]
    TooLarge {
        needed: usize,
        max_particles: usize,
        adapter: String,
        limit: &'static str,
        value: u64,
    },
    #[error("adapter {adapter} offers {limit} = {have}, the GPU solver needs {need}")]
    Limit {
        adapter: String,
        limit: &'static str,
        have: u64,
        need: u64,
    },
    #[error(
        "allocating the GPU solver for {particles} particles on {adapter} failed: {message}. \
         Try a smaller case (coarser dx), another adapter, or `--backend cpu`"
    )]
    Allocation {
        adapter: String,
        particles: usize,
        message: String,
    },
    #[error("requesting the device of {adapter} failed: {source}")]
    Device {
        adapter: String,
        source: wgpu::RequestDeviceError,
    },
}

/// Bytes of the widest per-particle buffer (stress, velocity gradient: vec4<f32>).
pub const BYTES_PER_PARTICLE_MAX: u64 = 16;
/// Storage buffers the widest passes bind (momentum and integrate: 16; tests/gpu_layout.rs
/// `the_widest_pass_binds_the_storage_buffers_the_device_asks_for`).
pub const STORAGE_BUFFERS_NEEDED: u32 = super::integrate::INTEGRATE_STORAGE_BUFFERS;

/// What the device must hold: sizes the requested limits.
#[derive(Debug, Clone, Copy)]
pub struct Requirements {
    pub particles: usize,
    pub cells: usize,
}

impl Default for Requirements {
    fn default() -> Self {
        Requirements {
            particles: 1 << 20,
            cells: 1 << 20,
        }
    }
}

impl Requirements {
    /// Largest binding the solver creates, in bytes.
    pub fn max_binding_bytes(&self) -> u64 {
        (self.particles as u64 * BYTES_PER_PARTICLE_MAX).max((self.cells as u64 + 1) * 4)
    }
}

/// How to choose the adapter.
#[derive(Debug, Clone, Default)]
pub struct ContextOptions {
    /// `vulkan`, `gl`, `metal`, `dx12` (comma list allowed); `None`: `WGPU_BACKEND`, else all.
    pub backend: Option<String>,
    /// Substring of the adapter name (case-insensitive) or its index in the listing.
    pub adapter: Option<String>,
    pub requirements: Requirements,
}

pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub summary: AdapterSummary,
    /// The limits the device was created with.
    pub limits: wgpu::Limits,
    /// Errors wgpu reported outside any error scope (validation, out of memory, internal)
    /// and device loss, collected by the handlers `new` installs instead of wgpu's default
    /// (a panic). The solver turns them into one clear error (`take_fault`).
    pub faults: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}
/// Limits for `req` on an adapter offering `have`, or why it cannot hold the case.
pub fn required_limits(
    have: &wgpu::Limits,
    req: &Requirements,
    adapter: &str,
) -> Result<wgpu::Limits, GpuError> {
    let mut l = wgpu::Limits::downlevel_defaults();
    let binding = req.max_binding_bytes();
    let max_binding = have
        .max_storage_buffer_binding_size
        .min(have.max_buffer_size);
    if binding > max_binding {
        let limit = if have.max_storage_buffer_binding_size <= have.max_buffer_size {
            "max_storage_buffer_binding_size"
        } else {
            "max_buffer_size"
        };
        return Err(GpuError::TooLarge {
            needed: req.particles,
            max_particles: (max_binding / BYTES_PER_PARTICLE_MAX) as usize,
            adapter: adapter.to_string(),
            limit,
            value: max_binding,
        });
    }
    if have.max_storage_buffers_per_shader_stage < STORAGE_BUFFERS_NEEDED {
        return Err(GpuError::Limit {
            adapter: adapter.to_string(),
            limit: "max_storage_buffers_per_shader_stage",
            have: have.max_storage_buffers_per_shader_stage as u64,
            need: STORAGE_BUFFERS_NEEDED as u64,
        });
    }
    if have.max_compute_workgroup_size_x < 256 || have.max_compute_invocations_per_workgroup < 256 {
        return Err(GpuError::Limit {
            adapter: adapter.to_string(),
            limit: "max_compute_invocations_per_workgroup",
            have: have.max_compute_invocations_per_workgroup as u64,
            need: 256,
        });
    }
    l.max_storage_buffer_binding_size = binding
        .max(l.max_storage_buffer_binding_size)
        .min(have.max_storage_buffer_binding_size);
    l.max_buffer_size = binding.max(l.max_buffer_size).min(have.max_buffer_size);
    l.max_storage_buffers_per_shader_stage = have.max_storage_buffers_per_shader_stage.min(16);
    // Everything else: no more than the adapter has (downlevel defaults are the floor wgpu
    // needs; an adapter below them is refused by request_device with its own message).
    Ok(l.using_resolution(have.clone())
        .using_alignment(have.clone()))
}

/// Whether the adapter `opts` selects can hold `req`, without creating a device: lets a
/// caller refuse a too-large case before building its particles on the host.
pub fn check_capacity(opts: &ContextOptions, req: &Requirements) -> Result<(), GpuError> {
    let (_instance, adapters, list, idx) = enumerate_and_pick(opts)?;
    required_limits(&adapters[idx].limits(), req, &list[idx].name).map(|_| ())
}

impl GpuContext {
    /// Instance, adapter and device for `opts`. Blocking.
    pub fn new(opts: &ContextOptions) -> Result<GpuContext, GpuError> {
        let (instance, adapters, list, idx) = enumerate_and_pick(opts)?;
        let adapter = adapters.into_iter().nth(idx).expect("picked index exists");
        let summary = list[idx].clone();
        let limits = required_limits(&adapter.limits(), &opts.requirements, &summary.name)?;
        let desc = wgpu::DeviceDescriptor {
            label: Some("seepsph"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).map_err(|source| {
                GpuError::Device {
                    adapter: summary.to_string(),
                    source,
                }
            })?;
        log::info!("GPU adapter {summary}");
        let faults = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let f = faults.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            let what = match &e {
                wgpu::Error::OutOfMemory { .. } => "the GPU ran out of memory".to_string(),
                wgpu::Error::Validation { description, .. } => {
                    format!("wgpu validation error: {}", first_line(description))
                }
                wgpu::Error::Internal { description, .. } => {
                    format!("internal GPU error: {}", first_line(description))
                }
            };
            log::error!("{e}");
            if let Ok(mut v) = f.lock() {
                v.push(what);
            }
        }));
        let f = faults.clone();
        device.set_device_lost_callback(move |reason, msg| {
            if let Ok(mut v) = f.lock() {
                v.push(format!("the GPU device was lost ({reason:?}: {msg})"));
            }
        });
        Ok(GpuContext {
            instance,
            adapter,
            device,
            queue,
            summary,
            limits,
            faults,
        })
    }

    /// The first fault collected since the last call, if any (see `faults`).
    pub fn take_fault(&self) -> Option<String> {
        let mut v = self.faults.lock().ok()?;
        if v.is_empty() {
            None
        } else {
            let first = v[0].clone();
            v.clear();
            Some(first)
        }
    }

    /// Particles the device can hold (widest per-particle buffer within the binding limit).
    pub fn max_particles(&self) -> usize {
        let b = self
            .limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size);
        (b / BYTES_PER_PARTICLE_MAX) as usize
    }
}

fn first_line(s: &str) -> &str {
    s.lines().find(|l| !l.trim().is_empty()).unwrap_or(s).trim()
}
