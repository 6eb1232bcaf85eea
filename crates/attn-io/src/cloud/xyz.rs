//! XYZ text: one point per line, `x y z` (spaces, tabs or commas), optionally `r g b` (0–255);
//! `#` starts a comment. A point with a coordinate that is not a finite `f32` (nan, inf, 1e300)
//! is skipped and counted.

use std::io::BufRead;
use std::path::Path;

use crate::cloud::Cloud;
use crate::error::{Error, Result};
use crate::report::Report;

pub(crate) fn read_xyz(path: &Path) -> Result<Cloud> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut points = Vec::new();
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut report = Report::default();
    // lines as bytes: one line that is not UTF-8 is a bad line, not an unreadable file
    for (i, line) in std::io::BufReader::new(file).split(b'\n').enumerate() {
        let line = line.map_err(|e| Error::read(path, e))?;
        let Ok(line) = std::str::from_utf8(&line) else {
            report.skip("lines that are not `x y z [r g b]`", || format!("line {}: not UTF-8 text", i + 1));
            continue;
        };
        let text = line.split('#').next().unwrap_or("").trim();
        if text.is_empty() {
            continue;
        }
        let values: std::result::Result<Vec<f64>, _> = text
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .map(str::parse::<f64>)
            .collect();
        match values {
            Ok(v) if v.len() >= 3 && !v[..3].iter().all(|c| (*c as f32).is_finite()) => {
                report.skip("scene points with a non-finite coordinate", || format!("line {}: `{text}`", i + 1));
            }
            Ok(v) if v.len() >= 3 => {
                points.push([v[0] as f32, v[1] as f32, v[2] as f32]);
                if v.len() >= 6 {
                    colors.push([v[3], v[4], v[5]].map(|c| c.clamp(0.0, 255.0) as u8));
                }
            }
            _ => report.skip("lines that are not `x y z [r g b]`", || format!("line {}: `{text}`", i + 1)),
        }
    }
    let has_colors = !colors.is_empty() && colors.len() == points.len();
    Ok(Cloud {
        fields: if has_colors {
            ["x", "y", "z", "r", "g", "b"].map(String::from).to_vec()
        } else {
            ["x", "y", "z"].map(String::from).to_vec()
        },
        colors: has_colors.then_some(colors),
        attention: None,
        points,
        format: "xyz".into(),
        report,
    })
}
