//! GPU stress rate, dt reduction with the clock, and predictor/corrector integration against
//! the CPU reference (`cpu::stress::stress_rate`, `cpu::timestep::time_step` with the landing
//! rule of `CpuSolver::step`, `cpu::integrate::integrate`). Floats within 1e-5 of the field's
//! scale (per kind where kinds mix), dt within 1e-6 relative; fields the pass copies must be
//! bit-equal. Needs a wgpu adapter: without one every test fails with a message naming
//! mesa-vulkan-drivers. Backend: WGPU_BACKEND=vulkan (lavapipe) or gl (llvmpipe).

mod common;
use bytemuck::Pod;
use common::{kodaka, Lcg};
use glam::Vec2;
use seepsph::cpu::integrate::{integrate, keep_half};
use seepsph::cpu::stress::stress_rate;
use seepsph::cpu::timestep::{max_speed_accel, time_step};
use seepsph::cpu::Rates;
use seepsph::gpu::buffers::{GpuParticles, GpuRates};
use seepsph::gpu::integrate::{Integrate, INTEGRATE_STORAGE_BUFFERS};
use seepsph::gpu::shader::WG_PARTICLES;
use seepsph::gpu::stress::StressRate;
use seepsph::gpu::timestep::{Clock, TimeStep};
use seepsph::gpu::util::{storage_init, Readback};
use seepsph::gpu::{ContextOptions, GpuContext, Requirements};
use seepsph::physics::{
    sqrt_j2, tait_pressure, Params, KIND_GRID, KIND_NAMES, KIND_SOIL, KIND_WATER,
};
use seepsph::sim;
use seepsph::solver::Stage;
use seepsph::solver::{limits::constant_limit, phases};
use seepsph::state::State;
use std::time::Instant;

fn context() -> GpuContext {
    let opts = ContextOptions {
        requirements: Requirements {
            particles: 1 << 20,
            cells: 1 << 20,
        },
        ..Default::default()
    };
    let ctx = match GpuContext::new(&opts) {
        Ok(c) => {
            eprintln!("adapter: {}", c.summary);
            c
        }
        Err(e) => panic!("GPU test needs an adapter: {e}"),
    };
    assert!(
        ctx.limits.max_storage_buffers_per_shader_stage >= INTEGRATE_STORAGE_BUFFERS,
        "adapter {} gives {} storage buffers per stage; the integrate pass binds {}",
        ctx.summary,
        ctx.limits.max_storage_buffers_per_shader_stage,
        INTEGRATE_STORAGE_BUFFERS
    );
    ctx
}

/// |gpu - cpu| <= bound[i] at every i of `idx` (reports the tightest ratio).
fn check_abs(what: &str, gpu: &[f32], cpu: &[f32], idx: &[usize], ids: &[u32], bound: &[f32]) {
    let (mut worst, mut wi) = (0.0f32, idx.first().copied().unwrap_or(0));
    for &i in idx {
        let e = (gpu[i] - cpu[i]).abs() / bound[i];
        if e.is_nan() || e > worst {
            worst = e;
            wi = i;
        }
    }
    eprintln!(
        "{what}: {} values, worst |diff| / bound = {worst:.3}",
        idx.len()
    );
    assert!(
        worst <= 1.0,
        "{what}: worst index {wi} (id {}): GPU {} CPU {}, |diff| {:e} > bound {:e}",
        ids[wi],
        gpu[wi],
        cpu[wi],
        (gpu[wi] - cpu[wi]).abs(),
        bound[wi]
    );
}

/// Worst |gpu - cpu| over `idx` relative to the scale max |cpu| over `idx`; fails above
/// `tol`. Reports the worst index and particle id.
fn check_close(what: &str, gpu: &[f32], cpu: &[f32], idx: &[usize], ids: &[u32], tol: f32) {
    assert_eq!(gpu.len(), cpu.len(), "{what}: lengths");
    if idx.is_empty() {
        return;
    }
    let scale = idx.iter().fold(0.0f32, |m, &i| m.max(cpu[i].abs()));
    let (mut worst, mut wi) = (0.0f32, idx[0]);
    for &i in idx {
        let e = (gpu[i] - cpu[i]).abs();
        if e.is_nan() || e > worst {
            worst = e;
            wi = i;
            if e.is_nan() {
                break;
            }
        }
    }
    let rel = if scale > 0.0 { worst / scale } else { worst };
    eprintln!(
        "{what}: {} values, scale {scale:.4e}, worst rel {rel:.2e} at index {wi} (id {})",
        idx.len(),
        ids[wi]
    );
    assert!(
        rel <= tol,
        "{what}: worst index {wi} (id {}): GPU {} CPU {}, |diff| {worst:e} = {rel:.2e} of scale \
         {scale:e} (tolerance {tol:e})",
        ids[wi],
        gpu[wi],
        cpu[wi]
    );
}

/// Bit equality over `idx` (copied fields).
fn check_bits<T: Pod + std::fmt::Debug>(what: &str, gpu: &[T], cpu: &[T], idx: &[usize]) {
    let bad: Vec<usize> = idx
        .iter()
        .copied()
        .filter(|&i| bytemuck::bytes_of(&gpu[i]) != bytemuck::bytes_of(&cpu[i]))
        .collect();
    if let Some(&i) = bad.first() {
        panic!(
            "{what}: {} of {} copied values differ; first at {i}: GPU {:?} CPU {:?}",
            bad.len(),
            idx.len(),
            gpu[i],
            cpu[i]
        );
    }
}

fn comp(v: &[[f32; 4]], k: usize) -> Vec<f32> {
    v.iter().map(|s| s[k]).collect()
}

fn indices(st: &State, pred: impl Fn(u32) -> bool) -> Vec<usize> {
    (0..st.len()).filter(|&i| pred(st.kind[i])).collect()
}

fn upload_rates(ctx: &GpuContext, r: &Rates) -> GpuRates {
    let g = GpuRates::new(&ctx.device, r.drho.len() as u32);
    let q = &ctx.queue;
    let ds: Vec<[f32; 2]> = r.drho.iter().zip(&r.seep).map(|(&d, &s)| [d, s]).collect();
    q.write_buffer(&g.drho_seep, 0, bytemuck::cast_slice(&ds));
    q.write_buffer(&g.grad_v, 0, bytemuck::cast_slice(&r.grad_v));
    q.write_buffer(&g.pore_p, 0, bytemuck::cast_slice(&r.pore_p));
    q.write_buffer(&g.dstress, 0, bytemuck::cast_slice(&r.dstress));
    q.write_buffer(&g.acc, 0, bytemuck::cast_slice(&r.acc));
    q.write_buffer(&g.transport, 0, bytemuck::cast_slice(&r.transport));
    g
}

fn read_state(ctx: &GpuContext, rb: &mut Readback, g: &GpuParticles, like: &State) -> State {
    let (d, q) = (&ctx.device, &ctx.queue);
    let n = like.len();
    let vu: Vec<[f32; 4]> = rb.read(d, q, &g.vel, n);
    let rr: Vec<[f32; 2]> = rb.read(d, q, &g.rho, n);
    State {
        pos: rb.read(d, q, &g.pos, n),
        vel: vu.iter().map(|r| Vec2::new(r[0], r[1])).collect(),
        vel_adv: vu.iter().map(|r| Vec2::new(r[2], r[3])).collect(),
        rho: rr.iter().map(|r| r[0]).collect(),
        rho_kin: rr.iter().map(|r| r[1]).collect(),
        stress: rb.read(d, q, &g.stress, n),
        pressure: rb.read(d, q, &g.pressure, n),
        kind: rb.read(d, q, &g.kind, n),
        id: like.id.clone(),
        pos0: like.pos0.clone(),
        // One buffer outside the sets (`read_residual`).
        residual: like.residual.clone(),
    }
}

fn read_residual(ctx: &GpuContext, rb: &mut Readback, b: &wgpu::Buffer, n: usize) -> Vec<[f32; 4]> {
    rb.read(&ctx.device, &ctx.queue, b, n)
}

/// The compensated values field + residual (f64) of GPU and CPU agree within the rounding
/// of the increment (a contracted multiply-add rounds it once less): |diff| <= 1e-6 |inc| +
/// 2^-22 |residual|, inc the CPU's step from `st` to `cpu`. Where a cap acted both residuals
/// are zero and the fields equal.
#[allow(clippy::too_many_arguments)]
fn check_compensated(
    what: &str,
    (g, gl): (&[f32], &[f32]),
    (c, cl): (&[f32], &[f32]),
    (s, sl): (&[f32], &[f32]),
    idx: &[usize],
) {
    let (mut worst, mut wi) = (0.0f64, usize::MAX);
    for &i in idx {
        let (gv, cv) = (g[i] as f64 + gl[i] as f64, c[i] as f64 + cl[i] as f64);
        let inc = cv - (s[i] as f64 + sl[i] as f64);
        let bound = 1e-6 * inc.abs() + 2f64.powi(-22) * (cl[i] as f64).abs() + 1e-30;
        let e = (gv - cv).abs() / bound;
        if e.is_nan() || e > worst {
            (worst, wi) = (e, i);
        }
    }
    eprintln!(
        "{what}: {} values, worst |diff| / bound = {worst:.3}",
        idx.len()
    );
    assert!(
        worst <= 1.0,
        "{what}: index {wi}: GPU {} + {} CPU {} + {} (start {} + {})",
        g[wi],
        gl[wi],
        c[wi],
        cl[wi],
        s[wi],
        sl[wi]
    );
}

/// kodaka2001 at dx = 5 mm (about 17k particles, every kind: some soil held as KIND_GRID).
fn kodaka_state() -> (Params, State) {
    let s = sim::setup(&kodaka(0.005));
    let mut st = s.state;
    let soil: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    for &i in soil.iter().step_by(40) {
        st.kind[i] = KIND_GRID;
    }
    assert!(st.len() >= 10_000, "{} particles", st.len());
    assert!(st.counts().iter().all(|&c| c > 0), "{:?}", st.counts());
    eprintln!(
        "kodaka dx=0.005: {:?}",
        KIND_NAMES.iter().zip(st.counts()).collect::<Vec<_>>()
    );
    (s.params, st)
}

/// A disturbed state and rates: random velocities (boundaries too: they must be ignored and
/// copied), densities off rho0 with soil below the apex density, random pressures, stresses
/// beyond the Mohr-Coulomb cap, random rates; boundary accelerations huge (excluded from the
/// dt reduction). Zero-velocity particles are mixed in.
fn disturb(p: &Params, st: &mut State, seed: u64) -> Rates {
    let mut r = Lcg(seed);
    let n = st.len();
    let mut rates = Rates::new(n);
    for i in 0..n {
        let k = st.kind[i];
        st.vel[i] = Vec2::new(r.sym(), r.sym()) * 0.8;
        if i % 11 == 0 {
            st.vel[i] = Vec2::ZERO;
        }
        st.pos[i] += Vec2::new(r.sym(), r.sym()) * (0.2 * p.dx);
        st.pressure[i] = 1e4 * r.sym();
        // Residuals of the compensated sums: up to half an ulp of each field (junk for the
        // kinds that do not move: they must stay as they are).
        let ulp = |v: f32| (f32::from_bits(v.abs().to_bits() + 1) - v.abs()) * 0.5;
        let fields = [st.pos[i].x, st.pos[i].y, st.rho[i], st.rho[i]];
        st.residual[i] = fields.map(|v| ulp(v) * r.sym());
        let l = [r.sym(), r.sym(), r.sym(), r.sym()].map(|v| 5.0 * v);
        rates.grad_v[i] = l;
        rates.acc[i] = Vec2::new(r.sym(), r.sym()) * 30.0;
        rates.pore_p[i] = 1e3 * r.next();
        if k == KIND_WATER {
            st.rho[i] = p.rho0_w * (1.0 + 0.02 * r.sym());
            rates.drho[i] = p.rho0_w * 30.0 * r.sym();
        } else if k == KIND_SOIL {
            st.rho[i] = if i % 7 == 0 {
                // Below the apex: the tension cut-off must lift it.
                p.rho_apex_s * (1.0 - 0.01 * r.next())
            } else {
                p.rho0_s * (1.0 + 0.01 * r.sym())
            };
            rates.drho[i] = p.rho0_s * 30.0 * r.sym();
            // Stresses up to several times the cap at the particle's pressure; some small.
            let pr = (p.bulk_k * 0.01).max(1.0);
            let cap = (p.mc_kc + p.mc_alpha3 * pr).max(1.0);
            let f = if i % 5 == 0 { 0.05 } else { 4.0 };
            st.stress[i] = [r.sym(), r.sym(), r.sym(), r.sym()].map(|v| f * cap * v);
            rates.dstress[i] = [r.sym(), r.sym(), r.sym(), r.sym()].map(|v| 20.0 * cap * v);
        } else {
            // Boundaries and held soil: junk that must be ignored by the reduction and
            // copied by integrate.
            st.vel[i] = Vec2::new(500.0, -500.0);
            rates.acc[i] = Vec2::new(1e4, -1e4);
            rates.drho[i] = 1e6;
            rates.dstress[i] = [1e6; 4];
            st.rho[i] *= 1.0 + 0.01 * r.sym();
            st.stress[i] = [r.sym(), r.sym(), r.sym(), r.sym()].map(|v| 1e3 * v);
        }
    }
    let soil = indices(st, |k| k == KIND_SOIL);
    let over = soil
        .iter()
        .filter(|&&i| sqrt_j2(st.stress[i]) > p.mc_kc + p.mc_alpha3 * p.bulk_k * 0.01)
        .count();
    let below = soil.iter().filter(|&&i| st.rho[i] < p.rho_apex_s).count();
    eprintln!(
        "disturbed: {} soil, {over} beyond the cap, {below} below rho_apex",
        soil.len()
    );
    assert!(over > soil.len() / 2 && below > 0);
    rates
}

// ---------------------------------------------------------------- stress rate

fn stress_parity(ctx: &GpuContext, p: &Params, st: &State, r: &Rates, label: &str) {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pass = StressRate::new(device, WG_PARTICLES);
    let gst = GpuParticles::upload(device, p, st);
    let mut r_in = r.clone();
    // Junk in dstress: the pass must overwrite every entry.
    r_in.dstress.iter_mut().for_each(|d| *d = [7e7; 4]);
    let grates = upload_rates(ctx, &r_in);
    let bg = pass.bind(device, &gst, &grates, None);
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut cp = enc.begin_compute_pass(&Default::default());
        pass.encode(&mut cp, &bg, st.len() as u32);
    }
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let got: Vec<[f32; 4]> = rb.read(device, queue, &grates.dstress, st.len());
    let mut cpu = r.clone();
    stress_rate(st, p, &mut cpu);
    let soil = indices(st, |k| k == KIND_SOIL);
    let other = indices(st, |k| k != KIND_SOIL);
    for k in 0..4 {
        check_close(
            &format!("{label} dstress[{k}]"),
            &comp(&got, k),
            &comp(&cpu.dstress, k),
            &soil,
            &st.id,
            1e-5,
        );
    }
    check_bits(
        &format!("{label} dstress (not soil)"),
        &got,
        &cpu.dstress,
        &other,
    );
}

#[test]
fn stress_rate_matches_cpu() {
    let ctx = context();
    let (p, st0) = kodaka_state();
    // At rest: zero velocity gradient, geostatic stress.
    let r0 = Rates::new(st0.len());
    stress_parity(&ctx, &p, &st0, &r0, "stress at rest");
    let mut st = st0.clone();
    let r = disturb(&p, &mut st, 21);
    stress_parity(&ctx, &p, &st, &r, "stress disturbed");
}

// ---------------------------------------------------------------- integrate

/// Run one stage on the GPU and the CPU from `st` with rates `r` and `dt`; compare.
fn integrate_parity(
    ctx: &GpuContext,
    p: &Params,
    st: &State,
    r: &Rates,
    dt: f32,
    stage: Stage,
    label: &str,
) {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pass = Integrate::new(device, WG_PARTICLES);
    let start = GpuParticles::upload(device, p, st);
    // The out set starts as junk: every field of every particle must be written.
    let mut junk = st.clone();
    junk.pos.iter_mut().for_each(|v| *v = Vec2::splat(1234.5));
    junk.vel.iter_mut().for_each(|v| *v = Vec2::splat(-99.0));
    junk.rho.iter_mut().for_each(|v| *v = 3.3);
    junk.pressure.iter_mut().for_each(|v| *v = -7.0);
    junk.stress.iter_mut().for_each(|v| *v = [5e5; 4]);
    let out = GpuParticles::upload(device, p, &junk);
    let grates = upload_rates(ctx, r);
    let mut c = Clock::new(p, phases(st));
    c.dt = dt;
    let clock = c.buffer(device);
    let residual = storage_init(device, "residual", &st.residual);
    let bg = pass.bind(device, stage, &clock, &start, &grates, &out, &residual);
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut cp = enc.begin_compute_pass(&Default::default());
        pass.encode(&mut cp, &bg, st.len() as u32);
    }
    let t = Instant::now();
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let got = read_state(ctx, &mut rb, &out, st);
    let got_res = read_residual(ctx, &mut rb, &residual, st.len());
    let gpu_ms = t.elapsed().as_secs_f64() * 1e3;

    let t = Instant::now();
    let mut cpu = st.clone();
    if dt > 0.0 {
        integrate(st, r, dt, stage, p, &mut cpu);
    }
    let cpu_ms = t.elapsed().as_secs_f64() * 1e3;
    eprintln!(
        "{label}: {} particles, dt {dt:e}: GPU pass + read {gpu_ms:.1} ms, CPU {cpu_ms:.1} ms",
        st.len()
    );
    let moving = indices(st, |k| k <= KIND_SOIL);
    let water = indices(st, |k| k == KIND_WATER);
    let soil = indices(st, |k| k == KIND_SOIL);
    let fixed = indices(st, |k| k > KIND_SOIL);
    if dt > 0.0 {
        let ids = &st.id;
        let xs = |v: &[Vec2], k: usize| -> Vec<f32> { v.iter().map(|x| x[k]).collect() };
        for k in 0..2 {
            check_close(
                &format!("{label} pos[{k}]"),
                &xs(&got.pos, k),
                &xs(&cpu.pos, k),
                &moving,
                ids,
                1e-5,
            );
            check_close(
                &format!("{label} vel[{k}]"),
                &xs(&got.vel, k),
                &xs(&cpu.vel, k),
                &moving,
                ids,
                1e-5,
            );
        }
        for (name, idx) in [("water", &water), ("soil", &soil)] {
            check_close(
                &format!("{label} rho {name}"),
                &got.rho,
                &cpu.rho,
                idx,
                ids,
                1e-5,
            );
            check_close(
                &format!("{label} rho_kin {name}"),
                &got.rho_kin,
                &cpu.rho_kin,
                idx,
                ids,
                1e-5,
            );
            if name == "water" {
                // Tait: p = B ((rho/rho0)^7 - 1). A shader's pow is exp2(7 log2(x)), and the
                // Vulkan precision rules allow log2 an absolute error of 2^-21 on [0.5, 2]
                // and exp2 3 ulp: (pow + 1) may differ by 7 ln2 2^-21 + 3 2^-23 relative,
                // and the pressure by B times that, however small the pressure. Densities
                // may differ by an ulp (contracted multiply-adds): add dp/drho times that.
                let pow_rel = 7.0 * std::f32::consts::LN_2 * 2f32.powi(-21) + 3.0 * 2f32.powi(-23);
                let bound: Vec<f32> = (0..got.rho.len())
                    .map(|i| {
                        let r = cpu.rho[i] / p.rho0_w;
                        let pw = r.powf(p.tait_gamma);
                        let dpdrho = p.tait_gamma * p.tait_b / p.rho0_w * pw / r;
                        p.tait_b * pw * pow_rel + dpdrho * (got.rho[i] - cpu.rho[i]).abs()
                    })
                    .collect();
                check_abs(
                    &format!("{label} pressure {name}"),
                    &got.pressure,
                    &cpu.pressure,
                    idx,
                    ids,
                    &bound,
                );
            } else {
                check_close(
                    &format!("{label} pressure {name}"),
                    &got.pressure,
                    &cpu.pressure,
                    idx,
                    ids,
                    1e-5,
                );
            }
        }
        for k in 0..4 {
            check_close(
                &format!("{label} stress[{k}] soil"),
                &comp(&got.stress, k),
                &comp(&cpu.stress, k),
                &soil,
                ids,
                1e-5,
            );
        }
        check_bits(
            &format!("{label} stress water"),
            &got.stress,
            &cpu.stress,
            &water,
        );
        // The returned stress lies on or inside the cap (up to rounding).
        let worst = soil
            .iter()
            .map(|&i| {
                let cap = (p.mc_kc + p.mc_alpha3 * got.pressure[i]).max(0.0);
                sqrt_j2(got.stress[i]) - cap
            })
            .fold(f32::MIN, f32::max);
        let cap_scale = soil
            .iter()
            .map(|&i| (p.mc_kc + p.mc_alpha3 * got.pressure[i]).abs())
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 1e-5 * cap_scale,
            "{label}: stress outside the cap by {worst:e}"
        );
        let below = soil.iter().filter(|&&i| got.rho[i] < p.rho_apex_s).count();
        assert_eq!(below, 0, "{label}: soil density below rho_apex_s");
        // Walls, pile, held soil: copied bit for bit.
        check_bits(&format!("{label} pos fixed"), &got.pos, &st.pos, &fixed);
        check_bits(&format!("{label} vel fixed"), &got.vel, &st.vel, &fixed);
        check_bits(&format!("{label} rho fixed"), &got.rho, &st.rho, &fixed);
        check_bits(
            &format!("{label} rho_kin fixed"),
            &got.rho_kin,
            &st.rho_kin,
            &fixed,
        );
        check_bits(
            &format!("{label} pressure fixed"),
            &got.pressure,
            &st.pressure,
            &fixed,
        );
        check_bits(
            &format!("{label} stress fixed"),
            &got.stress,
            &st.stress,
            &fixed,
        );
    } else {
        // dt = 0: the clock is at its target and the state must not change at all.
        let all: Vec<usize> = (0..st.len()).collect();
        check_bits(&format!("{label} pos"), &got.pos, &st.pos, &all);
        check_bits(&format!("{label} vel"), &got.vel, &st.vel, &all);
        check_bits(&format!("{label} rho"), &got.rho, &st.rho, &all);
        check_bits(&format!("{label} rho_kin"), &got.rho_kin, &st.rho_kin, &all);
        check_bits(
            &format!("{label} pressure"),
            &got.pressure,
            &st.pressure,
            &all,
        );
        check_bits(&format!("{label} stress"), &got.stress, &st.stress, &all);
    }
    check_bits(
        &format!("{label} kind"),
        &got.kind,
        &st.kind,
        &(0..st.len()).collect::<Vec<_>>(),
    );
    // The start set: the leapfrog's half kick after KickDrift (`keep_half`), else untouched.
    let got_start = read_state(ctx, &mut rb, &start, st);
    let mut half = st.clone();
    if stage == Stage::KickDrift && dt > 0.0 {
        keep_half(&mut half, r, dt);
    }
    // The residuals: the predictor keeps none, the kick-drift the half kick's (with x^{n+1}'s),
    // the corrector and the kick y^{n+1}'s; the kinds that do not move keep theirs.
    let want = if stage == Stage::KickDrift {
        &half
    } else {
        &cpu // the CPU's predictor keeps the start's residuals
    };
    let all: Vec<usize> = (0..st.len()).collect();
    let keeps_all = dt == 0.0 || stage == Stage::Predictor;
    let fixed_or_all = if keeps_all { &all } else { &fixed };
    check_bits(
        &format!("{label} residual kept"),
        &got_res,
        &st.residual,
        fixed_or_all,
    );
    if dt > 0.0 {
        let xs = |v: &[Vec2], k: usize| -> Vec<f32> { v.iter().map(|x| x[k]).collect() };
        let fields = |s: &State, k: usize| match k {
            0 | 1 => xs(&s.pos, k),
            2 => s.rho.clone(),
            _ => s.rho_kin.clone(),
        };
        // The kick-drift's own out fields are predictions: its residuals go with the half
        // kick's fields (pos is the same x^{n+1} in both).
        let with = if stage == Stage::KickDrift {
            &got_start
        } else {
            &got
        };
        for k in 0..4 {
            let (g, c, s0) = (fields(with, k), fields(want, k), fields(st, k));
            check_compensated(
                &format!("{label} compensated {}", ["x", "y", "rho", "rho_kin"][k]),
                (&g, &comp(&got_res, k)),
                (&c, &comp(&want.residual, k)),
                (&s0, &comp(&st.residual, k)),
                &moving,
            );
        }
    }
    let all: Vec<usize> = (0..st.len()).collect();
    let changed = if stage == Stage::KickDrift && dt > 0.0 {
        &moving
    } else {
        &Vec::new()
    };
    let xs = |v: &[Vec2], k: usize| -> Vec<f32> { v.iter().map(|x| x[k]).collect() };
    for k in 0..2 {
        let (what_x, what_v) = (format!("{label} half pos"), format!("{label} half vel"));
        check_close(
            &what_x,
            &xs(&got_start.pos, k),
            &xs(&half.pos, k),
            changed,
            &st.id,
            1e-5,
        );
        check_close(
            &what_v,
            &xs(&got_start.vel, k),
            &xs(&half.vel, k),
            changed,
            &st.id,
            1e-5,
        );
    }
    check_close(
        &format!("{label} half rho"),
        &got_start.rho,
        &half.rho,
        changed,
        &st.id,
        1e-5,
    );
    for k in 0..4 {
        let (g, c) = (comp(&got_start.stress, k), comp(&half.stress, k));
        check_close(
            &format!("{label} half stress"),
            &g,
            &c,
            changed,
            &st.id,
            1e-5,
        );
    }
    let unchanged: Vec<usize> = all.into_iter().filter(|i| !changed.contains(i)).collect();
    check_bits(
        &format!("{label} start pos"),
        &got_start.pos,
        &st.pos,
        &unchanged,
    );
    check_bits(
        &format!("{label} start vel"),
        &got_start.vel,
        &st.vel,
        &unchanged,
    );
    check_bits(
        &format!("{label} start rho"),
        &got_start.rho,
        &st.rho,
        &unchanged,
    );
    check_bits(
        &format!("{label} start stress"),
        &got_start.stress,
        &st.stress,
        &unchanged,
    );
}

const ALL_STAGES: [Stage; 7] = [
    Stage::Predictor,
    Stage::Corrector,
    Stage::KickDrift,
    Stage::Kick,
    Stage::Drift,
    Stage::Update,
    Stage::StaggeredKick,
];

#[test]
fn integrate_matches_cpu() {
    let ctx = context();
    let (p, st0) = kodaka_state();
    // At rest, rates from gravity only: the initial state of a run.
    let mut r0 = Rates::new(st0.len());
    for i in 0..st0.len() {
        if st0.kind[i] <= KIND_SOIL {
            r0.acc[i] = Vec2::new(0.0, -p.gravity);
        }
    }
    let mut rest = st0.clone();
    for i in 0..rest.len() {
        if rest.kind[i] == KIND_WATER {
            rest.pressure[i] = tait_pressure(rest.rho[i], &p);
        }
    }
    for stage in ALL_STAGES {
        integrate_parity(
            &ctx,
            &p,
            &rest,
            &r0,
            2e-5,
            stage,
            &format!("rest {stage:?}"),
        );
    }
    let mut st = st0.clone();
    let r = disturb(&p, &mut st, 33);
    for dt in [1e-4f32, 3.7e-5] {
        for stage in ALL_STAGES {
            integrate_parity(
                &ctx,
                &p,
                &st,
                &r,
                dt,
                stage,
                &format!("disturbed {stage:?} {dt:e}"),
            );
        }
    }
    for stage in ALL_STAGES {
        integrate_parity(&ctx, &p, &st, &r, 0.0, stage, &format!("dt = 0 {stage:?}"));
    }
}

/// Increments a sixth of an ulp (dt drho = 1e-5 on rho = 1000-2000, dt v = 1e-9 on x =
/// 0.1-1 m) accumulate through the compensated sums on both backends and in both schemes:
/// after N steps field + residual has moved by N increments, and the field itself too
/// (without the residuals it would not move at all). A shader compiler that folded the
/// residual away (llvmpipe reassociates unfenced sums) fails here.
#[test]
fn compensated_sums_accumulate_increments_below_half_an_ulp() {
    for leapfrog in [false, true] {
        accumulate_below_half_an_ulp(leapfrog);
    }
}

fn accumulate_below_half_an_ulp(leapfrog: bool) {
    let ctx = context();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let s = sim::setup(&kodaka(0.01));
    let (p, mut st) = (s.params, s.state);
    let n = st.len();
    let (dt, steps) = (1e-4f32, 1000usize);
    let mut r = Rates::new(n);
    let moving: Vec<usize> = indices(&st, |k| k == KIND_WATER || k == KIND_SOIL);
    for &i in &moving {
        r.drho[i] = 0.1; // dt drho = 1e-5
        if st.kind[i] == KIND_SOIL {
            st.vel[i] = Vec2::new(1e-5, -1e-5); // dt v = 1e-9
            st.vel_adv[i] = st.vel[i];
        }
    }
    let inc_rho = (dt * 0.1) as f64;
    let inc_x = (1e-5f32 * dt) as f64;
    // GPU: the corrector ping-pongs between two sets; one residual buffer.
    let integ = Integrate::new(device, WG_PARTICLES);
    let sets = [
        GpuParticles::upload(device, &p, &st),
        GpuParticles::upload(device, &p, &st),
    ];
    let grates = upload_rates(&ctx, &r);
    let mut c = Clock::new(&p, phases(&st));
    c.dt = dt;
    let clock = c.buffer(device);
    let res = storage_init(device, "residual", &st.residual);
    // The stages of one step, each from set k into set 1 - k (gpu::solver's schedule).
    let stages: &[Stage] = if leapfrog {
        &[Stage::KickDrift, Stage::Kick]
    } else {
        &[Stage::Corrector]
    };
    let bg: Vec<Vec<wgpu::BindGroup>> = (0..2)
        .map(|k| {
            let b = |s| integ.bind(device, s, &clock, &sets[k], &grates, &sets[1 - k], &res);
            stages.iter().map(|&s| b(s)).collect()
        })
        .collect();
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut cp = enc.begin_compute_pass(&Default::default());
        for k in 0..steps {
            for g in &bg[k % 2] {
                integ.encode(&mut cp, g, n as u32);
            }
        }
    }
    queue.submit([enc.finish()]);
    let mut rb = Readback::new(device, 16);
    let got = read_state(&ctx, &mut rb, &sets[steps % 2], &st);
    let got_res = read_residual(&ctx, &mut rb, &res, n);
    // CPU.
    let (mut a, mut b) = (st.clone(), st.clone());
    for _ in 0..steps {
        if leapfrog {
            integrate(&a, &r, dt, Stage::KickDrift, &p, &mut b);
            keep_half(&mut a, &r, dt);
            integrate(&a, &r, dt, Stage::Kick, &p, &mut b);
        } else {
            integrate(&a, &r, dt, Stage::Corrector, &p, &mut b);
        }
        std::mem::swap(&mut a, &mut b);
    }
    for (name, fin, lo) in [("GPU", &got, &got_res), ("CPU", &a, &a.residual)] {
        let mut worst = 0.0f64;
        for &i in &moving {
            let drho = fin.rho[i] as f64 + lo[i][2] as f64 - st.rho[i] as f64;
            worst = worst.max((drho / (steps as f64 * inc_rho) - 1.0).abs());
            assert!(
                fin.rho[i] > st.rho[i],
                "{name}: particle {i}: rho did not move ({})",
                fin.rho[i]
            );
            if st.kind[i] == KIND_SOIL {
                let dx = fin.pos[i].x as f64 + lo[i][0] as f64 - st.pos[i].x as f64;
                let dy = fin.pos[i].y as f64 + lo[i][1] as f64 - st.pos[i].y as f64;
                worst = worst.max((dx / (steps as f64 * inc_x) - 1.0).abs());
                worst = worst.max((-dy / (steps as f64 * inc_x) - 1.0).abs());
            }
        }
        eprintln!(
            "{name} (leapfrog {leapfrog}): {} particles, worst relative error {worst:.2e}",
            moving.len()
        );
        assert!(
            worst < 1e-3,
            "{name}: the compensated sums lost {worst:e} of the increments"
        );
    }
}

// ---------------------------------------------------------------- time step

/// One TimeStep on the GPU from t = 0 towards a far target; dt vs `time_step`.
/// `dominant`: which limit must set dt ("cfl", "force" or "const").
fn dt_parity(ctx: &GpuContext, p: &Params, st: &State, r: &Rates, dominant: &str, label: &str) {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let ts = TimeStep::new(device, WG_PARTICLES);
    let gst = GpuParticles::upload(device, p, st);
    let grates = upload_rates(ctx, r);
    let ph = phases(st);
    let mut c = Clock::new(p, ph);
    c.set_target(10.0);
    let clock = c.buffer(device);
    let bg = ts.bind(device, &gst, &grates, &clock);
    let run = |full: bool| {
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut cp = enc.begin_compute_pass(&Default::default());
            if full {
                ts.encode(&mut cp, &bg, st.len() as u32);
            } else {
                ts.encode_reduction(&mut cp, &bg, st.len() as u32);
            }
        }
        queue.submit([enc.finish()]);
    };
    // The reduction alone (from the maxima's zeroed start), then the whole time step, which
    // must leave the maxima zero for the next step's reduction (there is no clear).
    let mut rb = Readback::new(device, 16);
    run(false);
    let maxima: Vec<f32> = rb.read(device, queue, &ts.maxima, 2);
    run(true);
    let got = Clock::read(device, queue, &mut rb, &clock);
    let left: Vec<u32> = rb.read(device, queue, &ts.maxima, 2);
    assert_eq!(left, [0, 0], "{label}: time_step left the maxima");
    let want = time_step(st, r, p, ph);
    let (vmax, amax) = max_speed_accel(st, r);
    let rel = ((got.dt - want) / want).abs();
    eprintln!(
        "{label}: vmax {:e} (CPU {vmax:e}), amax {:e} (CPU {amax:e}), dt GPU {:e} CPU {want:e}, \
         rel {rel:.1e}",
        maxima[0], maxima[1], got.dt
    );
    let rv = if vmax > 0.0 {
        (maxima[0] - vmax).abs() / vmax
    } else {
        maxima[0]
    };
    let ra = if amax > 0.0 {
        (maxima[1] - amax).abs() / amax
    } else {
        maxima[1]
    };
    assert!(
        rv <= 1e-6 && ra <= 1e-6,
        "{label}: maxima GPU {maxima:?} CPU ({vmax}, {amax})"
    );
    assert!(want.is_finite() && want > 0.0);
    let c_max = seepsph::gpu::timestep::c_max_of(p, ph);
    let limit = match dominant {
        "cfl" => p.cfl * p.h / (c_max + vmax),
        "force" => 0.25 * (p.h / amax).sqrt(),
        "const" => constant_limit(p, ph),
        _ => unreachable!(),
    };
    eprintln!(
        "{label}: dt_const {:e}, {dominant} limit {limit:e}",
        got.dt_const
    );
    assert_eq!(want, limit, "{label}: the {dominant} limit does not set dt");
    assert!(
        rel <= 1e-6,
        "{label}: dt GPU {:e} CPU {want:e}, rel {rel:e}",
        got.dt
    );
    // The first step from t = 0: t = dt exactly, statistics of one step.
    assert_eq!(
        (got.t_hi, got.t_lo),
        (got.dt, 0.0),
        "{label}: clock {got:?}"
    );
    assert_eq!(got.steps, 1);
    assert_eq!((got.dt_min, got.dt_max), (got.dt, got.dt));
    assert_eq!((got.target_hi, got.target_lo), (10.0, 0.0));
}

#[test]
fn dt_matches_cpu_time_step() {
    let ctx = context();
    let (p, st0) = kodaka_state();
    // At rest, no acceleration: CFL with c_max only (amax = 0, no force limit).
    let r0 = Rates::new(st0.len());
    dt_parity(&ctx, &p, &st0, &r0, "cfl", "rest, a = 0");
    let mut st = st0.clone();
    let r = disturb(&p, &mut st, 44);
    dt_parity(&ctx, &p, &st, &r, "cfl", "disturbed");
    // The force limit dominates.
    let mut rf = r.clone();
    for i in (0..st.len()).step_by(97) {
        if st.kind[i] <= KIND_SOIL {
            rf.acc[i] = Vec2::new(3e7, -4e7);
        }
    }
    dt_parity(&ctx, &p, &st, &rf, "force", "huge accelerations");
    // The speeds dominate the CFL limit.
    let mut sv = st.clone();
    for i in (0..sv.len()).step_by(101) {
        sv.vel[i] = Vec2::new(-2e4, 1e4);
    }
    dt_parity(&ctx, &p, &sv, &r, "cfl", "huge velocities");
    // The viscous limit (dt_const) dominates.
    let mut pv = p;
    pv.mu_w = 1000.0;
    dt_parity(&ctx, &pv, &st, &r, "const", "viscous limit");
    // A zero-velocity field with accelerations.
    let mut sz = st.clone();
    sz.vel.iter_mut().for_each(|v| *v = Vec2::ZERO);
    dt_parity(&ctx, &p, &sz, &r, "cfl", "zero velocity");
    // Water only (no soil, nothing porous): c_max = c_w, no drag limit.
    let mut sw = st.clone();
    for k in sw.kind.iter_mut() {
        if *k == KIND_SOIL {
            *k = KIND_WATER;
        } else if *k == KIND_GRID {
            *k = seepsph::physics::KIND_WALL;
        }
    }
    dt_parity(&ctx, &p, &sw, &r, "cfl", "water only");
}

/// The landing rule in f64, as CpuSolver::step applies it: `steps` steps of `dt_limit`
/// from `t0` towards `target`; returns (t, steps with dt > 0, dt_min, dt_max, last dt).
fn reference_clock(t0: f64, target: f64, dt_limit: f32, steps: u64) -> (f64, u32, f32, f32, f32) {
    let (mut t, mut n, mut lo, mut hi, mut last) = (t0, 0u32, f32::MAX, 0.0f32, 0.0f32);
    for _ in 0..steps {
        let rem = (target - t) as f32;
        if rem <= 0.0 {
            last = 0.0;
            continue;
        }
        let dt = if rem < dt_limit { rem } else { dt_limit };
        t = if rem < dt_limit {
            target
        } else {
            t + dt as f64
        };
        n += 1;
        lo = lo.min(dt);
        hi = hi.max(dt);
        last = dt;
    }
    (t, n, lo, hi, last)
}

struct ClockRig {
    ts: TimeStep,
    gst: GpuParticles,
    _grates: GpuRates,
    clock: wgpu::Buffer,
    bg: wgpu::BindGroup,
    rb: Readback,
}

impl ClockRig {
    /// 256 water particles at rest: the dt is dt_const (c_max set to 0).
    fn new(ctx: &GpuContext, t0: f64, target: f64, dt_const: f32) -> ClockRig {
        let device = &ctx.device;
        let p0 = sim::setup(&kodaka(0.02)).params;
        let mut st = State::default();
        for k in 0..256 {
            st.push(
                Vec2::new(0.01 * k as f32, 0.1),
                KIND_WATER,
                p0.rho0_w,
                [0.0; 4],
            );
        }
        let mut p = p0;
        p.n_particles = st.len() as u32;
        let ts = TimeStep::new(device, 64);
        let gst = GpuParticles::upload(device, &p, &st);
        let grates = GpuRates::new(device, st.len() as u32);
        let mut c = Clock::new(&p, phases(&st));
        c.set_time(t0);
        c.set_target(target);
        c.dt_const = dt_const;
        c.c_max = 0.0;
        let clock = c.buffer(device);
        let bg = ts.bind(device, &gst, &grates, &clock);
        ClockRig {
            ts,
            gst,
            _grates: grates,
            clock,
            bg,
            rb: Readback::new(device, 16),
        }
    }

    fn steps(&mut self, ctx: &GpuContext, n: u64) -> Clock {
        let mut left = n;
        while left > 0 {
            let batch = left.min(2000);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut cp = enc.begin_compute_pass(&Default::default());
                for _ in 0..batch {
                    self.ts.encode(&mut cp, &self.bg, self.gst.n);
                }
            }
            ctx.queue.submit([enc.finish()]);
            left -= batch;
        }
        Clock::read(&ctx.device, &ctx.queue, &mut self.rb, &self.clock)
    }
}

#[test]
fn clock_lands_on_target_and_stops() {
    let ctx = context();
    let d = 1e-4f32;
    let mut rig = ClockRig::new(&ctx, 0.0, 1.0, d);
    let t = Instant::now();
    let c = rig.steps(&ctx, 5000);
    eprintln!(
        "5000 steps: {:.1} ms, clock {c:?}",
        t.elapsed().as_secs_f64() * 1e3
    );
    // Sums of f32 steps are exact in a double-single here (38 significant bits).
    assert_eq!(c.time(), 5000.0 * d as f64, "{c:?}");
    assert_eq!((c.steps, c.dt, c.dt_min, c.dt_max), (5000, d, d, d));
    // 10^4 steps of f32(1e-4) stop 2.5e-8 short of 1.0: step 10001 is shortened to land on
    // the target exactly, then dt = 0 and nothing changes.
    let c = rig.steps(&ctx, 5001);
    let (t_ref, n_ref, lo_ref, hi_ref, last_ref) = reference_clock(0.0, 1.0, d, 10_001);
    eprintln!("landing step: GPU {c:?}; reference t {t_ref} steps {n_ref} dt {last_ref:e}");
    assert_eq!((c.t_hi, c.t_lo), (1.0, 0.0), "not on the target: {c:?}");
    assert_eq!(c.time(), t_ref);
    assert_eq!(c.steps, n_ref);
    assert_eq!(c.steps, 10_001);
    assert_eq!(c.dt_max, hi_ref);
    let rel = ((c.dt - last_ref) / last_ref).abs();
    assert!(
        rel <= 1e-6 && c.dt < d,
        "sliver dt GPU {:e} ref {last_ref:e}",
        c.dt
    );
    // The shortened step is the smallest landing step, not dt_min (the solver's own choice).
    assert_eq!(c.dt_min_landing, c.dt);
    assert_eq!(c.dt_min, d);
    assert!((lo_ref - c.dt_min_landing).abs() <= 1e-6 * lo_ref);
    let after = rig.steps(&ctx, 3);
    assert_eq!(after.dt, 0.0, "{after:?}");
    assert_eq!((after.t_hi, after.t_lo, after.steps), (1.0, 0.0, 10_001));
    assert_eq!(
        (after.dt_min, after.dt_min_landing),
        (c.dt_min, c.dt_min_landing)
    );

    // A new target (what the host writes between output frames): the clock moves on.
    Clock::write_target(&ctx.queue, &rig.clock, 1.00035);
    let c = rig.steps(&ctx, 10);
    let (t_ref, n_ref, ..) = reference_clock(1.0, 1.00035, d, 10);
    assert_eq!(c.steps, 10_001 + n_ref, "{c:?}");
    assert!(
        (c.target() - 1.00035).abs() <= 1e-15 && c.target_lo != 0.0,
        "{c:?}"
    );
    assert!(
        (c.time() - t_ref).abs() <= 1e-15,
        "t {} ref {t_ref}",
        c.time()
    );
    assert_eq!((c.t_hi, c.t_lo), (c.target_hi, c.target_lo));
    assert_eq!(c.dt, 0.0);
}

#[test]
fn clock_keeps_double_single_precision() {
    let ctx = context();
    // At t = 100 an f32 clock cannot advance by 1e-6 (ulp(100) = 7.6e-6).
    assert_eq!(100.0f32 + 1e-6f32, 100.0f32);
    let d = 1e-6f32;
    let mut rig = ClockRig::new(&ctx, 100.0, 200.0, d);
    let n = 10_000u64;
    let c = rig.steps(&ctx, n);
    let want = 100.0 + n as f64 * d as f64;
    let err = (c.time() - want).abs();
    eprintln!(
        "t = 100 + 10^4 x 1e-6: GPU {:.15} want {want:.15}, error {err:e}",
        c.time()
    );
    assert!(err <= 1e-9, "double-single clock off by {err:e}: {c:?}");
    assert_eq!(c.steps, n as u32);

    // 10^6 additions of f32(1e-6) from 0 in one invocation, with the same ds_add_f32 that
    // time_step uses: the double-single sum is exact (44 bits), an f32 sum is off by ~1e-2.
    let src = seepsph::gpu::shader::compose(
        r#"
// Inputs as u32 bits (a count stored as f32 bits would be a denormal). Each dispatch adds
// io[3] steps to the sum in io[0..2] (llvmpipe caps an invocation at 65535 loop iterations
// in all: gallivm's loop limiter).
@group(0) @binding(0) var<storage, read_write> io: array<u32>;
@compute @workgroup_size(1)
fn main() {
    let zero = io[10];
    var t = vec2<f32>(bitcast<f32>(io[0]), bitcast<f32>(io[1]));
    var naive = bitcast<f32>(io[6]);
    let dt = bitcast<f32>(io[2]);
    let n = io[3];
    for (var k = 0u; k < n; k = k + 1u) {
        t = ds_add_f32(t, dt, zero);
        naive = naive + dt;
    }
    io[0] = bitcast<u32>(t.x);
    io[1] = bitcast<u32>(t.y);
    io[6] = bitcast<u32>(naive);
    io[7] = bitcast<u32>(ds_sub_to_f32(vec2<f32>(bitcast<f32>(io[8]), bitcast<f32>(io[9])), t, zero));
}
"#,
        1,
    );
    let device = &ctx.device;
    let module = seepsph::gpu::util::shader_module(device, "ds loop", src);
    let (layout, pipeline) = seepsph::gpu::util::compute_pipeline(
        device,
        &module,
        "main",
        &[seepsph::gpu::util::storage_entry(0, false)],
    );
    let n = 1_000_000u32;
    let per_dispatch = 50_000u32;
    let io_in: [u32; 11] = [
        0,
        0,
        d.to_bits(),
        per_dispatch,
        0,
        0,
        0,
        0,
        1f32.to_bits(),
        0,
        0,
    ];
    let io = storage_init(device, "io", &io_in);
    let bg = seepsph::gpu::util::bind_group(device, "io", &layout, &[(0, &io)]);
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut cp = enc.begin_compute_pass(&Default::default());
        cp.set_pipeline(&pipeline);
        cp.set_bind_group(0, &bg, &[]);
        for _ in 0..n / per_dispatch {
            cp.dispatch_workgroups(1, 1, 1);
        }
    }
    let t = Instant::now();
    ctx.queue.submit([enc.finish()]);
    let bits: Vec<u32> = rig.rb.read(device, &ctx.queue, &io, 11);
    let got: Vec<f32> = bits.iter().map(|&b| f32::from_bits(b)).collect();
    let sum = got[0] as f64 + got[1] as f64;
    let exact = n as f64 * d as f64;
    eprintln!(
        "10^6 x f32(1e-6): {:.1} ms; double-single {sum:.17} exact {exact:.17} (|1 - exact| =          {:.2e}); f32 sum {} ; 1 - t = {:e}",
        t.elapsed().as_secs_f64() * 1e3,
        1.0 - exact,
        got[6],
        got[7]
    );
    assert_eq!(sum, exact, "double-single sum of 10^6 steps");
    assert!((sum - 1.0).abs() < 3e-9);
    assert!(
        (got[6] as f64 - exact).abs() > 1e-4,
        "the f32 sum should drift"
    );
    let rem = 1.0 - exact;
    assert!(
        ((got[7] as f64 - rem) / rem).abs() <= 1e-6,
        "remaining {} vs {rem}",
        got[7]
    );
}

#[test]
fn integrate_reads_the_dt_that_choose_dt_wrote() {
    // TimeStep then both stages in one compute pass, as the step schedule will run them:
    // the integrate pass takes dt from the clock that time_step just wrote.
    let ctx = context();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let (p, mut st) = kodaka_state();
    let r = disturb(&p, &mut st, 55);
    let ph = phases(&st);
    let ts = TimeStep::new(device, WG_PARTICLES);
    let integ = Integrate::new(device, WG_PARTICLES);
    let start = GpuParticles::upload(device, &p, &st);
    let half = GpuParticles::upload(device, &p, &st);
    let end = GpuParticles::upload(device, &p, &st);
    let grates = upload_rates(&ctx, &r);
    let mut c = Clock::new(&p, ph);
    c.set_target(1.0);
    let clock = c.buffer(device);
    let bg_ts = ts.bind(device, &start, &grates, &clock);
    let res = storage_init(device, "residual", &st.residual);
    let bg_pred = integ.bind(
        device,
        Stage::Predictor,
        &clock,
        &start,
        &grates,
        &half,
        &res,
    );
    let bg_corr = integ.bind(
        device,
        Stage::Corrector,
        &clock,
        &start,
        &grates,
        &end,
        &res,
    );
    let n = st.len() as u32;
    let run = || {
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut cp = enc.begin_compute_pass(&Default::default());
            ts.encode(&mut cp, &bg_ts, n);
            integ.encode(&mut cp, &bg_pred, n);
            integ.encode(&mut cp, &bg_corr, n);
        }
        queue.submit([enc.finish()]);
    };
    run();
    let mut rb = Readback::new(device, 16);
    let got_c = Clock::read(device, queue, &mut rb, &clock);
    let dt = time_step(&st, &r, &p, ph);
    assert_eq!(got_c.dt, dt, "{got_c:?}");
    let got_half = read_state(&ctx, &mut rb, &half, &st);
    let got_end = read_state(&ctx, &mut rb, &end, &st);
    let mut cpu_half = st.clone();
    integrate(&st, &r, dt, Stage::Predictor, &p, &mut cpu_half);
    let mut cpu_end = st.clone();
    integrate(&st, &r, dt, Stage::Corrector, &p, &mut cpu_end);
    let moving = indices(&st, |k| k <= KIND_SOIL);
    for (name, g, c) in [("half", &got_half, &cpu_half), ("end", &got_end, &cpu_end)] {
        for k in 0..2 {
            let xs = |v: &[Vec2]| -> Vec<f32> { v.iter().map(|x| x[k]).collect() };
            check_close(
                &format!("chain {name} pos[{k}]"),
                &xs(&g.pos),
                &xs(&c.pos),
                &moving,
                &st.id,
                1e-5,
            );
            check_close(
                &format!("chain {name} vel[{k}]"),
                &xs(&g.vel),
                &xs(&c.vel),
                &moving,
                &st.id,
                1e-5,
            );
        }
    }
    // At the target: dt = 0, and the stages copy y^n unchanged.
    Clock::write_target(queue, &clock, got_c.time());
    run();
    let c2 = Clock::read(device, queue, &mut rb, &clock);
    assert_eq!(
        (c2.dt, c2.steps, c2.t_hi, c2.t_lo),
        (0.0, 1, got_c.t_hi, got_c.t_lo)
    );
    let all: Vec<usize> = (0..st.len()).collect();
    let e = read_state(&ctx, &mut rb, &end, &st);
    check_bits("at target pos", &e.pos, &st.pos, &all);
    check_bits("at target vel", &e.vel, &st.vel, &all);
    check_bits("at target rho", &e.rho, &st.rho, &all);
    check_bits("at target stress", &e.stress, &st.stress, &all);
    check_bits("at target pressure", &e.pressure, &st.pressure, &all);
}
