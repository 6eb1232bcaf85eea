#!/usr/bin/env bash
# attn live's latency and memory (issue 16): a family scene of 264,432 points (seed 1042) and
# its poses as a pose table, 100,800 frames (56 min at 30 Hz) and 1,008,000 (9 h 20 min),
# piped in as fast as attn reads them. Prints the p50/p99 latency attn live measures (from
# reading the line that completes a frame to writing its answer, past the training window) and
# the peak resident memory of each run. Needs /usr/bin/time. Takes about two minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p attn-cli --bin attn
attn=target/release/attn
dir=target/bench_live
rm -rf "$dir"
for minutes in 56 560; do
    "$attn" simulate -q --preset family --seed 1042 --minutes "$minutes" --format csv --out "$dir/m$minutes" > /dev/null
    /usr/bin/time -f "peak RSS %M kB, %e s" "$attn" live --poses - --scene "$dir/m$minutes/scene.ply" \
        --targets "$dir/m$minutes/targets.json" < "$dir/m$minutes/poses.csv" > /dev/null 2> "$dir/m$minutes.log"
    echo "== $minutes min: $(grep -c . "$dir/m$minutes/poses.csv") lines"
    grep -E "frames read|peak RSS" "$dir/m$minutes.log"
done
