//! summary.json's sections computed from the series rows (`erosion`, `piping`, `flow`),
//! the particle counts, and the series rows read back from series.csv on resume.

use super::run_loop::Ended;
use super::{Probes, RunOptions, EXPERIMENT_RISE_RATE};
use crate::case::CaseFile;
use crate::case::Derived;
use crate::output::{Counts, SeriesRow, Summary};
use crate::physics::Params;
use crate::seepage::PileAnswer;
use crate::solver::InflowState;
use crate::solver::Solver;
use crate::state::State;
use std::path::Path;

/// summary.json of a run that has ended.
pub(super) fn summary(
    solver: &mut dyn Solver,
    opts: &RunOptions,
    ended: &Ended,
    pile: Option<&PileAnswer>,
) -> Summary {
    let case = opts.case;
    let steps = solver.steps();
    let (dt_min, dt_max, _) = solver.dt_stats();
    let n_total = ended.particles.total as f64;
    let (wall_before, wall) = (ended.wall_before, ended.wall);
    Summary {
        run_id: opts.control.run_id.clone(),
        case: case.name.clone(),
        case_file: opts.case_file.display().to_string(),
        set: opts.set.clone(),
        backend: solver.backend().to_string(),
        adapter: solver.adapter(),
        gpu_reorder: solver.reorders(),
        threads: rayon::current_num_threads(),
        particles: ended.particles.clone(),
        dx: case.resolution.dx,
        h: opts.derived.h,
        steps,
        t_end: solver.time(),
        wall_s: wall_before + wall,
        particle_steps_per_s: if wall_before + wall > 0.0 {
            n_total * steps as f64 / (wall_before + wall)
        } else {
            0.0
        },
        wall_s_per_simulated_s: if solver.time() > 0.0 {
            (wall_before + wall) / solver.time()
        } else {
            0.0
        },
        integrator: case.run.integrator.clone(),
        drag: case.run.drag.clone(),
        force_evaluations_per_step: crate::solver::force_evaluations(opts.params),
        dt_min: if steps > 0 && dt_min.is_finite() {
            dt_min
        } else {
            0.0
        },
        dt_min_landing: solver.dt_min_landing(),
        dt_max: if steps > 0 { dt_max } else { 0.0 },
        status: match &ended.error {
            None if ended.interrupted => "interrupted".into(),
            None => "ok".into(),
            Some(e) => e.to_string(),
        },
        flow: flow_summary(case, solver.flow(), opts.params),
        failure: ended.detector.as_ref().map(|d| {
            let mut f = d.summary(&ended.history);
            f.stopped_after_onset = ended.stopped_after_onset;
            f
        }),
        erosion: erosion_summary(case, &opts.derived, opts.params, &ended.history),
        piping: piping_summary(&ended.probes, &ended.history),
        sheet_pile: sheet_pile_summary(pile, ended),
        derived: opts.derived.clone(),
    }
}

pub(super) fn counts(st: &State) -> Counts {
    let c = st.counts();
    Counts {
        water: c[0],
        soil: c[1],
        wall: c[2],
        pile: c[3],
        grid: c[4],
        idle: st.idle(),
        total: st.len(),
    }
}

/// The rows of a series.csv (the columns the figures and the failure detector use).
pub(super) fn read_series_rows(path: &Path) -> std::io::Result<Vec<SeriesRow>> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let (ct, ch, cu, cr) = (
        col("t"),
        col("head_difference"),
        col("uplift"),
        col("uplift_rate"),
    );
    let (cm, cs) = (col("mass_sediment"), col("mass_soil"));
    let (cuu, cmp) = (col("uplift_upstream"), col("mass_under_pile"));
    let mut rows = Vec::new();
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        let num = |c: Option<usize>| {
            c.and_then(|c| v.get(c))
                .and_then(|s| s.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        rows.push(SeriesRow {
            t: num(ct),
            head_difference: num(ch),
            uplift: num(cu),
            uplift_rate: num(cr),
            mass_sediment: num(cm),
            mass_soil: num(cs),
            uplift_upstream: num(cuu),
            mass_under_pile: num(cmp),
            ..Default::default()
        });
    }
    Ok(rows)
}

/// summary.json `erosion` from the series rows.
pub(super) fn erosion_summary(
    case: &CaseFile,
    d: &Derived,
    p: &Params,
    rows: &[SeriesRow],
) -> Option<crate::output::ErosionSummary> {
    let e = case.erosion.as_ref()?;
    let first = rows.iter().find(|r| r.mass_sediment > 0.0);
    let max = max_finite(rows.iter().map(|r| r.mass_sediment));
    let soil = rows.last().map(|r| r.mass_soil).unwrap_or(f64::NAN);
    Some(crate::output::ErosionSummary {
        critical_gradient: p.erosion_gradient as f64,
        contact_pressure_pa: e
            .contact_pressure
            .unwrap_or(d.submerged_unit_weight * case.resolution.dx),
        first_time_s: first.map(|r| r.t),
        first_head_difference_m: first.map(|r| r.head_difference).filter(|h| h.is_finite()),
        max_mass_kg_per_m: max,
        max_fraction_of_soil: if soil > 0.0 { max / soil } else { 0.0 },
        final_mass_kg_per_m: rows.last().map(|r| r.mass_sediment).unwrap_or(0.0),
    })
}

/// The largest finite value, 0 for none.
fn max_finite(v: impl Iterator<Item = f64>) -> f64 {
    v.filter(|m| m.is_finite()).fold(0.0, f64::max)
}

/// summary.json `piping` (cases with a sheet pile) from the series rows.
pub fn piping_summary(probes: &Probes, rows: &[SeriesRow]) -> Option<crate::output::PipingSummary> {
    probes.pile_faces()?;
    let first = rows.iter().find(|r| r.mass_under_pile > 0.0);
    let last = rows.last();
    let final_of = |f: fn(&SeriesRow) -> f64| last.map(f).unwrap_or(f64::NAN);
    Some(crate::output::PipingSummary {
        first_time_s: first.map(|r| r.t),
        first_head_difference_m: first.map(|r| r.head_difference).filter(|h| h.is_finite()),
        max_mass_kg_per_m: max_finite(rows.iter().map(|r| r.mass_under_pile)),
        final_mass_kg_per_m: final_of(|r| r.mass_under_pile),
        final_uplift_m: final_of(|r| r.uplift),
        final_uplift_upstream_m: final_of(|r| r.uplift_upstream),
        max_uplift_m: max_finite(rows.iter().map(|r| r.uplift)),
        definition: "mass_under_pile: soil and sediment that started at or upstream of the \
                     pile's upstream face and lie downstream of its downstream face (carried \
                     under the tip); uplift / uplift_upstream: mean vertical displacement of the \
                     soil that started in the D/2 x D prism downstream / upstream of the pile"
            .into(),
    })
}

/// summary.json `flow` for a case with an inflow or outflow.
pub(super) fn flow_summary(
    case: &CaseFile,
    flow: InflowState,
    p: &Params,
) -> Option<crate::output::FlowSummary> {
    if case.inflow.is_none() && case.outflow.is_none() {
        return None;
    }
    let spec = case.inflow_spec();
    let rate = spec.map(|f| f.rise_rate).unwrap_or(0.0);
    Some(crate::output::FlowSummary {
        rise_rate_m_per_s: rate,
        rise_factor_vs_experiment: rate / EXPERIMENT_RISE_RATE,
        stiffness_scale: case.soil.as_ref().map(|s| s.stiffness_scale).unwrap_or(1.0),
        inflow_level_m: spec.map(|f| f.level).unwrap_or(f64::NAN),
        inflow_max_level_m: spec.map(|f| f.max_level).unwrap_or(f64::NAN),
        inflow_capacity: spec.map(|f| f.capacity).unwrap_or(0),
        particles_added: flow.spawned as u64,
        particles_removed: flow.removed as u64,
        mass_in: flow.spawned as f64 * p.mass_w as f64,
        mass_out: flow.removed as f64 * p.mass_w as f64,
    })
}

/// summary.json `sheet_pile`: the classical answers and the onset against Terzaghi's head.
fn sheet_pile_summary(
    pile: Option<&PileAnswer>,
    ended: &Ended,
) -> Option<crate::output::SheetPileSummary> {
    let classical = pile?.clone();
    let onset = ended
        .detector
        .as_ref()
        .and_then(|d| d.summary(&ended.history).head_difference_m);
    Some(crate::output::SheetPileSummary {
        onset_to_terzaghi: onset.map(|h| h / classical.terzaghi_head_m),
        classical,
    })
}
