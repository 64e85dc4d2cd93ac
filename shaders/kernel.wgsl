// The kernel (src/physics/kernel.rs, the same functions in the same order), composed after
// common.wgsl by src/gpu/shader.rs.

// Quintic Wendland kernel in 2D (eq. 5), W(r) for r^2 = r2; zero outside the support.
fn wendland_w(r2: f32, p: Params) -> f32 {
    let q = sqrt(r2) / p.h;
    if q >= 2.0 {
        return 0.0;
    }
    let t = 1.0 - 0.5 * q;
    let t2 = t * t;
    return p.alpha_d * t2 * t2 * (2.0 * q + 1.0);
}

// F with grad_i W_ij = F * (x_i - x_j): dW/dr / r = -5 alpha_d (1 - q/2)^3 / h^2.
fn wendland_grad_factor(r2: f32, p: Params) -> f32 {
    let q = sqrt(r2) / p.h;
    if q >= 2.0 {
        return 0.0;
    }
    let t = 1.0 - 0.5 * q;
    return -5.0 * p.alpha_d * t * t * t / (p.h * p.h);
}

// physics::kernel::GRADIENT_CORRECTION_MIN: M's smaller eigenvalue below which the soil's
// gradient stays plain.
const GRADIENT_CORRECTION_MIN: f32 = 0.25;

// Whether M = -sum_j V_j (x_i - x_j) (x) grad_i W_ij ([xx, xy, yx, yy]) is inverted for the
// kernel-gradient correction (physics::kernel::gradient_correction).
fn gradient_correctable(m: vec4<f32>) -> bool {
    let half_tr = 0.5 * (m.x + m.w);
    let off = 0.5 * (m.y + m.z);
    let half_diff = 0.5 * (m.x - m.w);
    let lambda_min = half_tr - sqrt(half_diff * half_diff + off * off);
    return lambda_min >= GRADIENT_CORRECTION_MIN;
}

// M^-1 ([xx, xy, yx, yy]) where gradient_correctable(m).
fn gradient_correction(m: vec4<f32>) -> vec4<f32> {
    let det = m.x * m.w - m.y * m.z;
    return vec4<f32>(m.w / det, -m.y / det, -m.z / det, m.x / det);
}
