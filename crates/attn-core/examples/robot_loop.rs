//! A robot's attention loop: a pose source on one thread (here a simulated head tracker, in a
//! robot its camera pipeline or a ROS subscriber), the tracker on another, a channel between
//! them. The tracker's path allocates nothing per frame once the head–eye calibration's window
//! has closed (`tests/no_alloc.rs`), so it can sit in a control loop.
//!
//! ```sh
//! cargo run --release -p attn-core --example robot_loop
//! ```

use std::sync::Arc;
use std::sync::mpsc::sync_channel;
use std::time::Instant;

use attn_core::math::{Iso3, Vec3};
use attn_core::{HeadPose, LiveTracker, NamedTarget, PointCloud, RunOptions, TargetShape, look_at};

/// A room 4 × 4 × 2.5 m scanned every 5 cm on its walls and floor, and two boxes on a table.
fn room() -> (Vec<[f32; 3]>, Vec<NamedTarget>) {
    let mut points = Vec::new();
    let steps = |a: f32, b: f32| (0..=((b - a) / 0.05) as i32).map(move |k| a + k as f32 * 0.05);
    for x in steps(-2.0, 2.0) {
        for z in steps(0.0, 2.5) {
            points.extend([[x, 2.0, z], [x, -2.0, z], [2.0, x, z], [-2.0, x, z]]);
        }
        for y in steps(-2.0, 2.0) {
            points.push([x, y, 0.0]);
        }
    }
    let boxes = [("cup", [0.6, 1.2, 0.8]), ("laptop", [-0.5, 1.3, 0.8])];
    let mut targets = Vec::new();
    for (name, c) in boxes {
        for dx in steps(-0.1, 0.1) {
            for dz in steps(-0.1, 0.1) {
                points.extend([[c[0] + dx, c[1] - 0.1, c[2] + dz], [c[0] + dx, c[1] + 0.1, c[2] + dz]]);
            }
        }
        let shape = TargetShape::Box { center: c.map(f64::from), size: [0.2; 3], rotation_xyzw: [0.0, 0.0, 0.0, 1.0] };
        targets.push(NamedTarget { name: name.into(), shape, action: None });
    }
    (points, targets)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (points, targets) = room();
    let cloud = Arc::new(PointCloud::new(&points)?);
    // attn run's defaults, with a 5 s calibration window
    let pipeline = RunOptions { train_seconds: 5.0, ..RunOptions::default() }.build(cloud.bounds())?;
    let mut live = LiveTracker::named(cloud, pipeline.fov.check()?, &targets, &pipeline.protocol)?;
    let names = live.names().to_vec();
    println!("tracking {:?}, each frame answered {:.2} s after it", &names, live.lag_ns() as f64 * 1e-9);

    // the pose source: a seated person at 100 Hz looking from one box to the other every 2 s
    // (optical head axes: z forward), a bounded channel so that a stalled tracker slows it
    let (send, receive) = sync_channel::<HeadPose>(64);
    let source = std::thread::spawn(move || {
        let eye = Vec3::new(0.0, 0.0, 1.2);
        for k in 0..3000u64 {
            let t = k * 10_000_000;
            let at = if (k / 200) % 2 == 0 { Vec3::new(0.6, 1.2, 0.8) } else { Vec3::new(-0.5, 1.3, 0.8) };
            let pose = look_at(eye, at, Vec3::z()).map(|iso: Iso3| HeadPose::new(t, iso));
            if send.send(pose.unwrap_or_else(|| HeadPose::no_pose(t))).is_err() {
                break;
            }
        }
    });

    // the tracker: answers as they come, a line when the attended target changes
    let mut last: Option<usize> = None;
    let (mut answered, mut slowest) = (0usize, 0f64);
    for pose in receive {
        let (clock, calibrated) = (Instant::now(), live.head_eye().is_some());
        live.push(pose, &mut |f| {
            answered += 1;
            if f.target != last {
                let name = f.target.map_or("(no pose)", |k| names[k].as_str());
                println!("{:7.2} s  {name:<8} {:.2}", f.timestamp_ns as f64 * 1e-9, f.confidence);
                last = f.target;
            }
        })?;
        if calibrated {
            slowest = slowest.max(clock.elapsed().as_secs_f64());
        }
    }
    live.finish(&mut |_| answered += 1)?;
    source.join().map_err(|_| "the pose source panicked")?;
    println!("{answered} frames answered; past the calibration window the slowest push took {:.3} ms", slowest * 1e3);
    Ok(())
}
