//! What every command shares: verbosity, colour, whether to draw progress bars.

use std::io::IsTerminal;

use crate::cli::{Color, GlobalArgs};

/// The context of a command.
#[derive(Debug, Clone)]
pub struct Ctx {
    /// `-q`: only errors.
    pub quiet: bool,
    /// Progress bars (stderr is a terminal and not quiet).
    pub progress: bool,
    /// Colour in messages on stderr.
    pub color: bool,
}

impl Ctx {
    pub fn new(g: &GlobalArgs) -> Self {
        let tty = std::io::stderr().is_terminal();
        let color = match g.color {
            Color::Always => true,
            Color::Never => false,
            Color::Auto => tty && std::env::var_os("NO_COLOR").is_none(),
        };
        Ctx { quiet: g.quiet, progress: tty && !g.quiet, color }
    }

    /// No notes, no progress bars, no colour: for running commands as a library.
    pub fn quiet() -> Self {
        Ctx { quiet: true, progress: false, color: false }
    }

    /// A progress bar over `len` steps (hidden unless stderr is a terminal).
    pub fn bar(&self, len: u64, what: &str) -> indicatif::ProgressBar {
        if !self.progress {
            return indicatif::ProgressBar::hidden();
        }
        let bar = indicatif::ProgressBar::new(len);
        if let Ok(style) = indicatif::ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {eta}") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_owned());
        bar
    }

    /// The prefix of an error message (red when colour is on).
    pub fn error_prefix(&self) -> &'static str {
        if self.color { "\x1b[1;31mattn: error:\x1b[0m" } else { "attn: error:" }
    }

    /// A note on stderr, unless quiet.
    pub fn note(&self, text: impl AsRef<str>) {
        if !self.quiet {
            eprintln!("{}", text.as_ref());
        }
    }
}

/// Notes and a progress bar for the library's long calls ([`attn_io::pipeline::Observer`]).
#[derive(Debug)]
pub struct Progress<'a> {
    ctx: &'a Ctx,
    bar: indicatif::ProgressBar,
}

impl<'a> Progress<'a> {
    /// A bar labelled `what`, drawn once the first progress arrives.
    pub fn new(ctx: &'a Ctx, what: &str) -> Self {
        Progress { ctx, bar: ctx.bar(0, what) }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl attn_io::pipeline::Observer for Progress<'_> {
    fn note(&mut self, text: &str) {
        self.bar.suspend(|| self.ctx.note(text));
    }

    fn progress(&mut self, done: usize, total: usize) {
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
    }
}

/// Logging on stderr: warnings by default, `-v` info, `-vv` debug, `-vvv` trace, `-q` errors.
pub fn init_logging(g: &GlobalArgs) {
    let level = if g.quiet {
        log::LevelFilter::Error
    } else {
        match g.verbose {
            0 => log::LevelFilter::Warn,
            1 => log::LevelFilter::Info,
            2 => log::LevelFilter::Debug,
            _ => log::LevelFilter::Trace,
        }
    };
    env_logger::Builder::new().filter_level(level).format_target(false).format_timestamp(None).init();
}

/// Whether an error is a closed stdout (`attn inspect x | head`), which is not a failure.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe))
}

/// An error and its causes on one line, `outer: cause: …`, leaving out a cause whose text the
/// message before it already holds (an error that shows its source, as attn-io's do).
pub fn one_line(err: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if parts.last().is_some_and(|p| p.contains(&text)) {
            continue;
        }
        parts.push(text);
    }
    parts.join(": ")
}
