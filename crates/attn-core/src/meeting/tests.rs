use nalgebra::Vector3;

use super::*;
use crate::look_at;
use crate::math::Iso3;

const MS: u64 = 1_000_000;

/// A head at `eye` turned `gain` of the way in pan from `rest_deg` (about +z, from +x
/// counter-clockwise) towards `target`, level.
fn head_towards(eye: Vector3<f32>, rest_deg: f64, target: Vector3<f32>, gain: f64) -> Iso3 {
    let to = (target - eye).cast::<f64>();
    let az = to.y.atan2(to.x);
    let pan = rest_deg.to_radians() + gain * crate::math::wrap_pi(az - rest_deg.to_radians());
    let d = Vector3::new(pan.cos(), pan.sin(), 0.0).cast::<f32>();
    look_at(eye, eye + d, Vector3::z()).expect("a level direction")
}

fn at_deg(r: f32, deg: f32) -> Vector3<f32> {
    let a = deg.to_radians();
    Vector3::new(r * a.cos(), r * a.sin(), 1.2)
}

/// Ann at the origin facing +x; Bob at +30° and Cat at −30°, 2 m away, both looking at Ann.
/// Ann looks at Bob for the first half and Cat for the second, her head turning 60 % of the
/// way, with ±2° of alternating scatter.
fn three_people() -> Vec<Person> {
    let (ann, bob, cat) = (Vector3::new(0.0f32, 0.0, 1.2), at_deg(2.0, 30.0), at_deg(2.0, -30.0));
    let n = 200u64;
    let frames = |f: &dyn Fn(u64) -> Iso3| (0..n).map(|k| HeadPose::new(k * 50 * MS, f(k))).collect::<Vec<_>>();
    let ann_poses = frames(&|k| {
        let target = if k < n / 2 { bob } else { cat };
        let scatter = if k % 2 == 0 { 2.0f64 } else { -2.0 }.to_radians() as f32;
        let head = head_towards(ann, 0.0, target, 0.6);
        Iso3::from_parts(
            head.translation,
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), scatter) * head.rotation,
        )
    });
    vec![
        Person::new("ann", ann_poses),
        Person::new("bob", frames(&|_| head_towards(bob, 210.0, ann, 1.0))),
        Person::new("cat", frames(&|_| head_towards(cat, 150.0, ann, 1.0))),
    ]
}

fn params(method: MeetingMethod) -> MeetingParams {
    MeetingParams { method, hmm: None, tilt: false, settle_speed_deg_s: 0.0, ..MeetingParams::default() }
}

#[test]
fn the_undershoot_model_recovers_the_heads_share_and_the_targets() {
    let result = track_meeting(&three_people(), &[], &params(MeetingMethod::Model)).unwrap();
    assert_eq!(result.names, ["ann", "bob", "cat"]);
    let ann = &result.people[0];
    // by hand: Ann's head pans are 18 ± 2° and −18 ± 2° about a mean of 0; the targets' azimuths
    // ±30°: least squares gives pan = 0 + 0.6 · a exactly, with a scatter of 2°
    assert!((ann.fit.gain - 0.6).abs() < 1e-3, "gain {}", ann.fit.gain);
    assert!(ann.fit.offset_deg.abs() < 0.05, "offset {}", ann.fit.offset_deg);
    assert!((ann.fit.sd_deg - 2.0).abs() < 0.05, "sd {}", ann.fit.sd_deg);
    for (k, f) in ann.frames.iter().enumerate() {
        assert_eq!(f.target, Some(if k < 100 { 1 } else { 2 }), "frame {k}");
    }
    // eq. 5 by hand at a frame on Bob's side (pan 20°): Bob against Cat is
    // exp(−½((20 − 18)/2)²) / exp(−½((20 + 18)/2)²) with equal priors, and `none` is far below
    let row = &ann.posterior[..result.columns()];
    let ratio = row[1] / row[2];
    let expected = (-0.5f64 * 1.0 + 0.5 * 19.0 * 19.0).exp();
    assert!((ratio.ln() - expected.ln()).abs() < 0.05 * expected.ln(), "{ratio} against {expected}");
    assert_eq!(row[0], 0.0, "nobody looks at themself");
    // Bob and Cat look at Ann throughout
    assert!(result.people[1].frames.iter().all(|f| f.target == Some(0)));
    assert!(result.people[2].frames.iter().all(|f| f.target == Some(0)));
}

#[test]
fn the_papers_gmm_finds_the_two_clusters_and_matches_them_by_order() {
    let result = track_meeting(&three_people(), &[], &params(MeetingMethod::Gmm)).unwrap();
    let fit = &result.people[0].fit;
    // by hand: two clusters, 18 ± 2° (Bob, at +30°) and −18 ± 2° (Cat, at −30°)
    let bob = fit.components[1].expect("a component for Bob");
    let cat = fit.components[2].expect("a component for Cat");
    assert!((bob.pan_deg - 18.0).abs() < 0.01 && (bob.pan_sd_deg - 2.0).abs() < 0.01, "{bob:?}");
    assert!((cat.pan_deg + 18.0).abs() < 0.01 && (cat.pan_sd_deg - 2.0).abs() < 0.01, "{cat:?}");
    assert!((bob.weight - 0.5).abs() < 1e-6);
    assert!(fit.components[0].is_none());
    let ann = &result.people[0];
    assert!(ann.frames.iter().enumerate().all(|(k, f)| f.target == Some(if k < 100 { 1 } else { 2 })));
}

#[test]
fn the_cone_takes_the_nearest_predicted_pan_and_nobody_outside_it() {
    let mut people = three_people();
    // Ann looks 60° away from both for the last 20 frames
    for p in people[0].poses.iter_mut().skip(180) {
        p.world_from_head = Some(head_towards(Vector3::new(0.0, 0.0, 1.2), 0.0, at_deg(1.0, 120.0), 0.6));
    }
    let result = track_meeting(&people, &[], &params(MeetingMethod::Cone)).unwrap();
    let ann = &result.people[0];
    assert_eq!(ann.frames[10].target, Some(1));
    assert_eq!(ann.frames[150].target, Some(2));
    assert!(ann.frames[180..].iter().all(|f| f.target.is_none()), "outside the cone is nobody");
}

#[test]
fn mutual_gaze_episodes_and_the_looking_at_matrix_are_counted_by_hand() {
    let result = track_meeting(&three_people(), &[], &params(MeetingMethod::Model)).unwrap();
    let g = &result.group;
    // Ann and Bob look at each other during Ann's first 100 frames (0–5 s at 20 Hz); Ann and
    // Cat during the last 100 (5–10 s)
    assert_eq!(g.mutual_gaze.len(), 2, "{:?}", g.mutual_gaze);
    let (ab, ac) = (&g.mutual_gaze[0], &g.mutual_gaze[1]);
    assert_eq!((ab.a.as_str(), ab.b.as_str()), ("ann", "bob"));
    assert!(ab.start_s.abs() < 1e-9 && (ab.end_s - 5.0).abs() < 1e-9 && (ab.duration_s - 5.0).abs() < 1e-9);
    assert_eq!((ac.a.as_str(), ac.b.as_str()), ("ann", "cat"));
    assert!((ac.start_s - 5.0).abs() < 1e-9 && (ac.end_s - 10.0).abs() < 1e-9);
    assert!((g.looking_at[0][1] - 0.5).abs() < 1e-9 && (g.looking_at[0][2] - 0.5).abs() < 1e-9);
    assert!((g.looking_at[1][0] - 1.0).abs() < 1e-9);
    // Ann receives Bob's 10 s and Cat's 10 s
    assert_eq!(g.most_attention.as_deref(), Some("ann"));
    assert!((g.received[0].seconds - 20.0).abs() < 1e-6);
    // the ledger: Ann's dwell on Bob and on Cat, one visit each
    let ledger = &result.people[0].ledger;
    assert_eq!(ledger.targets.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(), ["bob", "cat"]);
    assert!(ledger.targets.iter().all(|t| t.visits == 1 && (t.dwell_s - 5.0).abs() < 1e-6));
}

#[test]
fn a_person_walking_round_the_table_is_followed() {
    // Dan walks a half circle of radius 1.5 m round Ann in 10 s (−60° to +60°); Ann follows
    // him with her head turning 70 % of the way; Eve, still, at 180°, looks at Ann
    let ann = Vector3::new(0.0f32, 0.0, 1.2);
    let eve = at_deg(1.5, 180.0);
    let n = 250u64;
    let dan_at = |k: u64| at_deg(1.5, -60.0 + 120.0 * k as f32 / n as f32);
    let people = vec![
        Person::new(
            "ann",
            (0..n).map(|k| HeadPose::new(k * 40 * MS, head_towards(ann, 0.0, dan_at(k), 0.7))).collect(),
        ),
        Person::new(
            "dan",
            (0..n).map(|k| HeadPose::new(k * 40 * MS, head_towards(dan_at(k), 0.0, ann, 1.0))).collect(),
        ),
        Person::new("eve", (0..n).map(|k| HeadPose::new(k * 40 * MS, head_towards(eve, 0.0, ann, 1.0))).collect()),
    ];
    let result = track_meeting(&people, &[], &params(MeetingMethod::Model)).unwrap();
    let ann = &result.people[0];
    let on_dan = ann.frames.iter().filter(|f| f.target == Some(1)).count();
    assert!(on_dan as f64 >= 0.95 * n as f64, "{on_dan} of {n} frames on Dan");
    assert!((ann.fit.gain - 0.7).abs() < 0.02, "gain {}", ann.fit.gain);
}

#[test]
fn a_person_walking_round_the_group_is_modelled_about_where_they_face() {
    // Ann, Bob and Cat sit round the origin at 1 m (0°, 120°, 240°); Dan walks outside them at
    // 1.8 m from 30° to 110° in 20 s (beyond, Bob and Ann line up as he sees them), facing the
    // group's centre at rest and turning his head 60 % of the way to Ann (the first half) and
    // to Bob (the second), ±2° of scatter: his rest direction turns by 80°, so his head model
    // must turn with it
    let (ann, bob, cat) = (at_deg(1.0, 0.0), at_deg(1.0, 120.0), at_deg(1.0, 240.0));
    let n = 500u64;
    let dan_at = |k: u64| at_deg(1.8, 30.0 + 80.0 * k as f32 / n as f32);
    let rest_of = |eye: Vector3<f32>| f64::from((-eye.y).atan2(-eye.x)).to_degrees();
    let seated = |me: Vector3<f32>, other: Vector3<f32>| {
        (0..n).map(|k| HeadPose::new(k * 40 * MS, head_towards(me, rest_of(me), other, 1.0))).collect::<Vec<_>>()
    };
    let dan = (0..n)
        .map(|k| {
            let eye = dan_at(k);
            let target = if k < n / 2 { ann } else { bob };
            let head = head_towards(eye, rest_of(eye), target, 0.6);
            let scatter = if k % 2 == 0 { 2.0f64 } else { -2.0 }.to_radians() as f32;
            let turned = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), scatter) * head.rotation;
            HeadPose::new(k * 40 * MS, Iso3::from_parts(head.translation, turned))
        })
        .collect();
    let people = vec![
        Person::new("ann", seated(ann, bob)),
        Person::new("bob", seated(bob, cat)),
        Person::new("cat", seated(cat, ann)),
        Person::new("dan", dan),
    ];
    let result = track_meeting(&people, &[], &params(MeetingMethod::Model)).unwrap();
    let dan = &result.people[3];
    assert!((dan.fit.gain - 0.6).abs() < 0.05, "gain {}", dan.fit.gain);
    let right = dan.frames.iter().enumerate().filter(|(k, f)| f.target == Some(if *k < 250 { 0 } else { 1 })).count();
    let wrong: Vec<(usize, Option<usize>)> = dan
        .frames
        .iter()
        .enumerate()
        .filter(|(k, f)| f.target != Some(if *k < 250 { 0 } else { 1 }))
        .map(|(k, f)| (k, f.target))
        .collect();
    assert!(right as f64 >= 0.95 * n as f64, "{right} of {n} frames right: {wrong:?}");
}

#[test]
fn a_person_who_leaves_for_ten_seconds_is_no_pose_and_nobodys_focus_meanwhile() {
    let mut people = three_people();
    // Bob's samples from 2 s to 12 s are missing: stretch the log to 20 s at 20 Hz first
    let ann = Vector3::new(0.0f32, 0.0, 1.2);
    let bob = at_deg(2.0, 30.0);
    people[0] =
        Person::new("ann", (0..400).map(|k| HeadPose::new(k * 50 * MS, head_towards(ann, 0.0, bob, 0.6))).collect());
    people[1] = Person::new(
        "bob",
        (0..400u64)
            .filter(|k| !(40..240).contains(k))
            .map(|k| HeadPose::new(k * 50 * MS, head_towards(bob, 210.0, ann, 1.0)))
            .collect(),
    );
    let cat = at_deg(2.0, -30.0);
    people[2] =
        Person::new("cat", (0..400).map(|k| HeadPose::new(k * 50 * MS, head_towards(cat, 150.0, ann, 1.0))).collect());
    let result = track_meeting(&people, &[], &MeetingParams::default()).unwrap();
    let bob = &result.people[1];
    let absent = bob.frames.iter().filter(|f| f.status == FrameStatus::NoPose).count();
    // frames 40–239 (2.0–11.95 s): the samples either side, 1.95 s and 12.0 s, are further
    // apart than the gap limit and more than half a period from any of them
    assert_eq!(absent, 200);
    let ann = &result.people[0];
    for (k, f) in ann.frames.iter().enumerate() {
        if bob.frames[k].status == FrameStatus::NoPose {
            assert_ne!(f.target, Some(1), "frame {k}: Bob is absent");
            assert_eq!(ann.posterior[k * result.columns() + 1], 0.0);
        }
    }
    assert!(bob.ledger.no_pose_s > 9.9 && bob.ledger.no_pose_s < 10.1, "{}", bob.ledger.no_pose_s);
}

#[test]
fn a_face_the_tracker_loses_for_two_seconds_is_still_looked_at() {
    // Bob's tracker fails from 1 s to 3 s (his face turned from the camera): no pose for him,
    // but Ann, looking at him throughout, still looks at him
    let mut people = three_people();
    for p in people[1].poses.iter_mut().filter(|p| (1_000 * MS..3_000 * MS).contains(&p.timestamp_ns)) {
        p.world_from_head = None;
    }
    let result = track_meeting(&people, &[], &params(MeetingMethod::Model)).unwrap();
    let (ann, bob) = (&result.people[0], &result.people[1]);
    let lost: Vec<usize> = (0..bob.frames.len()).filter(|&f| bob.frames[f].status == FrameStatus::NoPose).collect();
    assert_eq!(lost.len(), 40);
    assert!(lost.iter().all(|&f| ann.frames[f].target == Some(1)), "Ann keeps looking at Bob");
}

#[test]
fn a_face_lost_for_ten_seconds_stays_a_target_when_watched_and_back_in_place() {
    // Ann throughout at 20 Hz; Bob from 0 to 12 s, without a pose from 1 s to 11 s: his rows go
    // on (the tracker looked for his face) or stop (he was gone), and his poses resume where
    // they stopped or 1 m away
    let ann =
        Person::new("ann", (0..240).map(|k| HeadPose::new(k * 50 * MS, Iso3::translation(0.0, 0.0, 1.2))).collect());
    let bob = |rows_meanwhile: bool, back_y: f32| {
        let poses = (0..240u64)
            .filter_map(|k| {
                let t = k * 50 * MS;
                let lost = (1_000 * MS..11_000 * MS).contains(&t);
                let y = if t >= 11_000 * MS { back_y } else { 0.0 };
                match (lost, rows_meanwhile) {
                    (false, _) => Some(HeadPose::new(t, Iso3::translation(2.0, y, 1.2))),
                    (true, true) => Some(HeadPose::no_pose(t)),
                    (true, false) => None,
                }
            })
            .collect();
        Person::new("bob", poses)
    };
    // frames 20..=219 (1.0–10.95 s) lie in the gap
    let bridged = |rows_meanwhile: bool, back_y: f32| {
        let t = align(&[ann.clone(), bob(rows_meanwhile, back_y)], None).unwrap();
        assert!((20..220).all(|f| t.poses[1][f].is_none()), "no pose for Bob in the gap");
        (20..220).filter(|&f| t.positions[1][f].is_some()).count()
    };
    assert_eq!(bridged(true, 0.0), 200, "watched, and back in his seat: he stayed");
    assert_eq!(bridged(true, 0.2), 200, "back within 0.3 m");
    assert_eq!(bridged(true, 1.0), 0, "back 1 m away: he walked");
    assert_eq!(bridged(false, 0.0), 0, "no rows: he was gone");
    // a bridged position is interpolated: halfway through a 0.2 m shift, 0.1 m
    let t = align(&[ann.clone(), bob(true, 0.2)], None).unwrap();
    let y = t.positions[1][120].unwrap().y;
    assert!((y - 0.2 * 101.0 / 201.0).abs() < 1e-5, "{y}");
}

#[test]
fn clocks_are_aligned_by_interpolation_within_the_gap_limit() {
    // Ann at 20 Hz, Bob at 20 Hz shifted by 25 ms and moving at 1 m/s along y
    let ann =
        Person::new("ann", (0..20).map(|k| HeadPose::new(k * 50 * MS, Iso3::translation(0.0, 0.0, 1.2))).collect());
    let bob = Person::new(
        "bob",
        (0..20)
            .map(|k| {
                HeadPose::new(k * 50 * MS + 25 * MS, Iso3::translation(2.0, (k as f32 * 50.0 + 25.0) / 1000.0, 1.2))
            })
            .collect(),
    );
    let t = align(&[ann, bob], None).unwrap();
    assert_eq!(t.period_ns, 50 * MS);
    assert_eq!(t.times[0], 0);
    // at 100 ms Bob is interpolated between 75 and 125 ms: y = 0.1 m
    let y = t.poses[1][2].unwrap().translation.vector.y;
    assert!((y - 0.1).abs() < 1e-6, "{y}");
    // at 0 ms Bob's first sample (25 ms) is within half a period: held
    assert!(t.poses[1][0].is_some());
}

#[test]
fn too_few_people_and_duplicate_names_are_clear_errors() {
    let people = three_people();
    let one = &people[..1];
    let e = track_meeting(one, &[], &MeetingParams::default()).unwrap_err();
    assert_eq!(e, MeetingError::TooFew { people: 1, targets: 0 });
    assert!(e.to_string().contains("two or more people"), "{e}");
    // one person and a static target is a meeting with a robot
    let robot = NamedTarget {
        name: "robot".into(),
        shape: crate::TargetShape::Sphere { center: [2.0, 0.0, 1.2], radius: 0.2 },
        action: None,
    };
    assert!(track_meeting(one, std::slice::from_ref(&robot), &MeetingParams::default()).is_ok());
    let twins = vec![people[0].clone(), Person { name: "ann".into(), ..people[1].clone() }];
    assert_eq!(
        track_meeting(&twins, &[], &MeetingParams::default()).unwrap_err(),
        MeetingError::DuplicateName("ann".into())
    );
    let bad = MeetingParams { cone_deg: 0.0, ..MeetingParams::default() };
    assert!(matches!(track_meeting(&people, &[], &bad), Err(MeetingError::Invalid(_))));
}

#[test]
fn a_static_target_is_a_focus_beside_the_people() {
    // Ann looks at the robot (at −30°) in the second half instead of Cat; Cat is not there
    let mut people = three_people();
    people.truncate(2);
    let robot = NamedTarget {
        name: "robot".into(),
        shape: crate::TargetShape::Sphere { center: [1.732, -1.0, 1.2], radius: 0.2 },
        action: None,
    };
    let result = track_meeting(&people, &[robot], &params(MeetingMethod::Model)).unwrap();
    assert_eq!(result.names, ["ann", "bob", "robot"]);
    let ann = &result.people[0];
    assert!(ann.frames[100..].iter().all(|f| f.target == Some(2)));
}

#[test]
fn with_tilt_a_look_down_at_the_table_is_nobody() {
    // Ann faces Bob across the table; every other second she looks down at her notes in the
    // same direction (head 25° down): pan alone cannot tell the two, tilt can
    let ann = Vector3::new(0.0f32, 0.0, 1.2);
    let bob = Vector3::new(2.0f32, 0.0, 1.2);
    let down = |k: u64| (k / 20) % 2 == 1;
    let ann_poses = (0..400u64)
        .map(|k| {
            let scatter = if k % 2 == 0 { 1.0f32 } else { -1.0 }.to_radians();
            let tilt = if down(k) { -25f32.to_radians() } else { 0.0 } + scatter;
            let d = Vector3::new(tilt.cos(), 0.0, tilt.sin());
            HeadPose::new(k * 50 * MS, look_at(ann, ann + d, Vector3::z()).unwrap())
        })
        .collect();
    let people = vec![
        Person::new("ann", ann_poses),
        Person::new("bob", (0..400).map(|k| HeadPose::new(k * 50 * MS, head_towards(bob, 180.0, ann, 1.0))).collect()),
    ];
    let share_of_down_as_none = |tilt: bool| {
        let r = track_meeting(&people, &[], &MeetingParams { tilt, ..params(MeetingMethod::Model) }).unwrap();
        let frames = &r.people[0].frames;
        let (mut none, mut total) = (0, 0);
        for (k, f) in frames.iter().enumerate() {
            if down(k as u64) {
                total += 1;
                none += usize::from(f.target.is_none());
            } else {
                assert_eq!(f.target, Some(1), "frame {k}: level, at Bob");
            }
        }
        none as f64 / total as f64
    };
    assert!(share_of_down_as_none(true) > 0.95, "{}", share_of_down_as_none(true));
    assert!(share_of_down_as_none(false) < 0.05, "pan alone sees Bob: {}", share_of_down_as_none(false));
}

#[test]
fn a_person_who_looks_mostly_to_one_side_of_the_group_is_fitted_in_the_right_mode() {
    // Chloe at the origin; Dev at 22.8°, Ana at 69.6° and Ben at 105.7°, 2 m away (the group's
    // centre about 66° from her), and a robot at −6.2°, beside the group. Her torso faces 34.9°
    // and her head turns 91 % of the way from it; she looks at the robot on half the frames, at
    // Dev on 20 %, Ana and Ben on 15 % each, in runs of 20 frames with ±3° of scatter (the
    // geometry of tests/reference/meeting_scene.py's seed 5). The head's pans, by hand: robot
    // −2.5°, Dev 23.9°, Ana 66.5°, Ben 99.3°. The starts about her mean pan alone, which the
    // robot pulls far to the side, end in a wrong mode (gain 0.62); a start through the group's
    // centre finds the drawn map, at a higher likelihood.
    let chloe = Vector3::new(0.0f32, 0.0, 1.2);
    let (dev, ana, ben) = (at_deg(2.0, 22.8), at_deg(2.0, 69.6), at_deg(2.0, 105.7));
    let robot_at = at_deg(1.5, -6.2);
    let robot = NamedTarget {
        name: "robot".into(),
        shape: crate::TargetShape::Sphere { center: robot_at.cast::<f64>().into(), radius: 0.15 },
        action: None,
    };
    let runs = [3usize, 0, 3, 1, 3, 2, 0, 3, 1, 3, 2, 3, 0, 3, 3, 0, 1, 3, 2, 3]; // 0 Dev, 1 Ana, 2 Ben, 3 robot
    let looked = [dev, ana, ben, robot_at];
    let n = 20 * runs.len() as u64 * 5;
    let truth = |k: u64| runs[(k / 20) as usize % runs.len()];
    let chloe_poses = (0..n)
        .map(|k| {
            let head = head_towards(chloe, 34.9, looked[truth(k)], 0.91);
            let scatter = [3.0f64, -1.0, 2.0, -3.0, 1.0, -2.0][(k % 6) as usize].to_radians() as f32;
            let turned = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), scatter) * head.rotation;
            HeadPose::new(k * 50 * MS, Iso3::from_parts(head.translation, turned))
        })
        .collect();
    let still =
        |at: Vector3<f32>| (0..n).map(|k| HeadPose::new(k * 50 * MS, head_towards(at, 0.0, chloe, 1.0))).collect();
    let people = vec![
        Person::new("chloe", chloe_poses),
        Person::new("dev", still(dev)),
        Person::new("ana", still(ana)),
        Person::new("ben", still(ben)),
    ];
    let result = track_meeting(&people, &[robot], &params(MeetingMethod::Model)).unwrap();
    assert_eq!(result.names, ["chloe", "dev", "ana", "ben", "robot"]);
    let fit = &result.people[0].fit;
    assert!((fit.gain - 0.91).abs() < 0.03, "gain {} (drawn 0.91)", fit.gain);
    let column = [1, 2, 3, 4];
    let right =
        result.people[0].frames.iter().enumerate().filter(|(k, f)| f.target == Some(column[truth(*k as u64)])).count();
    assert!(right as f64 >= 0.95 * n as f64, "{right} of {n} frames right");
}

/// A head at `eye` with this pan (about +z, from +x counter-clockwise) and tilt, degrees.
fn head_at(eye: Vector3<f32>, pan_deg: f64, tilt_deg: f64) -> Iso3 {
    let (pan, tilt) = (pan_deg.to_radians(), tilt_deg.to_radians());
    let d = Vector3::new(tilt.cos() * pan.cos(), tilt.cos() * pan.sin(), tilt.sin()).cast::<f32>();
    look_at(eye, eye + d, Vector3::z()).expect("a direction off the vertical")
}

/// Ann at the origin, her torso facing +x (the group's centre); Bob across the table at 0°,
/// Cat at 60° and Dev at −60°, 2 m away, all at her height. Her head turns 60 % of the way in
/// pan: Bob 0°, Cat 36°, Dev −36°, level. She also looks down at the table in front of her
/// (the eyes 10° left, ahead or 10° right and 30° down; the head 40 % of the way down: pans
/// −6°, 0°, 6°, tilt −12°) and away, level, at 150° (the head at 90°). Runs of 20 frames at
/// 20 Hz; every pose scattered ±2° in pan, alternately, and −3°, −1.5°, 0°, 1.5°, 3° in tilt.
fn ann_looks_down_and_away(table_tilt_deg: f64) -> (Vec<Person>, Vec<Option<usize>>) {
    let ann = Vector3::new(0.0f32, 0.0, 1.2);
    let (bob, cat, dev) = (at_deg(2.0, 0.0), at_deg(2.0, 60.0), at_deg(2.0, -60.0));
    // 1 Bob, 2 Cat, 3 Dev, 4 the table (left, ahead, right in turn), 5 away
    let runs = [1usize, 4, 2, 1, 5, 3, 4, 1, 2, 4, 3, 5];
    let table_pan = |k: u64| match (k / 20) as usize % runs.len() {
        1 => -6.0,
        6 => 0.0,
        _ => 6.0,
    };
    let n = 20 * runs.len() as u64 * 5;
    let look = |k: u64| runs[(k / 20) as usize % runs.len()];
    let ann_poses = (0..n)
        .map(|k| {
            let (pan, tilt) = match look(k) {
                1 => (0.0, 0.0),
                2 => (36.0, 0.0),
                3 => (-36.0, 0.0),
                4 => (table_pan(k), table_tilt_deg),
                _ => (90.0, 0.0),
            };
            let pan_scatter = if k % 2 == 0 { 2.0 } else { -2.0 };
            let tilt_scatter = [-3.0, -1.5, 0.0, 1.5, 3.0][(k % 5) as usize];
            HeadPose::new(k * 50 * MS, head_at(ann, pan + pan_scatter, tilt + tilt_scatter))
        })
        .collect();
    let still =
        |at: Vector3<f32>| (0..n).map(|k| HeadPose::new(k * 50 * MS, head_towards(at, 0.0, ann, 1.0))).collect();
    let people = vec![
        Person::new("ann", ann_poses),
        Person::new("bob", still(bob)),
        Person::new("cat", still(cat)),
        Person::new("dev", still(dev)),
    ];
    let truth = (0..n).map(|k| (look(k) <= 3).then_some(look(k))).collect();
    (people, truth)
}

#[test]
fn looks_down_in_front_and_level_looks_away_are_both_nobody() {
    let (people, truth) = ann_looks_down_and_away(-12.0);
    let with_tilt = MeetingParams { tilt: true, ..params(MeetingMethod::Model) };
    let result = track_meeting(&people, &[], &with_tilt).unwrap();
    let frames = &result.people[0].frames;
    let right = frames.iter().zip(&truth).filter(|(f, t)| f.target == **t).count();
    assert_eq!(right, frames.len(), "every look at the table and away is nobody, every look at a person theirs");
    let fit = &result.people[0].fit;
    // by hand: the looks down are 15 runs of 60, at pans −6°, 0°, 6° (each ±2°): mean 0° about
    // the world's x, scatter √(24 + 4) = 5.29°; tilt −12°; the looks away are 10 runs,
    // level, so the level share of `none` is 10 / 25 (a little more: the mixture lends the
    // part uniform in pan a few per cent of each level look at a person)
    let front = crate::math::wrap_pi((fit.mean_pan_deg + fit.none_pan_deg).to_radians()).to_degrees();
    assert!(front.abs() < 0.3, "looks down at {front}° (drawn 0°)");
    assert!((fit.none_pan_sd_deg - 28f64.sqrt()).abs() < 0.2, "pan scatter {}", fit.none_pan_sd_deg);
    assert!((fit.none_tilt_deg + 12.0).abs() < 0.2, "tilt {}", fit.none_tilt_deg);
    assert!((fit.none_level_share - 0.4).abs() < 0.05, "level share {}", fit.none_level_share);
    assert!((fit.gain - 0.6).abs() < 0.01, "gain {}", fit.gain);
}

#[test]
fn looks_down_that_the_tilt_cannot_tell_from_the_person_across_are_not_split_off() {
    // the head does not tilt towards the table at all: looks down lie on Bob in tilt, and in
    // pan within his spread, so a part of `none` in front would only split Bob's cluster in
    // two; it is not kept there, or holds next to nothing (the looks away, a tight cluster at
    // 90°, may take it), and every look at Bob stays his
    let (people, truth) = ann_looks_down_and_away(0.0);
    let with_tilt = MeetingParams { tilt: true, ..params(MeetingMethod::Model) };
    let result = track_meeting(&people, &[], &with_tilt).unwrap();
    let fit = &result.people[0].fit;
    let bob = fit.offset_deg + fit.gain * -fit.mean_pan_deg; // Bob at 0° in the world
    let down_share = (1.0 - fit.none_level_share) * fit.priors[4];
    assert!(
        fit.none_level_share == 0.0 || (fit.none_pan_deg - bob).abs() > 10.0 * fit.sd_deg || down_share < 0.02,
        "a part of `none` on Bob: {fit:?}"
    );
    let frames = &result.people[0].frames;
    for (f, t) in frames.iter().zip(&truth) {
        if *t == Some(1) {
            assert_eq!(f.target, Some(1));
        }
    }
}
