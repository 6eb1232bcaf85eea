//! Many sessions at once (`attn batch`, Python's `attn.batch`): the manifest that lists them,
//! the table of what each gave (`sessions.csv`), and the fingerprints that let a batch resume.
//!
//! A manifest is a CSV or a JSON-lines file, one session per row:
//!
//! ```text
//! id,poses,scene,targets,labels,options
//! p01,p01/poses.mcap,room.ply,targets.json,p01/labels.csv,
//! p02,p02/face.csv,room.ply,targets.json,,--camera-pose 0,0.75,1.3,0,0,0,1
//! ```
//!
//! ```text
//! {"id": "p01", "poses": "p01/poses.mcap", "scene": "room.ply", "targets": "targets.json"}
//! {"id": "p02", "poses": "p02/face.csv", "scene": "room.ply", "options": ["--camera-pose", "0,0.75,1.3,0,0,0,1"]}
//! ```
//!
//! `id`, `poses` and `scene` are required; `targets`, `labels` and `options` may be left empty.
//! Relative paths are taken from the manifest's folder, so a manifest travels with its data.
//! `options` are `attn run`'s options for that session, as typed on a command line (a JSON
//! list in JSON lines, or a string split as a shell would). Lines that are empty or start with
//! `#` are skipped in either format.
//!
//! Each session's outputs go to `<out>/<id>/` with a `batch.json` that records a fingerprint of
//! the inputs (their bytes) and of the configuration (attn's version and every option); a
//! session whose `batch.json` matches and whose outputs are all there is not run again.

use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result};

/// One session of a manifest.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Session {
    /// Its name: the folder of its outputs and its row in sessions.csv.
    pub id: String,
    /// The head-pose log (file or rosbag2 folder), resolved against the manifest's folder.
    pub poses: PathBuf,
    /// The scene.
    pub scene: PathBuf,
    /// Named targets (targets.json).
    #[serde(default)]
    pub targets: Option<PathBuf>,
    /// Ground truth (labels.csv): the session's row then holds its scores.
    #[serde(default)]
    pub labels: Option<PathBuf>,
    /// `attn run`'s options for this session, one word each (`["--topic", "/head"]`).
    #[serde(default)]
    pub options: Vec<String>,
}

const COLUMNS: [&str; 6] = ["id", "poses", "scene", "targets", "labels", "options"];

/// Reads a manifest: CSV (a header naming [`Session`]'s fields) or JSON lines (`.jsonl`,
/// `.ndjson`, or a first non-blank character `{`).
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] naming the line: a missing required column or value,
/// an unknown column, an `id` used twice (or two ids that name the same folder), an `options`
/// string a shell could not split, an empty manifest.
pub fn read_manifest(path: &Path) -> Result<Vec<Session>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let base = path.parent().unwrap_or(Path::new(""));
    let jsonl = matches!(path.extension().and_then(|e| e.to_str()), Some("jsonl" | "ndjson"))
        || text.trim_start().starts_with('{');
    let mut sessions = if jsonl { read_jsonl(path, &text)? } else { read_csv(path, &text)? };
    if sessions.is_empty() {
        return Err(Error::parse(path, Place::Header, "the manifest lists no session"));
    }
    let mut folders: Vec<(String, usize)> = Vec::new();
    for (k, (line, s)) in sessions.iter_mut().enumerate() {
        let place = Place::Line(*line);
        if s.id.trim().is_empty() {
            return Err(Error::parse(path, place, "a session needs an `id`"));
        }
        let folder = session_folder(&s.id);
        if let Some((other, _)) = folders.iter().find(|(f, _)| *f == folder) {
            return Err(Error::parse(
                path,
                place,
                format!("`{}` names the same output folder ({folder}) as an earlier session ({other})", s.id),
            ));
        }
        folders.push((folder, k));
        for (what, p) in [("poses", &s.poses), ("scene", &s.scene)] {
            if p.as_os_str().is_empty() {
                return Err(Error::parse(path, place.clone(), format!("session `{}` has no `{what}`", s.id)));
            }
        }
        let resolve = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        };
        resolve(&mut s.poses);
        resolve(&mut s.scene);
        s.targets.iter_mut().for_each(resolve);
        s.labels.iter_mut().for_each(resolve);
    }
    Ok(sessions.into_iter().map(|(_, s)| s).collect())
}

/// The folder of a session's outputs inside the batch's: its id made safe as a name.
pub fn session_folder(id: &str) -> String {
    let safe = crate::pipeline::file_safe(id.trim());
    if safe.chars().all(|c| c == '.') { format!("session_{safe}") } else { safe }
}

fn read_csv(path: &Path, text: &str) -> Result<Vec<(u64, Session)>> {
    // comment lines are blanked, not removed, so that line numbers stay those of the file
    let cleaned: String =
        text.lines().map(|l| if l.trim_start().starts_with('#') { "" } else { l }).collect::<Vec<_>>().join("\n");
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(cleaned.as_bytes());
    let headers = reader.headers().map_err(|e| Error::parse(path, Place::Header, e.to_string()))?.clone();
    for h in &headers {
        if !COLUMNS.contains(&h) {
            return Err(Error::parse(
                path,
                Place::Header,
                format!("unknown column `{h}`: a manifest's columns are {}", COLUMNS.join(", ")),
            ));
        }
    }
    let col = |n: &str| headers.iter().position(|h| h == n);
    for required in ["id", "poses", "scene"] {
        if col(required).is_none() {
            return Err(Error::parse(
                path,
                Place::Header,
                format!(
                    "a manifest needs the columns id, poses and scene (it has {})",
                    headers.iter().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
    }
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| Error::parse(path, Place::Header, e.to_string()))?;
        let line = record.position().map_or(0, csv::Position::line);
        if record.iter().all(str::is_empty) {
            continue;
        }
        let cell = |n: &str| col(n).and_then(|i| record.get(i)).unwrap_or("").to_owned();
        let optional = |n: &str| Some(cell(n)).filter(|c| !c.is_empty()).map(PathBuf::from);
        let options = cell("options");
        let options = shlex::split(&options).ok_or_else(|| {
            Error::parse(path, Place::Line(line), format!("the options `{options}` have an unclosed quote"))
        })?;
        out.push((
            line,
            Session {
                id: cell("id"),
                poses: cell("poses").into(),
                scene: cell("scene").into(),
                targets: optional("targets"),
                labels: optional("labels"),
                options,
            },
        ));
    }
    Ok(out)
}

fn read_jsonl(path: &Path, text: &str) -> Result<Vec<(u64, Session)>> {
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k as u64 + 1;
        let raw = raw.trim();
        if raw.is_empty() || raw.starts_with('#') {
            continue;
        }
        let value: serde_json::Value =
            serde_json::from_str(raw).map_err(|e| Error::parse(path, Place::Line(line), e.to_string()))?;
        let serde_json::Value::Object(mut map) = value else {
            return Err(Error::parse(path, Place::Line(line), "each line must be a JSON object"));
        };
        if let Some(unknown) = map.keys().find(|k| !COLUMNS.contains(&k.as_str())) {
            return Err(Error::parse(
                path,
                Place::Line(line),
                format!("unknown key `{unknown}`: a session's keys are {}", COLUMNS.join(", ")),
            ));
        }
        // options as one string, split as a shell would, or as a list of words
        if let Some(serde_json::Value::String(s)) = map.get("options") {
            let words = shlex::split(s).ok_or_else(|| {
                Error::parse(path, Place::Line(line), format!("the options `{s}` have an unclosed quote"))
            })?;
            map.insert("options".into(), words.into());
        }
        for key in ["targets", "labels"] {
            if map.get(key).is_some_and(|v| v.as_str() == Some("")) {
                map.remove(key);
            }
        }
        let session: Session = serde_json::from_value(serde_json::Value::Object(map))
            .map_err(|e| Error::parse(path, Place::Line(line), e.to_string()))?;
        out.push((line, session));
    }
    Ok(out)
}

/// A fingerprint (BLAKE3, hex) of the bytes of these files; a folder (a rosbag2) counts its
/// files in name order, and each file's name is hashed with its bytes, so that moving bytes
/// between files changes it.
///
/// # Errors
/// [`Error::Read`] for a file that cannot be read.
pub fn fingerprint_files<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Result<String> {
    let mut hasher = blake3::Hasher::new();
    for p in paths {
        hash_path(&mut hasher, p, p)?;
    }
    Ok(hasher.finalize().to_hex().to_string())
}

fn hash_path(hasher: &mut blake3::Hasher, root: &Path, p: &Path) -> Result<()> {
    let mut files = Vec::new();
    crate::manifest::files_of(p, &mut files)?;
    for f in files {
        let name = f.strip_prefix(root).unwrap_or(&f).to_string_lossy().into_owned();
        hasher.update(&(name.len() as u64).to_le_bytes());
        hasher.update(name.as_bytes());
        let length = std::fs::metadata(&f).map_err(|e| Error::read(&f, e))?.len();
        hasher.update(&length.to_le_bytes());
        crate::manifest::hash_file(hasher, &f)?;
    }
    Ok(())
}

/// A fingerprint (BLAKE3, hex) of some text (a configuration).
pub fn fingerprint_text(text: &str) -> String {
    blake3::hash(text.as_bytes()).to_hex().to_string()
}

/// How a session of a batch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Run now.
    Done,
    /// Its outputs were complete for the same inputs and configuration: not run again.
    UpToDate,
    /// It could not run; `error` says why.
    Failed,
}

/// One row of sessions.csv: a session (or one face or person of it) and what it gave.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SessionRow {
    /// The session's id.
    pub id: String,
    /// How it ended.
    pub status: Status,
    /// Why it failed (empty otherwise).
    pub error: String,
    /// The face (`face_<id>`) or person (`person_<name>`) of a log of several, else empty.
    pub face: String,
    /// The folder of its outputs.
    pub out: PathBuf,
    /// Frames tracked.
    pub frames: Option<u64>,
    /// Of those, frames with a pose.
    pub frames_with_pose: Option<u64>,
    /// From the first frame to the end of the last, seconds.
    pub duration_s: Option<f64>,
    /// Time without a pose, seconds.
    pub no_pose_s: Option<f64>,
    /// Targets attended (dwell > 0).
    pub targets_attended: Option<u64>,
    /// The target with the most dwell.
    pub most_attended: String,
    /// Its dwell, seconds.
    pub most_attended_s: Option<f64>,
    /// Time on no target, seconds.
    pub none_s: Option<f64>,
    /// Components of the final mixture (none without one).
    pub k: Option<u64>,
    /// Some input was skipped (summary.json lists it).
    pub lost_data: Option<bool>,
    /// With labels: the seconds left out at the start (the training window).
    pub skip_s: Option<f64>,
    /// With labels: accuracy over the frames with a valid pose.
    pub accuracy_valid: Option<f64>,
    /// With labels: Cohen's κ over the frames with a valid pose.
    pub kappa_valid: Option<f64>,
    /// With labels: Cohen's κ over all labelled frames.
    pub kappa: Option<f64>,
    /// With labels: wrong targets among the frames with a valid pose, %.
    pub tracker_failure_pct: Option<f64>,
    /// Wall time of the run, seconds (of the run that made the outputs, for `up_to_date`).
    pub run_s: Option<f64>,
}

impl SessionRow {
    /// A session that failed, with its error.
    pub fn failed(id: &str, out: PathBuf, error: String) -> SessionRow {
        SessionRow {
            id: id.to_owned(),
            status: Status::Failed,
            error,
            face: String::new(),
            out,
            frames: None,
            frames_with_pose: None,
            duration_s: None,
            no_pose_s: None,
            targets_attended: None,
            most_attended: String::new(),
            most_attended_s: None,
            none_s: None,
            k: None,
            lost_data: None,
            skip_s: None,
            accuracy_valid: None,
            kappa_valid: None,
            kappa: None,
            tracker_failure_pct: None,
            run_s: None,
        }
    }

    /// The row of one finished run: its ledger, its model and, with labels, its scores.
    pub fn of_run(
        id: &str,
        face: String,
        out: PathBuf,
        result: &attn_core::ProtocolResult,
        lost_data: bool,
        scores: Option<(f64, &attn_core::eval::Evaluation)>,
    ) -> SessionRow {
        let ledger = &result.ledger;
        let most = ledger.targets.iter().filter(|t| t.dwell_s > 0.0).max_by(|a, b| a.dwell_s.total_cmp(&b.dwell_s));
        SessionRow {
            status: Status::Done,
            face,
            frames: Some(ledger.frames),
            frames_with_pose: Some(ledger.frames_with_pose),
            duration_s: Some(ledger.duration_s),
            no_pose_s: Some(ledger.no_pose_s),
            targets_attended: Some(ledger.targets.iter().filter(|t| t.dwell_s > 0.0).count() as u64),
            most_attended: most.map(|t| t.name.clone()).unwrap_or_default(),
            most_attended_s: most.map(|t| t.dwell_s),
            none_s: Some(ledger.none_s),
            k: result.model.as_ref().map(|m| m.k() as u64),
            lost_data: Some(lost_data),
            skip_s: scores.map(|(s, _)| s),
            accuracy_valid: scores.map(|(_, e)| e.accuracy_valid),
            kappa_valid: scores.map(|(_, e)| e.kappa_valid),
            kappa: scores.map(|(_, e)| e.kappa),
            tracker_failure_pct: scores.map(|(_, e)| e.tracker_failure_pct),
            ..SessionRow::failed(id, out, String::new())
        }
    }
}

/// The columns of sessions.csv, in order.
pub const SESSION_COLUMNS: [&str; 21] = [
    "id",
    "status",
    "error",
    "face",
    "out",
    "frames",
    "frames_with_pose",
    "duration_s",
    "no_pose_s",
    "targets_attended",
    "most_attended",
    "most_attended_s",
    "none_s",
    "k",
    "lost_data",
    "skip_s",
    "accuracy_valid",
    "kappa_valid",
    "kappa",
    "tracker_failure_pct",
    "run_s",
];

/// Writes sessions.csv (through a staging file renamed into place,
/// [`crate::pipeline::write_staged`]): one row per [`SessionRow`], the columns of [`SESSION_COLUMNS`], empty cells where a value does not apply,
/// floats in their shortest round-trip form.
///
/// # Errors
/// [`Error::Write`].
pub fn write_sessions_csv(path: &Path, rows: &[SessionRow]) -> Result<()> {
    let (dir, name) = (path.parent().unwrap_or(Path::new(".")), path.file_name().unwrap_or_default());
    crate::pipeline::write_staged(dir, |staging| {
        let staged = staging.join(name);
        write_sessions_into(&staged, rows)?;
        Ok(vec![staged])
    })
    .map(|_| ())
}

fn write_sessions_into(path: &Path, rows: &[SessionRow]) -> Result<()> {
    let err = |e: csv::Error| Error::write(path, std::io::Error::other(e));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(SESSION_COLUMNS).map_err(err)?;
    let f = |v: Option<f64>| v.map(crate::write::number).unwrap_or_default();
    let u = |v: Option<u64>| v.map(|v| v.to_string()).unwrap_or_default();
    for r in rows {
        let status = match r.status {
            Status::Done => "done",
            Status::UpToDate => "up_to_date",
            Status::Failed => "failed",
        };
        w.write_record([
            r.id.clone(),
            status.to_owned(),
            r.error.clone(),
            r.face.clone(),
            r.out.display().to_string(),
            u(r.frames),
            u(r.frames_with_pose),
            f(r.duration_s),
            f(r.no_pose_s),
            u(r.targets_attended),
            r.most_attended.clone(),
            f(r.most_attended_s),
            f(r.none_s),
            u(r.k),
            r.lost_data.map(|b| b.to_string()).unwrap_or_default(),
            f(r.skip_s),
            f(r.accuracy_valid),
            f(r.kappa_valid),
            f(r.kappa),
            f(r.tracker_failure_pct),
            f(r.run_s),
        ])
        .map_err(err)?;
    }
    w.flush().map_err(|e| Error::write(path, e))
}

/// What `batch.json` records in a session's folder: the fingerprints its outputs were made
/// from, the files written (relative to the folder) and the rows it gave.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BatchRecord {
    /// attn's version.
    pub attn_version: String,
    /// [`fingerprint_files`] of the session's inputs.
    pub inputs: String,
    /// [`fingerprint_text`] of its configuration.
    pub config: String,
    /// The outputs, relative to the session's folder.
    pub written: Vec<PathBuf>,
    /// Its rows of sessions.csv.
    pub rows: Vec<SessionRow>,
}

impl BatchRecord {
    /// The record in `dir`, if there is one that parses.
    pub fn read(dir: &Path) -> Option<BatchRecord> {
        let text = std::fs::read_to_string(dir.join("batch.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Whether this record says `dir` holds complete outputs for these fingerprints.
    pub fn is_complete(&self, dir: &Path, inputs: &str, config: &str) -> bool {
        self.attn_version == env!("CARGO_PKG_VERSION")
            && self.inputs == inputs
            && self.config == config
            && !self.written.is_empty()
            && self.written.iter().all(|f| dir.join(f).exists())
            && self.rows.iter().all(|r| r.status == Status::Done)
            && self.sets(dir).iter().all(|set| crate::manifest::verify(set).is_ok())
    }

    /// The folders of outputs this record lists (the session's, or one per face or person),
    /// each with its own manifest.json.
    fn sets(&self, dir: &Path) -> Vec<PathBuf> {
        let mut sets: Vec<PathBuf> =
            self.written.iter().map(|f| dir.join(f).parent().unwrap_or(dir).to_path_buf()).collect();
        sets.sort();
        sets.dedup();
        sets
    }

    /// Writes it as `dir/batch.json` (last, once the outputs are in place; through a staging
    /// file renamed into place, so that a stopped write leaves no half a record).
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn write(&self, dir: &Path) -> Result<()> {
        crate::pipeline::write_staged(dir, |staging| {
            let staged = staging.join("batch.json");
            crate::write::write_json(&staged, self)?;
            Ok(vec![staged])
        })
        .map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    #[test]
    fn csv_and_jsonl_manifests_give_the_same_sessions() {
        let csv = "# two sessions\nid,poses,scene,targets,labels,options\n\
                   p01,p01/poses.mcap,room.ply,targets.json,p01/labels.csv,\n\
                   p02,/data/face.csv,room.ply,,,\"--camera-pose 0,0.75,1.3,0,0,0,1 --topic '/a b'\"\n";
        let jsonl = "{\"id\":\"p01\",\"poses\":\"p01/poses.mcap\",\"scene\":\"room.ply\",\"targets\":\"targets.json\",\"labels\":\"p01/labels.csv\"}\n\n\
                     {\"id\":\"p02\",\"poses\":\"/data/face.csv\",\"scene\":\"room.ply\",\"targets\":\"\",\"options\":[\"--camera-pose\",\"0,0.75,1.3,0,0,0,1\",\"--topic\",\"/a b\"]}\n";
        let (d1, p1) = manifest("m.csv", csv);
        let (d2, p2) = manifest("m.jsonl", jsonl);
        let a = read_manifest(&p1).unwrap();
        let b = read_manifest(&p2).unwrap();
        assert_eq!(a.len(), 2);
        // relative paths from the manifest's folder, absolute ones kept
        assert_eq!(a[0].poses, d1.path().join("p01/poses.mcap"));
        assert_eq!(a[0].labels, Some(d1.path().join("p01/labels.csv")));
        assert_eq!(a[1].poses, PathBuf::from("/data/face.csv"));
        assert_eq!(a[1].targets, None);
        assert_eq!(a[1].options, ["--camera-pose", "0,0.75,1.3,0,0,0,1", "--topic", "/a b"]);
        // the same sessions, but for the folder they were resolved against
        let strip = |v: Vec<Session>, d: &Path| {
            v.into_iter()
                .map(|mut s| {
                    s.poses = s.poses.strip_prefix(d).map(Path::to_path_buf).unwrap_or(s.poses);
                    s.scene = s.scene.strip_prefix(d).unwrap().to_path_buf();
                    s.targets = s.targets.map(|t| t.strip_prefix(d).unwrap().to_path_buf());
                    s.labels = s.labels.map(|t| t.strip_prefix(d).unwrap().to_path_buf());
                    s
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(strip(a, d1.path()), strip(b, d2.path()));
    }

    #[test]
    fn a_bad_manifest_is_refused_with_its_line() {
        let cases = [
            ("m.csv", "id,poses\na,b\n", "id, poses and scene"),
            ("m.csv", "id,poses,scene,colour\na,b,c,red\n", "unknown column `colour`"),
            ("m.csv", "id,poses,scene\na,b,c\na,d,e\n", "line 3"),
            ("m.csv", "id,poses,scene\na/b,b,c\na_b,d,e\n", "same output folder"),
            ("m.csv", "id,poses,scene\n,b,c\n", "needs an `id`"),
            ("m.csv", "id,poses,scene\na,,c\n", "has no `poses`"),
            ("m.csv", "id,poses,scene,options\na,b,c,\"--topic 'x\"\n", "unclosed quote"),
            ("m.csv", "id,poses,scene\n", "no session"),
            ("m.jsonl", "{\"id\":\"a\",\"poses\":\"b\",\"scene\":\"c\",\"speed\":1}\n", "unknown key `speed`"),
            ("m.jsonl", "{\"id\":\"a\",\"poses\":\"b\"}\n", "line 1"),
            ("m.jsonl", "[1,2]\n", "JSON object"),
        ];
        for (name, text, expected) in cases {
            let (_d, p) = manifest(name, text);
            let e = read_manifest(&p).unwrap_err().to_string();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
    }

    #[test]
    fn fingerprints_change_with_any_byte_and_with_a_file_moved() {
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("a"), d.path().join("b"));
        std::fs::write(&a, "hello").unwrap();
        std::fs::write(&b, "world").unwrap();
        let first = fingerprint_files([a.as_path(), b.as_path()]).unwrap();
        assert_eq!(first, fingerprint_files([a.as_path(), b.as_path()]).unwrap());
        assert_eq!(first.len(), 64);
        std::fs::write(&b, "worle").unwrap();
        assert_ne!(first, fingerprint_files([a.as_path(), b.as_path()]).unwrap());
        // "hel" + "loworld" is not "hello" + "world"
        std::fs::write(&a, "hel").unwrap();
        std::fs::write(&b, "loworld").unwrap();
        assert_ne!(first, fingerprint_files([a.as_path(), b.as_path()]).unwrap());
        // a folder counts its files
        let bag = d.path().join("bag");
        std::fs::create_dir(&bag).unwrap();
        std::fs::write(bag.join("x.db3"), "1").unwrap();
        let one = fingerprint_files([bag.as_path()]).unwrap();
        std::fs::write(bag.join("metadata.yaml"), "2").unwrap();
        assert_ne!(one, fingerprint_files([bag.as_path()]).unwrap());
        assert!(fingerprint_files([d.path().join("missing").as_path()]).is_err());
    }
}
