//! The field of view: head poses, envelopes, kernels (DESIGN §2–3).
//!
//! [`HeadPose`] carries `T_world_head`; [`FovParams`] is checked into a [`FieldOfView`], which
//! says whether a head-frame point is in view and how much attention it gets; [`ViewFrame`]
//! places a field of view at one pose for a frame (world→head transform, culling planes).

mod envelope;
mod eye_lead;
mod head_pose;
mod kernel;
pub(crate) mod params;
pub(crate) mod pointwise;
mod view_frame;

pub use envelope::Envelope;
pub use eye_lead::{MAX_INTERPOLATION_GAP_S, lead_poses, settle_poses};
pub(crate) use eye_lead::{SPEED_WINDOW_NS, settle_poses_into};
pub use head_pose::{HeadAxes, HeadPose, QUATERNION_NORM_TOLERANCE, UnknownHeadAxes, look_at};
pub use kernel::Kernel;
pub use params::{FieldOfView, FovParams};
pub use pointwise::fast_exp;
pub use view_frame::{ViewFrame, Visibility};
