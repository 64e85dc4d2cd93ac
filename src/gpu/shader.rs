//! WGSL sources and their composition. `shaders/common.wgsl` (Params, EOS, kind predicates,
//! cell coordinates, the fence), `shaders/kernel.wgsl` (the twin of `physics::kernel`) and
//! `shaders/transport.wgsl` are prepended to every pass file, together with the workgroup
//! size the Rust side dispatches with, so there is one copy of each definition.

/// The shared module.
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
/// The kernel (`physics::kernel`), composed after `COMMON`.
pub const KERNEL: &str = include_str!("../../shaders/kernel.wgsl");
/// The water's transport (`solver::transport`), composed after `KERNEL`.
pub const TRANSPORT: &str = include_str!("../../shaders/transport.wgsl");
/// Pass 1 of the grid: cell of every particle, particles per cell (atomic<u32>).
pub const HASH_COUNT: &str = include_str!("../../shaders/hash_count.wgsl");
/// Pass 2 of the grid: multi-level exclusive scan of the counts.
pub const SCAN: &str = include_str!("../../shaders/scan.wgsl");
/// Pass 3 of the grid: particle indices in cell order, ascending inside a cell.
pub const SCATTER: &str = include_str!("../../shaders/scatter.wgsl");
/// The water's transport and transport velocity of the evaluation (cpu::pore_transport).
pub const PORE_TRANSPORT: &str = include_str!("../../shaders/pore_transport.wgsl");
/// The water's renormalised density gradient (cpu::density_gradient).
pub const DENSITY_GRADIENT: &str = include_str!("../../shaders/density_gradient.wgsl");
/// Density rate, velocity gradient and pore pressure (cpu::density).
pub const DENSITY: &str = include_str!("../../shaders/density.wgsl");
/// Acceleration of water and soil, gravity included (cpu::momentum).
pub const MOMENTUM: &str = include_str!("../../shaders/momentum.wgsl");
/// The implicit drag after momentum (cpu::drag).
pub const DRAG: &str = include_str!("../../shaders/drag.wgsl");
/// Jaumann stress rate of the soil (cpu::stress).
pub const STRESS: &str = include_str!("../../shaders/stress.wgsl");
/// dt reduction and the clock (cpu::timestep, the landing rule of CpuSolver::step).
pub const TIMESTEP: &str = include_str!("../../shaders/timestep.wgsl");
/// Inflow and outflow at the start of a step (cpu::inflow).
pub const INFLOW: &str = include_str!("../../shaders/inflow.wgsl");
/// Soil filter: linear MLS fit of the soil density and stress (cpu::filter).
pub const FILTER: &str = include_str!("../../shaders/filter.wgsl");
/// The particles put in cell order every `solver::REORDER_EVERY` steps (`gpu::reorder`,
/// which prepends the constant).
pub const REORDER: &str = include_str!("../../shaders/reorder.wgsl");
/// Predictor / corrector, EOS and Mohr-Coulomb return (cpu::integrate).
pub const INTEGRATE: &str = include_str!("../../shaders/integrate.wgsl");

/// Default workgroup size of the particle passes. Measured on lavapipe and llvmpipe with the
/// density pass at 17,496 and 67,415 particles: 32, 64, 128 and 256 all within 5% of each
/// other; 128 is the usual sweet spot on hardware GPUs (re-measure with `seepsph bench` on
/// one).
pub const WG_PARTICLES: u32 = 128;
/// Default workgroup size (= block length) of the scan.
pub const WG_SCAN: u32 = 256;

/// The source a pipeline compiles: `const WG_SIZE`, common.wgsl, kernel.wgsl, transport.wgsl,
/// then the pass.
pub fn compose(pass: &str, wg_size: u32) -> String {
    format!(
        "const WG_SIZE: u32 = {wg_size}u;\n\n// ---- common.wgsl ----\n{COMMON}\n// ---- kernel.wgsl ----\n{KERNEL}\n// ---- transport.wgsl ----\n{TRANSPORT}\n// ---- pass ----\n{pass}"
    )
}

/// Every pass as composed with its default workgroup size, with its file name: what
/// tests/gpu_layout.rs parses and validates with naga.
pub fn all_composed() -> Vec<(&'static str, String)> {
    vec![
        ("hash_count.wgsl", compose(HASH_COUNT, WG_PARTICLES)),
        ("scan.wgsl", compose(SCAN, WG_SCAN)),
        (
            "scatter.wgsl",
            super::grid::scatter_source(WG_PARTICLES, WG_SCAN),
        ),
        ("pore_transport.wgsl", compose(PORE_TRANSPORT, WG_PARTICLES)),
        (
            "density_gradient.wgsl",
            compose(DENSITY_GRADIENT, WG_PARTICLES),
        ),
        ("density.wgsl", compose(DENSITY, WG_PARTICLES)),
        ("momentum.wgsl", compose(MOMENTUM, WG_PARTICLES)),
        ("drag.wgsl", compose(DRAG, WG_PARTICLES)),
        ("stress.wgsl", compose(STRESS, WG_PARTICLES)),
        ("timestep.wgsl", compose(TIMESTEP, WG_PARTICLES)),
        ("integrate.wgsl", compose(INTEGRATE, WG_PARTICLES)),
        ("inflow.wgsl", compose(INFLOW, WG_PARTICLES)),
        ("filter.wgsl", compose(FILTER, WG_PARTICLES)),
        ("reorder.wgsl", super::reorder::source(WG_PARTICLES)),
    ]
}
