//! The answer of a sheet-pile run in words, printed when `run` ends: the heave onset, the
//! classical heads for the case's own pile and soil, their ratio, the first sand under the
//! pile and the largest uplift (the same numbers as summary.json `failure`, `sheet_pile` and
//! `piping`).

use seepsph::output::Summary;

/// Lines of the answer (none for a case without heave detection or a sheet pile).
pub fn answer(s: &Summary) -> Vec<String> {
    let mut lines = Vec::new();
    if let Some(f) = &s.failure {
        match (f.time_s, f.head_difference_m) {
            (Some(t), head) => {
                let head = head.map_or("no level probes".into(), |h| format!("dh = {h:.4} m"));
                lines.push(format!(
                    "heave onset at {head} (t = {t:.3} s, {} test)",
                    f.fired.as_deref().unwrap_or("onset")
                ));
                if f.stopped_after_onset {
                    lines.push(format!(
                        "the run ended at t = {:.3} s, failure.stop_after past the onset",
                        s.t_end
                    ));
                }
            }
            (None, _) => lines.push(format!(
                "no heave onset by t = {:.3} s ({})",
                s.t_end, f.criterion
            )),
        }
    }
    if let Some(p) = &s.sheet_pile {
        let c = &p.classical;
        let mut l = format!(
            "Terzaghi's dh_c = {:.4} m for this pile and soil (D = {} m as simulated); the exit gradient reaches i_c at dh = {:.4} m",
            c.terzaghi_head_m, c.simulated_embedment_m, c.exit_gradient_head_m
        );
        if let Some(r) = p.onset_to_terzaghi {
            l += &format!("; onset / Terzaghi = {r:.3}");
        }
        lines.push(l);
    }
    if let Some(p) = &s.piping {
        let first = match (p.first_time_s, p.first_head_difference_m) {
            (Some(t), Some(h)) => {
                format!("first sand under the pile at t = {t:.3} s (dh = {h:.4} m)")
            }
            (Some(t), None) => format!("first sand under the pile at t = {t:.3} s"),
            _ => "no sand under the pile".to_string(),
        };
        lines.push(format!(
            "{first}; largest prism uplift {:.4} m",
            p.max_uplift_m
        ));
    }
    lines
}
