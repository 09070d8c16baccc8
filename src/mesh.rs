//! Loading, welding, validating and orienting closed triangle meshes (OBJ, STL, OFF, PLY).
//!
//! Everything downstream (faces, cones, wrenches) assumes a closed, 2-manifold, consistently and
//! outward-wound surface, so every violation is rejected here with its own error rather than
//! being repaired silently. The repairs that change nothing of the solid are made and counted: welding,
//! outward winding, zero-area triangles the surface is closed without (`repair`). Tolerances are
//! relative to the bounding-box diagonal (docs/method.md §3).

use crate::core::tolerance::{DEGENERATE_AREA_TOLERANCE, SNAP_ANGLE, WELD_TOLERANCE, ZERO_VOLUME_TOLERANCE};
use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;

use crate::geom::Vec3;

mod compound;
mod ply;
mod repair;
mod solid;

use repair::Degeneracy;

pub use compound::MAX_PIECE_INTERSECTIONS;

/// A closed, manifold, outward-wound triangle mesh with welded vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, in the file's units.
    pub vertices: Vec<Vec3>,
    /// Vertex indices of each triangle, counter-clockwise seen from outside.
    pub triangles: Vec<[usize; 3]>,
    /// Zero-area triangles of the file that were removed (see `repair`): they carry no surface.
    pub removed_triangles: usize,
}

/// Uniform-density mass properties of the enclosed solid.
#[derive(Clone, Debug, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume (object units cubed).
    pub volume: f64,
    /// Volume centroid.
    pub center_of_mass: Vec3,
    /// Largest distance from the centre of mass to a vertex: the torque scale of docs/method.md §3.
    pub r_max: f64,
    /// Lower corner of the axis-aligned bounding box.
    pub bbox_min: Vec3,
    /// Upper corner of the axis-aligned bounding box.
    pub bbox_max: Vec3,
    /// Length of the bounding box's diagonal: the object's size, that relative tolerances scale by.
    pub bbox_diagonal: f64,
}

/// Why a mesh file was rejected: it cannot be read, or it is not one closed, manifold, outward-wound
/// solid of a supported size (docs/method.md §2).
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Unreadable {
        /// The path as given.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Neither the content nor the extension names OBJ, STL, OFF or PLY.
    #[error("{file}: unknown mesh format (expected OBJ, STL, OFF or PLY by content or extension)")]
    UnknownFormat {
        /// The file name.
        file: String,
    },
    /// The file ends before its content is complete.
    #[error("{file}: truncated {format} file: {detail}")]
    Truncated {
        /// The file name.
        file: String,
        /// The format it was read as.
        format: &'static str,
        /// What was missing.
        detail: String,
    },
    /// The file's content does not follow its format.
    #[error("{file}: cannot parse {format}: {detail}")]
    Parse {
        /// The file name.
        file: String,
        /// The format it was read as.
        format: &'static str,
        /// What could not be parsed.
        detail: String,
    },
    /// The file holds no triangles.
    #[error("empty mesh: no triangles")]
    Empty,
    /// A vertex has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFinite {
        /// Index of the vertex in the file.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
        /// Its z coordinate.
        z: f64,
    },
    /// A face refers to a vertex the file does not have.
    #[error("vertex index out of range: {detail}")]
    IndexOutOfRange {
        /// Which index, and where.
        detail: String,
    },
    /// A triangle whose corners weld together or whose area is below the tolerance, which the rest of
    /// the surface is not closed without (else it is removed, see `repair`).
    #[error("degenerate triangle {triangle} {vertices:?}: {reason}")]
    DegenerateTriangle {
        /// Index of the triangle.
        triangle: usize,
        /// Its vertex indices.
        vertices: [usize; 3],
        /// What makes it degenerate.
        reason: String,
    },
    /// Fewer than the 4 triangles of the smallest closed polyhedron.
    #[error("a closed polyhedron needs at least 4 triangles, found {count}")]
    TooFewTriangles {
        /// Triangles found.
        count: usize,
    },
    /// An edge with one triangle: the surface has a hole.
    #[error("open mesh: edge {a}-{b} ({pa:?} to {pb:?}) belongs to one triangle only")]
    OpenMesh {
        /// Index of the edge's first vertex.
        a: usize,
        /// Index of the edge's second vertex.
        b: usize,
        /// Position of vertex `a`.
        pa: [f64; 3],
        /// Position of vertex `b`.
        pb: [f64; 3],
    },
    /// An edge shared by more than two triangles.
    #[error("non-manifold mesh: edge {a}-{b} ({pa:?} to {pb:?}) is shared by {count} triangles")]
    NonManifold {
        /// Index of the edge's first vertex.
        a: usize,
        /// Index of the edge's second vertex.
        b: usize,
        /// Position of vertex `a`.
        pa: [f64; 3],
        /// Position of vertex `b`.
        pb: [f64; 3],
        /// Triangles sharing the edge.
        count: usize,
    },
    /// Two neighbouring triangles wound in opposite senses.
    #[error("inconsistent orientation: directed edge {a}->{b} ({pa:?} to {pb:?}) is used by two triangles")]
    InconsistentOrientation {
        /// Index of the directed edge's start vertex.
        a: usize,
        /// Index of the directed edge's end vertex.
        b: usize,
        /// Position of vertex `a`.
        pa: [f64; 3],
        /// Position of vertex `b`.
        pb: [f64; 3],
    },
    /// The enclosed volume is NaN or within the tolerance of zero.
    #[error("the mesh encloses (almost) no volume: |{volume:e}| <= {tolerance:e}")]
    ZeroVolume {
        /// The signed enclosed volume (object units cubed).
        volume: f64,
        /// `ZERO_VOLUME_TOLERANCE` times the bounding-box diagonal cubed.
        tolerance: f64,
    },
    /// The bounding-box diagonal is outside `MIN_DIAGONAL` to `MAX_DIAGONAL`.
    #[error(
        "the object's size (bounding-box diagonal {diagonal:e}) is outside the supported range \
         {MIN_DIAGONAL:e} to {MAX_DIAGONAL:e}: rescale it (change its units)"
    )]
    SizeOutOfRange {
        /// The bounding-box diagonal (object units).
        diagonal: f64,
    },
    /// The bounding-box centre is more than `MAX_OFFSET_RATIO` diagonals from the origin.
    #[error(
        "the object lies {ratio:.1e} of its own size from the origin (limit {MAX_OFFSET_RATIO:e}): coordinates \
         this far out keep too few digits of its shape to place contacts on it; move it near the origin"
    )]
    FarFromOrigin {
        /// Largest coordinate of the bounding-box centre, in bounding-box diagonals.
        ratio: f64,
    },
    /// Two solids touch at a single vertex.
    #[error("the surface pinches at vertex {vertex} ({p:?}): solids touching at a point are not one solid")]
    PinchedVertex {
        /// Index of the vertex.
        vertex: usize,
        /// Its position.
        p: [f64; 3],
    },
    /// The mesh holds several solids that are not accepted as one union of convex pieces that meet.
    #[error(
        "the mesh holds {count} separate solids ({detail}): quadgrasp grasps one solid, or the union of \
         convex pieces that meet; split the file"
    )]
    SeparateSolids {
        /// Number of solids.
        count: usize,
        /// Why they are not accepted as one solid.
        detail: String,
    },
    /// A closed surface lies inside another (a cavity or a nested solid).
    #[error(
        "the mesh has {count} closed surfaces, one inside another (a cavity or a nested solid): only the \
         outer surface can be touched; remove the inner one (a cavity also moves the centre of mass: give --com)"
    )]
    NestedShells {
        /// Number of closed surfaces.
        count: usize,
    },
    /// Two triangles of the surface cross each other.
    #[error("self-intersecting surface: triangles {a} and {b} cross each other")]
    SelfIntersection {
        /// Index of one triangle.
        a: usize,
        /// Index of the other.
        b: usize,
    },
}

/// Smallest and largest bounding-box diagonal accepted: volumes (diagonal³) and wrench products stay
/// far from underflow and overflow, and any physical unit fits.
pub const MIN_DIAGONAL: f64 = 1e-30;
/// Largest bounding-box diagonal accepted (see `MIN_DIAGONAL`).
pub const MAX_DIAGONAL: f64 = 1e30;
/// Largest distance of the bounding-box centre from the origin, in diagonals: a world coordinate then
/// carries the object's shape to 1e6 × 2.2e-16 ≈ 2e-10 of its size, well inside the 1e-7 the
/// verification allows (at 1e12 diagonals contacts would be 3.5e-5 off the surface).
pub const MAX_OFFSET_RATIO: f64 = 1e6;

/// Reads a mesh file and returns it welded, validated and oriented outward.
pub fn load_mesh(path: &Path) -> Result<TriMesh, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Unreadable {
        path: path.display().to_string(),
        source,
    })?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    parse_mesh(&bytes, &name)
}

/// Parses a mesh held in memory; `file_name` supplies the extension fallback and error context.
pub fn parse_mesh(bytes: &[u8], file_name: &str) -> Result<TriMesh, MeshError> {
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
    TriMesh::from_raw(vertices, triangles)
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

type Raw = (Vec<Vec3>, Vec<[usize; 3]>);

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
struct Fmt<'a> {
    file: &'a str,
    format: &'static str,
}

impl Fmt<'_> {
    /// Details may quote a parser crate's text: kept to one short printable line.
    fn parse(self, detail: impl Into<String>) -> MeshError {
        MeshError::Parse {
            file: self.file.to_string(),
            format: self.format,
            detail: one_line(&detail.into()),
        }
    }

    fn truncated(self, detail: impl Into<String>) -> MeshError {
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
fn shown(bytes: &[u8]) -> String {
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

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn bbox(points: impl Iterator<Item = Vec3>) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    (lo, hi)
}

/// Six times the signed volume, with the tetrahedra apexed at `origin` to limit cancellation.
fn signed_volume6(vertices: &[Vec3], triangles: &[[usize; 3]], origin: &Vec3) -> f64 {
    triangles.iter().map(|t| tet6(vertices, t, origin)).sum()
}

/// Six times the signed volume of the tetrahedron (origin, triangle).
fn tet6(vertices: &[Vec3], t: &[usize; 3], origin: &Vec3) -> f64 {
    let (a, b, c) = (
        vertices[t[0]] - origin,
        vertices[t[1]] - origin,
        vertices[t[2]] - origin,
    );
    a.dot(&b.cross(&c))
}

/// Merges vertices within `tol` of an earlier one of the same group, hashing on a grid of cell `tol` and
/// checking the 27 neighbouring cells. Returns the welded vertex list and the old-to-new index map.
fn weld(vertices: &[Vec3], groups: &[u32], tol: f64) -> (Vec<Vec3>, Vec<usize>) {
    let mut grid: HashMap<(u32, [i64; 3]), Vec<usize>> = HashMap::new();
    let mut welded: Vec<Vec3> = Vec::new();
    let mut map = Vec::with_capacity(vertices.len());
    let cell = |p: &Vec3| {
        [
            (p.x / tol).floor() as i64,
            (p.y / tol).floor() as i64,
            (p.z / tol).floor() as i64,
        ]
    };
    for (p, &group) in vertices.iter().zip(groups) {
        let c = cell(p);
        let mut found: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(group, [c[0] + dx, c[1] + dy, c[2] + dz])) {
                        for &w in list {
                            if (welded[w] - p).norm() <= tol && found.is_none_or(|f| w < f) {
                                found = Some(w);
                            }
                        }
                    }
                }
            }
        }
        let id = found.unwrap_or_else(|| {
            welded.push(*p);
            grid.entry((group, c)).or_default().push(welded.len() - 1);
            welded.len() - 1
        });
        map.push(id);
    }
    (welded, map)
}

impl TriMesh {
    /// Welds, validates and orients outward a raw triangle soup. Vertices are renumbered in order
    /// of first use; vertices no triangle uses are dropped (they are not part of the surface and
    /// must not enlarge the bbox or r_max). Triangles keep their order.
    pub fn from_raw(vertices: Vec<Vec3>, file_triangles: Vec<[usize; 3]>) -> Result<TriMesh, MeshError> {
        let triangles = &file_triangles;
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        if let Some((i, v)) = vertices
            .iter()
            .enumerate()
            .find(|(_, v)| !v.iter().all(|c| c.is_finite()))
        {
            return Err(MeshError::NonFinite {
                vertex: i,
                x: v.x,
                y: v.y,
                z: v.z,
            });
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i >= vertices.len()) {
                let shown = if i == usize::MAX {
                    "a negative index".to_string()
                } else {
                    format!("vertex {i}")
                };
                return Err(MeshError::IndexOutOfRange {
                    detail: format!("triangle {t} uses {shown} but there are {} vertices", vertices.len()),
                });
            }
        }
        if triangles.len() < 4 {
            return Err(MeshError::TooFewTriangles { count: triangles.len() });
        }

        // Keep only used vertices, in first-use order, so the result depends neither on unused data nor
        // on how a reader numbered the vertices (a face's polygon starts at its lowest-numbered one).
        let mut remap = vec![usize::MAX; vertices.len()];
        let mut used = Vec::new();
        for tri in triangles {
            for &i in tri {
                if remap[i] == usize::MAX {
                    remap[i] = used.len();
                    used.push(vertices[i]);
                }
            }
        }
        let (lo, hi) = bbox(used.iter().copied());
        // the diagonal from scaled extents, so that a huge object reports its size instead of inf
        let extent = hi - lo;
        let big = extent.amax();
        let diag = if big > 0.0 { big * (extent / big).norm() } else { 0.0 };
        if !(MIN_DIAGONAL..=MAX_DIAGONAL).contains(&diag) {
            return Err(MeshError::SizeOutOfRange { diagonal: diag });
        }
        let ratio = ((hi + lo) * 0.5).amax() / diag;
        if ratio > MAX_OFFSET_RATIO {
            return Err(MeshError::FarFromOrigin { ratio });
        }
        let triangles: Vec<[usize; 3]> = triangles.iter().map(|t| t.map(|i| remap[i])).collect();
        let result = TriMesh::welded_solid(&used, &triangles, &vec![0; used.len()], &file_triangles, lo, hi, diag);
        match result {
            // Convex pieces that touch at a vertex or along an edge (decompositions do) weld into one
            // pinched or non-manifold shell; welded each on its own, they may be the pieces of one union.
            Err(MeshError::NonManifold { .. } | MeshError::PinchedVertex { .. }) => {
                let (labels, count) = compound::shell_labels(used.len(), &triangles);
                let mut groups = vec![0; used.len()];
                for (t, &label) in triangles.iter().zip(&labels) {
                    t.iter().for_each(|&v| groups[v] = label);
                }
                match count {
                    1 => result,
                    _ => TriMesh::welded_solid(&used, &triangles, &groups, &file_triangles, lo, hi, diag).or(result),
                }
            }
            other => other,
        }
    }

    /// Welds `vertices` within each of their `groups`, then removes or refuses degenerate triangles and
    /// validates the surface; `file_triangles` name a degenerate triangle as the file has it.
    fn welded_solid(
        used: &[Vec3],
        triangles: &[[usize; 3]],
        groups: &[u32],
        file_triangles: &[[usize; 3]],
        lo: Vec3,
        hi: Vec3,
        diag: f64,
    ) -> Result<TriMesh, MeshError> {
        let (welded, weld_map) = weld(used, groups, WELD_TOLERANCE * diag);
        let tris: Vec<[usize; 3]> = triangles.iter().map(|t| t.map(|i| weld_map[i])).collect();

        let area_tol = DEGENERATE_AREA_TOLERANCE * diag * diag;
        let first_degenerate = tris
            .iter()
            .enumerate()
            .find_map(|(t, tri)| repair::degeneracy(&welded, tri, area_tol).map(|d| (t, d)));
        if let Some((t, kind)) = first_degenerate {
            let error = MeshError::DegenerateTriangle {
                triangle: t,
                vertices: file_triangles[t],
                reason: match kind {
                    Degeneracy::Collapsed => "two corners are the same vertex after welding".to_string(),
                    Degeneracy::Flat(area) => format!("area {area:e} is below the tolerance {area_tol:e}"),
                },
            };
            // Removed only if the rest is closed on the same vertices (else refused as before); what is
            // wrong with that closed rest is reported as such.
            let mut repaired = tris;
            match repair::remove_degenerate(&welded, &mut repaired, area_tol) {
                Some(n) if uses_every_vertex(welded.len(), &repaired) => {
                    // an open or non-manifold rest: the degenerate triangle was needed, so it is the error
                    let mut mesh = TriMesh::validated(welded, repaired, lo, hi, diag).map_err(|e| match e {
                        MeshError::OpenMesh { .. }
                        | MeshError::NonManifold { .. }
                        | MeshError::InconsistentOrientation { .. } => error,
                        other => other,
                    })?;
                    mesh.removed_triangles = n;
                    return Ok(mesh);
                }
                _ => return Err(error),
            }
        }
        TriMesh::validated(welded, tris, lo, hi, diag)
    }

    /// The checks on a welded surface without degenerate triangles: closed, manifold, one solid, volume,
    /// no self-intersection; then wound outward.
    fn validated(
        welded: Vec<Vec3>,
        mut tris: Vec<[usize; 3]>,
        lo: Vec3,
        hi: Vec3,
        diag: f64,
    ) -> Result<TriMesh, MeshError> {
        check_topology(&welded, &tris)?;
        solid::check_vertex_fans(&welded, &tris)?;
        let (shells, count) = compound::shell_labels(welded.len(), &tris);
        let shell_volumes6 = compound::shell_volumes6(&welded, &tris, &shells, count, &((lo + hi) * 0.5));
        if count > 1 {
            compound::check_pieces(&welded, &tris, &shells, count, &shell_volumes6, diag)?;
        }

        let volume6: f64 = shell_volumes6.iter().sum();
        let tolerance = ZERO_VOLUME_TOLERANCE * diag.powi(3);
        let volume = volume6 / 6.0;
        if volume.is_nan() || volume.abs() <= tolerance {
            return Err(MeshError::ZeroVolume { volume, tolerance });
        }
        if let Some((a, b)) = solid::self_intersection(&welded, &tris, &shells, diag) {
            return Err(MeshError::SelfIntersection { a, b });
        }
        if volume6 < 0.0 {
            for t in &mut tris {
                t.swap(1, 2);
            }
        }
        Ok(TriMesh {
            vertices: welded,
            triangles: tris,
            removed_triangles: 0,
        })
    }

    /// Volume, centroid, r_max and bounding box of the enclosed solid (uniform density); for convex
    /// pieces, of their union.
    pub fn mass_properties(&self) -> MassProperties {
        let (bbox_min, bbox_max) = bbox(self.vertices.iter().copied());
        let origin = (bbox_min + bbox_max) * 0.5;
        let diag = (bbox_max - bbox_min).norm();
        let (shells, count) = compound::shell_labels(self.vertices.len(), &self.triangles);
        // Loading checked the pieces within the budget; a rigid motion or scaling keeps their overlaps.
        let union = (count > 1)
            .then(|| {
                let budget = 2 * compound::MAX_PIECE_INTERSECTIONS;
                compound::union_volume_centroid(&self.vertices, &self.triangles, &shells, count, diag, budget)
            })
            .flatten();
        let (volume, center_of_mass) = union.unwrap_or_else(|| {
            let mut volume6 = 0.0;
            let mut moment = Vec3::zeros();
            for t in &self.triangles {
                let v6 = tet6(&self.vertices, t, &origin);
                volume6 += v6;
                // Centroid of the tetrahedron (origin, a, b, c) is (a + b + c) / 4.
                let (a, b, c) = (self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]);
                moment += (a + b + c - origin * 3.0) * (v6 / 4.0);
            }
            (volume6 / 6.0, origin + moment / volume6)
        });
        let r_max = self
            .vertices
            .iter()
            .map(|v| (v - center_of_mass).norm())
            .fold(0.0, f64::max);
        MassProperties {
            volume,
            center_of_mass,
            r_max,
            bbox_min,
            bbox_max,
            bbox_diagonal: (bbox_max - bbox_min).norm(),
        }
    }

    /// Length of the bounding box's diagonal, the scale every relative tolerance multiplies.
    pub fn bbox_diagonal(&self) -> f64 {
        let (lo, hi) = bbox(self.vertices.iter().copied());
        (hi - lo).norm()
    }

    /// Number of shells: 1 for an ordinary solid, more for the union of convex pieces (`compound`).
    pub fn pieces(&self) -> usize {
        compound::shell_labels(self.vertices.len(), &self.triangles).1
    }

    /// Whether the plane `normal · x = offset` (inward `normal`) has the whole object on its inner side,
    /// up to `tol`: a face in it lies on the boundary of the solid even when the solid is a union.
    pub fn supported_by(&self, normal: &Vec3, offset: f64, tol: f64) -> bool {
        compound::supports(&self.vertices, normal, offset, tol)
    }

    /// Applies `f` to every vertex; if `f` mirrors space the winding is flipped to stay outward.
    /// Topology is kept as is, so `f` should be injective (a rigid motion, scaling or reflection).
    pub fn transformed(&self, f: impl Fn(&Vec3) -> Vec3) -> TriMesh {
        let vertices: Vec<Vec3> = self.vertices.iter().map(f).collect();
        let mut triangles = self.triangles.clone();
        let (lo, hi) = bbox(vertices.iter().copied());
        if signed_volume6(&vertices, &triangles, &((lo + hi) * 0.5)) < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }
        TriMesh {
            vertices,
            triangles,
            removed_triangles: self.removed_triangles,
        }
    }

    /// Inward unit normal of every triangle, in triangle order: the face normals of a mesh with no
    /// coplanar neighbours (the icospheres) without running [`crate::faces::extract_faces`].
    pub fn triangle_normals(&self) -> Vec<Vec3> {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]);
                -(b - a).cross(&(c - a)).normalize()
            })
            .collect()
    }

    /// `p` put back on the real triangles of its face (those whose inward normal is within
    /// [`SNAP_ANGLE`] of `inward`) when it is farther than `keep_within` from them; `p` itself
    /// otherwise, or when there are none. A planar face merges triangles that are only coplanar within
    /// the face tolerances (METHOD.md §3), so a point placed on the merged polygon can be off the real
    /// surface by up to that tolerance; points already close (exactly planar faces, float32 rounding)
    /// stay as constructed. The point moves along `along` (the contact's force direction) onto the
    /// nearest triangle it meets that way, which leaves the force's line, and so the grasp's
    /// equilibrium, unchanged; only where no triangle is met does it go to the nearest point.
    pub fn snap_to_surface(&self, p: &Vec3, inward: &Vec3, along: &Vec3, keep_within: f64) -> Vec3 {
        let cos = SNAP_ANGLE.cos();
        let face: Vec<[Vec3; 3]> = self
            .triangles
            .iter()
            .map(|t| [self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]])
            .filter(|[a, b, c]| {
                let n = (c - a).cross(&(b - a)); // inward for an outward-wound triangle
                n.dot(inward) >= cos * n.norm() * inward.norm()
            })
            .collect();
        let nearest = face
            .iter()
            .map(|[a, b, c]| closest_on_triangle(p, a, b, c))
            .min_by(|x, y| (x - p).norm_squared().total_cmp(&(y - p).norm_squared()))
            .unwrap_or(*p);
        if (nearest - p).norm() <= keep_within {
            return *p;
        }
        // p + t·along on a triangle's plane, kept where it lies in that triangle (within rounding)
        let on_line = face
            .iter()
            .filter_map(|[a, b, c]| {
                let n = (c - a).cross(&(b - a));
                let facing = n.dot(along);
                if !(facing.abs() > 0.1 * n.norm() * along.norm()) {
                    return None;
                }
                let t = n.dot(&(a - p)) / facing;
                let q = p + along * t;
                ((closest_on_triangle(&q, a, b, c) - q).norm() <= 1e-3 * keep_within).then_some((t.abs(), q))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0));
        // a force inside its friction cone meets the plane after about distance / cos(angle to normal)
        match on_line {
            Some((t, q)) if t <= 4.0 * (nearest - p).norm() => q,
            _ => nearest,
        }
    }

    /// Total surface area.
    pub fn surface_area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }
}

/// The point of triangle abc nearest to p (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Whether every vertex index below `count` occurs in `tris`.
fn uses_every_vertex(count: usize, tris: &[[usize; 3]]) -> bool {
    let mut used = vec![false; count];
    tris.iter().flatten().for_each(|&v| used[v] = true);
    used.into_iter().all(|u| u)
}

/// Every undirected edge must have exactly two triangles that traverse it in opposite directions.
/// Problems are reported non-manifold first, then open, then orientation, each at its smallest edge,
/// so the message does not depend on hash order.
fn check_topology(vertices: &[Vec3], tris: &[[usize; 3]]) -> Result<(), MeshError> {
    // Undirected edge -> (uses a->b with a<b, uses b->a).
    let mut edges: HashMap<(usize, usize), (u32, u32)> = HashMap::with_capacity(tris.len() * 3 / 2);
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    let mut sorted: Vec<_> = edges.into_iter().collect();
    sorted.sort_unstable_by_key(|(k, _)| *k);
    let pts = |a: usize, b: usize| (arr(&vertices[a]), arr(&vertices[b]));
    if let Some(&((a, b), (f, r))) = sorted.iter().find(|(_, (f, r))| f + r > 2) {
        let (pa, pb) = pts(a, b);
        return Err(MeshError::NonManifold {
            a,
            b,
            pa,
            pb,
            count: (f + r) as usize,
        });
    }
    if let Some(&((a, b), (f, _))) = sorted.iter().find(|(_, (f, r))| f + r == 1) {
        let (a, b) = if f == 1 { (a, b) } else { (b, a) };
        let (pa, pb) = pts(a, b);
        return Err(MeshError::OpenMesh { a, b, pa, pb });
    }
    if let Some(&((a, b), (f, _))) = sorted.iter().find(|(_, (f, r))| *f == 2 || *r == 2) {
        let (a, b) = if f == 2 { (a, b) } else { (b, a) };
        let (pa, pb) = pts(a, b);
        return Err(MeshError::InconsistentOrientation { a, b, pa, pb });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square of two triangles bent by 1e-6 along its diagonal: a point on the merged plane goes
    /// back onto the real triangle along the force, so its moment about any point is unchanged.
    #[test]
    fn snapping_moves_a_contact_along_its_force_line() {
        let mesh = TriMesh {
            vertices: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 1e-6),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            // wound clockwise seen from +z: outward normal −z, inward +z
            triangles: vec![[0, 2, 1], [0, 3, 2]],
            removed_triangles: 0,
        };
        let inward = Vec3::new(0.0, 0.0, 1.0);
        let p = Vec3::new(0.7, 0.2, 0.0); // on the merged plane z = 0, below triangle 0-1-2
        let force = Vec3::new(0.3, -0.2, 1.0).normalize();
        let q = mesh.snap_to_surface(&p, &inward, &force, 1e-9);
        let [a, b, c] = [0, 2, 1].map(|i| mesh.vertices[i]);
        assert!(
            (closest_on_triangle(&q, &a, &b, &c) - q).norm() < 1e-15,
            "{q:?} on the triangle"
        );
        assert!(
            (q - p).cross(&force).norm() < 1e-15,
            "{q:?} on the force's line through {p:?}"
        );
        assert!((q - p).norm() > 1e-8, "it moved");
        // within keep_within nothing moves
        assert_eq!(mesh.snap_to_surface(&p, &inward, &force, 1e-5), p);
        // a force along the plane meets no triangle: the nearest point
        let flat = Vec3::new(1.0, 0.0, 0.0);
        let r = mesh.snap_to_surface(&p, &inward, &flat, 1e-9);
        assert!((r - closest_on_triangle(&p, &a, &b, &c)).norm() < 1e-15);
    }
}
