#!/usr/bin/env bash
# Determinism (docs/reliability.md): `attn run` on the same inputs with 1, 2 and 7 threads, and
# `attn.run` from Python, must write the same files byte for byte. summary.json differs only in
# its `times` (wall-clock seconds per phase) and manifest.json in summary.json's hash: both are
# compared with those left out.
#
#   ./scripts/check_determinism.sh [PRESET] [MINUTES]     # default: family seed 3009, 4 minutes
#
# Needs a release build (cargo build --release -p attn-cli) and, for the Python run, the wheel in
# target/pytest-venv (./scripts/test_python.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-family}
minutes=${2:-4}
attn=target/release/attn
py=target/pytest-venv/bin/python
work=target/determinism
rm -rf "$work" && mkdir -p "$work"
"$attn" -q simulate --preset "$preset" --seed 3009 --minutes "$minutes" --out "$work/sim" > /dev/null
inputs=(--poses "$work/sim/poses.mcap" --scene "$work/sim/scene.ply" --targets "$work/sim/targets.json")
for n in 1 2 7; do
    "$attn" -q --threads "$n" run "${inputs[@]}" --out "$work/threads$n" > /dev/null
done
if [ -x "$py" ]; then
    "$py" -c "import attn, sys; attn.run(sys.argv[1] + '/poses.mcap', sys.argv[1] + '/scene.ply', targets=sys.argv[1] + '/targets.json', out=sys.argv[2])" "$work/sim" "$work/python"
fi
# the comparable form of a folder: every file's hash, summary.json without `times`, no manifest
digest() {
    (cd "$1" && for f in $(ls | sort); do
        case "$f" in
            manifest.json) ;;
            summary.json) echo "$f $(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d.pop("times", None); import hashlib; print(hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest())' "$f")" ;;
            *) echo "$f $(sha256sum "$f" | cut -d' ' -f1)" ;;
        esac
    done)
}
reference=$(digest "$work/threads1")
status=0
for d in threads2 threads7 python; do
    [ -d "$work/$d" ] || { echo "$d: not run (no wheel in $py)"; continue; }
    if [ "$(digest "$work/$d")" == "$reference" ]; then
        echo "$d: identical to 1 thread ($(ls "$work/$d" | wc -l) files)"
    else
        echo "$d: DIFFERS from 1 thread:"
        diff <(echo "$reference") <(digest "$work/$d") || true
        status=1
    fi
done
exit $status
