//! The two one-evaluation steps of `CpuSolver` (`solver::schedule`): the leapfrog's and
//! the staggered leapfrog's, the twins of `gpu::solver::leapfrog`.

use super::CpuSolver;
use crate::cpu::{
    density, density_gradient, drag, filter, integrate, momentum, pore_transport, stress,
};
use crate::solver::{is_filter_step, renormalised_delta, Stage, StepError};

impl CpuSolver {
    /// What both one-evaluation steps do first: F^n where it is not carried (the first step,
    /// a restore without carried rates), the soil filter on its steps, and dt from F^n.
    fn one_evaluation_start(&mut self, dt_cap: f64) -> Result<(f32, bool), StepError> {
        let p = self.params;
        if !self.rates_ready {
            Self::compute_rates(&mut self.state, &mut self.grid, &p, &mut self.rates);
            self.rates_ready = true;
        }
        if is_filter_step(self.steps, &p) {
            // The filter's grid (the positions have not moved since the last evaluation,
            // but the inflow may have added particles).
            self.grid.build(&self.state.pos, &self.state.kind, &p);
            filter::soil_filter(&mut self.state, &self.grid, &p);
        }
        self.choose_dt(dt_cap)
    }

    /// Kick-drift-kick: y^n and F^n -> y^{n+1} and F^{n+1}, one evaluation of the rates
    /// (`solver::schedule`).
    pub(super) fn leapfrog_stages(&mut self, dt_cap: f64) -> Result<(f32, bool), StepError> {
        let p = self.params;
        let (dt, capped) = self.one_evaluation_start(dt_cap)?;
        // `state` becomes the predicted y* at x^{n+1}, `start` the half kick; the Kick
        // finishes `state` from `start` with F* = F(y*).
        self.start.copy_from(&self.state);
        integrate::integrate(
            &self.start,
            &self.rates,
            dt,
            Stage::KickDrift,
            &p,
            &mut self.state,
        );
        integrate::keep_half(&mut self.start, &self.rates, dt);
        // The drag on the half kick's velocities (`solver::schedule`).
        self.grid.build(&self.state.pos, &self.state.kind, &p);
        pore_transport::pore_transport(&mut self.state, &self.grid, &p, &mut self.rates);
        let v = &self.start.vel;
        Self::rates_on_grid(&self.state, [v, v], &self.grid, &p, &mut self.rates);
        integrate::integrate(
            &self.start,
            &self.rates,
            dt,
            Stage::Kick,
            &p,
            &mut self.state,
        );
        Ok((dt, capped))
    }

    /// The staggered leapfrog: y^n and F^n -> y^{n+1} and F^{n+1}, one evaluation of the
    /// rates, the density and stress updated between the density and momentum passes
    /// (`solver::schedule`).
    pub(super) fn staggered_stages(&mut self, dt_cap: f64) -> Result<(f32, bool), StepError> {
        let p = self.params;
        let (dt, capped) = self.one_evaluation_start(dt_cap)?;
        // `state` y^n -> Drift -> x^{n+1}, v^{n+1/2}; its rates; Update into `start`; the
        // momentum there; StaggeredKick back into `state`: y^{n+1} (the GPU's ping-pong).
        self.start.copy_from(&self.state);
        let (st, start, grid, rates) = (
            &mut self.state,
            &mut self.start,
            &mut self.grid,
            &mut self.rates,
        );
        integrate::integrate(start, rates, dt, Stage::Drift, &p, st);
        grid.build(&st.pos, &st.kind, &p);
        pore_transport::pore_transport(st, grid, &p, rates);
        if renormalised_delta(&p) {
            density_gradient::density_gradient(st, grid, &p, rates);
        }
        density::density_strain_rate(st, grid, &p, rates);
        stress::stress_rate(st, &p, rates);
        integrate::integrate(st, rates, dt, Stage::Update, &p, start);
        momentum::momentum(start, &start.vel, grid, &p, rates);
        drag::drag(start, &start.vel, grid, &p, rates);
        integrate::integrate(start, rates, dt, Stage::StaggeredKick, &p, st);
        Ok((dt, capped))
    }
}
