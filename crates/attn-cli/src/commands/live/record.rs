//! `attn live --out DIR`: the files of `attn run`, written as the frames are answered and made
//! whole when the stream ends or Ctrl-C stops it.
//!
//! While the stream runs, DIR holds `track.csv.partial` (a row a frame, flushed) and
//! `viz.mcap.partial` (the channels of viz.mcap, as the frames come). At the end, the set
//! (`track.csv`, `visits.csv`, `summary.json`, `attention_map.ply`, `viz.mcap`, `model.json`
//! with a model, and the pictures) is made whole: the two streamed files renamed in place, the
//! rest staged and renamed, `manifest.json` last, as `attn run` writes a set
//! ([`attn_io::pipeline::write_set`]).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use attn_core::{AttentionLedger, AttentionMap, FrameStatus, GaussianMixture, HeadPose, LiveFrame, TrackFrame};
use attn_io::pipeline::{Inputs, MeanView, RunFacts};
use attn_io::write::{FrameCounts, LiveViz, TrackCsvStream, TrackRow};

/// viz.mcap keeps the map at 1, 2, 4, 8 … s into the stream (and at its end): the map's growth
/// in a file whose size grows with the log of the stream's length (a map is 20 bytes a point).
const FIRST_MAP_NS: u64 = 1_000_000_000;

/// viz.mcap as the frames come: the channels of [`LiveViz`] recorded by foxglove's MCAP writer.
struct VizFile {
    viz: LiveViz,
    writer: foxglove::McapWriterHandle<BufWriter<File>>,
    partial: PathBuf,
    /// When the next map is due, ns into the stream.
    next_map_ns: u64,
}

/// The files of `attn live --out`, as the frames are answered.
pub(super) struct Record {
    dir: PathBuf,
    track: TrackCsvStream,
    /// The STAM ledger over the names but `none` (visits.csv, summary.json).
    ledger: AttentionLedger,
    /// How many names the ledger has (all but `none`).
    tracked: usize,
    frames: FrameCounts,
    view: MeanView,
    viz: Option<VizFile>,
    first_ns: Option<u64>,
    last_ns: Option<u64>,
}

/// What summary.json says of the run's inputs and how it ran.
pub(super) struct RunInputs<'a> {
    pub read_s: f64,
    pub poses_file: &'a Path,
    /// summary.json's `poses.source` and the head axes the poses were read in.
    pub source: String,
    pub head_axes: attn_core::HeadAxes,
    pub scene_file: &'a Path,
    /// The scene's points, in file order.
    pub points: &'a [[f32; 3]],
    /// How many of them are finite (the indexed cloud's).
    pub finite_points: usize,
    pub fov: &'a attn_core::FovParams,
    pub config: attn_io::write::RunConfig,
    pub report: &'a attn_io::Report,
    pub head_eye: Option<attn_core::HeadEyeModel>,
    pub map_sight: attn_core::MapSight,
    /// The model tracked at the end: given, or learned (model.json, summary.json).
    pub model: Option<GaussianMixture>,
    /// A learned model's refits.
    pub refits: Vec<attn_core::protocol::RefitRecord>,
    pub tracking_s: f64,
    pub pictures: bool,
}

impl Record {
    /// Starts the files in `dir` for the output `names` (`none` last); viz.mcap's channels
    /// show `targets`, or the components of `model`.
    pub(super) fn create(
        dir: &Path,
        names: &[String],
        targets: &[attn_core::NamedTarget],
        model: Option<&GaussianMixture>,
        fov: &attn_core::FovParams,
        cloud: &attn_core::PointCloud,
        viz: bool,
    ) -> Result<Record> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        // the previous set's manifest goes first: until the end the folder is not whole
        let _ = std::fs::remove_file(dir.join(attn_io::manifest::MANIFEST));
        let track = TrackCsvStream::create(dir, names)?;
        let viz = if viz {
            let partial = dir.join("viz.mcap.partial");
            let _ = std::fs::remove_file(&partial);
            let live_viz = LiveViz::new(names, targets, model, fov, cloud)?;
            let writer = live_viz
                .context()
                .mcap_writer()
                .create_new_buffered_file(&partial)
                .with_context(|| format!("cannot create {}", partial.display()))?;
            Some(VizFile { viz: live_viz, writer, partial, next_map_ns: FIRST_MAP_NS })
        } else {
            None
        };
        let targets_only = names[..names.len() - 1].to_vec();
        Ok(Record {
            dir: dir.to_path_buf(),
            track,
            tracked: targets_only.len(),
            ledger: AttentionLedger::new(targets_only),
            frames: FrameCounts::default(),
            view: MeanView::default(),
            viz,
            first_ns: None,
            last_ns: None,
        })
    }

    /// A pose as it arrives (viz.mcap's head, and the mean view).
    pub(super) fn pose(&mut self, pose: &HeadPose) {
        self.view.add(pose);
        if let Some(v) = &self.viz {
            v.viz.pose(pose);
        }
    }

    /// An answered frame and its row; `map` is the map of the frames answered so far, for
    /// viz.mcap's maps.
    pub(super) fn frame(&mut self, f: &LiveFrame<'_>, row: &TrackRow, map: &super::GrowingMap) -> Result<()> {
        // a learned model's components named when the window closes, or by a refit: the
        // ledger and track.csv take the new names (added before `none`)
        if f.names.len() - 1 > self.tracked {
            for name in &f.names[self.tracked..f.names.len() - 1] {
                self.ledger.add_name(name.clone());
            }
            self.tracked = f.names.len() - 1;
            self.track.widen(f.names);
        }
        self.track.row(row)?;
        let tracked = self.tracked;
        // the ledger's target: a name but `none`, on a frame with evidence (as the batch run's)
        let target = f.target.filter(|&k| k < tracked && f.status == FrameStatus::Ok);
        let frame = TrackFrame {
            timestamp_ns: f.timestamp_ns,
            status: f.status,
            target,
            confidence: f.confidence,
            points_in_view: 0,
            attention_mass: 0.0,
        };
        self.ledger.record(&frame, f.in_view);
        self.frames.total += 1;
        match f.status {
            FrameStatus::NoPose => self.frames.no_pose += 1,
            FrameStatus::EmptyView => self.frames.empty_view += 1,
            FrameStatus::Ok => {}
        }
        let first = *self.first_ns.get_or_insert(f.timestamp_ns);
        self.last_ns = Some(f.timestamp_ns);
        if let Some(v) = &mut self.viz {
            v.viz.frame(row, f.names);
            let into = f.timestamp_ns.saturating_sub(first);
            if into >= v.next_map_ns {
                // the map as grown so far (its thread trails the frames by up to two batches)
                v.viz.map(&map.current(), f.timestamp_ns, true)?;
                while v.next_map_ns <= into {
                    v.next_map_ns = v.next_map_ns.saturating_mul(2);
                }
            }
        }
        Ok(())
    }

    /// The end of the stream: the last map, and the whole set renamed into place with its
    /// manifest. Returns the files written.
    pub(super) fn finish(self, map: &AttentionMap, inputs: &RunInputs<'_>) -> Result<Vec<PathBuf>> {
        let Record { dir, track, ledger, mut frames, view, viz, last_ns, .. } = self;
        let model = inputs.model.as_ref();
        frames.with_pose = frames.total - frames.no_pose;
        let viz_partial = match viz {
            Some(VizFile { mut viz, writer, partial, .. }) => {
                if let Some(t) = last_ns {
                    viz.map(map, t, true)?;
                }
                // the map's thread has sent everything once it is gone
                drop(viz);
                let mut file = writer.close().with_context(|| format!("cannot finish {}", partial.display()))?;
                std::io::Write::flush(&mut file).with_context(|| format!("cannot finish {}", partial.display()))?;
                Some(partial)
            }
            None => None,
        };
        let ledger = ledger.summary();
        let values = map.values();
        let log = attn_io::poses::PoseLog {
            poses: Vec::new(),
            head_axes: inputs.head_axes,
            source: inputs.source.clone(),
            frame_id: None,
            face_id: None,
            person: None,
            report: attn_io::Report::default(),
        };
        let run_inputs = Inputs {
            read_s: inputs.read_s,
            poses_file: inputs.poses_file,
            log: &log,
            scene_file: inputs.scene_file,
            points: inputs.points,
            finite_points: inputs.finite_points,
            fov: inputs.fov,
            config: inputs.config.clone(),
            report: inputs.report,
        };
        let facts = RunFacts {
            frames,
            model,
            ledger: &ledger,
            slices: Vec::new(),
            refits: inputs.refits.clone(),
            head_eye: inputs.head_eye,
            map_sight: inputs.map_sight,
            view: view.view(),
            times: attn_core::protocol::PhaseTimes { tracking_s: inputs.tracking_s, ..Default::default() },
        };
        let summary = attn_io::pipeline::summary_of(&run_inputs, &facts);
        // the streamed files are renamed in place (a failure below loses neither), the rest is
        // staged and renamed, and the manifest is written last, as write_set does (the previous
        // manifest went when the stream started)
        let mut files = vec![track.finish()?];
        if let Some(partial) = &viz_partial {
            let p = dir.join("viz.mcap");
            std::fs::rename(partial, &p)
                .with_context(|| format!("cannot rename {} to {}", partial.display(), p.display()))?;
            files.push(p);
        }
        let track_path = files[0].clone();
        files.extend(attn_io::pipeline::write_staged(&dir, |staging| {
            let mut written = Vec::new();
            let p = staging.join("visits.csv");
            attn_io::write::write_visits_csv(&p, &ledger.visits)?;
            written.push(p);
            if let Some(m) = model {
                let p = staging.join("model.json");
                attn_io::write::write_json(&p, m)?;
                written.push(p);
            }
            let p = staging.join("summary.json");
            attn_io::write::write_json(&p, &summary)?;
            written.push(p);
            let p = staging.join("attention_map.ply");
            attn_io::cloud::write_ply_with_attention(&p, inputs.points, &values)?;
            written.push(p);
            if inputs.pictures {
                let track = attn_io::write::read_track(&track_path)?;
                let pictures = attn_io::render::Pictures {
                    points: inputs.points,
                    attention: &values,
                    model,
                    track: &track,
                    targets: &ledger.targets,
                    none_s: ledger.none_s,
                    view: summary.view,
                    labels: None,
                };
                written.extend(attn_io::render::render(staging, &pictures)?);
            }
            Ok(written)
        })?);
        files.push(attn_io::manifest::write(&dir, &files)?);
        Ok(files)
    }
}
