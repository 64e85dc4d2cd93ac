//! `seepsph collect DIR`: the runs of a sweep read back from their summary.json into
//! `DIR/sweep.csv` (the varied inputs, onset head and time, Terzaghi's head for the same
//! geometry, their ratio, the first sand under the pile, the largest uplift, wall time,
//! status, integrator) and `DIR/design_chart.png`: the onset head against the first varied
//! quantity, with Terzaghi's curve for the same geometries on the same axes; and a warning
//! where the runs took different integrators without `run.integrator` being varied (a sweep
//! begun before the default changed and completed after).

use super::{read_manifest, Manifest};
use crate::validate::plot::{Plot, Style};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The columns of sweep.csv after the varied keys (then `integrator`, a word).
pub const COLUMNS: &[&str] = &[
    "status",
    "onset_head_m",
    "onset_time_s",
    "terzaghi_head_m",
    "onset_to_terzaghi",
    "exit_gradient_head_m",
    "first_sand_time_s",
    "max_uplift_m",
    "wall_s",
    "simulated_embedment_m",
];

/// One run's row: the varied values (as given), then `COLUMNS`, then the integrator.
type Row = (Vec<String>, Vec<Option<f64>>, String, String);

fn row(m: &Manifest, dir: &Path, k: usize) -> Row {
    let r = &m.runs[k];
    let values: Vec<String> = r
        .set
        .iter()
        .map(|s| s.split_once('=').map(|x| x.1).unwrap_or("").to_string())
        .collect();
    let s: Option<Value> = std::fs::read_to_string(dir.join(&r.name).join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let Some(s) = s else {
        return (
            values,
            vec![None; COLUMNS.len() - 1],
            "not run".into(),
            String::new(),
        );
    };
    let num = |v: &Value| v.as_f64();
    let nums = vec![
        num(&s["failure"]["head_difference_m"]),
        num(&s["failure"]["time_s"]),
        num(&s["sheet_pile"]["terzaghi_head_m"]),
        num(&s["sheet_pile"]["onset_to_terzaghi"]),
        num(&s["sheet_pile"]["exit_gradient_head_m"]),
        num(&s["piping"]["first_time_s"]),
        num(&s["piping"]["max_uplift_m"]),
        num(&s["wall_s"]),
        num(&s["sheet_pile"]["simulated_embedment_m"]),
    ];
    let status = s["status"].as_str().unwrap_or("unknown").to_string();
    let integrator = s["integrator"].as_str().unwrap_or("").to_string();
    (values, nums, status, integrator)
}

/// What `collect` wrote, and what it warns of.
pub struct Collected {
    pub csv: PathBuf,
    pub chart: PathBuf,
    pub warnings: Vec<String>,
}

/// One curve pair of the chart: its label (the other varied values), the simulated onsets
/// and Terzaghi's heads, as (x, head) points.
type Group = (String, Vec<(f64, f64)>, Vec<(f64, f64)>);

fn cell(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// Write sweep.csv and design_chart.png.
pub fn collect(dir: &Path) -> Result<Collected, String> {
    let m = read_manifest(dir).ok_or_else(|| {
        format!(
            "{}: no {} (not a sweep folder)",
            dir.display(),
            super::MANIFEST
        )
    })??;
    let mut csv: Vec<String> = m.vary.iter().map(|v| v.key.clone()).collect();
    csv.extend(COLUMNS.iter().map(|c| c.to_string()));
    csv.push("integrator".into());
    let mut text = format!("name,{}\n", csv.join(","));
    let mut rows = Vec::new();
    let mut schemes: Vec<String> = Vec::new();
    for k in 0..m.runs.len() {
        let (values, nums, status, integrator) = row(&m, dir, k);
        let mut line = vec![m.runs[k].name.clone()];
        line.extend(values.iter().cloned());
        line.push(status.clone());
        line.extend(nums.iter().map(|v| cell(*v)));
        line.push(integrator.clone());
        text += &format!("{}\n", line.join(","));
        if !integrator.is_empty() && !schemes.contains(&integrator) {
            schemes.push(integrator);
        }
        rows.push((values, nums));
    }
    let mut warnings = Vec::new();
    if schemes.len() > 1 && !m.vary.iter().any(|v| v.key == "run.integrator") {
        warnings.push(format!(
            "the runs took different integrators ({}) though run.integrator is not varied \
             (a sweep begun before a default changed, 2026-12-23 or 12-25): the onsets are not one \
             study; rerun it with --set run.integrator=... (see the integrator column)",
            schemes.join(", ")
        ));
    }
    let csv_path = dir.join("sweep.csv");
    crate::output::write_atomic(&csv_path, text.as_bytes())
        .map_err(|e| format!("writing {}: {e}", csv_path.display()))?;
    // The chart: x = the first varied value (numbers only); one onset series per value of the
    // other varied keys, Terzaghi's head of the same geometries as a line.
    let first = m.vary.first().map(|v| v.key.clone()).unwrap_or_default();
    let mut plot = Plot::new(
        "Heave onset against Terzaghi's prism head",
        &first,
        "head difference at onset (m)",
    );
    let mut groups: Vec<Group> = Vec::new();
    for (values, nums) in &rows {
        let Some(x) = values.first().and_then(|v| v.parse::<f64>().ok()) else {
            continue;
        };
        let label = values[1..].join(", ");
        let g = match groups.iter().position(|g| g.0 == label) {
            Some(i) => &mut groups[i],
            None => {
                groups.push((label, Vec::new(), Vec::new()));
                groups.last_mut().unwrap()
            }
        };
        if let Some(y) = nums[0] {
            g.1.push((x, y));
        }
        if let Some(y) = nums[2] {
            g.2.push((x, y));
        }
    }
    for (i, (label, onset, terzaghi)) in groups.iter_mut().enumerate() {
        onset.sort_by(|a, b| a.0.total_cmp(&b.0));
        terzaghi.sort_by(|a, b| a.0.total_cmp(&b.0));
        let suffix = if label.is_empty() {
            String::new()
        } else {
            format!(" ({label})")
        };
        plot.add(
            &format!("simulated onset{suffix}"),
            onset.clone(),
            Style::Points,
            2 * i,
        );
        plot.add(
            &format!("Terzaghi, FS = 1{suffix}"),
            terzaghi.clone(),
            Style::LinePoints,
            2 * i + 1,
        );
    }
    crate::validate::plot::register_font();
    let png = dir.join("design_chart.png");
    plot.draw(&png)?;
    Ok(Collected {
        csv: csv_path,
        chart: png,
        warnings,
    })
}
