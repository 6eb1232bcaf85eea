//! Integration tests of attn-io, in one binary.
//!
//! - `reference`: a ROS 2 bag written by the reference Python encoder, decoded and compared.
//! - `real_data`: files other tools wrote (`../shared/data/`), skipped with a message when absent.
//! - `round_trip`: every writer read back by its reader.
//! - `screen`: screen mode's files (OpenFace gaze, calib.csv, heat-map PNGs).
//! - `bad_input`: corrupt, truncated, lying and empty files give one clear error or a report.
//! - `fuzz`: every reader on randomly mutated files: an answer or an error, never a panic or a hang.
//! - `largest_allocation`: the largest single allocation a reader asks for, on files whose length
//!   fields lie (this binary's allocator records it per thread).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod bad_input;
mod fuzz;
mod largest_allocation;
mod pictures;
mod real_data;
mod reference;
mod round_trip;
mod screen;
mod util;
