//! GPU grid passes (hash/count, scan, scatter) and the density gather against the CPU
//! reference; the gate of the rate passes (`gpu::util::ParticlePass`). Integers must be equal; floats within 1e-5 of the field's scale. Needs a
//! wgpu adapter: without one every test fails with a message naming mesa-vulkan-drivers.
//! Backend: WGPU_BACKEND=vulkan (lavapipe) or gl (llvmpipe).

use glam::Vec2;
use seepsph::cpu::pore_transport::pore_transport;
use seepsph::cpu::{density::density_strain_rate, density_gradient::density_gradient, Rates};
use seepsph::gpu::buffers::{GpuParticles, GpuRates};
use seepsph::gpu::density::DensityStrainRate;
use seepsph::gpu::density_gradient::DensityGradient;
use seepsph::gpu::grid::{GpuGrid, GridPasses};
use seepsph::gpu::momentum::Momentum;
use seepsph::gpu::pore_transport::PoreTransport;
use seepsph::gpu::scan::Scan;
use seepsph::gpu::stress::StressRate;
use seepsph::gpu::timestep::Clock;
use seepsph::gpu::util::{storage_buffer, storage_init, Readback};
use seepsph::gpu::GpuContext;
use seepsph::physics::{tait_pressure, Params, KIND_NAMES};
use seepsph::sim;
use seepsph::solver::grid::Grid;
use seepsph::solver::renormalised_delta;
use seepsph::state::State;
mod common;
use common::{kodaka, Lcg};
use std::time::Instant;

fn context() -> GpuContext {
    common::gpu_context(1 << 22, 1 << 20)
}

fn first_mismatch<T: PartialEq + std::fmt::Debug>(what: &str, gpu: &[T], cpu: &[T]) {
    assert_eq!(
        gpu.len(),
        cpu.len(),
        "{what}: length GPU {} CPU {}",
        gpu.len(),
        cpu.len()
    );
    if let Some(i) = (0..gpu.len()).find(|&i| gpu[i] != cpu[i]) {
        let bad = (0..gpu.len()).filter(|&i| gpu[i] != cpu[i]).count();
        panic!(
            "{what}: {bad} of {} entries differ; first at {i}: GPU {:?} CPU {:?}",
            gpu.len(),
            gpu[i],
            cpu[i]
        );
    }
}

/// Build the grid of `pos` under `p` on the GPU and on the CPU; require equality.
fn grid_parity(ctx: &GpuContext, passes: &GridPasses, p: &Params, pos: &[Vec2], label: &str) {
    grid_parity_kinds(ctx, passes, p, pos, &vec![0; pos.len()], label)
}

/// `grid_parity` with particle kinds (idle ones are in no cell).
fn grid_parity_kinds(
    ctx: &GpuContext,
    passes: &GridPasses,
    p: &Params,
    pos: &[Vec2],
    kind: &[u32],
    label: &str,
) {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut p = *p;
    p.n_particles = pos.len() as u32;
    let params = seepsph::gpu::util::uniform_init(device, "params", &p);
    let pos_buf = storage_init(device, "pos", pos);
    let kind_buf = storage_init(device, "kind", kind);
    let grid = GpuGrid::new(device, passes, &p, &params, &pos_buf, &kind_buf);
    // Two builds in one encoder with no clear between them: the second sees the counts
    // the first's scatter_atomic counted back down to zero.
    let mut enc = device.create_command_encoder(&Default::default());
    grid.encode(passes, &mut enc);
    grid.encode(passes, &mut enc);
    let t = Instant::now();
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let g = grid.read(device, queue, &mut rb);
    let gpu_s = t.elapsed().as_secs_f64();
    let left: Vec<u32> = rb.read(device, queue, &grid.count, grid.cells as usize);
    assert!(
        left.iter().all(|&c| c == 0),
        "{label}: count not zero after a build"
    );
    let t = Instant::now();
    let mut c = Grid::default();
    c.build(pos, kind, &p);
    let cpu_s = t.elapsed().as_secs_f64();
    eprintln!(
        "{label}: {} particles, {} cells: GPU build + read {:.1} ms, CPU build {:.1} ms",
        pos.len(),
        p.grid_nx * p.grid_ny,
        gpu_s * 1e3,
        cpu_s * 1e3
    );
    first_mismatch(&format!("{label} cell_of"), &g.cell_of, &c.cell_of);
    first_mismatch(&format!("{label} count"), &g.count, &c.count);
    first_mismatch(&format!("{label} start"), &g.start, &c.start);
    // Only the slots of particles in a cell are filled (idle ones take none).
    let total = *c.start.last().unwrap() as usize;
    first_mismatch(
        &format!("{label} sorted"),
        &g.sorted[..total],
        &c.sorted[..total],
    );
    // Each slot's candidate record: the bits of its particle's position, kind and index.
    let cand = grid.read_cand(device, queue, &mut rb);
    let want: Vec<[u32; 4]> = c.sorted[..total]
        .iter()
        .map(|&j| {
            let (x, k) = (pos[j as usize], kind[j as usize]);
            [x.x.to_bits(), x.y.to_bits(), k, j]
        })
        .collect();
    first_mismatch(&format!("{label} cand"), &cand[..total], &want);
}

#[test]
fn idle_particles_are_in_no_cell() {
    let ctx = context();
    let passes = GridPasses::new(&ctx.device);
    let s = sim::setup(&kodaka(0.01));
    let mut kind = s.state.kind.clone();
    // Every third particle idle, wherever it is.
    for k in kind.iter_mut().step_by(3) {
        *k = seepsph::physics::KIND_IDLE;
    }
    let mut g = Grid::default();
    g.build(&s.state.pos, &kind, &s.params);
    let idle = kind
        .iter()
        .filter(|&&k| k == seepsph::physics::KIND_IDLE)
        .count();
    assert_eq!(
        *g.start.last().unwrap() as usize,
        s.state.len() - idle,
        "idle particles must not be counted in any cell"
    );
    assert!(g.sorted[..s.state.len() - idle]
        .iter()
        .all(|&i| kind[i as usize] != seepsph::physics::KIND_IDLE));
    // The reorder keeps the idle particles last, in index order.
    let order = g.cell_order();
    assert_eq!(order.len(), s.state.len());
    let tail: Vec<u32> = order[s.state.len() - idle..].to_vec();
    let want: Vec<u32> = (0..kind.len() as u32)
        .filter(|&i| kind[i as usize] == seepsph::physics::KIND_IDLE)
        .collect();
    assert_eq!(tail, want);
    grid_parity_kinds(
        &ctx,
        &passes,
        &s.params,
        &s.state.pos,
        &kind,
        "a third idle",
    );
}

#[test]
fn grid_matches_cpu_on_kodaka_dx_5mm() {
    let ctx = context();
    let passes = GridPasses::new(&ctx.device);
    let s = sim::setup(&kodaka(0.005));
    let counts = s.state.counts();
    eprintln!(
        "kodaka dx=0.005: {:?}",
        KIND_NAMES.iter().zip(counts).collect::<Vec<_>>()
    );
    assert!(s.state.len() >= 10_000);
    grid_parity(&ctx, &passes, &s.params, &s.state.pos, "kodaka");
    // The solver reorders particles by cell: the grid of the reordered state too.
    let mut g = Grid::default();
    g.build(&s.state.pos, &s.state.kind, &s.params);
    let mut st = s.state.clone();
    st.permute(&g.cell_order());
    grid_parity(&ctx, &passes, &s.params, &st.pos, "kodaka reordered");
}

#[test]
fn grid_matches_cpu_on_degenerate_inputs() {
    let ctx = context();
    let passes = GridPasses::new(&ctx.device);
    let p = sim::setup(&kodaka(0.005)).params;
    let (x0, y0, w, h) = (p.grid_x0, p.grid_y0, p.cell_width, p.cell_height);
    let (nx, ny) = (p.grid_nx as i32, p.grid_ny as i32);
    let mut pos = Vec::new();
    // Exactly on cell edges (as f32 computes x0 + k w, y0 + m h), one ulp either side, and past the
    // grid on every side (clamped into the border cells).
    for k in -2..=nx + 2 {
        for m in [-2, 0, 1, 7, ny / 2, ny, ny + 3] {
            let x = x0 + k as f32 * w;
            let y = y0 + m as f32 * h;
            for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let xx = if dx > 0.0 {
                    x.next_up()
                } else if dx < 0.0 {
                    x.next_down()
                } else {
                    x
                };
                let yy = if dy > 0.0 {
                    y.next_up()
                } else if dy < 0.0 {
                    y.next_down()
                } else {
                    y
                };
                pos.push(Vec2::new(xx, yy));
            }
        }
    }
    // Lattice points of a dx lattice anchored at the grid origin (cell = 3 dx): quotients
    // that are integers or near-integers in exact arithmetic.
    for i in 0..(3 * nx) {
        for j in [0, 3, 6, 30] {
            pos.push(Vec2::new(x0 + i as f32 * p.dx, y0 + j as f32 * p.dx));
            pos.push(Vec2::new(i as f32 * p.dx, j as f32 * p.dx));
        }
    }
    // A full cell: 3000 coincident particles, then more spread over the first row.
    let c = Vec2::new(x0 + 5.5 * h, y0 + 3.5 * h);
    pos.extend(std::iter::repeat_n(c, 3000));
    // Zeros, negative zero, huge and non-finite coordinates (CPU: saturating casts).
    for v in [
        0.0f32,
        -0.0,
        1e30,
        -1e30,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        1e-40,
    ] {
        pos.push(Vec2::new(v, 0.1));
        pos.push(Vec2::new(0.1, v));
    }
    // Random particles in between, so the special ones interleave with ordinary ones.
    let mut r = Lcg(7);
    let (w, hh) = (nx as f32 * h, ny as f32 * h);
    let n_special = pos.len();
    for k in 0..n_special {
        pos.push(Vec2::new(x0 + r.next() * w, y0 + r.next() * hh));
        if k % 3 == 0 {
            pos.push(c);
        }
    }
    // Shuffle deterministically so coincident particles are not contiguous in index.
    for i in (1..pos.len()).rev() {
        let j = (r.next() * (i + 1) as f32) as usize % (i + 1);
        pos.swap(i, j);
    }
    assert!(pos.len() >= 10_000, "{} particles", pos.len());
    grid_parity(&ctx, &passes, &p, &pos, "degenerate");
    // Tiny inputs: one particle, all in one cell.
    grid_parity(&ctx, &passes, &p, &[], "no particles");
    grid_parity(&ctx, &passes, &p, &[c], "one particle");
    grid_parity(&ctx, &passes, &p, &vec![c; 5000], "one cell");
}

#[test]
fn folded_dispatch_more_than_65535_workgroups() {
    // Workgroups of 32: 2.1 M particles need 65,539 workgroups, folded into y.
    let ctx = context();
    let passes = GridPasses::with_workgroups(&ctx.device, 32, 32);
    let mut p = sim::setup(&kodaka(0.005)).params;
    p.grid_nx = 900;
    p.grid_ny = 600;
    p.cell_height = 0.001;
    p.cell_width = 0.001;
    let n = 65535 * 32 + 100;
    let mut r = Lcg(11);
    let pos: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(p.grid_x0 + r.next() * 0.9, p.grid_y0 + r.next() * 0.6))
        .collect();
    grid_parity(&ctx, &passes, &p, &pos, "folded");
}

#[test]
fn scan_matches_cpu_for_any_length() {
    let ctx = context();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut rb = Readback::new(device, 16);
    let mut r = Lcg(3);
    for wg in [256u32, 32] {
        let scan = Scan::new(device, wg);
        let lens: Vec<u32> = vec![
            1,
            2,
            wg - 1,
            wg,
            wg + 1,
            wg * wg - 1,
            wg * wg,
            wg * wg + 1,
            300_001,
        ];
        let run = |plan: &seepsph::gpu::scan::ScanPlan| {
            let mut enc = device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                scan.encode(&mut pass, plan);
            }
            queue.submit([enc.finish()]);
        };
        for &len in &lens {
            let count: Vec<u32> = (0..len).map(|_| (r.next() * 40.0) as u32).collect();
            let src = storage_init(device, "count", &count);
            let dst = storage_buffer(device, "start", (len as u64 + 1) * 4);
            let plan = scan.plan(device, &src, len, &dst, len + 1);
            run(&plan);
            let got: Vec<u32> = rb.read(device, queue, &dst, len as usize + 1);
            let mut want = Vec::new();
            seepsph::cpu::grid::exclusive_scan(&count, &mut want);
            first_mismatch(
                &format!("scan wg {wg} len {len} ({} levels)", plan.levels()),
                &got,
                &want,
            );
            // The grid's plan: the last add left to the consumer (scatter_atomic).
            let local = storage_buffer(device, "local start", (len as u64 + 1) * 4);
            let plan = scan.plan_leaving_last_add(device, &src, len, &local, len + 1);
            run(&plan);
            let local: Vec<u32> = rb.read(device, queue, &local, len as usize + 1);
            let blocks = (len + 1).div_ceil(wg) as usize;
            let block_start: Vec<u32> = rb.read(device, queue, plan.block_start().unwrap(), blocks);
            let got: Vec<u32> = (0..local.len())
                .map(|i| local[i] + block_start[i / wg as usize])
                .collect();
            first_mismatch(
                &format!("scan wg {wg} len {len}, last add left out"),
                &got,
                &want,
            );
        }
    }
}

/// Worst |gpu - cpu| relative to the field's scale (max |cpu|); fails above 1e-5.
fn check_close(what: &str, gpu: &[f32], cpu: &[f32], ids: &[u32]) {
    assert_eq!(gpu.len(), cpu.len());
    let scale = cpu.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let (mut worst, mut wi) = (0.0f32, 0usize);
    for i in 0..cpu.len() {
        let e = (gpu[i] - cpu[i]).abs();
        // NaN counts as worst.
        if e.is_nan() || e > worst {
            worst = e;
            wi = i;
        }
    }
    let rel = if scale > 0.0 { worst / scale } else { worst };
    eprintln!(
        "{what}: scale {scale:.4e}, worst rel {rel:.2e} at index {wi} (id {})",
        ids[wi]
    );
    assert!(
        rel <= 1e-5,
        "{what}: worst index {wi} (id {}): GPU {} CPU {}, |diff| {worst:e} = {rel:.2e} of scale {scale:e}",
        ids[wi],
        gpu[wi],
        cpu[wi]
    );
}

fn density_parity(ctx: &GpuContext, p: &Params, st: &State, label: &str) {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let passes = GridPasses::new(device);
    let density = DensityStrainRate::new(device, seepsph::gpu::shader::WG_PARTICLES);
    let gst = GpuParticles::upload(device, p, st);
    let grid = GpuGrid::new(device, &passes, p, &gst.params, &gst.pos, &gst.kind);
    let rates = GpuRates::new(device, st.len() as u32);
    let bg = density.bind(device, &gst, &grid, &rates, None);
    // The water's transport and u first, as every evaluation runs it.
    let transport_pass = PoreTransport::new(device, seepsph::gpu::shader::WG_PARTICLES);
    let tbg = transport_pass.bind(device, &gst, &grid, &rates, None);
    // Then the density gradient where the case's delta-SPH reads it.
    let gradient = renormalised_delta(p).then(|| {
        let d = DensityGradient::new(device, seepsph::gpu::shader::WG_PARTICLES);
        let bg = d.bind(device, &gst, &grid, &rates, None);
        (d, bg)
    });
    let mut enc = device.create_command_encoder(&Default::default());
    grid.encode(&passes, &mut enc);
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        transport_pass.encode(&mut pass, &tbg, st.len() as u32);
        if let Some((d, gbg)) = &gradient {
            d.encode(&mut pass, gbg, st.len() as u32);
        }
        density.encode(&mut pass, &bg, st.len() as u32);
    }
    let t = Instant::now();
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let (drho, grad_v, pore) = rates.read_density(device, queue, &mut rb);
    let transport = rates.read_transport(device, queue, &mut rb);
    let grad_rho = rates.read_grad_rho(device, queue, &mut rb);
    let vel: Vec<[f32; 4]> = rb.read(device, queue, &gst.vel, st.len());
    let gpu_s = t.elapsed().as_secs_f64();
    // Warm timing: the same command buffer content, bind groups reused.
    let reps = 10;
    let t = Instant::now();
    for _ in 0..reps {
        let mut enc = device.create_command_encoder(&Default::default());
        grid.encode(&passes, &mut enc);
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            density.encode(&mut pass, &bg, st.len() as u32);
        }
        queue.submit([enc.finish()]);
    }
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let warm_ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    let t = Instant::now();
    for _ in 0..reps {
        let mut enc = device.create_command_encoder(&Default::default());
        grid.encode(&passes, &mut enc);
        queue.submit([enc.finish()]);
    }
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let grid_ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    let t = Instant::now();
    let mut gw = Grid::default();
    for _ in 0..reps {
        gw.build(&st.pos, &st.kind, p);
    }
    let cpu_grid_ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    let mut cw = Rates::new(st.len());
    density_gradient(st, &gw, p, &mut cw);
    let t = Instant::now();
    for _ in 0..reps {
        density_strain_rate(st, &gw, p, &mut cw);
    }
    let cpu_density_ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    eprintln!(
        "{label}: warm, per call: GPU grid {grid_ms:.2} ms, grid + density {warm_ms:.2} ms; \
         CPU grid {cpu_grid_ms:.2} ms, density {cpu_density_ms:.2} ms ({} threads)",
        rayon::current_num_threads()
    );

    let t = Instant::now();
    let mut g = Grid::default();
    g.build(&st.pos, &st.kind, p);
    let mut cpu = Rates::new(st.len());
    let cs = &mut st.clone();
    pore_transport(cs, &g, p, &mut cpu);
    if renormalised_delta(p) {
        density_gradient(cs, &g, p, &mut cpu);
    }
    density_strain_rate(cs, &g, p, &mut cpu);
    let cpu_s = t.elapsed().as_secs_f64();
    eprintln!(
        "{label}: {} particles: GPU grid + density + read {:.1} ms, CPU {:.1} ms",
        st.len(),
        gpu_s * 1e3,
        cpu_s * 1e3
    );
    check_close(&format!("{label} drho"), &drho, &cpu.drho, &st.id);
    for k in 0..4 {
        let gk: Vec<f32> = grad_v.iter().map(|v| v[k]).collect();
        let ck: Vec<f32> = cpu.grad_v.iter().map(|v| v[k]).collect();
        check_close(&format!("{label} grad_v[{k}]"), &gk, &ck, &st.id);
    }
    check_close(&format!("{label} pore_p"), &pore, &cpu.pore_p, &st.id);
    if renormalised_delta(p) {
        for k in 0..2 {
            let gk: Vec<f32> = grad_rho.iter().map(|v| v[k]).collect();
            let ck: Vec<f32> = cpu.grad_rho.iter().map(|v| v[k]).collect();
            check_close(&format!("{label} grad_rho[{k}]"), &gk, &ck, &st.id);
        }
    }
    for k in 0..4 {
        let gk: Vec<f32> = transport.iter().map(|v| v[k]).collect();
        let ck: Vec<f32> = cpu.transport.iter().map(|v| v[k]).collect();
        check_close(&format!("{label} transport[{k}]"), &gk, &ck, &st.id);
    }
    // The water's u the transport pass wrote (the others' as uploaded), and v untouched.
    for k in 0..2 {
        let gk: Vec<f32> = vel.iter().map(|v| v[2 + k]).collect();
        let ck: Vec<f32> = cs.vel_adv.iter().map(|u| u[k]).collect();
        check_close(&format!("{label} u[{k}]"), &gk, &ck, &st.id);
        let gv: Vec<f32> = vel.iter().map(|v| v[k]).collect();
        let cv: Vec<f32> = st.vel.iter().map(|v| v[k]).collect();
        assert_eq!(gv, cv, "{label}: v[{k}] changed on the GPU");
    }
}

#[test]
fn density_matches_cpu_on_kodaka() {
    let ctx = context();
    let s = sim::setup(&kodaka(0.005));
    // The hydrostatic delta-SPH form as the base, whose density pass needs no gradient pass
    // (the direct CPU calls below); the renormalised forms are compared at the end.
    let mut p = s.params;
    p.delta_form = seepsph::physics::DELTA_HYDROSTATIC;
    let mut st = s.state.clone();
    // Zero velocity (the initial state): only the delta-SPH term is non-zero.
    density_parity(&ctx, &p, &st, "kodaka at rest");
    // A disturbed state: velocities with a linear part and noise, densities off rho0,
    // pressures from the EOS, positions jittered (coincident pairs included).
    let mut r = Lcg(5);
    for i in 0..st.len() {
        let x = st.pos[i];
        if st.kind[i] <= 1 {
            st.vel[i] = Vec2::new(
                0.3 * x.y - 0.1 * x.x + 0.05 * (r.next() - 0.5),
                0.2 * x.x + 0.05 * (r.next() - 0.5),
            );
            st.pos[i] += Vec2::new(r.next() - 0.5, r.next() - 0.5) * (0.3 * p.dx);
            // A transport velocity of its own: the transport pass must replace the water's
            // (its continuity is written on it) and leave the others'.
            st.vel_adv[i] = st.vel[i] * 0.6 + Vec2::new(r.next() - 0.5, r.next() - 0.5) * 0.01;
            st.rho[i] *= 1.0 + 0.01 * (r.next() - 0.5);
            // Loosened soil: a porosity of its own (the water's transport reads it).
            st.rho_kin[i] = st.rho[i] * (1.0 - 0.2 * r.next());
        }
        st.pressure[i] = if st.kind[i] == 1 {
            0.0
        } else {
            tait_pressure(st.rho[i], &p)
        };
    }
    // Some soil held as a porous grid (KIND_GRID), so every kind is present.
    let soil: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == 1).collect();
    for &i in soil.iter().step_by(40) {
        st.kind[i] = seepsph::physics::KIND_GRID;
        st.vel[i] = Vec2::ZERO;
    }
    assert!(st.counts().iter().all(|&c| c > 0), "{:?}", st.counts());
    for i in (0..st.len()).step_by(997).skip(1) {
        st.pos[i] = st.pos[i - 1];
    }
    density_parity(&ctx, &p, &st, "kodaka disturbed");
    // Free-slip tank walls (soil.walls): the walls' velocity in the soil's strain rate.
    let mut fs = p;
    fs.soil_walls = seepsph::physics::SOIL_WALLS_FREE_SLIP;
    let (mut a, mut b) = (Rates::new(st.len()), Rates::new(st.len()));
    let mut g = Grid::default();
    g.build(&st.pos, &st.kind, &p);
    density_strain_rate(&st, &g, &p, &mut a);
    density_strain_rate(&st, &g, &fs, &mut b);
    let changed = (0..st.len())
        .filter(|&i| a.grad_v[i] != b.grad_v[i])
        .count();
    assert!(
        changed > 50,
        "free slip changed the strain rate of {changed} particles only"
    );
    density_parity(&ctx, &fs, &st, "kodaka disturbed, free-slip walls");
    // The soil's kernel-gradient correction (soil.gradient = "corrected"): the surface rows'
    // rates change, and the GPU's match the CPU's.
    let mut kc = p;
    kc.soil_gradient = seepsph::physics::SOIL_GRADIENT_CORRECTED;
    let mut c = Rates::new(st.len());
    density_strain_rate(&st, &g, &kc, &mut c);
    let changed = (0..st.len()).filter(|&i| a.drho[i] != c.drho[i]).count();
    assert!(
        changed > 50,
        "the correction changed {changed} density rates only"
    );
    density_parity(&ctx, &kc, &st, "kodaka disturbed, corrected soil gradient");
    // The renormalised delta-SPH (water.delta_form): the gradient pass, then the density
    // rates it changes.
    let mut rn = p;
    rn.delta_form = seepsph::physics::DELTA_RENORMALISED;
    let mut d = Rates::new(st.len());
    density_gradient(&st, &g, &rn, &mut d);
    density_strain_rate(&st, &g, &rn, &mut d);
    let changed = (0..st.len()).filter(|&i| a.drho[i] != d.drho[i]).count();
    assert!(
        changed > 50,
        "the renormalised form changed {changed} density rates only"
    );
    density_parity(&ctx, &rn, &st, "kodaka disturbed, renormalised delta-SPH");
    // The renormalised form only where the water sees soil: free water (transport n = 1)
    // takes the hydrostatic gradient, the pore water the renormalised one.
    let mut rs = p;
    rs.delta_form = seepsph::physics::DELTA_RENORMALISED_IN_SOIL;
    let (mut e, mut f) = (Rates::new(st.len()), Rates::new(st.len()));
    let cs = &mut st.clone();
    pore_transport(cs, &g, &rs, &mut e);
    pore_transport(cs, &g, &rn, &mut f);
    density_gradient(cs, &g, &rs, &mut e);
    density_gradient(cs, &g, &rn, &mut f);
    let hydrostatic = seepsph::cpu::density_gradient::hydrostatic_gradient(&p);
    let water: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == 0).collect();
    let (free, pore): (Vec<usize>, Vec<usize>) =
        water.iter().partition(|&&i| e.transport[i][0] >= 1.0);
    assert!(
        free.len() > 50 && pore.len() > 50,
        "{} {}",
        free.len(),
        pore.len()
    );
    assert!(free.iter().all(|&i| e.grad_rho[i] == hydrostatic));
    assert!(free.iter().any(|&i| f.grad_rho[i] != hydrostatic));
    assert!(pore.iter().all(|&i| e.grad_rho[i] == f.grad_rho[i]));
    density_parity(
        &ctx,
        &rs,
        &st,
        "kodaka disturbed, renormalised delta-SPH in the soil",
    );
}

/// The rate passes bound with the clock as their gate write nothing when its dt is 0 (the
/// steps past a target, whose evaluation must leave the leapfrog's carried rates alone) and
/// exactly what the open gate writes when dt > 0.
#[test]
fn rate_passes_write_nothing_through_a_closed_gate() {
    let ctx = context();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let s = sim::setup(&kodaka(0.01));
    let (p, st) = (s.params, s.state);
    let n = st.len() as u32;
    let wg = seepsph::gpu::shader::WG_PARTICLES;
    let grid_passes = GridPasses::new(device);
    let transport = PoreTransport::new(device, wg);
    let (density, stress, momentum) = (
        DensityStrainRate::new(device, wg),
        StressRate::new(device, wg),
        Momentum::new(device, wg),
    );
    let gst = GpuParticles::upload(device, &p, &st);
    let grid = GpuGrid::new(device, &grid_passes, &p, &gst.params, &gst.pos, &gst.kind);
    let sentinel = 7.25f32;
    // (drho, dstress, acc, transport) after one dispatch of the four passes through `gate`.
    let run = |gate: Option<&wgpu::Buffer>| {
        let rates = GpuRates::new(device, n);
        for (b, len) in [
            (&rates.drho_seep, 2),
            (&rates.dstress, 4),
            (&rates.acc, 2),
            (&rates.transport, 4),
        ] {
            queue.write_buffer(
                b,
                0,
                bytemuck::cast_slice(&vec![sentinel; len * n as usize]),
            );
        }
        let groups = [
            density.bind(device, &gst, &grid, &rates, gate),
            stress.bind(device, &gst, &rates, gate),
            momentum.bind(device, &gst, &grid, &rates, None, gate),
            transport.bind(device, &gst, &grid, &rates, gate),
        ];
        let mut enc = device.create_command_encoder(&Default::default());
        grid.encode(&grid_passes, &mut enc);
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            transport.encode(&mut pass, &groups[3], n);
            density.encode(&mut pass, &groups[0], n);
            stress.encode(&mut pass, &groups[1], n);
            momentum.encode(&mut pass, &groups[2], n);
        }
        queue.submit([enc.finish()]);
        let mut rb = Readback::new(device, 16);
        let drho = rates.read_drho_seep(device, queue, &mut rb).0;
        let ds: Vec<[f32; 4]> = rb.read(device, queue, &rates.dstress, n as usize);
        let acc: Vec<[f32; 2]> = rb.read(device, queue, &rates.acc, n as usize);
        let tr: Vec<[f32; 4]> = rb.read(device, queue, &rates.transport, n as usize);
        (drho, ds, acc, tr)
    };
    let gate = |dt: f32| {
        let mut c = Clock::new(&p, seepsph::solver::phases(&st));
        c.dt = dt;
        c.buffer(device)
    };
    let closed = run(Some(&gate(0.0)));
    let untouched = |v: &[f32]| v.iter().all(|&x| x == sentinel);
    assert!(untouched(&closed.0), "drho written through a closed gate");
    assert!(
        untouched(closed.1.as_flattened()),
        "dstress written through a closed gate"
    );
    assert!(
        untouched(closed.2.as_flattened()),
        "acc written through a closed gate"
    );
    assert!(
        untouched(closed.3.as_flattened()),
        "transport written through a closed gate"
    );
    let open = run(None);
    assert!(
        !untouched(&open.0) && !untouched(open.2.as_flattened()),
        "the open gate writes"
    );
    let through = run(Some(&gate(1e-4)));
    assert_eq!(through.0, open.0, "drho: dt > 0 as the open gate");
    assert_eq!(through.1, open.1, "dstress: dt > 0 as the open gate");
    assert_eq!(through.2, open.2, "acc: dt > 0 as the open gate");
    assert_eq!(through.3, open.3, "transport: dt > 0 as the open gate");
}

#[test]
fn scatter_rank_orders_any_slot_permutation() {
    // Atomic slot order happens to be ascending on some adapters (lavapipe runs a
    // workgroup's lanes in order); feed the rank pass shuffled cells to test it on its own.
    let ctx = context();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let passes = GridPasses::new(device);
    let s = sim::setup(&kodaka(0.005));
    let mut p = s.params;
    let mut pos = s.state.pos.clone();
    pos.extend(std::iter::repeat_n(pos[100], 700)); // one crowded cell
    p.n_particles = pos.len() as u32;
    let mut g = Grid::default();
    g.build(&pos, &vec![0; pos.len()], &p);
    let mut r = Lcg(9);
    let mut shuffled = g.sorted.clone();
    for c in 0..g.count.len() {
        let seg = &mut shuffled[g.start[c] as usize..g.start[c + 1] as usize];
        for i in (1..seg.len()).rev() {
            let j = (r.next() * (i + 1) as f32) as usize % (i + 1);
            seg.swap(i, j);
        }
    }
    assert_ne!(shuffled, g.sorted);
    let params = seepsph::gpu::util::uniform_init(device, "params", &p);
    let cell_of = storage_init(device, "cell_of", &g.cell_of);
    let start = storage_init(device, "start", &g.start);
    // scatter_atomic's buffers, bound but not dispatched here.
    let count = storage_buffer(device, "count", g.count.len() as u64 * 4);
    let local_start = storage_buffer(device, "local start", g.start.len() as u64 * 4);
    let block_start = storage_buffer(device, "block start", 16);
    let unsorted = storage_init(device, "unsorted", &shuffled);
    let sorted = storage_buffer(device, "sorted", pos.len() as u64 * 4);
    let pos_buf = storage_init(device, "pos", &pos);
    let kind = storage_init(device, "kind", &vec![0u32; pos.len()]);
    let cand = storage_buffer(device, "cand", pos.len() as u64 * 16);
    let (_atomic_bg, rank_bg) = passes.scatter.bind(
        device,
        &params,
        &seepsph::gpu::grid::ScatterBuffers {
            cell_of: &cell_of,
            start: &start,
            count: &count,
            local_start: &local_start,
            block_start: &block_start,
            unsorted: &unsorted,
            sorted: &sorted,
            pos: &pos_buf,
            kind: &kind,
            cand: &cand,
        },
    );
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&passes.scatter.rank_pipeline);
        pass.set_bind_group(0, &rank_bg, &[]);
        seepsph::gpu::util::dispatch_items(&mut pass, p.n_particles, passes.scatter.wg);
    }
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let got: Vec<u32> = rb.read(device, queue, &sorted, pos.len());
    first_mismatch("rank of shuffled cells", &got, &g.sorted);
}

#[test]
fn div_floor_rn_equals_rust_f32_division() {
    // cell_coords divides with integer arithmetic so that the cell equals Rust's
    // `((x - x0) / cell).floor() as i32` even where WGSL's division is approximate.
    let ctx = context();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let src = seepsph::gpu::shader::compose(
        r#"
@group(0) @binding(0) var<storage, read> ab: array<vec2<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<i32>;
@compute @workgroup_size(WG_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i < arrayLength(&out) {
        out[i] = div_floor_rn(ab[i].x, ab[i].y);
    }
}
"#,
        64,
    );
    let module = seepsph::gpu::util::shader_module(device, "div test", src);
    let (layout, pipeline) = seepsph::gpu::util::compute_pipeline(
        device,
        &module,
        "main",
        &[
            seepsph::gpu::util::storage_entry(0, true),
            seepsph::gpu::util::storage_entry(1, false),
        ],
    );
    let mut r = Lcg(17);
    let mut pairs: Vec<Vec2> = Vec::new();
    let cells = [
        0.015f32, 0.01, 0.0225, 0.0075, 1.0, 3.0, 0.1, 0.3, 7.0e-4, 1.7e-3,
    ];
    for &b in &cells {
        for k in -50i32..2000 {
            let a = k as f32 * b;
            for a in [a, a.next_up(), a.next_down(), (k as f32 + 0.5) * b] {
                pairs.push(Vec2::new(a, b));
            }
        }
        // x - x0 as the grid computes it, x on a dx lattice.
        for k in 0..3000 {
            let x0 = -4.0f32 * (b / 3.0);
            pairs.push(Vec2::new(k as f32 * (b / 3.0) - x0, b));
        }
        // Quotients near 2^31 and beyond, tiny and special values.
        for q in [
            2147483520.0f32,
            2147483648.0,
            4.0e9,
            1.0e20,
            -2147483648.0,
            -3.0e9,
        ] {
            let a = q * b;
            pairs.extend([a, a.next_up(), a.next_down()].map(|a| Vec2::new(a, b)));
        }
        for a in [
            0.0f32,
            -0.0,
            1e-40,
            -1e-40,
            1e-30,
            -1e-30,
            f32::MIN_POSITIVE,
        ] {
            pairs.push(Vec2::new(a, b));
        }
        for a in [
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::MAX,
            f32::MIN,
        ] {
            pairs.push(Vec2::new(a, b));
        }
    }
    for _ in 0..200_000 {
        let b = 10f32.powf(-4.0 + 4.0 * r.next());
        let a = (r.next() - 0.1) * 10f32.powf(-3.0 + 6.0 * r.next());
        pairs.push(Vec2::new(a, b));
    }
    let want: Vec<i32> = pairs.iter().map(|v| (v.x / v.y).floor() as i32).collect();
    let ab = storage_init(device, "ab", &pairs);
    let out = storage_buffer(device, "out", pairs.len() as u64 * 4);
    let bg = seepsph::gpu::util::bind_group(device, "div", &layout, &[(0, &ab), (1, &out)]);
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg, &[]);
        seepsph::gpu::util::dispatch_items(&mut pass, pairs.len() as u32, 64);
    }
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let got: Vec<i32> = rb.read(device, queue, &out, pairs.len());
    if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i]) {
        panic!(
            "div_floor_rn({:e}, {:e}) = {} on the GPU, Rust {} ({} of {} differ)",
            pairs[i].x,
            pairs[i].y,
            got[i],
            want[i],
            (0..got.len()).filter(|&i| got[i] != want[i]).count(),
            got.len()
        );
    }
}
