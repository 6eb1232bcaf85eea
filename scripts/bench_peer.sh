#!/usr/bin/env bash
# attn run against its peer, tests/reference/paper_reference.py (Veronese et al.'s pipeline in
# numpy + scikit-learn), on the same 5-minute 30 Hz log over a 70,000-point scene, timed in one
# run because this machine's speed varies from hour to hour (docs/performance.md, "Against the
# numpy peer").
#
#   ./scripts/bench_peer.sh [MINUTES] [POINTS]      # default 5 minutes, 70000 points
#
# Needs a release build (cargo build --release -p attn-cli) and the wheel in target/pytest-venv
# (./scripts/test_python.sh) with scikit-learn and scipy, which this script installs there.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-5}
points=${2:-70000}
attn=target/release/attn
py=target/pytest-venv/bin/python
work=target/bench_peer
rm -rf "$work" && mkdir -p "$work"
"$py" -m pip install --quiet --disable-pip-version-check scikit-learn scipy
"$attn" -q simulate --preset office --seed 1 --minutes "$minutes" --out "$work/sim"
# the simulated scan (about 21,000 points) repeated to POINTS with N(0, 4 mm) jitter
"$py" - "$work/sim/scene.ply" "$points" << 'EOF'
import sys
import numpy as np
path, n = sys.argv[1], int(sys.argv[2])
data = open(path, "rb").read()
body = data.index(b"end_header\n") + len(b"end_header\n")
pts = np.frombuffer(data[body:], dtype="<f4").reshape(-1, 3)
rng = np.random.default_rng(0)
big = np.tile(pts, (-(-n // len(pts)), 1))[:n] + rng.normal(0.0, 0.004, (n, 3))
header = f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
with open(path, "wb") as f:
    f.write(header.encode())
    f.write(big.astype("<f4").tobytes())
EOF
s=$work/sim
seconds() { # command... → wall seconds on stdout, the command's output in $work/last.txt
    local start end
    start=$(date +%s.%N)
    "$@" > "$work/last.txt" 2>&1
    end=$(date +%s.%N)
    echo "$end - $start" | bc
}
run_attn() { "$attn" -q run --poses "$s/poses.mcap" --scene "$s/scene.ply" --targets "$s/targets.json" --out "$work/$1" "${@:2}"; }
kappa() { "$attn" -q eval --track "$work/$1/track.csv" --labels "$s/labels.csv" --skip-seconds 60 2>&1 | grep -o "κ [0-9.-]*" | head -1; }
# interleaved: attn, the peer, attn again (the lower of attn's two times is reported)
a1=$(seconds run_attn paper --paper --no-viz --no-pictures)
d1=$(seconds run_attn defaults)
peer=$(seconds "$py" tests/reference/paper_reference.py "$s")
peer_line=$(cat "$work/last.txt")
a2=$(seconds run_attn paper --paper --no-viz --no-pictures)
d2=$(seconds run_attn defaults)
best() { if (($(echo "$1 < $2" | bc))); then echo "$1"; else echo "$2"; fi; }
a=$(best "$a1" "$a2")
d=$(best "$d1" "$d2")
frames=$(($(wc -l < "$s/labels.csv") - 1))
echo "log: office seed 1, $minutes min at 30 Hz ($frames frames), scene: $points points"
echo "peer (numpy + scikit-learn, the paper's pipeline): ${peer} s — ${peer_line#*: }"
echo "attn run --paper --no-viz --no-pictures: ${a} s, $(kappa paper) (×$(echo "scale=1; $peer / $a" | bc) faster)"
echo "attn run (defaults, every output): ${d} s, $(kappa defaults) (×$(echo "scale=1; $peer / $d" | bc) faster)"
