#!/usr/bin/env bash
# Builds the attn wheel with maturin, installs it into a fresh virtual environment and runs the
# Python tests (pytest over crates/attn-py/tests, warnings as errors) and mypy's stubtest.
#
# The wheel is built in cargo's dev profile (dependencies at opt-level 2), which reuses the
# artifacts of `cargo test`; `ATTN_WHEEL_PROFILE=release` builds an optimised wheel instead
# (what the performance numbers in docs/performance.md use).
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/pytest-venv
rm -rf "$venv" target/wheels/attn-*.whl
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "maturin>=1.9,<2" "numpy>=1.21" pytest hypothesis mypy "distributed>=2024.1" "mcap-ros2-support>=0.5"

profile=()
if [ "${ATTN_WHEEL_PROFILE:-dev}" = release ]; then profile=(--release); fi
"$venv/bin/maturin" build --quiet "${profile[@]}" --manifest-path crates/attn-py/Cargo.toml --out target/wheels
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check target/wheels/attn-*.whl

# the CLI, for the tests that compare attn.run with `attn run`: `cargo test --no-run` builds the
# binary with the same features as `cargo test --workspace` (a no-op right after it), where
# `cargo build -p attn-cli` would resolve features differently and rebuild half the workspace
cargo test --workspace --no-run --quiet
export ATTN_BIN="$PWD/target/debug/attn"

cd crates/attn-py
"../../$venv/bin/python" -m pytest -q tests
"../../$venv/bin/python" -m mypy.stubtest attn._attn
