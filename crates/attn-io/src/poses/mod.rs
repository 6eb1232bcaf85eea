//! Head poses from files: MCAP (ROS 2, Foxglove), OpenFace CSV, and attn's plain pose CSV/JSONL.
//!
//! [`read_poses`] picks the reader from the file's extension (and, for `.csv`, its header) and
//! returns the frames in attn's head frame H, converted from the source's axes by
//! [`HeadAxes`]: ROS and Foxglove default to `rep103`, OpenFace to `openface`, plain pose files
//! to `optical`, and [`PoseOptions::head_axes`] overrides the guess.

mod openface;
mod pose_table;
pub mod pupil;

use std::path::Path;

use attn_core::{HeadAxes, HeadPose};
use nalgebra::Isometry3;

use crate::error::{Error, Result};
use crate::report::Report;

pub use openface::OPENFACE_REQUIRED;
pub use pose_table::{
    PEOPLE_CSV_HEADER, POSE_CSV_HEADER, PoseLineParser, write_people_csv, write_pose_csv, write_pose_jsonl,
};

/// Which clock stamps an MCAP frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeSource {
    /// The message's header stamp (the time the pose was measured; default).
    #[default]
    Header,
    /// The MCAP log time (the time the message was recorded).
    Log,
}

/// How to read a pose file.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseOptions {
    /// The MCAP topic with the poses (default: the one pose-like topic in the file).
    pub topic: Option<String>,
    /// The head frame in the TF tree (reads `/tf` and `/tf_static` instead of a pose topic).
    pub frame: Option<String>,
    /// The world frame for `frame` (default: the root of the head frame's tree).
    pub world_frame: Option<String>,
    /// Header stamps or log time.
    pub time: TimeSource,
    /// Override the source's head axes.
    pub head_axes: Option<HeadAxes>,
    /// How far (seconds) a TF edge's nearest sample may be held beyond its first or last one.
    pub tf_tolerance_s: f64,
    /// OpenFace: `T_world_camera` (camera in optical axes); identity makes the camera frame the world.
    pub camera_pose: Option<Isometry3<f64>>,
    /// OpenFace: frames with a lower `confidence` are "no pose".
    pub min_confidence: f64,
    /// Added to every frame's time, nanoseconds (may be negative): aligns a log with another
    /// clock, as an OpenFace CSV, whose clock starts at 0, with labels stamped since the epoch.
    pub time_offset_ns: i64,
    /// OpenFace with several faces: keep only this `face_id` (default: every face).
    pub face_id: Option<u32>,
    /// The line of sight: the head's axis, or the eyes' gaze where the source has it.
    pub axis: SightAxis,
    /// A Pupil Labs gaze export (`gaze_positions.csv`): its gaze, in the head-worn scene
    /// camera's frame, becomes each frame's line of sight ([`pupil`]).
    pub gaze_file: Option<std::path::PathBuf>,
}

/// What a frame's line of sight is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SightAxis {
    /// The head's forward axis (every source).
    #[default]
    Head,
    /// The eyes' gaze, from the head's position: OpenFace's `gaze_0_*` and `gaze_1_*` (the two
    /// eyes' unit gaze vectors in the camera frame), averaged.
    Gaze,
}

impl Default for PoseOptions {
    fn default() -> Self {
        PoseOptions {
            topic: None,
            frame: None,
            world_frame: None,
            time: TimeSource::Header,
            head_axes: None,
            tf_tolerance_s: 0.5,
            camera_pose: None,
            min_confidence: 0.5,
            time_offset_ns: 0,
            face_id: None,
            axis: SightAxis::Head,
            gaze_file: None,
        }
    }
}

/// The head poses of one person from one file.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseLog {
    /// The frames, in time order, in attn's head frame H; failed frames have no pose.
    pub poses: Vec<HeadPose>,
    /// The axes convention the source was converted from.
    pub head_axes: HeadAxes,
    /// What was read (format, topic and type, or frame chain).
    pub source: String,
    /// The frame the poses are expressed in, when the file says.
    pub frame_id: Option<String>,
    /// OpenFace's `face_id`, when the file tracks several faces.
    pub face_id: Option<u32>,
    /// The `person` column's value, for a pose table that holds several people.
    pub person: Option<String>,
    /// What was skipped or repaired.
    pub report: Report,
}

impl PoseLog {
    /// Frames with a pose.
    pub fn with_pose(&self) -> usize {
        self.poses.iter().filter(|p| p.has_pose()).count()
    }
}

/// A pose as a source gives it: time, position (metres), orientation `[x, y, z, w]`, in the
/// source's axes; `None` for a frame the source marks as failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RawFrame {
    pub(crate) t_ns: u64,
    pub(crate) pose: Option<([f64; 3], [f64; 4])>,
}

/// Converts raw frames to head poses: sorts by time, turns NaN poses into "no pose" frames
/// (noted, not loss: trackers report failure this way), and orientations off unit norm by more
/// than [`attn_core::fov::QUATERNION_NORM_TOLERANCE`] (a zero quaternion, a scaled or garbled one)
/// into "no pose" frames counted as skipped: the source gave a pose that cannot be used.
pub(crate) fn to_head_poses(mut raw: Vec<RawFrame>, axes: HeadAxes, report: &mut Report) -> Vec<HeadPose> {
    raw.sort_by_key(|f| f.t_ns);
    raw.into_iter().map(|f| to_head_pose(f, axes, report)).collect()
}

/// One frame as a head pose: no pose for a missing one, a NaN one (noted) or one whose
/// orientation is not a unit quaternion (skipped, counted in `report`).
pub(crate) fn to_head_pose(f: RawFrame, axes: HeadAxes, report: &mut Report) -> HeadPose {
    match f.pose {
        None => HeadPose::no_pose(f.t_ns),
        Some((p, q)) => match HeadPose::from_position_xyzw(f.t_ns, p, q, axes) {
            Ok(pose) => {
                if !pose.has_pose() {
                    report.note("frames with NaN poses (kept as no pose)");
                }
                pose
            }
            Err(_) => {
                report.skip("frames whose orientation is not a unit quaternion (kept as no pose)", || {
                    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                    format!("at {} ns: [x, y, z, w] = {q:?}, norm {norm}", f.t_ns)
                });
                HeadPose::no_pose(f.t_ns)
            }
        },
    }
}

/// Reads head poses from a file, or from a rosbag2 bag folder (`metadata.yaml` and split MCAP
/// files, read as one log); the format is taken from the content first (see the
/// [module docs](self) and [`crate::sniff`]).
///
/// Returns one log per person: several for an OpenFace CSV that tracks several faces, and for a
/// pose table with a `person` column.
///
/// # Errors
/// The reader's errors; [`Error::Unsupported`] for an unknown extension; [`Error::Empty`] when no
/// frame could be read.
pub fn read_poses(path: &Path, options: &PoseOptions) -> Result<Vec<PoseLog>> {
    if path == Path::new("-") {
        return read_stdin(options);
    }
    let mut logs = if path.is_dir() { vec![read_bag_folder(path, options)?] } else { read_file(path, options)? };
    if logs.iter().all(|l| l.poses.is_empty()) {
        // say why: the first thing skipped
        let why = logs
            .iter()
            .flat_map(|l| l.report.skipped.values())
            .find_map(|s| s.examples.first())
            .map_or_else(String::new, |e| format!(" (every record was skipped; the first: {e})"));
        return Err(Error::Empty { path: path.to_path_buf(), what: format!("no frame could be read{why}") });
    }
    for log in &logs {
        check_time_scale(path, &log.poses)?;
    }
    if let Some(id) = options.face_id {
        let faces: Vec<String> = logs.iter().filter_map(|l| l.face_id.map(|f| f.to_string())).collect();
        logs.retain(|l| l.face_id == Some(id));
        if logs.is_empty() {
            let has = if faces.is_empty() { "no face ids".to_owned() } else { format!("faces {}", faces.join(", ")) };
            return Err(Error::Empty { path: path.to_path_buf(), what: format!("no face {id} (the log has {has})") });
        }
    }
    let logs = shift_times(logs, options.time_offset_ns, path)?;
    match &options.gaze_file {
        Some(gaze) => pupil::apply_gaze(logs, gaze),
        None => Ok(logs),
    }
}

/// The shortest median step between frames that is taken for nanoseconds: 1 µs (a 1 MHz
/// tracker). Stamps written in seconds or milliseconds step by 1–100 "ns" at head-tracking rates.
const MIN_MEDIAN_STEP_NS: u64 = 1_000;

/// Refuses stamps that cannot be nanoseconds: a log of more than ten frames whose median step
/// between distinct stamps is under [`MIN_MEDIAN_STEP_NS`] (stamps in seconds or milliseconds
/// would otherwise squeeze a session into a few hundred nanoseconds without a word).
fn check_time_scale(path: &Path, poses: &[HeadPose]) -> Result<()> {
    let mut steps: Vec<u64> =
        poses.windows(2).map(|w| w[1].timestamp_ns - w[0].timestamp_ns).filter(|&d| d > 0).collect();
    if steps.len() < 10 {
        return Ok(());
    }
    let mid = steps.len() / 2;
    let median = *steps.select_nth_unstable(mid).1;
    if median >= MIN_MEDIAN_STEP_NS {
        return Ok(());
    }
    let span = poses.last().map_or(0, |p| p.timestamp_ns) - poses.first().map_or(0, |p| p.timestamp_ns);
    Err(Error::Unsupported {
        path: path.to_path_buf(),
        reason: format!(
            "its timestamps step by a median of {median} ns ({} frames in {span} ns): they are not nanoseconds. \
             Times in seconds or milliseconds must be converted (× 10⁹ or × 10⁶)",
            poses.len()
        ),
    })
}

/// `-`: standard input, read whole into a temporary file and read by its content (an MCAP, a
/// pose CSV, an OpenFace CSV or JSON lines).
fn read_stdin(options: &PoseOptions) -> Result<Vec<PoseLog>> {
    let stdin = Path::new("standard input");
    let spool = spool_stdin()?;
    let logs = read_poses(&spool, options);
    let _ = std::fs::remove_file(&spool);
    let mut logs = logs.map_err(|e| match e {
        Error::Unsupported { reason, .. } => Error::Unsupported { path: stdin.to_path_buf(), reason },
        other => other,
    })?;
    let spooled = spool.display().to_string();
    for log in &mut logs {
        log.source = if log.source.contains(&spooled) {
            log.source.replace(&spooled, "standard input")
        } else {
            format!("{} from standard input", log.source)
        };
    }
    Ok(logs)
}

/// Reads standard input whole into a temporary file (the caller removes it).
///
/// # Errors
/// [`Error::Read`], [`Error::Empty`] for nothing on standard input, [`Error::Write`].
pub(crate) fn spool_stdin() -> Result<std::path::PathBuf> {
    use std::io::Read;
    let stdin = Path::new("standard input");
    let mut bytes = Vec::new();
    std::io::stdin().lock().read_to_end(&mut bytes).map_err(|e| Error::read(stdin, e))?;
    if bytes.is_empty() {
        return Err(Error::Empty { path: stdin.to_path_buf(), what: "nothing on standard input".into() });
    }
    let unique = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let spool = std::env::temp_dir().join(format!("attn-stdin-{}-{unique}", std::process::id()));
    std::fs::write(&spool, &bytes).map_err(|e| Error::write(&spool, e))?;
    Ok(spool)
}

/// One pose file, by its format.
fn read_file(path: &Path, options: &PoseOptions) -> Result<Vec<PoseLog>> {
    let ext = crate::sniff::format_of(path)?;
    let is_openface = ext == "csv" && first_line(path)?.contains("pose_Tx");
    if is_openface && first_line(path)?.split(',').any(|c| c.trim() == "person") {
        return Err(Error::Unsupported {
            path: path.to_path_buf(),
            reason: "an OpenFace CSV with a `person` column: OpenFace names its people by `face_id`; give either a \
                     pose table with a `person` column or OpenFace's own CSV"
                .to_owned(),
        });
    }
    if options.axis == SightAxis::Gaze && !is_openface && options.gaze_file.is_none() {
        return Err(Error::Unsupported {
            path: path.to_path_buf(),
            reason: "the gaze as the line of sight (axis gaze) needs an OpenFace CSV with gaze_0_* and gaze_1_* \
                     columns, or a Pupil Labs gaze export beside the head poses (--gaze); this file holds head poses \
                     only"
                .to_owned(),
        });
    }
    Ok(match ext.as_str() {
        "mcap" => vec![crate::mcap::read_mcap_poses(path, options)?],
        "mcap.zst" | "mcap.lz4" => {
            // decompressed whole into a temporary file, read, removed
            let plain = crate::sniff::decompress_to_temp(path, &ext)?;
            let log = crate::mcap::read_mcap_poses(&plain, options);
            let _ = std::fs::remove_file(&plain);
            let mut log = log?;
            log.source = format!("{} ({}-compressed)", log.source, &ext[5..]);
            vec![log]
        }
        "db3" => vec![crate::mcap::read_db3_poses(path, options)?],
        "csv" => {
            let header = first_line(path)?;
            if header.contains("pose_Tx") {
                openface::read_openface(path, options)?
            } else if header.contains("timestamp_ns") {
                pose_table::read_pose_csv(path, options)?
            } else {
                return Err(Error::Unsupported {
                    path: path.to_path_buf(),
                    reason: format!(
                        "a CSV that is neither OpenFace output (no `pose_Tx` column) nor a pose table (header `{POSE_CSV_HEADER}`)"
                    ),
                });
            }
        }
        "jsonl" | "ndjson" => pose_table::read_pose_jsonl(path, options)?,
        _ => {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                reason: format!("unknown pose file extension `.{ext}` (expected .mcap, .db3, .csv, .jsonl)"),
            });
        }
    })
}

/// A rosbag2 bag folder: its split MCAP files read in recording order as one log.
fn read_bag_folder(dir: &Path, options: &PoseOptions) -> Result<PoseLog> {
    let files = crate::sniff::bag_files(dir)?;
    let read = |file: &Path| match crate::sniff::format_of(file)?.as_str() {
        "db3" => crate::mcap::read_db3_poses(file, options),
        _ => crate::mcap::read_mcap_poses(file, options),
    };
    let mut log = read(&files[0])?;
    for file in &files[1..] {
        let next = read(file)?;
        log.poses.extend(next.poses);
        log.report.merge(next.report);
    }
    log.poses.sort_by_key(|p| p.timestamp_ns);
    if files.len() > 1 {
        log.source = format!("{} ({} split files of a rosbag2 bag)", log.source, files.len());
    }
    Ok(log)
}

/// Adds `offset_ns` to every frame's time; a time that would fall before 0 or beyond u64 is an
/// error naming the frame.
fn shift_times(mut logs: Vec<PoseLog>, offset_ns: i64, path: &Path) -> Result<Vec<PoseLog>> {
    if offset_ns == 0 {
        return Ok(logs);
    }
    for log in &mut logs {
        for p in &mut log.poses {
            p.timestamp_ns = p.timestamp_ns.checked_add_signed(offset_ns).ok_or_else(|| Error::Unsupported {
                path: path.to_path_buf(),
                reason: format!(
                    "a time offset of {:.9} s moves the frame at {:.9} s outside the clock's range (0 to 584 years)",
                    offset_ns as f64 * 1e-9,
                    p.timestamp_ns as f64 * 1e-9
                ),
            })?;
        }
    }
    Ok(logs)
}

fn first_line(path: &Path) -> Result<String> {
    use std::io::BufRead;
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut line = String::new();
    std::io::BufReader::new(file).read_line(&mut line).map_err(|e| Error::read(path, e))?;
    Ok(line)
}
