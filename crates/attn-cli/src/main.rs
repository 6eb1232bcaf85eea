//! `attn`: where does a person's visual attention go? See `attn --help`.

use std::process::ExitCode;

use attn_cli::{cli, commands, context};
use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Args::parse();
    context::init_logging(&args.global);
    let ctx = context::Ctx::new(&args.global);
    // Ctrl-C: no half-written output is left behind (the staging folders go; a folder without
    // manifest.json is not a whole set), and the exit code says so (130, as a shell would)
    let _ = ctrlc::set_handler(|| {
        // a live stream finishes instead: it answers the frames still waiting and stops (a
        // second Ctrl-C exits at once)
        use attn_cli::commands::live::{STOP, STREAMING};
        use std::sync::atomic::Ordering;
        if STREAMING.load(Ordering::Relaxed) && !STOP.swap(true, Ordering::Relaxed) {
            eprintln!("attn: interrupted; answering the frames still waiting");
            return;
        }
        let removed = attn_io::pipeline::remove_staging();
        let what = if removed.is_empty() { "" } else { "; the outputs being written were removed" };
        eprintln!("attn: interrupted{what}");
        std::process::exit(130);
    });
    let result = match args.global.threads {
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(usize::from(n)).build() {
            Ok(pool) => pool.install(|| commands::dispatch(&ctx, args.command)),
            Err(e) => Err(anyhow::anyhow!("cannot start {n} threads: {e}")),
        },
        None => commands::dispatch(&ctx, args.command),
    };
    match result {
        Ok(commands::Outcome::Success) => ExitCode::SUCCESS,
        Ok(commands::Outcome::Warnings) => ExitCode::from(3),
        Err(err) if context::is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("{} {}", ctx.error_prefix(), context::one_line(&err));
            ExitCode::FAILURE
        }
    }
}
