//! Where the pose readers take their messages from: an MCAP file or a rosbag2 SQLite bag, whose
//! ROS 2 messages are the same CDR bytes.

use std::path::Path;

use crate::error::Result;
use crate::mcap::{McapContents, container, db3};
use crate::report::Report;

/// A message: its topic, log time (ns) and bytes.
pub(crate) struct Msg<'a> {
    pub topic: &'a str,
    pub log_time: u64,
    pub data: &'a [u8],
}

/// A log of messages.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Source<'a> {
    /// An MCAP file.
    Mcap(&'a Path),
    /// rosbag2's SQLite storage.
    Db3(&'a Path),
}

impl Source<'_> {
    pub fn path(&self) -> &Path {
        match self {
            Source::Mcap(p) | Source::Db3(p) => p,
        }
    }

    /// Its topics and time span.
    pub fn contents(&self, report: &mut Report) -> Result<McapContents> {
        match self {
            Source::Mcap(p) => container::contents(p, report),
            Source::Db3(p) => db3::contents(p),
        }
    }

    /// Calls `f` for every message, in the log's order.
    pub fn for_each(&self, report: &mut Report, f: &mut dyn FnMut(&Msg<'_>)) -> Result<u64> {
        match self {
            Source::Mcap(p) => container::for_each_message(p, report, |m| {
                f(&Msg { topic: &m.channel.topic, log_time: m.log_time, data: &m.data });
            }),
            Source::Db3(p) => db3::for_each_message(p, &mut |topic, log_time, data| f(&Msg { topic, log_time, data })),
        }
    }
}
