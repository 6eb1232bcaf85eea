//! The error type of attn-io: every variant names the file, and where it can, the place.

use std::fmt;
use std::path::PathBuf;

/// Where in a file something went wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Place {
    /// A 1-based line of a text file.
    Line(u64),
    /// A 1-based line and a column name.
    Cell {
        /// 1-based line.
        line: u64,
        /// Column name.
        column: String,
    },
    /// A message of an MCAP topic (0-based index in the topic, log time).
    Message {
        /// The topic.
        topic: String,
        /// 0-based index of the message in its topic.
        index: u64,
    },
    /// A byte offset.
    Offset(u64),
    /// The header.
    Header,
    /// A record (point, element) by 0-based index.
    Record(u64),
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Line(l) => write!(f, "line {l}"),
            Place::Cell { line, column } => write!(f, "line {line}, column `{column}`"),
            Place::Message { topic, index } => write!(f, "message {index} of {topic}"),
            Place::Offset(o) => write!(f, "byte {o}"),
            Place::Header => write!(f, "the header"),
            Place::Record(r) => write!(f, "record {r}"),
        }
    }
}

/// One topic of an MCAP file, for listings in errors and `attn inspect`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct TopicInfo {
    /// The topic name.
    pub topic: String,
    /// The schema name (for example `geometry_msgs/msg/PoseStamped`).
    pub schema: String,
    /// The message encoding (`cdr`, `protobuf`, `json`).
    pub encoding: String,
    /// Messages on the topic.
    pub messages: u64,
}

/// A listing of topics, printed on one line.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Listing(pub Vec<TopicInfo>);

impl fmt::Display for Listing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("no topics at all");
        }
        for (i, t) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{} ({}, {}, {} messages)", t.topic, t.schema, t.encoding, t.messages)?;
        }
        Ok(())
    }
}

/// Everything that can go wrong reading or writing attn's files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be opened or read.
    #[error("cannot read {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP container is not valid.
    #[error("not a valid MCAP file ({source}) in {}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: mcap::McapError,
    },
    /// A value could not be parsed.
    #[error("{message} at {place} in {}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where.
        place: Place,
        /// What was wrong.
        message: String,
    },
    /// The log has no topic attn can read head poses from.
    #[error("no head-pose topic in {}; it has: {listing}. Choose one with the topic option (--topic; Python topic=) or a TF frame with the frame option (--frame; frame=)", path.display())]
    NoPoseTopic {
        /// The file.
        path: PathBuf,
        /// What the file holds.
        listing: Listing,
    },
    /// Several topics could hold the head poses.
    #[error("several topics could be the head pose ({candidates}); choose one with the topic option (--topic; Python topic=). The file has: {listing} ({})", path.display())]
    AmbiguousPoseTopic {
        /// The file.
        path: PathBuf,
        /// The candidates, comma-separated.
        candidates: String,
        /// What the file holds.
        listing: Listing,
    },
    /// The requested topic is not in the file, or its schema cannot be read as poses.
    #[error("topic `{topic}` {problem}; the file has: {listing} ({})", path.display())]
    Topic {
        /// The file.
        path: PathBuf,
        /// The topic asked for.
        topic: String,
        /// What is wrong with it.
        problem: String,
        /// What the file holds.
        listing: Listing,
    },
    /// A TF frame could not be resolved.
    #[error("cannot resolve TF frame `{frame}` from `{world}`: {problem}; frames in the tree: {frames} ({})", path.display())]
    Frame {
        /// The file.
        path: PathBuf,
        /// The head frame asked for.
        frame: String,
        /// The world frame.
        world: String,
        /// What is wrong.
        problem: String,
        /// The frames that exist, comma-separated.
        frames: String,
    },
    /// The file's format or a feature of it is not supported.
    #[error("{reason} in {}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        reason: String,
    },
    /// The file holds nothing usable.
    #[error("{what} in {}", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
        /// What is missing.
        what: String,
    },
    /// An option of the pipeline is out of range (the message names it).
    #[error("invalid option: {source}")]
    Options {
        /// The cause.
        #[source]
        source: attn_core::Error,
    },
    /// Meeting mode cannot track these people (one person and no static target, a name used
    /// twice).
    // the cause is the message itself, not a source of it: `{err:#}` would say it twice
    #[error("{error} ({})", path.display())]
    Meeting {
        /// The pose file.
        path: PathBuf,
        /// The cause.
        error: attn_core::meeting::MeetingError,
    },
    /// Screen mode cannot calibrate or track (too few calibration points, a window without
    /// gaze, points on one line).
    #[error("{error} ({})", path.display())]
    Screen {
        /// The calibration file.
        path: PathBuf,
        /// The cause (the message itself, as for [`Error::Meeting`]).
        error: attn_core::screen::ScreenError,
    },
    /// The contents are valid but the core rejects them (for example an empty cloud).
    #[error("{source} in {}", path.display())]
    Core {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: attn_core::Error,
    },
}

/// `Result` with attn-io's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn parse(path: &std::path::Path, place: Place, message: impl Into<String>) -> Self {
        Error::Parse { path: path.to_path_buf(), place, message: message.into() }
    }

    pub(crate) fn read(path: &std::path::Path, source: std::io::Error) -> Self {
        Error::Read { path: path.to_path_buf(), source }
    }

    pub(crate) fn write(path: &std::path::Path, source: std::io::Error) -> Self {
        Error::Write { path: path.to_path_buf(), source }
    }
}

/// serde_json's message without its " at line L column C" (the error's [`Place`] says where).
pub(crate) fn serde_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    match text.rfind(" at line ") {
        Some(i) => text[..i].to_owned(),
        None => text,
    }
}
