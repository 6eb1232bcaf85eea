#!/usr/bin/env bash
# Runs every test of attn: formatting, clippy, the Rust tests of the whole workspace (unit,
# integration, CLI, doc tests), then builds the Python wheel with maturin, installs it into a
# fresh virtual environment and runs pytest and mypy's stubtest.
#
# Tests that read ../shared/data print "skipped: …" when that folder is absent.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s  [%dm%02ds]\n' "$*" $((SECONDS / 60)) $((SECONDS % 60)); }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --quiet -- -D warnings

step "cargo test --workspace"
cargo test --workspace

if [ -f crates/attn-py/pyproject.toml ]; then
    step "Python wheel (maturin) and pytest"
    ./scripts/test_python.sh
fi

step "all tests passed"
