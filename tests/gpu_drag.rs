//! The GPU implicit-drag pass (`gpu::drag`, after grid -> density -> momentum on the GPU)
//! against the CPU reference `CpuSolver::compute_rates` with `run.drag = "implicit"`: the
//! momentum pass's accelerations without the drag (`acc_free`) and total drag rates
//! (`drag_rate`), and the drag pass's acc, each per particle within 1e-5 of its field's
//! scale, on a disturbed flagship state with held and eroded soil, at the sand's k, at 10 k
//! (the pairs' x = Lambda tau mostly below 0.5: the series of `physics::drag_factors`) and
//! at k / 500 (x in the hundreds: the exponential). Needs a wgpu adapter: without one every test fails
//! with a message naming mesa-vulkan-drivers. Backend: WGPU_BACKEND=vulkan (lavapipe) or gl.

use glam::Vec2;
use seepsph::cpu::{CpuSolver, Rates};
use seepsph::gpu::buffers::{GpuParticles, GpuRates};
use seepsph::gpu::density::DensityStrainRate;
use seepsph::gpu::drag::{Drag, STORAGE_BINDINGS};
use seepsph::gpu::grid::{GpuGrid, GridPasses};
use seepsph::gpu::momentum::Momentum;
use seepsph::gpu::pore_transport::PoreTransport;
use seepsph::gpu::shader::WG_PARTICLES;
use seepsph::gpu::stress::StressRate;
use seepsph::gpu::util::Readback;
use seepsph::physics::{
    drag_horizon, is_mobile, is_porous, Params, DRAG_IMPLICIT, KIND_GRID, KIND_SEDIMENT, KIND_SOIL,
};
use seepsph::sim;
use seepsph::solver::grid::Grid;
use seepsph::state::State;
mod common;
use common::{kodaka, Lcg};

/// Worst |gpu - cpu| of a field relative to its scale (max |cpu|); fails above 1e-5.
fn check<const N: usize>(what: &str, gpu: &[[f32; N]], cpu: &[[f32; N]]) {
    let norm = |v: &[f32; N]| v.iter().map(|x| x * x).sum::<f32>().sqrt();
    let scale = cpu.iter().fold(0.0f32, |m, v| m.max(norm(v)));
    let (mut worst, mut wi) = (0.0f32, 0usize);
    for i in 0..cpu.len() {
        let mut d = [0.0f32; N];
        for c in 0..N {
            d[c] = gpu[i][c] - cpu[i][c];
        }
        let e = norm(&d);
        if e.is_nan() || e > worst {
            (worst, wi) = (e, i);
        }
    }
    let rel = worst / scale.max(f32::MIN_POSITIVE);
    eprintln!("{what}: scale {scale:.4e}, worst rel {rel:.2e} at index {wi}");
    assert!(scale > 0.0, "{what}: the field is zero everywhere");
    assert!(
        rel <= 1e-5,
        "{what}: index {wi}: GPU {:?} CPU {:?} ({rel:.2e} of scale {scale:e})",
        gpu[wi],
        cpu[wi]
    );
}

fn v2(v: &[Vec2]) -> Vec<[f32; 2]> {
    v.iter().map(|a| [a.x, a.y]).collect()
}

fn s1(v: &[f32]) -> Vec<[f32; 1]> {
    v.iter().map(|&a| [a]).collect()
}

/// The rates of `st` with the implicit drag on both backends, compared; returns the CPU's.
fn drag_parity(p: &Params, st: &State, label: &str) -> Rates {
    let ctx = common::gpu_context(st.len(), (p.grid_nx * p.grid_ny) as usize + 1);
    let (device, queue) = (&ctx.device, &ctx.queue);
    assert!(ctx.limits.max_storage_buffers_per_shader_stage >= STORAGE_BINDINGS);
    let n = st.len() as u32;
    let passes = GridPasses::new(device);
    let transport = PoreTransport::new(device, WG_PARTICLES);
    let density = DensityStrainRate::new(device, WG_PARTICLES);
    let stress = StressRate::new(device, WG_PARTICLES);
    let mom = Momentum::new(device, WG_PARTICLES);
    let drag = Drag::new(device, WG_PARTICLES);
    let gst = GpuParticles::upload(device, p, st);
    let grid = GpuGrid::new(device, &passes, p, &gst.params, &gst.pos, &gst.kind);
    let rates = GpuRates::new(device, n);
    let groups = [
        transport.bind(device, &gst, &grid, &rates, None),
        density.bind(device, &gst, &grid, &rates, None),
        stress.bind(device, &gst, &rates, None),
        mom.bind(device, &gst, &grid, &rates, None, None),
        drag.bind(device, &gst, &grid, &rates, None, None),
    ];
    let mut enc = device.create_command_encoder(&Default::default());
    grid.encode(&passes, &mut enc);
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        transport.encode(&mut pass, &groups[0], n);
        density.encode(&mut pass, &groups[1], n);
        stress.encode(&mut pass, &groups[2], n);
        mom.encode(&mut pass, &groups[3], n);
        drag.encode(&mut pass, &groups[4], n);
    }
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let acc: Vec<Vec2> = rb.read(device, queue, &rates.acc, n as usize);
    let free: Vec<Vec2> = rb.read(device, queue, &rates.acc_free, n as usize);
    let rate: Vec<f32> = rb.read(device, queue, &rates.drag_rate, n as usize);

    let mut g = Grid::default();
    let mut cpu = Rates::new(st.len());
    // The CPU's transport pass writes the water's u into its copy.
    let st = &mut st.clone();
    CpuSolver::compute_rates(st, &mut g, p, &mut cpu);
    check(
        &format!("{label} drag_rate"),
        &s1(&rate),
        &s1(&cpu.drag_rate),
    );
    check(&format!("{label} acc_free"), &v2(&free), &v2(&cpu.acc_free));
    check(&format!("{label} acc"), &v2(&acc), &v2(&cpu.acc));
    // The drag changed the accelerations it should: water and soil in contact.
    let changed = (0..st.len())
        .filter(|&i| is_mobile(st.kind[i]) && cpu.acc[i] != cpu.acc_free[i])
        .count();
    assert!(
        changed > 100,
        "{label}: the drag changed {changed} accelerations"
    );
    cpu
}

/// The flagship's initial state, velocities and positions disturbed, some soil held and
/// some eroded, each soil particle a porosity of its own.
fn disturbed(p: &Params, st: &mut State) {
    let mut r = Lcg(11);
    let soil: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    for &i in soil.iter().step_by(40) {
        st.kind[i] = KIND_GRID;
    }
    for &i in soil.iter().skip(20).step_by(40) {
        st.kind[i] = KIND_SEDIMENT;
    }
    for i in 0..st.len() {
        if is_mobile(st.kind[i]) {
            st.vel[i] = Vec2::new(r.sym(), r.sym()) * 0.01;
            st.pos[i] += Vec2::new(r.sym(), r.sym()) * (0.2 * p.dx);
        }
        if is_porous(st.kind[i]) {
            st.rho_kin[i] = st.rho[i] * (1.0 - 0.2 * r.next());
        }
    }
}

#[test]
fn implicit_drag_matches_cpu_on_kodaka() {
    let s = sim::setup(&kodaka(0.01));
    let mut p = s.params;
    p.drag = DRAG_IMPLICIT;
    let mut st = s.state.clone();
    disturbed(&p, &mut st);
    let tau = drag_horizon(&p);
    for (scale, label) in [(1.0, "k = 5e-4"), (0.1, "k = 5e-3"), (500.0, "k = 1e-6")] {
        let mut q = p;
        q.drag_w *= scale;
        q.drag_s *= scale;
        let r = drag_parity(&q, &st, label);
        let mut x: Vec<f32> = r
            .drag_rate
            .iter()
            .filter(|&&l| l > 0.0)
            .map(|&l| l * tau)
            .collect();
        x.sort_by(f32::total_cmp);
        let median = x[x.len() / 2];
        eprintln!(
            "{label}: median Lambda tau {median:.3} over {} particles",
            x.len()
        );
        // Both branches of drag_factors: mostly the series below 0.5, the exponential above.
        if scale < 1.0 {
            assert!(median < 0.1, "{label}: median Lambda tau {median}");
        } else if scale > 1.0 {
            assert!(median > 50.0, "{label}: median Lambda tau {median}");
        }
    }
}
