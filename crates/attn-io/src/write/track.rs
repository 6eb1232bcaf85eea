//! `track.csv` / `track.jsonl`: one row per input frame.
//!
//! CSV columns: `timestamp_ns,time_s,target,confidence,state`, then `p_<name>` for every output
//! name (`time_s`: seconds from the first frame, the clock of visits.csv and summary.json)
//! (the targets, then `none`). `state` is `ok`, `no_pose` (the head tracker gave no pose) or
//! `empty_view` (a pose, but nothing of the scene in view). On `ok` rows `target` is the name with
//! the largest `p_<name>` (`none`: attending to none of the targets) and `confidence` its
//! `p_<name>`; on the others there is no evidence: `target` is empty (a missing value in pandas),
//! `confidence` and every `p_<name>` 0. Numbers are written in their shortest round-trip form.
//! JSON lines carry the same fields, with `posterior` as an object `{name: p}` and `target`
//! `null` without evidence.

use std::io::{BufRead, Write};
use std::path::Path;

use crate::error::{Error, Place, Result};

/// A tracked frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackRow {
    /// Time, ns.
    pub timestamp_ns: u64,
    /// The target's name, or `none`.
    pub target: String,
    /// The winning posterior.
    pub confidence: f64,
    /// `ok`, `no_pose`, `empty_view`.
    pub state: String,
    /// Posterior per name (same order as [`TrackTable::names`]).
    pub posterior: Vec<f64>,
}

/// A whole track.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackTable {
    /// The output names, `none` last.
    pub names: Vec<String>,
    /// The rows.
    pub rows: Vec<TrackRow>,
}

/// Writes `track.csv`.
///
/// # Errors
/// [`Error::Write`].
pub fn write_track_csv(path: &Path, track: &TrackTable) -> Result<()> {
    let err = |e: csv::Error| Error::write(path, std::io::Error::other(e));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(header(&track.names)).map_err(err)?;
    let first = track.rows.first().map_or(0, |r| r.timestamp_ns);
    for r in &track.rows {
        let time_s = number((r.timestamp_ns - first) as f64 * 1e-9);
        let mut rec = vec![r.timestamp_ns.to_string(), time_s, r.target.clone(), number(r.confidence), r.state.clone()];
        rec.extend(r.posterior.iter().map(|&p| number(p)));
        w.write_record(&rec).map_err(err)?;
    }
    w.flush().map_err(|e| Error::write(path, e))
}

/// A number in its shortest round-trip form: `0`, `1`, `0.25`, `4.4e-21` (Rust's `Display`
/// for `f64` never uses an exponent, so tiny probabilities would take 300 digits).
pub(crate) fn number(x: f64) -> String {
    if x == 0.0 {
        "0".to_owned()
    } else if x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:?}")
    }
}

/// Writes `track.csv` a row at a time, as a live stream answers frames: the rows go to
/// `track.csv.partial`, flushed one by one, which [`TrackCsvStream::finish`] renames to
/// `track.csv`. A folder with `track.csv` holds a whole track; one with only the `.partial`
/// file holds a track cut off (every row in it whole but perhaps the last).
#[derive(Debug)]
pub struct TrackCsvStream {
    w: csv::Writer<std::fs::File>,
    partial: std::path::PathBuf,
    path: std::path::PathBuf,
    first: Option<u64>,
    /// The names of the header written.
    header: Vec<String>,
    /// The names now, when some were added after the header ([`TrackCsvStream::widen`]).
    names: Option<Vec<String>>,
}

impl TrackCsvStream {
    /// Starts `dir/track.csv.partial` with the header for `names` (the targets, then `none`).
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn create(dir: &Path, names: &[String]) -> Result<TrackCsvStream> {
        let (path, partial) = (dir.join("track.csv"), dir.join("track.csv.partial"));
        let err = |e: csv::Error| Error::write(&partial, std::io::Error::other(e));
        // rows after a name is added are longer than the header (TrackCsvStream::widen)
        let mut w = csv::WriterBuilder::new().flexible(true).from_path(&partial).map_err(err)?;
        w.write_record(header(names)).map_err(err)?;
        w.flush().map_err(|e| Error::write(&partial, e))?;
        Ok(TrackCsvStream { w, partial, path, first: None, header: names.to_vec(), names: None })
    }

    /// The output names have grown (a learned model's refit has named a new component): the
    /// rows from here have a posterior over `names`, which are the header's names with more
    /// before `none`, and [`TrackCsvStream::finish`] writes the file again with the full header,
    /// the earlier rows' new columns 0.
    pub fn widen(&mut self, names: &[String]) {
        if names.len() > self.names.as_ref().unwrap_or(&self.header).len() {
            self.names = Some(names.to_vec());
        }
    }

    /// Appends a row, flushed.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn row(&mut self, r: &TrackRow) -> Result<()> {
        let first = *self.first.get_or_insert(r.timestamp_ns);
        let time_s = number(r.timestamp_ns.saturating_sub(first) as f64 * 1e-9);
        let mut rec = vec![r.timestamp_ns.to_string(), time_s, r.target.clone(), number(r.confidence), r.state.clone()];
        rec.extend(r.posterior.iter().map(|&p| number(p)));
        let partial = &self.partial;
        self.w.write_record(&rec).map_err(|e| Error::write(partial, std::io::Error::other(e)))?;
        self.w.flush().map_err(|e| Error::write(partial, e))
    }

    /// Flushes and renames the file to `track.csv`; returns its path.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn finish(mut self) -> Result<std::path::PathBuf> {
        self.w.flush().map_err(|e| Error::write(&self.partial, e))?;
        if let Some(names) = &self.names {
            self.rewrite_wide(names)?;
        }
        std::fs::rename(&self.partial, &self.path).map_err(|e| Error::write(&self.path, e))?;
        Ok(self.path)
    }

    /// Writes the partial file again with the header of `names`: each row's posterior padded
    /// with 0 for the names it did not have, before its last column (`none`). On failure the
    /// partial file is left as it was and the half-written copy removed.
    fn rewrite_wide(&self, names: &[String]) -> Result<()> {
        let wide = self.partial.with_extension("partial.wide");
        let written = self.write_wide(names, &wide);
        if written.is_err() {
            let _ = std::fs::remove_file(&wide);
        }
        written
    }

    /// [`rewrite_wide`](Self::rewrite_wide)'s copy, written to `wide`, then renamed over the
    /// partial file.
    fn write_wide(&self, names: &[String], wide: &Path) -> Result<()> {
        let read_err = |e: csv::Error| Error::write(&self.partial, std::io::Error::other(e));
        let write_err = |e: csv::Error| Error::write(wide, std::io::Error::other(e));
        let mut r = csv::ReaderBuilder::new().flexible(true).from_path(&self.partial).map_err(read_err)?;
        let mut w = csv::Writer::from_path(wide).map_err(write_err)?;
        let columns = header(names);
        w.write_record(&columns).map_err(write_err)?;
        let mut row: Vec<String> = Vec::with_capacity(columns.len());
        for record in r.records() {
            let record = record.map_err(read_err)?;
            row.clear();
            row.extend(record.iter().map(str::to_owned));
            if row.len() > 5 && row.len() < columns.len() {
                let none = row.pop().unwrap_or_default();
                row.resize(columns.len() - 1, "0".to_owned());
                row.push(none);
            }
            w.write_record(&row).map_err(write_err)?;
        }
        w.flush().map_err(|e| Error::write(wide, e))?;
        std::fs::rename(wide, &self.partial).map_err(|e| Error::write(&self.partial, e))
    }
}

/// track.csv's header over the output `names`.
fn header(names: &[String]) -> Vec<String> {
    let mut header: Vec<String> =
        ["timestamp_ns", "time_s", "target", "confidence", "state"].into_iter().map(str::to_owned).collect();
    header.extend(names.iter().map(|n| format!("p_{n}")));
    header
}

/// Writes `track.jsonl`.
///
/// # Errors
/// [`Error::Write`].
pub fn write_track_jsonl(path: &Path, track: &TrackTable) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| Error::write(path, e))?);
    let first = track.rows.first().map_or(0, |r| r.timestamp_ns);
    for r in &track.rows {
        writeln!(out, "{}", track_json(&track.names, r, first)).map_err(|e| Error::write(path, e))?;
    }
    out.flush().map_err(|e| Error::write(path, e))
}

/// A row as a line of `track.jsonl` (`first_ns`: the first frame's time, for `time_s`).
pub fn track_json(names: &[String], r: &TrackRow, first_ns: u64) -> serde_json::Value {
    let posterior: serde_json::Map<String, serde_json::Value> =
        names.iter().zip(&r.posterior).map(|(n, p)| (n.clone(), serde_json::json!(p))).collect();
    serde_json::json!({
        "timestamp_ns": r.timestamp_ns,
        "time_s": r.timestamp_ns.saturating_sub(first_ns) as f64 * 1e-9,
        "target": if r.target.is_empty() { serde_json::Value::Null } else { serde_json::json!(r.target) },
        "confidence": r.confidence, "state": r.state, "posterior": posterior,
    })
}

/// Reads a `track.csv` or `track.jsonl` (by extension).
///
/// # Errors
/// [`Error::Parse`] naming the line for a malformed row or a header without the four columns.
pub fn read_track(path: &Path) -> Result<TrackTable> {
    if path.extension().is_some_and(|e| e == "jsonl") {
        return read_track_jsonl(path);
    }
    let (mut r, headers) = crate::table::open_csv(path, false)?;
    // `time_s` (from attn 0.1's second round on) is optional: it follows from the stamps
    let skip = usize::from(headers.get(1) == Some("time_s"));
    let fixed = ["timestamp_ns", "target", "confidence", "state"];
    let column = |i: usize| if i == 0 { 0 } else { i + skip };
    if headers.len() < 4 + skip || (0..4).any(|i| &headers[column(i)] != fixed[i]) {
        return Err(Error::parse(
            path,
            Place::Header,
            "expected `timestamp_ns,time_s,target,confidence,state` then `p_<name>` columns",
        ));
    }
    let names: Vec<String> =
        headers.iter().skip(4 + skip).map(|h| h.strip_prefix("p_").unwrap_or(h).to_owned()).collect();
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let line = i as u64 + 2;
        let rec = rec.map_err(|e| Error::parse(path, Place::Line(line), e.to_string()))?;
        let num = |k: usize| -> Result<f64> {
            let text = rec.get(k).unwrap_or("");
            text.parse::<f64>().map_err(|_| {
                Error::parse(
                    path,
                    Place::Cell { line, column: headers[k].to_owned() },
                    format!("`{text}` is not a number"),
                )
            })
        };
        let t = rec.get(0).unwrap_or("").parse::<u64>().map_err(|_| {
            Error::parse(
                path,
                Place::Cell { line, column: "timestamp_ns".into() },
                format!("`{}` is not a time", rec.get(0).unwrap_or("")),
            )
        })?;
        let posterior = (4 + skip..rec.len()).map(num).collect::<Result<Vec<f64>>>()?;
        rows.push(TrackRow {
            timestamp_ns: t,
            target: rec.get(column(1)).unwrap_or("").to_owned(),
            confidence: num(column(2))?,
            state: rec.get(column(3)).unwrap_or("").to_owned(),
            posterior,
        });
    }
    Ok(TrackTable { names, rows })
}

fn read_track_jsonl(path: &Path) -> Result<TrackTable> {
    #[derive(serde::Deserialize)]
    struct Row {
        timestamp_ns: u64,
        target: Option<String>,
        confidence: f64,
        state: String,
        posterior: serde_json::Map<String, serde_json::Value>,
    }
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut table = TrackTable::default();
    for (i, line) in std::io::BufReader::new(file).split(b'\n').enumerate() {
        let line = line.map_err(|e| Error::read(path, e))?;
        let line = String::from_utf8(line)
            .map_err(|_| Error::parse(path, Place::Line(i as u64 + 1), "not UTF-8 text: not a track attn wrote"))?;
        if line.trim().is_empty() {
            continue;
        }
        let row: Row =
            serde_json::from_str(&line).map_err(|e| Error::parse(path, Place::Line(i as u64 + 1), e.to_string()))?;
        if table.names.is_empty() {
            table.names = row.posterior.keys().cloned().collect();
        }
        let posterior = table
            .names
            .iter()
            .map(|n| row.posterior.get(n).and_then(serde_json::Value::as_f64).unwrap_or(0.0))
            .collect();
        table.rows.push(TrackRow {
            timestamp_ns: row.timestamp_ns,
            target: row.target.unwrap_or_default(),
            confidence: row.confidence,
            state: row.state,
            posterior,
        });
    }
    Ok(table)
}

impl TrackTable {
    /// The rows as predictions for [`attn_core::eval`]: a frame without evidence (empty target)
    /// predicts no target, scored as `none`.
    pub fn predicted(&self) -> Vec<attn_core::eval::Predicted> {
        self.rows
            .iter()
            .map(|r| {
                let target = if r.target.is_empty() { "none".to_owned() } else { r.target.clone() };
                attn_core::eval::Predicted { timestamp_ns: r.timestamp_ns, target }
            })
            .collect()
    }
}

/// Scores a track against labels as `attn eval` does ([`attn_core::eval::score`]).
pub fn score_track(
    track: &TrackTable,
    labels: &[attn_core::eval::Label],
    skip_seconds: f64,
) -> attn_core::eval::Evaluation {
    attn_core::eval::score(labels, &track.predicted(), skip_seconds)
}

/// Writes `visits.csv`: `target,start_s,end_s,duration_s,frames,mean_confidence`, one row per
/// visit in time order (seconds from the first frame, as track.csv's `time_s`). A target's
/// `duration_s` add up to its `dwell_s` in summary.json, and its rows to its `visits`.
///
/// # Errors
/// [`Error::Write`].
pub fn write_visits_csv(path: &Path, visits: &[attn_core::tracker::Visit]) -> Result<()> {
    let err = |e: csv::Error| Error::write(path, std::io::Error::other(e));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(["target", "start_s", "end_s", "duration_s", "frames", "mean_confidence"]).map_err(err)?;
    for v in visits {
        w.write_record([
            v.target.clone(),
            number(v.start_s),
            number(v.end_s),
            number(v.duration_s),
            v.frames.to_string(),
            number(v.mean_confidence),
        ])
        .map_err(err)?;
    }
    w.flush().map_err(|e| Error::write(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: u64, target: &str, posterior: &[f64]) -> TrackRow {
        let confidence = posterior.iter().copied().fold(0.0, f64::max);
        TrackRow {
            timestamp_ns: t,
            target: target.into(),
            confidence,
            state: "ok".into(),
            posterior: posterior.to_vec(),
        }
    }

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| (*s).to_owned()).collect()
    }

    /// A stream in `dir` of a row over `a`, then, widened to `b`, a row over both.
    fn widened_stream(dir: &Path) -> TrackCsvStream {
        let mut stream = TrackCsvStream::create(dir, &names(&["a", "none"])).unwrap();
        stream.row(&row(1_000, "a", &[0.75, 0.25])).unwrap();
        stream.widen(&names(&["a", "b", "none"]));
        stream.row(&row(2_000, "b", &[0.125, 0.625, 0.25])).unwrap();
        stream
    }

    #[test]
    fn a_stream_widened_mid_way_pads_the_earlier_rows_before_none() {
        let dir = tempfile::tempdir().unwrap();
        let mut stream = widened_stream(dir.path());
        stream.widen(&names(&["a", "b", "c", "none"]));
        stream.row(&row(3_000, "c", &[0.0, 0.25, 0.5, 0.25])).unwrap();
        let path = stream.finish().unwrap();
        let table = read_track(&path).unwrap();
        assert_eq!(table.names, names(&["a", "b", "c", "none"]));
        let posteriors: Vec<Vec<f64>> = table.rows.iter().map(|r| r.posterior.clone()).collect();
        assert_eq!(
            posteriors,
            vec![vec![0.75, 0.0, 0.0, 0.25], vec![0.125, 0.625, 0.0, 0.25], vec![0.0, 0.25, 0.5, 0.25]]
        );
        assert_eq!(table.rows.iter().map(|r| r.target.as_str()).collect::<Vec<_>>(), ["a", "b", "c"]);
        // nothing left beside it
        let files: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(files, ["track.csv"]);
    }

    #[test]
    fn a_widened_stream_whose_rewrite_fails_keeps_its_partial_file_and_leaves_no_copy() {
        let dir = tempfile::tempdir().unwrap();
        let stream = widened_stream(dir.path());
        // a line that is not UTF-8 (a disk's damage, say): the rewrite fails half-way through
        let partial = dir.path().join("track.csv.partial");
        std::fs::OpenOptions::new().append(true).open(&partial).unwrap().write_all(b"3000,\xff\xfe,a\n").unwrap();
        let before = std::fs::read(&partial).unwrap();
        assert!(matches!(stream.finish(), Err(Error::Write { .. })));
        assert_eq!(std::fs::read(&partial).unwrap(), before, "the partial file as it was");
        let files: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(files, ["track.csv.partial"]);
    }
}
