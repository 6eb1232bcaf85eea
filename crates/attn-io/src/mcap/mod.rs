//! MCAP logs: ROS 2 (CDR) and Foxglove (protobuf, JSON) poses, TF trees and point clouds.

mod container;
pub mod db3;
mod lengths;
mod messages;
mod poses;
pub mod ros2;
mod source;
mod tf;

pub use container::{McapContents, RECORD_LIMIT, contents, for_each_message, read_summary};
pub use messages::{Kind, StampedPose, StampedTransform, decode_pose, decode_transforms};
pub use poses::{read_db3_poses, read_mcap_poses, readable_topics};
pub use tf::{TfBuffer, TfInsertError};
