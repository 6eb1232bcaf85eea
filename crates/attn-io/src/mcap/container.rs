//! Opening an MCAP file: its summary (read by seeking, without loading the file) and a
//! streaming pass over its messages (memory bounded by one chunk).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::Path;

use mcap::sans_io::{LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use crate::error::{Error, Listing, Result, TopicInfo};
use crate::report::Report;

/// Largest record attn accepts (a corrupt length field cannot make it allocate more).
pub const RECORD_LIMIT: usize = 1 << 30;

/// The summary section of an MCAP file, if it has one.
///
/// # Errors
/// [`Error::Read`] when the file cannot be read, [`Error::Mcap`] when the summary is corrupt.
pub fn read_summary(path: &Path) -> Result<Option<mcap::Summary>> {
    let mut file = File::open(path).map_err(|e| Error::read(path, e))?;
    let len = file.metadata().map_err(|e| Error::read(path, e))?.len();
    check_summary_lengths(path, &mut file, len)?;
    file.seek(std::io::SeekFrom::Start(0)).map_err(|e| Error::read(path, e))?;
    let mut reader = SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(len));
    while let Some(event) = reader.next_event() {
        match event.map_err(|source| Error::Mcap { path: path.to_path_buf(), source })? {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).map_err(|e| Error::read(path, e))?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).map_err(|e| Error::read(path, e))?;
                reader.notify_seeked(pos);
            }
        }
    }
    Ok(reader.finish())
}

/// Checks the length fields of every record of the summary section
/// ([`super::lengths::overlong_field`]) before the summary reader parses them. A footer or
/// section that does not add up is left for the reader to report.
///
/// # Errors
/// [`Error::Parse`] at the byte of the first field that claims more than its record holds.
fn check_summary_lengths(path: &Path, file: &mut File, len: u64) -> Result<()> {
    // the footer record (opcode, length, summary start, summary offset start, CRC), then the magic
    const FOOTER: u64 = 1 + 8 + 8 + 8 + 4 + 8;
    if len < FOOTER + 8 {
        return Ok(());
    }
    let footer_at = len - FOOTER;
    let mut footer = [0u8; 29];
    file.seek(std::io::SeekFrom::Start(footer_at)).map_err(|e| Error::read(path, e))?;
    file.read_exact(&mut footer).map_err(|e| Error::read(path, e))?;
    let summary_start = u64::from_le_bytes(footer[9..17].try_into().unwrap_or_default());
    if footer[0] != 0x02 || summary_start == 0 || summary_start >= footer_at {
        return Ok(());
    }
    let mut section = vec![0u8; (footer_at - summary_start) as usize];
    file.seek(std::io::SeekFrom::Start(summary_start)).map_err(|e| Error::read(path, e))?;
    file.read_exact(&mut section).map_err(|e| Error::read(path, e))?;
    let mut at = 0usize;
    while section.len() - at >= 9 {
        let opcode = section[at];
        let record = u64::from_le_bytes(section[at + 1..at + 9].try_into().unwrap_or_default());
        let body = at + 9;
        if record > (section.len() - body) as u64 {
            return Ok(());
        }
        let end = body + record as usize;
        if let Some(what) = super::lengths::overlong_record(opcode, &section[body..end]) {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                place: crate::error::Place::Offset(summary_start + body as u64),
                message: format!("corrupt MCAP summary: {what}"),
            });
        }
        at = end;
    }
    Ok(())
}

/// Checks the magic bytes, so that a file that is not MCAP at all fails with a clear message.
fn check_magic(path: &Path) -> Result<()> {
    let mut magic = [0u8; 8];
    let mut file = File::open(path).map_err(|e| Error::read(path, e))?;
    let n = file.read(&mut magic).map_err(|e| Error::read(path, e))?;
    if n < 8 || magic[..] != *mcap::MAGIC {
        return Err(Error::Mcap { path: path.to_path_buf(), source: mcap::McapError::BadMagic });
    }
    Ok(())
}

/// Calls `f` on every message, in file order.
///
/// A file that breaks off (truncated, a bad chunk) stops the pass: what was read is kept and the
/// loss is recorded in `report`, with the number of messages not read when the file's summary
/// counts them. A chunk's CRC is checked before any of its messages is handed on, so a corrupt
/// chunk gives none. A file that is not MCAP at all is an error.
///
/// # Errors
/// [`Error::Read`], or [`Error::Mcap`] when not even the start of the file is valid.
pub fn for_each_message(path: &Path, report: &mut Report, mut f: impl FnMut(&mcap::Message<'static>)) -> Result<u64> {
    check_magic(path)?;
    let file = File::open(path).map_err(|e| Error::read(path, e))?;
    let len = file.metadata().map_err(|e| Error::read(path, e))?.len();
    let options = LinearReaderOptions {
        record_length_limit: Some(RECORD_LIMIT),
        validate_chunk_crcs: true,
        prevalidate_chunk_crcs: true,
        ..LinearReaderOptions::default()
    };
    let mut count = 0u64;
    for message in Messages::new(BufReader::new(file), options, Some(len)) {
        match message {
            Ok(m) => {
                count += 1;
                f(&m);
            }
            Err(e) => {
                // the summary (when the file's end is whole) says how many messages there were
                let total = read_summary(path).ok().flatten().and_then(|s| s.stats.map(|s| s.message_count));
                let kind = "MCAP messages in or after a corrupt or truncated part (not read)";
                let example = || match total {
                    Some(t) => format!("{}: {e} after {count} of its {t} messages", path.display()),
                    None => format!(
                        "{}: {e} after {count} messages (the file has no summary to count the rest)",
                        path.display()
                    ),
                };
                match total {
                    Some(t) if t > count => report.skip_many(kind, t - count, example),
                    _ => report.skip(kind, example),
                }
                break;
            }
        }
    }
    Ok(count)
}

/// The messages of an MCAP file in file order, as `mcap::io::MessageReader` gives them, with
/// each record's length fields checked ([`super::lengths::overlong_field`]) before the mcap crate
/// parses it. The summary's schemas and channels, after the data end, are not added again.
struct Messages<R> {
    source: R,
    reader: mcap::sans_io::LinearReader,
    channels: mcap::read::ChannelAccumulator<'static>,
    /// The bytes of the source not yet read, when known: a read request beyond them is a
    /// record whose length lies (or a file cut short), refused before the reader's buffer
    /// grows to it.
    left: Option<u64>,
    past_data_end: bool,
    done: bool,
}

impl<R: Read> Messages<R> {
    fn new(source: R, options: LinearReaderOptions, len: Option<u64>) -> Self {
        Messages {
            left: len,
            source,
            reader: mcap::sans_io::LinearReader::new_with_options(options.with_emit_chunks(false)),
            channels: mcap::read::ChannelAccumulator::default(),
            past_data_end: false,
            done: false,
        }
    }

    fn next_message(&mut self) -> Option<std::result::Result<mcap::Message<'static>, String>> {
        use mcap::records::Record;
        use mcap::sans_io::LinearReadEvent;
        use std::borrow::Cow;
        loop {
            match self.reader.next_event()? {
                Err(e) => return Some(Err(e.to_string())),
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    if let Some(left) = self.left
                        && need as u64 > left
                    {
                        return Some(Err(format!(
                            "a record needs {need} more bytes, but the file has {left} left (cut short, or a length \
                             field that lies)"
                        )));
                    }
                    let read = loop {
                        match self.source.read(self.reader.insert(need)) {
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            other => break other,
                        }
                    };
                    match read {
                        Ok(n) => {
                            self.left = self.left.map(|left| left.saturating_sub(n as u64));
                            self.reader.notify_read(n);
                        }
                        Err(e) => return Some(Err(e.to_string())),
                    }
                }
                // the summary, after the data end, repeats the schemas and channels
                Ok(LinearReadEvent::Record { opcode: mcap::records::op::DATA_END, .. }) => self.past_data_end = true,
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    if let Some(what) = super::lengths::overlong_record(opcode, data) {
                        return Some(Err(what));
                    }
                    let record = match mcap::parse_record(opcode, data) {
                        Ok(record) => record,
                        Err(e) => return Some(Err(e.to_string())),
                    };
                    let added = match record {
                        // (not again from the summary: the crate's reader does not check them there)
                        Record::Schema { .. } | Record::Channel(_) if self.past_data_end => Ok(()),
                        Record::Schema { header, data } => {
                            self.channels.add_schema(header, Cow::Owned(data.into_owned()))
                        }
                        Record::Channel(channel) => self.channels.add_channel(channel),
                        Record::Message { header, data } => {
                            let Some(channel) = self.channels.get(header.channel_id) else {
                                let e = mcap::McapError::UnknownChannel(header.sequence, header.channel_id);
                                return Some(Err(e.to_string()));
                            };
                            return Some(Ok(mcap::Message {
                                channel,
                                sequence: header.sequence,
                                log_time: header.log_time,
                                publish_time: header.publish_time,
                                data: Cow::Owned(data.into_owned()),
                            }));
                        }
                        _ => Ok(()),
                    };
                    if let Err(e) = added {
                        return Some(Err(e.to_string()));
                    }
                }
            }
        }
    }
}

impl<R: Read> Iterator for Messages<R> {
    type Item = std::result::Result<mcap::Message<'static>, String>;

    /// The next message; after an error, none.
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = self.next_message();
        self.done = !matches!(item, Some(Ok(_)));
        item
    }
}

/// What an MCAP file holds: every topic with its schema, encoding and message count, sorted by
/// topic, and the time span (log time, ns).
#[derive(Debug, Clone, Default)]
pub struct McapContents {
    /// Topics, sorted by name.
    pub topics: Listing,
    /// First and last log time.
    pub log_time_span: Option<(u64, u64)>,
    /// Whether the file has a summary section (otherwise it was scanned).
    pub has_summary: bool,
    /// The profile in the header (`ros2`, …), when known.
    pub profile: Option<String>,
}

/// Lists an MCAP file's topics: from its summary when it has one, else by reading it.
///
/// # Errors
/// As [`read_summary`] and [`for_each_message`].
pub fn contents(path: &Path, report: &mut Report) -> Result<McapContents> {
    check_magic(path)?;
    // A truncated file has no readable footer: fall back to scanning it.
    let summary = read_summary(path).unwrap_or_else(|e| {
        report.note("files without a readable summary section (scanned instead)");
        log::debug!("{}: no summary ({e})", path.display());
        None
    });
    if let Some(summary) = summary
        && let Some(stats) = &summary.stats
    {
        let mut topics: Vec<TopicInfo> = summary
            .channels
            .values()
            .map(|c| TopicInfo {
                topic: c.topic.clone(),
                schema: c.schema.as_ref().map_or_else(String::new, |s| s.name.clone()),
                encoding: c.message_encoding.clone(),
                messages: stats.channel_message_counts.get(&c.id).copied().unwrap_or(0),
            })
            .collect();
        topics.sort_by(|a, b| a.topic.cmp(&b.topic));
        let span = (stats.message_count > 0).then_some((stats.message_start_time, stats.message_end_time));
        return Ok(McapContents { topics: Listing(topics), log_time_span: span, has_summary: true, profile: None });
    }
    let mut by_topic: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let mut span: Option<(u64, u64)> = None;
    for_each_message(path, report, |m| {
        let t = by_topic.entry(m.channel.topic.clone()).or_insert_with(|| TopicInfo {
            topic: m.channel.topic.clone(),
            schema: m.channel.schema.as_ref().map_or_else(String::new, |s| s.name.clone()),
            encoding: m.channel.message_encoding.clone(),
            messages: 0,
        });
        t.messages += 1;
        span = Some(span.map_or((m.log_time, m.log_time), |(a, b)| (a.min(m.log_time), b.max(m.log_time))));
    })?;
    Ok(McapContents {
        topics: Listing(by_topic.into_values().collect()),
        log_time_span: span,
        has_summary: false,
        profile: None,
    })
}
