//! attn's end-to-end tests: see `e2e/main.rs` (`cargo test -p attn-e2e`). They run the CLI's
//! commands in-process through the `attn_cli` library, on scenarios written by the simulator,
//! and score the results against the simulator's ground truth and scikit-learn's κ.
