//! Simulates `office`, runs the protocol and prints the accuracy: a development tool.
#![allow(clippy::unwrap_used)]
use std::sync::Arc;

use attn_core::{
    Components, Evidence, FovParams, GmmParams, HmmParams, PointCloud, ProtocolParams, Refit, TrackerParams,
    run_protocol,
};
use attn_sim::{Preset, SimParams, simulate};

fn main() {
    let seed: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let t = std::time::Instant::now();
    let s = simulate(&SimParams::new(Preset::Office, seed)).unwrap();
    println!("simulated {} frames, {} points in {:?}", s.frames.t_ns.len(), s.points.len(), t.elapsed());
    let cloud = Arc::new(PointCloud::new(&s.points).unwrap());
    let fov = FovParams::default().check().unwrap();
    let poses = s.frames.measured_poses();
    for (name, tracker, refit) in [
        ("paper", TrackerParams::paper(), Refit::Once),
        ("normalized", TrackerParams::paper().evidence(Evidence::Normalized), Refit::Once),
        (
            "norm+hmm",
            TrackerParams::paper().evidence(Evidence::Normalized).hmm(Some(HmmParams::default())),
            Refit::Once,
        ),
        (
            "norm+hmm+refit",
            TrackerParams::paper().evidence(Evidence::Normalized).hmm(Some(HmmParams::default())),
            Refit::Every { seconds: 30.0 },
        ),
        ("vote", TrackerParams::paper().evidence(Evidence::Vote), Refit::Once),
        ("vote+hmm", TrackerParams::paper().evidence(Evidence::Vote).hmm(Some(HmmParams::default())), Refit::Once),
        (
            "vote+hmm+refit",
            TrackerParams::paper().evidence(Evidence::Vote).hmm(Some(HmmParams::default())),
            Refit::Every { seconds: 30.0 },
        ),
    ] {
        let mut p = ProtocolParams::paper();
        p.tracker = tracker;
        p.refit = refit;
        let kmax: usize = std::env::var("KMAX").ok().and_then(|s| s.parse().ok()).unwrap_or(8);
        p.gmm = GmmParams::new(Components::Bic { min: 2, max: kmax });
        let t = std::time::Instant::now();
        let r = run_protocol(cloud.clone(), fov, &poses, &s.targets, &p).unwrap();
        let mut ok = 0;
        let mut n = 0;
        for (i, &label) in s.frames.label.iter().enumerate() {
            if !s.frames.pose_valid[i] || (s.frames.t_ns[i] - s.frames.t_ns[0]) < 60_000_000_000 {
                continue;
            }
            let truth = label.map_or("none", |k| s.targets[k].name.as_str());
            let got = &r.names[r.target_names[i]];
            n += 1;
            ok += usize::from(truth == got);
        }
        let m = r.model.as_ref().unwrap();
        let mut conf = std::collections::BTreeMap::<(String, String), usize>::new();
        for (i, &label) in s.frames.label.iter().enumerate() {
            if !s.frames.pose_valid[i] {
                continue;
            }
            let truth = label.map_or("none", |k| s.targets[k].name.as_str()).to_string();
            *conf.entry((truth, r.names[r.target_names[i]].clone())).or_default() += 1;
        }
        if name == "vote" {
            println!("{conf:?}");
            for c in &m.components {
                println!("  {} w={:.3} mean={:?}", c.name, c.weight, c.mean.map(|v| (v * 100.0).round() / 100.0));
            }
            for t in &s.targets {
                println!("  target {} at {:?}", t.name, t.shape.center());
            }
        }
        println!(
            "{name}: accuracy {:.3} ({} frames) K={} names {:?} in {:?}",
            ok as f64 / n as f64,
            n,
            m.k(),
            m.names(),
            t.elapsed()
        );
    }
}
