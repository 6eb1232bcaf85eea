//! What the fuzz targets share: attn's readers take paths (they choose the format by content,
//! then by extension), so each input is written to a file of the target's own in a temporary
//! folder and read from there.

use std::path::PathBuf;

/// Writes `data` to a file named `name` in this process's folder under the temporary directory
/// (in memory where /dev/shm exists) and returns its path.
pub fn as_file(name: &str, data: &[u8]) -> PathBuf {
    let base = if std::path::Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    let dir = base.join(format!("attn-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join(name);
    std::fs::write(&path, data).expect("a temporary file");
    path
}

/// The first byte chooses among `names` (the file name, and so the extension and the reader),
/// the rest is the file.
pub fn split<'a>(data: &'a [u8], names: &[&'static str]) -> Option<(&'static str, &'a [u8])> {
    let (&first, rest) = data.split_first()?;
    Some((names[first as usize % names.len()], rest))
}
