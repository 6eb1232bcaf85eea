#!/usr/bin/env bash
# attn live's latency and memory (issue 16): a family scene of 264,432 points (seed 1042) and
# its poses as a pose table, 100,800 frames (56 min at 30 Hz) and 1,008,000 (9 h 20 min),
# piped in as fast as attn reads them. Prints the p50/p99 latency attn live measures (from
# reading the line that completes a frame to writing its answer, past the training window) and
# the peak resident memory of each run. Then `--serve` (the Foxglove server): 90 s of the same
# scene replayed at its recorded 30 Hz, without a viewer and with one connected (the
# foxglove_watch example, on the same two cores). Last, `--out` over the same 90 s at 30 Hz.
# Last, --learn with refits in the background. Needs /usr/bin/time. Takes about ten minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p attn-cli --bin attn --example foxglove_watch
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
# the 56 minutes again, learning the model from the stream: the refits' thread sets the pace
/usr/bin/time -f "peak RSS %M kB, %e s" "$attn" live --poses - --scene "$dir/m56/scene.ply" \
    --targets "$dir/m56/targets.json" --learn < "$dir/m56/poses.csv" > /dev/null 2> "$dir/m56_learn.log"
echo "== 56 min, --learn (refits every 30 s)"
grep -E "frames read|peak RSS" "$dir/m56_learn.log"

# --serve at 30 Hz: without a viewer, then with one
"$attn" simulate -q --preset family --seed 1042 --minutes 1.5 --format csv --out "$dir/serve" > /dev/null
for viewer in no yes; do
    port=$((8765 + RANDOM % 1000))
    if [ "$viewer" = yes ]; then
        target/release/examples/foxglove_watch "ws://127.0.0.1:$port" > "$dir/watch.txt" &
    fi
    /usr/bin/time -f "peak RSS %M kB, %e s" "$attn" live --replay --poses "$dir/serve/poses.csv" \
        --scene "$dir/serve/scene.ply" --targets "$dir/serve/targets.json" --serve "127.0.0.1:$port" \
        > /dev/null 2> "$dir/serve_$viewer.log"
    wait
    echo "== --serve, 90 s at 30 Hz, viewer: $viewer"
    grep -E "frames read|peak RSS" "$dir/serve_$viewer.log"
    if [ "$viewer" = yes ]; then cat "$dir/watch.txt"; fi
done

# --out at 30 Hz (the files of attn run as the frames come): the same 90 s replayed
/usr/bin/time -f "peak RSS %M kB, %e s" "$attn" live --replay --poses "$dir/serve/poses.csv" \
    --scene "$dir/serve/scene.ply" --targets "$dir/serve/targets.json" --out "$dir/out" \
    > /dev/null 2> "$dir/out.log"
echo "== --out, 90 s at 30 Hz"
grep -E "frames read|peak RSS|wrote" "$dir/out.log"
du -b "$dir/out/viz.mcap" "$dir/out/track.csv"

# --learn at 30 Hz: the model learned on a 30 s window, then refitted every 5 s on a thread of
# its own (the same 90 s replayed)
/usr/bin/time -f "peak RSS %M kB, %e s" "$attn" live --replay --poses "$dir/serve/poses.csv" \
    --scene "$dir/serve/scene.ply" --targets "$dir/serve/targets.json" --learn --train-seconds 30 \
    --refit-every 5 > /dev/null 2> "$dir/learn.log"
echo "== --learn --refit-every 5, 90 s at 30 Hz"
grep -E "frames read|frames were due|peak RSS" "$dir/learn.log"
