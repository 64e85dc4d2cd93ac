//! Quintic Wendland kernel in 2D (eq. 5), W(q) = alpha_d (1 - q/2)^4 (2q + 1), 0 <= q <= 2,
//! q = r/h, alpha_d = 7 / (4 pi h^2), and the kernel-gradient correction. The GPU's
//! kernel.wgsl carries the same functions (`wendland_block` is the CPU's batched form of
//! `wendland_w`).

use super::Params;

/// W(r) for r^2 = `r2`; zero outside the support.
#[inline]
pub fn wendland_w(r2: f32, p: &Params) -> f32 {
    let q = r2.sqrt() / p.h;
    if q >= 2.0 {
        return 0.0;
    }
    let t = 1.0 - 0.5 * q;
    let t2 = t * t;
    p.alpha_d * t2 * t2 * (2.0 * q + 1.0)
}

/// The factor F with grad_i W_ij = F * (x_i - x_j): dW/dr / r = -5 alpha_d (1 - q/2)^3 / h^2.
/// Written without 1/r so it is finite (and the gradient zero) for coincident particles.
#[inline]
pub fn wendland_grad_factor(r2: f32, p: &Params) -> f32 {
    let q = r2.sqrt() / p.h;
    if q >= 2.0 {
        return 0.0;
    }
    let t = 1.0 - 0.5 * q;
    -5.0 * p.alpha_d * t * t * t / (p.h * p.h)
}

/// Both W and F of `r2` for a block of `N` squared distances at once, the same values to the
/// bit as `wendland_w` and `wendland_grad_factor`: written without branches (a select at
/// the support's edge), so that the compiler runs the square roots and divisions of the
/// block in SIMD lanes (the CPU's neighbour list, `cpu::grid`).
#[inline]
pub fn wendland_block<const N: usize>(
    r2: &[f32; N],
    w: &mut [f32; N],
    f: &mut [f32; N],
    p: &Params,
) {
    for k in 0..N {
        let q = r2[k].sqrt() / p.h;
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        let wk = p.alpha_d * t2 * t2 * (2.0 * q + 1.0);
        let fk = -5.0 * p.alpha_d * t * t * t / (p.h * p.h);
        let inside = q < 2.0;
        w[k] = if inside { wk } else { 0.0 };
        f[k] = if inside { fk } else { 0.0 };
    }
}

/// The smallest eigenvalue of M below which `gradient_correctable` leaves the gradient plain:
/// a particle with so few neighbours that the inverse would amplify their noise (a top row
/// has 0.5 in the normal direction, a free corner 0.5 in both).
pub const GRADIENT_CORRECTION_MIN: f32 = 0.25;

/// The kernel-gradient correction at a particle (Randles & Libersky 1996; Bonet & Lok 1999):
/// M = -sum_j V_j (x_i - x_j) (x) grad_i W_ij, [xx, xy, yx, yy], is I for a full support,
/// and a linear velocity field v = A x gives the sums L = A M: L M^-1 is exact at the free
/// surface too, where the missing neighbours make M's normal part 0.5 at the top row.
/// This says whether M is inverted: its smaller eigenvalue at least `GRADIENT_CORRECTION_MIN`.
#[inline]
pub fn gradient_correctable(m: [f32; 4]) -> bool {
    let half_tr = 0.5 * (m[0] + m[3]);
    let off = 0.5 * (m[1] + m[2]);
    let half_diff = 0.5 * (m[0] - m[3]);
    let lambda_min = half_tr - (half_diff * half_diff + off * off).sqrt();
    lambda_min >= GRADIENT_CORRECTION_MIN
}

/// M^-1 ([xx, xy, yx, yy]) where `gradient_correctable(m)`.
#[inline]
pub fn gradient_correction(m: [f32; 4]) -> [f32; 4] {
    let det = m[0] * m[3] - m[1] * m[2];
    [m[3] / det, -m[1] / det, -m[2] / det, m[0] / det]
}
