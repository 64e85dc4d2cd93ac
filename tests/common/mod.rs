//! Helpers shared by the GPU test files (each includes this with `mod common;`).
#![allow(dead_code)]

use seepsph::gpu::{ContextOptions, GpuContext, Requirements};

/// A device sized for `particles` particles and `cells` grid cells. Without an adapter the
/// test fails with the context's message, which names mesa-vulkan-drivers.
pub fn gpu_context(particles: usize, cells: usize) -> GpuContext {
    let opts = ContextOptions {
        requirements: Requirements { particles, cells },
        ..Default::default()
    };
    match GpuContext::new(&opts) {
        Ok(c) => {
            eprintln!("adapter: {}", c.summary);
            c
        }
        Err(e) => panic!("GPU test needs an adapter: {e}"),
    }
}

/// A small deterministic generator (reproducible inputs, no dependency).
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }

    /// Uniform in [-1, 1).
    pub fn sym(&mut self) -> f32 {
        2.0 * self.next() - 1.0
    }
}
