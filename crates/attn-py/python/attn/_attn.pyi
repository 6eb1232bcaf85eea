"""Type stubs of attn's compiled core (checked by mypy.stubtest)."""

import os
from typing import Any, Iterable, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt
from typing_extensions import final

__version__: str
__all__ = [
    "__version__",
    "AttnError",
    "FormatError",
    "FitError",
    "PointCloud",
    "Pyramid",
    "Cone",
    "Cylinder",
    "Gaussian",
    "Uniform",
    "Taper",
    "AttentionMap",
    "FrameStats",
    "GaussianMixture",
    "Tracker",
    "Live",
    "LiveStream",
    "RunResult",
    "MeetingResult",
    "ScreenResult",
    "fit_gmm",
    "read_poses",
    "read_cloud",
    "run",
    "meeting",
    "screen",
    "default_options",
    "read_manifest",
    "check_batch_options",
    "batch_session",
    "batch_local",
    "write_sessions",
    "num_threads",
    "_after_fork",
]

_Path = Union[str, os.PathLike[str]]
_Points = npt.ArrayLike
_Fov = Union[Pyramid, Cone, Cylinder]
_Kernel = Union[Gaussian, Uniform, Taper]

class AttnError(Exception): ...
class FormatError(AttnError): ...
class FitError(AttnError): ...

@final
class PointCloud:
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    def __new__(cls, points: _Points) -> PointCloud: ...
    def __len__(self) -> int: ...
    @property
    def n_finite(self) -> int: ...
    @property
    def n_dropped(self) -> int: ...
    @property
    def leaf_count(self) -> int: ...
    @property
    def bounds(self) -> tuple[list[float], list[float]]: ...
    def points(self) -> npt.NDArray[np.float32]: ...

@final
class Pyramid:
    def __new__(
        cls, aperture_deg: float = 60.0, *, vertical_deg: Optional[float] = None, near: float = 0.05, far: float = 5.0
    ) -> Pyramid: ...
    @property
    def aperture_deg(self) -> float: ...
    @property
    def vertical_deg(self) -> float: ...
    @property
    def near(self) -> float: ...
    @property
    def far(self) -> float: ...

@final
class Cone:
    def __new__(cls, aperture_deg: float = 60.0, *, near: float = 0.05, far: float = 5.0) -> Cone: ...
    @property
    def aperture_deg(self) -> float: ...
    @property
    def near(self) -> float: ...
    @property
    def far(self) -> float: ...

@final
class Cylinder:
    def __new__(cls, radius: float = 0.15, *, near: float = 0.05, far: float = 5.0) -> Cylinder: ...
    @property
    def radius(self) -> float: ...
    @property
    def near(self) -> float: ...
    @property
    def far(self) -> float: ...

@final
class Gaussian:
    def __new__(cls, tau: float = 8.0) -> Gaussian: ...
    @property
    def tau(self) -> float: ...

@final
class Uniform:
    def __new__(cls) -> Uniform: ...

@final
class Taper:
    def __new__(cls) -> Taper: ...

@final
class FrameStats:
    @property
    def timestamp_ns(self) -> int: ...
    @property
    def status(self) -> str: ...
    @property
    def points_in_view(self) -> int: ...
    @property
    def attention_mass(self) -> float: ...
    @property
    def leaves_visited(self) -> int: ...
    @property
    def compute_seconds(self) -> float: ...

@final
class AttentionMap:
    def __new__(
        cls,
        cloud: PointCloud,
        fov: _Fov,
        *,
        kernel: Optional[_Kernel] = None,
        mode: str = "cumulative",
        half_life: Optional[float] = None,
        window: Optional[float] = None,
        occlusion: bool = False,
        parallel: bool = True,
    ) -> AttentionMap: ...
    def update(
        self, position: Sequence[float], quaternion_xyzw: Sequence[float], timestamp_ns: int, *, head_axes: str = "rep103"
    ) -> FrameStats: ...
    def update_many(
        self, poses: npt.ArrayLike, timestamps_ns: npt.ArrayLike, *, head_axes: str = "rep103"
    ) -> dict[str, npt.NDArray[Any]]: ...
    def values(self) -> npt.NDArray[np.float32]: ...
    def values_into(self, out: npt.NDArray[np.float32]) -> None: ...
    def reset(self) -> None: ...
    @property
    def mode(self) -> str: ...
    @property
    def frames(self) -> tuple[int, int, int]: ...
    def __len__(self) -> int: ...

@final
class GaussianMixture:
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    @staticmethod
    def from_json(text: str) -> GaussianMixture: ...
    def to_json(self) -> str: ...
    @property
    def k(self) -> int: ...
    @property
    def means(self) -> npt.NDArray[np.float64]: ...
    @property
    def covariances(self) -> npt.NDArray[np.float64]: ...
    @property
    def weights(self) -> npt.NDArray[np.float64]: ...
    @property
    def background_weight(self) -> Optional[float]: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def log_likelihood(self) -> float: ...
    @property
    def log_likelihood_history(self) -> list[float]: ...
    @property
    def bic(self) -> float: ...
    @property
    def bic_by_k(self) -> list[tuple[int, float]]: ...
    @property
    def iterations(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    def predict_proba(self, points: _Points) -> npt.NDArray[np.float64]: ...

def fit_gmm(
    cloud: PointCloud,
    weights: npt.ArrayLike,
    *,
    k: Optional[int] = None,
    k_range: tuple[int, int] = ...,
    seed: int = 0,
    n_init: int = 1,
    weight_model: str = "repeated",
    background: bool = False,
    targets: Optional[_Path] = None,
    reg_covar: Optional[float] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
) -> GaussianMixture: ...

@final
class Tracker:
    def __new__(
        cls,
        cloud: PointCloud,
        model: GaussianMixture,
        fov: _Fov,
        *,
        kernel: Optional[_Kernel] = None,
        evidence: Literal["sight", "vote", "normalized", "raw"] = "sight",
        hmm: bool = True,
        dwell: float = 0.25,
        max_evidence: float = 1.0,
        background: bool = False,
        targets: Optional[_Path] = None,
        parallel: bool = True,
    ) -> Tracker: ...
    @staticmethod
    def from_targets(
        cloud: PointCloud,
        targets: _Path,
        fov: _Fov,
        *,
        kernel: Optional[_Kernel] = None,
        hmm: bool = True,
        dwell: float = 0.25,
        max_evidence: float = 1.0,
        parallel: bool = True,
    ) -> Tracker: ...
    def update(
        self, position: Sequence[float], quaternion_xyzw: Sequence[float], timestamp_ns: int, *, head_axes: str = "rep103"
    ) -> npt.NDArray[np.float64]: ...
    def update_many(
        self, poses: npt.ArrayLike, timestamps_ns: npt.ArrayLike, *, head_axes: str = "rep103"
    ) -> dict[str, Any]: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def posterior(self) -> npt.NDArray[np.float64]: ...
    @property
    def target(self) -> Optional[str]: ...
    @property
    def confidence(self) -> float: ...
    @property
    def status(self) -> Optional[str]: ...
    def reset(self) -> None: ...

def read_poses(
    path: _Path,
    *,
    topic: Optional[str] = None,
    frame: Optional[str] = None,
    world_frame: Optional[str] = None,
    time: Literal["header", "log"] = "header",
    head_axes: Optional[Literal["rep103", "optical", "openface"]] = None,
    camera_pose: Optional[str] = None,
    min_confidence: float = 0.5,
    face_id: Optional[int] = None,
    time_offset: float = 0.0,
    axis: Literal["head", "gaze"] = "head",
    gaze: Optional[_Path] = None,
) -> dict[str, Any]: ...
def read_cloud(path: _Path, *, points_per_m2: float = 2500.0) -> npt.NDArray[np.float32]: ...

@final
class Live:
    def __new__(
        cls,
        scene: _Path,
        targets: Optional[_Path] = None,
        *,
        model: Optional[_Path] = None,
        learn: bool = False,
        head_axes: Literal["rep103", "optical", "openface"] = "optical",
        points_per_m2: float = 2500.0,
        **options: Any,
    ) -> Live: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def refits(self) -> list[tuple[int, int]]: ...
    @property
    def lag_s(self) -> float: ...
    def push(
        self, position: Sequence[float], quaternion_xyzw: Sequence[float], timestamp_ns: int
    ) -> list[dict[str, Any]]: ...
    def finish(self) -> list[dict[str, Any]]: ...
    def stream(
        self, poses: Iterable[tuple[Sequence[float], Sequence[float], int]]
    ) -> LiveStream: ...

@final
class LiveStream:
    def __iter__(self) -> LiveStream: ...
    def __next__(self) -> dict[str, Any]: ...

@final
class RunResult:
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    @staticmethod
    def _from_json(text: str) -> RunResult: ...
    @property
    def track(self) -> dict[str, Any]: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def model(self) -> Optional[GaussianMixture]: ...
    @property
    def attention_map(self) -> npt.NDArray[np.float32]: ...
    @property
    def training_map(self) -> npt.NDArray[np.float32]: ...
    @property
    def targets(self) -> list[dict[str, Any]]: ...
    @property
    def visits(self) -> list[dict[str, Any]]: ...
    @property
    def frames(self) -> tuple[int, int, int, int]: ...
    @property
    def face_id(self) -> Optional[int]: ...
    @property
    def written(self) -> list[str]: ...
    @property
    def lost_data(self) -> bool: ...

@final
class MeetingResult:
    @property
    def track(self) -> dict[str, Any]: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def people(self) -> list[str]: ...
    @property
    def summary(self) -> Any: ...
    @property
    def looking_at(self) -> dict[str, dict[str, float]]: ...
    @property
    def mutual_gaze(self) -> list[dict[str, Any]]: ...
    @property
    def written(self) -> list[str]: ...
    @property
    def lost_data(self) -> bool: ...

def meeting(
    poses: _Path,
    *,
    targets: Optional[_Path] = None,
    out: Optional[_Path] = None,
    viz: bool = True,
    pictures: bool = True,
    topics: Optional[list[str]] = None,
    person: Optional[dict[str, str]] = None,
    frames: Optional[list[str]] = None,
    world_frame: Optional[str] = None,
    time: Literal["header", "log"] = "header",
    head_axes: Optional[Literal["rep103", "optical", "openface"]] = None,
    camera_pose: Optional[str] = None,
    min_confidence: float = 0.5,
    time_offset: float = 0.0,
    method: Literal["model", "gmm", "cone"] = "model",
    tilt: bool = True,
    hmm: bool = True,
    dwell: float = 0.5,
    cone_deg: float = 15.0,
    period: Optional[float] = None,
    settle_speed_deg_s: float = 0.0,
    smooth: bool = True,
) -> MeetingResult: ...

@final
class ScreenResult:
    @property
    def gaze(self) -> dict[str, Any]: ...
    @property
    def calibration(self) -> Any: ...
    @property
    def summary(self) -> Any: ...
    @property
    def written(self) -> list[str]: ...
    @property
    def lost_data(self) -> bool: ...

def screen(
    gaze: _Path,
    calibration: _Path,
    screen: tuple[int, int],
    *,
    screen_mm: Optional[tuple[float, float]] = None,
    out: Optional[_Path] = None,
    model: Literal["affine", "quadratic"] = "affine",
    settle: float = 0.3,
    kalman: bool = True,
    accel_px_s2: float = 8000.0,
    measurement_px: float = 60.0,
    min_confidence: float = 0.5,
    face: Optional[int] = None,
    window: float = 1.0,
    every: float = 10.0,
    min_sd_px: float = 20.0,
    heat_width: int = 960,
    background: Optional[_Path] = None,
    background_fps: Optional[float] = None,
) -> ScreenResult: ...

def run(
    poses: _Path,
    scene: _Path,
    *,
    targets: Optional[_Path] = None,
    model: Optional[_Path] = None,
    no_gmm: bool = False,
    out: Optional[_Path] = None,
    format: Literal["csv", "jsonl"] = "csv",
    viz: bool = True,
    pictures: bool = True,
    topic: Optional[str] = None,
    frame: Optional[str] = None,
    world_frame: Optional[str] = None,
    time: Literal["header", "log"] = "header",
    head_axes: Optional[Literal["rep103", "optical", "openface"]] = None,
    camera_pose: Optional[str] = None,
    min_confidence: float = 0.5,
    face_id: Optional[int] = None,
    time_offset: float = 0.0,
    axis: Literal["head", "gaze"] = "head",
    gaze: Optional[_Path] = None,
    points_per_m2: float = 2500.0,
    envelope: Literal["pyramid", "cone", "cylinder"] = "pyramid",
    aperture_deg: float = 60.0,
    aperture_v_deg: Optional[float] = None,
    radius: float = 0.15,
    kernel: Literal["gaussian", "uniform", "taper"] = "gaussian",
    tau: Optional[float] = None,
    near: float = 0.05,
    far: float = 5.0,
    occlusion: bool = False,
    occlusion_resolution: int = 128,
    k: Optional[int] = None,
    k_range: tuple[int, int] = (2, 12),
    weight_model: Literal["repeated", "grouped"] = "repeated",
    seed: int = 0,
    n_init: int = 1,
    background: bool = False,
    fit_points: int = 20000,
    seed_at_targets: bool = True,
    evidence: Literal["raw", "normalized", "vote", "sight"] = "sight",
    hmm: bool = True,
    dwell: float = 0.25,
    max_evidence: float = 1.0,
    gaze_sd_deg: float = 6.0,
    none_sd: float = 2.0,
    calibrate_head_eye: bool = True,
    map_sight: Literal["head", "eyes"] = "eyes",
    background_state: bool = False,
    eye_lead: float = 0.1,
    settle_speed_deg_s: float = 60.0,
    train_seconds: float = 60.0,
    refit_every: float = 30.0,
    paper: bool = False,
) -> RunResult: ...
def default_options() -> dict[str, Any]: ...
def read_manifest(path: _Path) -> list[dict[str, Any]]: ...
def check_batch_options(options: Sequence[str]) -> None: ...
def batch_session(
    session: dict[str, Any],
    out: _Path,
    options: Sequence[str] = ...,
    skip_seconds: Optional[float] = None,
    force: bool = False,
) -> list[dict[str, Any]]: ...
def batch_local(
    manifest: _Path,
    out: _Path,
    options: Sequence[str] = ...,
    jobs: Optional[int] = None,
    skip_seconds: Optional[float] = None,
    force: bool = False,
) -> list[dict[str, Any]]: ...
def write_sessions(path: _Path, rows: list[dict[str, Any]]) -> None: ...
def num_threads() -> int: ...
def _after_fork() -> None: ...
