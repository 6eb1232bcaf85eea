"""attn.meeting against `attn meeting`: the same library call, the same track."""

import json
import subprocess
from pathlib import Path

import pytest

import attn
from conftest import read_track_csv


@pytest.fixture(scope="module")
def meeting_sim(tmp_path_factory: pytest.TempPathFactory, attn_bin: Path) -> Path:
    out = tmp_path_factory.mktemp("meeting")
    subprocess.run(
        [str(attn_bin), "-q", "simulate", "--preset", "meeting", "--seed", "8", "--minutes", "1", "--out", str(out)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return out


def test_meeting_equals_the_cli(meeting_sim: Path, attn_bin: Path, tmp_path: Path):
    cli = tmp_path / "cli"
    subprocess.run(
        [str(attn_bin), "-q", "meeting", "--poses", str(meeting_sim / "poses.csv"), "--targets",
         str(meeting_sim / "targets.json"), "--out", str(cli), "--no-viz", "--no-pictures"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    rows = read_track_csv(cli / "track.csv")
    r = attn.meeting(meeting_sim / "poses.csv", targets=meeting_sim / "targets.json")
    t = r.track
    assert len(t["person"]) == len(rows)
    assert list(t["person"]) == [row["person"] for row in rows]
    assert list(t["target"]) == [row["target"] for row in rows]
    assert [float(c) for c in t["confidence"]] == [float(row["confidence"]) for row in rows]
    assert sorted(r.people) == ["ana", "ben", "chloe", "dev"]
    assert r.names[-1] == "robot"
    # each person's looking-at shares and nobody add up to 1
    summary = r.summary
    for row in summary["group"]["looking_at"]:
        assert abs(sum(row) - 1.0) < 1e-9
    for person, shares in r.looking_at.items():
        assert person not in shares
        assert abs(sum(shares.values()) - 1.0) < 1e-9
    for episode in r.mutual_gaze:
        assert episode["end_s"] > episode["start_s"]
    assert r.written == []
    # the keyword arguments' defaults are the CLI flags' (the library's constants)
    cli_summary = json.loads((cli / "summary.json").read_text())
    assert summary["config"] == cli_summary["config"]


def test_meeting_options_and_errors(meeting_sim: Path, tmp_path: Path):
    r = attn.meeting(meeting_sim / "poses.mcap", person={"anna": "/ana/head_pose", "bo": "/ben/head_pose"},
                     method="cone", out=tmp_path / "o", viz=False, pictures=False)
    assert sorted(r.people) == ["anna", "bo"]
    assert sorted(p.name for p in map(Path, r.written)) == ["manifest.json", "summary.json", "track.csv", "visits.csv"]
    with pytest.raises(ValueError, match="method"):
        attn.meeting(meeting_sim / "poses.csv", method="bogus")
    one = tmp_path / "one.csv"
    one.write_text("timestamp_ns,person,x,y,z,qx,qy,qz,qw\n0,ana,0,0,1.2,0,0,0,1\n50000000,ana,0,0,1.2,0,0,0,1\n")
    with pytest.raises(ValueError, match="two or more people"):
        attn.meeting(one)
