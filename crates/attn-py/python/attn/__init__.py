"""attn: where a person's visual attention goes.

From a stream of head poses and a point cloud of the scene, attn computes which points are in
the person's field of view and how much attention each receives (an attention map), finds the
targets of attention (a weighted Gaussian mixture) and tracks, frame by frame, which target the
person attends to. The engine is attn's Rust core; numpy arrays go in and out.

>>> import attn, numpy as np
>>> cloud = attn.PointCloud(np.random.default_rng(0).uniform(-1, 1, (1000, 3)) + [2, 0, 1])
>>> amap = attn.AttentionMap(cloud, attn.Pyramid(aperture_deg=60))
>>> amap.update([0, 0, 1], [0, 0, 0, 1], 0).status
'ok'
"""

import os as _os

from ._attn import (
    AttentionMap,
    AttnError,
    Cone,
    Cylinder,
    FitError,
    FormatError,
    FrameStats,
    Gaussian,
    GaussianMixture,
    Live,
    LiveStream,
    MeetingResult,
    PointCloud,
    Pyramid,
    RunResult,
    ScreenResult,
    Taper,
    Tracker,
    Uniform,
    __version__,
    _after_fork,
    default_options,
    fit_gmm,
    meeting,
    num_threads,
    read_cloud,
    read_poses,
    run,
    screen,
)

from ._batch import batch

# rayon's threads do not survive fork(); a child process builds its own pool.
if hasattr(_os, "register_at_fork"):
    _os.register_at_fork(after_in_child=_after_fork)

__all__ = [
    "AttentionMap",
    "AttnError",
    "Cone",
    "Cylinder",
    "FitError",
    "FormatError",
    "FrameStats",
    "Gaussian",
    "GaussianMixture",
    "Live",
    "LiveStream",
    "MeetingResult",
    "PointCloud",
    "Pyramid",
    "RunResult",
    "ScreenResult",
    "Taper",
    "Tracker",
    "Uniform",
    "__version__",
    "batch",
    "fit_gmm",
    "meeting",
    "num_threads",
    "read_cloud",
    "read_poses",
    "run",
    "screen",
    "default_options",
]
