"""Sensitivity plots for docs/evaluation.md, from the evaluation bench's runs.csv.

    cargo run --release -p attn-cli --example evaluate -- --out target/evaluation
    python3 -m venv .venv && .venv/bin/pip install pandas matplotlib
    .venv/bin/python scripts/plot_evaluation.py target/evaluation/runs.csv docs/img

Writes sensitivity.png (κ of each held-out family draw against the condition it drew, per
configuration) and kappa_by_set.png (mean and worst decile per set and configuration).
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

runs = pd.read_csv(sys.argv[1])
out = pathlib.Path(sys.argv[2])
out.mkdir(parents=True, exist_ok=True)
report = runs[runs.phase == "report"]
configs = list(dict.fromkeys(report.config))
colours = dict(zip(configs, ["tab:blue", "tab:red", "tab:grey", "tab:green", "tab:purple"]))

family = report[report.set == "family"]
conditions = [
    ("head_share_yaw", "head's share of a gaze shift, yaw", False),
    ("head_share_pitch", "head's share of a gaze shift, pitch", False),
    ("head_pitch_bias_deg", "head above the eyes (°)", False),
    ("background_density", "background / object point density", True),
    ("smallest_target_m", "smallest target (m)", True),
    ("mean_distance_m", "mean target distance (m)", False),
]
fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), sharey=True)
for ax, (column, label, log) in zip(axes.flat, conditions):
    for c in configs:
        d = family[family.config == c]
        ax.scatter(d[column], d.kappa, s=14, alpha=0.75, color=colours[c], label=c)
    ax.set_xlabel(label)
    if log:
        ax.set_xscale("log")
    ax.grid(alpha=0.3)
    ax.set_ylim(-0.1, 1.0)
for ax in axes[:, 0]:
    ax.set_ylabel("Cohen's κ (valid poses, after 60 s)")
handles, labels = axes[0, 0].get_legend_handles_labels()
fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=3)
fig.suptitle(f"κ on {family.case.nunique()} held-out draws of the family, by condition")
fig.tight_layout(rect=(0, 0.07, 1, 1))
fig.savefig(out / "sensitivity.png", dpi=110)

sets = list(dict.fromkeys(report.set))
fig, ax = plt.subplots(figsize=(10, 4.5))
width = 0.8 / len(configs)
for i, c in enumerate(configs):
    means, worst = [], []
    for s in sets:
        k = report[(report.set == s) & (report.config == c)].kappa.sort_values()
        means.append(k.mean())
        worst.append(k.iloc[: max(1, -(-len(k) // 10))].mean() if len(k) else float("nan"))
    xs = [j + i * width for j in range(len(sets))]
    ax.bar(xs, means, width, color=colours[c], label=c)
    ax.scatter(xs, worst, color="black", marker="_", s=120, zorder=3)
ax.set_xticks([j + 0.4 - width / 2 for j in range(len(sets))], sets)
ax.set_ylabel("κ: bar mean, dash worst decile")
ax.legend(fontsize=8)
ax.grid(axis="y", alpha=0.3)
fig.tight_layout()
fig.savefig(out / "kappa_by_set.png", dpi=110)
print("wrote", out / "sensitivity.png", out / "kappa_by_set.png")
