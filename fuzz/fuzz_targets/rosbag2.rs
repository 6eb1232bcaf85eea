//! rosbag2 SQLite bags (`.db3`): SQLite's pages, rosbag2's tables and the CDR messages in them.
#![no_main]

use attn_io::poses::{PoseOptions, read_poses};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = read_poses(&attn_fuzz::as_file("bag.db3", data), &PoseOptions::default());
});
