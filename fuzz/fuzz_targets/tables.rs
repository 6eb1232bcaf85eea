//! labels.csv, track.csv and a screen calibration; the first byte picks which.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((name, file)) = attn_fuzz::split(data, &["labels.csv", "track.csv", "calibration.csv"]) else { return };
    let path = attn_fuzz::as_file(name, file);
    let _ = match name {
        "labels.csv" => attn_io::write::read_labels(&path).map(|_| ()),
        "track.csv" => attn_io::write::read_track(&path).map(|_| ()),
        _ => attn_io::screen::read_calibration(&path).map(|_| ()),
    };
});
