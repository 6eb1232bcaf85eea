"""Plot an attention map and the per-frame posterior with matplotlib (saved as PNG).

    cargo run --release -p attn-cli -- demo            # writes attn-demo/ (or use your own files)
    python crates/attn-py/examples/plot_attention.py attn-demo/input

Needs the attn wheel and matplotlib (`pip install matplotlib`). Writes attention_map.png and
posterior.png next to the inputs.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import attn

# %% Inputs: a head-pose log, the scene, and (optionally) named targets
folder = Path(sys.argv[1] if len(sys.argv) > 1 else "attn-demo/input")
poses_file, scene_file, targets_file = folder / "poses.mcap", folder / "scene.ply", folder / "targets.json"
points = attn.read_cloud(scene_file)
print(f"{len(points):,} scene points from {scene_file}")

# %% The whole pipeline, as `attn run` does it
result = attn.run(poses_file, scene_file, targets=targets_file if targets_file.exists() else None)
print(result, "\nmodel:", result.model)

# %% The attention map, seen from above: each point coloured by its cumulative attention
v = result.attention_map
order = np.argsort(v)  # draw the most attended points last
fig, ax = plt.subplots(figsize=(7, 6))
sc = ax.scatter(points[order, 0], points[order, 1], c=np.log10(1 + v[order]), s=1, cmap="inferno")
if result.model is not None:
    for mean, name in zip(result.model.means, result.model.names):
        ax.annotate(name, mean[:2], color="cyan", fontsize=9, ha="center")
ax.set(xlabel="x (m)", ylabel="y (m)", title="cumulative attention (log10(1 + V)), top view", aspect="equal")
fig.colorbar(sc, ax=ax)
fig.savefig(folder / "attention_map.png", dpi=120, bbox_inches="tight")

# %% The posterior per frame: one line per target, the tracked target as a band
track = result.track
t = (track["timestamp_ns"] - track["timestamp_ns"][0]) / 1e9
fig, ax = plt.subplots(figsize=(11, 4))
for name in result.names:
    ax.plot(t, track[f"p_{name}"], lw=0.8, label=name)
ax.set(xlabel="time (s)", ylabel="posterior", title="p(target | frame)", ylim=(0, 1.05))
ax.legend(loc="upper right", ncol=len(result.names), fontsize=8)
fig.savefig(folder / "posterior.png", dpi=120, bbox_inches="tight")
print(f"wrote {folder / 'attention_map.png'} and {folder / 'posterior.png'}")
