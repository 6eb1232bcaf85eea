//! PLY clouds through `ply-rs-bw`: the `vertex` element's `x, y, z` (float or double) and colour
//! (`red, green, blue` or `r, g, b`, uchar or float in 0–1); other elements are skipped.

use std::io::BufReader;
use std::path::Path;

use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyAccess, PropertyAccessResult, PropertyDef,
    PropertyType, ScalarType,
};
use ply_rs_bw::writer::Writer;

use crate::cloud::Cloud;
use crate::error::{Error, Place, Result};
use crate::report::Report;

#[derive(Debug, Default, Clone, Copy)]
struct Vertex {
    p: [f32; 3],
    c: [u8; 3],
    attention: f32,
}

fn as_f32(p: &Property) -> Option<f32> {
    Some(match *p {
        Property::Float(v) => v,
        Property::Double(v) => v as f32,
        Property::Char(v) => f32::from(v),
        Property::UChar(v) => f32::from(v),
        Property::Short(v) => f32::from(v),
        Property::UShort(v) => f32::from(v),
        Property::Int(v) => v as f32,
        Property::UInt(v) => v as f32,
        _ => return None,
    })
}

fn as_color(p: &Property) -> Option<u8> {
    match *p {
        Property::UChar(v) => Some(v),
        Property::Float(v) => Some((v.clamp(0.0, 1.0) * 255.0).round() as u8),
        Property::Double(v) => Some((v.clamp(0.0, 1.0) * 255.0).round() as u8),
        Property::UShort(v) => Some((v >> 8) as u8),
        _ => None,
    }
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        let slot = |v: Option<f32>, out: &mut f32| match v {
            Some(v) => {
                *out = v;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        };
        match name {
            "x" => slot(as_f32(&property), &mut self.p[0]),
            "y" => slot(as_f32(&property), &mut self.p[1]),
            "z" => slot(as_f32(&property), &mut self.p[2]),
            "attention" => slot(as_f32(&property), &mut self.attention),
            "red" | "r" | "green" | "g" | "blue" | "b" => {
                let i = match name {
                    "red" | "r" => 0,
                    "green" | "g" => 1,
                    _ => 2,
                };
                match as_color(&property) {
                    Some(c) => {
                        self.c[i] = c;
                        PropertyAccessResult::Set
                    }
                    None => PropertyAccessResult::Ignored,
                }
            }
            _ => PropertyAccessResult::Ignored,
        }
    }

    fn get_float(&self, name: &str) -> Option<f32> {
        match name {
            "x" => Some(self.p[0]),
            "y" => Some(self.p[1]),
            "z" => Some(self.p[2]),
            "attention" => Some(self.attention),
            _ => None,
        }
    }

    fn get_uchar(&self, name: &str) -> Option<u8> {
        match name {
            "red" => Some(self.c[0]),
            "green" => Some(self.c[1]),
            "blue" => Some(self.c[2]),
            _ => None,
        }
    }
}

/// A PLY: its vertices, or, when it has a `face` element, its surface sampled at
/// `points_per_m2` ([`super::mesh`]).
pub(crate) fn read_ply(path: &Path, points_per_m2: f64) -> Result<Cloud> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut reader = Reader::new(BufReader::new(file));
    let vertex_parser = Parser::<Vertex>::new();
    let header =
        vertex_parser.read_header(&mut reader).map_err(|e| Error::parse(path, Place::Header, e.to_string()))?;
    let encoding = match header.encoding {
        Encoding::Ascii => "ascii",
        Encoding::BinaryLittleEndian => "binary_little_endian",
        Encoding::BinaryBigEndian => "binary_big_endian",
    };
    let Some(def) = header.elements.get("vertex") else {
        return Err(Error::parse(path, Place::Header, "no `vertex` element"));
    };
    let fields: Vec<String> = def.properties.keys().cloned().collect();
    for axis in ["x", "y", "z"] {
        if !fields.iter().any(|f| f == axis) {
            return Err(Error::parse(path, Place::Header, format!("the `vertex` element has no `{axis}` property")));
        }
    }
    let has_color = ["red", "green", "blue"].iter().all(|c| fields.iter().any(|f| f == c))
        || ["r", "g", "b"].iter().all(|c| fields.iter().any(|f| f == c));
    let other = Parser::<DefaultElement>::new();
    let mut vertices = Vec::new();
    let has_faces = header.elements.contains_key("face");
    let mut faces: Vec<Vec<usize>> = Vec::new();
    let mut report = Report::default();
    let vertex_is_last = header.elements.keys().last().is_some_and(|k| k == "vertex");
    for (name, element) in &header.elements {
        if name == "vertex" {
            vertices = vertex_parser.read_payload_for_element(&mut reader, element, &header).map_err(|e| {
                let message = e.to_string();
                let message =
                    first_line(message.split_once(": ").filter(|_| e.line().is_some()).map_or(&message, |m| m.1));
                match header.encoding {
                    Encoding::Ascii => {
                        Error::parse(path, Place::Line(e.line().unwrap_or(0) as u64), format!("vertex data: {message}"))
                    }
                    _ => binary_short(path, def)
                        .unwrap_or_else(|| Error::parse(path, Place::Header, format!("binary vertex data: {message}"))),
                }
            })?;
            if vertex_is_last {
                count_trailing(path, reader.get_mut(), def, header.encoding, &mut report)?;
            }
            if !has_faces {
                break;
            }
            continue;
        }
        // another element (before the vertices: read past it), or the faces
        let payload = other
            .read_payload_for_element(&mut reader, element, &header)
            .map_err(|e| Error::parse(path, Place::Header, format!("element `{name}`: {e}")))?;
        if name == "face" {
            faces = payload.iter().filter_map(face_indices).collect();
        }
    }
    if has_faces && !faces.is_empty() {
        // a mesh: its surface, not its vertices
        let p = |i: usize| vertices.get(i).map(|v: &Vertex| v.p.map(f64::from));
        let mut triangles = Vec::new();
        for f in &faces {
            // a polygon as a fan of triangles
            for k in 1..f.len().saturating_sub(1) {
                if let (Some(a), Some(b), Some(c)) = (p(f[0]), p(f[k]), p(f[k + 1])) {
                    triangles.push([a, b, c]);
                }
            }
        }
        return super::mesh::sample(path, &triangles, points_per_m2, &format!("ply {encoding}"));
    }
    Ok(Cloud {
        points: vertices.iter().map(|v| v.p).collect(),
        colors: has_color.then(|| vertices.iter().map(|v| v.c).collect()),
        attention: fields.iter().any(|f| f == "attention").then(|| vertices.iter().map(|v| v.attention).collect()),
        fields,
        format: format!("ply {encoding}"),
        report,
    })
}

/// The first line of a parser's message (ply-rs-bw's can run to several, with Debug dumps).
fn first_line(message: &str) -> &str {
    message.lines().next().unwrap_or(message).trim()
}

/// For binary vertex data that ends early: the error at the byte where the data ends, saying how
/// many of the declared vertices it holds (`None` when the sizes do not tell).
fn binary_short(path: &Path, def: &ElementDef) -> Option<Error> {
    let bytes = std::fs::read(path).ok()?;
    let end = bytes.windows(10).position(|w| w == b"end_header")?;
    let start = end + bytes[end..].iter().position(|&b| b == b'\n')? + 1;
    let record = record_size(def).filter(|&r| r > 0)?;
    let data = bytes.len() - start;
    (data < def.count * record).then(|| {
        Error::parse(
            path,
            Place::Offset(bytes.len() as u64),
            format!(
                "the file ends after {} of the {} vertices the header declares ({record} bytes each)",
                data / record,
                def.count
            ),
        )
    })
}

/// The bytes of one record of `def` when every property is a scalar.
fn record_size(def: &ElementDef) -> Option<usize> {
    def.properties
        .values()
        .map(|p| match &p.data_type {
            PropertyType::Scalar(t) => Some(scalar_size(t)),
            PropertyType::List(..) => None,
        })
        .sum()
}

/// Data after the header's count of vertices (the last element): a header that declares fewer
/// points than the file holds. The extra vertices are counted as skipped, with the count the
/// data implies (whole records for binary, non-blank lines for ascii).
fn count_trailing(
    path: &Path,
    rest: &mut impl std::io::BufRead,
    def: &ElementDef,
    encoding: Encoding,
    report: &mut Report,
) -> Result<()> {
    let mut tail = Vec::new();
    std::io::Read::read_to_end(rest, &mut tail).map_err(|e| Error::read(path, e))?;
    let kind = "scene points after the header's vertex count (ignored)";
    let declared = def.count;
    if encoding == Encoding::Ascii {
        let extra = tail.split(|&b| b == b'\n').filter(|l| l.iter().any(|b| !b.is_ascii_whitespace())).count();
        report.skip_many(kind, extra as u64, || {
            format!("{}: the header declares {declared} vertices, {extra} more lines follow them", path.display())
        });
        return Ok(());
    }
    let extra = match record_size(def) {
        Some(r) if r > 0 => tail.len().div_ceil(r),
        _ => usize::from(!tail.is_empty()),
    };
    report.skip_many(kind, extra as u64, || {
        format!(
            "{}: the header declares {declared} vertices, {} bytes (about {extra} vertices) follow them",
            path.display(),
            tail.len()
        )
    });
    Ok(())
}

fn scalar_size(t: &ScalarType) -> usize {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// A face's vertex indices (`vertex_indices` or `vertex_index`, any integer list type).
fn face_indices(face: &DefaultElement) -> Option<Vec<usize>> {
    let list = face.get("vertex_indices").or_else(|| face.get("vertex_index"))?;
    let to = |v: Vec<i64>| v.into_iter().map(|i| usize::try_from(i).ok()).collect::<Option<Vec<usize>>>();
    match list {
        Property::ListInt(v) => to(v.iter().map(|&i| i64::from(i)).collect()),
        Property::ListUInt(v) => to(v.iter().map(|&i| i64::from(i)).collect()),
        Property::ListUChar(v) => to(v.iter().map(|&i| i64::from(i)).collect()),
        Property::ListChar(v) => to(v.iter().map(|&i| i64::from(i)).collect()),
        Property::ListShort(v) => to(v.iter().map(|&i| i64::from(i)).collect()),
        Property::ListUShort(v) => to(v.iter().map(|&i| i64::from(i)).collect()),
        _ => None,
    }
}

fn write(path: &Path, vertices: Vec<Vertex>, with_color: bool, with_attention: bool) -> Result<()> {
    let mut ply = Ply::<Vertex>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    let mut element = ElementDef::new("vertex".to_owned());
    let float = PropertyType::Scalar(ScalarType::Float);
    let uchar = PropertyType::Scalar(ScalarType::UChar);
    for n in ["x", "y", "z"] {
        element.properties.add(PropertyDef::new(n.to_owned(), float.clone()));
    }
    if with_color {
        for n in ["red", "green", "blue"] {
            element.properties.add(PropertyDef::new(n.to_owned(), uchar.clone()));
        }
    }
    if with_attention {
        element.properties.add(PropertyDef::new("attention".to_owned(), float.clone()));
    }
    element.count = vertices.len();
    ply.header.elements.add(element);
    ply.payload.insert("vertex".to_owned(), vertices);
    let file = std::fs::File::create(path).map_err(|e| Error::write(path, e))?;
    let mut out = std::io::BufWriter::new(file);
    Writer::<Vertex>::new()
        .write_ply(&mut out, &mut ply)
        .map_err(|e| Error::write(path, std::io::Error::other(e.to_string())))?;
    use std::io::Write;
    out.flush().map_err(|e| Error::write(path, e))
}

/// Writes points (and colours, if given) as a binary little-endian PLY.
///
/// # Errors
/// [`Error::Write`].
pub fn write_ply(path: &Path, points: &[[f32; 3]], colors: Option<&[[u8; 3]]>) -> Result<()> {
    let vertices = points
        .iter()
        .enumerate()
        .map(|(i, p)| Vertex { p: *p, c: colors.map_or([0; 3], |c| c[i]), attention: 0.0 })
        .collect();
    write(path, vertices, colors.is_some(), false)
}

/// Writes the attention map: each point with an `attention` float and its colour on the
/// viridis ramp ([`crate::render::viridis`]: dark purple for none, through green, to yellow for
/// the most attended point; values are scaled by the maximum).
///
/// # Errors
/// [`Error::Write`].
pub fn write_ply_with_attention(path: &Path, points: &[[f32; 3]], attention: &[f32]) -> Result<()> {
    let max = attention.iter().copied().filter(|v| v.is_finite()).fold(0.0f32, f32::max);
    let vertices = points
        .iter()
        .zip(attention)
        .map(|(p, &a)| Vertex { p: *p, c: ramp(if max > 0.0 { a / max } else { 0.0 }), attention: a })
        .collect();
    write(path, vertices, true, true)
}

/// The colour ramp shared with the pictures and viz.mcap.
fn ramp(t: f32) -> [u8; 3] {
    crate::render::viridis(t)
}
