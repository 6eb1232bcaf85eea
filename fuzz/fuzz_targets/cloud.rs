//! Scene clouds: PLY (ascii and binary), PCD (ascii, binary, binary_compressed), XYZ; the first
//! byte picks the extension.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((name, file)) = attn_fuzz::split(data, &["scene.ply", "scene.pcd", "scene.xyz"]) else { return };
    let _ = attn_io::cloud::read_cloud(&attn_fuzz::as_file(name, file));
});
