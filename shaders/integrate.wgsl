// Time integration (cpu::integrate::integrate, eqs. 31-35, both schemes of
// solver::schedule), then the equations of state and the Mohr-Coulomb return
// (solver::eos::eos_particle) in the same pass:
//   predictor:  phi^{n+1/2} = phi^n + dt/2 F(y^n),        x^{n+1/2} = x^n + dt/2 u^n
//   corrector:  phi^{n+1}   = phi^n + dt F(y^{n+1/2}),    x^{n+1}   = x^n + dt u^{n+1/2}
//   kick-drift: the corrector's formula with F^n (the predicted state), and the half kick
//               phi^n + dt/2 F^n at x^{n+1} written back into the start state
//               (cpu::integrate::keep_half), no EOS, no caps
//   kick:       phi^{n+1} = phi^{n+1/2} + dt/2 F*, from the half kick; x stays
//   staggered leapfrog: drift v^{n+1/2} = v^n + dt/2 a^n, x^{n+1} = x^n + dt u(v^{n+1/2});
//               update phi^{n+1} = phi^n + dt F for phi in (rho, S); staggered kick
//               v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}
// for phi in (v, rho, S); u the velocity a particle moves with (for water its transport
// velocity, solver::transport; vel holds (v, u)). Reads the start state y^n and the rates,
// writes the out state (ping-pong). Walls, pile and held soil keep their start fields (copied, so that the out
// buffers are complete). dt comes from the clock (time_step); dt = 0 (the clock is at its
// target) copies every particle unchanged. At the end of the corrector the erosion law
// (erosion_step) may turn soil into sediment and back: `kind` is shared by both sets and
// each invocation touches only its own particle's kind.
// x, rho and rho_kin are summed compensated (solver::compensated, compensated_add below)
// with the residuals in `residual`, one buffer outside the ping-pong sets, read and written
// only here, each invocation its own particle's: the predictor and the kick-drift's
// prediction use them without keeping new ones; the corrector writes y^{n+1}'s, the
// kick-drift x^{n+1}'s with the half kick's density residuals, the kick the final density's.

struct Stage {
    // 0: predictor, 1: corrector, 2: kick-drift, 3: kick, 4: drift, 5: update,
    // 6: staggered kick (solver::Stage).
    stage: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

const STAGE_PREDICTOR: u32 = 0u;
const STAGE_CORRECTOR: u32 = 1u;
const STAGE_KICK_DRIFT: u32 = 2u;
const STAGE_KICK: u32 = 3u;
const STAGE_DRIFT: u32 = 4u;
const STAGE_UPDATE: u32 = 5u;
const STAGE_STAGGERED_KICK: u32 = 6u;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> stage: Stage;
@group(0) @binding(2) var<uniform> clock: Clock;
// The start state; pos, vel, rho and stress take the half kick in the kick-drift stage.
@group(0) @binding(3) var<storage, read_write> pos_n: array<vec2<f32>>;
// (v, u): velocity and transport velocity (solver::transport).
@group(0) @binding(4) var<storage, read_write> vel_n: array<vec4<f32>>;
// (rho, rho_kin): the density and the kinematic density, which takes the same rate and
// neither cap (state::State::rho_kin).
@group(0) @binding(5) var<storage, read_write> rho_n: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read> pressure_n: array<f32>;
@group(0) @binding(7) var<storage, read_write> stress_n: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> kind: array<u32>;
// (drho, seep): the density pass's rate and the momentum pass's seepage gradient.
@group(0) @binding(9) var<storage, read> drho_seep: array<vec2<f32>>;
@group(0) @binding(10) var<storage, read> dstress: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read> acc: array<vec2<f32>>;
@group(0) @binding(12) var<storage, read_write> pos_out: array<vec2<f32>>;
@group(0) @binding(13) var<storage, read_write> vel_out: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> rho_out: array<vec2<f32>>;
@group(0) @binding(15) var<storage, read_write> pressure_out: array<f32>;
@group(0) @binding(16) var<storage, read_write> stress_out: array<vec4<f32>>;
// The rounding residuals of (x, y, rho, rho_kin) (state::State::residual).
@group(0) @binding(17) var<storage, read_write> residual: array<vec4<f32>>;
// [n, v_s.x, v_s.y, f] at water particles: water moves with its transport velocity.
@group(0) @binding(18) var<storage, read> transport: array<vec4<f32>>;

// x + inc with x's residual lo: (sum, its residual) (solver::compensated_add), the sums
// fenced (common.wgsl's fence).
fn compensated_add(x: f32, inc: f32, lo: f32) -> vec2<f32> {
    let y = fence(inc + lo, params);
    let s = fence(x + y, params);
    return vec2<f32>(s, y - fence(s - x, params));
}

// x + dt u(v_half) for a particle at x with transport t, summed compensated with the
// residuals lo.xy of x: (x, y, their residuals) (cpu::integrate's drift).
fn drift(x: vec2<f32>, v_half: vec2<f32>, t: vec4<f32>, dt: f32, lo: vec4<f32>) -> vec4<f32> {
    let dx = transport_velocity(v_half, t) * dt;
    let x1 = compensated_add(x.x, dx.x, lo.x);
    let y1 = compensated_add(x.y, dx.y, lo.y);
    return vec4<f32>(x1.x, y1.x, x1.y, y1.y);
}

@compute @workgroup_size(WG_SIZE)
fn integrate(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles {
        return;
    }
    var k = kind[i];
    let dt = clock.dt;
    var x = pos_n[i];
    let vu_n = vel_n[i];
    var v = vu_n.xy;
    var u = vu_n.zw;
    let rr_n = rho_n[i];
    var rho = rr_n.x;
    var rho_k = rr_n.y;
    var pr = pressure_n[i];
    var s = stress_n[i];
    var lo = vec4<f32>(0.0);
    if is_mobile(k) && dt > 0.0 {
        let half = 0.5 * dt;
        let a = acc[i];
        let ds = dstress[i];
        let t = transport[i];
        let dr = drho_seep[i].x;
        let ln = residual[i];
        if stage.stage == STAGE_PREDICTOR {
            v = vu_n.xy + a * half;
            let dx = vu_n.zw * half;
            x = vec2<f32>(
                compensated_add(pos_n[i].x, dx.x, ln.x).x,
                compensated_add(pos_n[i].y, dx.y, ln.y).x,
            );
            rho = compensated_add(rr_n.x, half * dr, ln.z).x;
            rho_k = compensated_add(rr_n.y, half * dr, ln.w).x;
            s = stress_n[i] + half * ds;
        } else if stage.stage == STAGE_KICK {
            v = vu_n.xy + a * half;
            let r1 = compensated_add(rr_n.x, half * dr, ln.z);
            let k1 = compensated_add(rr_n.y, half * dr, ln.w);
            rho = r1.x;
            rho_k = k1.x;
            lo = vec4<f32>(ln.xy, r1.y, k1.y);
            s = stress_n[i] + half * ds;
        } else if stage.stage == STAGE_DRIFT {
            // x^{n+1} on v^{n+1/2}; rho, rho_kin and S stay at step n.
            v = vu_n.xy + a * half;
            let d = drift(pos_n[i], v, t, dt, ln);
            x = d.xy;
            lo = vec4<f32>(d.zw, ln.zw);
        } else if stage.stage == STAGE_UPDATE {
            // phi^{n+1} = phi^n + dt F(x^{n+1}, v^{n+1/2}); x and v stay.
            let r1 = compensated_add(rr_n.x, dt * dr, ln.z);
            let k1 = compensated_add(rr_n.y, dt * dr, ln.w);
            rho = r1.x;
            rho_k = k1.x;
            lo = vec4<f32>(ln.xy, r1.y, k1.y);
            s = stress_n[i] + dt * ds;
        } else if stage.stage == STAGE_STAGGERED_KICK {
            // v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}; the rest is final.
            v = vu_n.xy + a * half;
            lo = ln;
        } else {
            let v_half = vu_n.xy + a * half;
            let d = drift(pos_n[i], v_half, t, dt, ln);
            x = d.xy;
            v = vu_n.xy + a * dt;
            let r1 = compensated_add(rr_n.x, dt * dr, ln.z);
            let k1 = compensated_add(rr_n.y, dt * dr, ln.w);
            rho = r1.x;
            rho_k = k1.x;
            lo = vec4<f32>(d.zw, r1.y, k1.y);
            s = stress_n[i] + dt * ds;
            if stage.stage == STAGE_KICK_DRIFT {
                // The half kick, kept for the kick (cpu::integrate::keep_half).
                let rh = compensated_add(rr_n.x, half * dr, ln.z);
                let kh = compensated_add(rr_n.y, half * dr, ln.w);
                pos_n[i] = x;
                vel_n[i] = vec4<f32>(v_half, transport_velocity(v_half, t));
                rho_n[i] = vec2<f32>(rh.x, kh.x);
                stress_n[i] = stress_n[i] + half * ds;
                lo = vec4<f32>(d.zw, rh.y, kh.y);
            }
        }
        u = transport_velocity(v, t);
        var capped = rho;
        if k == KIND_SOIL {
            // Tension cut-off: restart cracked soil from the apex density.
            capped = max(rho, params.rho_apex_s);
        } else if k == KIND_SEDIMENT {
            // Loose grains carry no tension at all.
            capped = max(rho, params.rho0_s);
        }
        if capped != rho {
            rho = capped;
            if stage.stage == STAGE_CORRECTOR || stage.stage == STAGE_KICK
                || stage.stage == STAGE_UPDATE {
                // The capped value is exact: its residual goes (the kick-drift's residual
                // is the half kick's, which takes no cap).
                lo.z = 0.0;
            }
        }
        if stage.stage != STAGE_PREDICTOR {
            residual[i] = lo;
        }
        let last = stage.stage == STAGE_CORRECTOR || stage.stage == STAGE_KICK
            || stage.stage == STAGE_STAGGERED_KICK;
        if last && is_soil_phase(k) {
            let k_new = erosion_step(k, rho, drho_seep[i].y, params);
            if k_new != k {
                kind[i] = k_new;
                k = k_new;
            }
        }
        // eos_particle
        if k == KIND_WATER {
            pr = tait_pressure(rho, params);
        } else if k == KIND_SOIL {
            pr = hooke_pressure(rho, params);
            s = mohr_coulomb_return(s, pr, params);
        } else {
            // Sediment: no skeleton, compression only, no shear.
            pr = max(hooke_pressure(rho, params), 0.0);
            s = vec4<f32>(0.0);
        }
    }
    pos_out[i] = x;
    vel_out[i] = vec4<f32>(v, u);
    rho_out[i] = vec2<f32>(rho, rho_k);
    pressure_out[i] = pr;
    stress_out[i] = s;
}
