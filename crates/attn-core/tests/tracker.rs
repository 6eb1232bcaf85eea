//! The per-frame tracker, the named-target tracker, the HMM filter and the protocol.

use std::sync::Arc;

use attn_core::gmm::{Components, GmmParams, fit_gmm};
use attn_core::targets::name_components;
use attn_core::tracker::{HmmParams, Tracker, TrackerParams};
use attn_core::{
    Accumulation, AttentionMap, Evidence, FovParams, FrameStatus, HeadPose, MapParams, NamedTarget, PointCloud,
    ProtocolParams, Refit, TargetShape, run_protocol,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::util::{DESK_EYE, at, desk_scene, looking, random_pose};

struct Desk {
    cloud: Arc<PointCloud>,
    centers: [[f32; 3]; 3],
    model: attn_core::GaussianMixture,
}

/// The desk scene with a 3-component model fitted on a map of looking at each object.
fn desk() -> Desk {
    let (pts, centers) = desk_scene();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    let fov = FovParams::default().check().unwrap();
    let mut map = AttentionMap::new(cloud.clone(), fov, MapParams::new(Accumulation::Cumulative)).unwrap();
    for (k, c) in centers.iter().enumerate() {
        for f in 0..10 {
            map.update(&at((k * 10 + f) as f64 * 0.1, looking(DESK_EYE, *c))).unwrap();
        }
    }
    let points: Vec<[f32; 3]> = cloud.points().map(|p| p.to_array()).collect();
    let model = fit_gmm(&points, &map.values_leaf_order(), &GmmParams::new(Components::Fixed(3))).unwrap();
    Desk { cloud, centers, model }
}

fn component_near(model: &attn_core::GaussianMixture, c: [f32; 3]) -> usize {
    let d = |j: usize| (0..3).map(|a| (model.components[j].mean[a] - f64::from(c[a])).powi(2)).sum::<f64>();
    (0..model.k()).min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap()
}

#[test]
fn a_pose_aimed_at_a_component_tracks_it() {
    let desk = desk();
    let fov = FovParams::default().check().unwrap();
    for params in [TrackerParams::paper(), TrackerParams::paper().evidence(Evidence::Normalized)] {
        let mut tracker = Tracker::new(desk.cloud.clone(), fov, &desk.model, params).unwrap();
        for (k, c) in desk.centers.iter().enumerate() {
            let j = component_near(&desk.model, *c);
            // the component's own mean, not just the object's centre
            let m = desk.model.components[j].mean.map(|v| v as f32);
            let f = tracker.update(&at(k as f64, looking(DESK_EYE, m))).unwrap();
            assert_eq!(f.status, FrameStatus::Ok);
            assert_eq!(f.target, Some(j), "{params:?}: aimed at {c:?}");
            let sum: f64 = tracker.posterior().iter().sum();
            assert!((sum - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn moment_evidence_equals_the_per_point_sum_of_log_densities() {
    // s_j from the frame's attention moments against Σ_i v_i log N(x_i | j) summed point by point
    let desk = desk();
    let fov = FovParams::default().check().unwrap();
    let mut tracker = Tracker::new(desk.cloud.clone(), fov, &desk.model, TrackerParams::paper()).unwrap();
    let mut map = AttentionMap::new(desk.cloud.clone(), fov, MapParams::new(Accumulation::Immediate)).unwrap();
    let mut rng = Pcg64::seed_from_u64(17);
    let mut checked = 0;
    for k in 0..60 {
        let target = [rng.random_range(-1.0..1.0), rng.random_range(0.8..1.4), rng.random_range(0.6..1.1)];
        let pose = at(k as f64 * 0.1, looking(DESK_EYE, target));
        let f = tracker.update(&pose).unwrap();
        map.update(&pose).unwrap();
        if f.status != FrameStatus::Ok {
            continue;
        }
        let v = map.values_leaf_order();
        let mut s = vec![0.0f64; desk.model.k()];
        let mut l = vec![0.0f64; desk.model.k()];
        for (i, p) in desk.cloud.points().enumerate() {
            if v[i] > 0.0 {
                desk.model.log_densities_into([p.x, p.y, p.z].map(f64::from), &mut l).unwrap();
                for j in 0..s.len() {
                    s[j] += f64::from(v[i]) * l[j];
                }
            }
        }
        for j in 0..s.len() {
            let expected = desk.model.components[j].weight.ln() + s[j];
            let got = tracker.log_evidence()[j];
            assert!(
                (got - expected).abs() <= 1e-4 * expected.abs().max(1.0),
                "frame {k}, component {j}: {got} vs {expected}"
            );
        }
        checked += 1;
    }
    assert!(checked > 40);
}

#[test]
fn empty_view_and_no_pose_give_none_with_a_reason() {
    let desk = desk();
    let fov = FovParams::default().check().unwrap();
    let mut tracker = Tracker::new(desk.cloud.clone(), fov, &desk.model, TrackerParams::paper()).unwrap();
    // looking up at the sky: nothing in view
    let f = tracker.update(&at(0.0, looking(DESK_EYE, [0.0, -3.0, 1.2]))).unwrap();
    assert_eq!((f.status, f.target, f.confidence), (FrameStatus::EmptyView, None, 0.0));
    let f = tracker.update(&HeadPose::no_pose(2_000_000_000)).unwrap();
    assert_eq!((f.status, f.target), (FrameStatus::NoPose, None));
    assert!(tracker.posterior().iter().all(|&p| p == 0.0));
}

#[test]
fn posterior_sums_to_one_at_random_poses() {
    let desk = desk();
    let fov = FovParams::default().check().unwrap();
    let model = {
        let mut m = desk.model.clone();
        m.background = Some(attn_core::gmm::Background { weight: 0.1, mins: [-3.0, -1.0, 0.0], maxs: [3.0, 3.1, 3.0] });
        attn_core::GaussianMixture::new(m.components, m.background).unwrap()
    };
    let mut rng = Pcg64::seed_from_u64(5);
    for params in [TrackerParams::paper().background(true), TrackerParams::paper().evidence(Evidence::Normalized)] {
        let mut tracker = Tracker::new(desk.cloud.clone(), fov, &model, params).unwrap();
        for k in 0..200 {
            let f = tracker.update(&at(k as f64 * 0.03, random_pose(&mut rng))).unwrap();
            if f.status == FrameStatus::Ok {
                let sum: f64 = tracker.posterior().iter().sum();
                assert!((sum - 1.0).abs() < 1e-9, "{sum}");
                assert!(tracker.posterior().iter().all(|p| (0.0..=1.0).contains(p)));
            }
        }
    }
}

/// Frames at 30 Hz: `a` for 40 frames, `b` for `glance` frames, then `a` again for 40.
fn glance_sequence(tracker: &mut Tracker, a: [f32; 3], b: [f32; 3], glance: usize) -> Vec<Option<usize>> {
    let mut out = Vec::new();
    let mut t = 0.0;
    for target in std::iter::repeat_n(a, 40).chain(std::iter::repeat_n(b, glance)).chain(std::iter::repeat_n(a, 40)) {
        out.push(tracker.update(&at(t, looking(DESK_EYE, target))).unwrap().target);
        t += 1.0 / 30.0;
    }
    out
}

#[test]
fn hmm_suppresses_a_two_frame_glance_and_follows_a_thirty_frame_one() {
    let desk = desk();
    let fov = FovParams::default().check().unwrap();
    let (a, b) = (desk.centers[0], desk.centers[2]);
    let (ja, jb) = (component_near(&desk.model, a), component_near(&desk.model, b));
    let hmm = TrackerParams::paper().evidence(Evidence::Normalized).hmm(Some(HmmParams::default()));
    let plain = TrackerParams::paper().evidence(Evidence::Normalized);

    let mut t = Tracker::new(desk.cloud.clone(), fov, &desk.model, plain).unwrap();
    let without = glance_sequence(&mut t, a, b, 2);
    assert_eq!(&without[40..42], &[Some(jb), Some(jb)], "without the filter the glance shows");

    let mut t = Tracker::new(desk.cloud.clone(), fov, &desk.model, hmm).unwrap();
    let with = glance_sequence(&mut t, a, b, 2);
    assert!(with.iter().all(|&j| j == Some(ja)), "the 2-frame glance is suppressed: {with:?}");

    let mut t = Tracker::new(desk.cloud.clone(), fov, &desk.model, hmm).unwrap();
    let long = glance_sequence(&mut t, a, b, 30);
    let followed = long[40..70].iter().filter(|&&j| j == Some(jb)).count();
    assert!(followed >= 24, "the 30-frame look is followed ({followed}/30 frames): {long:?}");
    assert_eq!(long[69], Some(jb));
    assert_eq!(long[109], Some(ja));
}

fn desk_targets(centers: &[[f32; 3]; 3]) -> Vec<NamedTarget> {
    ["screen", "sheet", "blocks"]
        .iter()
        .zip(centers)
        .map(|(name, c)| NamedTarget {
            name: (*name).into(),
            shape: TargetShape::Sphere { center: c.map(f64::from), radius: 0.15 },
            action: None,
        })
        .collect()
}

#[test]
fn named_targets_track_without_a_gmm_and_name_components() {
    let desk = desk();
    let fov = FovParams::default().check().unwrap();
    let targets = desk_targets(&desk.centers);
    let mut tracker = Tracker::named(desk.cloud.clone(), fov, &targets, TrackerParams::paper()).unwrap();
    assert_eq!(tracker.state_names().last().map(String::as_str), Some("none"));
    for (k, c) in desk.centers.iter().enumerate() {
        let f = tracker.update(&at(k as f64, looking(DESK_EYE, *c))).unwrap();
        assert_eq!(f.target, Some(k));
        assert!(tracker.in_view()[k]);
    }
    // looking at the empty back wall: attention lies outside every target
    let f = tracker.update(&at(10.0, looking(DESK_EYE, [2.5, 3.0, 2.5]))).unwrap();
    assert_eq!((f.status, f.target), (FrameStatus::Ok, None));

    let mut model = desk.model.clone();
    let fov_map = FovParams::default().check().unwrap();
    let mut map = AttentionMap::new(desk.cloud.clone(), fov_map, MapParams::default()).unwrap();
    for (k, c) in desk.centers.iter().enumerate() {
        map.update(&at(k as f64, looking(DESK_EYE, *c))).unwrap();
    }
    let shares = name_components(&mut model, &desk.cloud, &map.values_leaf_order(), &targets).unwrap();
    for (k, c) in desk.centers.iter().enumerate() {
        let j = component_near(&model, *c);
        assert_eq!(model.components[j].name, targets[k].name, "shares {shares:?}");
    }
}

/// A session: 30 Hz, the first 20 s between the screen and the sheet, then (after the 10 s
/// training window) the blocks too.
fn late_target_session(centers: &[[f32; 3]; 3]) -> (Vec<HeadPose>, Vec<usize>) {
    let mut poses = Vec::new();
    let mut truth = Vec::new();
    let plan: Vec<(usize, usize)> =
        vec![(0, 90), (1, 90), (0, 90), (1, 90), (0, 60), (2, 120), (1, 60), (2, 120), (0, 60)];
    let mut k = 0u64;
    for (target, frames) in plan {
        for _ in 0..frames {
            poses.push(HeadPose::new(k * 33_333_333, looking(DESK_EYE, centers[target])));
            truth.push(target);
            k += 1;
        }
    }
    (poses, truth)
}

#[test]
fn refitting_finds_a_target_first_attended_after_training() {
    let (pts, centers) = desk_scene();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    let fov = FovParams::default().check().unwrap();
    let targets = desk_targets(&centers);
    let (poses, truth) = late_target_session(&centers);
    let mut params = ProtocolParams::paper();
    params.train_seconds = 10.0;
    params.gmm = GmmParams::new(Components::Bic { min: 1, max: 8 });
    let score = |result: &attn_core::ProtocolResult| {
        let blocks = result.names.iter().position(|n| n == "blocks");
        truth.iter().zip(&result.target_names).filter(|(t, n)| **t == 2 && Some(**n) == blocks).count()
    };
    let once = run_protocol(cloud.clone(), fov, &poses, &targets, &params).unwrap();
    assert_eq!(once.frames.len(), poses.len());
    assert!(once.refits.is_empty());
    assert_eq!(score(&once), 0, "fit once on 10 s: the blocks were never seen in training");

    params.refit = Refit::Every { seconds: 3.0 };
    // progress counts up to one total, given from the first call (the training window, then
    // every frame), so that a progress bar does not grow
    let mut calls = Vec::new();
    let refitted = attn_core::run_protocol_with_progress(cloud, fov, &poses, &targets, &params, &mut |d, t| {
        calls.push((d, t));
    })
    .unwrap();
    let training = poses.iter().take_while(|p| p.timestamp_ns < poses[0].timestamp_ns + 10_000_000_000).count();
    assert!(calls.iter().all(|&(_, t)| t == training + poses.len()), "{calls:?}");
    assert!(
        calls.windows(2).all(|w| w[0].0 <= w[1].0)
            && calls.last() == Some(&(training + poses.len(), training + poses.len()))
    );
    assert!(!refitted.refits.is_empty());
    // the map as it grew: 11 snapshots in time order, each holding at least the attention of
    // the one before, and the whole log's map at least the last
    let total = |m: &[f32]| m.iter().map(|&v| f64::from(v)).sum::<f64>();
    let s = &refitted.map_snapshots;
    assert_eq!(s.len(), 11);
    assert!(s.windows(2).all(|w| w[0].0 < w[1].0 && total(&w[0].1) <= total(&w[1].1)));
    assert!(total(&s[10].1) <= total(&refitted.full_map) && total(&s[0].1) > 0.0);
    // The blocks' first visit (14–18 s) is tracked from the first refit after it began (16 s);
    // their second visit (20–24 s) entirely.
    let blocks = result_names_index(&refitted.names, "blocks");
    let second_visit = (600..720).filter(|&i| refitted.target_names[i] == blocks).count();
    assert!(second_visit >= 114, "second visit: {second_visit} of 120 frames tracked as the blocks");
    assert!(score(&refitted) >= 160, "refit tracks the blocks in {} of 240 frames", score(&refitted));
    // the screen keeps its name across refits (identities stable)
    let screen = refitted.names.iter().position(|n| n == "screen").unwrap();
    let screen_ok = truth.iter().zip(&refitted.target_names).filter(|(t, n)| **t == 0 && **n == screen).count();
    assert!(screen_ok * 10 >= truth.iter().filter(|&&t| t == 0).count() * 9);
    // bookkeeping: the blocks were in the periphery of view early (3 s, while looking at the
    // sheet next to them), first attended once the refit knew them (16 s), visited twice
    let blocks = refitted.ledger.targets.iter().find(|t| t.name == "blocks").unwrap();
    let (seen, attended) = (blocks.first_view_s.unwrap(), blocks.first_attended_s.unwrap());
    assert!(seen < 14.0 && (14.0..17.0).contains(&attended) && blocks.visits == 2, "{blocks:?}");
}

#[test]
fn a_live_tracker_learns_its_model_as_the_batch_run_and_refits_it_in_the_background() {
    let (pts, centers) = desk_scene();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    let fov = FovParams::default().check().unwrap();
    let targets = desk_targets(&centers);
    let (poses, _) = late_target_session(&centers);
    let mut params = ProtocolParams::paper();
    params.train_seconds = 10.0;
    params.gmm = GmmParams::new(Components::Bic { min: 1, max: 8 });
    // (name, confidence, posterior by name) of each frame answered, and the names
    type Answer = (Option<String>, f64, Vec<(String, f64)>);
    let push_all = |live: &mut attn_core::LiveTracker, pace: std::time::Duration| {
        let mut answers: Vec<Answer> = Vec::new();
        let take = |f: &attn_core::LiveFrame<'_>| -> Answer {
            let by_name = f.names.iter().cloned().zip(f.posterior.iter().copied()).collect();
            (f.target.map(|k| f.names[k].clone()), f.confidence, by_name)
        };
        for (i, p) in poses.iter().enumerate() {
            live.push(*p, &mut |f| answers.push(take(f))).unwrap();
            if i % 32 == 0 {
                std::thread::sleep(pace);
            }
        }
        live.finish(&mut |f| answers.push(take(f))).unwrap();
        answers
    };
    let batch_answers = |r: &attn_core::ProtocolResult| -> Vec<Answer> {
        let n = r.names.len();
        (0..r.frames.len())
            .map(|i| {
                let row = &r.posteriors[i * n..(i + 1) * n];
                let name = Some(r.names[r.target_names[i]].clone());
                (name, r.frames[i].confidence, r.names.iter().cloned().zip(row.iter().copied()).collect())
            })
            .collect()
    };

    // fitted once: the answers of the batch run, to the bit
    let once = run_protocol(cloud.clone(), fov, &poses, &targets, &params).unwrap();
    let mut live = attn_core::LiveTracker::learning(cloud.clone(), fov, &targets, &params).unwrap();
    assert!(live.learns() && live.model().is_none());
    let answers = push_all(&mut live, std::time::Duration::ZERO);
    assert_eq!(live.model(), once.model.as_ref(), "the model learned on the training window");
    assert_eq!(answers, batch_answers(&once));

    // refitted every 3 s on the map of the frames answered: the blocks, first looked at after
    // the window, get a component and are tracked on their second visit (20–24 s), as in the
    // batch run; the targets keep their names. Paced at 1 ms a frame (33× the recording's rate),
    // so that the refits (milliseconds each here) are ready a few frames after they are due.
    params.refit = Refit::Every { seconds: 3.0 };
    let mut live = attn_core::LiveTracker::learning(cloud.clone(), fov, &targets, &params).unwrap();
    let answers = push_all(&mut live, std::time::Duration::from_millis(32));
    assert_eq!(answers.len(), poses.len());
    assert!(!live.refits().is_empty());
    assert!(live.refits().windows(2).all(|w| w[0].timestamp_ns + 3_000_000_000 <= w[1].timestamp_ns));
    let model = live.model().unwrap();
    assert!(model.components.iter().any(|c| c.name == "blocks"), "{:?}", model.names());
    let second_visit = answers[600..720].iter().filter(|a| a.0.as_deref() == Some("blocks")).count();
    assert!(second_visit >= 100, "second visit: {second_visit} of 120 frames tracked as the blocks");
    assert_eq!(&live.names()[..3], &["screen", "sheet", "blocks"]);

    // with the defaults (sight evidence, the head–eye calibration) the refits also calibrate
    // the head–eye model anew once the frames' span has doubled (at 20 s), on the frames so far:
    // the batch run's model, which is not the window's
    let options = attn_core::RunOptions { train_seconds: 10.0, refit_every: 3.0, ..Default::default() };
    let defaults = options.build(cloud.bounds()).unwrap().protocol;
    assert!(defaults.calibrates(&targets));
    let batch = run_protocol(cloud.clone(), fov, &poses, &targets, &defaults).unwrap();
    let mut live = attn_core::LiveTracker::learning(cloud.clone(), fov, &targets, &defaults).unwrap();
    push_all(&mut live, std::time::Duration::from_millis(32));
    assert_eq!(live.head_eye(), batch.head_eye.as_ref());
    let settled =
        attn_core::settle_poses(&poses, defaults.eye_lead_s, defaults.settle_speed_deg_s, defaults.settle_max_s)
            .unwrap();
    let window = settled.iter().take_while(|p| p.timestamp_ns < 10_000_000_000).count();
    let first = attn_core::HeadEyeModel::calibrate(&settled[..window], &targets);
    assert_ne!(live.head_eye(), Some(&first), "calibrated anew after the window");

    // without targets the components' own names come when the window closes
    let mut live = attn_core::LiveTracker::learning(cloud, fov, &[], &params).unwrap();
    assert_eq!(live.names(), ["none"]);
    let answers = push_all(&mut live, std::time::Duration::ZERO);
    assert_eq!(answers.len(), poses.len());
    assert!(live.names().len() >= 3 && live.names()[0].starts_with("target_"), "{:?}", live.names());
}

fn result_names_index(names: &[String], name: &str) -> usize {
    names.iter().position(|n| n == name).unwrap()
}

#[test]
fn a_refit_at_the_largest_k_swaps_a_stray_component_for_a_new_target() {
    // Training (10 s) sees the screen, the sheet and two glances at the back wall; BIC may use
    // at most 4 components, so the glances take two and the refits cannot add one for the
    // blocks, first looked at after training: the sheet's component stretches over them. The
    // refit's swap (the lightest component given up for a new one, which the other glance's
    // component covers for) gives the blocks a component.
    let (pts, centers) = desk_scene();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    let fov = FovParams::default().check().unwrap();
    let targets = desk_targets(&centers);
    let (mut poses, truth) = late_target_session(&centers);
    for (frames, spot) in [(150..165, [1.4, 3.0, 2.0]), (240..255, [1.9, 3.0, 2.0])] {
        for pose in &mut poses[frames] {
            *pose = HeadPose::new(pose.timestamp_ns, looking(DESK_EYE, spot));
        }
    }
    let mut params = ProtocolParams::paper();
    params.train_seconds = 10.0;
    params.gmm = GmmParams::new(Components::Bic { min: 1, max: 4 });
    params.refit = Refit::Every { seconds: 3.0 };
    let result = run_protocol(cloud, fov, &poses, &targets, &params).unwrap();
    let initial = result.initial_model.as_ref().unwrap();
    let far = |m: &attn_core::GaussianMixture, c: [f32; 3]| {
        m.components.iter().all(|x| (0..3).map(|a| (x.mean[a] - f64::from(c[a])).powi(2)).sum::<f64>() > 0.04)
    };
    assert_eq!(initial.k(), 4, "the glances have components of their own: {:?}", initial.components);
    assert!(far(initial, centers[2]), "no component on the blocks after training");
    let last = result.model.as_ref().unwrap();
    assert_eq!(last.k(), 4);
    assert!(
        !far(last, centers[2]),
        "a component within 20 cm of the blocks after the refits: {:?} {:?}",
        last.components.iter().map(|c| (c.mean, c.weight)).collect::<Vec<_>>(),
        initial.components.iter().map(|c| (c.mean, c.weight)).collect::<Vec<_>>()
    );
    let blocks = result_names_index(&result.names, "blocks");
    let second_visit = (600..720).filter(|&i| result.target_names[i] == blocks).count();
    assert!(second_visit >= 108, "second visit: {second_visit} of 120 frames tracked as the blocks");
    assert_eq!(truth[600], 2);
}

/// Issue #10: a small object in front of a large, densely scanned wall. Vote evidence lets the
/// wall's points outvote the object; sight evidence scores the angle between the line of sight
/// and the object's outline, so neither the wall nor its density changes the answer.
#[test]
fn issue_10_a_dense_background_cannot_outvote_a_small_object_under_sight_evidence() {
    let eye = [0.0f32, 0.0, 1.2];
    let object = [0.0f32, 1.0, 1.2];
    let target = NamedTarget {
        name: "gadget".into(),
        shape: TargetShape::Sphere { center: object.map(f64::from), radius: 0.06 },
        action: None,
    };
    let scene = |spacing: f32| {
        let mut pts = crate::util::sphere_points(object, 0.05, 300);
        // a 3 × 2 m wall 1 m behind the object
        let n = (3.0 / spacing) as usize;
        for i in 0..n {
            for j in 0..(2.0 / spacing) as usize {
                pts.push([-1.5 + i as f32 * spacing, 2.0, 0.2 + j as f32 * spacing]);
            }
        }
        Arc::new(PointCloud::new(&pts).unwrap())
    };
    let fov = FovParams::default().check().unwrap();
    let on_object = at(0.0, looking(eye, object));
    // 20° to the side of the object, on the wall
    let beside = at(0.1, looking(eye, [0.73, 2.0, 1.2]));
    let mut answers = Vec::new();
    for spacing in [0.05f32, 0.01] {
        let cloud = scene(spacing);
        let mut sight = Tracker::named(
            cloud.clone(),
            fov,
            std::slice::from_ref(&target),
            TrackerParams::paper().evidence(Evidence::Sight),
        )
        .unwrap();
        let looked = sight.update(&on_object).unwrap();
        assert_eq!(looked.target, Some(0), "wall spacing {spacing}: {:?}", sight.posterior());
        let p_on = sight.posterior().to_vec();
        let away = sight.update(&beside).unwrap();
        assert_eq!(away.target, None, "wall spacing {spacing}: 20° away is none");
        answers.push((p_on, sight.posterior().to_vec()));
        // the named tracker scoring attention shares gives the wall's points the frame
        let mut shares = Tracker::named(cloud, fov, std::slice::from_ref(&target), TrackerParams::paper()).unwrap();
        shares.update(&on_object).unwrap();
        if spacing == 0.01 {
            assert!(shares.posterior()[0] < 0.5, "the dense wall outvotes the object under attention shares");
        }
    }
    // the same posteriors whatever the wall's density
    assert_eq!(answers[0], answers[1]);
}
