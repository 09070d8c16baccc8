//! Reading the mesh formats (binary and ASCII STL, OBJ, OFF; PLY in `ply`) into raw vertices and
//! triangles, which `TriMesh::from_raw` then welds and validates.

use super::{ply, MeshError, Repaired, TriMesh};
use crate::geom::Vec3;
use std::io::Cursor;
use std::path::Path;

/// Reads a mesh file and returns it welded, validated and oriented outward.
pub fn load_mesh(path: &Path) -> Result<TriMesh, MeshError> {
    let (bytes, name) = read_file(path)?;
    parse_mesh(&bytes, &name)
}

/// The file's bytes and its name (for the format's extension fallback and the messages).
fn read_file(path: &Path) -> Result<(Vec<u8>, String), MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Unreadable {
        path: path.display().to_string(),
        source,
    })?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok((bytes, name))
}

/// A file read for planning: one closed solid, or (`--repair`) a surface that is not one, taken as it
/// stands.
#[derive(Clone, Debug)]
pub enum Loaded {
    /// Welded, validated, wound outward.
    Solid(TriMesh),
    /// Refused for a defect that changes the solid (`MeshError::repairable`), taken as it stands.
    Repaired(Repaired),
}

/// [`load_mesh`], except that a surface refused for a repairable defect is taken as it stands.
pub fn load_repairing(path: &Path) -> Result<Loaded, MeshError> {
    let (bytes, name) = read_file(path)?;
    let (vertices, triangles) = parse_raw(&bytes, &name)?;
    match TriMesh::from_raw(vertices.clone(), triangles.clone()) {
        Ok(mesh) => Ok(Loaded::Solid(mesh)),
        Err(e) if e.repairable() => Ok(Loaded::Repaired(TriMesh::repaired(vertices, triangles, e)?)),
        Err(e) => Err(e),
    }
}

/// Parses a mesh held in memory; `file_name` supplies the extension fallback and error context.
pub fn parse_mesh(bytes: &[u8], file_name: &str) -> Result<TriMesh, MeshError> {
    let (vertices, triangles) = parse_raw(bytes, file_name)?;
    TriMesh::from_raw(vertices, triangles)
}

/// The raw vertices and triangles of a mesh held in memory, as the file has them.
fn parse_raw(bytes: &[u8], file_name: &str) -> Result<(Vec<Vec3>, Vec<[usize; 3]>), MeshError> {
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(MeshError::Empty);
    }
    let format = detect_format(bytes, file_name);
    // A UTF-8 byte-order mark is not part of any text format (a binary STL header may start with anything).
    let bytes = match format {
        Some(Format::BinaryStl) => bytes,
        _ => bytes.strip_prefix(BOM).unwrap_or(bytes),
    };
    let (vertices, triangles) = match format {
        Some(Format::BinaryStl) => read_binary_stl(bytes, file_name)?,
        Some(Format::AsciiStl) => read_ascii_stl(bytes, file_name)?,
        Some(Format::Obj) => read_obj(bytes, file_name)?,
        Some(Format::Off) => read_off(bytes, file_name)?,
        Some(Format::Ply) => ply::read_ply(
            bytes,
            Fmt {
                file: file_name,
                format: "PLY",
            },
        )?,
        None => {
            return Err(MeshError::UnknownFormat {
                file: file_name.to_string(),
            })
        }
    };
    Ok((vertices, triangles))
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    BinaryStl,
    AsciiStl,
    Obj,
    Off,
    Ply,
}

/// Content first (a binary STL may well start with "solid"), then the extension.
fn detect_format(bytes: &[u8], file_name: &str) -> Option<Format> {
    if binary_stl_count(bytes).is_some_and(|n| bytes.len() as u64 == 84 + 50 * n as u64) {
        return Some(Format::BinaryStl);
    }
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    let prefix = &bytes[..bytes.len().min(512)];
    let text_start = String::from_utf8_lossy(prefix).trim_start().to_ascii_lowercase();
    let first_token = text_start.split_whitespace().next().unwrap_or("");
    let ext = Path::new(file_name)
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if text_start.starts_with("solid") {
        // Binary STL headers often start with "solid" too; a damaged one must still read as binary.
        let textual = !prefix.iter().any(|&b| matches!(b, 0..=8 | 14..=31 | 127));
        return Some(if textual { Format::AsciiStl } else { Format::BinaryStl });
    }
    if first_token == "off" {
        return Some(Format::Off);
    }
    if first_token == "ply" {
        return Some(Format::Ply);
    }
    // by content before the extension: OBJ text saved as ".stl" is still OBJ
    if looks_like_obj(bytes) {
        return Some(Format::Obj);
    }
    match ext.as_deref() {
        Some("obj") => Some(Format::Obj),
        Some("stl") => Some(Format::BinaryStl),
        Some("off") => Some(Format::Off),
        Some("ply") => Some(Format::Ply),
        _ => None,
    }
}

/// An extension-less file is OBJ when it is text whose records are OBJ records and has a face.
fn looks_like_obj(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    let mut has_face = false;
    for line in text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
    {
        match line.split_whitespace().next() {
            Some("f") => has_face = true,
            Some("v" | "vn" | "vt" | "o" | "g" | "s" | "usemtl" | "mtllib" | "l" | "p") => {}
            _ => return false,
        }
    }
    has_face
}

fn binary_stl_count(bytes: &[u8]) -> Option<u32> {
    let count = bytes.get(80..84)?;
    Some(u32::from_le_bytes([count[0], count[1], count[2], count[3]]))
}

pub(super) type Raw = (Vec<Vec3>, Vec<[usize; 3]>);

fn stl_triangles<'a>(
    iter: impl Iterator<Item = std::io::Result<stl_io::Triangle>> + 'a,
    file_name: &str,
    format: &'static str,
) -> Result<Raw, MeshError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for tri in iter {
        let tri = tri.map_err(|e| {
            let detail = e.to_string();
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                Fmt {
                    file: file_name,
                    format,
                }
                .truncated(detail)
            } else {
                Fmt {
                    file: file_name,
                    format,
                }
                .parse(detail)
            }
        })?;
        let base = vertices.len();
        vertices.extend(
            tri.vertices
                .iter()
                .map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64)),
        );
        triangles.push([base, base + 1, base + 2]);
    }
    Ok((vertices, triangles))
}

/// The file and format an error is about, so that each reader builds its errors in one line.
#[derive(Clone, Copy)]
pub(super) struct Fmt<'a> {
    file: &'a str,
    format: &'static str,
}

impl Fmt<'_> {
    /// Details may quote a parser crate's text: kept to one short printable line.
    pub(super) fn parse(self, detail: impl Into<String>) -> MeshError {
        MeshError::Parse {
            file: self.file.to_string(),
            format: self.format,
            detail: one_line(&detail.into()),
        }
    }

    pub(super) fn truncated(self, detail: impl Into<String>) -> MeshError {
        MeshError::Truncated {
            file: self.file.to_string(),
            format: self.format,
            detail: one_line(&detail.into()),
        }
    }
}

/// The longest message detail kept; past it the text is cut with an ellipsis.
const MAX_DETAIL: usize = 200;

/// `text` as one line of printable characters: line breaks become spaces, other control characters
/// (NUL, escape sequences) are written as `\u{..}` escapes, and the result is cut at `MAX_DETAIL`
/// characters. Every error message that may quote input goes through it.
pub fn one_line(text: &str) -> String {
    let mut out = String::new();
    for (n, c) in text.chars().enumerate() {
        if n == MAX_DETAIL {
            out.push('…');
            break;
        }
        match c {
            '\n' | '\r' | '\t' => out.push(' '),
            c if c.is_control() => out.extend(c.escape_default()),
            c => out.push(c),
        }
    }
    out
}

/// A few bytes of the input quoted in a message: lossy UTF-8, one line, at most 40 characters.
pub(super) fn shown(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(160)]);
    let mut s: String = one_line(&text).chars().take(40).collect();
    if text.chars().count() > 40 {
        s.push('…');
    }
    format!("\"{s}\"")
}

fn read_binary_stl(bytes: &[u8], file_name: &str) -> Result<Raw, MeshError> {
    let format = "binary STL";
    // lines of text, unlike the free 80-byte header of a (truncated) binary file
    let prefix = &bytes[..bytes.len().min(512)];
    let textual = prefix.contains(&b'\n') && !prefix.iter().any(|&b| matches!(b, 0..=8 | 14..=31 | 127));
    if textual && binary_stl_count(bytes).is_none_or(|n| bytes.len() as u64 != 84 + 50 * n as u64) {
        return Err(Fmt {
            file: file_name,
            format: "STL",
        }
        .parse("text that is neither ASCII STL (it would start with \"solid\") nor OBJ, OFF or PLY"));
    }
    let count = binary_stl_count(bytes).ok_or_else(|| {
        Fmt {
            file: file_name,
            format,
        }
        .truncated(format!("{} bytes, shorter than the 84-byte header", bytes.len()))
    })?;
    let expected = 84 + 50 * count as u64;
    let actual = bytes.len() as u64;
    if actual < expected {
        return Err(Fmt {
            file: file_name,
            format,
        }
        .truncated(format!(
            "header announces {count} triangles ({expected} bytes) but the file has {actual} bytes"
        )));
    }
    if actual > expected {
        return Err(Fmt {
            file: file_name,
            format,
        }
        .parse(format!(
            "{} bytes after the {count} announced triangles",
            actual - expected
        )));
    }
    // stl_io picks ASCII for any file starting with "solid "; the header text is free, so blank it.
    let mut copy = bytes.to_vec();
    copy[..80].fill(0);
    let mut cursor = Cursor::new(copy);
    let reader = stl_io::create_stl_reader(&mut cursor).map_err(|e| {
        Fmt {
            file: file_name,
            format,
        }
        .parse(e.to_string())
    })?;
    stl_triangles(reader, file_name, format)
}

fn read_ascii_stl(bytes: &[u8], file_name: &str) -> Result<Raw, MeshError> {
    let format = "ASCII STL";
    // stl_io insists on "solid " with a space and no leading blanks; normalise those harmless variants.
    let text = String::from_utf8_lossy(bytes);
    let body = text.trim_start();
    let rest = &body[5..];
    let normalised = format!("solid {}", rest.trim_start_matches([' ', '\t']));
    let mut cursor = Cursor::new(normalised.into_bytes());
    let reader = stl_io::create_stl_reader(&mut cursor).map_err(|e| {
        Fmt {
            file: file_name,
            format,
        }
        .parse(e.to_string())
    })?;
    stl_triangles(reader, file_name, format)
}

fn read_obj(bytes: &[u8], file_name: &str) -> Result<Raw, MeshError> {
    let format = "OBJ";
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    // Non-UTF-8 bytes (a Latin-1 comment) become U+FFFD: harmless in a comment, a parse error in data.
    let text = String::from_utf8_lossy(bytes);
    let mut reader = std::io::BufReader::new(text.as_bytes());
    // Materials are irrelevant to geometry; a missing .mtl must not fail the load.
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| match e {
            tobj::LoadError::FaceVertexOutOfBounds => MeshError::IndexOutOfRange {
                detail: format!("{file_name}: an OBJ face refers to a vertex that does not exist"),
            },
            other => Fmt {
                file: file_name,
                format,
            }
            .parse(other.to_string()),
        })?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let base = vertices.len();
        vertices.extend(mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        for t in mesh.indices.chunks_exact(3) {
            triangles.push([base + t[0] as usize, base + t[1] as usize, base + t[2] as usize]);
        }
    }
    Ok((vertices, triangles))
}

/// OFF: "OFF", counts "nv nf ne", nv vertex lines, nf polygon lines "k i1 .. ik"; `#` starts a comment.
/// Extra values on a line (colours) are ignored; polygons are fan-triangulated.
fn read_off(bytes: &[u8], file_name: &str) -> Result<Raw, MeshError> {
    let format = "OFF";
    let parse_err = |detail: String| {
        Fmt {
            file: file_name,
            format,
        }
        .parse(detail)
    };
    let truncated = |detail: String| {
        Fmt {
            file: file_name,
            format,
        }
        .truncated(detail)
    };
    let text = std::str::from_utf8(bytes).map_err(|e| parse_err(format!("not UTF-8 text: {e}")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty());

    let (_, header) = lines.next().ok_or_else(|| truncated("no header".into()))?;
    let mut header_tokens = header.split_whitespace();
    let magic = header_tokens.next().unwrap_or("");
    if !magic.eq_ignore_ascii_case("off") {
        return Err(parse_err(format!("header is {magic:?}, expected \"OFF\"")));
    }
    // The counts may follow the keyword on the same line.
    let mut count_tokens: Vec<&str> = header_tokens.collect();
    let mut count_line = 1;
    if count_tokens.is_empty() {
        let (n, l) = lines.next().ok_or_else(|| truncated("no vertex/face counts".into()))?;
        count_tokens = l.split_whitespace().collect();
        count_line = n;
    }
    let counts: Vec<usize> = count_tokens
        .iter()
        .take(2)
        .map(|t| t.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|e| parse_err(format!("line {count_line}: bad counts: {e}")))?;
    if counts.len() < 2 {
        return Err(parse_err(format!("line {count_line}: expected vertex and face counts")));
    }
    let (nv, nf) = (counts[0], counts[1]);

    // Capacity from the data actually present, never from an untrusted header count.
    let mut vertices = Vec::with_capacity(nv.min(bytes.len() / 6));
    for k in 0..nv {
        let (n, l) = lines
            .next()
            .ok_or_else(|| truncated(format!("expected {nv} vertices, found {k}")))?;
        let xyz: Vec<f64> = l
            .split_whitespace()
            .take(3)
            .map(str::parse::<f64>)
            .collect::<Result<_, _>>()
            .map_err(|e| parse_err(format!("line {n}: bad vertex: {e}")))?;
        if xyz.len() < 3 {
            return Err(parse_err(format!("line {n}: a vertex needs 3 coordinates")));
        }
        vertices.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
    }
    let mut triangles = Vec::new();
    for k in 0..nf {
        let (n, l) = lines
            .next()
            .ok_or_else(|| truncated(format!("expected {nf} faces, found {k}")))?;
        let mut tokens = l.split_whitespace();
        let size: usize = tokens
            .next()
            .unwrap_or("")
            .parse()
            .map_err(|e| parse_err(format!("line {n}: bad polygon size: {e}")))?;
        if size < 3 {
            return Err(parse_err(format!(
                "line {n}: a polygon needs at least 3 vertices, found {size}"
            )));
        }
        let idx: Vec<usize> = tokens
            .take(size)
            .map(str::parse::<usize>)
            .collect::<Result<_, _>>()
            .map_err(|e| parse_err(format!("line {n}: bad vertex index: {e}")))?;
        if idx.len() < size {
            return Err(parse_err(format!(
                "line {n}: polygon announces {size} vertices, lists {}",
                idx.len()
            )));
        }
        triangles.extend((1..size - 1).map(|j| [idx[0], idx[j], idx[j + 1]]));
    }
    if let Some((n, _)) = lines.next() {
        return Err(parse_err(format!("line {n}: unexpected data after the {nf} faces")));
    }
    Ok((vertices, triangles))
}
