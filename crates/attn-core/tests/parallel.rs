//! Serial and parallel frames agree (per point exactly; the mass within 1e-5 relative).

use std::sync::Arc;

use attn_core::{Accumulation, AttentionMap, Envelope, FovParams, Kernel, MapParams, OcclusionParams, PointCloud};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::util::{at, random_pose, uniform_box};

#[test]
fn serial_and_parallel_agree_in_every_mode() {
    let cloud = Arc::new(PointCloud::new(&uniform_box(50_000, 7)).unwrap());
    let modes = [
        Accumulation::Cumulative,
        Accumulation::Immediate,
        Accumulation::Decay { half_life: 0.3 },
        Accumulation::Window { width: 0.25 },
    ];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for (k, mode) in modes.into_iter().enumerate() {
        let env = [Envelope::default(), Envelope::cone_deg(70.0), Envelope::cylinder(0.5), Envelope::default()][k];
        let fov = FovParams::new(env).kernel(Kernel::Gaussian { tau: 4.0 }).check().unwrap();
        let mut params = MapParams::new(mode);
        if k == 3 {
            params = params.occlusion(OcclusionParams::default());
        }
        let mut serial = AttentionMap::new(cloud.clone(), fov, params.parallel(false)).unwrap();
        let mut parallel = AttentionMap::new(cloud.clone(), fov, params.parallel(true)).unwrap();
        let mut rng = Pcg64::seed_from_u64(k as u64);
        for frame in 0..20 {
            let pose = at(frame as f64 * 0.05, random_pose(&mut rng));
            let a = serial.update(&pose).unwrap();
            let b = pool.install(|| parallel.update(&pose)).unwrap();
            assert_eq!(a.points_in_view, b.points_in_view);
            assert!((a.attention_mass - b.attention_mass).abs() <= 1e-5 * a.attention_mass.max(1e-12));
        }
        let (s, p) = (serial.values(), parallel.values());
        for (x, y) in s.iter().zip(&p) {
            assert!((x - y).abs() <= 1e-5 * x.abs().max(1e-12), "{mode:?}: {x} vs {y}");
        }
    }
}

/// `n` frames 50 ms apart at random poses, frame `f` without a pose where `f % every == at`.
fn poses_with_gaps(n: u64, (every, at_frame): (u64, u64), rng: &mut Pcg64) -> Vec<attn_core::HeadPose> {
    (0..n)
        .map(|f| {
            if f % every == at_frame {
                attn_core::HeadPose::no_pose(f * 50_000_000)
            } else {
                at(f as f64 * 0.05, random_pose(rng))
            }
        })
        .collect()
}

#[test]
fn a_batch_of_frames_gives_the_map_of_its_frames_one_by_one_to_the_bit() {
    use attn_core::Error;
    let cloud = Arc::new(PointCloud::new(&uniform_box(30_000, 8)).unwrap());
    let fov = FovParams::new(Envelope::default()).kernel(Kernel::Gaussian { tau: 4.0 }).check().unwrap();
    let mut rng = Pcg64::seed_from_u64(9);
    // 75 frames: two full batches and part of a third, with frames without a pose among them
    let poses = poses_with_gaps(75, (11, 5), &mut rng);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for (occlusion, parallel) in [(false, true), (false, false), (true, true)] {
        let mut params = MapParams::new(Accumulation::Cumulative).parallel(parallel);
        if occlusion {
            params = params.occlusion(OcclusionParams::default());
        }
        let mut one_by_one = AttentionMap::new(cloud.clone(), fov, params).unwrap();
        let single: Vec<_> = poses.iter().map(|p| one_by_one.update(p).unwrap()).collect();
        let mut batched = AttentionMap::new(cloud.clone(), fov, params).unwrap();
        let mut stats = Vec::new();
        pool.install(|| batched.update_many_with(&poses[..40], |s| stats.push(*s)).unwrap());
        pool.install(|| batched.update_many(&poses[40..]).unwrap());
        // the first call's frames, reported as update reports them (the mass summed in another
        // order: within 1e-5 relative)
        assert_eq!(stats.len(), 40);
        for (a, b) in single.iter().zip(&stats) {
            assert_eq!((a.timestamp_ns, a.status, a.points_in_view), (b.timestamp_ns, b.status, b.points_in_view));
            assert_eq!(a.leaves_visited, b.leaves_visited);
            assert!((a.attention_mass - b.attention_mass).abs() <= 1e-5 * a.attention_mass.max(1e-12));
        }
        let (a, b) = (one_by_one.values(), batched.values());
        assert!(a.iter().any(|&v| v > 0.0));
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "occlusion {occlusion}");
        assert_eq!(one_by_one.totals(), batched.totals());
        assert_eq!(one_by_one.last_timestamp_ns(), batched.last_timestamp_ns());
        // a frame older than the last: an error, and the map is unchanged
        let late = [at(10.0, random_pose(&mut rng)), at(1.0, random_pose(&mut rng))];
        assert!(matches!(batched.update_many(&late), Err(Error::TimeWentBackwards { .. })));
        assert!(batched.values().iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert_eq!(batched.totals(), one_by_one.totals());
    }
}

#[test]
fn a_batch_of_frames_is_tracked_as_frame_by_frame_to_the_bit() {
    use attn_core::{
        Components, Error, Evidence, GmmParams, HeadPose, HmmParams, NamedTarget, TargetShape, TrackFrame, Tracker,
        TrackerParams, fit_gmm,
    };
    let points = uniform_box(40_000, 3);
    let cloud = Arc::new(PointCloud::new(&points).unwrap());
    let fov = FovParams::new(Envelope::default()).kernel(Kernel::Gaussian { tau: 4.0 }).check().unwrap();
    let mut rng = Pcg64::seed_from_u64(4);
    // 70 frames: two full batches and part of a third, with frames without a pose among them
    let poses = poses_with_gaps(70, (9, 4), &mut rng);
    // a model fitted to the frames' attention, and targets at three of its means
    let mut map = AttentionMap::new(cloud.clone(), fov, MapParams::new(Accumulation::Cumulative)).unwrap();
    map.update_many(&poses).unwrap();
    let model = fit_gmm(&points, &map.values(), &GmmParams::new(Components::Fixed(4))).unwrap();
    let targets: Vec<NamedTarget> = model.components[..3]
        .iter()
        .enumerate()
        .map(|(j, c)| NamedTarget {
            name: format!("t{j}"),
            shape: TargetShape::Sphere { center: c.mean, radius: 1.0 },
            action: None,
        })
        .collect();
    let hmm = Some(HmmParams { dwell: 0.25, ..HmmParams::default() });
    type Make<'a> = Box<dyn Fn(bool) -> Tracker + 'a>;
    let kinds: [(&str, Make); 4] = [
        ("raw", Box::new(|p| Tracker::new(cloud.clone(), fov, &model, TrackerParams::paper().parallel(p)).unwrap())),
        (
            "normalized, HMM",
            Box::new(|p| {
                let params = TrackerParams::paper().evidence(Evidence::Normalized).hmm(hmm).parallel(p);
                Tracker::new(cloud.clone(), fov, &model, params).unwrap()
            }),
        ),
        (
            "vote, regions",
            Box::new(|p| {
                let params = TrackerParams::paper().evidence(Evidence::Vote).parallel(p);
                let mut t = Tracker::new(cloud.clone(), fov, &model, params).unwrap();
                t.set_regions(&targets).unwrap();
                t
            }),
        ),
        (
            "named, HMM",
            Box::new(|p| {
                Tracker::named(cloud.clone(), fov, &targets, TrackerParams::paper().hmm(hmm).parallel(p)).unwrap()
            }),
        ),
    ];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let bits = |t: &Tracker, f: TrackFrame| (f, t.posterior().iter().map(|p| p.to_bits()).collect::<Vec<_>>());
    for (kind, make) in &kinds {
        let mut serial = make(false);
        let track = |t: &mut Tracker, p: &HeadPose| {
            let f = t.update(p).unwrap();
            bits(t, f)
        };
        let expected: Vec<_> = poses.iter().map(|p| track(&mut serial, p)).collect();
        assert!(expected.iter().any(|(f, _)| f.target.is_some()), "{kind}: something is tracked");
        let mut streamed = make(true);
        let one_by_one: Vec<_> = pool.install(|| poses.iter().map(|p| track(&mut streamed, p)).collect());
        assert_eq!(one_by_one, expected, "{kind}: parallel frame by frame against serial");
        let mut batched = make(true);
        let mut got = Vec::new();
        pool.install(|| batched.update_many(&poses, |t, f| got.push(bits(t, f)))).unwrap();
        assert_eq!(got, expected, "{kind}: in batches against frame by frame");
        // a frame older than the last: the frames before it handed on, then the error
        let late = [at(10.0, random_pose(&mut rng)), at(1.0, random_pose(&mut rng))];
        let mut handed = 0;
        let r = pool.install(|| batched.update_many(&late, |_, _| handed += 1));
        assert!(matches!(r, Err(Error::TimeWentBackwards { .. })), "{kind}");
        assert_eq!(handed, 1, "{kind}");
    }
}
