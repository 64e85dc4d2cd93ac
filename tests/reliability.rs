//! Reliability (docs/reliability.md): checkpoints and exact resume on both backends,
//! damaged checkpoints, Ctrl-C / SIGTERM, the blow-up checks (non-finite, left the tank,
//! density range, dt floor) with the last good state saved, GPU faults as clear errors.
//!
//! Runs use the binary (as a user would) on `cases/hydrostatic.toml` (1,637 particles), a few
//! hundred steps each; the GPU ones run on whatever adapter wgpu picks (lavapipe here).

mod common;
use common::{assert_code, bin, root, seepsph, text};
use seepsph::cpu::CpuSolver;
use seepsph::output::checkpoint::{self, Checkpoint};
use seepsph::physics::{KIND_SOIL, KIND_WATER};
use seepsph::sim;
use seepsph::solver::Solver;
use seepsph::solver::StepError;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn newest(dir: &Path) -> Checkpoint {
    checkpoint::newest_valid(dir).expect("a valid checkpoint").1
}

const CASE: &str = "cases/hydrostatic.toml";

/// `run CASE --steps N` into `dir` with `extra`, expecting exit 0.
fn run_steps(dir: &Path, backend: &str, steps: u64, extra: &[&str]) {
    let n = steps.to_string();
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "run",
        CASE,
        "--backend",
        backend,
        "--steps",
        &n,
        "--out",
        d,
        "--threads",
        "2",
    ];
    args.extend_from_slice(extra);
    let out = seepsph(&args);
    assert_code(&out, 0, &format!("run {args:?}"));
}

fn resume(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", "--resume", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    seepsph(&args)
}

/// N steps + resume to 2N is bit-identical to 2N steps: the final checkpoints hold the same
/// solver state (every particle field, in solver order, time, step, dt stats / GPU clock), and
/// series.csv, the PVD collection and the VTU files are the same (no duplicate, no gap).
fn resume_is_exact(backend: &str, n: u64, frames: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("split"), tmp.path().join("whole"));
    let mut extra = vec!["--checkpoint-every", "0"];
    extra.extend_from_slice(frames);
    run_steps(&a, backend, n, &extra);
    let first = newest(&a);
    assert_eq!(first.solver.steps, n);
    let total = (2 * n).to_string();
    let out = resume(&a, &["--steps", &total]);
    assert_code(&out, 0, "resume");
    assert!(
        text(&out.stderr).contains("resuming"),
        "{}",
        text(&out.stderr)
    );
    run_steps(&b, backend, 2 * n, &extra);
    let (ca, cb) = (newest(&a), newest(&b));
    assert_eq!(ca.solver.steps, 2 * n);
    assert_eq!(ca.solver.backend, backend);
    assert!(
        ca.solver == cb.solver,
        "resumed state differs from the uninterrupted one (t {} vs {})",
        ca.solver.time,
        cb.solver.time
    );
    assert_eq!(ca.cursor.next_out, cb.cursor.next_out);
    let series = |d: &Path| std::fs::read_to_string(d.join("series.csv")).unwrap();
    assert_eq!(series(&a), series(&b), "series.csv");
    let (sa, sb) = (summary(&a), summary(&b));
    assert_eq!(sa["steps"], sb["steps"]);
    assert_eq!(sa["t_end"], sb["t_end"]);
    assert_eq!(sa["dt_min"], sb["dt_min"]);
    assert_eq!(sa["dt_max"], sb["dt_max"]);
    assert_eq!(sa["status"], "ok");
    if frames.contains(&"--vtk") {
        let pvd = |d: &Path| std::fs::read_to_string(d.join("particles.pvd")).unwrap();
        assert_eq!(pvd(&a), pvd(&b), "particles.pvd");
        let list = |d: &Path| {
            let mut v: Vec<String> = std::fs::read_dir(d.join("particles"))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        assert_eq!(list(&a), list(&b));
        for name in list(&a) {
            let f = |d: &Path| std::fs::read(d.join("particles").join(&name)).unwrap();
            assert!(f(&a) == f(&b), "{name} differs");
        }
    }
    if frames.contains(&"--frame-every") {
        let list = |d: &Path| {
            let mut v: Vec<String> = std::fs::read_dir(d.join("frames"))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        assert_eq!(list(&a), list(&b), "frames");
        assert!(list(&a).len() > 3);
        let gif = |d: &Path| std::fs::read(d.join("failure.gif")).unwrap();
        assert!(
            gif(&a) == gif(&b),
            "failure.gif has every frame once, in order"
        );
    }
}

/// `kill -9` at arbitrary moments never leaves a half-written checkpoint, summary.json,
/// frame or VTU file under its real name; series.csv holds whole rows but for at most a cut
/// last line.
#[test]
fn kill_9_leaves_only_whole_files() {
    for delay_ms in [0u64, 370, 1300] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let mut child = bin()
            .args(["run", CASE, "--backend", "cpu", "--steps", "100000000"])
            .args(["--checkpoint-every", "0", "--frame-every", "0.02", "--vtk"])
            .args(["--frame-width", "200", "--out", dir.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        // The first row and its checkpoint are there.
        while checkpoint::list(dir).is_empty() {
            assert!(t0.elapsed() < Duration::from_secs(120), "run did not start");
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        for (_, p) in checkpoint::list(dir) {
            Checkpoint::read(&p).unwrap_or_else(|e| panic!("{delay_ms} ms: {e}"));
        }
        assert!(!checkpoint::list(dir).is_empty());
        if let Ok(t) = std::fs::read_to_string(dir.join("summary.json")) {
            serde_json::from_str::<Value>(&t).expect("summary.json is whole");
        }
        for e in std::fs::read_dir(dir.join("frames")).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "png") {
                image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            }
        }
        for e in std::fs::read_dir(dir.join("particles")).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "vtu") {
                seepsph::output::vtk::read_vtu(&p)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            }
        }
        seepsph::output::vtk::read_pvd(&dir.join("particles.pvd")).expect("pvd is whole");
        let series = std::fs::read_to_string(dir.join("series.csv")).unwrap();
        let lines: Vec<&str> = series.lines().collect();
        let whole = if series.ends_with('\n') {
            &lines[1..]
        } else {
            &lines[1..lines.len() - 1]
        };
        for l in whole {
            assert_eq!(
                l.split(',').count(),
                seepsph::output::SERIES_COLUMNS.len(),
                "{l}"
            );
        }
        // And the killed run resumes from its newest checkpoint.
        let ck = newest(dir);
        let target = (ck.solver.steps + 10).to_string();
        let out = resume(dir, &["--steps", &target]);
        assert_code(&out, 0, "resume after kill -9");
    }
}

#[test]
fn cpu_resume_is_bit_identical() {
    // 170 steps: past three reorderings (every 50 steps) and an output row (0.02 s, about
    // 162 steps); the resumed half starts between rows.
    resume_is_exact("cpu", 170, &["--vtk", "--frame-every", "0.01"]);
}

#[test]
fn gpu_resume_is_bit_identical() {
    // 100 steps: more than one 64-step batch on each side, an odd split of the ping-pong.
    resume_is_exact("gpu", 100, &["--vtk"]);
}

/// The two tests above run the default staggered leapfrog, which carries its rates from one
/// step to the next in the checkpoint; the predictor-corrector carries none.
#[test]
fn predictor_corrector_resume_is_bit_identical_on_both_backends() {
    let pc = ["--set", "run.integrator=predictor_corrector"];
    resume_is_exact("cpu", 170, &pc);
    resume_is_exact("gpu", 100, &pc);
}

/// The leapfrog carries the same rates as the staggered leapfrog.
#[test]
fn leapfrog_resume_is_bit_identical_on_both_backends() {
    let leapfrog = ["--set", "run.integrator=leapfrog"];
    resume_is_exact("cpu", 170, &leapfrog);
    resume_is_exact("gpu", 100, &leapfrog);
}

/// A checkpoint from before the leapfrog became the default (its run options name no
/// integrator and no cfl, its case text has neither) ran the predictor-corrector at cfl 0.2:
/// it resumes with them, bit-identical to an uninterrupted run with them, and its summary
/// names the scheme. One from 2026-12-23 to 12-25 records the leapfrog but no cfl: it
/// resumes with the leapfrog at 0.2 (the default then; 0.4 since).
#[test]
fn an_older_checkpoint_resumes_with_the_scheme_and_cfl_it_ran() {
    for (recorded, scheme) in [
        (None, "predictor_corrector"),
        (Some("leapfrog"), "leapfrog"),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (tmp.path().join("old"), tmp.path().join("whole"));
        let then = [
            "--checkpoint-every".to_string(),
            "0".into(),
            "--set".into(),
            format!("run.integrator={scheme}"),
            "--set".into(),
            "run.cfl=0.2".into(),
        ];
        let then: Vec<&str> = then.iter().map(String::as_str).collect();
        run_steps(&a, "cpu", 120, &then);
        // Make it an older checkpoint: the case text as in the file, no sets, no cfl.
        let (path, mut ck, _) = checkpoint::newest_valid(&a).unwrap();
        let mut spec: Value = serde_json::from_str(&ck.spec).unwrap();
        let file_text = std::fs::read_to_string(root().join(CASE)).unwrap();
        assert!(
            !file_text.contains("integrator") && !file_text.contains("cfl"),
            "the case file names no integrator and no cfl"
        );
        spec["case_text"] = Value::String(file_text);
        spec["set"] = Value::Array(vec![]);
        let o = spec.as_object_mut().unwrap();
        o.remove("cfl");
        match recorded {
            Some(r) => {
                o.insert("integrator".into(), Value::String(r.into()));
            }
            None => {
                o.remove("integrator");
            }
        }
        ck.spec = spec.to_string();
        std::fs::write(&path, ck.to_bytes()).unwrap();
        let out = resume(&a, &["--steps", "240"]);
        assert_code(&out, 0, "resume of the older checkpoint");
        run_steps(&b, "cpu", 240, &then);
        let (ca, cb) = (newest(&a), newest(&b));
        assert!(
            ca.solver == cb.solver,
            "the older checkpoint did not resume with the {scheme} at cfl 0.2"
        );
        assert_eq!(summary(&a)["integrator"], scheme);
        let spec: Value = serde_json::from_str(&ca.spec).unwrap();
        assert_eq!(spec["integrator"], scheme, "recorded from now on");
        assert_eq!(spec["cfl"], 0.2, "recorded from now on");
    }
}

/// The checksum catches cut and flipped bytes, everywhere in the file.
#[test]
fn damaged_checkpoints_are_detected() {
    let tmp = tempfile::tempdir().unwrap();
    run_steps(tmp.path(), "cpu", 30, &[]);
    let path = checkpoint::list(tmp.path()).pop().unwrap().1;
    let good = std::fs::read(&path).unwrap();
    assert!(Checkpoint::from_bytes(&good).is_ok());
    for cut in [0, 7, 23, good.len() / 2, good.len() - 1] {
        let e = Checkpoint::from_bytes(&good[..cut]).unwrap_err();
        assert!(
            e.contains("short") || e.contains("truncated"),
            "cut at {cut}: {e}"
        );
    }
    let mut at = 0;
    while at < good.len() {
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        assert!(
            Checkpoint::from_bytes(&bad).is_err(),
            "flip at byte {at} not detected"
        );
        at += 997;
    }
}

/// A damaged newest checkpoint is skipped with a warning; the older one resumes, and the
/// result is still exact.
#[test]
fn resume_falls_back_to_the_previous_checkpoint() {
    for damage in ["cut", "flip"] {
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
        // Rows every ~162 steps: checkpoints at 162 and 324, and the final one at 340.
        run_steps(&a, "cpu", 340, &["--checkpoint-every", "0"]);
        let list = checkpoint::list(&a);
        assert_eq!(
            list.iter().map(|x| x.0).collect::<Vec<_>>(),
            vec![324, 340],
            "the last two are kept"
        );
        let newest_path = &list[1].1;
        let mut bytes = std::fs::read(newest_path).unwrap();
        if damage == "cut" {
            bytes.truncate(bytes.len() - 100);
        } else {
            let k = bytes.len() / 3;
            bytes[k] ^= 0xff;
        }
        std::fs::write(newest_path, &bytes).unwrap();
        let out = resume(&a, &["--steps", "400"]);
        assert_code(&out, 0, "resume past a damaged checkpoint");
        let err = text(&out.stderr);
        assert!(
            err.contains("warning: skipping damaged checkpoint"),
            "{err}"
        );
        assert!(err.contains("checkpoint.000000000340.bin"), "{err}");
        assert!(err.contains("step 324"), "{err}");
        run_steps(&b, "cpu", 400, &["--checkpoint-every", "0"]);
        assert!(newest(&a).solver == newest(&b).solver, "{damage}");
        let series = |d: &Path| std::fs::read_to_string(d.join("series.csv")).unwrap();
        assert_eq!(series(&a), series(&b), "{damage}");
    }
}

#[test]
fn resume_refuses_changed_options_and_missing_checkpoints() {
    let tmp = tempfile::tempdir().unwrap();
    let out = resume(tmp.path(), &[]);
    assert_code(&out, 2, "no checkpoint");
    assert!(
        text(&out.stderr).contains("no checkpoint in"),
        "{}",
        text(&out.stderr)
    );
    run_steps(tmp.path(), "cpu", 10, &[]);
    let out = resume(tmp.path(), &["--dx", "0.02"]);
    assert_code(&out, 2, "--dx with --resume");
    assert!(text(&out.stderr).contains("--dx cannot be given with --resume"));
    for bad in ["-1", "nan", "inf"] {
        let d = tmp.path().join("x");
        let out = seepsph(&[
            "run",
            CASE,
            "--checkpoint-every",
            bad,
            "--out",
            d.to_str().unwrap(),
        ]);
        assert_code(&out, 2, "bad --checkpoint-every");
        assert!(
            text(&out.stderr).contains("`--checkpoint-every` = "),
            "{}",
            text(&out.stderr)
        );
    }
    let out = resume(tmp.path(), &["--steps", "5"]);
    assert_code(&out, 2, "--steps before the checkpoint");
    assert!(text(&out.stderr).contains("is before the checkpoint (step 10)"));
    for p in checkpoint::list(tmp.path()) {
        std::fs::write(&p.1, b"SEEPCKPT garbage").unwrap();
    }
    let out = resume(tmp.path(), &[]);
    assert_code(&out, 2, "all damaged");
    assert!(
        text(&out.stderr).contains("no valid checkpoint"),
        "{}",
        text(&out.stderr)
    );
}

fn series_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("series.csv"))
        .map(|s| s.lines().count())
        .unwrap_or(0)
}

/// A real SIGINT / SIGTERM: the run stops after its current step, writes a checkpoint and
/// summary.json with status "interrupted", exits 3, and resumes.
#[test]
fn signal_stops_with_checkpoint_and_resumes() {
    // On the GPU the run stops at the end of the current batch (at most 64 steps).
    for (sig, backend) in [("INT", "cpu"), ("TERM", "cpu"), ("INT", "gpu")] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let child = bin()
            .args([
                "run",
                CASE,
                "--backend",
                backend,
                "--steps",
                "100000000",
                "--threads",
                "2",
            ])
            .args(["--out", dir.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while series_rows(dir) < 3 {
            assert!(t0.elapsed() < Duration::from_secs(120), "run did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        let st = Command::new("kill")
            .args([&format!("-{sig}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let out = child.wait_with_output().unwrap();
        assert_code(&out, 3, &format!("SIG{sig} on {backend}"));
        let s = summary(dir);
        assert_eq!(s["status"], "interrupted");
        let steps = s["steps"].as_u64().unwrap();
        assert!(steps > 0);
        let ck = newest(dir);
        assert_eq!(
            ck.solver.steps, steps,
            "the checkpoint is the interrupted state"
        );
        assert_eq!(ck.solver.backend, backend);
        assert!(
            text(&out.stderr).contains("--resume"),
            "{}",
            text(&out.stderr)
        );
        // No temporary file is left behind.
        for e in std::fs::read_dir(dir).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.ends_with(".tmp"), "{name} left");
        }
        let target = (steps + 20).to_string();
        let out = resume(dir, &["--steps", &target]);
        assert_code(&out, 0, "resume after signal");
        assert_eq!(summary(dir)["status"], "ok");
        assert_eq!(summary(dir)["steps"].as_u64(), Some(steps + 20));
        // series.csv: whole lines, steps strictly increasing, one header.
        let series = std::fs::read_to_string(dir.join("series.csv")).unwrap();
        let steps_col: Vec<u64> = series
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
            .collect();
        assert!(steps_col.windows(2).all(|w| w[0] < w[1]), "{steps_col:?}");
        assert_eq!(*steps_col.last().unwrap(), steps + 20);
    }
}

/// A second Ctrl-C exits at once with 130, without waiting for the checkpoint.
#[test]
fn second_signal_exits_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // Frames every 0.5 ms: once 30 are written, the clean stop after the first signal
    // includes encoding failure.gif from them (about 50 ms a frame), so the second signal,
    // 200 ms later, always arrives before the run could exit on its own.
    let child = bin()
        .args(["run", CASE, "--backend", "cpu", "--steps", "100000000"])
        .args(["--frame-every", "0.0005", "--frame-width", "1600"])
        .args(["--out", dir.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let frames = |d: &Path| std::fs::read_dir(d.join("frames")).map_or(0, |r| r.count());
    while frames(dir) < 30 {
        assert!(t0.elapsed() < Duration::from_secs(240), "run did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    Command::new("sh")
        .args([
            "-c",
            &format!("kill -INT {pid}; sleep 0.2; kill -INT {pid}"),
        ])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_code(&out, 130, "second Ctrl-C");
    assert!(
        text(&out.stderr).contains("second signal"),
        "{}",
        text(&out.stderr)
    );
}

// ---------------------------------------------------------------------------------------------
// Blow-up checks.

fn hydro_solver() -> (seepsph::case::CaseFile, sim::Setup, CpuSolver) {
    hydro_solver_with(|_| {})
}

/// `hydro_solver` with the case changed first.
fn hydro_solver_with(
    tweak: impl FnOnce(&mut seepsph::case::CaseFile),
) -> (seepsph::case::CaseFile, sim::Setup, CpuSolver) {
    let mut c = seepsph::case::load_validated(&root().join(CASE)).unwrap();
    tweak(&mut c);
    let s = sim::setup(&c);
    let solver = CpuSolver::new(s.params, s.state.clone());
    (c, s, solver)
}

fn first_water(st: &seepsph::state::State) -> usize {
    st.kind.iter().position(|&k| k == KIND_WATER).unwrap()
}

#[test]
fn density_out_of_range_stops_naming_the_particle() {
    for factor in [1.3f32, 0.7] {
        let (_, s, mut solver) = hydro_solver();
        let i = first_water(&solver.state) + 7;
        solver.state.rho[i] = factor * s.params.rho0_w;
        let id = solver.state.id[i] as usize;
        let e = seepsph::solver::check_state(&solver.state, &s.params, 4, 0.5).unwrap_err();
        match &e {
            StepError::Density {
                step: 4,
                id: got,
                kind: "water",
                ..
            } => assert_eq!(*got, id),
            other => panic!("expected Density, got {other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("water particle {id} has density")),
            "{msg}"
        );
        assert!(
            msg.contains("outside the sane range [800.0, 1250.0]"),
            "{msg}"
        );
    }
    // In range: no error (the limits are not tighter than a run at rest needs).
    let (_, s, solver) = hydro_solver();
    assert!(seepsph::solver::check_state(&solver.state, &s.params, 0, 0.0).is_ok());
}

#[test]
fn dt_collapse_stops_naming_the_particle() {
    let (_, s, mut solver) = hydro_solver();
    let i = first_water(&solver.state) + 11;
    // |v| = 5000 c0: the CFL step drops 5000-fold, below the floor (1/1000 of dt at rest).
    solver.state.vel[i] = glam::Vec2::new(5000.0 * s.params.c_w, 0.0);
    // Free water moves with its velocity: u = v (the evaluation's transport pass sets it so).
    solver.state.vel_adv[i] = solver.state.vel[i];
    let id = solver.state.id[i] as usize;
    let before = solver.state.clone();
    match solver.step(f64::INFINITY) {
        Err(StepError::DtCollapse {
            id: got,
            kind: "water",
            dt,
            floor,
            step: 0,
            ..
        }) => {
            assert_eq!(got, id);
            assert!(dt < floor);
        }
        other => panic!("expected DtCollapse, got {other:?}"),
    }
    // Refused before integrating: the state is still the last good one (in cell order).
    assert_eq!(solver.state.by_id(), before.by_id());
    assert_eq!(solver.steps, 0);
    // A healthy step is far above the floor.
    let (_, s, mut ok) = hydro_solver();
    let dt = ok.step(f64::INFINITY).unwrap();
    let floor = seepsph::solver::dt_floor(&s.params, seepsph::solver::phases(&s.state));
    assert!(dt > 500.0 * floor, "dt {dt} floor {floor}");
}

/// A CPU solver that corrupts one particle once it passes `at_step`: the run loop must stop
/// with the step, time, particle id and kind, and keep the last good state as a checkpoint
/// (and `last_good.vtu`) that passes the checks.
struct Saboteur {
    inner: CpuSolver,
    at_step: u64,
    how: &'static str,
}

impl Solver for Saboteur {
    fn advance(&mut self, target: f64, max_steps: u64) -> Result<(), StepError> {
        while self.inner.time < target && self.inner.steps < max_steps {
            if self.inner.steps == self.at_step {
                let st = &mut self.inner.state;
                let i = st.id.iter().position(|&id| id == 5).unwrap();
                match self.how {
                    "nan" => st.vel[i].x = f32::NAN,
                    "left" => st.pos[i].y = 1.0e3,
                    "density" => st.rho[i] *= 2.0,
                    _ => st.vel[i].x = 1.0e8,
                }
            }
            self.inner.step(target - self.inner.time)?;
        }
        Ok(())
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    fn dt_stats(&self) -> (f64, f64, f64) {
        self.inner.dt_stats()
    }
    fn state(&mut self) -> &seepsph::state::State {
        self.inner.state()
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn adapter(&self) -> seepsph::output::Adapter {
        self.inner.adapter()
    }
    fn snapshot(&mut self) -> checkpoint::SolverSnapshot {
        self.inner.snapshot()
    }
    fn restore(&mut self, s: &checkpoint::SolverSnapshot) -> Result<(), String> {
        Solver::restore(&mut self.inner, s)
    }
    fn pass_times(&mut self, reps: u32) -> Result<Vec<f64>, StepError> {
        Ok(self.inner.pass_times(reps))
    }
}

#[test]
fn blow_ups_stop_with_the_last_good_state_saved() {
    for (how, expect) in [
        ("nan", "non-finite"),
        ("left", "left the tank"),
        ("density", "outside the sane range"),
        ("dt", "the time step collapsed"),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        // The step and time below are those of cfl 0.2 (the default until 2026-12-25).
        let (c, s, inner) = hydro_solver_with(|c| c.run.cfl = 0.2);
        let mut solver = Saboteur {
            inner,
            at_step: 200,
            how,
        };
        let r = {
            let mut o = sim::RunOptions::new(
                &c,
                Path::new(CASE),
                s.derived.clone(),
                &s.params,
                sim::RunLimits {
                    t_end: 1.0,
                    max_steps: 400,
                },
                tmp.path(),
            );
            o.control = sim::Control {
                checkpoint_every: Some(1e9), // only the final (last good) one
                spec: "{}".into(),
                resume: None,
                run_id: None,
            };
            sim::run(&mut solver, o)
        }
        .unwrap();
        let e = r.error.expect("the run must fail").to_string();
        assert!(e.contains(expect), "{how}: {e}");
        if how != "nan" {
            assert!(
                e.contains("water particle 5 "),
                "{how}: names the particle: {e}"
            );
        } else {
            // NaN spreads to the neighbours within the step; the first one found is named.
            assert!(
                e.contains("water particle "),
                "{how}: names the particle: {e}"
            );
        }
        assert!(e.starts_with("step 20"), "{how}: names the step: {e}");
        assert!(e.contains("t = 0.02"), "{how}: names the time: {e}");
        assert_eq!(summary(tmp.path())["status"], e.as_str());
        // The last good state: the row at t = 0.02 s (step 162), before the sabotage.
        let ck = newest(tmp.path());
        assert_eq!(ck.solver.steps, 162, "{how}");
        assert!((ck.solver.time - 0.02).abs() < 1e-12);
        assert!(seepsph::solver::check_state(&ck.solver.state, &s.params, 0, 0.0).is_ok());
        let (st, meta) = seepsph::output::vtk::read_vtu(&tmp.path().join("last_good.vtu")).unwrap();
        assert_eq!(st.len(), s.state.len());
        assert_eq!(meta.time, ck.solver.time);
        if how == "left" {
            // The user can draw it: `seepsph render DIR --pvd DIR/last_good.pvd`.
            let d = tmp.path();
            let out = seepsph(&[
                "render",
                d.to_str().unwrap(),
                "--pvd",
                d.join("last_good.pvd").to_str().unwrap(),
                "--frame-width",
                "200",
            ]);
            assert_code(&out, 0, "render the last good state");
            assert!(d.join("frames/frame_000000.png").exists());
        }
        // And it can be resumed: it runs into the same (deterministic) state again.
        let mut again = CpuSolver::new(s.params, s.state.clone());
        Solver::restore(&mut again, &ck.solver).unwrap();
        assert_eq!(again.steps, 162);
    }
}

#[test]
fn soil_density_is_checked_against_the_soil_rest_density() {
    let c = seepsph::case::load_validated(&root().join("cases/quicksand.toml")).unwrap();
    let s = sim::setup(&c);
    assert!(seepsph::solver::check_state(&s.state, &s.params, 0, 0.0).is_ok());
    let mut st = s.state.clone();
    let i = st.kind.iter().position(|&k| k == KIND_SOIL).unwrap();
    st.rho[i] = 1.3 * s.params.rho0_s;
    let e = seepsph::solver::check_state(&st, &s.params, 0, 0.0).unwrap_err();
    assert!(matches!(e, StepError::Density { kind: "soil", .. }), "{e}");
}

// ---------------------------------------------------------------------------------------------
// GPU faults: a lost device and a validation error are one clear error naming the adapter and
// what to try, never a panic.

fn gpu_solver() -> seepsph::gpu::solver::GpuSolver {
    let c = seepsph::case::load_validated(&root().join(CASE)).unwrap();
    let s = sim::setup(&c);
    seepsph::gpu::solver::GpuSolver::new(Default::default(), s.params, s.state)
        .unwrap_or_else(|e| panic!("GPU test needs an adapter: {e}"))
}

#[track_caller]
fn assert_clear_gpu_error(r: Result<(), StepError>, what: &str, adapter: &str) {
    match r {
        Err(e @ StepError::Gpu { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains(what), "{msg}");
            assert!(msg.contains(adapter), "names the adapter: {msg}");
            assert!(msg.contains("--backend cpu"), "says what to try: {msg}");
        }
        other => panic!("expected a GPU error, got {other:?}"),
    }
}

#[test]
fn gpu_device_loss_is_a_clear_error() {
    let mut s = gpu_solver();
    s.advance(1e-3, 5).unwrap();
    let adapter = s.ctx.summary.name.clone();
    s.ctx.device.destroy();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| s.advance(1.0, 100)));
    let r = r.expect("must not panic on a lost device");
    assert_clear_gpu_error(r, "lost", &adapter);
}

#[test]
fn gpu_validation_error_is_a_clear_error() {
    let mut s = gpu_solver();
    s.advance(1e-3, 5).unwrap();
    let adapter = s.ctx.summary.name.clone();
    // An invalid buffer (MAP_READ with STORAGE is not allowed): wgpu's default handler would
    // panic; the solver's handler reports it at the next batch.
    let _bad = s.ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    assert_clear_gpu_error(s.advance(1.0, 100), "validation", &adapter);
}

#[test]
fn gpu_too_large_case_is_refused_before_allocation_by_the_binary() {
    // A case of twice the particles the adapter the binary picks can hold (its own storage
    // binding and buffer limits, 16 bytes a particle): a water block at dx = 1 mm.
    let opts = seepsph::gpu::ContextOptions {
        backend: std::env::var("WGPU_BACKEND").ok(),
        ..Default::default()
    };
    let backends = seepsph::gpu::adapters::parse_backends(opts.backend.as_deref()).unwrap();
    let (_instance, adapters) = seepsph::gpu::adapters::enumerate(backends);
    let (_, picked) = seepsph::gpu::adapters::list_adapters(&opts).unwrap();
    let limits = adapters[picked.expect("GPU test needs an adapter")].limits();
    let max_bytes = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let holds = max_bytes / seepsph::gpu::context::BYTES_PER_PARTICLE_MAX;
    let want = 2 * holds + 1_000_000;
    let dx = 0.001f64;
    let side = ((want as f64).sqrt() * dx).ceil();
    eprintln!("adapter holds {holds} particles; case of about {want} ({side} m square)");
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("big.toml");
    std::fs::write(
        &case,
        format!(
            r#"
name = "big"
[tank]
width = {side}
height = {side}
[resolution]
dx = {dx}
[water]
sound_speed = 20.0
regions = [ {{ x = [0.0, {side}], y = [0.0, {side}] }} ]
[run]
t_end = 1.0
max_particles = {}
"#,
            4 * want
        ),
    )
    .unwrap();
    let t0 = Instant::now();
    let out = seepsph(&[
        "run",
        case.to_str().unwrap(),
        "--backend",
        "gpu",
        "--steps",
        "1",
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    let err = text(&out.stderr);
    assert_code(&out, 2, "too large");
    // Refused from the estimate, before the particles (twice what the adapter holds) were
    // built.
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t0.elapsed()
    );
    assert!(err.contains("holds at most"), "{err}");
    assert!(err.contains("use a coarser dx or another adapter"), "{err}");
}

#[test]
fn gpu_dt_collapse_stops_naming_the_particle() {
    let c = seepsph::case::load_validated(&root().join(CASE)).unwrap();
    let s = sim::setup(&c);
    let mut g = seepsph::gpu::solver::GpuSolver::new(Default::default(), s.params, s.state.clone())
        .unwrap_or_else(|e| panic!("GPU test needs an adapter: {e}"));
    let mut st = s.state.clone();
    let i = first_water(&st) + 11;
    st.vel[i] = glam::Vec2::new(5000.0 * s.params.c_w, 0.0);
    let snap = checkpoint::SolverSnapshot {
        state: st,
        ..g.snapshot()
    };
    g.restore(&snap).unwrap();
    match g.advance(0.02, 1000) {
        Err(StepError::DtCollapse {
            id,
            kind: "water",
            dt,
            floor,
            ..
        }) => {
            assert_eq!(id, s.state.id[i] as usize);
            assert!(dt < floor);
        }
        other => panic!("expected DtCollapse, got {other:?}"),
    }
}
