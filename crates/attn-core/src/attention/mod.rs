//! Attention allocation (DESIGN §3, §9): the indexed point cloud, the per-frame pass and the
//! accumulated attention map.

mod frame;
mod map;
mod occlusion;
mod params;
mod point_cloud;
mod slicing;

pub(crate) use frame::leaf_moments;
pub(crate) use frame::{FOLD_CHUNK, fold_chunks};
pub use frame::{FrameWorkspace, LeafStats, score_leaf};
pub use map::{AttentionMap, BATCH_FRAMES, FrameStats, FrameStatus, MapTotals};
pub use occlusion::OcclusionParams;
pub use params::{Accumulation, MapParams};
pub(crate) use point_cloud::check_len;
pub use point_cloud::{LEAF_SIZE, PointCloud};
pub use slicing::{SLICE_LEVELS, Slice, gradient_slices};
