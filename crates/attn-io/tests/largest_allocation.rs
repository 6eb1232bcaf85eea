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
fn largest<T>(f: impl FnOnce() -> T) -> (usize, T) {
    LARGEST.with(|l| l.set(0));
    let out = f();
    (LARGEST.with(Cell::get), out)
}

/// Found by the libFuzzer target `poses_mcap` (docs/reliability.md): a 17 kB MCAP whose
/// summary holds a ChunkIndex record with a compression string that claims 4,271,733,393
/// bytes. The mcap crate reserved that much before reading it: under `ulimit -v 3000000` attn
/// aborted ("memory allocation failed", exit 134). The summary's length fields are now checked
/// first: the summary is refused, the messages are read by a scan, and the loss is counted.
#[test]
fn a_length_field_that_lies_in_an_mcap_summary_asks_for_no_more_than_the_file() {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs/summary_string_4gb.mcap");
    let size = std::fs::metadata(&path).unwrap().len() as usize;
    let (asked, log) = largest(|| read_poses(&path, &PoseOptions::default()));
    let log = log.unwrap().remove(0);
    assert_eq!(log.poses.len(), 65);
    assert!(log.report.notes.keys().any(|n| n.contains("summary")), "{}", log.report);
    // the readers' buffers (8 kB reads, a chunk's records) stay within a few times the file
    assert!(asked < 64 * size.max(1 << 16), "{asked} bytes asked for at once, for a file of {size}");
}
