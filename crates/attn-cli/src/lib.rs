//! The `attn` command-line tool as a library.
//!
//! The binary (`src/main.rs`) parses the command line and calls [`commands::dispatch`]. The
//! Python wheel calls [`run_pipeline`], so that `attn.run(...)` in Python runs exactly what
//! `attn run` runs, with the same defaults.

pub mod cli;
pub mod commands;
pub mod context;
pub mod options;
pub mod output;

pub use commands::run::FaceRun;

/// Runs `attn run` in-process. `args` are the arguments after `attn run` (for example
/// `["--poses", "log.mcap", "--scene", "room.ply"]`); every option of `attn run --help` is
/// accepted. With `write = false` nothing is written and `--out` may be left out.
///
/// Returns one [`FaceRun`] per person in the pose log (several for a multi-face OpenFace CSV).
///
/// # Errors
/// Bad arguments (the message is clap's), unreadable inputs, or a protocol that cannot run.
pub fn run_pipeline(args: &[String], write: bool) -> anyhow::Result<Vec<FaceRun>> {
    use clap::Parser;
    #[derive(Parser)]
    #[command(name = "attn run", no_binary_name = true)]
    struct RunOnly {
        #[command(flatten)]
        run: cli::RunArgs,
    }
    let mut argv: Vec<String> = args.to_vec();
    if !write && !argv.iter().any(|a| a == "--out" || a.starts_with("--out=")) {
        // `--out` is required by the CLI; nothing is written here
        argv.extend(["--out".to_owned(), ".".to_owned()]);
    }
    let parsed = RunOnly::try_parse_from(&argv).map_err(|e| anyhow::anyhow!("{}", e.render()))?;
    commands::run::execute(&context::Ctx::quiet(), &parsed.run, write)
}

/// Reads a pose log as `attn run` would, from the pose options of `attn run --help`
/// (`--poses FILE`, `--topic`, `--frame`, `--world-frame`, `--time`, `--head-axes`,
/// `--camera-pose`, `--min-confidence`, `--face-id`). Returns one log per person.
///
/// # Errors
/// Bad arguments, or a log that cannot be read.
pub fn read_pose_logs(args: &[String]) -> anyhow::Result<Vec<attn_io::poses::PoseLog>> {
    use clap::Parser;
    #[derive(Parser)]
    #[command(name = "attn", no_binary_name = true)]
    struct PosesOnly {
        #[command(flatten)]
        poses: options::PoseArgs,
    }
    let parsed = PosesOnly::try_parse_from(args).map_err(|e| anyhow::anyhow!("{}", e.render()))?;
    commands::load::poses(&context::Ctx::quiet(), &parsed.poses)
}
