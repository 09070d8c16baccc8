//! A small PLY reader (ASCII, binary little- and big-endian) that trusts nothing in the header: every
//! element count is checked against the bytes the file actually holds before anything is read or
//! allocated, and every error is one short line that quotes at most a few sanitised bytes of the file.
//! Only `vertex` (x, y, z) and `face` (`vertex_indices` or `vertex_index`) are used; other elements are
//! read past.

use super::read::{shown, Fmt, Raw};
use crate::geom::Vec3;
use crate::mesh::MeshError;

/// The longest header accepted: headers are a few hundred bytes; this keeps a bogus file from being
/// scanned line by line as if it were one.
const MAX_HEADER: usize = 64 * 1024;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum Kind {
    Scalar(Scalar),
    /// A list: the type of its length, the type of its items.
    List(Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

#[derive(Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// Reads the mesh of a PLY file.
pub(super) fn read_ply(bytes: &[u8], fmt: Fmt<'_>) -> Result<Raw, MeshError> {
    let (encoding, elements, body) = header(bytes, fmt)?;
    let mut source: Box<dyn Values + '_> = match encoding {
        Encoding::Ascii => Box::new(Ascii::new(body, fmt)),
        Encoding::Little => Box::new(Binary {
            bytes: body,
            pos: 0,
            big: false,
            fmt,
        }),
        Encoding::Big => Box::new(Binary {
            bytes: body,
            pos: 0,
            big: true,
            fmt,
        }),
    };
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for e in &elements {
        match e.name.as_str() {
            "vertex" => {
                let pick = |axis: &str| {
                    e.properties
                        .iter()
                        .position(|p| p.name == axis && matches!(p.kind, Kind::Scalar(_)))
                        .ok_or_else(|| fmt.parse(format!("element vertex has no scalar property {axis}")))
                };
                let axes = [pick("x")?, pick("y")?, pick("z")?];
                // the count was bounded by the file size in `header`
                vertices.reserve_exact(e.count as usize);
                let mut row = vec![0.0; e.properties.len()];
                for k in 0..e.count {
                    for (p, slot) in e.properties.iter().zip(row.iter_mut()) {
                        match p.kind {
                            Kind::Scalar(s) => *slot = source.scalar(s, "vertex", k)?,
                            Kind::List(c, s) => source.skip_list(c, s, "vertex", k)?,
                        }
                    }
                    vertices.push(Vec3::new(row[axes[0]], row[axes[1]], row[axes[2]]));
                }
            }
            "face" => {
                let list = e
                    .properties
                    .iter()
                    .position(|p| {
                        (p.name == "vertex_indices" || p.name == "vertex_index")
                            && matches!(p.kind, Kind::List(_, s) if s.is_integer())
                    })
                    .ok_or_else(|| fmt.parse("element face has no integer list vertex_indices"))?;
                let mut idx = Vec::new();
                for k in 0..e.count {
                    for (j, p) in e.properties.iter().enumerate() {
                        match p.kind {
                            Kind::Scalar(s) => {
                                source.scalar(s, "face", k)?;
                            }
                            Kind::List(c, s) if j == list => {
                                idx.clear();
                                let n = source.list_len(c, s, "face", k)?;
                                for _ in 0..n {
                                    // negative indices become usize::MAX: validation reports them
                                    let i = source.scalar(s, "face", k)?;
                                    idx.push(if i >= 0.0 { i as usize } else { usize::MAX });
                                }
                                if idx.len() < 3 {
                                    return Err(fmt.parse(format!("face {k} has {n} vertices, needs at least 3")));
                                }
                                triangles.extend((1..idx.len() - 1).map(|j| [idx[0], idx[j], idx[j + 1]]));
                            }
                            Kind::List(c, s) => source.skip_list(c, s, "face", k)?,
                        }
                    }
                }
            }
            other => {
                for k in 0..e.count {
                    for p in &e.properties {
                        match p.kind {
                            Kind::Scalar(s) => {
                                source.scalar(s, other, k)?;
                            }
                            Kind::List(c, s) => source.skip_list(c, s, other, k)?,
                        }
                    }
                }
            }
        }
    }
    source.finish()?;
    Ok((vertices, triangles))
}

/// Parses the header: encoding, elements (counts bounded by the body size), and the body bytes.
fn header<'a>(bytes: &'a [u8], fmt: Fmt<'_>) -> Result<(Encoding, Vec<Element>, &'a [u8]), MeshError> {
    let magic = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
    if magic.strip_suffix(b"\r").unwrap_or(magic).trim_ascii() != b"ply" {
        return Err(fmt.parse(format!("the first line is {}, not \"ply\"", shown(magic))));
    }
    let window = &bytes[..bytes.len().min(MAX_HEADER)];
    let mut pos = 0;
    let mut lines = Vec::new();
    let body_start = loop {
        let Some(len) = window[pos..].iter().position(|&b| b == b'\n') else {
            return Err(if bytes.len() > MAX_HEADER {
                fmt.parse(format!("no end_header in the first {MAX_HEADER} bytes"))
            } else {
                fmt.truncated("the header has no end_header line")
            });
        };
        let line = &window[pos..pos + len];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        pos += len + 1;
        let text = std::str::from_utf8(line)
            .map_err(|_| fmt.parse(format!("header line {} is not text: {}", lines.len() + 1, shown(line))))?;
        if text.trim() == "end_header" {
            break pos;
        }
        lines.push(text);
    };
    let body = &bytes[body_start..];
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.iter().enumerate().skip(1) {
        let at = n + 1;
        let tokens: Vec<&str> = line.split_whitespace().collect();
        match tokens.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match tokens.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Little,
                    Some("binary_big_endian") => Encoding::Big,
                    _ => return Err(fmt.parse(format!("header line {at}: unknown format {}", shown(line.as_bytes())))),
                });
            }
            Some("element") => {
                let [_, name, count] = tokens[..] else {
                    return Err(fmt.parse(format!("header line {at}: expected \"element NAME COUNT\"")));
                };
                let count: u64 = count.parse().map_err(|_| {
                    fmt.parse(format!(
                        "header line {at}: element {} count {} is not a number below 2^64",
                        shown(name.as_bytes()),
                        shown(count.as_bytes())
                    ))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| fmt.parse(format!("header line {at}: property before any element")))?;
                let ty = |t: &str| {
                    Scalar::parse(t).ok_or_else(|| {
                        fmt.parse(format!(
                            "header line {at}: unknown property type {}",
                            shown(t.as_bytes())
                        ))
                    })
                };
                let (kind, name) = match tokens[..] {
                    [_, "list", c, s, name] => {
                        let c = ty(c)?;
                        if !c.is_integer() {
                            return Err(fmt.parse(format!("header line {at}: a list length must be an integer type")));
                        }
                        (Kind::List(c, ty(s)?), name)
                    }
                    [_, s, name] => (Kind::Scalar(ty(s)?), name),
                    _ => return Err(fmt.parse(format!("header line {at}: expected \"property TYPE NAME\""))),
                };
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            Some(_) => return Err(fmt.parse(format!("header line {at}: unknown keyword {}", shown(line.as_bytes())))),
        }
    }
    let encoding = encoding.ok_or_else(|| fmt.parse("the header has no format line"))?;
    // Every entry takes at least this many body bytes: a binary scalar its size, a list its length,
    // an ASCII value at least one character and a separator.
    let mut least: u128 = 0;
    for e in &elements {
        if e.properties.is_empty() && e.count > 0 {
            return Err(fmt.parse(format!(
                "element {} announces {} entries but has no properties",
                shown(e.name.as_bytes()),
                e.count
            )));
        }
        let per_entry: u64 = e
            .properties
            .iter()
            .map(|p| match (encoding, &p.kind) {
                (Encoding::Ascii, _) => 2,
                (_, Kind::Scalar(s)) | (_, Kind::List(s, _)) => s.size() as u64,
            })
            .sum();
        least += e.count as u128 * per_entry as u128;
        // ASCII: the last value needs no separator after it
        if least > body.len() as u128 + 1 {
            return Err(fmt.truncated(format!(
                "the header announces {} {} entries (at least {least} bytes with those before) but {} bytes follow it",
                e.count,
                shown(e.name.as_bytes()),
                body.len()
            )));
        }
    }
    Ok((encoding, elements, body))
}

/// Sequential access to the body's values, whatever the encoding.
trait Values {
    /// The next value, read as `ty`, of entry `k` of `element`.
    fn scalar(&mut self, ty: Scalar, element: &str, k: u64) -> Result<f64, MeshError>;
    /// Checked that the file can still hold `len` items of `item` before anything is read.
    fn list_len(&mut self, len_ty: Scalar, item: Scalar, element: &str, k: u64) -> Result<u64, MeshError>;
    /// Data left after the last element.
    fn finish(&mut self) -> Result<(), MeshError>;

    fn skip_list(&mut self, len_ty: Scalar, item: Scalar, element: &str, k: u64) -> Result<(), MeshError> {
        for _ in 0..self.list_len(len_ty, item, element, k)? {
            self.scalar(item, element, k)?;
        }
        Ok(())
    }
}

/// A value stored as `ty` must be a whole number in its range when `ty` is an integer type.
fn check_range(v: f64, ty: Scalar) -> bool {
    let (lo, hi) = match ty {
        Scalar::I8 => (i8::MIN as f64, i8::MAX as f64),
        Scalar::U8 => (0.0, u8::MAX as f64),
        Scalar::I16 => (i16::MIN as f64, i16::MAX as f64),
        Scalar::U16 => (0.0, u16::MAX as f64),
        Scalar::I32 => (i32::MIN as f64, i32::MAX as f64),
        Scalar::U32 => (0.0, u32::MAX as f64),
        Scalar::F32 | Scalar::F64 => return true,
    };
    v.fract() == 0.0 && v >= lo && v <= hi
}

struct Ascii<'a> {
    tokens: std::slice::Split<'a, u8, fn(&u8) -> bool>,
    remaining: usize,
    fmt: Fmt<'a>,
}

impl<'a> Ascii<'a> {
    fn new(body: &'a [u8], fmt: Fmt<'a>) -> Ascii<'a> {
        let is_space: fn(&u8) -> bool = |b| b.is_ascii_whitespace();
        Ascii {
            tokens: body.split(is_space),
            remaining: body.len(),
            fmt,
        }
    }

    fn next_token(&mut self, element: &str, k: u64) -> Result<&'a [u8], MeshError> {
        for t in self.tokens.by_ref() {
            self.remaining = self.remaining.saturating_sub(t.len() + 1);
            if !t.is_empty() {
                return Ok(t);
            }
        }
        Err(self
            .fmt
            .truncated(format!("the data ends inside {} {k}", shown(element.as_bytes()))))
    }
}

impl Values for Ascii<'_> {
    fn scalar(&mut self, ty: Scalar, element: &str, k: u64) -> Result<f64, MeshError> {
        let t = self.next_token(element, k)?;
        let v = std::str::from_utf8(t).ok().and_then(|s| {
            if ty.is_integer() {
                s.parse::<i64>().ok().map(|i| i as f64)
            } else {
                // nan and inf parse; validation then names the vertex with a non-finite coordinate
                s.parse::<f64>().ok()
            }
        });
        match v {
            Some(v) if check_range(v, ty) => Ok(v),
            _ => Err(self.fmt.parse(format!(
                "{} {k}: {} is not a {ty:?} value",
                shown(element.as_bytes()),
                shown(t)
            ))),
        }
    }

    fn list_len(&mut self, len_ty: Scalar, _item: Scalar, element: &str, k: u64) -> Result<u64, MeshError> {
        let n = self.scalar(len_ty, element, k)?;
        if n < 0.0 || n * 2.0 > self.remaining as f64 + 1.0 {
            return Err(self.fmt.parse(format!(
                "{} {k}: a list of {n} items does not fit in the rest of the file",
                shown(element.as_bytes())
            )));
        }
        Ok(n as u64)
    }

    fn finish(&mut self) -> Result<(), MeshError> {
        match self.tokens.find(|t| !t.is_empty()) {
            Some(t) => Err(self
                .fmt
                .parse(format!("unexpected data after the last element: {}", shown(t)))),
            None => Ok(()),
        }
    }
}

struct Binary<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
    fmt: Fmt<'a>,
}

impl Values for Binary<'_> {
    fn scalar(&mut self, ty: Scalar, element: &str, k: u64) -> Result<f64, MeshError> {
        let n = ty.size();
        let Some(raw) = self.bytes.get(self.pos..self.pos + n) else {
            return Err(self
                .fmt
                .truncated(format!("the data ends inside {} {k}", shown(element.as_bytes()))));
        };
        self.pos += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(raw);
        if self.big {
            b[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }

    fn list_len(&mut self, len_ty: Scalar, item: Scalar, element: &str, k: u64) -> Result<u64, MeshError> {
        let n = self.scalar(len_ty, element, k)?;
        let left = (self.bytes.len() - self.pos) as f64;
        if n < 0.0 || n * item.size() as f64 > left {
            return Err(self.fmt.truncated(format!(
                "{} {k}: a list of {n} items does not fit in the {left} bytes left",
                shown(element.as_bytes())
            )));
        }
        Ok(n as u64)
    }

    /// Trailing bytes after binary data are padding some exporters add; they are ignored.
    fn finish(&mut self) -> Result<(), MeshError> {
        Ok(())
    }
}
