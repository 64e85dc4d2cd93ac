//! The GPU momentum pass (grid -> density -> momentum on the GPU) against the CPU reference
//! `CpuSolver::compute_rates` on the same state: acc per particle within 1e-5 of the field's
//! scale (max |acc| over the particles), worst index reported. Needs a wgpu adapter: without
//! one every test fails with a message naming mesa-vulkan-drivers.
//! Backend: WGPU_BACKEND=vulkan (lavapipe) or gl (llvmpipe).

use glam::Vec2;
use seepsph::case::{self, CaseFile};
use seepsph::cpu::{momentum::momentum, CpuSolver, Rates};
use seepsph::gpu::buffers::{GpuParticles, GpuRates};
use seepsph::gpu::density::DensityStrainRate;
use seepsph::gpu::grid::{GpuGrid, GridPasses};
use seepsph::gpu::momentum::{Momentum, STORAGE_BINDINGS};
use seepsph::gpu::pore_transport::PoreTransport;
use seepsph::gpu::shader::WG_PARTICLES;
use seepsph::gpu::util::Readback;
use seepsph::gpu::GpuContext;
use seepsph::physics::{
    hooke_pressure, is_boundary, is_mobile, is_porous, is_soil_phase, is_soil_wall,
    mohr_coulomb_return, tait_pressure, Params, KIND_GRID, KIND_NAMES, KIND_SEDIMENT, KIND_SOIL,
    KIND_WATER,
};
use seepsph::sim;
use seepsph::solver::grid::Grid;
use seepsph::state::State;
use std::path::Path;
mod common;
use common::{kodaka, Lcg};
use std::time::Instant;

fn context() -> GpuContext {
    common::gpu_context(1 << 22, 1 << 20)
}

fn load(name: &str, dx: f64) -> CaseFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name);
    let mut c = case::load(&path).unwrap_or_else(|e| panic!("{name} parses: {e}"));
    c.resolution.dx = dx;
    c
}

fn counts(st: &State) -> Vec<(&'static str, usize)> {
    KIND_NAMES.iter().copied().zip(st.counts()).collect()
}

/// Worst |gpu - cpu| (vector norm) relative to the field's scale (max |acc_cpu|); fails above
/// 1e-5. Also reports how many particles are bit-identical.
fn check_acc(what: &str, gpu: &[Vec2], cpu: &[Vec2], st: &State) {
    assert_eq!(gpu.len(), cpu.len());
    let scale = cpu.iter().fold(0.0f32, |m, v| m.max(v.length()));
    let (mut worst, mut wi) = (0.0f32, 0usize);
    let mut same = 0usize;
    let mut bad_kind = [0usize; 5];
    for i in 0..cpu.len() {
        let e = (gpu[i] - cpu[i]).length();
        // NaN counts as worst.
        if e.is_nan() || e > worst {
            worst = e;
            wi = i;
        }
        if gpu[i].x.to_bits() == cpu[i].x.to_bits() && gpu[i].y.to_bits() == cpu[i].y.to_bits() {
            same += 1;
        } else {
            bad_kind[st.kind[i] as usize] += 1;
        }
    }
    let rel = if scale > 0.0 { worst / scale } else { worst };
    eprintln!(
        "{what}: scale {scale:.4e}, worst rel {rel:.2e} at index {wi} (id {}, {}); \
         bit-identical {same} of {} {bad_kind:?}",
        st.id[wi],
        KIND_NAMES[st.kind[wi] as usize],
        cpu.len()
    );
    assert!(
        rel <= 1e-5,
        "{what}: worst index {wi} (id {}, {}): GPU {:?} CPU {:?}, |diff| {worst:e} = {rel:.2e} \
         of scale {scale:e}",
        st.id[wi],
        KIND_NAMES[st.kind[wi] as usize],
        gpu[wi],
        cpu[wi]
    );
}

/// acc of `st` on the GPU (grid, density, momentum in one submission) and on the CPU
/// (`compute_rates`); compare, print warm timings per call. Returns the CPU acc.
fn momentum_parity(ctx: &GpuContext, p: &Params, st: &State, label: &str) -> Vec<Vec2> {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let n = st.len() as u32;
    let mut p = *p;
    p.n_particles = n;
    eprintln!(
        "{label}: {} particles {:?}; storage buffers per stage: {} allowed, {STORAGE_BINDINGS} bound",
        st.len(),
        counts(st),
        ctx.limits.max_storage_buffers_per_shader_stage
    );
    assert!(
        ctx.limits.max_storage_buffers_per_shader_stage >= STORAGE_BINDINGS,
        "the momentum pass binds {STORAGE_BINDINGS} storage buffers, the device allows {}",
        ctx.limits.max_storage_buffers_per_shader_stage
    );
    let passes = GridPasses::new(device);
    let transport = PoreTransport::new(device, WG_PARTICLES);
    let density = DensityStrainRate::new(device, WG_PARTICLES);
    let mom = Momentum::new(device, WG_PARTICLES);
    let gst = GpuParticles::upload(device, &p, st);
    let grid = GpuGrid::new(device, &passes, &p, &gst.params, &gst.pos, &gst.kind);
    let rates = GpuRates::new(device, n);
    let tbg = transport.bind(device, &gst, &grid, &rates, None);
    let dbg = density.bind(device, &gst, &grid, &rates, None);
    let mbg = mom.bind(device, &gst, &grid, &rates, None, None);
    let all = |with_density: bool, with_momentum: bool| {
        let mut enc = device.create_command_encoder(&Default::default());
        grid.encode(&passes, &mut enc);
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            if with_density {
                transport.encode(&mut pass, &tbg, n);
                density.encode(&mut pass, &dbg, n);
            }
            if with_momentum {
                mom.encode(&mut pass, &mbg, n);
            }
        }
        enc.finish()
    };
    let t = Instant::now();
    queue.submit([all(true, true)]);
    let mut rb = Readback::new(device, 16);
    let acc: Vec<Vec2> = rb.read(device, queue, &rates.acc, n as usize);
    let seep = rates.read_drho_seep(device, queue, &mut rb).1;
    let first_ms = t.elapsed().as_secs_f64() * 1e3;

    // Warm timings per call: grid + density, grid + density + momentum, momentum alone.
    let reps = 10;
    let time = |f: &dyn Fn() -> wgpu::CommandBuffer| {
        queue.submit([f()]);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("poll");
        let t = Instant::now();
        for _ in 0..reps {
            queue.submit([f()]);
        }
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("poll");
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    };
    let gd_ms = time(&|| all(true, false));
    let gdm_ms = time(&|| all(true, true));
    let m_ms = time(&|| {
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            mom.encode(&mut pass, &mbg, n);
        }
        enc.finish()
    });
    // The timing runs recomputed the same values: read again, must be unchanged.
    let again: Vec<Vec2> = rb.read(device, queue, &rates.acc, n as usize);
    assert!(
        acc.iter()
            .zip(&again)
            .all(|(a, b)| a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits()),
        "{label}: acc differs between two identical GPU runs"
    );

    let mut g = Grid::default();
    let mut cpu = Rates::new(st.len());
    // The CPU's transport pass writes the water's u into its copy.
    let st = &mut st.clone();
    let t = Instant::now();
    CpuSolver::compute_rates(st, &mut g, &p, &mut cpu);
    let cpu_rates_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    for _ in 0..reps {
        momentum(st, &st.vel, &g, &p, &mut cpu);
    }
    let cpu_m_ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
    eprintln!(
        "{label}: GPU first grid + density + momentum + read {first_ms:.1} ms; warm, per call: \
         grid + density {gd_ms:.2} ms, grid + density + momentum {gdm_ms:.2} ms, momentum alone \
         {m_ms:.2} ms; CPU compute_rates {cpu_rates_ms:.1} ms, momentum {cpu_m_ms:.2} ms \
         ({} threads)",
        rayon::current_num_threads()
    );
    for (i, a) in cpu.acc.iter().enumerate() {
        if !is_mobile(st.kind[i]) {
            assert_eq!(*a, Vec2::ZERO, "CPU acc of fixed particle {i}");
            assert_eq!(acc[i], Vec2::ZERO, "{label}: GPU acc of fixed particle {i}");
        }
    }
    check_acc(&format!("{label} acc"), &acc, &cpu.acc, st);
    check_seep(label, &seep, &cpu.seep, st);
    cpu.acc
}

/// The upward local hydraulic gradient of the erosion law: zero off the soil phase on both,
/// and within 1e-5 of the field's scale (max |i_up| on the CPU) elsewhere.
fn check_seep(label: &str, gpu: &[f32], cpu: &[f32], st: &State) {
    let scale = cpu.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    let (mut worst, mut wi) = (0.0f32, 0usize);
    for i in 0..cpu.len() {
        if !is_soil_phase(st.kind[i]) {
            assert_eq!(
                cpu[i], 0.0,
                "{label}: CPU seep of {} particle {i}",
                KIND_NAMES[st.kind[i] as usize]
            );
            assert_eq!(
                gpu[i], 0.0,
                "{label}: GPU seep of {} particle {i}",
                KIND_NAMES[st.kind[i] as usize]
            );
        }
        let d = (gpu[i] - cpu[i]).abs();
        if d > worst || d.is_nan() {
            worst = if d.is_nan() { f32::INFINITY } else { d };
            wi = i;
        }
    }
    eprintln!("{label} seep: scale {scale:.4e}, worst {worst:.3e} at {wi}");
    assert!(
        worst <= 1e-5 * scale,
        "{label} seep: particle {wi} ({}) gpu {} vs cpu {}: |diff| {worst:.4e} > 1e-5 of the \
         scale {scale:.4e}",
        KIND_NAMES[st.kind[wi] as usize],
        gpu[wi],
        cpu[wi]
    );
}

/// Disturb a state: random velocities (~0.1 m/s) of the moving particles, densities off
/// their rest value, pressures from the EOS, random deviatoric soil stresses beyond the cap
/// returned onto the Mohr-Coulomb cone (some left inside), positions jittered, coincident
/// water/soil and same-phase pairs, some water pushed against the walls.
fn disturb(p: &Params, st: &mut State, seed: u64, move_it: bool) {
    let mut r = Lcg(seed);
    let n = st.len();
    let mut capped = 0usize;
    for i in 0..n {
        let k = st.kind[i];
        if is_mobile(k) {
            if move_it {
                st.vel[i] = Vec2::new(r.sym(), r.sym()) * 0.1;
            }
            st.pos[i] += Vec2::new(r.sym(), r.sym()) * (0.2 * p.dx);
            st.rho[i] *= 1.0 + 0.01 * r.sym();
        }
        if is_porous(k) {
            // Loosened up to 20 % past the density: each soil particle a porosity of its own.
            st.rho_kin[i] = st.rho[i] * (1.0 - 0.2 * r.next());
        }
        st.pressure[i] = if is_porous(k) {
            hooke_pressure(st.rho[i], p)
        } else {
            tait_pressure(st.rho[i], p)
        };
        if k == KIND_SOIL || k == KIND_GRID {
            // Deviatoric: sxx + syy + szz = 0, magnitude up to twice the cap at this P.
            let cap = (p.mc_kc + p.mc_alpha3 * st.pressure[i]).max(0.0) + 10.0;
            let (a, b) = (r.sym() * cap, r.sym() * cap);
            let s = [a, b, r.sym() * cap, -(a + b)];
            st.stress[i] = mohr_coulomb_return(s, st.pressure[i], p);
            if st.stress[i] != s {
                capped += 1;
            }
        }
    }
    let water: Vec<usize> = (0..n).filter(|&i| st.kind[i] == KIND_WATER).collect();
    let soil: Vec<usize> = (0..n).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    // Coincident water/soil pairs (r = 0: zero gradient, full drag weight).
    for (k, &i) in soil.iter().enumerate().step_by(53) {
        let w = water[(k * 7919) % water.len()];
        st.pos[i] = st.pos[w];
    }
    // Coincident same-phase pairs.
    for i in (0..n).step_by(997).skip(1) {
        if st.kind[i] == st.kind[i - 1] {
            st.pos[i] = st.pos[i - 1];
        }
    }
    assert!(capped > 0, "no soil stress was capped");
    // Water (and soil) right next to a wall particle: within a quarter dx of it.
    let walls: Vec<usize> = (0..n).filter(|&i| st.kind[i] >= 2).collect();
    for (k, &i) in water.iter().chain(&soil).enumerate().step_by(211) {
        let w = walls[(k * 104729) % walls.len()];
        st.pos[i] = st.pos[w] + Vec2::new(r.sym(), r.sym()) * (0.25 * p.dx);
    }
}

/// The branches of cpu::momentum a state exercises, counted pair by pair on the CPU.
const BRANCHES: [&str; 11] = [
    "water-water approaching (artificial viscosity)",
    "water-water receding",
    "water-boundary, mirrored pressure > 0",
    "water-boundary, mirrored pressure clamped at 0",
    "water-porous drag",
    "soil-soil approaching",
    "soil-wall, mirrored stress clipped (compression only)",
    "soil-wall, mirrored stress kept",
    "soil-water pore pressure and drag",
    "soil-boundary pore pressure",
    "coincident water-soil pair",
];

fn branches(p: &Params, st: &State) -> [usize; 11] {
    let mut g = Grid::default();
    g.build(&st.pos, &st.kind, p);
    let mut c = [0usize; 11];
    for i in 0..st.len() {
        let ki = st.kind[i];
        if ki != KIND_WATER && ki != KIND_SOIL {
            continue;
        }
        let (vi, rho_i, p_i, s_i) = (st.vel[i], st.rho[i], st.pressure[i], st.stress[i]);
        g.for_each_neighbour(st.pos[i], &st.pos, p, |j, d, r2| {
            let kj = st.kind[j];
            let vr = (vi - st.vel[j]).dot(d);
            if ki == KIND_WATER {
                if kj == KIND_WATER && j != i {
                    c[if vr < 0.0 { 0 } else { 1 }] += 1;
                } else if is_boundary(kj) {
                    c[if p_i + rho_i * p.gravity * d.y > 0.0 {
                        2
                    } else {
                        3
                    }] += 1;
                } else if is_porous(kj) {
                    c[4] += 1;
                    if r2 == 0.0 {
                        c[10] += 1;
                    }
                }
            } else {
                if kj == KIND_SOIL && j != i && vr < 0.0 {
                    c[5] += 1;
                } else if is_soil_wall(kj) {
                    let wall = -p.p_apex;
                    let sy = s_i[1] - p_i - p.soil_weight * d.y;
                    c[if s_i[0] - p_i > wall || sy > wall {
                        6
                    } else {
                        7
                    }] += 1;
                }
                if kj == KIND_WATER {
                    c[8] += 1;
                } else if is_boundary(kj) {
                    c[9] += 1;
                }
            }
        });
    }
    c
}

fn assert_all_branches(p: &Params, st: &State, label: &str) {
    let c = branches(p, st);
    eprintln!(
        "{label}: pairs per branch {:?}",
        BRANCHES.iter().zip(c).collect::<Vec<_>>()
    );
    for (name, n) in BRANCHES.iter().zip(c) {
        assert!(n > 0, "{label}: no pair exercises {name}");
    }
}

#[test]
fn momentum_matches_cpu_on_kodaka() {
    let ctx = context();
    let s = sim::setup(&kodaka(0.005));
    let p = s.params;
    assert!(s.state.len() >= 10_000, "{} particles", s.state.len());
    // At rest (the initial state: zero velocity, geostatic stresses).
    momentum_parity(&ctx, &p, &s.state, "kodaka at rest");
    // Disturbed, with some soil held (KIND_GRID) so that every kind is present.
    let mut st = s.state.clone();
    let soil: Vec<usize> = (0..st.len()).filter(|&i| st.kind[i] == KIND_SOIL).collect();
    for &i in soil.iter().step_by(40) {
        st.kind[i] = KIND_GRID;
    }
    // And some eroded (sediment), which moves as soil without shear stress.
    for &i in soil.iter().skip(20).step_by(40) {
        st.kind[i] = KIND_SEDIMENT;
    }
    disturb(&p, &mut st, 5, true);
    assert!(st.counts().iter().all(|&c| c > 0), "{:?}", counts(&st));
    assert_all_branches(&p, &st, "kodaka disturbed");
    momentum_parity(&ctx, &p, &st, "kodaka disturbed");
    // The solver reorders particles by cell: the same state in cell order.
    let mut g = Grid::default();
    g.build(&st.pos, &st.kind, &p);
    st.permute(&g.cell_order());
    momentum_parity(&ctx, &p, &st, "kodaka disturbed, reordered");
    // Kozeny-Carman: the drag of each soil particle from its own porosity.
    let mut kc = p;
    kc.permeability_law = seepsph::physics::PERMEABILITY_KOZENY_CARMAN;
    momentum_parity(&ctx, &kc, &st, "kodaka disturbed, Kozeny-Carman");
    // A surface load on the soil placed within 2h below y = 0.14 m in x < 0.5 m
    // (case::load): found by the initial positions, which the disturbance did not move.
    let mut load = p;
    (load.load_acc, load.load_y0, load.load_x0, load.load_x1) = (7.5, 0.14, 0.0, 0.5);
    let loaded = (0..st.len())
        .filter(|&i| seepsph::physics::load_acceleration(st.kind[i], st.pos0[i], &load) > 0.0)
        .count();
    let by_position = (0..st.len())
        .filter(|&i| seepsph::physics::load_acceleration(st.kind[i], st.pos[i], &load) > 0.0)
        .count();
    assert!(loaded > 10, "{loaded} loaded particles");
    assert!(
        (0..st.len()).any(|i| st.pos[i] != st.pos0[i]) && loaded != by_position,
        "the disturbed state must tell pos0 from pos ({loaded} / {by_position} loaded)"
    );
    momentum_parity(&ctx, &load, &st, "kodaka disturbed, loaded");
    // Free-slip tank walls (soil.walls): the walls mirror the soil's shear reversed.
    let mut fs = p;
    fs.soil_walls = seepsph::physics::SOIL_WALLS_FREE_SLIP;
    let a = momentum_parity(&ctx, &p, &st, "kodaka disturbed (again)");
    let b = momentum_parity(&ctx, &fs, &st, "kodaka disturbed, free-slip walls");
    let changed = (0..st.len()).filter(|&i| a[i] != b[i]).count();
    assert!(
        changed > 50,
        "free slip changed the acceleration of {changed} particles only"
    );
}

#[test]
fn momentum_matches_cpu_on_quicksand_with_held_soil() {
    let ctx = context();
    let s = sim::setup(&load("quicksand.toml", 0.0035));
    let p = s.params;
    let c = s.state.counts();
    assert!(c.iter().all(|&k| k > 0), "{:?}", counts(&s.state));
    assert!(s.state.len() >= 10_000, "{} particles", s.state.len());
    momentum_parity(&ctx, &p, &s.state, "quicksand at rest");
    let mut st = s.state.clone();
    disturb(&p, &mut st, 23, true);
    assert_all_branches(&p, &st, "quicksand disturbed");
    momentum_parity(&ctx, &p, &st, "quicksand disturbed");
    // The paper's coupling: the skeleton's drag share n_a / n_i and the whole gradient.
    let mut paper = p;
    paper.coupling = seepsph::physics::COUPLING_PAPER;
    momentum_parity(&ctx, &paper, &st, "quicksand disturbed, paper coupling");
}

#[test]
fn momentum_matches_cpu_with_zero_velocity() {
    // Densities, pressures and stresses disturbed but every velocity zero: no artificial
    // viscosity, no drag, no viscous stress; pressure and stress gradients only.
    let ctx = context();
    let s = sim::setup(&kodaka(0.005));
    let p = s.params;
    let mut st = s.state.clone();
    disturb(&p, &mut st, 41, false);
    assert!(st.vel.iter().all(|v| *v == Vec2::ZERO));
    let acc = momentum_parity(&ctx, &p, &st, "kodaka zero velocity");
    assert!(acc.iter().all(|a| a.is_finite()));
}
