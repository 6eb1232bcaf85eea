#!/usr/bin/env bash
# attn on issue 10's independent workbench scene (tests/reference/workbench_scene.py: a monitor,
# a notebook read with the head aiming beyond the page, a 12 cm box and an 8 cm lamp on a
# densely scanned desk), run as a user would: `attn run --train-seconds 60`, then `attn eval
# --skip-seconds 60` (the last two scenes are the first again, written as OpenFace would, with
# a webcam's pose, and as a ROS 2 TF chain by mcap-ros2-support: tests/reference/poses_to_tf_mcap.py,
# whose Python needs that package). Prints a Markdown table of κ on frames with a valid pose for the
# defaults and `--paper`; with REFERENCE=1 also the paper's pipeline in numpy + scikit-learn
# (tests/reference/paper_reference.py; the Python needs numpy, scipy, scikit-learn and the attn
# wheel). docs/evaluation.md, "An independent workbench", reports its output; a check, never
# used to choose a default.
#
#   cargo build --release -p attn-cli && ./scripts/check_workbench.sh [OUT_DIR]   # ~2 min
#   PYTHON=.venv/bin/python REFERENCE=1 ./scripts/check_workbench.sh              # ~12 min
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/workbench}
py=${PYTHON:-python3}
attn=target/release/attn
[ -x "$attn" ] || { echo "build attn first: cargo build --release -p attn-cli" >&2; exit 1; }

kappa() { "$attn" eval --track "$1" --labels "$2" --skip-seconds 60 | sed -n 's/.*valid poses \(-\?[0-9.]*\)).*/\1/p' | tail -1; }

header="| scene | defaults | \`--paper\` |"
rule="|---|---|---|"
if [ "${REFERENCE:-0}" = 1 ]; then header="$header reference (numpy + scikit-learn) |"; rule="$rule---|"; fi
echo "$header"
echo "$rule"
for variant in "1" "2" "3" "4 --rate 10" "5 --share 0.8" "6 --rate 60 --share 0.7" "1 --openface" "1 --tf"; do
    read -r seed options <<<"$variant"
    dir="$out/seed$seed${options:+${options// /}}"
    rm -rf "$dir"
    row="| seed $seed${options:+ ($options)} |"
    poses=(--poses "$dir/poses.csv")
    if [ "$options" = --tf ]; then
        "$py" tests/reference/workbench_scene.py "$seed" "$dir"
        "$py" tests/reference/poses_to_tf_mcap.py "$dir/poses.csv" "$dir/poses_tf.mcap"
        poses=(--poses "$dir/poses_tf.mcap" --frame head)
    else
        # shellcheck disable=SC2086 # the options are words
        "$py" tests/reference/workbench_scene.py "$seed" "$dir" $options
    fi
    [[ "$options" == *--openface* ]] && poses=(--poses "$dir/openface.csv" --camera-pose "$dir/camera.json")
    for config in defaults paper; do
        flags=()
        [ "$config" = paper ] && flags=(--paper)
        "$attn" -q run "${flags[@]}" "${poses[@]}" --scene "$dir/scene.ply" \
            --targets "$dir/targets.json" --train-seconds 60 --no-viz --no-pictures --out "$dir/$config" >/dev/null
        row="$row $(kappa "$dir/$config/track.csv" "$dir/labels.csv") |"
    done
    if [ "${REFERENCE:-0}" = 1 ] && [[ "$options" == *--openface* || "$options" == --tf ]]; then
        row="$row — |"  # the reference reads pose tables and pose topics only
    elif [ "${REFERENCE:-0}" = 1 ]; then
        row="$row $("$py" tests/reference/paper_reference.py "$dir" | sed -n 's/.*κ \(-\?[0-9.]*\).*/\1/p') |"
    fi
    echo "$row"
done
