//! Integration tests of attn-core, in one binary (the allocation test has its own, because it
//! installs a global allocator).
//!
//! - `oracle`: the BVH path against a plain loop over every point (property tests).
//! - `gmm`: the weighted GMM against scikit-learn, its invariants and bad input.
//! - `modes`: the temporal accumulation modes on hand-worked sequences.
//! - `occlusion`: the depth-buffer test on a wall.
//! - `parallel`: serial and parallel frames agree.
//! - `tracker`: the trackers (GMM, named targets, HMM) and the online protocol.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod gmm;
mod modes;
mod occlusion;
mod oracle;
mod parallel;
mod tracker;
mod util;
