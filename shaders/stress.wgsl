// Soil stress rate (cpu::stress::stress_rate): the Jaumann rate of the deviatoric stress
// (eq. 20) in plane strain from the velocity gradient of the density pass (eqs. 21, 22).
// Local: no neighbours. Zero for every kind but free soil.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> stress: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> kind: array<u32>;
@group(0) @binding(3) var<storage, read> grad_v: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> dstress_out: array<vec4<f32>>;
// The gate (gpu::util::ParticlePass): with dt = 0 (a step past the clock's target) the pass
// writes nothing, so the rates the leapfrog carries stay.
@group(0) @binding(5) var<uniform> gate: Clock;

// Jaumann stress rate of one particle from its deviatoric stress s = (sxx, syy, sxy, szz)
// and velocity gradient l = (dvx/dx, dvx/dy, dvy/dx, dvy/dy) (cpu::stress::jaumann_rate).
fn jaumann_rate(s: vec4<f32>, l: vec4<f32>, shear_g: f32) -> vec4<f32> {
    let exx = l.x;
    let eyy = l.w;
    let exy = 0.5 * (l.y + l.z); // eq. 21
    let wxy = 0.5 * (l.y - l.z); // eq. 22: omega^{xy}; omega^{yx} = -omega^{xy}
    let tr3 = (exx + eyy) / 3.0;
    let two_g = 2.0 * shear_g;
    return vec4<f32>(
        two_g * (exx - tr3) + 2.0 * s.z * wxy,
        two_g * (eyy - tr3) - 2.0 * s.z * wxy,
        two_g * exy + (s.y - s.x) * wxy,
        two_g * (-tr3),
    );
}

@compute @workgroup_size(WG_SIZE)
fn stress_rate(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = folded_workgroup(wid, nwg) * WG_SIZE + lid;
    if i >= params.n_particles || gate.dt <= 0.0 {
        return;
    }
    var ds = vec4<f32>(0.0);
    if kind[i] == KIND_SOIL {
        ds = jaumann_rate(stress[i], grad_v[i], params.shear_g);
    }
    dstress_out[i] = ds;
}
