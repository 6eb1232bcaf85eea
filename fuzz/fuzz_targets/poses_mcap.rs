//! MCAP pose logs: PoseStamped, TransformStamped, TF trees (CDR), Foxglove protobuf and JSON.
#![no_main]

use attn_io::poses::{PoseOptions, read_poses};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = attn_fuzz::as_file("poses.mcap", data);
    // a pose topic chosen by itself, and a head frame in a TF tree
    let _ = read_poses(&path, &PoseOptions::default());
    let _ = read_poses(&path, &PoseOptions { frame: Some("head".into()), ..Default::default() });
});
