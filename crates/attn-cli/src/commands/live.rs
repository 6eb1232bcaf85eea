//! `attn live`: poses in line by line, one JSON line out per frame, as the frames complete
//! ([`attn_core::LiveTracker`]).

use std::io::{BufRead, BufReader, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use attn_core::HeadPose;
use attn_core::pipeline::RunOptions;
use attn_core::{FrameStatus, LiveFrame, LiveTracker};
use attn_io::Report;
use attn_io::poses::PoseLineParser;

use crate::cli::LiveArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

/// Set while a live stream runs: Ctrl-C then asks the stream to finish (answer the frames still
/// waiting and stop) instead of exiting at once.
pub static STREAMING: AtomicBool = AtomicBool::new(false);
/// Set by Ctrl-C during a live stream.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// How often a followed file is looked at again when it has nothing new.
const POLL: Duration = Duration::from_millis(20);

/// With --serve: the messages a viewer may fall behind by before it loses the oldest.
const SERVE_BACKLOG: usize = 8192;
/// With --serve: how long the server stays up after the stream ends, so that connected viewers
/// receive the last frames and the final map.
const SERVE_LINGER: Duration = Duration::from_secs(1);

/// `--serve`: the Foxglove WebSocket server, the channels of viz.mcap, and the map they show.
struct Serve {
    viz: attn_io::write::LiveViz,
    map: attn_core::AttentionMap,
    server: foxglove::WebSocketServerHandle,
    /// Where it serves: `ws://host:port`, the port the one bound.
    url: String,
    /// Poses not yet added to the map: it grows a batch at a time (one pass over the leaves for
    /// many frames), when a batch is full or the map is to be sent.
    pending: Vec<HeadPose>,
    /// How often the map is sent, wall-clock (it is the largest message: 20 bytes a point).
    map_period: Duration,
    map_sent: Option<Instant>,
}

impl Serve {
    /// Starts the server at `addr` (`host:port`).
    fn start(
        addr: &str,
        map_period: Duration,
        live: &LiveTracker,
        targets: &[attn_core::NamedTarget],
        model: Option<&attn_core::GaussianMixture>,
        pipeline: &attn_core::Pipeline,
        cloud: &std::sync::Arc<attn_core::PointCloud>,
    ) -> Result<Self> {
        let (host, port) = addr
            .rsplit_once(':')
            .and_then(|(host, port)| Some((host.trim_matches(['[', ']']), port.parse::<u16>().ok()?)))
            .with_context(|| {
                format!("--serve {addr}: give host:port, for example 127.0.0.1:8765 (port 0 picks one)")
            })?;
        let viz = attn_io::write::LiveViz::new(live.names(), targets, model, &pipeline.fov, cloud)?;
        let map = attn_core::AttentionMap::new(cloud.clone(), pipeline.fov.check()?, pipeline.protocol.map)?;
        let server = foxglove::WebSocketServer::new()
            .name("attn live")
            .bind(host, port)
            .context(viz.context())
            .message_backlog_size(SERVE_BACKLOG)
            .start_blocking()
            .with_context(|| format!("--serve {addr}: cannot start the Foxglove WebSocket server"))?;
        let url = format!("ws://{host}:{}", server.port());
        Ok(Serve {
            viz,
            map,
            server,
            url,
            pending: Vec::with_capacity(attn_core::attention::BATCH_FRAMES),
            map_period,
            map_sent: None,
        })
    }

    /// A pose that the tracker took: the head now, the map grown by it, and sent once a period.
    fn pose(&mut self, pose: &HeadPose) -> Result<()> {
        self.viz.pose(pose);
        self.pending.push(*pose);
        let due = self.map_sent.is_none_or(|t| t.elapsed() >= self.map_period);
        if due || self.pending.len() == attn_core::attention::BATCH_FRAMES {
            self.grow_map()?;
        }
        if due {
            // tried once a period: skipped when nothing listens or the last is still being sent
            self.viz.map(&self.map, pose.timestamp_ns, false)?;
            self.map_sent = Some(Instant::now());
        }
        Ok(())
    }

    /// Adds the pending poses to the map.
    fn grow_map(&mut self) -> Result<()> {
        self.map.update_many(&self.pending)?;
        self.pending.clear();
        Ok(())
    }

    /// The end of the stream: the final map, a moment for the viewers to receive it, and the
    /// server stopped.
    fn finish(mut self, ctx: &Ctx) -> Result<()> {
        self.grow_map()?;
        if let Some(t) = self.map.last_timestamp_ns() {
            self.viz.map(&self.map, t, true)?;
        }
        self.viz.finish();
        if self.server.client_count() > 0 {
            std::thread::sleep(SERVE_LINGER);
        }
        self.server.stop().wait_blocking();
        ctx.note("live: the Foxglove server stopped");
        Ok(())
    }
}

/// The lines of a stream: standard input or a file, followed as it grows.
struct Lines {
    reader: BufReader<Box<dyn Read>>,
    follow: bool,
    idle_exit: Option<Duration>,
    /// A line read so far (a followed file's last line may be partly written).
    partial: Vec<u8>,
}

impl Lines {
    /// The next whole line, without its line break, and when it was read; `None` at the end
    /// (the end of the input, or with --follow Ctrl-C or --idle-exit).
    fn next(&mut self) -> Result<Option<(String, Instant)>> {
        let mut idle_since = Instant::now();
        loop {
            if STOP.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let n = self.reader.read_until(b'\n', &mut self.partial).context("reading the poses")?;
            if self.partial.ends_with(b"\n") {
                let line = String::from_utf8_lossy(&self.partial).trim_end_matches(['\n', '\r']).to_owned();
                self.partial.clear();
                return Ok(Some((line, Instant::now())));
            }
            // the end of what is there so far
            if !self.follow {
                if self.partial.is_empty() {
                    return Ok(None);
                }
                // the input's last line, without a line break
                let line = String::from_utf8_lossy(&self.partial).into_owned();
                self.partial.clear();
                return Ok(Some((line, Instant::now())));
            }
            if n > 0 {
                idle_since = Instant::now();
            }
            if self.idle_exit.is_some_and(|d| idle_since.elapsed() >= d) {
                return Ok(None);
            }
            std::thread::sleep(POLL);
        }
    }
}

/// Where the poses come from: lines of a pose table, or a log replayed at its recorded rate.
enum Source {
    Lines { lines: Lines, parser: Box<PoseLineParser> },
    Replay { poses: std::vec::IntoIter<HeadPose>, start: Instant, first_ns: Option<u64>, speed: f64, report: Report },
}

impl Source {
    /// The next pose and when it was read (a replayed pose: when it was due); `None` at the end.
    fn next(&mut self, path: &std::path::Path) -> Result<Option<(HeadPose, Instant)>> {
        match self {
            Source::Lines { lines, parser } => {
                while let Some((text, read_at)) = lines.next()? {
                    match parser.parse(&text) {
                        Ok(Some(pose)) => return Ok(Some((pose, read_at))),
                        Ok(None) => {}
                        Err(message) => bail!("{}: {message}", path.display()),
                    }
                }
                Ok(None)
            }
            Source::Replay { poses, start, first_ns, speed, .. } => {
                if STOP.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                let Some(pose) = poses.next() else { return Ok(None) };
                let first = *first_ns.get_or_insert(pose.timestamp_ns);
                if *speed > 0.0 {
                    let due = Duration::from_secs_f64(pose.timestamp_ns.saturating_sub(first) as f64 * 1e-9 / *speed);
                    if let Some(wait) = due.checked_sub(start.elapsed()) {
                        std::thread::sleep(wait);
                    }
                }
                Ok(Some((pose, Instant::now())))
            }
        }
    }

    /// What was skipped or noted reading the poses, and a last line never finished.
    fn report(self) -> (Report, Vec<u8>) {
        match self {
            Source::Lines { lines, parser } => (parser.report, lines.partial),
            Source::Replay { report, .. } => (report, Vec::new()),
        }
    }
}

/// Latencies counted in bins of a microsecond up to 100 ms (the last bin holds the rest): the
/// quantiles of a stream of any length in a fixed 400 kB.
struct Latencies {
    bins: Vec<u32>,
    count: u64,
}

impl Latencies {
    const BINS: usize = 100_000;

    fn new() -> Self {
        Latencies { bins: vec![0; Self::BINS + 1], count: 0 }
    }

    fn add(&mut self, ms: f64) {
        let bin = ((ms * 1e3).max(0.0) as usize).min(Self::BINS);
        self.bins[bin] = self.bins[bin].saturating_add(1);
        self.count += 1;
    }

    /// The `q` quantile, ms (to the microsecond; "≥ 100 ms" as 100).
    fn quantile(&self, q: f64) -> f64 {
        let rank = (q * self.count as f64).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (bin, &n) in self.bins.iter().enumerate() {
            seen += u64::from(n);
            if seen >= rank {
                return (bin as f64 + 1.0) * 1e-3;
            }
        }
        0.0
    }
}

/// Where the answers go: standard output, a JSON line per frame, flushed.
struct Output<W: Write> {
    out: W,
    names: Vec<String>,
    first_ns: Option<u64>,
    /// When the line that completed the answers being written was read.
    read_at: Instant,
    /// Latencies of the frames answered past the training window (those of the window wait
    /// for it to close).
    latencies: Latencies,
    window_ns: u64,
    answered: u64,
    /// With --out: track.csv, a row at a time.
    csv: Option<attn_io::write::TrackCsvStream>,
    /// With --serve: the Foxglove server.
    serve: Option<Serve>,
    /// The reader of the output has gone (a broken pipe): stop.
    closed: bool,
    error: Option<std::io::Error>,
}

impl<W: Write> Output<W> {
    fn write(&mut self, f: &LiveFrame<'_>) {
        if self.closed {
            return;
        }
        let first = *self.first_ns.get_or_insert(f.timestamp_ns);
        // the row of track.csv and track.jsonl: no target on a frame without evidence
        let row = attn_io::write::TrackRow {
            timestamp_ns: f.timestamp_ns,
            target: f
                .target
                .filter(|_| f.status == FrameStatus::Ok)
                .map_or_else(String::new, |k| self.names[k].clone()),
            confidence: f.confidence,
            state: f.status.name().to_owned(),
            posterior: f.posterior.to_vec(),
        };
        let mut line = attn_io::write::track_json(&self.names, &row, first);
        let latency_ms = self.read_at.elapsed().as_secs_f64() * 1e3;
        line["latency_ms"] = serde_json::json!(latency_ms);
        if let Some(csv) = &mut self.csv
            && let Err(e) = csv.row(&row)
        {
            self.closed = true;
            self.error = Some(std::io::Error::other(e.to_string()));
            return;
        }
        if let Err(e) = writeln!(self.out, "{line}").and_then(|()| self.out.flush()) {
            self.closed = true;
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                self.error = Some(e);
            }
            return;
        }
        self.answered += 1;
        if f.timestamp_ns >= first.saturating_add(self.window_ns) {
            self.latencies.add(latency_ms);
        }
        // the viewers after the answer: a viewer never delays it
        if let Some(serve) = &self.serve {
            serve.viz.frame(&row);
        }
    }
}

pub fn run(ctx: &Ctx, args: LiveArgs) -> Result<Outcome> {
    if args.follow && args.poses.as_os_str() == "-" {
        bail!("--follow reads a file that grows; standard input (`-`) is read to its end anyway");
    }
    if let Some(dir) = &args.out {
        attn_io::pipeline::check_writable(dir)?;
    }
    let targets = match &args.targets {
        Some(path) => attn_io::targets::read_targets(path)?.targets,
        None => Vec::new(),
    };
    let model = args.model.as_deref().map(attn_io::pipeline::read_model).transpose()?;
    let (_, index) = attn_io::pipeline::read_scene(&args.scene, args.points_per_m2, &mut ())?;
    let mut options = RunOptions { train_seconds: args.train_seconds, refit_every: 0.0, ..RunOptions::default() };
    args.fov.apply(&mut options);
    args.track.apply(&mut options);
    let pipeline = options.build(index.bounds())?;
    let fov = pipeline.fov.check()?;
    let points = index.len();
    let cloud = index.clone();
    let mut live = match &model {
        Some(model) => LiveTracker::with_model(index, fov, model, &targets, &pipeline.protocol)?,
        None => LiveTracker::named(index, fov, &targets, &pipeline.protocol)?,
    };
    let camera_pose = match &args.camera_pose {
        Some(text) => Some(attn_io::targets::parse_camera_pose(text).context("reading --camera-pose")?),
        None => None,
    };
    let pose_options = attn_io::poses::PoseOptions {
        topic: args.topic.clone(),
        head_axes: args.head_axes.map(Into::into),
        camera_pose,
        min_confidence: args.min_confidence,
        face_id: args.face_id,
        ..Default::default()
    };
    let mut source = if args.replay {
        let mut logs = attn_io::poses::read_poses(&args.poses, &pose_options)?;
        if logs.len() > 1 {
            bail!(
                "{} holds {} people: attn live follows one (attn meeting reads several)",
                args.poses.display(),
                logs.len()
            );
        }
        let log = logs.remove(0);
        ctx.note(format!("live: replaying {} at {}× its recorded rate", log.source, args.speed));
        Source::Replay {
            poses: log.poses.into_iter(),
            start: Instant::now(),
            first_ns: None,
            speed: args.speed,
            report: log.report,
        }
    } else {
        let reader: Box<dyn Read> = if args.poses.as_os_str() == "-" {
            Box::new(std::io::stdin())
        } else {
            Box::new(std::fs::File::open(&args.poses).with_context(|| format!("cannot open {}", args.poses.display()))?)
        };
        let lines = Lines {
            reader: BufReader::new(reader),
            follow: args.follow,
            idle_exit: args.idle_exit.map(Duration::from_secs_f64),
            partial: Vec::new(),
        };
        Source::Lines { lines, parser: Box::new(PoseLineParser::new(pose_options)) }
    };
    let calibrating = live.calibrates();
    let window = if calibrating {
        format!("; the first {} s answered together when the head–eye calibration's window closes", args.train_seconds)
    } else {
        String::new()
    };
    let tracking = match &model {
        Some(m) => format!("a model of {} components, {} targets", m.k(), targets.len()),
        None => format!("{} targets", targets.len()),
    };
    ctx.note(format!(
        "live: {tracking}, {points} scene points; each frame answered {:.2} s after it (eye lead and head-turn rule){window}",
        live.lag_ns() as f64 * 1e-9,
    ));
    let mut out = Output {
        out: std::io::stdout().lock(),
        names: live.names().to_vec(),
        first_ns: None,
        read_at: Instant::now(),
        latencies: Latencies::new(),
        window_ns: if calibrating { (args.train_seconds * 1e9) as u64 } else { 0 },
        answered: 0,
        csv: match &args.out {
            Some(dir) => {
                std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
                Some(attn_io::write::TrackCsvStream::create(dir, live.names())?)
            }
            None => None,
        },
        serve: None,
        closed: false,
        error: None,
    };
    if let Some(addr) = &args.serve {
        let serve = Serve::start(
            addr,
            Duration::from_secs_f64(args.serve_map_every),
            &live,
            &targets,
            model.as_ref(),
            &pipeline,
            &cloud,
        )?;
        ctx.note(format!(
            "live: serving Foxglove at {} (in Foxglove: Open connection → Foxglove WebSocket)",
            serve.url
        ));
        out.serve = Some(serve);
    }
    let (mut frames, mut out_of_order) = (0u64, 0u64);
    STOP.store(false, Ordering::Relaxed);
    STREAMING.store(true, Ordering::Relaxed);
    let streamed = (|| -> Result<()> {
        while let Some((pose, read_at)) = source.next(&args.poses)? {
            frames += 1;
            out.read_at = read_at;
            match live.push(pose, &mut |f| out.write(f)) {
                Ok(()) => {
                    if let Some(serve) = &mut out.serve {
                        serve.pose(&pose)?;
                    }
                }
                Err(attn_core::Error::InvalidParameter { name: "timestamp_ns", .. }) => out_of_order += 1,
                Err(e) => return Err(e.into()),
            }
            if out.closed {
                return Ok(());
            }
        }
        // the end of the stream (or Ctrl-C): the frames still waiting are answered
        out.read_at = Instant::now();
        live.finish(&mut |f| out.write(f))?;
        Ok(())
    })();
    STREAMING.store(false, Ordering::Relaxed);
    if let Some(serve) = out.serve.take() {
        serve.finish(ctx)?;
    }
    streamed?;
    if let Some(e) = out.error.take() {
        return Err(anyhow::Error::new(e).context("writing the answers"));
    }
    if let (Some(csv), Some(dir)) = (out.csv.take(), &args.out) {
        let track = csv.finish()?;
        attn_io::manifest::write(dir, &[track])?;
        ctx.note(format!("live: wrote track.csv and manifest.json in {}", dir.display()));
    }
    let (mut report, partial) = source.report();
    if !partial.is_empty() {
        let torn = String::from_utf8_lossy(&partial).into_owned();
        report.skip("lines never finished (the last, when the stream stopped)", || format!("`{torn}`"));
    }
    if out_of_order > 0 {
        report.skip_many("frames older than the frame before", out_of_order, || {
            "a frame's timestamp_ns was below the one before it".to_owned()
        });
    }
    let latencies = &out.latencies;
    let head_eye = live.head_eye().map_or_else(String::new, |m| {
        format!(
            "; head–eye model: yaw share {:.2}, pitch share {:.2}, eyes {:+.1}° in pitch",
            m.gain_yaw, m.gain_pitch, m.pitch_offset_deg
        )
    });
    ctx.note(format!(
        "live: {frames} frames read, {} answered{head_eye}; from the line that completes a frame to its answer, past \
         the training window ({} frames): p50 {:.3} ms, p99 {:.3} ms",
        out.answered,
        latencies.count,
        latencies.quantile(0.5),
        latencies.quantile(0.99),
    ));
    let lost = report.lost_data();
    if lost || !report.notes.is_empty() {
        ctx.note(format!("live: {report}"));
    }
    Ok(Outcome::from_loss(lost))
}
