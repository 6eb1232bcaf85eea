#!/usr/bin/env bash
# attn meeting on independent meetings with a robot (tests/reference/meeting_scene.py: written
# from issue 13's description of real data, none of attn-sim's code), run as a user would:
# `attn meeting --poses poses.csv --targets targets.json`, then `attn eval --labels labels.csv`.
# Prints a Markdown table of κ / accuracy on frames with a pose for the defaults, the cone
# baseline and the paper's GMM, on seeds FIRST..LAST with the head's share taken from the torso
# and, with `--path`, from where the head was, and with `--facing-robot` for two people standing
# side by side facing the robot, and with `--exhibits` for unlisted paintings the robot talks
# about (looks at them are `none`). docs/evaluation.md, "An independent meeting",
# reports its output; a check, never used to choose a default.
#
#   cargo build --release -p attn-cli && ./scripts/check_meeting.sh [OUT_DIR] [FIRST] [LAST]   # ~3 min
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/meeting_check}
first=${2:-1}
last=${3:-10}
py=${PYTHON:-python3}
attn=target/release/attn
[ -x "$attn" ] || { echo "build attn first: cargo build --release -p attn-cli" >&2; exit 1; }

score() {
    "$attn" eval --track "$1/track.csv" --labels "$2" --json |
        "$py" -c 'import json, sys; j = json.load(sys.stdin); print("%.3f / %.3f" % (j["kappa_valid"], j["accuracy_valid"]))'
}

mkdir -p "$out"
: >"$out/rows.md"
echo "| draw | defaults | \`--method cone\` | \`--method gmm\` (the paper's) |"
echo "|---|---|---|---|"
for variant in "" "--path" "--facing-robot" "--exhibits"; do
    for seed in $(seq "$first" "$last"); do
        dir="$out/seed$seed${variant}"
        rm -rf "$dir"
        # shellcheck disable=SC2086 # the variant is a word or nothing
        "$py" tests/reference/meeting_scene.py "$seed" "$dir" $variant
        row="| $seed${variant:+ ($variant)} |"
        for method in model cone gmm; do
            "$attn" -q meeting --poses "$dir/poses.csv" --targets "$dir/targets.json" --method "$method" \
                --no-viz --no-pictures --out "$dir/$method" >/dev/null
            row="$row $(score "$dir/$method" "$dir/labels.csv") |"
        done
        echo "$row"
        echo "$row" >>"$out/rows.md"
    done
done
# the mean of each column, per variant
"$py" - "$out/rows.md" <<'PY'
import sys
from collections import defaultdict
rows = defaultdict(list)
for line in open(sys.argv[1]):
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    variant = cells[0].split("(")[1].rstrip(")") if "(" in cells[0] else ""
    rows[variant].append([[float(x) for x in c.split(" / ")] for c in cells[1:]])
for variant, table in rows.items():
    means = [[sum(r[i][k] for r in table) / len(table) for k in range(2)] for i in range(len(table[0]))]
    print(f"| mean{' (' + variant + ')' if variant else ''} | " + " | ".join(f"{k:.3f} / {a:.3f}" for k, a in means) + " |")
PY
