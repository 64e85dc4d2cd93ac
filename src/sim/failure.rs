//! Heave onset, detected on the series rows as they are written (`[failure]` of a case),
//! and its summary.json `failure`.

use crate::output::SeriesRow;

/// Heave onset from the series rows (`[failure]`): the prism's mean uplift reaches
/// `uplift` dx, or its mean upward speed stays above `speed` for `sustain` seconds.
#[derive(Debug, Clone)]
pub struct FailureDetector {
    pub crit: crate::case::Failure,
    pub dx: f64,
    above_since: Option<f64>,
    pub onset: Option<(f64, SeriesRow, &'static str)>,
}

impl FailureDetector {
    pub fn new(crit: crate::case::Failure, dx: f64) -> FailureDetector {
        FailureDetector {
            crit,
            dx,
            above_since: None,
            onset: None,
        }
    }

    /// Look at one row (in time order); true when onset is detected at this row.
    pub fn update(&mut self, r: &SeriesRow) -> bool {
        if self.onset.is_some() || !r.uplift.is_finite() {
            return false;
        }
        let mut fired = None;
        if r.uplift >= self.crit.uplift * self.dx {
            fired = Some("uplift");
        }
        if self.crit.speed > 0.0 && r.uplift_rate > self.crit.speed {
            let since = *self.above_since.get_or_insert(r.t);
            if fired.is_none() && r.t - since >= self.crit.sustain {
                fired = Some("speed");
            }
        } else {
            self.above_since = None;
        }
        if let Some(f) = fired {
            // A sustained speed marks onset where it began.
            let t = if f == "speed" {
                self.above_since.unwrap_or(r.t)
            } else {
                r.t
            };
            self.onset = Some((t, *r, f));
        }
        fired.is_some()
    }

    /// Whether a run at time `t` has gone `stop_after` seconds past the onset.
    pub fn stop_due(&self, t: f64) -> bool {
        match (&self.onset, self.crit.stop_after) {
            (Some((t_on, _, _)), Some(after)) => t >= t_on + after - 1e-9,
            _ => false,
        }
    }

    pub fn criterion(&self) -> String {
        let mut s = format!(
            "mean uplift of the D/2 x D prism behind the pile >= {} dx ({:.4} m)",
            self.crit.uplift,
            self.crit.uplift * self.dx
        );
        if self.crit.speed > 0.0 {
            s += &format!(
                ", or its mean upward speed > {} m/s for {} s",
                self.crit.speed, self.crit.sustain
            );
        }
        s
    }

    /// summary.json `failure`, with the head difference read from the series `rows`.
    pub fn summary(&self, rows: &[SeriesRow]) -> crate::output::FailureSummary {
        let criterion = self.criterion();
        match &self.onset {
            Some((t, row, fired)) => {
                // The head difference at the onset time (the row where a sustained speed
                // began may be earlier than the row that confirmed it).
                let head = rows
                    .iter()
                    .rev()
                    .find(|r| r.t <= *t + 1e-12)
                    .map(|r| r.head_difference)
                    .unwrap_or(row.head_difference);
                crate::output::FailureSummary {
                    detected: true,
                    time_s: Some(*t),
                    head_difference_m: head.is_finite().then_some(head),
                    uplift_m: Some(row.uplift),
                    fired: Some(fired.to_string()),
                    stopped_after_onset: false,
                    criterion,
                }
            }
            None => crate::output::FailureSummary {
                detected: false,
                time_s: None,
                head_difference_m: None,
                uplift_m: None,
                fired: None,
                stopped_after_onset: false,
                criterion,
            },
        }
    }
}
