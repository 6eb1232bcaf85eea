//! The `attn` command-line tool as a library.
//!
//! The binary (`src/main.rs`) parses the command line and calls [`commands::dispatch`]. The
//! commands are argument parsing, progress and printing over the libraries: `attn run` is
//! [`attn_io::pipeline::run`] with [`attn_core::pipeline::RunOptions`] built from its flags,
//! the same call Python's `attn.run` makes.

pub mod batch;
pub mod cli;
pub mod commands;
pub mod context;
pub mod options;
pub mod output;
