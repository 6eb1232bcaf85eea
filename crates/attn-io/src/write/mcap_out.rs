//! A small wrapper around `mcap::Writer` for attn's outputs (zstd chunks, summary, statistics).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// An MCAP file being written.
pub struct McapOut {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    sequence: u32,
}

impl std::fmt::Debug for McapOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapOut").field("path", &self.path).finish_non_exhaustive()
    }
}

impl McapOut {
    /// Creates the file with the given profile (`ros2` for ROS 2 bags, `""` otherwise).
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn create(path: &Path, profile: &str) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::write(path, e))?;
        let options = mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd)).profile(profile);
        let writer = mcap::Writer::with_options(BufWriter::new(file), options).map_err(|e| Self::err(path, e))?;
        Ok(McapOut { writer, path: path.to_path_buf(), sequence: 0 })
    }

    fn err(path: &Path, e: mcap::McapError) -> Error {
        Error::write(path, std::io::Error::other(e.to_string()))
    }

    /// Adds a channel with its schema.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn channel(
        &mut self,
        topic: &str,
        schema: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        message_encoding: &str,
    ) -> Result<u16> {
        self.channel_with_metadata(topic, schema, schema_encoding, schema_data, message_encoding, &BTreeMap::new())
    }

    /// [`channel`](Self::channel) with channel metadata (for example ROS 2's
    /// `offered_qos_profiles`).
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn channel_with_metadata(
        &mut self,
        topic: &str,
        schema: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16> {
        let s = self.writer.add_schema(schema, schema_encoding, schema_data).map_err(|e| Self::err(&self.path, e))?;
        self.writer.add_channel(s, topic, message_encoding, metadata).map_err(|e| Self::err(&self.path, e))
    }

    /// Adds a channel for a Foxglove message type (protobuf, with its descriptor as schema).
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn foxglove_channel<T: foxglove::Encode>(&mut self, topic: &str) -> Result<u16> {
        let schema = T::get_schema()
            .ok_or_else(|| Error::write(&self.path, std::io::Error::other("message type without schema")))?;
        self.channel(topic, &schema.name, &schema.encoding, &schema.data, &T::get_message_encoding())
    }

    /// Writes one message.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn write(&mut self, channel: u16, log_time: u64, data: &[u8]) -> Result<()> {
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        self.writer.write_to_known_channel(&header, data).map_err(|e| Self::err(&self.path, e))
    }

    /// Encodes and writes a Foxglove message.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn write_foxglove<T: foxglove::Encode>(&mut self, channel: u16, log_time: u64, message: &T) -> Result<()> {
        let mut buf = Vec::with_capacity(message.encoded_len().unwrap_or(256));
        message.encode(&mut buf).map_err(|e| Error::write(&self.path, std::io::Error::other(e.to_string())))?;
        self.write(channel, log_time, &buf)
    }

    /// Writes the summary and closes the file.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn finish(mut self) -> Result<()> {
        self.writer.finish().map_err(|e| Self::err(&self.path, e))?;
        Ok(())
    }
}
