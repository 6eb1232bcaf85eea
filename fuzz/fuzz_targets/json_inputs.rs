//! targets.json and model.json; the first byte picks which.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((name, file)) = attn_fuzz::split(data, &["targets.json", "model.json"]) else { return };
    let path = attn_fuzz::as_file(name, file);
    if name == "targets.json" {
        let _ = attn_io::targets::read_targets(&path);
    } else {
        let _ = attn_io::pipeline::read_model(&path);
    }
});
