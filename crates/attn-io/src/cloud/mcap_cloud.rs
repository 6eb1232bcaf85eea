//! The scene from an MCAP log: the first `sensor_msgs/msg/PointCloud2` (CDR) or
//! `foxglove.PointCloud` (protobuf) message. Points are taken in the message's frame (Foxglove's
//! `pose` is applied); a later message on the same topic is ignored.

use std::path::Path;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use prost::Message as _;

use crate::cloud::Cloud;
use crate::error::{Error, Result};
use crate::mcap::{for_each_message, ros2};
use crate::report::Report;

/// A field of a packed point: name, byte offset, numeric type.
struct Field {
    name: String,
    offset: usize,
    kind: u8, // PointField datatype codes
}

/// PointField datatype → byte size.
fn size_of(kind: u8) -> Option<usize> {
    Some(match kind {
        1 | 2 => 1,
        3 | 4 => 2,
        5..=7 => 4,
        8 => 8,
        _ => return None,
    })
}

fn read_value(bytes: &[u8], f: &Field, big_endian: bool) -> Option<f64> {
    let n = size_of(f.kind)?;
    let b = bytes.get(f.offset..f.offset + n)?;
    let arr = |b: &[u8]| -> [u8; 8] {
        let mut a = [0u8; 8];
        a[..b.len()].copy_from_slice(b);
        a
    };
    let mut raw = arr(b);
    if big_endian {
        raw[..n].reverse();
    }
    Some(match f.kind {
        1 => f64::from(raw[0] as i8),
        2 => f64::from(raw[0]),
        3 => f64::from(i16::from_le_bytes([raw[0], raw[1]])),
        4 => f64::from(u16::from_le_bytes([raw[0], raw[1]])),
        5 => f64::from(i32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]])),
        6 => f64::from(u32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]])),
        7 => f64::from(f32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]])),
        8 => f64::from_le_bytes(raw),
        _ => return None,
    })
}

fn unpack(
    data: &[u8],
    stride: usize,
    fields: &[Field],
    big_endian: bool,
    pose: Isometry3<f64>,
) -> std::result::Result<Cloud, String> {
    let find = |n: &str| fields.iter().find(|f| f.name == n);
    let (Some(fx), Some(fy), Some(fz)) = (find("x"), find("y"), find("z")) else {
        return Err(format!(
            "the cloud has no x, y, z fields ({})",
            fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(" ")
        ));
    };
    if stride == 0 {
        return Err("point stride 0".into());
    }
    let color = find("rgb").or_else(|| find("rgba"));
    let mut points = Vec::with_capacity(data.len() / stride);
    let mut colors = Vec::new();
    for p in data.chunks_exact(stride) {
        let v = [fx, fy, fz].map(|f| read_value(p, f, big_endian).unwrap_or(f64::NAN));
        let w = pose * nalgebra::Point3::new(v[0], v[1], v[2]);
        points.push([w.x as f32, w.y as f32, w.z as f32]);
        if let Some(c) = color {
            let bits = match c.kind {
                7 => read_value(p, c, big_endian).map_or(0, |v| (v as f32).to_bits()),
                _ => read_value(p, c, big_endian).map_or(0, |v| v as u32),
            };
            colors.push([(bits >> 16) as u8, (bits >> 8) as u8, bits as u8]);
        }
    }
    Ok(Cloud {
        points,
        colors: color.map(|_| colors),
        attention: None,
        fields: fields.iter().map(|f| f.name.clone()).collect(),
        format: String::new(),
        report: Report::default(),
    })
}

pub(crate) fn read_mcap_cloud(path: &Path) -> Result<Cloud> {
    let mut report = Report::default();
    let mut found: Option<std::result::Result<Cloud, String>> = None;
    let mut seen: Vec<String> = Vec::new();
    for_each_message(path, &mut report, |m| {
        if found.is_some() {
            return;
        }
        let schema = m.channel.schema.as_ref().map_or("", |s| s.name.as_str());
        if !seen.iter().any(|s| s == schema) {
            seen.push(schema.to_owned());
        }
        let decoded = match (schema, m.channel.message_encoding.as_str()) {
            ("sensor_msgs/msg/PointCloud2", "cdr") => {
                Some(ros2::decode::<ros2::PointCloud2>(&m.data).map_err(|e| e.to_string()).and_then(|pc| {
                    let fields: Vec<Field> = pc
                        .fields
                        .iter()
                        .map(|f| Field { name: f.name.clone(), offset: f.offset as usize, kind: f.datatype })
                        .collect();
                    unpack(&pc.data, pc.point_step as usize, &fields, pc.is_bigendian, Isometry3::identity()).map(
                        |mut c| {
                            c.format = format!("mcap sensor_msgs/msg/PointCloud2 on {}", m.channel.topic);
                            c
                        },
                    )
                }))
            }
            ("foxglove.PointCloud", "protobuf") => {
                Some(foxglove::messages::PointCloud::decode(&m.data[..]).map_err(|e| e.to_string()).and_then(|pc| {
                    // foxglove NumericType: 1 u8, 2 i8, 3 u16, 4 i16, 5 u32, 6 i32, 7 f32, 8 f64 → PointField codes
                    let code = |t: i32| -> u8 {
                        match t {
                            1 => 2,
                            2 => 1,
                            3 => 4,
                            4 => 3,
                            5 => 6,
                            6 => 5,
                            7 => 7,
                            8 => 8,
                            _ => 0,
                        }
                    };
                    let fields: Vec<Field> = pc
                        .fields
                        .iter()
                        .map(|f| Field { name: f.name.clone(), offset: f.offset as usize, kind: code(f.r#type) })
                        .collect();
                    let pose = pc.pose.as_ref().map_or_else(Isometry3::identity, |p| {
                        let t = p.position.as_ref().map_or(Vector3::zeros(), |v| Vector3::new(v.x, v.y, v.z));
                        let q = p.orientation.as_ref().map_or(UnitQuaternion::identity(), |q| {
                            UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
                        });
                        Isometry3::from_parts(Translation3::from(t), q)
                    });
                    unpack(&pc.data, pc.point_stride as usize, &fields, false, pose).map(|mut c| {
                        c.format = format!("mcap foxglove.PointCloud on {}", m.channel.topic);
                        c
                    })
                }))
            }
            _ => None,
        };
        found = decoded;
    })?;
    match found {
        Some(Ok(mut cloud)) => {
            cloud.report.merge(report);
            Ok(cloud)
        }
        Some(Err(e)) => Err(Error::Parse {
            path: path.to_path_buf(),
            place: crate::error::Place::Record(0),
            message: format!("point cloud message: {e}"),
        }),
        None => Err(Error::Empty {
            path: path.to_path_buf(),
            what: format!(
                "no sensor_msgs/msg/PointCloud2 or foxglove.PointCloud message (schemas: {})",
                seen.join(", ")
            ),
        }),
    }
}
