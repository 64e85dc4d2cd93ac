//! Reading back what `output::vtk` writes: a `.vtu` into a state and its metadata, a `.pvd`
//! into its (time, file) entries (`seepsph render`).

use super::vtk::VtuMeta;
use crate::state::State;
use glam::Vec2;
use std::path::{Path, PathBuf};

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
        // Not written: a state read back is for looking at, not for continuing exactly.
        residual: vec![[0.0; 4]; n],
    };
    Ok((st, meta))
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
