//! The renderer and the ParaView output: phase colours at known pixels of a known state, an
//! empty background, field mode and colour bar, a frame against the reference PNG in
//! tests/data (mean absolute difference), VTU files read back by an independent reader
//! (Python's meshio), the run loop's frame/VTK/GIF outputs, and `seepsph render`.
//! GPU tests fail with the no-adapter message (naming mesa-vulkan-drivers) without one.

#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read clearer here

mod common;
use common::kodaka;
use glam::Vec2;
use image::RgbaImage;
use seepsph::case::{self, CaseFile};
use seepsph::cpu::CpuSolver;
use seepsph::gpu::ContextOptions;
use seepsph::output::fields::{fields, FieldConsts};
use seepsph::output::vtk::{read_pvd, read_vtu, write_vtu, VtuMeta, POINT_ARRAYS};
use seepsph::physics::{KIND_PILE, KIND_SOIL, KIND_WALL, KIND_WATER};
use seepsph::render::fields::{self, ColorBy};
use seepsph::render::output::{FrameOptions, FrameOutput};
use seepsph::render::{FrameInfo, Layout, Rect, Renderer, Style};
use seepsph::sim::{self, RunLimits};
use seepsph::state::State;
use std::path::{Path, PathBuf};

fn renderer() -> Renderer {
    Renderer::new(&ContextOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

const DX: f64 = 0.02;
const VIEW: Rect = Rect {
    x0: 0.0,
    y0: 0.0,
    x1: 1.0,
    y1: 0.5,
};

fn fill(st: &mut State, kind: u32, x: [f64; 2], y: [f64; 2]) {
    let mut yy = y[0];
    while yy <= y[1] + 1e-9 {
        let mut xx = x[0];
        while xx <= x[1] + 1e-9 {
            st.push(Vec2::new(xx as f32, yy as f32), kind, 1000.0, [0.0; 4]);
            xx += DX;
        }
        yy += DX;
    }
}

/// Wall column at x = 0.03, soil block [0.2, 0.6] x [0.04, 0.2], water [0.4, 0.8] x
/// [0.04, 0.3] (overlapping the soil on [0.4, 0.6]), pile column at x = 0.9.
fn known_state() -> State {
    let mut st = State::default();
    fill(&mut st, KIND_WALL, [0.03, 0.03], [0.02, 0.48]);
    fill(&mut st, KIND_SOIL, [0.2, 0.6], [0.04, 0.2]);
    fill(&mut st, KIND_WATER, [0.4, 0.8], [0.04, 0.3]);
    fill(&mut st, KIND_PILE, [0.9, 0.9], [0.1, 0.4]);
    st
}

fn render(r: &mut Renderer, st: &State, style: &Style) -> RgbaImage {
    let values = if style.color_by == ColorBy::Phase {
        Vec::new()
    } else {
        fields::field_values(st, style.color_by, DX)
    };
    let info = FrameInfo {
        case: "known".into(),
        time: 0.25,
        head_difference: Some(0.1),
    };
    r.frame(st, DX, VIEW, style, &info, &values)
}

fn px(img: &RgbaImage, l: &Layout, x: f64, y: f64) -> [u8; 3] {
    let (c, r) = l.pixel_of(VIEW, x, y);
    let p = img.get_pixel(c, r).0;
    [p[0], p[1], p[2]]
}

fn close(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    (0..3).all(|k| (a[k] as i32 - b[k] as i32).abs() <= tol)
}

fn rgb(c: [u8; 4]) -> [u8; 3] {
    [c[0], c[1], c[2]]
}

#[test]
fn phase_colours_at_known_pixels_and_empty_background() {
    let mut r = renderer();
    let st = known_state();
    let style = Style {
        width: 400,
        ..Default::default()
    };
    let img = render(&mut r, &st, &style);
    let l = Layout::new(400, VIEW, ColorBy::Phase);
    assert_eq!(l.plot_h, 200, "aspect 2:1");
    assert_eq!((img.width(), img.height()), (400, l.height()));
    for (what, x, y, want, tol) in [
        ("soil", 0.3, 0.12, rgb(fields::SOIL), 1),
        ("water over soil", 0.5, 0.12, fields::water_over_soil(), 2),
        ("water over nothing", 0.7, 0.12, rgb(fields::WATER), 1),
        ("water above the soil", 0.5, 0.25, rgb(fields::WATER), 1),
        ("wall", 0.03, 0.25, rgb(fields::WALL), 1),
        ("pile", 0.9, 0.25, rgb(fields::PILE), 1),
    ] {
        let got = px(&img, &l, x, y);
        assert!(
            close(got, want, tol),
            "{what} at ({x}, {y}): {got:?}, expected {want:?}"
        );
    }
    // Water over soil is uniform: overlapping water discs are blended once per pixel.
    let a = px(&img, &l, 0.5, 0.12);
    let b = px(&img, &l, 0.51, 0.13);
    assert!(close(a, b, 0), "{a:?} vs {b:?}");
    // Empty regions: exactly the background.
    let bg = rgb(fields::BACKGROUND);
    // (The scale bar's box takes the plot's top right corner, above y = 0.42 here.)
    for (x0, x1, y0, y1) in [(0.06, 0.17, 0.05, 0.45), (0.45, 0.85, 0.33, 0.41)] {
        let (c0, r1) = l.pixel_of(VIEW, x0, y0);
        let (c1, r0) = l.pixel_of(VIEW, x1, y1);
        for row in r0..=r1 {
            for col in c0..=c1 {
                let p = img.get_pixel(col, row).0;
                assert_eq!([p[0], p[1], p[2]], bg, "background at pixel ({col}, {row})");
            }
        }
    }
    // The title strip carries text (dark pixels).
    let dark = (0..l.title_h)
        .flat_map(|y| (0..l.width).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 80)
        .count();
    assert!(dark > 50, "title text: {dark} dark pixels");
    // The scale bar: a dark bar in the top right corner's white box.
    let (c0, r0) = (l.width * 3 / 4, l.title_h);
    let dark = (r0..r0 + l.plot_h / 6)
        .flat_map(|y| (c0..l.width).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 80)
        .count();
    assert!(dark > 100, "scale bar: {dark} dark pixels");
    // The legend under the plot shows every phase colour as a swatch.
    let strip: Vec<[u8; 3]> = (l.title_h + l.plot_h..l.height())
        .flat_map(|y| (0..l.width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let p = img.get_pixel(x, y).0;
            [p[0], p[1], p[2]]
        })
        .collect();
    for (c, label) in seepsph::render::annotate::legend_entries() {
        let n = strip.iter().filter(|&&p| p == c).count();
        assert!(n >= 9, "legend swatch of {label} ({c:?}): {n} pixels");
    }
}

#[test]
fn scale_bar_lengths_are_round() {
    use seepsph::render::annotate::{scale_label, scale_length};
    for (width, want, label) in [
        (0.98, 0.1, "10 cm"),
        (1.2, 0.2, "20 cm"),
        (3.0, 0.5, "50 cm"),
        (6.0, 1.0, "1 m"),
        (0.04, 0.005, "5 mm"),
        (0.3, 0.05, "5 cm"),
    ] {
        let l = scale_length(width);
        assert!((l - want).abs() < 1e-12, "{width}: {l}");
        assert!(l <= width / 5.0 + 1e-12);
        assert_eq!(scale_label(l), label);
    }
}

#[test]
fn field_mode_colours_and_colour_bar() {
    let mut r = renderer();
    let mut st = known_state();
    // Soil displaced by 0 at x = 0.2 up to 1 cm at x = 0.6 (horizontal shear-free shift).
    for i in 0..st.len() {
        if st.kind[i] == KIND_SOIL {
            let s = (st.pos0[i].x - 0.2) / 0.4;
            st.pos[i].y += 0.01 * s;
        }
    }
    let style = Style {
        width: 400,
        color_by: ColorBy::Displacement,
        range: Some((0.0, 0.01)),
    };
    let img = render(&mut r, &st, &style);
    let l = Layout::new(400, VIEW, ColorBy::Displacement);
    assert!(l.bar_h > 0);
    assert_eq!(img.height(), l.height());
    // Left end of the soil near the colour map's low end, right end near its top.
    let lo = px(&img, &l, 0.2, 0.1);
    let hi = px(&img, &l, 0.6, 0.11);
    assert!(close(lo, rgb(fields::viridis(0.0)), 12), "{lo:?}");
    assert!(close(hi, rgb(fields::viridis(1.0)), 12), "{hi:?}");
    // The soil is drawn over the water in the soil-field modes: no blending.
    let mid = px(&img, &l, 0.5, 0.12);
    let want = rgb(fields::viridis(0.75));
    assert!(close(mid, want, 12), "{mid:?} vs {want:?}");
    // Colour bar: the map from left to right somewhere in the bar strip.
    let y = l.title_h + l.plot_h + l.bar_h / 2;
    let row: Vec<[u8; 3]> = (0..l.width).map(|x| rgb(img.get_pixel(x, y).0)).collect();
    let first = row
        .iter()
        .position(|&c| close(c, rgb(fields::viridis(0.0)), 3));
    let last = row
        .iter()
        .rposition(|&c| close(c, rgb(fields::viridis(1.0)), 3));
    assert!(
        matches!((first, last), (Some(a), Some(b)) if b > a + 100),
        "colour bar {first:?}..{last:?}"
    );
}

#[test]
fn shear_strain_of_a_simple_shear() {
    let mut st = known_state();
    // Simple shear x += g (y - y0), engineering shear strain ~ g for small g.
    let g = 0.02f32;
    for i in 0..st.len() {
        if st.kind[i] == KIND_SOIL {
            st.pos[i].x += g * (st.pos0[i].y - 0.04);
        }
    }
    let v = fields::shear_strain(&st, DX);
    for i in 0..st.len() {
        if st.kind[i] == KIND_SOIL {
            assert!((v[i] - g).abs() < 2e-3, "particle {i}: {}", v[i]);
        } else {
            assert!(v[i].is_nan());
        }
    }
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The flagship's initial state at dx = 2 cm, 800 px wide, against tests/data/
/// reference_kodaka_phase.png (made on lavapipe; `SEEPSPH_BLESS=1` rewrites it).
#[test]
fn frame_matches_reference_png() {
    let mut r = renderer();
    let c = kodaka(0.02);
    let setup = sim::setup(&c);
    let st = setup.state;
    let view = seepsph::render::view_of(&st, 0.02);
    let style = Style {
        width: 800,
        ..Default::default()
    };
    let info = FrameInfo {
        case: c.name.clone(),
        time: 0.0,
        head_difference: Some(0.2),
    };
    let img = r.frame(&st, 0.02, view, &style, &info, &[]);
    let path = data("reference_kodaka_phase.png");
    if std::env::var_os("SEEPSPH_BLESS").is_some() {
        img.save(&path).unwrap();
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8();
    assert_eq!(reference.dimensions(), img.dimensions());
    let sum: u64 = reference
        .as_raw()
        .iter()
        .zip(img.as_raw())
        .map(|(&a, &b)| (a as i64 - b as i64).unsigned_abs())
        .sum();
    let mad = sum as f64 / img.as_raw().len() as f64;
    assert!(mad < 1.0, "mean absolute difference {mad:.3} (of 255)");
}

fn python_meshio(vtu: &Path) -> serde_json::Value {
    let script = r#"
import json, sys
import meshio
m = meshio.read(sys.argv[1])
# NaN (a field not defined at a particle's kind) as null: JSON has no NaN.
def nan_null(x):
    if isinstance(x, list):
        return [nan_null(y) for y in x]
    return None if isinstance(x, float) and x != x else x
print(json.dumps({
    "n": int(len(m.points)),
    "points": m.points.tolist(),
    "arrays": {k: nan_null(v.tolist()) for k, v in m.point_data.items()},
    "cells": [[c.type, int(len(c.data))] for c in m.cells],
}))
"#;
    // scripts/test.sh puts meshio in a private virtual environment and names its python.
    let python = std::env::var("SEEPSPH_PYTHON").unwrap_or_else(|_| "python3".into());
    let out = std::process::Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(vtu)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "the VTU read-back test needs {python} with meshio (scripts/test.sh installs it): {e}"
            )
        });
    assert!(
        out.status.success(),
        "meshio could not read {} (scripts/test.sh installs it into target/pyenv): {}",
        vtu.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("meshio output is JSON")
}

/// A disturbed flagship state with distinct values in every field.
fn disturbed_state() -> State {
    let c = kodaka(0.02);
    let mut st = sim::setup(&c).state;
    for i in 0..st.len() {
        let f = i as f32;
        st.vel[i] = Vec2::new(1e-3 * f, -2e-3 * f);
        st.pressure[i] = 10.0 * f + 0.5;
        st.rho[i] = 1000.0 + 0.01 * f;
        st.stress[i] = [f, -f, 0.5 * f, 0.25 * f];
        st.pos[i] += Vec2::new(1e-4, 2e-4);
    }
    // Reorder, as the solver does: the files are in id order.
    let order: Vec<u32> = (0..st.len() as u32).rev().collect();
    st.permute(&order);
    st
}

#[test]
fn vtu_read_back_by_meshio_and_by_our_reader() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.vtu");
    let st = disturbed_state();
    let meta = VtuMeta {
        time: 0.125,
        dx: 0.02,
        head_difference: 0.2,
        consts: FieldConsts {
            h: 0.03,
            water_density: 1000.0,
            gravity: 9.81,
            porosity: 0.35,
            soil_density: 1540.0,
        },
    };
    write_vtu(&path, &st, &meta).unwrap();
    // The file holds the particles in id order, the idle spare slots left out.
    let mut s = st.by_id();
    assert!(s.idle() > 0, "the test state has inflow spares");
    let live: Vec<u32> = (0..s.len() as u32)
        .filter(|&i| s.kind[i as usize] != seepsph::physics::KIND_IDLE)
        .collect();
    s.permute(&live);
    let n = s.len();
    let d = fields(&s, meta.dx, &meta.consts);
    let v3 = |v: Vec2| vec![v.x as f64, v.y as f64, 0.0];
    // Our reader (for `seepsph render`): exact.
    let (back, m) = read_vtu(&path).unwrap();
    assert_eq!(back, s);
    assert_eq!(m, meta);
    // meshio.
    let v = python_meshio(&path);
    assert_eq!(v["n"].as_u64().unwrap() as usize, n);
    let f = |x: &serde_json::Value| x.as_f64().unwrap() as f32;
    let pts = v["points"].as_array().unwrap();
    for i in 0..n {
        let p = pts[i].as_array().unwrap();
        assert_eq!(
            (f(&p[0]), f(&p[1]), f(&p[2])),
            (s.pos[i].x, s.pos[i].y, 0.0)
        );
    }
    let arrays = v["arrays"].as_object().unwrap();
    for (name, comps) in POINT_ARRAYS {
        let a = arrays
            .get(*name)
            .unwrap_or_else(|| panic!("meshio sees no array {name}: {:?}", arrays.keys()));
        let a = a.as_array().unwrap();
        assert_eq!(a.len(), n, "{name}");
        for i in 0..n {
            // A scalar, or a row of `comps` values (meshio keeps 1-component arrays as n x 1).
            let got: Vec<f64> = match a[i].as_array() {
                Some(row) => row.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect(),
                None => vec![a[i].as_f64().unwrap_or(f64::NAN)],
            };
            assert_eq!(got.len(), *comps, "{name}[{i}]");
            let want: Vec<f64> = match *name {
                "velocity" => vec![s.vel[i].x as f64, s.vel[i].y as f64, 0.0],
                "initial_position" => vec![s.pos0[i].x as f64, s.pos0[i].y as f64, 0.0],
                "pressure" => vec![s.pressure[i] as f64],
                "density" => vec![s.rho[i] as f64],
                "stress_xx" => vec![s.stress[i][0] as f64],
                "stress_yy" => vec![s.stress[i][1] as f64],
                "stress_xy" => vec![s.stress[i][2] as f64],
                "stress_zz" => vec![s.stress[i][3] as f64],
                "kind" => vec![s.kind[i] as f64],
                "id" => vec![s.id[i] as f64],
                "porosity" => vec![d.porosity[i] as f64],
                "displacement" => v3(d.displacement[i]),
                "pore_pressure" => vec![d.pore_pressure[i] as f64],
                "effective_stress" => d.effective_stress[i].iter().map(|&x| x as f64).collect(),
                "mean_effective_stress" => vec![d.mean_effective_stress[i] as f64],
                "hydraulic_head" => vec![d.hydraulic_head[i] as f64],
                "hydraulic_gradient" => v3(d.hydraulic_gradient[i]),
                "shear_strain" => vec![d.shear_strain[i] as f64],
                _ => unreachable!(),
            };
            // As f32 bits: the file holds f32 (serde_json may round the last digit of an
            // f64), and NaN (a field not defined at this kind) must read back as NaN.
            let bits = |v: &[f64]| -> Vec<u32> {
                v.iter()
                    .map(|&x| {
                        if x.is_nan() {
                            u32::MAX
                        } else {
                            (x as f32).to_bits()
                        }
                    })
                    .collect()
            };
            assert_eq!(bits(&got), bits(&want), "{name}[{i}]");
        }
    }
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 1);
    assert_eq!(cells[0][0], "vertex");
    assert_eq!(cells[0][1].as_u64().unwrap() as usize, n);
}

fn small_case(frame_every: f64) -> CaseFile {
    let mut c = kodaka(0.02);
    // A pile of two particle columns at this dx.
    c.sheet_pile.as_mut().unwrap().thickness = 0.04;
    c.run.t_end = 0.04;
    c.run.output_interval = 0.01;
    c.run.frame_every = frame_every;
    case::validate(&c).unwrap();
    c
}

fn run_case(c: &CaseFile, out: &Path, frames: Option<&mut FrameOutput>) -> sim::RunResult {
    let setup = sim::setup(c);
    let mut solver = CpuSolver::new(setup.params, setup.state);
    let limits = RunLimits {
        t_end: c.run.t_end,
        max_steps: 0,
    };
    {
        let mut o = sim::RunOptions::new(
            c,
            Path::new("small.toml"),
            setup.derived,
            &setup.params,
            limits,
            out,
        );
        o.frames = frames;
        sim::run(&mut solver, o)
    }
    .unwrap()
}

fn column(csv: &str, k: usize) -> Vec<String> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').nth(k).unwrap().to_string())
        .collect()
}

#[test]
fn run_writes_frames_vtk_and_gif_and_keeps_the_series() {
    let base = tempfile::tempdir().unwrap();
    // Without frames: the reference series.
    let c = small_case(0.0);
    run_case(&c, &base.path().join("plain"), None);
    let plain = std::fs::read_to_string(base.path().join("plain/series.csv")).unwrap();

    // Frames at output times: the series is the same to the byte.
    let c = small_case(0.02);
    let out = base.path().join("f20");
    // Numbered files of an earlier run go; other files stay.
    std::fs::create_dir_all(out.join("frames")).unwrap();
    std::fs::write(out.join("frames/frame_000007.png"), b"old").unwrap();
    std::fs::write(out.join("frames/keep.txt"), b"mine").unwrap();
    let mut fo = FrameOutput::with_renderer(
        &out,
        &c.name,
        0.02,
        FrameOptions {
            every: 0.02,
            style: Style {
                width: 320,
                ..Default::default()
            },
            vtk: true,
            gpu: ContextOptions::default(),
        },
        Some(renderer()),
    );
    let r = run_case(&c, &out, Some(&mut fo));
    assert!(r.error.is_none());
    assert_eq!(
        std::fs::read_to_string(out.join("series.csv")).unwrap(),
        plain
    );
    for k in 0..3 {
        assert!(
            out.join(format!("frames/frame_{k:06}.png")).is_file(),
            "frame {k}"
        );
        assert!(out
            .join(format!("particles/particles_{k:06}.vtu"))
            .is_file());
    }
    assert!(!out.join("frames/frame_000003.png").exists());
    assert!(!out.join("frames/frame_000007.png").exists());
    assert!(out.join("frames/keep.txt").exists());
    let pvd = read_pvd(&out.join("particles.pvd")).unwrap();
    let times: Vec<f64> = pvd.iter().map(|e| e.0).collect();
    assert_eq!(times.len(), 3);
    for (t, want) in times.iter().zip([0.0, 0.02, 0.04]) {
        assert!((t - want).abs() < 1e-9, "{times:?}");
    }
    let (st, meta) = read_vtu(&pvd[2].1).unwrap();
    // Every particle but the idle slots (inflow spares, removed water).
    let p = &r.summary.particles;
    assert_eq!(st.idle(), 0);
    assert!(
        (p.total - p.idle..=p.total).contains(&st.len()),
        "{} of {p:?}",
        st.len()
    );
    assert!((meta.time - 0.04).abs() < 1e-9 && meta.head_difference.is_finite());
    // The animation holds every frame.
    use image::AnimationDecoder;
    let gif = std::fs::File::open(out.join("failure.gif")).unwrap();
    let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(gif)).unwrap();
    let frames = dec.into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), 3);
    assert_eq!(frames[0].buffer().width(), 320);

    // Frames between output times: the same output times and row count, the frames at
    // 0, 0.015, 0.03 and a last VTU at the end (0.04).
    let c = small_case(0.015);
    let out = base.path().join("f15");
    let mut fo = FrameOutput::with_renderer(
        &out,
        &c.name,
        0.02,
        FrameOptions {
            every: 0.015,
            style: Style {
                width: 200,
                ..Default::default()
            },
            vtk: true,
            gpu: ContextOptions::default(),
        },
        Some(renderer()),
    );
    run_case(&c, &out, Some(&mut fo));
    let s15 = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert_eq!(column(&s15, 0), column(&plain, 0), "series times");
    assert_eq!(fo.frames.len(), 3);
    let times: Vec<f64> = read_pvd(&out.join("particles.pvd"))
        .unwrap()
        .iter()
        .map(|e| e.0)
        .collect();
    assert_eq!(times.len(), 4, "{times:?}");
    for (t, want) in times.iter().zip([0.0, 0.015, 0.03, 0.04]) {
        assert!((t - want).abs() < 1e-9, "{times:?}");
    }
}

#[test]
fn no_renderer_skips_frames_but_the_run_and_vtk_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let c = small_case(0.02);
    let mut fo = FrameOutput::new(
        dir.path(),
        &c.name,
        0.02,
        FrameOptions {
            every: 0.02,
            style: Style::default(),
            vtk: true,
            gpu: ContextOptions {
                adapter: Some("no such adapter".into()),
                ..Default::default()
            },
        },
    );
    let r = run_case(&c, dir.path(), Some(&mut fo));
    assert!(r.error.is_none());
    assert!(fo.frames.is_empty());
    assert!(!dir.path().join("failure.gif").exists());
    assert_eq!(
        read_pvd(&dir.path().join("particles.pvd")).unwrap().len(),
        3
    );
}

#[test]
fn cli_run_with_vtk_then_render() {
    let exe = env!("CARGO_BIN_EXE_seepsph");
    let dir = tempfile::tempdir().unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/kodaka2001.toml");
    let out = dir.path().join("run");
    let o = std::process::Command::new(exe)
        .args(["run"])
        .arg(&case)
        // At dx = 2 cm a pile needs 4 cm to be two particle columns.
        .args(["--dx", "0.02", "--t-end", "0.02", "--backend", "cpu"])
        .args(["--set", "sheet_pile_problem.pile_thickness=0.04"])
        .args([
            "--frame-every",
            "0.01",
            "--frame-width",
            "300",
            "--vtk",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("frames/frame_000002.png").is_file());
    assert!(out.join("failure.gif").is_file());
    let img = image::open(out.join("frames/frame_000000.png")).unwrap();
    assert_eq!(img.width(), 300);
    let o = std::process::Command::new(exe)
        .arg("render")
        .arg(&out)
        .args([
            "--color-by",
            "shear-strain",
            "--frame-width",
            "240",
            "--frames",
        ])
        .arg(dir.path().join("re"))
        .arg("--gif")
        .arg(dir.path().join("re.gif"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 0..3 {
        let p = dir.path().join(format!("re/frame_{k:06}.png"));
        let img = image::open(&p).unwrap();
        assert_eq!(img.width(), 240);
    }
    assert!(dir.path().join("re.gif").is_file());
    // Without --gif the animation is named after the case: nothing heaved in 0.02 s.
    let o = std::process::Command::new(exe)
        .arg("render")
        .arg(&out)
        .args(["--frame-width", "200", "--frames"])
        .arg(dir.path().join("re2"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("kodaka2001.gif").is_file());
    // Bad input is exit code 2.
    for bad in [
        &["--color-range", "3,1"][..],
        &["--color-range", "1"][..],
        &["--frame-width", "10"][..],
    ] {
        let o = std::process::Command::new(exe)
            .arg("render")
            .arg(&out)
            .args(bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
    let o = std::process::Command::new(exe)
        .arg("render")
        .arg(dir.path().join("nothing"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// The disc shader parses and validates with naga (no adapter needed).
#[test]
fn render_shader_validates() {
    let src = include_str!("../shaders/render.wgsl");
    let module =
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{e:?}"));
}
