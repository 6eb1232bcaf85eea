//! Mutation fuzzing of every reader (issue 17), on the stable toolchain: seed files of each
//! format (the committed good session, the reference ROS 2 bag, and files the writers make here)
//! are mutated at random — bits flipped, bytes set to the values parsers trip on, cut, ranges
//! repeated, deleted or filled with noise, numbers replaced by huge, negative or NaN ones — and
//! each mutant is read. A reader must return (a value or an error) within a bound, and never
//! panic. Deterministic for a seed; `ATTN_FUZZ_ITERATIONS` (default 150 per seed file) and
//! `ATTN_FUZZ_SEED` run it longer or elsewhere (docs/reliability.md records the long runs).
//!
//! Why not cargo-fuzz: libFuzzer needs the nightly toolchain and the cargo-fuzz binary, which
//! the test command cannot assume on a clean machine; this harness runs in `cargo test`.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use attn_io::poses::{PoseOptions, read_poses};

use crate::util::{reference, turning_head, write_sqlite_bag};

/// The largest single allocation a reader may ask for on one small mutant: the MCAP reader's
/// record limit. (Tighter, 64 times the file, fails on a chunk whose uncompressed size claims
/// 738 MB: the mcap crate reserves it before it decompresses; docs/reliability.md.)
const MEMORY_BOUND: usize = attn_io::mcap::RECORD_LIMIT;

/// The longest a reader may take on one small mutant.
const BOUND: Duration = Duration::from_secs(10);

/// xorshift64*: a reproducible stream without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One random mutation of `data`.
fn mutate(data: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut d = data.to_vec();
    if d.is_empty() {
        return vec![rng.next() as u8];
    }
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let at = rng.below(d.len());
        let last = d.len() - 1;
        match rng.below(8) {
            0 => d[at.min(last)] ^= 1 << rng.below(8),
            1 => {
                const TRIP: [u8; 10] = [0, 0xff, 0x7f, 0x80, b'-', b'9', b',', b'\n', b'e', b'.'];
                d[at.min(last)] = TRIP[rng.below(TRIP.len())];
            }
            2 => d.truncate(at),
            3 => {
                let n = rng.below(64).min(d.len() - at.min(d.len()));
                let piece: Vec<u8> = d[at..at + n].to_vec();
                let to = rng.below(d.len());
                d.splice(to..to, piece);
            }
            4 => {
                let n = rng.below(64).min(d.len() - at.min(d.len()));
                d.drain(at..at + n);
            }
            5 => {
                let noise: Vec<u8> = (0..rng.below(32)).map(|_| rng.next() as u8).collect();
                d.splice(at..at, noise);
            }
            6 => {
                // a number in text replaced by one a parser may not expect
                const NUMBERS: [&[u8]; 7] =
                    [b"1e308", b"-1e308", b"NaN", b"-0", b"18446744073709551616", b"inf", b"-5"];
                if let Some(start) = d[at..].iter().position(u8::is_ascii_digit).map(|p| p + at) {
                    let end = d[start..]
                        .iter()
                        .position(|b| !b.is_ascii_digit() && *b != b'.')
                        .map_or(d.len(), |p| p + start);
                    d.splice(start..end, NUMBERS[rng.below(NUMBERS.len())].iter().copied());
                }
            }
            _ => {
                // a 4-byte little-endian length or count set huge
                if d.len() >= at + 4 {
                    d[at..at + 4].copy_from_slice(&(u32::MAX - rng.below(16) as u32).to_le_bytes());
                }
            }
        }
        if d.is_empty() {
            break;
        }
    }
    d
}

/// Reads every mutant of `seed` with `read`; returns how many were read without an error.
fn fuzz(name: &str, seed: &Path, iterations: usize, rng: &mut Rng, read: &dyn Fn(&Path) -> bool) -> usize {
    let data = std::fs::read(seed).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // the mutant keeps the seed's name: readers choose the format by content, then extension
    let file = dir.path().join(seed.file_name().unwrap());
    let mut ok = 0;
    for i in 0..iterations {
        let mutant = mutate(&data, rng);
        std::fs::write(&file, &mutant).unwrap();
        let start = Instant::now();
        let (asked, result) = crate::largest_allocation::largest(|| catch_unwind(AssertUnwindSafe(|| read(&file))));
        let took = start.elapsed();
        if result.is_err() {
            let keep = std::env::temp_dir().join(format!("attn-fuzz-crash-{name}-{i}"));
            std::fs::write(&keep, &mutant).unwrap();
            panic!("{name}: mutant {i} panicked the reader (kept as {})", keep.display());
        }
        assert!(took < BOUND, "{name}: mutant {i} took {took:?}");
        // a length field that lies must not make a reader ask for more than MEMORY_BOUND at once
        if asked > MEMORY_BOUND {
            let keep = std::env::temp_dir().join(format!("attn-fuzz-memory-{name}-{i}"));
            std::fs::write(&keep, &mutant).unwrap();
            // (the test's panic hook is silent: say it first)
            let message = format!("{name}: mutant {i} asked for {asked} bytes at once (kept as {})", keep.display());
            eprintln!("{message}");
            panic!("{message}");
        }
        ok += usize::from(result.unwrap_or(false));
    }
    ok
}

fn seeds(dir: &Path) -> Vec<(&'static str, PathBuf)> {
    let good = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs/good");
    let poses = turning_head(120);
    let w = |name: &str| dir.join(name);
    attn_io::write::write_tf_chain(&w("tf.mcap"), "world", "base", "head", &poses).unwrap();
    // a rosbag2 SQLite bag of 40 PoseStamped messages
    attn_io::write::write_pose_stamped(&w("head.mcap"), "/head/pose", "world", &poses[..40], 0).unwrap();
    write_sqlite_bag(&w("head.mcap"), &w("bag.db3"));
    attn_io::poses::write_pose_jsonl(&w("poses.jsonl"), &poses, attn_core::HeadAxes::Optical).unwrap();
    attn_io::write::write_openface_csv(&w("openface.csv"), &poses, &nalgebra::Isometry3::identity()).unwrap();
    let points: Vec<[f32; 3]> = (0..300).map(|i| [i as f32 * 0.01, (i % 7) as f32 * 0.1, 1.0]).collect();
    let mut pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 300\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 300\nDATA binary\n".as_bytes().to_vec();
    pcd.extend(points.iter().flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes())));
    std::fs::write(w("binary.pcd"), pcd).unwrap();
    let mut ascii = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 300\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 300\nDATA ascii\n".to_owned();
    ascii += &points.iter().map(|p| format!("{} {} {}\n", p[0], p[1], p[2])).collect::<String>();
    std::fs::write(w("ascii.pcd"), ascii).unwrap();
    std::fs::write(
        w("scene.xyz"),
        points.iter().map(|p| format!("{} {} {} 10 20 30\n", p[0], p[1], p[2])).collect::<String>(),
    )
    .unwrap();
    attn_io::cloud::write_ply(&w("binary.ply"), &points, None).unwrap();
    let weights = vec![1.0f32; points.len()];
    let params = attn_core::GmmParams::new(attn_core::Components::Fixed(2));
    let model = attn_core::fit_gmm(&points, &weights, &params).unwrap();
    attn_io::write::write_json(&w("model.json"), &model).unwrap();
    std::fs::write(w("calib.csv"), "x_px,y_px,start_s,end_s\n192,108,1,3\n960,540,3,5\n1728,972,5,7\n").unwrap();
    std::fs::write(
        w("track.csv"),
        "timestamp_ns,time_s,target,confidence,state,p_left,p_none\n1000,0,left,0.9,ok,0.9,0.1\n2000,0.000001,,0,no_pose,0,0\n",
    )
    .unwrap();
    vec![
        ("pose mcap", good.join("poses.mcap")),
        ("rosbag2 db3", w("bag.db3")),
        ("pose reference mcap", reference("ros2_reference.mcap")),
        ("tf mcap", w("tf.mcap")),
        ("pose csv", good.join("poses.csv")),
        ("pose jsonl", w("poses.jsonl")),
        ("openface csv", w("openface.csv")),
        ("ply binary", w("binary.ply")),
        ("ply (good scene)", good.join("scene.ply")),
        ("pcd binary", w("binary.pcd")),
        ("pcd ascii", w("ascii.pcd")),
        ("xyz", w("scene.xyz")),
        ("targets json", good.join("targets.json")),
        ("model json", w("model.json")),
        ("labels csv", good.join("labels.csv")),
        ("track csv", w("track.csv")),
        ("calibration csv", w("calib.csv")),
    ]
}

#[test]
fn no_reader_panics_or_hangs_on_mutated_files() {
    let iterations: usize = std::env::var("ATTN_FUZZ_ITERATIONS").ok().and_then(|s| s.parse().ok()).unwrap_or(150);
    let seed: u64 = std::env::var("ATTN_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(17);
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(seed.max(1));
    // a panic is caught and reported by `fuzz`; the default hook would print each one
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut lines = Vec::new();
    let mut totals = Vec::new();
    for (name, seed) in seeds(dir.path()) {
        let read = |p: &Path| -> bool {
            match name {
                "tf mcap" => read_poses(p, &PoseOptions { frame: Some("head".into()), ..Default::default() }).is_ok(),
                n if n.contains("mcap")
                    || n == "pose csv"
                    || n.contains("jsonl")
                    || n.starts_with("openface")
                    || n.contains("db3") =>
                {
                    read_poses(p, &PoseOptions::default()).is_ok()
                }
                n if n.starts_with("ply") || n.starts_with("pcd") || n == "xyz" => {
                    let r = attn_io::cloud::read_cloud(p);
                    if std::env::var("ATTN_FUZZ_SHOW").is_ok_and(|v| v == n)
                        && let Err(e) = &r
                    {
                        eprintln!("{e}");
                    }
                    r.is_ok()
                }
                "targets json" => attn_io::targets::read_targets(p).is_ok(),
                "model json" => attn_io::pipeline::read_model(p).is_ok(),
                "labels csv" => attn_io::write::read_labels(p).is_ok(),
                "track csv" => attn_io::write::read_track(p).is_ok(),
                "calibration csv" => attn_io::screen::read_calibration(p).is_ok(),
                other => unreachable!("{other}"),
            }
        };
        let ok = fuzz(name, &seed, iterations, &mut rng, &read);
        lines.push(format!("{name}: {iterations} mutants, {ok} read, {} refused", iterations - ok));
        totals.push((ok, iterations));
    }
    std::panic::set_hook(hook);
    eprintln!("{}", lines.join("\n"));
    // the harness reaches both outcomes: some mutants still read, others are refused
    let (read, refused) = totals.iter().fold((0, 0), |(a, b), (ok, n)| (a + ok, b + n - ok));
    assert!(read > 0 && refused > 0, "{lines:#?}");
}

/// The seed corpora of the libFuzzer targets in `fuzz/` (docs/reliability.md): with
/// `ATTN_FUZZ_CORPUS=DIR`, the seed files above are written to `DIR/<target>/`, prefixed by the
/// byte with which the target picks the format, the pose tables and labels cut to their first
/// 40 lines.
/// Without it, nothing is written; the mapping is checked either way.
#[test]
fn the_seed_files_map_onto_the_libfuzzer_targets() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::env::var_os("ATTN_FUZZ_CORPUS").map(PathBuf::from);
    for (name, seed) in seeds(dir.path()) {
        // (target, the byte that picks the format; None for a target of one format)
        let (target, pick): (&str, Option<u8>) = match name {
            n if n.contains("mcap") => ("poses_mcap", None),
            "rosbag2 db3" => ("rosbag2", None),
            "pose csv" => ("poses_text", Some(0)),
            "pose jsonl" => ("poses_text", Some(1)),
            "openface csv" => ("poses_text", Some(2)),
            n if n.starts_with("ply") => ("cloud", Some(0)),
            n if n.starts_with("pcd") => ("cloud", Some(1)),
            "xyz" => ("cloud", Some(2)),
            "targets json" => ("json_inputs", Some(0)),
            "model json" => ("json_inputs", Some(1)),
            "labels csv" => ("tables", Some(0)),
            "track csv" => ("tables", Some(1)),
            "calibration csv" => ("tables", Some(2)),
            other => panic!("{other}: no fuzz target reads it"),
        };
        let Some(out) = &out else { continue };
        let mut data = std::fs::read(&seed).unwrap();
        // the long tables cut to a header and some rows (a cloud's header counts its points)
        if matches!(name, "pose csv" | "pose jsonl" | "openface csv" | "labels csv") {
            let cut = data.iter().enumerate().filter(|(_, b)| **b == b'\n').nth(39).map_or(data.len(), |(i, _)| i + 1);
            data.truncate(cut);
        }
        let mut file: Vec<u8> = pick.into_iter().collect();
        file.extend_from_slice(&data);
        let folder = out.join(target);
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join(name.replace([' ', '(', ')'], "_")), file).unwrap();
    }
}
