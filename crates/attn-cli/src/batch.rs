//! `attn batch`: the sessions of a manifest ([`attn_io::batch`]), each run exactly as `attn run`
//! runs it, several at once, resumably. Python's `attn.batch` (with or without a Dask client)
//! calls [`run_session`] for each session, so both give the same outputs.
//!
//! ```no_run
//! use attn_cli::batch::{BatchConfig, run_batch};
//! let sessions = attn_io::batch::read_manifest("sessions.csv".as_ref())?;
//! let config = BatchConfig::new("results").run_options(["--no-viz"]);
//! let rows = run_batch(&sessions, &config, 2, &|_, _| {})?;
//! println!("{} rows", rows.len());
//! # Ok::<(), anyhow::Error>(())
//! ```

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use attn_io::batch::{BatchRecord, Session, SessionRow, Status, fingerprint_files, fingerprint_text, session_folder};
use attn_io::pipeline::{Outputs, RunRequest, StartFrom};
use clap::{CommandFactory, FromArgMatches};

use crate::cli::{Args, Command, RunArgs};

/// How every session of a batch runs.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchConfig {
    /// The batch's folder: one sub-folder per session and sessions.csv.
    pub out: PathBuf,
    /// `attn run`'s options for every session (a session's own options come after them, and
    /// win where both set one).
    pub run_options: Vec<String>,
    /// With labels, leave out this many seconds at the start (default: the training window
    /// when one is fitted, else 0).
    pub skip_seconds: Option<f64>,
    /// Run every session, even those whose outputs are complete.
    pub force: bool,
}

impl BatchConfig {
    /// Every session with `attn run`'s defaults, into `out`.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        BatchConfig { out: out.into(), run_options: Vec::new(), skip_seconds: None, force: false }
    }

    /// With these `attn run` options for every session.
    pub fn run_options<S: Into<String>>(mut self, options: impl IntoIterator<Item = S>) -> Self {
        self.run_options = options.into_iter().map(Into::into).collect();
        self
    }
}

/// Options a manifest sets in its columns, and so may not set again.
const SET_BY_THE_MANIFEST: [&str; 4] = ["--poses", "--scene", "--targets", "--out"];

/// `attn run`'s arguments for a session: the batch's options, the session's, then its files
/// and folder. A later option wins over an earlier one of the same name.
///
/// # Errors
/// An option `attn run` does not take (clap's message, which names it), or one the manifest
/// sets (`--poses`, `--scene`, `--targets`, `--out`).
pub fn run_args(session: &Session, config: &BatchConfig) -> Result<RunArgs> {
    for o in config.run_options.iter().chain(&session.options) {
        let name = o.split('=').next().unwrap_or(o);
        if SET_BY_THE_MANIFEST.contains(&name) {
            anyhow::bail!("{name} is a column of the manifest, not an option of a session");
        }
        if matches!(name, "--threads" | "-v" | "-q" | "--verbose" | "--quiet" | "--color") {
            anyhow::bail!("{name} is an option of `attn batch` itself, not of a session");
        }
    }
    let mut argv: Vec<std::ffi::OsString> = vec!["attn".into(), "run".into()];
    argv.extend(config.run_options.iter().chain(&session.options).map(Into::into));
    argv.extend(["--poses".into(), session.poses.clone().into_os_string()]);
    argv.extend(["--scene".into(), session.scene.clone().into_os_string()]);
    if let Some(t) = &session.targets {
        argv.extend(["--targets".into(), t.clone().into_os_string()]);
    }
    argv.extend(["--out".into(), config.out.join(session_folder(&session.id)).into_os_string()]);
    let matches = Args::command().args_override_self(true).try_get_matches_from(argv).map_err(|e| {
        // clap's message and its tip, without the usage of `attn run`'s required arguments
        let text = e.render().to_string();
        let message: Vec<&str> = text.lines().take_while(|l| !l.starts_with("Usage:")).collect();
        anyhow::anyhow!("{}", message.join("\n").trim_end().trim_start_matches("error: "))
    })?;
    match Args::from_arg_matches(&matches)?.command {
        Command::Run(args) => Ok(args),
        _ => unreachable!("the arguments start with `run`"),
    }
}

/// Checks the batch's options for every session once, before any runs (a typo would otherwise
/// fail every session).
///
/// # Errors
/// As [`run_args`].
pub fn check_options(config: &BatchConfig) -> Result<()> {
    let probe = Session {
        id: "probe".into(),
        poses: "poses".into(),
        scene: "scene".into(),
        targets: None,
        labels: None,
        options: Vec::new(),
    };
    run_args(&probe, config).map(|_| ())
}

/// The files a run reads, for the fingerprint.
fn input_files(session: &Session, request: &RunRequest) -> Vec<PathBuf> {
    let mut files = vec![session.poses.clone(), session.scene.clone()];
    files.extend(session.targets.clone());
    files.extend(session.labels.clone());
    if let StartFrom::Model(m) = &request.start {
        files.push(m.clone());
    }
    files.extend(request.pose_options.gaze_file.clone());
    files
}

/// Notes from the pipeline, in the log with the session's id.
struct Notes<'a>(&'a str);

impl attn_io::pipeline::Observer for Notes<'_> {
    fn note(&mut self, text: &str) {
        log::info!("{}: {text}", self.0);
    }
}

/// Runs one session (or finds its outputs complete) and returns its rows of sessions.csv: one
/// per face or person of its log. It does not fail: an error is a row with status `failed`.
pub fn run_session(session: &Session, config: &BatchConfig) -> Vec<SessionRow> {
    let dir = config.out.join(session_folder(&session.id));
    match try_session(session, config, &dir) {
        Ok(rows) => rows,
        Err(e) => vec![SessionRow::failed(&session.id, dir, format!("{e:#}"))],
    }
}

fn try_session(session: &Session, config: &BatchConfig, dir: &Path) -> Result<Vec<SessionRow>> {
    let clock = Instant::now();
    let args = run_args(session, config)?;
    let request = crate::commands::run::request(&args)?;
    let outputs =
        Outputs { dir: dir.to_path_buf(), format: args.format.into(), viz: !args.no_viz, pictures: !args.no_pictures };
    let skip_s = match (config.skip_seconds, &request.start) {
        (Some(s), _) => s,
        (None, StartFrom::Train) => request.options.train_seconds,
        (None, _) => 0.0,
    };
    let files = input_files(session, &request);
    let inputs = fingerprint_files(files.iter().map(PathBuf::as_path))?;
    let configuration = fingerprint_text(&format!(
        "attn {}\n{request:?}\n{outputs:?}\nskip {skip_s:?}\nlabels {:?}",
        env!("CARGO_PKG_VERSION"),
        session.labels
    ));
    if !config.force
        && let Some(record) = BatchRecord::read(dir)
        && record.is_complete(dir, &inputs, &configuration)
    {
        return Ok(record.rows.into_iter().map(|r| SessionRow { status: Status::UpToDate, ..r }).collect());
    }
    // the old record goes first: a run stopped halfway is not taken for a complete one
    let _ = std::fs::remove_file(dir.join("batch.json"));
    let labels = match &session.labels {
        Some(p) => Some(attn_io::write::read_labels(p).with_context(|| format!("reading the labels {}", p.display()))?),
        None => None,
    };
    let runs = attn_io::pipeline::run(&request, Some(&outputs), &mut Notes(&session.id))?;
    let run_s = clock.elapsed().as_secs_f64();
    let mut rows = Vec::with_capacity(runs.len());
    let mut written = Vec::new();
    for r in &runs {
        let face_dir = r.written.first().and_then(|f| f.parent()).unwrap_or(dir).to_path_buf();
        let face = face_dir.strip_prefix(dir).map(|p| p.display().to_string()).unwrap_or_default();
        let scores = labels.as_ref().map(|l| attn_io::write::score_track(&r.track(), l, skip_s));
        let mut row = SessionRow::of_run(
            &session.id,
            face,
            face_dir,
            &r.result,
            r.lost_data(),
            scores.as_ref().map(|e| (skip_s, e)),
        );
        row.run_s = Some(run_s);
        rows.push(row);
        written.extend(r.written.iter().filter_map(|f| f.strip_prefix(dir).ok()).map(Path::to_path_buf));
    }
    BatchRecord {
        attn_version: env!("CARGO_PKG_VERSION").to_owned(),
        inputs,
        config: configuration,
        written,
        rows: rows.clone(),
    }
    .write(dir)?;
    Ok(rows)
}

/// Runs the sessions on a pool of `jobs` threads (sessions side by side, each also using the
/// pool inside), calls `done(index, rows)` as each ends, and writes `out/sessions.csv` with every
/// row in manifest order. A session that fails is a row, not an error.
///
/// # Errors
/// Options that no session could run with (checked once, before any runs), a pool that cannot
/// start, or sessions.csv that cannot be written.
pub fn run_batch(
    sessions: &[Session],
    config: &BatchConfig,
    jobs: usize,
    done: &(dyn Fn(usize, &[SessionRow]) + Sync),
) -> Result<Vec<SessionRow>> {
    use rayon::prelude::*;
    check_options(config).context("the options for every session")?;
    std::fs::create_dir_all(&config.out).with_context(|| format!("creating {}", config.out.display()))?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build()?;
    let rows: Vec<Vec<SessionRow>> = pool.install(|| {
        sessions
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(k, s)| {
                let rows = run_session(s, config);
                done(k, &rows);
                rows
            })
            .collect()
    });
    let rows: Vec<SessionRow> = rows.into_iter().flatten().collect();
    attn_io::batch::write_sessions_csv(&config.out.join("sessions.csv"), &rows)?;
    Ok(rows)
}
