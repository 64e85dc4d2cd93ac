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
use std::path::{Path, PathBuf};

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

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    Some(&tag[i..j])
}

fn bad(msg: impl Into<String>) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, msg.into())
}

/// Read a file written by `write_vtu` back into a state (creation order) and its metadata.
pub fn read_vtu(path: &Path) -> std::io::Result<(State, VtuMeta)> {
    let bytes = std::fs::read(path)?;
    let marker = b"<AppendedData encoding=\"raw\">";
    let m = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or_else(|| bad(format!("{}: no raw AppendedData", path.display())))?;
    let head = std::str::from_utf8(&bytes[..m]).map_err(|e| bad(e.to_string()))?;
    let us = bytes[m..]
        .iter()
        .position(|&b| b == b'_')
        .ok_or_else(|| bad("no '_' after AppendedData"))?;
    let data = &bytes[m + us + 1..];
    let n: usize = head
        .find("<Piece")
        .and_then(|i| attr(&head[i..], "NumberOfPoints"))
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad("no NumberOfPoints"))?;
    let mut meta = VtuMeta::bare(f64::NAN, f64::NAN, f64::NAN);
    let mut f32s: std::collections::HashMap<String, Vec<f32>> = Default::default();
    let mut i32s: std::collections::HashMap<String, Vec<i32>> = Default::default();
    for piece in head.split("<DataArray").skip(1) {
        let tag = &piece[..piece.find('>').unwrap_or(piece.len())];
        let name = attr(tag, "Name").unwrap_or("").to_string();
        let ty = attr(tag, "type").unwrap_or("");
        if attr(tag, "format") == Some("ascii") {
            let body = &piece[tag.len() + 1..];
            let v: f64 = body[..body.find('<').unwrap_or(body.len())]
                .trim()
                .parse()
                .unwrap_or(f64::NAN);
            match name.as_str() {
                "TimeValue" => meta.time = v,
                "dx" => meta.dx = v,
                "head_difference" => meta.head_difference = v,
                "h" => meta.consts.h = v,
                "water_density" => meta.consts.water_density = v,
                "gravity" => meta.consts.gravity = v,
                "porosity" => meta.consts.porosity = v,
                "soil_density" => meta.consts.soil_density = v,
                _ => {}
            }
            continue;
        }
        let off: usize = attr(tag, "offset")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad(format!("array {name} has no offset")))?;
        let len = data
            .get(off..off + 8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap()) as usize)
            .ok_or_else(|| bad("truncated appended data"))?;
        let raw = data
            .get(off + 8..off + 8 + len)
            .ok_or_else(|| bad("truncated appended data"))?;
        match ty {
            "Float32" => {
                f32s.insert(
                    name,
                    raw.chunks_exact(4)
                        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                        .collect(),
                );
            }
            "Int32" => {
                i32s.insert(
                    name,
                    raw.chunks_exact(4)
                        .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
                        .collect(),
                );
            }
            _ => {}
        }
    }
    let get = |name: &str, comps: usize| -> std::io::Result<&Vec<f32>> {
        let v = f32s
            .get(name)
            .ok_or_else(|| bad(format!("{}: no array {name}", path.display())))?;
        if v.len() != n * comps {
            return Err(bad(format!(
                "array {name}: {} values for {n} points",
                v.len()
            )));
        }
        Ok(v)
    };
    let v2 =
        |v: &Vec<f32>| -> Vec<Vec2> { v.chunks_exact(3).map(|c| Vec2::new(c[0], c[1])).collect() };
    let geti = |name: &str| -> std::io::Result<Vec<u32>> {
        let v = i32s
            .get(name)
            .ok_or_else(|| bad(format!("{}: no array {name}", path.display())))?;
        if v.len() != n {
            return Err(bad(format!(
                "array {name}: {} values for {n} points",
                v.len()
            )));
        }
        Ok(v.iter().map(|&x| x as u32).collect())
    };
    let (sxx, syy, sxy, szz) = (
        get("stress_xx", 1)?,
        get("stress_yy", 1)?,
        get("stress_xy", 1)?,
        get("stress_zz", 1)?,
    );
    let st = State {
        pos: v2(get("position", 3)?),
        vel: v2(get("velocity", 3)?),
        rho: get("density", 1)?.clone(),
        stress: (0..n).map(|i| [sxx[i], syy[i], sxy[i], szz[i]]).collect(),
        pressure: get("pressure", 1)?.clone(),
        kind: geti("kind")?,
        id: geti("id")?,
        pos0: v2(get("initial_position", 3)?),
        // Written since the water moves with the mixture's volume flux; older files: the
        // velocity (what the particles moved with then).
        vel_adv: v2(get("transport_velocity", 3).or_else(|_| get("velocity", 3))?),
        // Written since the porosity follows the skeleton; older files: the density.
        rho_kin: get("kinematic_density", 1)
            .or_else(|_| get("density", 1))?
            .clone(),
    };
    Ok((st, meta))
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

/// The (time, path) entries of a collection written by `write_pvd`, paths resolved
/// against its folder.
pub fn read_pvd(path: &Path) -> std::io::Result<Vec<(f64, PathBuf)>> {
    let text = std::fs::read_to_string(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for piece in text.split("<DataSet").skip(1) {
        let tag = &piece[..piece.find('>').unwrap_or(piece.len())];
        let t: f64 = attr(tag, "timestep")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad("DataSet without timestep"))?;
        let f = attr(tag, "file").ok_or_else(|| bad("DataSet without file"))?;
        out.push((t, dir.join(f)));
    }
    Ok(out)
}
