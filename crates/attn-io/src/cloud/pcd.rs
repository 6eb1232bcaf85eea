//! PCD clouds through `pcd-rs` (ascii, binary and binary_compressed; NaN for missing depth);
//! `rgb`/`rgba` packed colours are unpacked.

use std::path::Path;

use pcd_rs::{DynReader, DynRecord, Field};

use crate::cloud::Cloud;
use crate::error::{Error, Place, Result};
use crate::report::Report;

fn scalar(f: &Field) -> Option<f64> {
    Some(match f {
        Field::F32(v) => f64::from(*v.first()?),
        Field::F64(v) => *v.first()?,
        Field::I8(v) => f64::from(*v.first()?),
        Field::I16(v) => f64::from(*v.first()?),
        Field::I32(v) => f64::from(*v.first()?),
        Field::U8(v) => f64::from(*v.first()?),
        Field::U16(v) => f64::from(*v.first()?),
        Field::U32(v) => f64::from(*v.first()?),
        Field::I64(v) => *v.first()? as f64,
        Field::U64(v) => *v.first()? as f64,
    })
}

/// The bits of a packed colour field (PCL stores `rgb` as a float whose bits are 0x00RRGGBB).
fn packed(f: &Field) -> Option<u32> {
    match f {
        Field::F32(v) => v.first().map(|x| x.to_bits()),
        Field::U32(v) => v.first().copied(),
        Field::I32(v) => v.first().map(|x| *x as u32),
        _ => None,
    }
}

pub(crate) fn read_pcd(path: &Path) -> Result<Cloud> {
    let reader = DynReader::open(path).map_err(|e| Error::parse(path, Place::Header, e.to_string()))?;
    let meta = reader.meta().clone();
    let names: Vec<String> = meta.field_defs.fields.iter().map(|f| f.name.clone()).collect();
    let find = |n: &str| names.iter().position(|f| f == n);
    let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
        return Err(Error::parse(path, Place::Header, format!("no x, y, z fields (fields: {})", names.join(" "))));
    };
    let icolor = find("rgb").or_else(|| find("rgba"));
    let data = match meta.data {
        pcd_rs::DataKind::Ascii => "ascii",
        pcd_rs::DataKind::Binary => "binary",
        pcd_rs::DataKind::BinaryCompressed => "binary_compressed",
    };
    if meta.width.checked_mul(meta.height) != Some(meta.num_points) {
        return Err(Error::parse(
            path,
            Place::Header,
            format!(
                "WIDTH × HEIGHT ({} × {}) is not POINTS ({}): the header does not say how many points the data holds",
                meta.width, meta.height, meta.num_points
            ),
        ));
    }
    let mut points = Vec::with_capacity(meta.num_points.min(1 << 26) as usize);
    let mut colors = Vec::new();
    let mut report = Report::default();
    for (i, record) in reader.enumerate() {
        let DynRecord(fields) = record.map_err(|e| Error::parse(path, Place::Record(i as u64), e.to_string()))?;
        let get = |k: usize| fields.get(k).and_then(scalar).map_or(f32::NAN, |v| v as f32);
        points.push([get(ix), get(iy), get(iz)]);
        if let Some(c) = icolor {
            let bits = fields.get(c).and_then(packed).unwrap_or(0);
            colors.push([(bits >> 16) as u8, (bits >> 8) as u8, bits as u8]);
        }
    }
    if points.len() as u64 != meta.num_points {
        return Err(Error::parse(
            path,
            Place::Header,
            format!("the header declares {} points, the data holds {}", meta.num_points, points.len()),
        ));
    }
    let record: usize = meta.field_defs.fields.iter().map(|f| f.kind.byte_size() * f.count as usize).sum();
    count_trailing(path, &meta.data, meta.num_points, record, &mut report)?;
    Ok(Cloud {
        points,
        colors: icolor.map(|_| colors),
        attention: None,
        fields: names,
        format: format!("pcd {data}"),
        report,
    })
}

/// Data after the header's `POINTS` records (ascii and binary; binary_compressed says its own
/// size): a header that declares fewer points than the file holds. The extra points are counted
/// as skipped.
fn count_trailing(
    path: &Path,
    data: &pcd_rs::DataKind,
    declared: u64,
    record: usize,
    report: &mut Report,
) -> Result<()> {
    use std::io::{BufRead, Seek};
    let kind = "scene points after the header's POINTS (ignored)";
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut reader = std::io::BufReader::new(file);
    // the header: lines up to and including `DATA …`
    let mut line = String::new();
    loop {
        line.clear();
        if reader.read_line(&mut line).map_err(|e| Error::read(path, e))? == 0 {
            return Ok(());
        }
        if line.trim_start().starts_with("DATA") {
            break;
        }
    }
    let extra = match data {
        pcd_rs::DataKind::Ascii => {
            let mut rows = 0u64;
            let mut buf = Vec::new();
            while reader.read_until(b'\n', &mut buf).map_err(|e| Error::read(path, e))? > 0 {
                rows += u64::from(buf.iter().any(|b| !b.is_ascii_whitespace()));
                buf.clear();
            }
            rows.saturating_sub(declared)
        }
        pcd_rs::DataKind::Binary if record > 0 => {
            let start = reader.stream_position().map_err(|e| Error::read(path, e))?;
            let len = std::fs::metadata(path).map_err(|e| Error::read(path, e))?.len();
            let rest = len.saturating_sub(start);
            rest.saturating_sub(declared * record as u64).div_ceil(record as u64)
        }
        _ => 0,
    };
    report.skip_many(kind, extra, || {
        format!("{}: the header declares {declared} points, {extra} more follow them", path.display())
    });
    Ok(())
}
