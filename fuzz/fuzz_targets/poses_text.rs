//! Pose tables (CSV and JSON lines) and OpenFace CSVs; the first byte picks the extension.
#![no_main]

use attn_io::poses::{PoseOptions, read_poses};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((name, file)) = attn_fuzz::split(data, &["poses.csv", "poses.jsonl", "openface.csv"]) else { return };
    let _ = read_poses(&attn_fuzz::as_file(name, file), &PoseOptions::default());
});
