//! `manifest.json`: the last file a command writes into its output folder, listing every output
//! with its size and BLAKE3 hash. A folder with a manifest whose files all match is a whole set
//! of outputs; one without a manifest, or with a file that differs, is not (a run stopped
//! mid-write, a file edited or truncated since). [`verify`] is what a reader of the set checks.

use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result};

/// The name of the manifest in an output folder.
pub const MANIFEST: &str = "manifest.json";

/// One output file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ManifestEntry {
    /// Its name in the folder (a folder of outputs, such as heat maps, is listed file by file
    /// as `folder/name`).
    pub file: String,
    /// Its size, bytes.
    pub bytes: u64,
    /// Its BLAKE3 hash, hex.
    pub blake3: String,
}

/// An output folder's manifest.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The attn that wrote the set.
    pub attn_version: String,
    /// The outputs, in the order they were written.
    pub files: Vec<ManifestEntry>,
}

fn entry(dir: &Path, path: &Path) -> Result<ManifestEntry> {
    let mut hasher = blake3::Hasher::new();
    let bytes = hash_file(&mut hasher, path)?;
    let file = path.strip_prefix(dir).unwrap_or(path).to_string_lossy().replace('\\', "/");
    Ok(ManifestEntry { file, bytes, blake3: hasher.finalize().to_hex().to_string() })
}

/// Feeds a file's bytes to `hasher` a megabyte at a time (an output may be hundreds of
/// megabytes); returns how many there were.
pub(crate) fn hash_file(hasher: &mut blake3::Hasher, path: &Path) -> Result<u64> {
    use std::io::Read;
    let mut file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut buffer = vec![0u8; 1 << 20];
    let mut total = 0u64;
    loop {
        let n = file.read(&mut buffer).map_err(|e| Error::read(path, e))?;
        if n == 0 {
            return Ok(total);
        }
        hasher.update(&buffer[..n]);
        total += n as u64;
    }
}

/// The files of `path`: itself, or a folder's files (sorted by path, recursively).
pub(crate) fn files_of(path: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    if !path.is_dir() {
        out.push(path.to_path_buf());
        return Ok(());
    }
    let mut children: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| Error::read(path, e))?
        .map(|e| e.map(|e| e.path()).map_err(|e| Error::read(path, e)))
        .collect::<Result<_>>()?;
    children.sort();
    for c in children {
        files_of(&c, out)?;
    }
    Ok(())
}

/// Writes `dir/manifest.json` listing `written` (files or folders in `dir`), through a staging
/// file renamed into place. Call it last, once every output is in place.
///
/// # Errors
/// [`Error::Read`] for an output that cannot be read back, [`Error::Write`].
pub fn write(dir: &Path, written: &[PathBuf]) -> Result<PathBuf> {
    let mut files = Vec::new();
    for w in written.iter().filter(|w| w.file_name().is_none_or(|n| n != MANIFEST)) {
        files_of(w, &mut files)?;
    }
    let entries = files.iter().map(|f| entry(dir, f)).collect::<Result<Vec<_>>>()?;
    let manifest = Manifest { attn_version: env!("CARGO_PKG_VERSION").to_owned(), files: entries };
    let path = dir.join(MANIFEST);
    let staged = dir.join(format!(".{MANIFEST}.{}", std::process::id()));
    crate::write::write_json(&staged, &manifest)?;
    std::fs::rename(&staged, &path).map_err(|e| Error::write(&path, e))?;
    Ok(path)
}

/// Checks that `dir` holds a whole set of outputs: its manifest is there and every file it
/// lists has the listed size and hash.
///
/// # Errors
/// [`Error::Empty`] without a manifest (the set was not finished), [`Error::Parse`] for a
/// manifest that does not parse, or naming the first file that is missing or differs.
pub fn verify(dir: &Path) -> Result<Manifest> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|_| Error::Empty {
        path: path.clone(),
        what: "no manifest.json: the outputs were not finished (a run stopped before its end?)".into(),
    })?;
    let manifest: Manifest = serde_json::from_str(&text)
        .map_err(|e| Error::parse(&path, Place::Line(e.line() as u64), crate::error::serde_message(&e)))?;
    for e in &manifest.files {
        let file = dir.join(&e.file);
        let found = entry(dir, &file).map_err(|_| {
            Error::parse(
                &path,
                Place::Header,
                format!("{} is listed but missing: the set of outputs is not whole", e.file),
            )
        })?;
        if found.bytes != e.bytes || found.blake3 != e.blake3 {
            return Err(Error::parse(
                &path,
                Place::Header,
                format!(
                    "{} differs from what was written ({} bytes, listed {}): changed or cut since",
                    e.file, found.bytes, e.bytes
                ),
            ));
        }
    }
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_whole_set_verifies_and_any_change_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("track.csv");
        std::fs::write(&a, "timestamp_ns,target\n1,left\n").unwrap();
        let maps = dir.path().join("heatmaps");
        std::fs::create_dir(&maps).unwrap();
        std::fs::write(maps.join("0001.png"), [1u8, 2, 3]).unwrap();
        assert!(matches!(verify(dir.path()), Err(Error::Empty { .. })), "no manifest yet");
        write(dir.path(), &[a.clone(), maps.clone()]).unwrap();
        let m = verify(dir.path()).unwrap();
        let names: Vec<&str> = m.files.iter().map(|f| f.file.as_str()).collect();
        assert_eq!(names, ["track.csv", "heatmaps/0001.png"]);
        assert_eq!(m.files[0].bytes, 27);
        assert_eq!(m.files[0].blake3, blake3::hash(b"timestamp_ns,target\n1,left\n").to_hex().to_string());
        // cut a file (same prefix, fewer bytes): named
        std::fs::write(&a, "timestamp_ns,target\n").unwrap();
        let e = verify(dir.path()).unwrap_err().to_string();
        assert!(e.contains("track.csv differs"), "{e}");
        // a file of the same size but other bytes: named too
        std::fs::write(&a, "timestamp_ns,target\n1,rite\n").unwrap();
        assert!(verify(dir.path()).unwrap_err().to_string().contains("track.csv"));
        std::fs::write(&a, "timestamp_ns,target\n1,left\n").unwrap();
        std::fs::remove_file(maps.join("0001.png")).unwrap();
        assert!(verify(dir.path()).unwrap_err().to_string().contains("heatmaps/0001.png is listed but missing"));
    }
}
