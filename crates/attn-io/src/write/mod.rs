//! attn's outputs, and pose logs written the way real sources write them (for the simulator
//! and for round-trip tests).

mod labels;
mod live_viz;
mod mcap_out;
mod meeting_viz;
mod openface;
mod poses_mcap;
mod summary;
mod track;
mod viz;

pub use labels::{PersonLabels, read_labels, read_person_labels, write_labels, write_person_labels};
pub use live_viz::LiveViz;
pub use mcap_out::McapOut;
pub use meeting_viz::write_meeting_viz;
pub use openface::{write_openface_csv, write_openface_faces};
pub use poses_mcap::{
    write_pose_in_frame, write_pose_stamped, write_pose_stamped_topics, write_tf_chain, write_tf_heads,
};
pub use summary::{
    DataLoss, FrameCounts, ModelSummary, PosesSummary, ProtocolConfig, RunConfig, RunSummary, SceneSummary, Times,
    Transitions, write_json,
};
pub(crate) use track::number;
pub use track::{
    TrackCsvStream, TrackRow, TrackTable, read_track, score_track, track_json, write_track_csv, write_track_jsonl,
    write_visits_csv,
};
pub use viz::{VizInput, ellipsoid, write_viz};
