//! rosbag2's SQLite storage (`.db3`), read with rusqlite (bundled SQLite): the `topics` table
//! (`id, name, type, serialization_format`) and the `messages` table (`topic_id, timestamp,
//! data`), whose data are the same CDR bytes an MCAP's ROS 2 channels carry. The reader gives
//! them to the pose readers as an MCAP's messages ([`super::source::Source`]).

use std::collections::BTreeMap;
use std::path::Path;

use rusqlite::{Connection, OpenFlags};

use crate::error::{Error, Listing, Place, Result, TopicInfo};
use crate::mcap::McapContents;

fn open(path: &Path) -> Result<Connection> {
    Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX)
        .map_err(|e| sql(path, e))
}

fn sql(path: &Path, e: rusqlite::Error) -> Error {
    Error::parse(path, Place::Header, format!("not a readable rosbag2 SQLite bag: {e}"))
}

/// The topics (with their message counts) and the time span of a `.db3` bag.
///
/// # Errors
/// [`Error::Parse`] when the file is not a rosbag2 SQLite bag.
pub fn contents(path: &Path) -> Result<McapContents> {
    let db = open(path)?;
    let mut counts: BTreeMap<i64, (u64, u64, u64)> = BTreeMap::new();
    let mut q = db
        .prepare("SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages GROUP BY topic_id")
        .map_err(|e| sql(path, e))?;
    let rows = q
        .query_map([], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)?, r.get::<_, i64>(2)?, r.get::<_, i64>(3)?)))
        .map_err(|e| sql(path, e))?;
    for row in rows {
        let (id, n, lo, hi) = row.map_err(|e| sql(path, e))?;
        counts.insert(id, (n.max(0) as u64, lo.max(0) as u64, hi.max(0) as u64));
    }
    let mut q = db.prepare("SELECT id, name, type, serialization_format FROM topics").map_err(|e| sql(path, e))?;
    let rows = q
        .query_map([], |r| {
            Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, r.get::<_, String>(2)?, r.get::<_, String>(3)?))
        })
        .map_err(|e| sql(path, e))?;
    let mut topics = Vec::new();
    for row in rows {
        let (id, topic, schema, encoding) = row.map_err(|e| sql(path, e))?;
        let messages = counts.get(&id).map_or(0, |c| c.0);
        topics.push(TopicInfo { topic, schema, encoding, messages });
    }
    topics.sort_by(|a, b| a.topic.cmp(&b.topic));
    let span = counts.values().fold(None, |acc: Option<(u64, u64)>, &(_, lo, hi)| {
        Some(acc.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))))
    });
    Ok(McapContents { topics: Listing(topics), log_time_span: span, has_summary: true, profile: Some("ros2".into()) })
}

/// Calls `f(topic, log_time, data)` for every message, in time order; returns how many.
///
/// # Errors
/// [`Error::Parse`] when the file is not a rosbag2 SQLite bag.
pub fn for_each_message(path: &Path, f: &mut dyn FnMut(&str, u64, &[u8])) -> Result<u64> {
    let db = open(path)?;
    let mut names = BTreeMap::new();
    let mut q = db.prepare("SELECT id, name FROM topics").map_err(|e| sql(path, e))?;
    for row in q.query_map([], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?))).map_err(|e| sql(path, e))? {
        let (id, name) = row.map_err(|e| sql(path, e))?;
        names.insert(id, name);
    }
    let mut q = db
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(|e| sql(path, e))?;
    let mut rows = q.query([]).map_err(|e| sql(path, e))?;
    let mut count = 0u64;
    while let Some(row) = rows.next().map_err(|e| sql(path, e))? {
        let (id, t): (i64, i64) = (row.get(0).map_err(|e| sql(path, e))?, row.get(1).map_err(|e| sql(path, e))?);
        let data = row.get_ref(2).map_err(|e| sql(path, e))?.as_blob().map_err(|e| sql(path, e.into()))?;
        if let Some(topic) = names.get(&id) {
            f(topic, t.max(0) as u64, data);
            count += 1;
        }
    }
    Ok(count)
}
