//! Compensated (Kahan 1965) summation of the integrated fields: a field carries the rounding
//! residual of its last update, and the next increment is added to it before the sum, so
//! that increments below half the field's f32 spacing still accumulate. Without it a slow
//! process stalls: rho = 1000 has a spacing of 6.1e-5, and dt drho falls below half of that
//! once the pressure changes by less than about 160 Pa/s at dt = 7.5e-5 s, c0 = 20 m/s (the
//! late consolidation stopped at a quarter of the load; docs/validation.md); a position
//! near 0.1 m stops below about 5e-5 m/s. `shaders/integrate.wgsl` has the same function,
//! its intermediate sums fenced so that the shader compiler cannot simplify them away.

/// x + inc with the residual `lo` of x: returns the rounded sum and its residual, so that
/// (sum + residual) = (x + lo) + inc to within the rounding of the residual itself.
#[inline]
pub fn compensated_add(x: f32, inc: f32, lo: f32) -> (f32, f32) {
    let y = inc + lo;
    let s = x + y;
    (s, y - (s - x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn increments_below_half_an_ulp_accumulate() {
        // 1e-5 is a sixth of rho = 1000's spacing: plain f32 sums never move.
        let (mut plain, mut s, mut lo) = (1000.0f32, 1000.0f32, 0.0f32);
        for _ in 0..10_000 {
            plain += 1e-5;
            (s, lo) = compensated_add(s, 1e-5, lo);
        }
        assert_eq!(plain, 1000.0);
        let total = s as f64 + lo as f64 - 1000.0;
        assert!((total - 0.1).abs() < 1e-6, "accumulated {total}, want 0.1");
    }
}
