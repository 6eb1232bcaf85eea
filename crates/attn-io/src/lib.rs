//! attn-io: the file formats of attn.
//!
//! Readers for what other tools write — MCAP logs of ROS 2 and Foxglove ([`mcap`]), OpenFace
//! CSVs and plain pose tables ([`poses`]), PLY, PCD and XYZ point clouds ([`cloud`]), the scene's
//! named targets ([`targets`]) — and writers for attn's results ([`write`]). Every reader
//! returns a typed [`Error`] naming the file and the place; records that can be skipped safely
//! are skipped and counted in a [`Report`], so that nothing is lost silently.
//!
//! # Example
//! ```no_run
//! use attn_io::poses::{PoseOptions, read_poses};
//! let logs = read_poses(std::path::Path::new("session.mcap"), &PoseOptions::default())?;
//! println!("{} frames, {} with a pose, from {}", logs[0].poses.len(), logs[0].with_pose(), logs[0].source);
//! # Ok::<(), attn_io::Error>(())
//! ```
#![warn(missing_docs)]

pub mod batch;
pub mod cloud;
mod error;
pub mod inspect;
pub mod manifest;
pub mod mcap;
pub mod meeting;
pub mod pipeline;
pub mod poses;
pub mod render;
mod report;
pub mod screen;
pub mod sniff;
mod table;
pub mod targets;
pub mod write;

pub use error::{Error, Listing, Place, Result, TopicInfo};
pub use report::{Report, Skipped};
