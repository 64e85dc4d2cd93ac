//! ParaView output: one VTK XML UnstructuredGrid (`.vtu`, raw appended binary, UInt64
//! headers, little endian) per saved state, each particle a vertex cell, and a `.pvd`
//! collection listing them with their times. Hand-written (about a hundred lines) because
//! the Rust VTK crate's XML writer is a release candidate and ParaView, VTK and meshio read
//! this subset directly. `read_vtu` reads back exactly what `write_vtu` writes (for
//! `seepsph render`); the tests check the files with an independent reader (meshio).

use crate::output::fields::{fields, FieldConsts};
use crate::output::write_atomic;
use crate::state::State;
use glam::Vec2;
use std::fmt::Write as _;
use std::path::Path;

pub use super::vtk_read::{read_pvd, read_vtu};

/// Scalars stored as FieldData next to the particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VtuMeta {
    /// Simulated time, s (ParaView's `TimeValue`).
    pub time: f64,
    /// Particle spacing, m.
    pub dx: f64,
    /// Head difference, m; NaN when the case has no level probes.
    pub head_difference: f64,
    /// The constants of the derived fields (h, water density, gravity, porosity).
    pub consts: FieldConsts,
}

impl VtuMeta {
    /// The metadata of a state at `time` without the derived fields' constants (their
    /// fields are then NaN).
    pub fn bare(time: f64, dx: f64, head_difference: f64) -> VtuMeta {
        VtuMeta {
            time,
            dx,
            head_difference,
            consts: FieldConsts::unknown(),
        }
    }
}

enum Data<'a> {
    F32(Vec<f32>, usize),
    I32(&'a [u32]),
    I64(Vec<i64>),
    U8(Vec<u8>),
}

impl Data<'_> {
    fn type_name(&self) -> &'static str {
        match self {
            Data::F32(..) => "Float32",
            Data::I32(_) => "Int32",
            Data::I64(_) => "Int64",
            Data::U8(_) => "UInt8",
        }
    }
    fn components(&self) -> usize {
        match self {
            Data::F32(_, c) => *c,
            _ => 1,
        }
    }
    fn bytes(&self) -> Vec<u8> {
        match self {
            Data::F32(v, _) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Data::I32(v) => v.iter().flat_map(|&x| (x as i32).to_le_bytes()).collect(),
            Data::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Data::U8(v) => v.clone(),
        }
    }
}

fn vec3(v: &[Vec2]) -> Vec<f32> {
    v.iter().flat_map(|p| [p.x, p.y, 0.0]).collect()
}

/// The point arrays of a VTU file, in file order: (name, components).
pub const POINT_ARRAYS: &[(&str, usize)] = &[
    ("velocity", 3),
    ("pressure", 1),
    ("density", 1),
    ("stress_xx", 1),
    ("stress_yy", 1),
    ("stress_xy", 1),
    ("stress_zz", 1),
    ("kind", 1),
    ("id", 1),
    ("initial_position", 3),
    ("porosity", 1),
    ("displacement", 3),
    ("pore_pressure", 1),
    ("effective_stress", 6),
    ("mean_effective_stress", 1),
    ("hydraulic_head", 1),
    ("hydraulic_gradient", 3),
    ("shear_strain", 1),
];

/// Write `st` (in creation order, idle spare slots left out) to `path`, with the derived
/// fields of `output::fields`.
pub fn write_vtu(path: &Path, st: &State, meta: &VtuMeta) -> std::io::Result<()> {
    let mut st = st.by_id();
    let live: Vec<u32> = (0..st.len() as u32)
        .filter(|&i| st.kind[i as usize] != crate::physics::KIND_IDLE)
        .collect();
    if live.len() < st.len() {
        st.permute(&live);
    }
    let n = st.len();
    let f = fields(&st, meta.dx, &meta.consts);
    let flat = |v: &[[f32; 6]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    let comp = |k: usize| Data::F32(st.stress.iter().map(|s| s[k]).collect(), 1);
    let point: Vec<(&str, Data)> = vec![
        ("velocity", Data::F32(vec3(&st.vel), 3)),
        ("transport_velocity", Data::F32(vec3(&st.vel_adv), 3)),
        ("pressure", Data::F32(st.pressure.clone(), 1)),
        ("density", Data::F32(st.rho.clone(), 1)),
        ("kinematic_density", Data::F32(st.rho_kin.clone(), 1)),
        ("stress_xx", comp(0)),
        ("stress_yy", comp(1)),
        ("stress_xy", comp(2)),
        ("stress_zz", comp(3)),
        ("kind", Data::I32(&st.kind)),
        ("id", Data::I32(&st.id)),
        ("initial_position", Data::F32(vec3(&st.pos0), 3)),
        ("porosity", Data::F32(f.porosity, 1)),
        ("water_porosity", Data::F32(f.water_porosity, 1)),
        ("displacement", Data::F32(vec3(&f.displacement), 3)),
        ("pore_pressure", Data::F32(f.pore_pressure, 1)),
        ("effective_stress", Data::F32(flat(&f.effective_stress), 6)),
        (
            "mean_effective_stress",
            Data::F32(f.mean_effective_stress, 1),
        ),
        ("hydraulic_head", Data::F32(f.hydraulic_head, 1)),
        (
            "hydraulic_gradient",
            Data::F32(vec3(&f.hydraulic_gradient), 3),
        ),
        ("shear_strain", Data::F32(f.shear_strain, 1)),
    ];
    let points = Data::F32(vec3(&st.pos), 3);
    let cells = [
        ("connectivity", Data::I64((0..n as i64).collect())),
        ("offsets", Data::I64((1..=n as i64).collect())),
        ("types", Data::U8(vec![1u8; n])),
    ];
    // The appended blocks are laid out in the reverse of the XML order. meshio (5.3.5)
    // converts raw appended data to base64 by looking the arrays up by their offset, one
    // block after another, and rewrites each offset as it goes; with the blocks in XML order
    // a rewritten offset can equal a later block's raw one and it takes the wrong array
    // (measured: stress_yy read as stress_zz at 1,236 and 1,500 particles). In reverse order
    // every block not yet rewritten comes before the rewritten ones in the document, so the
    // lookup finds it first. ParaView and our reader go by the offsets and do not care.
    let arrays: Vec<(&str, &Data)> = point
        .iter()
        .map(|(n, d)| (*n, d))
        .chain(std::iter::once(("position", &points)))
        .chain(cells.iter().map(|(n, d)| (*n, d)))
        .collect();
    let blocks: Vec<Vec<u8>> = arrays.iter().map(|(_, d)| d.bytes()).collect();
    let mut offsets = vec![0usize; blocks.len()];
    let mut acc = 0usize;
    for k in (0..blocks.len()).rev() {
        offsets[k] = acc;
        acc += 8 + blocks[k].len();
    }
    let mut blob: Vec<u8> = Vec::with_capacity(acc);
    for b in blocks.iter().rev() {
        blob.extend_from_slice(&(b.len() as u64).to_le_bytes());
        blob.extend_from_slice(b);
    }
    let mut xml = String::new();
    let mut next = 0usize;
    let mut array = |xml: &mut String, name: &str, d: &Data| {
        debug_assert_eq!(arrays[next].0, name);
        let _ = writeln!(
            xml,
            "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>",
            d.type_name(),
            name,
            d.components(),
            offsets[next]
        );
        next += 1;
    };
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    xml.push_str("  <UnstructuredGrid>\n    <FieldData>\n");
    // A value that is not finite (head_difference without level probes) is left out: VTK's
    // XML reader does not parse "nan" in an ascii array and then reads no data at all.
    let c = &meta.consts;
    for (name, v) in [
        ("TimeValue", meta.time),
        ("dx", meta.dx),
        ("head_difference", meta.head_difference),
        ("h", c.h),
        ("water_density", c.water_density),
        ("gravity", c.gravity),
        ("porosity", c.porosity),
        ("soil_density", c.soil_density),
    ] {
        if !v.is_finite() {
            continue;
        }
        let _ = writeln!(
            xml,
            "      <DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"1\" format=\"ascii\">{v:e}</DataArray>"
        );
    }
    xml.push_str("    </FieldData>\n");
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    xml.push_str("      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    for (name, d) in &point {
        array(&mut xml, name, d);
    }
    xml.push_str("      </PointData>\n      <Points>\n");
    array(&mut xml, "position", &points);
    xml.push_str("      </Points>\n      <Cells>\n");
    for (name, d) in &cells {
        array(&mut xml, name, d);
    }
    xml.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    xml.push_str("  <AppendedData encoding=\"raw\">\n   _");
    let mut bytes = xml.into_bytes();
    bytes.extend_from_slice(&blob);
    bytes.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    write_atomic(path, &bytes)
}

/// Write the collection `path` (e.g. DIR/particles.pvd) listing `(time, file relative to
/// the pvd's folder)`.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> std::io::Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}
