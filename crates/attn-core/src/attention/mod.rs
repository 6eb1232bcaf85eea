//! Attention allocation (DESIGN §3, §9): the indexed point cloud, the per-frame pass and the
//! accumulated attention map.

mod frame;
mod map;
mod occlusion;
mod params;
mod point_cloud;

pub use frame::{FrameWorkspace, LeafStats, score_leaf};
pub(crate) use frame::{for_each_maybe_parallel, map_leaf_chunks, map_reduce_maybe_parallel};
pub use map::{AttentionMap, FrameStats, FrameStatus, MapTotals};
pub use occlusion::OcclusionParams;
pub use params::{Accumulation, MapParams};
pub(crate) use point_cloud::check_len;
pub use point_cloud::{LEAF_SIZE, PointCloud};
