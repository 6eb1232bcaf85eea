//! What a file holds, by its first bytes, before its extension: an MCAP log named `.bin`, a PLY
//! named `.dat` or a rosbag2 SQLite bag are recognised whatever their names.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// MCAP's magic (the MCAP specification, "Magic").
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// SQLite's header string (sqlite.org, "Database File Format", 1.3.1).
const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";
/// Zstandard's frame magic (RFC 8878, 3.1.1) and LZ4's (the LZ4 frame format).
const ZSTD_MAGIC: &[u8] = &[0x28, 0xB5, 0x2F, 0xFD];
const LZ4_MAGIC: &[u8] = &[0x04, 0x22, 0x4D, 0x18];

/// The format of `path` as a lower-case extension: `mcap`, `db3` (a SQLite database: rosbag2's
/// SQLite storage), `ply` or `pcd` when the content says so, else the file's own extension, or
/// for a file without one its text header ([`text_format`]). A zstd or LZ4 compressed file is
/// an error saying how to decompress it.
///
/// # Errors
/// [`Error::Read`] when the file cannot be opened; [`Error::Unsupported`] for compressed files
/// and unrecognised ones without an extension.
pub fn format_of(path: &Path) -> Result<String> {
    let mut head = Vec::with_capacity(16);
    std::fs::File::open(path).and_then(|f| f.take(16).read_to_end(&mut head)).map_err(|e| Error::read(path, e))?;
    let compressed = |tool: &str| Error::Unsupported {
        path: path.to_path_buf(),
        reason: format!(
            "a {tool}-compressed file that is not a compressed MCAP; decompress it first (`{tool} -d FILE`), then read \
             the result"
        ),
    };
    let by_content = if head.starts_with(MCAP_MAGIC) {
        Some("mcap")
    } else if head.starts_with(SQLITE_MAGIC) {
        // rosbag2's SQLite storage
        Some("db3")
    } else if head.starts_with(b"ply\n") || head.starts_with(b"ply\r\n") {
        Some("ply")
    } else if head.starts_with(b"# .PCD") {
        Some("pcd")
    } else if head.starts_with(b"glTF") {
        // binary glTF's magic (glTF 2.0, "GLB File Format Specification")
        Some("glb")
    } else if head.starts_with(ZSTD_MAGIC) {
        // a whole file compressed (log.mcap.zst): an MCAP inside is read, anything else is an error
        return if decompressed_head(path, "zstd")?.starts_with(MCAP_MAGIC) {
            Ok("mcap.zst".to_owned())
        } else {
            Err(compressed("zstd"))
        };
    } else if head.starts_with(LZ4_MAGIC) {
        return if decompressed_head(path, "lz4")?.starts_with(MCAP_MAGIC) {
            Ok("mcap.lz4".to_owned())
        } else {
            Err(compressed("lz4"))
        };
    } else {
        None
    };
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    Ok(match (by_content, extension) {
        (Some(f), _) => f.to_owned(),
        (None, Some(e)) => e,
        (None, None) => text_format(path)?.to_owned(),
    })
}

/// The first bytes of a zstd- or LZ4-compressed file, decompressed.
fn decompressed_head(path: &Path, tool: &str) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut head = Vec::with_capacity(16);
    let read = match tool {
        "zstd" => zstd::stream::read::Decoder::new(file).and_then(|d| d.take(16).read_to_end(&mut head)),
        _ => lz4::Decoder::new(file).and_then(|d| d.take(16).read_to_end(&mut head)),
    };
    // a corrupt stream is not an MCAP: the caller says what the file is
    let _ = read;
    Ok(head)
}

/// Decompresses a whole zstd- or LZ4-compressed MCAP (`format_of`'s `mcap.zst` / `mcap.lz4`)
/// into a temporary file, which the caller reads and removes.
///
/// # Errors
/// [`Error::Read`] for a corrupt stream, [`Error::Write`] when the temporary file cannot be
/// written.
pub fn decompress_to_temp(path: &Path, format: &str) -> Result<std::path::PathBuf> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let unique = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let out = std::env::temp_dir().join(format!("attn-{}-{unique}.mcap", std::process::id()));
    let mut sink = std::fs::File::create(&out).map_err(|e| Error::write(&out, e))?;
    let copied = match format {
        "mcap.zst" => zstd::stream::read::Decoder::new(file).and_then(|mut d| std::io::copy(&mut d, &mut sink)),
        _ => lz4::Decoder::new(file).and_then(|mut d| std::io::copy(&mut d, &mut sink)),
    };
    if let Err(e) = copied {
        let _ = std::fs::remove_file(&out);
        return Err(Error::read(path, e));
    }
    Ok(out)
}

/// A file without an extension whose content is no binary format: a CSV by its header (an
/// OpenFace or pose-table header), JSON lines by a first `{`; otherwise an error that says what
/// was looked for.
fn text_format(path: &Path) -> Result<&'static str> {
    use std::io::BufRead;
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut first = String::new();
    // a binary file is not UTF-8: read_line fails, and nothing is recognised
    let _ = std::io::BufReader::new(file).take(64 * 1024).read_line(&mut first);
    let line = first.trim_start_matches('\u{feff}').trim();
    if line.starts_with('{') {
        return Ok("jsonl");
    }
    if line.contains(',') && (line.contains("timestamp_ns") || line.contains("pose_Tx")) {
        return Ok("csv");
    }
    Err(Error::Unsupported {
        path: path.to_path_buf(),
        reason: "a file without an extension whose content attn does not recognise: not MCAP, PLY or PCD (by their \
                 first bytes), nor a pose CSV (a header with `timestamp_ns` or OpenFace's `pose_Tx`) or JSON lines; \
                 name it .mcap, .csv, .jsonl, .ply, .pcd or .xyz"
            .to_owned(),
    })
}

/// The storage files of a rosbag2 bag folder (one with `metadata.yaml`, as `ros2 bag record`
/// leaves it), in recording order: split files end in `_<n>` before the extension. MCAP and
/// SQLite storage.
///
/// # Errors
/// [`Error::Unsupported`] for a folder without `metadata.yaml` or without storage files;
/// [`Error::Read`] when it cannot be listed.
pub fn bag_files(dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    if !dir.join("metadata.yaml").is_file() {
        return Err(Error::Unsupported {
            path: dir.to_path_buf(),
            reason: "a folder that is not a rosbag2 bag (it has no metadata.yaml); give a file".to_owned(),
        });
    }
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::read(dir, e))? {
        let path = entry.map_err(|e| Error::read(dir, e))?.path();
        if !path.is_file() || path.file_name().is_some_and(|n| n == "metadata.yaml") {
            continue;
        }
        if matches!(format_of(&path)?.as_str(), "mcap" | "db3") {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(Error::Unsupported {
            path: dir.to_path_buf(),
            reason: "a rosbag2 bag folder without storage files (MCAP or SQLite)".to_owned(),
        });
    }
    // recording order: the split index `_<n>` before the extension, then the name
    let split = |p: &Path| -> u64 {
        let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        stem.rsplit_once('_').and_then(|(_, n)| n.parse().ok()).unwrap_or(0)
    };
    files.sort_by(|a, b| split(a).cmp(&split(b)).then_with(|| a.cmp(b)));
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_decides_before_the_extension() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.path().join(name);
            std::fs::write(&p, bytes).unwrap();
            p
        };
        assert_eq!(format_of(&write("log.bin", b"\x89MCAP0\r\n\x01rest")).unwrap(), "mcap");
        assert_eq!(format_of(&write("bag_0", b"SQLite format 3\0....")).unwrap(), "db3");
        assert_eq!(format_of(&write("scan.dat", b"ply\nformat ascii 1.0\n")).unwrap(), "ply");
        assert_eq!(format_of(&write("room.txt", b"# .PCD v0.7\n")).unwrap(), "pcd");
        assert_eq!(format_of(&write("poses.CSV", b"timestamp_ns,x\n")).unwrap(), "csv");
        assert_eq!(format_of(&write("empty.xyz", b"")).unwrap(), "xyz");
        let err = format_of(&write("log.mcap.zst", &[0x28, 0xB5, 0x2F, 0xFD, 0])).unwrap_err().to_string();
        assert!(err.contains("zstd -d"), "{err}");
        assert!(format_of(&dir.path().join("missing.mcap")).is_err());
        // no extension: a text header decides, or the error says what was looked for
        assert_eq!(format_of(&write("face", b"frame, face_id, timestamp, pose_Tx\n")).unwrap(), "csv");
        assert_eq!(format_of(&write("table", b"timestamp_ns,x,y,z,qx,qy,qz,qw\n")).unwrap(), "csv");
        assert_eq!(format_of(&write("lines", b"{\"timestamp_ns\": 0}\n")).unwrap(), "jsonl");
        let err = format_of(&write("notes", b"hello world\n")).unwrap_err().to_string();
        assert!(err.contains("without an extension") && err.contains("name it .mcap"), "{err}");
    }
}
