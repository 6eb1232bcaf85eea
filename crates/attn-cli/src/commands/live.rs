//! `attn live`: poses in line by line, one JSON line out per frame, as the frames complete
//! ([`attn_core::LiveTracker`]).

use std::io::{BufRead, BufReader, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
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

mod record;

/// Set while a live stream runs: Ctrl-C then asks the stream to finish (answer the frames still
/// waiting and stop) instead of exiting at once.
pub static STREAMING: AtomicBool = AtomicBool::new(false);
/// Set by Ctrl-C during a live stream.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// How often a followed file is looked at again when it has nothing new (and how often a
/// stream waiting for a line looks for Ctrl-C).
const POLL: Duration = Duration::from_millis(20);
/// Lines read ahead of the tracker from standard input or a file not followed.
const INPUT_QUEUE: usize = 4096;

/// With --serve: the messages a viewer may fall behind by before it loses the oldest.
const SERVE_BACKLOG: usize = 8192;
/// With --serve: how long the server stays up after the stream ends, so that connected viewers
/// receive the last frames and the final map.
const SERVE_LINGER: Duration = Duration::from_secs(1);

/// The attention map of the frames answered (grown by the poses they were tracked from, as the
/// batch run's), for --serve and --out. It grows on a thread of its own, a batch of
/// [`BATCH_FRAMES`](attn_core::attention::BATCH_FRAMES) frames at a time (one pass over the
/// leaves for the batch), so that the frame path only hands over poses: a batch over a large
/// scene takes about a frame period.
struct GrowingMap {
    map: Arc<Mutex<attn_core::AttentionMap>>,
    /// The poses to the map's thread, in batches it hands back (no allocation per batch); at
    /// most [`MAP_QUEUE`] full batches wait.
    to_map: Option<attn_core::protocol::BatchSender<HeadPose>>,
    thread: Option<std::thread::JoinHandle<attn_core::Result<()>>>,
}

/// The full batches waiting for the map's thread, at most (1,024 frames): input piped faster
/// than the map grows waits for it rather than queueing without bound.
const MAP_QUEUE: usize = 32;

impl GrowingMap {
    fn new(cloud: Arc<attn_core::PointCloud>, pipeline: &attn_core::Pipeline) -> Result<Self> {
        let params =
            attn_core::MapParams { accumulation: attn_core::Accumulation::Cumulative, ..pipeline.protocol.map };
        let map = Arc::new(Mutex::new(attn_core::AttentionMap::new(cloud, pipeline.fov.check()?, params)?));
        let (to_map, batches) =
            attn_core::protocol::batch_channel::<HeadPose>(attn_core::attention::BATCH_FRAMES, MAP_QUEUE);
        let grown = map.clone();
        let thread = std::thread::Builder::new()
            .name("attn-live-map".into())
            .spawn(move || {
                while let Some(batch) = batches.recv() {
                    grown.lock().unwrap_or_else(std::sync::PoisonError::into_inner).update_many(&batch)?;
                }
                Ok(())
            })
            .context("cannot start the thread that grows the map")?;
        Ok(GrowingMap { map, to_map: Some(to_map), thread: Some(thread) })
    }

    /// A frame's pose: a full batch goes to the map's thread.
    fn push(&mut self, pose: HeadPose) -> Result<()> {
        if self.to_map.as_mut().is_some_and(|tx| tx.push(pose).is_ok()) {
            return Ok(());
        }
        // the thread has stopped: its error, when it is joined
        drop(self.finish()?);
        bail!("the thread that grows the map stopped")
    }

    /// The map as grown so far (behind the frames pushed by the batches queued and in hand), or
    /// `None` while the map's thread is adding a batch; a viewer takes the next.
    fn try_current(&self) -> Option<std::sync::MutexGuard<'_, attn_core::AttentionMap>> {
        self.map.try_lock().ok()
    }

    /// The map as grown so far, waiting for a batch being added.
    fn current(&self) -> std::sync::MutexGuard<'_, attn_core::AttentionMap> {
        self.map.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The map of every frame pushed: the last batch added, and the thread stopped.
    fn finish(&mut self) -> Result<std::sync::MutexGuard<'_, attn_core::AttentionMap>> {
        if let Some(thread) = self.thread.take() {
            if let Some(tx) = &mut self.to_map {
                let _ = tx.flush();
            }
            self.to_map = None;
            match thread.join() {
                Ok(grown) => grown?,
                Err(_) => bail!("the thread that grows the map stopped"),
            }
        }
        Ok(self.current())
    }
}

/// `--serve`: the Foxglove WebSocket server and the channels of viz.mcap.
struct Serve {
    viz: attn_io::write::LiveViz,
    server: foxglove::WebSocketServerHandle,
    /// Where it serves: `ws://host:port`, the port the one bound.
    url: String,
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
        let server = foxglove::WebSocketServer::new()
            .name("attn live")
            .bind(host, port)
            .context(viz.context())
            .message_backlog_size(SERVE_BACKLOG)
            .start_blocking()
            .with_context(|| format!("--serve {addr}: cannot start the Foxglove WebSocket server"))?;
        let url = format!("ws://{host}:{}", server.port());
        Ok(Serve { viz, server, url, map_period, map_sent: None })
    }

    /// A pose that the tracker took: the head now, and once a period the map of the frames
    /// answered.
    fn pose(&mut self, pose: &HeadPose, map: &mut GrowingMap) -> Result<()> {
        self.viz.pose(pose);
        if self.map_sent.is_none_or(|t| t.elapsed() >= self.map_period) {
            // tried once a period: skipped when nothing listens or the last is still being sent
            if let Some(map) = map.try_current() {
                self.viz.map(&map, pose.timestamp_ns, false)?;
            }
            self.map_sent = Some(Instant::now());
        }
        Ok(())
    }

    /// The end of the stream: the final map, a moment for the viewers to receive it, and the
    /// server stopped.
    fn finish(mut self, map: &attn_core::AttentionMap, ctx: &Ctx) -> Result<()> {
        if let Some(t) = map.last_timestamp_ns() {
            self.viz.map(map, t, true)?;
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
    input: Input,
    idle_exit: Option<Duration>,
    /// A line read so far (a followed file's last line may be partly written).
    partial: Vec<u8>,
}

/// How [`Lines`] reads.
enum Input {
    /// A file another program is still writing, read again every [`POLL`] when it has nothing
    /// new (`--follow`).
    Follow(BufReader<Box<dyn Read + Send>>),
    /// Standard input or a file read to its end, on a thread of its own: a read that waits for
    /// a line does not keep Ctrl-C from ending the stream. Each line comes with when it was read.
    Thread(mpsc::Receiver<std::io::Result<(Vec<u8>, Instant)>>),
}

impl Input {
    /// Reads `reader` to its end on a thread of its own, a line at a time, into a queue of
    /// [`INPUT_QUEUE`] lines.
    fn thread(reader: Box<dyn Read + Send>) -> Result<Input> {
        let (tx, rx) = mpsc::sync_channel(INPUT_QUEUE);
        std::thread::Builder::new()
            .name("attn-live-input".into())
            .spawn(move || {
                let mut reader = BufReader::new(reader);
                loop {
                    let mut line = Vec::new();
                    let sent = match reader.read_until(b'\n', &mut line) {
                        Ok(0) => return,
                        Ok(_) => tx.send(Ok((line, Instant::now()))),
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => tx.send(Err(e)),
                    };
                    if sent.is_err() {
                        return;
                    }
                }
            })
            .context("cannot start the thread that reads the poses")?;
        Ok(Input::Thread(rx))
    }
}

impl Lines {
    /// The next whole line, without its line break, and when it was read; `None` at the end
    /// (the end of the input, Ctrl-C, or with --follow --idle-exit). The input's last line may
    /// lack a line break; a followed file's may be still being written, and is kept in
    /// `partial`.
    fn next(&mut self) -> Result<Option<(String, Instant)>> {
        let line = |bytes: &[u8]| String::from_utf8_lossy(bytes).trim_end_matches(['\n', '\r']).to_owned();
        let mut idle_since = Instant::now();
        loop {
            if STOP.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let reader = match &mut self.input {
                Input::Thread(inbox) => match inbox.recv_timeout(POLL) {
                    Ok(Ok((bytes, read_at))) => return Ok(Some((line(&bytes), read_at))),
                    Ok(Err(e)) => return Err(anyhow::Error::new(e).context("reading the poses")),
                    Err(mpsc::RecvTimeoutError::Timeout) => continue,
                    Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(None),
                },
                Input::Follow(reader) => reader,
            };
            let n = reader.read_until(b'\n', &mut self.partial).context("reading the poses")?;
            if self.partial.ends_with(b"\n") {
                let text = line(&self.partial);
                self.partial.clear();
                return Ok(Some((text, Instant::now())));
            }
            // the end of what is there so far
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
    Lines {
        lines: Lines,
        parser: Box<PoseLineParser>,
    },
    Replay {
        poses: std::vec::IntoIter<HeadPose>,
        start: Instant,
        first_ns: Option<u64>,
        speed: f64,
        report: Report,
        read_as: (String, attn_core::HeadAxes),
    },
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
                if *speed == 0.0 {
                    return Ok(Some((pose, Instant::now())));
                }
                let due = Duration::from_secs_f64(pose.timestamp_ns.saturating_sub(first) as f64 * 1e-9 / *speed);
                match due.checked_sub(start.elapsed()) {
                    Some(wait) => {
                        std::thread::sleep(wait);
                        Ok(Some((pose, Instant::now())))
                    }
                    // late: the pose waited for the frames before it, and its latency counts
                    // from when it was due (as a line waits in a pipe)
                    None => Ok(Some((pose, *start + due))),
                }
            }
        }
    }

    /// What the poses were read as (summary.json's `poses.source`) and their head axes; `None`
    /// for a stream with no line.
    fn read_as(&self) -> Option<(String, attn_core::HeadAxes)> {
        match self {
            Source::Lines { parser, .. } => parser.read_as().map(|(kind, axes)| (kind.to_owned(), axes)),
            Source::Replay { read_as, .. } => Some(read_as.clone()),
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
    first_ns: Option<u64>,
    /// When the line that completed the answers being written was read.
    read_at: Instant,
    /// Latencies of the frames answered past the training window (those of the window wait
    /// for it to close).
    latencies: Latencies,
    window_ns: u64,
    /// When the training window's last frame was answered: its frames are answered together
    /// when it closes, and the frames due meanwhile wait for them.
    window_closed: Option<Instant>,
    /// The frames past the window that were due before its frames were all answered, and the
    /// longest wait among them, ms.
    held: (u64, f64),
    answered: u64,
    /// With --out: the files of `attn run`, as the frames come.
    record: Option<record::Record>,
    /// With --serve: the Foxglove server.
    serve: Option<Serve>,
    /// With --serve or --out: the map of the frames answered.
    map: Option<GrowingMap>,
    /// The reader of the output has gone (a broken pipe): stop.
    closed: bool,
    error: Option<anyhow::Error>,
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
            target: f.target.filter(|_| f.status == FrameStatus::Ok).map_or_else(String::new, |k| f.names[k].clone()),
            confidence: f.confidence,
            state: f.status.name().to_owned(),
            posterior: f.posterior.to_vec(),
        };
        let mut line = attn_io::write::track_json(f.names, &row, first);
        let latency_ms = self.read_at.elapsed().as_secs_f64() * 1e3;
        line["latency_ms"] = serde_json::json!(latency_ms);
        if let Err(e) = writeln!(self.out, "{line}").and_then(|()| self.out.flush()) {
            self.closed = true;
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                self.error = Some(anyhow::Error::new(e).context("writing the answers"));
            }
            return;
        }
        // the files after the answer: the answer goes out first
        let filed = (|| -> Result<()> {
            if let Some(map) = &mut self.map {
                map.push(f.map_pose)?;
                if let Some(record) = &mut self.record {
                    record.frame(f, &row, map)?;
                }
            }
            Ok(())
        })();
        if let Err(e) = filed {
            self.closed = true;
            self.error = Some(e.context("writing --out"));
            return;
        }
        self.answered += 1;
        if f.timestamp_ns < first.saturating_add(self.window_ns) {
            self.window_closed = Some(Instant::now());
        } else if self.window_closed.is_some_and(|closed| self.read_at < closed) {
            self.held = (self.held.0 + 1, self.held.1.max(latency_ms));
        } else {
            self.latencies.add(latency_ms);
        }
        // the viewers after the answer: a viewer never delays it
        if let Some(serve) = &self.serve {
            serve.viz.frame(&row, f.names);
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
    let reading = Instant::now();
    let (scene, index) = attn_io::pipeline::read_scene(&args.scene, args.points_per_m2, &mut ())?;
    let read_s = reading.elapsed().as_secs_f64();
    // without a model or targets there is nothing to track but what is learned
    let learn = args.learn || (model.is_none() && targets.is_empty());
    let refit_every = if learn { args.refit_every } else { 0.0 };
    let mut options = RunOptions { train_seconds: args.train_seconds, refit_every, ..RunOptions::default() };
    args.fov.apply(&mut options);
    args.gmm.apply(&mut options);
    args.track.apply(&mut options);
    let mut pipeline = options.build(index.bounds())?;
    // how it runs, as summary.json records it
    pipeline.protocol.start = match &model {
        Some(m) => attn_core::Start::Model { model: Box::new(m.clone()) },
        None if learn => attn_core::Start::Train,
        None => attn_core::Start::NamedTargets,
    };
    let fov = pipeline.fov.check()?;
    let points = index.len();
    let cloud = index.clone();
    let mut live = match &model {
        Some(model) => LiveTracker::with_model(index, fov, model, &targets, &pipeline.protocol)?,
        None if learn => LiveTracker::learning(index, fov, &targets, &pipeline.protocol)?,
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
            read_as: (log.source.clone(), log.head_axes),
            poses: log.poses.into_iter(),
            start: Instant::now(),
            first_ns: None,
            speed: args.speed,
            report: log.report,
        }
    } else {
        let reader: Box<dyn Read + Send> = if args.poses.as_os_str() == "-" {
            Box::new(std::io::stdin())
        } else {
            Box::new(std::fs::File::open(&args.poses).with_context(|| format!("cannot open {}", args.poses.display()))?)
        };
        let input = if args.follow { Input::Follow(BufReader::new(reader)) } else { Input::thread(reader)? };
        let lines = Lines { input, idle_exit: args.idle_exit.map(Duration::from_secs_f64), partial: Vec::new() };
        Source::Lines { lines, parser: Box::new(PoseLineParser::new(pose_options)) }
    };
    let calibrating = live.calibrates() || live.learns();
    let window = match (live.learns(), live.calibrates()) {
        (true, _) => {
            format!("; the first {} s answered together when the model is learned on them", args.train_seconds)
        }
        (false, true) => {
            format!(
                "; the first {} s answered together when the head–eye calibration's window closes",
                args.train_seconds
            )
        }
        (false, false) => String::new(),
    };
    let refits = match refit_every {
        0.0 => "fitted once".to_owned(),
        s => format!("refitted every {s} s in the background"),
    };
    let tracking = match &model {
        Some(m) => format!("a model of {} components, {} targets", m.k(), targets.len()),
        None if learn => format!("a model learned on the stream ({refits}), {} targets", targets.len()),
        None => format!("{} targets", targets.len()),
    };
    ctx.note(format!(
        "live: {tracking}, {points} scene points; each frame answered {:.2} s after it (eye lead and head-turn rule){window}",
        live.lag_ns() as f64 * 1e-9,
    ));
    let mut out = Output {
        out: std::io::stdout().lock(),
        first_ns: None,
        read_at: Instant::now(),
        latencies: Latencies::new(),
        window_ns: if calibrating { (args.train_seconds * 1e9) as u64 } else { 0 },
        window_closed: None,
        held: (0, 0.0),
        answered: 0,
        record: match &args.out {
            Some(dir) => Some(record::Record::create(
                dir,
                live.names(),
                &targets,
                model.as_ref(),
                &pipeline.fov,
                &cloud,
                !args.no_viz,
            )?),
            None => None,
        },
        map: if args.out.is_some() || args.serve.is_some() {
            Some(GrowingMap::new(cloud.clone(), &pipeline)?)
        } else {
            None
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
    let mut tracking = Duration::ZERO;
    STOP.store(false, Ordering::Relaxed);
    STREAMING.store(true, Ordering::Relaxed);
    let streamed = (|| -> Result<()> {
        while let Some((pose, read_at)) = source.next(&args.poses)? {
            frames += 1;
            out.read_at = read_at;
            let pushed = live.push(pose, &mut |f| out.write(f));
            tracking += read_at.elapsed();
            match pushed {
                Ok(()) => {
                    if let Some(record) = &mut out.record {
                        record.pose(&pose);
                    }
                    if let (Some(serve), Some(map)) = (&mut out.serve, &mut out.map) {
                        serve.pose(&pose, map)?;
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
        tracking += out.read_at.elapsed();
        Ok(())
    })();
    STREAMING.store(false, Ordering::Relaxed);
    let mut map = out.map.take();
    let map = map.as_mut().map(GrowingMap::finish).transpose()?;
    if let (Some(serve), Some(map)) = (out.serve.take(), &map) {
        serve.finish(map, ctx)?;
    }
    streamed?;
    if let Some(e) = out.error.take() {
        return Err(e);
    }
    let read_as = source.read_as();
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
    if let (Some(record), Some(map), Some(dir)) = (out.record.take(), map, &args.out) {
        let (source, head_axes) = read_as.unwrap_or_else(|| ("no lines".to_owned(), attn_core::HeadAxes::Optical));
        let inputs = record::RunInputs {
            read_s,
            poses_file: &args.poses,
            source,
            head_axes,
            scene_file: &args.scene,
            points: &scene.points,
            finite_points: points,
            fov: &pipeline.fov,
            config: attn_io::write::RunConfig::new(&options, &pipeline.fov, &pipeline.protocol),
            report: &report,
            head_eye: live.head_eye().copied(),
            map_sight: live.map_sight(),
            model: live.model().cloned(),
            refits: live.refits().to_vec(),
            tracking_s: tracking.as_secs_f64(),
            pictures: !args.no_pictures,
        };
        let files = record.finish(&map, &inputs)?;
        let names: Vec<String> =
            files.iter().filter_map(|f| f.file_name()).map(|f| f.to_string_lossy().into_owned()).collect();
        ctx.note(format!("live: wrote {} in {}", names.join(", "), dir.display()));
    }
    let latencies = &out.latencies;
    let head_eye = live.head_eye().map_or_else(String::new, |m| {
        format!(
            "; head–eye model: yaw share {:.2}, pitch share {:.2}, eyes {:+.1}° in pitch",
            m.gain_yaw, m.gain_pitch, m.pitch_offset_deg
        )
    });
    let learned = match (live.learns(), live.model()) {
        (true, Some(m)) => format!("; model learned: {} components, {} refits", m.k(), live.refits().len()),
        _ => String::new(),
    };
    ctx.note(format!(
        "live: {frames} frames read, {} answered{head_eye}{learned}; from the line that completes a frame to its answer, past \
         the training window ({} frames): p50 {:.3} ms, p99 {:.3} ms",
        out.answered,
        latencies.count,
        latencies.quantile(0.5),
        latencies.quantile(0.99),
    ));
    if out.held.0 > 0 {
        ctx.note(format!(
            "live: {} frames were due while the training window's frames were answered, and waited up to {:.0} ms",
            out.held.0, out.held.1
        ));
    }
    let lost = report.lost_data();
    if lost || !report.notes.is_empty() {
        ctx.note(format!("live: {report}"));
    }
    Ok(Outcome::from_loss(lost))
}
