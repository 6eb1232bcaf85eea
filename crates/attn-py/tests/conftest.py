"""Shared fixtures: the `attn` binary and a short simulated office session."""

import csv
import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


def _attn_binary() -> Path:
    """The CLI built by `cargo test`/`cargo build` (ATTN_BIN overrides)."""
    if "ATTN_BIN" in os.environ:
        return Path(os.environ["ATTN_BIN"])
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "attn"
        if p.exists():
            return p
    found = shutil.which("attn")
    if found:
        return Path(found)
    pytest.fail("the attn binary is not built: run `cargo build -p attn-cli` (or set ATTN_BIN)")


@pytest.fixture(scope="session")
def attn_bin() -> Path:
    return _attn_binary()


@pytest.fixture(scope="session")
def office(tmp_path_factory: pytest.TempPathFactory, attn_bin: Path) -> Path:
    """`attn simulate --preset office --seed 3 --minutes 2`: poses.mcap, scene.ply, targets.json, labels.csv."""
    out = tmp_path_factory.mktemp("office")
    subprocess.run(
        [str(attn_bin), "-q", "simulate", "--preset", "office", "--seed", "3", "--minutes", "2", "--out", str(out)],
        check=True,
    )
    return out


def read_track_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
