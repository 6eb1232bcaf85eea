//! attn-core: where does a person's visual attention go?
//!
//! Given a static point cloud of a scene ([`PointCloud`]) and a stream of head poses
//! ([`HeadPose`]), attn-core computes per frame which points lie in the person's field of view
//! ([`FieldOfView`]: a pyramid, cone or cylinder with a Gaussian, uniform or taper kernel) and how
//! much attention each receives, and accumulates it into an [`AttentionMap`] (cumulative,
//! immediate, decaying or windowed). The methods and conventions are those of the project's
//! DESIGN: the head frame H has +z along the line of sight, +x to the person's right, +y down;
//! units are metres, seconds (as `u64` nanoseconds for time) and radians.
//!
//! The core is pure computation (no file I/O). Points live in BVH leaves of [`LEAF_SIZE`]
//! points in Morton order; a frame culls leaves with the parry3d BVH, skips the per-point test
//! for leaves fully inside, and spreads the work over rayon's threads (feature `rayon`, on by
//! default). After construction no frame allocates.
//!
//! # Example
//! ```
//! use std::sync::Arc;
//! use attn_core::{Accumulation, AttentionMap, FovParams, HeadAxes, HeadPose, MapParams, PointCloud};
//!
//! // a small wall of points 2 m in front of a person standing at the origin, facing +x (ROS axes)
//! let wall: Vec<[f32; 3]> = (0..400).map(|i| [2.0, (i % 20) as f32 * 0.1 - 1.0, (i / 20) as f32 * 0.1]).collect();
//! let cloud = Arc::new(PointCloud::new(&wall)?);
//! let fov = FovParams::default().check()?;
//! let mut map = AttentionMap::new(cloud, fov, MapParams::new(Accumulation::Cumulative))?;
//! for frame in 0..10u64 {
//!     let pose = HeadPose::from_position_xyzw(frame * 33_000_000, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], HeadAxes::Rep103)?;
//!     map.update(&pose)?;
//! }
//! let v = map.values();
//! let most = (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
//! assert_eq!(wall[most], [2.0, 0.0, 1.0]); // straight ahead at eye height
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod attention;
mod error;
pub mod eval;
pub mod fov;
pub mod gmm;
pub mod math;
pub mod meeting;
pub mod pipeline;
pub mod protocol;
pub mod screen;
pub mod targets;
pub mod tracker;

pub use attention::{
    Accumulation, AttentionMap, FrameStats, FrameStatus, FrameWorkspace, LEAF_SIZE, MapParams, MapTotals,
    OcclusionParams, PointCloud,
};
pub use error::{Error, Result};
pub use fov::{Envelope, FieldOfView, FovParams, HeadAxes, HeadPose, Kernel, lead_poses, look_at, settle_poses};
pub use gmm::{Components, GaussianMixture, GmmParams, fit_gmm};
pub use pipeline::{Pipeline, RunOptions};
pub use protocol::{
    LiveFrame, LiveTracker, MapSight, ProtocolParams, ProtocolResult, Refit, Start, run_protocol,
    run_protocol_with_progress,
};
pub use targets::{NamedTarget, TargetShape};
pub use tracker::{AttentionLedger, Evidence, HeadEyeModel, HmmParams, TrackFrame, Tracker, TrackerParams};
