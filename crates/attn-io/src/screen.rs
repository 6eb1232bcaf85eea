//! Screen mode's files: OpenFace gaze in, calib.csv and screen_labels.csv, gaze.csv, heat-map
//! PNGs and summary.json out ([`run_screen`], what `attn screen` and `attn.screen` call).
//!
//! **The gaze** is an OpenFace 2.x FeatureExtraction CSV (either separator, with or without
//! `face_id`):
//! - the angles: `gaze_angle_x, gaze_angle_y` (radians) where present, otherwise derived from
//!   the eyes' gaze vectors `gaze_0_*` and `gaze_1_*` (camera frame), their mean `g`:
//!   `θx = atan2(g_x, −g_z)`, `θy = atan2(g_y, −g_z)`, as OpenFace computes its angles;
//! - the eyes' distance: the mean `eye_lmk_Z_*` of the 3-D eye landmarks (millimetres) where
//!   present, otherwise `pose_Tz`;
//! - no gaze: `success = 0`, `confidence` below the threshold, a blink (`AU45_c = 1`), a row
//!   with a missing or non-numeric cell in those columns (that one is reported as skipped).
//!
//! **calib.csv**: `x_px,y_px,start_s,end_s`, a point shown and its window in seconds on the
//! gaze file's clock (OpenFace's `timestamp`). **screen_labels.csv**:
//! `timestamp_ns,x_px,y_px[,section]`. **gaze.csv** (written):
//! `timestamp_ns,time_s,x_px,y_px,x_raw_px,y_raw_px,state`, with `state` `ok`, `off_screen`
//! or `no_gaze` and empty cells where there is no position.

use std::path::{Path, PathBuf};

use attn_core::screen::heatmap::{HeatMap, heat_map_at, session_heat_map};
use attn_core::screen::metrics::ScreenLabel;
use attn_core::screen::{
    CalibrationPoint, Gaze, GazeFrame, Screen, ScreenParams, ScreenResult, ScreenSample, track_screen,
};

use rayon::prelude::*;

use crate::error::{Error, Place, Result};
use crate::pipeline::Observer;
use crate::report::Report;

/// How [`read_gaze`] reads.
#[derive(Debug, Clone, PartialEq)]
pub struct GazeOptions {
    /// Frames with a lower OpenFace `confidence` have no gaze.
    pub min_confidence: f64,
    /// The face to read, when the file has several (`face_id`).
    pub face: Option<u32>,
}

impl Default for GazeOptions {
    fn default() -> Self {
        Self { min_confidence: 0.5, face: None }
    }
}

/// A gaze log as read.
#[derive(Debug, Clone, PartialEq)]
pub struct GazeLog {
    /// One frame per row, in time order.
    pub frames: Vec<GazeFrame>,
    /// Which columns gave the angles and the depth, in words.
    pub source: String,
    /// Rows OpenFace marks as failed or low-confidence.
    pub failed: u64,
    /// Rows with a blink.
    pub blinks: u64,
    /// What was skipped.
    pub report: Report,
}

/// The gaze columns a file must have, in words, for errors.
const GAZE_NEEDED: &str = "`gaze_angle_x` and `gaze_angle_y`, or the gaze vectors `gaze_0_x` … `gaze_1_z` (OpenFace \
                           FeatureExtraction writes them unless run with -pose or -aus only)";

/// Reads an OpenFace CSV's gaze.
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] for a file without gaze columns, without depth
/// (`eye_lmk_Z_*` or `pose_Tz`), or with several faces and none chosen.
pub fn read_gaze(path: &Path, options: &GazeOptions) -> Result<GazeLog> {
    let (mut reader, headers) = crate::table::open_csv(path, true)?;
    let col = |name: &str| headers.iter().position(|h| h == name);
    let header_error = |message: String| Error::parse(path, Place::Header, message);
    let timestamp = col("timestamp").ok_or_else(|| header_error("missing OpenFace column `timestamp`".to_owned()))?;
    // the angles: OpenFace's own, or from the eyes' vectors
    enum Angles {
        Direct(usize, usize),
        Vectors([usize; 6]),
    }
    let angles = match (col("gaze_angle_x"), col("gaze_angle_y")) {
        (Some(x), Some(y)) => Angles::Direct(x, y),
        _ => {
            let names = ["gaze_0_x", "gaze_0_y", "gaze_0_z", "gaze_1_x", "gaze_1_y", "gaze_1_z"];
            let idx: Option<Vec<usize>> = names.iter().map(|n| col(n)).collect();
            match idx {
                Some(v) => Angles::Vectors([v[0], v[1], v[2], v[3], v[4], v[5]]),
                None => return Err(header_error(format!("missing gaze columns: needs {GAZE_NEEDED}"))),
            }
        }
    };
    // the depth: the eye landmarks' mean z, or the head's
    let landmarks: Vec<usize> = headers
        .iter()
        .enumerate()
        .filter(|(_, h)| h.strip_prefix("eye_lmk_Z_").is_some_and(|n| n.parse::<u32>().is_ok()))
        .map(|(i, _)| i)
        .collect();
    let pose_tz = col("pose_Tz");
    if landmarks.is_empty() && pose_tz.is_none() {
        return Err(header_error(
            "no eye depth: needs the 3-D eye landmarks `eye_lmk_Z_0` … or the head's `pose_Tz`".to_owned(),
        ));
    }
    let (success, confidence, face, blink) = (col("success"), col("confidence"), col("face_id"), col("AU45_c"));
    let source = format!(
        "OpenFace CSV: {}, depth from {}",
        match angles {
            Angles::Direct(..) => "gaze_angle_x/y",
            Angles::Vectors(_) => "the mean of gaze_0 and gaze_1",
        },
        if landmarks.is_empty() { "pose_Tz" } else { "the eye landmarks" }
    );

    let mut report = Report::default();
    let (mut failed, mut blinks) = (0u64, 0u64);
    let mut by_face: std::collections::BTreeMap<Option<u32>, Vec<GazeFrame>> = Default::default();
    for (i, record) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                report.skip("unreadable CSV rows", || format!("line {line}: {e}"));
                continue;
            }
        };
        let cell = |idx: usize| -> std::result::Result<f64, String> {
            let name = headers.get(idx).unwrap_or("?");
            let text = record.get(idx).ok_or_else(|| format!("line {line}: missing `{name}`"))?;
            text.parse::<f64>().map_err(|_| format!("line {line}, column `{name}`: `{text}` is not a number"))
        };
        let t = match cell(timestamp) {
            Ok(t) if t.is_finite() && t >= 0.0 => t,
            Ok(t) => {
                report.skip("rows with an invalid timestamp", || format!("line {line}: timestamp {t}"));
                continue;
            }
            Err(msg) => {
                report.skip("rows with an invalid timestamp", || msg);
                continue;
            }
        };
        let timestamp_ns = (t * 1e9).round() as u64;
        let face_id = face.and_then(|c| cell(c).ok()).map(|v| v as u32);
        let ok_success = success.is_none_or(|c| cell(c).is_ok_and(|v| v > 0.5));
        let ok_confidence = confidence.is_none_or(|c| cell(c).is_ok_and(|v| v >= options.min_confidence));
        let blinking = blink.is_some_and(|c| cell(c).is_ok_and(|v| v >= 0.5));
        let gaze = if !(ok_success && ok_confidence) {
            failed += 1;
            None
        } else if blinking {
            blinks += 1;
            None
        } else {
            let read = || -> std::result::Result<Gaze, String> {
                let (ax, ay) = match angles {
                    Angles::Direct(x, y) => (cell(x)?, cell(y)?),
                    Angles::Vectors(v) => {
                        let g: Vec<f64> = v.iter().map(|&c| cell(c)).collect::<std::result::Result<_, _>>()?;
                        let (gx, gy, gz) = (g[0] + g[3], g[1] + g[4], g[2] + g[5]);
                        (gx.atan2(-gz), gy.atan2(-gz))
                    }
                };
                let depth_mm = if landmarks.is_empty() {
                    cell(pose_tz.unwrap_or(0))?
                } else {
                    let z: Vec<f64> = landmarks.iter().map(|&c| cell(c)).collect::<std::result::Result<_, _>>()?;
                    z.iter().sum::<f64>() / z.len() as f64
                };
                if !(ax.is_finite() && ay.is_finite() && depth_mm.is_finite() && depth_mm > 0.0) {
                    return Err(format!("line {line}: gaze ({ax}, {ay}) at depth {depth_mm} mm"));
                }
                Ok(Gaze { angle_x: ax, angle_y: ay, depth_m: depth_mm * 1e-3 })
            };
            match read() {
                Ok(g) => Some(g),
                Err(msg) => {
                    report.skip("rows with a missing or non-numeric gaze cell (kept as no gaze)", || msg);
                    None
                }
            }
        };
        by_face.entry(face_id).or_default().push(GazeFrame { timestamp_ns, gaze });
    }
    let faces: Vec<Option<u32>> = by_face.keys().copied().collect();
    let mut frames = match (options.face, faces.len()) {
        (Some(f), _) => by_face.remove(&Some(f)).ok_or_else(|| {
            header_error(format!(
                "face {f} is not in the file; it has {}",
                faces
                    .iter()
                    .map(|f| f.map_or("no face_id".to_owned(), |f| format!("face {f}")))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?,
        (None, 0) => Vec::new(),
        (None, 1) => by_face.into_values().next().unwrap_or_default(),
        (None, _) => {
            return Err(header_error(format!(
                "the file has several faces ({}): choose one with --face N (Python face=N)",
                faces.iter().flatten().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
            )));
        }
    };
    if frames.windows(2).any(|w| w[1].timestamp_ns < w[0].timestamp_ns) {
        frames.sort_by_key(|f| f.timestamp_ns);
        report.note("rows out of time order (sorted)");
    }
    if frames.is_empty() {
        return Err(Error::Empty { path: path.to_path_buf(), what: "no gaze rows".to_owned() });
    }
    Ok(GazeLog { frames, source, failed, blinks, report })
}

/// Reads a CSV of numeric columns by name, one row per record: `(line, values)`.
fn read_numeric_csv(path: &Path, columns: &[&str], optional: &[&str]) -> Result<Vec<(u64, Vec<Option<String>>)>> {
    let (mut reader, headers) = crate::table::open_csv(path, true)?;
    let mut idx = Vec::new();
    for name in columns {
        idx.push(Some(headers.iter().position(|h| h == *name).ok_or_else(|| {
            Error::parse(
                path,
                Place::Header,
                format!(
                    "missing column `{name}`: the header must be {} (it is {})",
                    columns.iter().chain(optional).copied().collect::<Vec<_>>().join(","),
                    headers.iter().collect::<Vec<_>>().join(",")
                ),
            )
        })?));
    }
    for name in optional {
        idx.push(headers.iter().position(|h| h == *name));
    }
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let record = record.map_err(|e| Error::parse(path, Place::Line(line), e.to_string()))?;
        if record.iter().all(str::is_empty) {
            continue;
        }
        rows.push((line, idx.iter().map(|c| c.and_then(|c| record.get(c)).map(str::to_owned)).collect()));
    }
    Ok(rows)
}

fn number(path: &Path, line: u64, column: &str, text: Option<&String>) -> Result<f64> {
    let text = text.map_or("", String::as_str);
    text.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
        Error::parse(path, Place::Line(line), format!("column `{column}`: `{text}` is not a finite number"))
    })
}

/// Reads calib.csv: `x_px,y_px,start_s,end_s`.
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] naming the line.
pub fn read_calibration(path: &Path) -> Result<Vec<CalibrationPoint>> {
    let columns = ["x_px", "y_px", "start_s", "end_s"];
    read_numeric_csv(path, &columns, &[])?
        .into_iter()
        .map(|(line, v)| {
            Ok(CalibrationPoint {
                x_px: number(path, line, "x_px", v[0].as_ref())?,
                y_px: number(path, line, "y_px", v[1].as_ref())?,
                start_s: number(path, line, "start_s", v[2].as_ref())?,
                end_s: number(path, line, "end_s", v[3].as_ref())?,
            })
        })
        .collect()
}

/// Writes calib.csv.
///
/// # Errors
/// [`Error::Write`].
pub fn write_calibration(path: &Path, points: &[CalibrationPoint]) -> Result<()> {
    let mut text = String::from("x_px,y_px,start_s,end_s\n");
    for p in points {
        text.push_str(&format!("{},{},{},{}\n", p.x_px, p.y_px, p.start_s, p.end_s));
    }
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

/// Reads screen_labels.csv: `timestamp_ns,x_px,y_px[,section]`.
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] naming the line.
pub fn read_screen_labels(path: &Path) -> Result<Vec<ScreenLabel>> {
    read_numeric_csv(path, &["timestamp_ns", "x_px", "y_px"], &["section"])?
        .into_iter()
        .map(|(line, v)| {
            let t = v[0].as_deref().unwrap_or("");
            Ok(ScreenLabel {
                timestamp_ns: t.parse::<u64>().map_err(|_| {
                    Error::parse(path, Place::Line(line), format!("column `timestamp_ns`: `{t}` is not an integer"))
                })?,
                x_px: number(path, line, "x_px", v[1].as_ref())?,
                y_px: number(path, line, "y_px", v[2].as_ref())?,
                section: v[3].clone().filter(|s| !s.is_empty()),
            })
        })
        .collect()
}

/// Writes screen_labels.csv.
///
/// # Errors
/// [`Error::Write`].
pub fn write_screen_labels(path: &Path, labels: &[ScreenLabel]) -> Result<()> {
    let mut text = String::from("timestamp_ns,x_px,y_px,section\n");
    for l in labels {
        text.push_str(&format!("{},{},{},{}\n", l.timestamp_ns, l.x_px, l.y_px, l.section.as_deref().unwrap_or("")));
    }
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

/// A pixel coordinate as written: two decimals, or empty.
fn px(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.2}"))
}

/// Writes gaze.csv.
///
/// # Errors
/// [`Error::Write`].
pub fn write_gaze_csv(path: &Path, samples: &[ScreenSample]) -> Result<()> {
    let mut text = String::with_capacity(64 * samples.len() + 64);
    text.push_str("timestamp_ns,time_s,x_px,y_px,x_raw_px,y_raw_px,state\n");
    let t0 = samples.first().map_or(0, |s| s.timestamp_ns);
    for s in samples {
        text.push_str(&format!(
            "{},{:.6},{},{},{},{},{}\n",
            s.timestamp_ns,
            (s.timestamp_ns - t0) as f64 * 1e-9,
            px(s.position.map(|p| p[0])),
            px(s.position.map(|p| p[1])),
            px(s.raw.map(|p| p[0])),
            px(s.raw.map(|p| p[1])),
            s.state.as_str()
        ));
    }
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

/// Reads gaze.csv (as written by [`write_gaze_csv`]): `(timestamp_ns, position)`, the
/// position `None` for `no_gaze` rows.
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] naming the line.
pub fn read_gaze_track(path: &Path) -> Result<Vec<(u64, Option<[f64; 2]>)>> {
    read_numeric_csv(path, &["timestamp_ns", "x_px", "y_px"], &["state"])?
        .into_iter()
        .map(|(line, v)| {
            let t = v[0].as_deref().unwrap_or("");
            let t = t.parse::<u64>().map_err(|_| {
                Error::parse(path, Place::Line(line), format!("column `timestamp_ns`: `{t}` is not an integer"))
            })?;
            let empty = |c: &Option<String>| c.as_deref().is_none_or(str::is_empty);
            let no_gaze = v[3].as_deref() == Some("no_gaze") || empty(&v[1]) || empty(&v[2]);
            let position = if no_gaze {
                None
            } else {
                Some([number(path, line, "x_px", v[1].as_ref())?, number(path, line, "y_px", v[2].as_ref())?])
            };
            Ok((t, position))
        })
        .collect()
}

/// An RGB picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major RGB.
    pub rgb: Vec<[u8; 3]>,
}

impl Picture {
    /// Resampled (nearest neighbour) to `width × height`.
    pub fn resized(&self, width: u32, height: u32) -> Picture {
        let mut rgb = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            let sy = ((u64::from(y) * u64::from(self.height)) / u64::from(height.max(1))) as u32;
            for x in 0..width {
                let sx = ((u64::from(x) * u64::from(self.width)) / u64::from(width.max(1))) as u32;
                rgb.push(self.rgb[(sy.min(self.height - 1) * self.width + sx.min(self.width - 1)) as usize]);
            }
        }
        Picture { width, height, rgb }
    }
}

/// Reads a PNG (any colour type and bit depth) as RGB.
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] for a file that is not a PNG.
pub fn read_png(path: &Path) -> Result<Picture> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let bad = |e: png::DecodingError| Error::parse(path, Place::Header, format!("not a readable PNG: {e}"));
    let mut reader = decoder.read_info().map_err(bad)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| Error::parse(path, Place::Header, "the PNG is too large".to_owned()))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(bad)?;
    let data = &buf[..info.buffer_size()];
    let rgb: Vec<[u8; 3]> = match info.color_type {
        png::ColorType::Rgb => data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        png::ColorType::Rgba => data.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect(),
        png::ColorType::Grayscale => data.iter().map(|&g| [g, g, g]).collect(),
        png::ColorType::GrayscaleAlpha => data.chunks_exact(2).map(|c| [c[0], c[0], c[0]]).collect(),
        png::ColorType::Indexed => {
            return Err(Error::parse(path, Place::Header, "an indexed PNG that did not expand".to_owned()));
        }
    };
    Ok(Picture { width: info.width, height: info.height, rgb })
}

/// Writes an RGB PNG.
///
/// # Errors
/// [`Error::Write`].
pub fn write_png(path: &Path, picture: &Picture) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| Error::write(path, e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), picture.width, picture.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // fdeflate's PNG-tuned mode: a heat map's flat areas compress well at a fraction of the time
    encoder.set_compression(png::Compression::Fast);
    let other = |e: png::EncodingError| Error::write(path, std::io::Error::other(e));
    let mut writer = encoder.write_header().map_err(other)?;
    let bytes: Vec<u8> = picture.rgb.iter().flatten().copied().collect();
    writer.write_image_data(&bytes).map_err(other)?;
    writer.finish().map_err(other)
}

/// A heat map as a picture: each cell's value (divided by `max`) on the viridis ramp, blended
/// over the background with an opacity of 0.85 × value (over black, opaque); cells at zero
/// show the background.
pub fn heat_picture(map: &HeatMap, max: f32, background: Option<&Picture>) -> Picture {
    let backdrop = background.map(|b| b.resized(map.width, map.height));
    let rgb = map
        .values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let under = backdrop.as_ref().map_or([0, 0, 0], |b| b.rgb[i]);
            let t = if max > 0.0 { (v / max).clamp(0.0, 1.0) } else { 0.0 };
            if t <= 0.0 {
                return under;
            }
            let over = crate::render::viridis(t);
            // over a picture, faint where little attention went; over black, the ramp itself
            let alpha = if backdrop.is_some() { 0.85 * t } else { 1.0 };
            let mix = |a: u8, b: u8| (f32::from(a) * (1.0 - alpha) + f32::from(b) * alpha).round() as u8;
            [mix(under[0], over[0]), mix(under[1], over[1]), mix(under[2], over[2])]
        })
        .collect();
    Picture { width: map.width, height: map.height, rgb }
}

/// What to draw behind the heat maps.
#[derive(Debug, Clone, PartialEq)]
pub enum Background {
    /// One picture behind every heat map.
    Image(PathBuf),
    /// A folder of PNG frames, matched by time: the number in each file's name is seconds, or
    /// a frame index at `fps` frames per second from the gaze file's first frame.
    Frames {
        /// The folder.
        dir: PathBuf,
        /// Frames per second, when the names are frame indices.
        fps: Option<f64>,
    },
}

/// The last number in a file name's stem (`frame_0012.png` is 12, `t_3.5.png` is 3.5).
pub fn number_in_name(path: &Path) -> Option<f64> {
    let stem = path.file_stem()?.to_str()?;
    let mut best: Option<f64> = None;
    let chars: Vec<char> = stem.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].is_ascii_digit() {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            let text: String = chars[start..i].iter().collect();
            best = text.trim_end_matches('.').parse().ok().or(best);
        } else {
            i += 1;
        }
    }
    best
}

/// The PNGs of a folder with the number in their names, sorted by it.
///
/// # Errors
/// [`Error::Read`] for a folder that cannot be listed, [`Error::Empty`] for one without such
/// PNGs.
pub fn numbered_pngs(dir: &Path) -> Result<Vec<(f64, PathBuf)>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::read(dir, e))? {
        let path = entry.map_err(|e| Error::read(dir, e))?.path();
        let is_png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
        if let (true, Some(n)) = (is_png, number_in_name(&path)) {
            out.push((n, path));
        }
    }
    if out.is_empty() {
        return Err(Error::Empty {
            path: dir.to_path_buf(),
            what: "no PNG with a number in its name (such as 0012.png or t_12.0.png)".to_owned(),
        });
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// The heat maps `attn screen` draws.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatOptions {
    /// The window, seconds (the paper's 1 s).
    pub window_s: f64,
    /// A heat map PNG every this many seconds; 0 for none (the session's is always drawn).
    pub every_s: f64,
    /// The floor added to each window's σ, pixels.
    pub min_sd_px: f64,
    /// The PNGs' width, pixels (the height in the screen's proportion).
    pub width_px: u32,
    /// What to draw behind them.
    pub background: Option<Background>,
}

impl Default for HeatOptions {
    fn default() -> Self {
        Self { window_s: 1.0, every_s: 10.0, min_sd_px: 20.0, width_px: 960, background: None }
    }
}

/// What `attn screen` is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenRequest {
    /// The OpenFace CSV.
    pub gaze: PathBuf,
    /// calib.csv.
    pub calibration: PathBuf,
    /// The screen.
    pub screen: Screen,
    /// How the gaze is read.
    pub gaze_options: GazeOptions,
    /// Calibration and smoothing.
    pub params: ScreenParams,
    /// The heat maps.
    pub heat: HeatOptions,
}

/// summary.json of `attn screen`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScreenSummary {
    /// The gaze file, and which of its columns were read.
    pub input: String,
    /// How the gaze was read.
    pub source: String,
    /// The screen.
    pub screen: Screen,
    /// The calibration's fit: the model, its coefficients, per point the residual.
    pub calibration: attn_core::screen::Calibration,
    /// The Kalman filter's noise, or `null` when smoothing was off.
    pub kalman: Option<attn_core::screen::KalmanParams>,
    /// Frames read.
    pub frames: u64,
    /// The share of frames with a gaze.
    pub gaze_share: f64,
    /// The share of frames with a gaze on the screen.
    pub on_screen_share: f64,
    /// Frames OpenFace marked as failed or low-confidence.
    pub failed_frames: u64,
    /// Frames with a blink.
    pub blink_frames: u64,
    /// The session, seconds.
    pub duration_s: f64,
    /// The heat maps drawn: the window (s), every (s), and how many PNGs.
    pub heat_maps: HeatMapSummary,
    /// What was skipped.
    pub report: Report,
}

/// The heat maps of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeatMapSummary {
    /// The window, seconds.
    pub window_s: f64,
    /// One every this many seconds (0: none).
    pub every_s: f64,
    /// How many window PNGs were written (in heatmaps/).
    pub count: usize,
    /// Each window heat map's time (its window's end, seconds from the first frame) and its
    /// Gaussian, or `null` for a window without gaze.
    pub windows: Vec<(f64, Option<attn_core::screen::heatmap::WindowGaussian>)>,
}

/// What [`run_screen`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenRun {
    /// The pixel track and the calibration.
    pub result: ScreenResult,
    /// summary.json.
    pub summary: ScreenSummary,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// The times (ns) of the window heat maps: every `every_s` from the first frame + `every_s`.
fn heat_times(samples: &[ScreenSample], every_s: f64) -> Vec<u64> {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else { return Vec::new() };
    if every_s <= 0.0 {
        return Vec::new();
    }
    let step = (every_s * 1e9).round().max(1.0) as u64;
    (1..).map(|k| first.timestamp_ns + k * step).take_while(|&t| t <= last.timestamp_ns).collect()
}

/// Reads the gaze and the calibration, tracks, and (with `out`) writes gaze.csv,
/// summary.json, heatmap.png and heatmaps/heat_<t>.png into it.
///
/// # Errors
/// Reading errors, [`Error::Screen`] when the calibration cannot be fitted, [`Error::Write`].
pub fn run_screen(request: &ScreenRequest, out: Option<&Path>, observer: &mut dyn Observer) -> Result<ScreenRun> {
    if let Some(dir) = out {
        crate::pipeline::check_writable(dir)?;
    }
    let log = read_gaze(&request.gaze, &request.gaze_options)?;
    observer.note(&format!("{}: {} frames ({})", request.gaze.display(), log.frames.len(), log.source));
    let points = read_calibration(&request.calibration)?;
    let result = track_screen(&log.frames, &points, &request.screen, &request.params)
        .map_err(|error| Error::Screen { path: request.calibration.clone(), error })?;
    let heat = &request.heat;
    let t0 = result.samples.first().map_or(0, |s| s.timestamp_ns);
    let times = heat_times(&result.samples, heat.every_s);
    let windows: Vec<(f64, Option<attn_core::screen::heatmap::WindowGaussian>)> = times
        .iter()
        .map(|&t| {
            let g = attn_core::screen::heatmap::window_gaussian(
                &attn_core::screen::heatmap::window_points(&result.samples, t, heat.window_s),
                heat.min_sd_px,
            );
            ((t - t0) as f64 * 1e-9, g)
        })
        .collect();
    let duration_s = result.samples.last().map_or(0.0, |s| (s.timestamp_ns - t0) as f64 * 1e-9);
    let summary = ScreenSummary {
        input: request.gaze.display().to_string(),
        source: log.source.clone(),
        screen: request.screen,
        calibration: result.calibration.clone(),
        kalman: request.params.kalman,
        frames: result.samples.len() as u64,
        gaze_share: result.gaze_share(),
        on_screen_share: result.on_screen_share(),
        failed_frames: log.failed,
        blink_frames: log.blinks,
        duration_s,
        heat_maps: HeatMapSummary {
            window_s: heat.window_s,
            every_s: heat.every_s,
            count: if out.is_some() { times.len() } else { 0 },
            windows,
        },
        report: log.report.clone(),
    };
    let mut written = Vec::new();
    if let Some(dir) = out {
        written = crate::pipeline::write_set(dir, |staging| {
            write_screen_outputs(staging, request, &result, &summary, &times, observer)
        })?;
    }
    Ok(ScreenRun { result, summary, written })
}

/// The background for a heat map at `t_ns`.
struct Backdrop {
    single: Option<Picture>,
    frames: Vec<(u64, PathBuf)>,
}

impl Backdrop {
    fn new(background: Option<&Background>, t0: u64) -> Result<Self> {
        Ok(match background {
            None => Backdrop { single: None, frames: vec![] },
            Some(Background::Image(path)) => Backdrop { single: Some(read_png(path)?), frames: vec![] },
            Some(Background::Frames { dir, fps }) => {
                let frames = numbered_pngs(dir)?
                    .into_iter()
                    .map(|(n, p)| {
                        let seconds = fps.map_or(n, |f| n / f);
                        (t0 + (seconds.max(0.0) * 1e9).round() as u64, p)
                    })
                    .collect();
                Backdrop { single: None, frames }
            }
        })
    }

    /// The picture for time `t_ns`: the single one, or the last frame at or before it.
    fn at(&self, t_ns: u64) -> Result<Option<Picture>> {
        if let Some(p) = &self.single {
            return Ok(Some(p.clone()));
        }
        let k = self.frames.partition_point(|f| f.0 <= t_ns);
        match k.checked_sub(1).and_then(|i| self.frames.get(i)).or(self.frames.first()) {
            Some((_, path)) => Ok(Some(read_png(path)?)),
            None => Ok(None),
        }
    }
}

fn write_screen_outputs(
    dir: &Path,
    request: &ScreenRequest,
    result: &ScreenResult,
    summary: &ScreenSummary,
    times: &[u64],
    observer: &mut dyn Observer,
) -> Result<Vec<PathBuf>> {
    let heat = &request.heat;
    let mut written = Vec::new();
    let p = dir.join("gaze.csv");
    write_gaze_csv(&p, &result.samples)?;
    written.push(p);
    let t0 = result.samples.first().map_or(0, |s| s.timestamp_ns);
    let last = result.samples.last().map_or(0, |s| s.timestamp_ns);
    let backdrop = Backdrop::new(heat.background.as_ref(), t0)?;
    let session = session_heat_map(&result.samples, &request.screen, heat.window_s, heat.min_sd_px, heat.width_px);
    let p = dir.join("heatmap.png");
    write_png(&p, &heat_picture(&session, session.max(), backdrop.at(last)?.as_ref()))?;
    written.push(p);
    if !times.is_empty() {
        let folder = dir.join("heatmaps");
        std::fs::create_dir_all(&folder).map_err(|e| Error::write(&folder, e))?;
        // drawn and encoded in parallel, a batch at a time between progress reports
        let mut done = 0;
        for batch in times.chunks(16) {
            batch
                .par_iter()
                .map(|&t| {
                    let (map, _) =
                        heat_map_at(&result.samples, &request.screen, t, heat.window_s, heat.min_sd_px, heat.width_px);
                    let name = format!("heat_{:08.2}.png", (t - t0) as f64 * 1e-9);
                    // each window map is drawn on its own scale: its peak, 1, is the ramp's top
                    write_png(&folder.join(name), &heat_picture(&map, 1.0, backdrop.at(t)?.as_ref()))
                })
                .collect::<Result<Vec<()>>>()?;
            done += batch.len();
            observer.progress(done, times.len());
        }
        written.push(folder);
    }
    let p = dir.join("summary.json");
    crate::write::write_json(&p, summary)?;
    written.push(p);
    Ok(written)
}

/// One frame of an OpenFace CSV's gaze columns, for [`write_openface_gaze_csv`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenFaceGazeRow {
    /// `timestamp`, seconds.
    pub timestamp_s: f64,
    /// `success`.
    pub success: bool,
    /// `confidence`.
    pub confidence: f64,
    /// `gaze_0_x, gaze_0_y, gaze_0_z`: the left eye's gaze, unit, camera frame.
    pub gaze_0: [f64; 3],
    /// `gaze_1_*`: the right eye's.
    pub gaze_1: [f64; 3],
    /// `gaze_angle_x, gaze_angle_y`, radians.
    pub angle: [f64; 2],
    /// The eyes' centre, camera frame, mm: the 3-D eye landmarks `eye_lmk_Z_0` … `_55` lie
    /// about its depth, and `pose_T*` is at it.
    pub eyes_mm: [f64; 3],
    /// `AU45_c` (and `AU45_r` 3 against 0): a blink.
    pub blink: bool,
}

/// Writes the gaze columns of an OpenFace 2.x FeatureExtraction CSV, with its `", "`
/// separator: `frame, face_id, timestamp, confidence, success, gaze_0_*, gaze_1_*,
/// gaze_angle_x, gaze_angle_y, eye_lmk_Z_0 … eye_lmk_Z_55, pose_Tx, pose_Ty, pose_Tz, AU45_r,
/// AU45_c` (the 2-D landmarks and the other units left out).
///
/// # Errors
/// [`Error::Write`].
pub fn write_openface_gaze_csv(path: &Path, rows: &[OpenFaceGazeRow]) -> Result<()> {
    let mut header: Vec<String> = ["frame", "face_id", "timestamp", "confidence", "success"].map(String::from).to_vec();
    for eye in 0..2 {
        for axis in ["x", "y", "z"] {
            header.push(format!("gaze_{eye}_{axis}"));
        }
    }
    header.extend(["gaze_angle_x", "gaze_angle_y"].map(String::from));
    header.extend((0..56).map(|i| format!("eye_lmk_Z_{i}")));
    header.extend(["pose_Tx", "pose_Ty", "pose_Tz", "AU45_r", "AU45_c"].map(String::from));
    let mut text = header.join(", ");
    text.push('\n');
    for (i, r) in rows.iter().enumerate() {
        let mut cells: Vec<String> = vec![
            (i + 1).to_string(),
            "0".to_owned(),
            format!("{:.6}", r.timestamp_s),
            format!("{:.2}", r.confidence),
            u8::from(r.success).to_string(),
        ];
        cells.extend(r.gaze_0.iter().chain(&r.gaze_1).chain(&r.angle).map(|v| format!("{v:.6}")));
        // 28 landmarks round each eye's lid and iris, ±3 mm in depth about the eyes' centre
        cells.extend((0..56).map(|k| {
            let phase = std::f64::consts::TAU * (k % 28) as f64 / 28.0;
            format!("{:.3}", r.eyes_mm[2] + 3.0 * phase.cos())
        }));
        cells.extend(r.eyes_mm.iter().map(|v| format!("{v:.3}")));
        cells.push(if r.blink { "3.00" } else { "0.00" }.to_owned());
        cells.push(u8::from(r.blink).to_string());
        text.push_str(&cells.join(", "));
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}
