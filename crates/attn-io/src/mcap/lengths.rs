//! The length fields inside MCAP records, checked before the mcap crate parses them.
//!
//! The mcap crate (0.26) reads a record's strings and byte arrays through binrw, which reserves
//! a string's declared length before reading it. A corrupt length field in a record of a few
//! hundred bytes can then ask for up to 4 GiB at once: where the system refuses that (a small
//! robot computer, `ulimit -v` on a cluster) attn aborts instead of reporting a corrupt file.
//! Found by the libFuzzer target `poses_mcap` (`fuzz/`, docs/reliability.md): a ChunkIndex in the
//! summary section whose compression string claims 4,271,733,393 bytes. The crate already
//! bounds a chunk's own header; this checks every length-prefixed field of the records it does
//! not, against the bytes left in the record, field by field as the MCAP specification lays
//! them out.

/// The first length field in the record body `body` (of MCAP opcode `opcode`) that claims more
/// bytes than the record has left: its offset in the body and what it claims. Unknown opcodes
/// and records without such fields pass; a record may end with fields added by a later version
/// of the format.
pub(crate) fn overlong_field(opcode: u8, body: &[u8]) -> Option<(usize, u64)> {
    walk(opcode, &mut Fields { body, at: 0 }).err()
}

/// [`overlong_field`], said in a line: the record, the field's place in it, and its claim.
pub(crate) fn overlong_record(opcode: u8, body: &[u8]) -> Option<String> {
    overlong_field(opcode, body).map(|(field, claimed)| {
        format!(
            "a record (opcode 0x{opcode:02x}, {} bytes) has a length field at its byte {field} that claims {claimed} bytes",
            body.len()
        )
    })
}

/// The record's fields in the MCAP specification's order, fixed-size ones skipped.
fn walk(opcode: u8, f: &mut Fields<'_>) -> Result<(), (usize, u64)> {
    match opcode {
        // Header: profile, library
        0x01 => f.strings(2),
        // Schema: id, name, encoding, data
        0x03 => {
            f.skip(2);
            f.strings(3)
        }
        // Channel: id, schema id, topic, message encoding, metadata
        0x04 => {
            f.skip(4);
            f.strings(2)?;
            f.string_map()
        }
        // Chunk: start and end times, uncompressed size, CRC, compression, records
        0x06 => {
            f.skip(28);
            f.string()?;
            f.long_bytes()
        }
        // MessageIndex: channel id, (log time, offset) pairs
        0x07 => {
            f.skip(2);
            f.string()
        }
        // ChunkIndex: times, chunk offset and length, message index offsets, their length,
        // compression, sizes
        0x08 => {
            f.skip(32);
            f.string()?;
            f.skip(8);
            f.string()
        }
        // Attachment: times, name, media type, data
        0x09 => {
            f.skip(16);
            f.strings(2)?;
            f.long_bytes()
        }
        // AttachmentIndex: offset, length, times, data size, name, media type
        0x0a => {
            f.skip(40);
            f.strings(2)
        }
        // Statistics: counts and times, then the message count per channel
        0x0b => {
            f.skip(42);
            f.string()
        }
        // Metadata: name, metadata
        0x0c => {
            f.string()?;
            f.string_map()
        }
        // MetadataIndex: offset, length, name
        0x0d => {
            f.skip(16);
            f.string()
        }
        _ => Ok(()),
    }
}

/// A cursor over a record's body that stops at the first field the body cannot hold: the
/// error is the field's offset and the length it claims. (`string` serves for every field of a
/// 4-byte length and its bytes: strings, byte arrays, maps and arrays.)
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn left(&self) -> u64 {
        (self.body.len() - self.at) as u64
    }

    /// Fixed-size fields of `n` bytes; a body that ends among them is the crate's to report.
    fn skip(&mut self, n: usize) {
        self.at = (self.at + n).min(self.body.len());
    }

    /// A little-endian length of `width` bytes, checked against the bytes after it; `None` when
    /// the body ends first (the crate's to report).
    fn length(&mut self, width: usize) -> Result<Option<u64>, (usize, u64)> {
        if self.left() < width as u64 {
            self.at = self.body.len();
            return Ok(None);
        }
        let mut raw = [0u8; 8];
        raw[..width].copy_from_slice(&self.body[self.at..self.at + width]);
        let claimed = u64::from_le_bytes(raw);
        let field = self.at;
        self.at += width;
        if claimed > self.left() {
            return Err((field, claimed));
        }
        Ok(Some(claimed))
    }

    /// A 4-byte length and that many bytes.
    fn string(&mut self) -> Result<(), (usize, u64)> {
        if let Some(n) = self.length(4)? {
            self.at += n as usize;
        }
        Ok(())
    }

    fn strings(&mut self, n: usize) -> Result<(), (usize, u64)> {
        (0..n).try_for_each(|_| self.string())
    }

    /// An 8-byte length and that many bytes.
    fn long_bytes(&mut self) -> Result<(), (usize, u64)> {
        if let Some(n) = self.length(8)? {
            self.at += n as usize;
        }
        Ok(())
    }

    /// A map of strings to strings: its 4-byte byte length, then keys and values, each within it.
    fn string_map(&mut self) -> Result<(), (usize, u64)> {
        let Some(n) = self.length(4)? else { return Ok(()) };
        let end = self.at + n as usize;
        let mut inner = Fields { body: &self.body[..end], at: self.at };
        while inner.at < end {
            inner.string()?;
        }
        self.at = end;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &[u8]) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s);
        v
    }

    #[test]
    fn records_whose_lengths_fit_pass_and_an_overlong_field_is_found_where_it_is() {
        // a Channel: id, schema id, topic, encoding, metadata {"a": "b"}
        let mut channel = vec![1, 0, 2, 0];
        channel.extend(string(b"/head/pose"));
        channel.extend(string(b"cdr"));
        let map = [string(b"a"), string(b"b")].concat();
        channel.extend(string(&map));
        assert_eq!(overlong_field(0x04, &channel), None);
        // the topic's length set to u32::MAX: found at byte 4 of the body
        let mut bad = channel.clone();
        bad[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(overlong_field(0x04, &bad), Some((4, u64::from(u32::MAX))));
        // a metadata value's length past the map's end, though within the record
        let mut bad = channel.clone();
        bad.extend_from_slice(&[0; 16]);
        let value = channel.len() - 5;
        bad[value..value + 4].copy_from_slice(&9u32.to_le_bytes());
        assert_eq!(overlong_field(0x04, &bad), Some((value, 9)));
        // a record cut short is the crate's to report, not an overlong field
        assert_eq!(overlong_field(0x04, &channel[..6]), None);
        // a ChunkIndex whose compression claims 4 GB, as the fuzzer found
        let mut index = vec![0u8; 32];
        index.extend(string(&[0u8; 16])); // message index offsets
        index.extend([0u8; 8]);
        index.extend(string(b"zstd"));
        index.extend([0u8; 16]);
        assert_eq!(overlong_field(0x08, &index), None);
        let at = 32 + 4 + 16 + 8;
        index[at..at + 4].copy_from_slice(&4_271_733_393u32.to_le_bytes());
        assert_eq!(overlong_field(0x08, &index), Some((at, 4_271_733_393)));
        // unknown opcodes pass
        assert_eq!(overlong_field(0x80, &[0xff; 4]), None);
    }
}
