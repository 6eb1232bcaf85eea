//! Tracking the target of attention frame by frame (DESIGN §5, Veronese et al. §3.3), and the
//! STAM-style bookkeeping of what was seen, when and for how long.

mod algorithm;
pub(crate) mod hmm;
mod ledger;
mod params;
mod sight;

pub use algorithm::{MAX_TRACKED_TARGETS, TrackFrame, Tracker};
pub use ledger::{AttentionLedger, LedgerSummary, TargetState, TargetSummary, Visit};
pub use params::{Evidence, HmmParams, TrackerParams};
pub use sight::HeadEyeModel;
pub(crate) use sight::{CALIBRATION_FRAMES, estimate_up};
