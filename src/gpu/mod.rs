//! The GPU solver on wgpu (WGSL compute shaders), pass for pass the twin of `cpu`.
//!
//! Done: the context (adapter choice, limits), the shared shader module, the grid passes
//! (hash/count, multi-level scan, deterministic scatter) and the density/strain-rate gather,
//! each checked against the CPU in tests/gpu_grid.rs. To do: stress, momentum, integrate,
//! the dt reduction and the step schedule (issue 3).

pub mod buffers;
pub mod context;
pub mod density;
pub mod grid;
pub mod integrate;
pub mod momentum;
pub mod shader;
pub mod solver;
pub mod stress;
pub mod timestep;
pub mod util;

pub use context::{ContextOptions, GpuContext, GpuError, Requirements};
