//! The implicit drag's pair factors (`run.drag = "implicit"`, docs/model.md "Implicit
//! drag"). A water-soil pair's relative velocity w obeys dw/dt = df - lambda w, with df the
//! difference of the two particles' other accelerations and lambda = Lambda_a + Lambda_i
//! the sum of their total drag rates (`cpu::momentum` writes each particle's Lambda). Over
//! a horizon tau it relaxes as the exponential
//!   w(tau) = w e^{-x} + tau df phi(x),   x = lambda tau,   phi(x) = (1 - e^{-x}) / x,
//! and the drag that moves w there in one forward step of length tau acts on the pair's
//! effective relative velocity
//!   w_eff = phi(x) w + tau psi(x) df,   psi(x) = (1 - phi(x)) / x,
//! in place of w: the pair's exact mean drag over tau. With x -> 0 it is the explicit drag
//! (w_eff = w); at any x a pair's relative velocity is amplified by 1 - (dt/tau)(1 - e^{-x})
//! in (0, 1] per step (dt <= tau), and it rests at w = df / lambda, Darcy's terminal
//! velocity, whatever the step.

use super::Params;

/// `Params::drag`: the drag explicit in the momentum pass (limits dt), or its pair's exact
/// mean over the horizon (`drag_horizon`) in the drag pass after it.
pub const DRAG_EXPLICIT: u32 = 0;
pub const DRAG_IMPLICIT: u32 = 1;

/// The horizon tau of the implicit drag: the water's rest step cfl h / c_w, which no step
/// exceeds (the CFL limit is cfl h / (c_max + |v|), c_max >= c_w wherever there is water
/// to drag), so the amplification stays in (0, 1].
#[inline]
pub fn drag_horizon(p: &Params) -> f32 {
    p.cfl * p.h / p.c_w
}

/// Below this x, psi from its series (its closed form cancels in f32).
pub const DRAG_SERIES_BELOW: f32 = 0.5;

/// (phi(x), psi(x)) of the module doc for x = lambda tau >= 0.
#[inline]
pub fn drag_factors(x: f32) -> (f32, f32) {
    if x < DRAG_SERIES_BELOW {
        // psi = sum_k (-x)^k / (k + 2)!, to x^6 (truncation below 4e-8 of psi).
        let psi = 0.5
            - x * (1.0 / 6.0
                - x * (1.0 / 24.0
                    - x * (1.0 / 120.0 - x * (1.0 / 720.0 - x * (1.0 / 5040.0 - x / 40320.0)))));
        (1.0 - x * psi, psi)
    } else {
        let e = (-x).exp();
        ((1.0 - e) / x, (x - 1.0 + e) / (x * x))
    }
}
