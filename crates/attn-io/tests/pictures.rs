//! The pictures decode as PNGs of the stated size, are not blank, and show the ramp's ends
//! where the map is coldest and hottest.

use attn_core::tracker::{TargetState, TargetSummary};
use attn_io::render::{Pictures, Viewpoint, render, viridis};
use attn_io::write::{TrackRow, TrackTable};

/// Width, height and RGB pixels of a PNG.
fn decode(path: &std::path::Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let pixels = buf[..info.buffer_size()].chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width, info.height, pixels)
}

#[test]
fn pictures_show_the_map_on_the_viridis_ramp() {
    // a 2 × 2 m desk at z = 0.75, attention 0 except a hot patch around x = 2, y = 0.5
    let mut points = Vec::new();
    let mut attention = Vec::new();
    for i in 0..80 {
        for j in 0..80 {
            let (x, y) = (1.0 + i as f32 * 0.025, -1.0 + j as f32 * 0.025);
            points.push([x, y, 0.75]);
            let hot = (x - 2.0).abs() < 0.1 && (y - 0.5).abs() < 0.1;
            attention.push(if hot { 1.0 + (y - 0.5).abs() } else { 0.0 });
        }
    }
    let names = vec!["patch".to_owned(), "none".to_owned()];
    let rows = (0..300u64)
        .map(|k| {
            let on = (k / 50) % 2 == 0;
            TrackRow {
                timestamp_ns: 1_000_000_000 + k * 33_333_333,
                target: if on { "patch".into() } else { "none".into() },
                confidence: 0.9,
                state: "ok".into(),
                posterior: if on { vec![0.9, 0.1] } else { vec![0.1, 0.9] },
            }
        })
        .collect();
    let track = TrackTable { names, rows };
    let targets = vec![TargetSummary {
        name: "patch".into(),
        state: TargetState::Discovered,
        first_view_s: Some(0.0),
        first_attended_s: Some(0.0),
        dwell_s: 5.0,
        visits: 3,
        share: 0.5,
    }];
    let dir = tempfile::tempdir().unwrap();
    let p = Pictures {
        points: &points,
        attention: &attention,
        model: None,
        track: &track,
        targets: &targets,
        none_s: 5.0,
        view: Some(Viewpoint { position: [0.0, 0.0, 1.5], forward: [1.0, 0.0, -0.4] }),
        labels: None,
    };
    let written = render(dir.path(), &p).unwrap();
    let names: Vec<String> = written.iter().map(|w| w.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["map_top.png", "map_view.png", "timeline.png", "dwell.png"]);
    for file in &written {
        let (w, h, pixels) = decode(file);
        assert!(w >= 800 && h >= 150, "{}: {w}×{h}", file.display());
        let distinct: std::collections::HashSet<[u8; 3]> = pixels.iter().copied().collect();
        assert!(distinct.len() > 8, "{} is nearly blank: {} colours", file.display(), distinct.len());
    }
    // the map pictures: the coldest points in viridis(0), the hottest in viridis(1)
    for file in &written[..2] {
        let (_, _, pixels) = decode(file);
        let count = |c: [u8; 3]| pixels.iter().filter(|p| **p == c).count();
        assert!(count(viridis(0.0)) > 500, "{}: cold points", file.display());
        assert!(count(viridis(1.0)) > 0, "{}: the hottest point", file.display());
    }
    // seen from the mean head pose, the hot patch (at +y: left of the line of sight) is left of
    // the middle
    let (w, h, pixels) = decode(&written[1]);
    let hot: Vec<(u32, u32)> =
        (0..w * h).filter(|&i| pixels[i as usize] == viridis(1.0)).map(|i| (i % w, i / w)).collect();
    let mean_x = hot.iter().map(|p| f64::from(p.0)).sum::<f64>() / hot.len() as f64;
    assert!(mean_x < f64::from(w) / 2.0, "the patch at +y is left in the picture: x {mean_x}");
}
