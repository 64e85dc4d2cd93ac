//! Every VTU and PVD a run writes opens in the readers users have: VTK's own XML reader
//! (Debian's python3-vtk9, what ParaView builds on) and meshio. Each shipped case runs three
//! steps with `--vtk` (VTU files at t = 0 and at the end, and particles.pvd), and a run that
//! blows up writes last_good.vtu/.pvd; every file is read by both, with every point array.
//! scripts/test.sh installs python3-vtk9 and meshio and names their interpreters
//! (`SEEPSPH_VTK_PYTHON`, default /usr/bin/python3; `SEEPSPH_PYTHON`, default python3).

mod common;
use common::{assert_code, bin, root, text};
use seepsph::output::vtk::POINT_ARRAYS;
use std::path::{Path, PathBuf};

/// VTK: the PVD parsed with VTK's XML parser, each data set it lists read with
/// vtkXMLUnstructuredGridReader. Prints, per VTU, the points and the arrays with their
/// tuple counts as JSON.
const VTK_SCRIPT: &str = r#"
import json, os, sys
import vtk
out = {}
for pvd in sys.argv[1:]:
    p = vtk.vtkXMLDataParser()
    p.SetFileName(pvd)
    if not p.Parse():
        raise SystemExit("VTK cannot parse " + pvd)
    root = p.GetRootElement()
    coll = root.FindNestedElementWithName("Collection")
    files = []
    for i in range(coll.GetNumberOfNestedElements()):
        e = coll.GetNestedElement(i)
        files.append(os.path.join(os.path.dirname(pvd), e.GetAttribute("file")))
    for f in files:
        r = vtk.vtkXMLUnstructuredGridReader()
        r.SetFileName(f)
        r.Update()
        g = r.GetOutput()
        pd = g.GetPointData()
        arrays = {pd.GetArrayName(k): pd.GetArray(k).GetNumberOfTuples()
                  for k in range(pd.GetNumberOfArrays())}
        out[f] = {"points": g.GetNumberOfPoints(), "arrays": arrays}
print(json.dumps(out))
"#;

/// meshio: the PVD's data sets (parsed with the standard library) read with meshio.
const MESHIO_SCRIPT: &str = r#"
import json, os, sys
import xml.etree.ElementTree as ET
import meshio
out = {}
for pvd in sys.argv[1:]:
    for e in ET.parse(pvd).getroot().iter("DataSet"):
        f = os.path.join(os.path.dirname(pvd), e.get("file"))
        m = meshio.read(f)
        out[f] = {"points": int(len(m.points)),
                  "arrays": {k: int(len(v)) for k, v in m.point_data.items()}}
print(json.dumps(out))
"#;

fn python(
    var: &str,
    default: &str,
    script: &str,
    pvds: &[PathBuf],
    what: &str,
) -> serde_json::Value {
    let py = std::env::var(var).unwrap_or_else(|_| default.into());
    let out = std::process::Command::new(&py)
        .arg("-c")
        .arg(script)
        .args(pvds)
        .output()
        .unwrap_or_else(|e| panic!("{what} needs {py} ({var}; scripts/test.sh sets it): {e}"));
    assert!(
        out.status.success(),
        "{what} ({py}) failed (scripts/test.sh installs it): {}",
        text(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("reader output is JSON")
}

/// The number of points a VTU says it holds.
fn points_in(vtu: &Path) -> u64 {
    let b = std::fs::read(vtu).unwrap();
    let head = String::from_utf8_lossy(&b[..b.len().min(4096)]).into_owned();
    let i = head.find("NumberOfPoints=\"").expect("NumberOfPoints") + 16;
    head[i..].split('"').next().unwrap().parse().unwrap()
}

fn check_reader(name: &str, got: &serde_json::Value, files: &[PathBuf]) {
    for f in files {
        let key = f.display().to_string();
        let r = got
            .get(&key)
            .unwrap_or_else(|| panic!("{name} did not read {key}: {got}"));
        let n = points_in(f);
        assert!(n > 0, "{key} holds no points");
        assert_eq!(
            r["points"].as_u64(),
            Some(n),
            "{name}: points of {key}: {r}"
        );
        for (array, _) in POINT_ARRAYS {
            assert_eq!(
                r["arrays"][*array].as_u64(),
                Some(n),
                "{name}: array {array} of {key}: {r}"
            );
        }
    }
}

/// Runs whose VTU/PVD files the readers are given: (pvd files, vtu files).
fn outputs(tmp: &Path) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let mut pvds = Vec::new();
    let mut vtus = Vec::new();
    let mut cases: Vec<PathBuf> = std::fs::read_dir(root().join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 6, "the shipped cases: {cases:?}");
    for case in &cases {
        let out = tmp.join(case.file_stem().unwrap());
        let o = bin()
            .args(["run", case.to_str().unwrap(), "--steps", "3", "--vtk"])
            .args(["--frame-every", "0", "--backend", "cpu", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert_code(&o, 0, &format!("run {}", case.display()));
        pvds.push(out.join("particles.pvd"));
    }
    // A failed run's last good state: the dam break at cfl = 0.99 blows up after about
    // 1,300 steps (0.36 s), past its first series rows.
    let text_db = std::fs::read_to_string(root().join("cases/dam_break.toml")).unwrap();
    let blow_up = tmp.join("blow_up.toml");
    std::fs::write(&blow_up, text_db.replacen("[run]", "[run]\ncfl = 0.99", 1)).unwrap();
    let out = tmp.join("blow_up");
    let o = bin()
        .args([
            "run",
            blow_up.to_str().unwrap(),
            "--steps",
            "3000",
            "--backend",
            "cpu",
        ])
        .args(["--checkpoint-every", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_code(&o, 1, "the dam break at cfl 0.99 blows up");
    pvds.push(out.join("last_good.pvd"));
    for pvd in &pvds {
        let xml = std::fs::read_to_string(pvd).unwrap();
        for part in xml.split("file=\"").skip(1) {
            vtus.push(pvd.parent().unwrap().join(part.split('"').next().unwrap()));
        }
    }
    (pvds, vtus)
}

#[test]
fn every_vtu_and_pvd_opens_in_vtk_and_meshio() {
    let tmp = tempfile::tempdir().unwrap();
    let (pvds, vtus) = outputs(tmp.path());
    assert!(vtus.len() >= 2 * (pvds.len() - 1), "{vtus:?}");
    let vtk = python(
        "SEEPSPH_VTK_PYTHON",
        "/usr/bin/python3",
        VTK_SCRIPT,
        &pvds,
        "VTK",
    );
    check_reader("VTK", &vtk, &vtus);
    let meshio = python("SEEPSPH_PYTHON", "python3", MESHIO_SCRIPT, &pvds, "meshio");
    check_reader("meshio", &meshio, &vtus);
    eprintln!(
        "{} VTU files of {} collections read by VTK and meshio",
        vtus.len(),
        pvds.len()
    );
}

/// scripts/paraview_views.py opens a flagship run and saves its six views, when a ParaView
/// is named by SEEPSPH_PVPYTHON (e.g. "xvfb-run -a pvpython": Debian's python3-paraview and
/// xvfb; not installed by scripts/test.sh, ParaView is 440 MB). Without it the test says so
/// and checks nothing.
#[test]
fn paraview_script_saves_the_views() {
    let Ok(pv) = std::env::var("SEEPSPH_PVPYTHON") else {
        eprintln!("skipped: SEEPSPH_PVPYTHON not set (docs/testing.md)");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("k");
    let o = bin()
        .args([
            "run",
            "cases/kodaka2001.toml",
            "--dx",
            "0.02",
            // a pile of two columns at this dx
            "--set",
            "sheet_pile_problem.pile_thickness=0.04",
            "--t-end",
            "0.1",
        ])
        .args([
            "--frame-every",
            "0.05",
            "--vtk",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_code(&o, 0, "run --vtk");
    let png = tmp.path().join("views.png");
    let words: Vec<&str> = pv.split_whitespace().collect();
    // Xvfb under xvfb-run sometimes refuses the first connection (measured: 1 start in 3):
    // up to three tries.
    let mut last = String::new();
    for _ in 0..3 {
        let o = std::process::Command::new(words[0])
            .args(&words[1..])
            .arg(root().join("scripts/paraview_views.py"))
            .arg(&out)
            .arg("--screenshot")
            .arg(&png)
            .output()
            .unwrap();
        last = text(&o.stdout);
        if o.status.success() {
            break;
        }
    }
    assert!(last.contains("6 views"), "{last}");
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (1800, 900));
}
