//! The GPU solver on wgpu (WGSL compute shaders), pass for pass the twin of `cpu`.
//!
//! The context (adapter choice, limits), the shared shader module, one type per pass (grid:
//! hash/count, multi-level scan, deterministic scatter; density and strain rate; stress
//! rate; momentum; the implicit drag; dt reduction and clock; predictor/corrector; inflow/outflow; the reorder into cell order) and the step
//! schedule (`solver`). Every pass is checked against the CPU in tests/gpu_*.rs.

pub mod adapters;
pub mod buffers;
pub mod context;
pub mod density;
pub mod density_gradient;
pub mod drag;
pub mod filter;
pub mod grid;
pub mod inflow;
pub mod integrate;
pub mod momentum;
pub mod pore_transport;
pub mod reorder;
pub mod scan;
pub mod shader;
pub mod solver;
pub mod stress;
pub mod timestep;
pub mod util;

pub use context::{ContextOptions, GpuContext, GpuError, Requirements};
