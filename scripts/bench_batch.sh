#!/usr/bin/env bash
# Throughput of `attn batch` on 1 and 2 threads, and of attn.batch on a Dask LocalCluster of
# two single-threaded workers, over the same sessions (docs/performance.md, "Many sessions").
#
#   ./scripts/bench_batch.sh [SESSIONS] [MINUTES]     # default 20 sessions of 2 minutes
#
# Needs a release build (cargo build --release -p attn-cli) and, for the Dask row, the wheel in
# target/pytest-venv with `distributed` (ATTN_WHEEL_PROFILE=release ./scripts/test_python.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-20}
minutes=${2:-2}
attn=target/release/attn
work=target/bench_batch
rm -rf "$work" && mkdir -p "$work"
echo "id,poses,scene,targets,labels" > "$work/sessions.csv"
for k in $(seq 1 "$n"); do
    "$attn" -q simulate --preset family --seed "$((5000 + k))" --minutes "$minutes" --out "$work/s$k" > /dev/null
    echo "s$k,s$k/poses.mcap,s$k/scene.ply,s$k/targets.json,s$k/labels.csv" >> "$work/sessions.csv"
done
options=(--no-viz --no-pictures)
time_it() { # label, command...
    local start end
    start=$(date +%s.%N)
    "${@:2}" > /dev/null 2>&1 || true
    end=$(date +%s.%N)
    echo "$1 $(echo "$end - $start" | bc)"
}
t1=$(time_it jobs1 "$attn" -q batch "$work/sessions.csv" --out "$work/out1" --jobs 1 --force -- "${options[@]}")
t2=$(time_it jobs2 "$attn" -q batch "$work/sessions.csv" --out "$work/out2" --jobs 2 --force -- "${options[@]}")
s1=${t1#* }; s2=${t2#* }
echo "sessions: $n of $minutes min (family draws 5001–$((5000 + n)))"
echo "attn batch --jobs 1: ${s1} s"
echo "attn batch --jobs 2: ${s2} s (throughput ×$(echo "scale=2; $s1 / $s2" | bc))"
for k in $(seq 1 "$n"); do cmp -s "$work/out1/s$k/track.csv" "$work/out2/s$k/track.csv" || echo "s$k: tracks differ"; done
py=target/pytest-venv/bin/python
if "$py" -c "import attn, distributed" 2> /dev/null; then
    read -r elapsed rows failed < <(ATTN_NUM_THREADS=1 "$py" scripts/bench_batch_dask.py "$work/sessions.csv" "$work/out_dask" 2)
    echo "attn.batch on Dask (2 workers × 1 thread): ${elapsed} s (throughput ×$(echo "scale=2; $s1 / $elapsed" | bc) of --jobs 1), $rows rows, $failed failed"
    for k in $(seq 1 "$n"); do cmp -s "$work/out1/s$k/track.csv" "$work/out_dask/s$k/track.csv" || echo "s$k: Dask's track differs"; done
fi
