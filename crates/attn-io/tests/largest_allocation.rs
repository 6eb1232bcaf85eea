//! The largest single allocation a reader asks for, per thread: a corrupt length field must
//! not make a reader ask for gigabytes (where the system refuses, that aborts the process).
// the one unsafe code in attn: a global allocator must be, and this one only passes each call
// to the system's
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use attn_io::poses::{PoseOptions, read_poses};

/// The system allocator, recording the largest request of each thread.
struct Recording;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is passed to the system allocator unchanged; the thread-local cell is
// const-initialised and so allocates nothing itself.
unsafe impl GlobalAlloc for Recording {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LARGEST.try_with(|l| l.set(l.get().max(layout.size())));
        // SAFETY: as the caller's contract with `GlobalAlloc::alloc`
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = LARGEST.try_with(|l| l.set(l.get().max(new_size)));
        // SAFETY: as the caller's contract with `GlobalAlloc::realloc`
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Recording = Recording;

/// The largest single allocation `f` asks for on this thread, and its result.
pub(crate) fn largest<T>(f: impl FnOnce() -> T) -> (usize, T) {
    LARGEST.with(|l| l.set(0));
    let out = f();
    (LARGEST.with(Cell::get), out)
}

/// Found by the libFuzzer target `poses_mcap` (docs/reliability.md), two small MCAPs whose
/// length fields lie; the mcap crate reserved what they claim before reading it, and where the
/// system refuses that (`ulimit -v 3000000`) attn aborted ("memory allocation failed", exit 134):
/// - `summary_string_4gb.mcap` (17 kB): a ChunkIndex in the summary whose compression string
///   claims 4,271,733,393 bytes, and a corrupt chunk. The summary is refused before it is
///   parsed, the messages before the corrupt chunk are read by a scan, and the loss is counted;
/// - `header_string_2gb.mcap` (14 kB): the Header record's profile string claims 2,298,478,608
///   bytes: an error, "the file breaks off before its first message".
#[test]
fn length_fields_that_lie_in_an_mcap_ask_for_no_more_than_the_file() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs");
    for (file, poses) in [("summary_string_4gb.mcap", Some(65)), ("header_string_2gb.mcap", None)] {
        let path = dir.join(file);
        let size = std::fs::metadata(&path).unwrap().len() as usize;
        let (asked, log) = largest(|| read_poses(&path, &PoseOptions::default()));
        match poses {
            Some(n) => {
                let log = log.unwrap().remove(0);
                assert_eq!(log.poses.len(), n, "{file}");
                assert!(log.report.notes.keys().any(|n| n.contains("summary")), "{file}: {}", log.report);
            }
            None => assert!(log.is_err(), "{file}"),
        }
        // the readers' buffers (8 kB reads, a chunk's records) stay within a few times the file
        assert!(asked < 64 * size.max(1 << 16), "{file}: {asked} bytes asked for at once, for a file of {size}");
    }
}

/// The first ChunkIndex record of `mcap`'s summary section: the offset of its compression
/// string's length field.
fn chunk_index_compression_length(mcap: &[u8]) -> usize {
    let footer = mcap.len() - 8 - 29;
    let u64_at = |at: usize| u64::from_le_bytes(mcap[at..at + 8].try_into().unwrap()) as usize;
    let u32_at = |at: usize| u32::from_le_bytes(mcap[at..at + 4].try_into().unwrap()) as usize;
    let mut at = u64_at(footer + 9);
    assert!(at > 0, "the file has a summary");
    while mcap[at] != 0x08 {
        at += 9 + u64_at(at + 1);
        assert!(at < footer, "no ChunkIndex in the summary");
    }
    // the body: four times, the message index offsets (a map), their length, then compression
    let map = at + 9 + 32;
    map + 4 + u32_at(map) + 8
}

/// The same lie in a file that is otherwise whole: the summary is refused before it is parsed,
/// and the pass over the messages checks each record's length fields before the crate parses
/// it (the crate's message reader parses the summary's records too, after the last message),
/// so every message is read and nothing large is asked for.
#[test]
fn a_length_field_that_lies_in_a_whole_files_summary_loses_no_message_and_asks_for_nothing_large() {
    let good = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs/good/poses.mcap");
    let mut data = std::fs::read(&good).unwrap();
    let field = chunk_index_compression_length(&data);
    assert_eq!(&data[field..field + 4], &4u32.to_le_bytes(), "the compression is zstd");
    data[field..field + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("poses.mcap");
    std::fs::write(&path, &data).unwrap();
    let expected = read_poses(&good, &PoseOptions::default()).unwrap().remove(0).poses.len();
    let (asked, log) = largest(|| read_poses(&path, &PoseOptions::default()));
    let log = log.unwrap().remove(0);
    assert_eq!(log.poses.len(), expected);
    assert!(asked < 64 * data.len().max(1 << 16), "{asked} bytes asked for at once, for a file of {}", data.len());
}

/// A record in the data section whose length claims 120 MB, in a file of a few kB: the pass over
/// the messages refuses the read it asks for (more than the file has left) before the reader's
/// buffer grows to it. The stable mutation harness met this one within its 1 GiB bound.
#[test]
fn a_data_record_that_claims_more_than_the_file_asks_for_nothing_large() {
    let good = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs/good/poses.mcap");
    let mut data = std::fs::read(&good).unwrap();
    // the record after the magic and the Header record
    let header_len = u64::from_le_bytes(data[9..17].try_into().unwrap()) as usize;
    let at = 8 + 9 + header_len;
    data[at + 1..at + 9].copy_from_slice(&120_000_000u64.to_le_bytes());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("poses.mcap");
    std::fs::write(&path, &data).unwrap();
    let (asked, log) = largest(|| read_poses(&path, &PoseOptions::default()));
    match log {
        // the summary's index reaches the chunks; the scan's loss is counted
        Ok(logs) => assert!(!logs[0].report.notes.is_empty() || !logs[0].poses.is_empty()),
        Err(e) => assert!(e.to_string().contains("left"), "{e}"),
    }
    assert!(asked < 64 * data.len().max(1 << 16), "{asked} bytes asked for at once, for a file of {}", data.len());
}
