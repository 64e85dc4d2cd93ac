// Variable time step on the GPU, no read-back (cpu::timestep::time_step and the landing
// rule of cpu::CpuSolver::step). Two entry points, dispatched in this order each step,
// between the rates at y^n and the predictor:
//   max_speed_accel  (n particles)   maxima = (max |v|, max |a|) over water and soil, as
//                                    the bits of non-negative f32 (they order like u32)
//   time_step        (1 invocation)  dt of the step from the maxima and the clock's limits;
//                                    advances the clock to the end of the step; maxima = 0
//                                    again for the next step's reduction
// The time advances here, once per step: after time_step, clock.t is t^{n+1} and clock.dt
// the dt that the predictor and corrector of this step integrate with.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> kind: array<u32>;
// (v, u): the CFL condition takes the velocity v.
@group(0) @binding(2) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> acc: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> maxima: array<atomic<u32>, 2>;
@group(0) @binding(5) var<storage, read_write> clock: Clock;

var<workgroup> wg_max: array<atomic<u32>, 2>;

// A large finite stand-in for "no limit" (WGSL may assume there are no infinities).
const NO_LIMIT: f32 = 3.4028234e38;

// cpu::timestep::max_speed_accel: one workgroup-level max, then one global atomicMax per
// workgroup and quantity.
@compute @workgroup_size(WG_SIZE)
fn max_speed_accel(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    if lid == 0u {
        atomicStore(&wg_max[0], 0u);
        atomicStore(&wg_max[1], 0u);
    }
    workgroupBarrier();
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i < params.n_particles && is_mobile(kind[i]) {
        atomicMax(&wg_max[0], bitcast<u32>(length(vel[i].xy)));
        atomicMax(&wg_max[1], bitcast<u32>(length(acc[i])));
    }
    workgroupBarrier();
    if lid == 0u {
        atomicMax(&maxima[0], atomicLoad(&wg_max[0]));
        atomicMax(&maxima[1], atomicLoad(&wg_max[1]));
    }
}

// cpu::timestep::time_step, then the landing rule: a step that would pass the target is
// shortened to the remaining time and the clock lands on the target exactly; at or past the
// target dt = 0 and nothing changes.
@compute @workgroup_size(1)
fn time_step() {
    let vbits = atomicLoad(&maxima[0]);
    let abits = atomicLoad(&maxima[1]);
    // GPU only: the reduction accumulates into atomics, which must start at 0 (the CPU's
    // max_speed_accel starts its reduce from 0 itself). Zeroed here, where they are
    // consumed, rather than by a dispatch of its own before the reduction: one dispatch
    // fewer per step. The buffer is created zeroed for the first step.
    atomicStore(&maxima[0], 0u);
    atomicStore(&maxima[1], 0u);
    let vmax = bitcast<f32>(vbits);
    let amax = bitcast<f32>(abits);
    var c = clock;
    // A non-finite |v| or |a| has the largest bit pattern (inf 0x7f800000, NaN above): stop
    // the clock so the state the host reads back is the one that blew up.
    if c.fault != 0u || vbits >= 0x7f800000u || abits >= 0x7f800000u {
        c.fault = 1u;
        c.dt = 0.0;
        clock = c;
        return;
    }
    var dt_limit = c.dt_const;
    let cv = c.c_max + vmax;
    if cv > 0.0 {
        dt_limit = min(params.cfl * params.h / cv, dt_limit);
    }
    if amax > 0.0 {
        dt_limit = min(0.25 * sqrt(params.h / amax), dt_limit);
    }
    let t = vec2<f32>(c.t_hi, c.t_lo);
    let tgt = vec2<f32>(c.target_hi, c.target_lo);
    let remaining = ds_sub_to_f32(tgt, t, c.zero);
    if remaining <= 0.0 {
        c.dt = 0.0;
    } else {
        if remaining < dt_limit {
            c.dt = remaining;
            c.t_hi = c.target_hi;
            c.t_lo = c.target_lo;
            c.dt_min_landing = min(c.dt_min_landing, c.dt);
        } else {
            c.dt = dt_limit;
            let tn = ds_add_f32(t, dt_limit, c.zero);
            c.t_hi = tn.x;
            c.t_lo = tn.y;
            c.dt_min = min(c.dt_min, c.dt);
        }
        c.dt_max = max(c.dt_max, c.dt);
        c.dt_last = c.dt;
        c.steps = c.steps + 1u;
    }
    clock = c;
}
