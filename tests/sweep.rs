//! Sweeps (`seepsph sweep`, `seepsph collect`): the product of `--vary` values as
//! independent run folders with a manifest; `--jobs`; a second call skips finished runs and
//! resumes interrupted ones; another plan into the same folder is refused; bad values are
//! refused before anything runs; `--slurm` writes a job array whose tasks (run here by bash
//! with SLURM_ARRAY_TASK_ID set, as Slurm would) run, skip or resume their run; `collect`
//! writes sweep.csv and the design chart with Terzaghi's heads of the same geometries.

mod common;
use common::{assert_code, root, seepsph, text};
use serde_json::Value;
use std::path::Path;

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

const RUNS: [&str; 2] = ["water.viscosity=1e-3", "water.viscosity=2e-3"];

fn hydro_sweep(out: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "sweep",
        "cases/hydrostatic.toml",
        "--vary",
        "water.viscosity=1e-3,2e-3",
        "--steps",
        "30",
        "--backend",
        "cpu",
        "--checkpoint-every",
        "0",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    seepsph(&a)
}

#[test]
fn sweep_runs_skips_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("s");
    let ds = d.to_str().unwrap();
    let o = hydro_sweep(ds, &["--jobs", "2"]);
    assert_code(&o, 0, "sweep");
    let out = text(&o.stdout);
    assert_eq!(out.matches(": started").count(), 2, "{out}");
    assert_eq!(out.matches(": ok").count(), 2, "{out}");
    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(m["runs"].as_array().unwrap().len(), 2);
    for r in RUNS {
        let s = summary(&d.join(r));
        assert_eq!(
            (s["status"].as_str(), s["steps"].as_u64()),
            (Some("ok"), Some(30))
        );
        assert_eq!(s["set"], serde_json::json!([r]));
    }
    // Again: nothing to do.
    let o = hydro_sweep(ds, &[]);
    assert_code(&o, 0, "sweep again");
    assert_eq!(text(&o.stdout).matches("done already").count(), 2);
    // An interrupted run (its checkpoint, no finished summary) is resumed.
    std::fs::remove_file(d.join(RUNS[1]).join("summary.json")).unwrap();
    let o = hydro_sweep(ds, &[]);
    assert_code(&o, 0, "sweep resumes");
    let out = text(&o.stdout);
    assert!(out.contains("resumed from its checkpoint"), "{out}");
    assert_eq!(summary(&d.join(RUNS[1]))["status"], "ok");
    // Another plan into the same folder.
    let o = seepsph(&[
        "sweep",
        "cases/hydrostatic.toml",
        "--vary",
        "water.viscosity=3e-3",
        "--steps",
        "30",
        "--out",
        ds,
    ]);
    assert_code(&o, 2, "another sweep");
    assert!(
        text(&o.stderr).contains("holds another sweep"),
        "{}",
        text(&o.stderr)
    );
    // A bad value is refused before anything runs.
    let bad = tmp.path().join("bad");
    let o = seepsph(&[
        "sweep",
        "cases/hydrostatic.toml",
        "--vary",
        "water.viscosity=1e-3,-1",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_code(&o, 2, "bad value");
    assert!(
        text(&o.stderr).contains("`water.viscosity` = -1"),
        "{}",
        text(&o.stderr)
    );
    assert!(!bad.exists());
}

#[test]
fn slurm_array_tasks_run_skip_and_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("s");
    let ds = d.to_str().unwrap();
    let o = hydro_sweep(ds, &["--slurm", "--sbatch=--time=00:10:00"]);
    assert_code(&o, 0, "sweep --slurm");
    let script = d.join("sweep.sbatch");
    let s = std::fs::read_to_string(&script).unwrap();
    for needle in [
        "#SBATCH --array=0-1",
        "#SBATCH --requeue",
        "#SBATCH --time=00:10:00",
    ] {
        assert!(s.contains(needle), "lacks {needle:?}:\n{s}");
    }
    assert!(!d.join(RUNS[0]).exists(), "--slurm runs nothing");
    let task = |k: &str| {
        std::process::Command::new("bash")
            .arg(&script)
            .env("SLURM_ARRAY_TASK_ID", k)
            .env_remove("RAYON_NUM_THREADS")
            .current_dir(root())
            .output()
            .unwrap()
    };
    for k in ["0", "1"] {
        assert_code(&task(k), 0, &format!("task {k}"));
    }
    assert_eq!(summary(&d.join(RUNS[0]))["status"], "ok");
    let again = task("0");
    assert!(
        text(&again.stdout).contains("done"),
        "{}",
        text(&again.stdout)
    );
    // A requeued task after preemption: its checkpoint is there, its summary not final.
    std::fs::remove_file(d.join(RUNS[1]).join("summary.json")).unwrap();
    let o = task("1");
    assert_code(&o, 0, "requeued task");
    assert!(
        text(&o.stderr).contains("notice: resuming"),
        "{}",
        text(&o.stderr)
    );
    assert_code(&task("2"), 2, "no such task");
}

#[test]
fn collect_writes_the_table_and_the_design_chart() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("s");
    let ds = d.to_str().unwrap();
    let o = seepsph(&[
        "sweep",
        "cases/kodaka2001.toml",
        "--vary",
        "sheet_pile_problem.embedment=0.05,0.07",
        "--dx",
        "0.02",
        // a pile of two columns at this dx
        "--set",
        "sheet_pile_problem.pile_thickness=0.04",
        "--t-end",
        "0.2",
        "--frame-every",
        "0",
        "--backend",
        "cpu",
        "--jobs",
        "2",
        "--out",
        ds,
    ]);
    assert_code(&o, 0, "sheet-pile sweep");
    let o = seepsph(&["collect", ds]);
    assert_code(&o, 0, "collect");
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let head: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let terz: Vec<f64> = lines[1..]
        .iter()
        .map(|l| {
            l.split(',')
                .nth(col("terzaghi_head_m"))
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(
        terz[1] > terz[0] && terz[0] > 0.1,
        "Terzaghi's head grows with D: {terz:?}"
    );
    assert!(lines[1..]
        .iter()
        .all(|l| l.split(',').nth(col("status")) == Some("ok")));
    assert!(
        lines[1..]
            .iter()
            .all(|l| l.split(',').nth(col("integrator")) == Some("staggered")),
        "{csv}"
    );
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
    // One run redone with the other scheme (as a sweep completed after the default
    // changed would have): collect warns.
    let first = d
        .join(lines[1].split(',').next().unwrap())
        .join("summary.json");
    let s = std::fs::read_to_string(&first).unwrap();
    std::fs::write(&first, s.replace("\"staggered\"", "\"leapfrog\"")).unwrap();
    let o2 = seepsph(&["collect", ds]);
    assert_code(&o2, 0, "collect of mixed integrators");
    assert!(
        text(&o2.stderr).contains("different integrators (leapfrog, staggered)"),
        "{}",
        text(&o2.stderr)
    );
    let png = std::fs::read(d.join("design_chart.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let o = seepsph(&["collect", tmp.path().to_str().unwrap()]);
    assert_code(&o, 2, "not a sweep folder");
}
