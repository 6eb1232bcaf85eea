//! attn's plain pose files: CSV with the header `timestamp_ns,x,y,z,qx,qy,qz,qw`, and JSON lines
//! with the same keys. Positions in metres, the orientation `[qx, qy, qz, qw]` of the head in
//! the world; NaN (or an empty cell, as pandas writes a missing value) marks a frame without a
//! pose.
//!
//! An optional `person` column (key) holds several people in one table
//! (`timestamp_ns,person,x,y,z,qx,qy,qz,qw`): each person becomes a log of their own, in the
//! order they first appear.

use std::io::{BufRead, Write};
use std::path::Path;

use attn_core::{HeadAxes, HeadPose};

use crate::error::{Error, Place, Result};
use crate::poses::{PoseLog, PoseOptions, RawFrame, to_head_poses};
use crate::report::Report;

/// The header of a pose CSV.
pub const POSE_CSV_HEADER: &str = "timestamp_ns,x,y,z,qx,qy,qz,qw";
const KEYS: [&str; 8] = ["timestamp_ns", "x", "y", "z", "qx", "qy", "qz", "qw"];

/// A frame from its integer time and its seven pose values.
fn frame(t_ns: u64, values: &[f64; 7]) -> RawFrame {
    let p = [values[0], values[1], values[2]];
    let q = [values[3], values[4], values[5], values[6]];
    RawFrame { t_ns, pose: Some((p, q)) }
}

/// `timestamp_ns` as an integer: read through `f64`, a time at epoch scale (1.7e18 ns) would
/// be rounded to a multiple of 256 ns.
fn parse_time(text: &str) -> std::result::Result<u64, String> {
    text.parse::<u64>().map_err(|_| match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => {
            format!("timestamp_ns `{text}` is not a whole number of nanoseconds (if it is seconds, multiply by 10⁹)")
        }
        _ => format!("timestamp_ns `{text}` is not a time (a whole number of nanoseconds)"),
    })
}

/// The frames of each person (one unnamed person for a table without a `person` column).
#[derive(Default)]
struct ByPerson {
    people: Vec<(Option<String>, Vec<RawFrame>)>,
}

impl ByPerson {
    fn push(&mut self, person: Option<&str>, frame: RawFrame) {
        match self.people.iter_mut().find(|(p, _)| p.as_deref() == person) {
            Some((_, frames)) => frames.push(frame),
            None => self.people.push((person.map(str::to_owned), vec![frame])),
        }
    }
}

fn finish(path: &Path, by_person: ByPerson, options: &PoseOptions, report: Report, kind: &str) -> Vec<PoseLog> {
    let axes = options.head_axes.unwrap_or(HeadAxes::Optical);
    let mut people = by_person.people;
    if people.is_empty() {
        people.push((None, Vec::new()));
    }
    people
        .into_iter()
        .map(|(person, raw)| {
            let mut report = report.clone();
            let poses = to_head_poses(raw, axes, &mut report);
            PoseLog {
                poses,
                head_axes: axes,
                source: match &person {
                    Some(p) => format!("{kind} {}, person {p}", path.display()),
                    None => format!("{kind} {}", path.display()),
                },
                frame_id: None,
                face_id: None,
                person,
                report,
            }
        })
        .collect()
}

/// One pose CSV record: the person (with a `person` column at `person`) and the frame.
fn csv_frame(
    r: &csv::StringRecord,
    idx: &[usize; 8],
    person: Option<usize>,
) -> std::result::Result<(Option<String>, RawFrame), String> {
    let who = match person {
        Some(j) => match r.get(j).filter(|p| !p.is_empty()) {
            Some(p) => Some(p.to_owned()),
            None => return Err("the `person` cell is empty".to_owned()),
        },
        None => None,
    };
    let t = parse_time(r.get(idx[0]).ok_or("missing `timestamp_ns`")?)?;
    let mut v = [0.0f64; 7];
    for (k, (&j, key)) in idx.iter().zip(KEYS).skip(1).enumerate() {
        let text = r.get(j).ok_or_else(|| format!("missing `{key}`"))?;
        // an empty cell is a missing value, as pandas writes NaN: no pose
        v[k] = if text.is_empty() {
            f64::NAN
        } else {
            text.parse().map_err(|_| format!("column `{key}`: `{text}` is not a number"))?
        };
    }
    Ok((who, frame(t, &v)))
}

/// The columns of [`KEYS`] in a header, or the message naming the one missing.
fn csv_columns(headers: &csv::StringRecord) -> std::result::Result<[usize; 8], String> {
    let mut idx = [0usize; 8];
    for (slot, key) in idx.iter_mut().zip(KEYS) {
        *slot = headers
            .iter()
            .position(|h| h == key)
            .ok_or_else(|| format!("missing column `{key}` (expected {POSE_CSV_HEADER})"))?;
    }
    Ok(idx)
}

pub(crate) fn read_pose_csv(path: &Path, options: &PoseOptions) -> Result<Vec<PoseLog>> {
    let (mut reader, headers) = crate::table::open_csv(path, false)?;
    let idx = csv_columns(&headers).map_err(|m| Error::parse(path, Place::Header, m))?;
    if headers.iter().any(|h| h == "face_id") {
        return Err(Error::parse(
            path,
            Place::Header,
            "a pose table with a `face_id` column: name each person in a `person` column instead (face_id belongs to \
             OpenFace's CSV, which attn reads by its `pose_Tx` columns)",
        ));
    }
    let person = headers.iter().position(|h| h == "person");
    let mut raw = ByPerson::default();
    let mut report = Report::default();
    for (i, record) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let parsed = record.map_err(|e| e.to_string()).and_then(|r| csv_frame(&r, &idx, person));
        match parsed {
            Ok((who, f)) => raw.push(who.as_deref(), f),
            Err(msg) => report.skip("rows with a missing or non-numeric cell", || format!("line {line}: {msg}")),
        }
    }
    Ok(finish(path, raw, options, report, "pose CSV"))
}

#[derive(serde::Deserialize)]
struct JsonFrame {
    timestamp_ns: u64,
    person: Option<String>,
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
    qx: Option<f64>,
    qy: Option<f64>,
    qz: Option<f64>,
    qw: Option<f64>,
}

/// A JSON line's frame: null (or a missing key) marks a frame without a pose.
fn json_frame(j: &JsonFrame) -> RawFrame {
    let v = [j.x, j.y, j.z, j.qx, j.qy, j.qz, j.qw].map(|v| v.unwrap_or(f64::NAN));
    let pose = v.iter().all(|c| c.is_finite()).then_some(([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]]));
    RawFrame { t_ns: j.timestamp_ns, pose }
}

pub(crate) fn read_pose_jsonl(path: &Path, options: &PoseOptions) -> Result<Vec<PoseLog>> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut raw = ByPerson::default();
    let mut report = Report::default();
    for (i, line) in std::io::BufReader::new(file).split(b'\n').enumerate() {
        let line_no = i as u64 + 1;
        let line = line.map_err(|e| Error::read(path, e))?;
        // a line that is not UTF-8 is a bad line, not an unreadable file
        let Ok(line) = String::from_utf8(line) else {
            report.skip("unparsable JSON lines", || format!("line {line_no}: not UTF-8 text"));
            continue;
        };
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<JsonFrame>(&line) {
            Ok(j) => raw.push(j.person.as_deref(), json_frame(&j)),
            Err(e) => report.skip("unparsable JSON lines", || format!("line {line_no}: {e}")),
        }
    }
    Ok(finish(path, raw, options, report, "pose JSONL"))
}

/// Reads poses one line at a time, as a live stream delivers them (`attn live`): a pose table
/// (CSV with its header first, or JSON lines) or an OpenFace CSV (FeatureExtraction's, told by
/// its `pose_Tx` column), recognised by the first line that is not blank. Each line gives the
/// frame the batch readers give for it (the same columns, units, head axes and checks); a bad
/// line is counted in the report and the stream goes on. Of an OpenFace CSV that tracks several
/// faces, one is followed (`face_id` in the options, else the first seen).
#[derive(Debug)]
pub struct PoseLineParser {
    options: PoseOptions,
    record: LineRecord,
    format: Option<LineFormat>,
    line: u64,
    face: Option<u32>,
    /// What was skipped or noted, as the batch readers report it.
    pub report: Report,
}

/// One CSV line parsed as the batch readers' `csv::Reader` parses a file's rows (fields
/// trimmed, any number of them), with csv's own parser built once rather than a reader built
/// a line.
#[derive(Debug)]
struct LineRecord {
    parser: csv_core::Reader,
    out: Vec<u8>,
    ends: Vec<usize>,
    record: csv::StringRecord,
}

impl LineRecord {
    fn new() -> Self {
        LineRecord {
            parser: csv_core::Reader::new(),
            out: vec![0; 256],
            ends: vec![0; 16],
            record: csv::StringRecord::new(),
        }
    }

    /// The record of `line` (one line, without its line break): `None` if it holds none.
    fn parse(&mut self, line: &str) -> Option<std::result::Result<&csv::StringRecord, String>> {
        use csv_core::ReadRecordResult as R;
        self.parser.reset();
        let (mut input, mut nout, mut nend) = (line.as_bytes(), 0, 0);
        loop {
            let (result, nin, o, e) = self.parser.read_record(input, &mut self.out[nout..], &mut self.ends[nend..]);
            input = &input[nin..];
            (nout, nend) = (nout + o, nend + e);
            match result {
                // the line's end is the input's: the parser then ends the record
                R::InputEmpty => input = &[],
                R::OutputFull => self.out.resize(self.out.len() * 2, 0),
                R::OutputEndsFull => self.ends.resize(self.ends.len() * 2, 0),
                R::Record => break,
                R::End => return None,
            }
        }
        self.record.clear();
        let mut start = 0;
        for &end in &self.ends[..nend] {
            // csv_core's field ends are offsets into the record's output
            match std::str::from_utf8(&self.out[start..end]) {
                Ok(field) => self.record.push_field(field.trim()),
                Err(e) => return Some(Err(format!("invalid UTF-8 in a field: {e}"))),
            }
            start = end;
        }
        Some(Ok(&self.record))
    }
}

#[derive(Debug)]
enum LineFormat {
    Csv { idx: [usize; 8] },
    Jsonl,
    OpenFace(crate::poses::openface::Columns),
}

impl PoseLineParser {
    /// A parser with the batch readers' options (head axes, OpenFace's camera pose, confidence
    /// threshold, face and line of sight).
    pub fn new(options: PoseOptions) -> Self {
        PoseLineParser {
            face: options.face_id,
            options,
            record: LineRecord::new(),
            format: None,
            line: 0,
            report: Report::default(),
        }
    }

    /// What the stream is read as, once its first line has told: its kind (summary.json's
    /// `poses.source`) and the head axes of its poses.
    pub fn read_as(&self) -> Option<(&'static str, HeadAxes)> {
        let (kind, axes) = match self.format.as_ref()? {
            LineFormat::Jsonl => ("pose JSON lines", HeadAxes::Optical),
            LineFormat::Csv { .. } => ("pose CSV lines", HeadAxes::Optical),
            LineFormat::OpenFace(_) => ("OpenFace CSV lines", HeadAxes::OpenFace),
        };
        Some((kind, self.options.head_axes.unwrap_or(axes)))
    }

    /// The next line (without its line break): `Ok(Some(pose))` for a frame, `Ok(None)` for the
    /// header, a blank line or a bad line (counted in [`PoseLineParser::report`]).
    ///
    /// # Errors
    /// A message when the first line is neither a JSON object nor the header of a pose table or
    /// an OpenFace CSV: nothing in the stream could be read.
    pub fn parse(&mut self, line: &str) -> std::result::Result<Option<HeadPose>, String> {
        self.line += 1;
        let line_no = self.line;
        let text = line.trim();
        if text.is_empty() {
            return Ok(None);
        }
        let format = match &self.format {
            Some(f) => f,
            None if text.starts_with('{') => self.format.insert(LineFormat::Jsonl),
            None => {
                let header = self.record.parse(text).and_then(|r| r.ok()).cloned().unwrap_or_default();
                if header.iter().any(|h| h == "pose_Tx") {
                    let columns = crate::poses::openface::Columns::of(&header, self.options.axis)
                        .map_err(|m| format!("line 1, an OpenFace header: {m}"))?;
                    self.format = Some(LineFormat::OpenFace(columns));
                    return Ok(None);
                }
                if header.iter().any(|h| h == "person") {
                    return Err("a `person` column: attn live follows one person (attn meeting reads several)".into());
                }
                let idx = csv_columns(&header).map_err(|m| format!("line 1 is not a pose CSV header: {m}"))?;
                self.format = Some(LineFormat::Csv { idx });
                return Ok(None);
            }
        };
        let (parsed, default_axes) = match format {
            LineFormat::Jsonl => (
                serde_json::from_str::<JsonFrame>(text).map_err(|e| e.to_string()).map(|j| json_frame(&j)),
                HeadAxes::Optical,
            ),
            LineFormat::Csv { idx } => {
                let frame = match self.record.parse(text) {
                    Some(Ok(r)) => csv_frame(r, idx, None).map(|(_, f)| f),
                    Some(Err(e)) => Err(e.to_string()),
                    None => return Ok(None),
                };
                (frame, HeadAxes::Optical)
            }
            LineFormat::OpenFace(columns) => {
                let r = match self.record.parse(text) {
                    Some(Ok(r)) => r,
                    Some(Err(e)) => {
                        self.report.skip("unreadable CSV rows", || format!("line {line_no}: {e}"));
                        return Ok(None);
                    }
                    None => return Ok(None),
                };
                if let Ok(Some(face)) = columns.face_of(r)
                    && *self.face.get_or_insert(face) != face
                {
                    self.report.note("rows of other faces (attn live follows one: --face-id)");
                    return Ok(None);
                }
                let Some(frame) = columns.row(r, line_no, &self.options, &mut self.report) else { return Ok(None) };
                (Ok(frame), HeadAxes::OpenFace)
            }
        };
        let axes = self.options.head_axes.unwrap_or(default_axes);
        match parsed {
            Ok(frame) => Ok(Some(crate::poses::to_head_pose(frame, axes, &mut self.report))),
            Err(msg) => {
                let what = match format {
                    LineFormat::Jsonl => "unparsable JSON lines",
                    _ => "rows with a missing or non-numeric cell",
                };
                self.report.skip(what, || format!("line {line_no}: {msg}"));
                Ok(None)
            }
        }
    }
}

/// The source-axes pose of a head pose (inverse of the reader's conversion), for writers.
fn source_pose(p: &HeadPose, axes: HeadAxes) -> Option<([f64; 3], [f64; 4])> {
    let iso = p.world_from_head?;
    let q = iso.rotation * axes.source_from_head().inverse();
    let t = iso.translation.vector;
    Some(([t.x, t.y, t.z].map(f64::from), [q.i, q.j, q.k, q.w].map(f64::from)))
}

/// Writes frames as a pose CSV (orientation in the given source axes; no pose = NaN).
///
/// # Errors
/// [`Error::Write`].
pub fn write_pose_csv(path: &Path, poses: &[HeadPose], axes: HeadAxes) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| Error::write(path, e))?);
    let mut lines = format!("{POSE_CSV_HEADER}\n");
    for p in poses {
        match source_pose(p, axes) {
            Some((t, q)) => {
                lines += &format!("{},{},{},{},{},{},{},{}\n", p.timestamp_ns, t[0], t[1], t[2], q[0], q[1], q[2], q[3])
            }
            None => lines += &format!("{},NaN,NaN,NaN,NaN,NaN,NaN,NaN\n", p.timestamp_ns),
        }
    }
    out.write_all(lines.as_bytes()).and_then(|()| out.flush()).map_err(|e| Error::write(path, e))
}

/// The header of a pose CSV with several people.
pub const PEOPLE_CSV_HEADER: &str = "timestamp_ns,person,x,y,z,qx,qy,qz,qw";

/// Writes several people's frames as one pose CSV with a `person` column, in time order
/// (orientation in the given source axes; no pose = NaN).
///
/// # Errors
/// [`Error::Write`].
pub fn write_people_csv(path: &Path, people: &[(String, Vec<HeadPose>)], axes: HeadAxes) -> Result<()> {
    let mut rows: Vec<(u64, usize, &HeadPose)> = people
        .iter()
        .enumerate()
        .flat_map(|(i, (_, poses))| poses.iter().map(move |p| (p.timestamp_ns, i, p)))
        .collect();
    rows.sort_by_key(|r| (r.0, r.1));
    let mut lines = format!("{PEOPLE_CSV_HEADER}\n");
    for (t, i, p) in rows {
        let name = &people[i].0;
        match source_pose(p, axes) {
            Some((x, q)) => {
                lines += &format!("{t},{name},{},{},{},{},{},{},{}\n", x[0], x[1], x[2], q[0], q[1], q[2], q[3])
            }
            None => lines += &format!("{t},{name},NaN,NaN,NaN,NaN,NaN,NaN,NaN\n"),
        }
    }
    std::fs::write(path, lines).map_err(|e| Error::write(path, e))
}

/// Writes frames as pose JSON lines (no pose = nulls).
///
/// # Errors
/// [`Error::Write`].
pub fn write_pose_jsonl(path: &Path, poses: &[HeadPose], axes: HeadAxes) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| Error::write(path, e))?);
    for p in poses {
        let v = match source_pose(p, axes) {
            Some((t, q)) => {
                serde_json::json!({"timestamp_ns": p.timestamp_ns, "x": t[0], "y": t[1], "z": t[2], "qx": q[0], "qy": q[1], "qz": q[2], "qw": q[3]})
            }
            None => {
                serde_json::json!({"timestamp_ns": p.timestamp_ns, "x": null, "y": null, "z": null, "qx": null, "qy": null, "qz": null, "qw": null})
            }
        };
        writeln!(out, "{v}").map_err(|e| Error::write(path, e))?;
    }
    out.flush().map_err(|e| Error::write(path, e))
}

#[cfg(test)]
mod tests {
    use super::LineRecord;

    #[test]
    fn a_line_parses_as_the_csv_reader_parses_a_row() {
        let mut line = LineRecord::new();
        let lines = [
            "timestamp_ns,x,y,z,qx,qy,qz,qw",
            " 1700000000000000000 , 0.1,0.2 ,0.3,0,0,0,1",
            "1,,,,,,,",
            "2,\"1,5\",\"a \"\"quoted\"\" cell\", 3",
            "3",
            // a long line: the parser's buffers grow
            &(0..400).map(|i| format!("{i}.125")).collect::<Vec<_>>().join(","),
        ];
        for text in lines {
            let expected = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .trim(csv::Trim::All)
                .from_reader(text.as_bytes())
                .records()
                .next()
                .unwrap()
                .unwrap();
            // twice: the parser is reused
            for _ in 0..2 {
                assert_eq!(line.parse(text).unwrap().unwrap(), &expected, "{text}");
            }
        }
        assert!(line.parse("").is_none());
    }
}
