"""Episode recording format: one episode = one compressed ``.npz`` file.

The same format is written by the simulator's evaluation and by the robot's trial logger, so
one set of metric functions reads both. The layout is specified in ``docs/recording.md``;
:data:`FORMAT_VERSION` changes whenever a key or shape changes meaning.

Per-step arrays (``T`` steps, ``P`` pedestrians, ``P`` may be 0):

========================  ============  =====================================================
key                       shape, dtype  meaning
========================  ============  =====================================================
t                         (T,) f64      time since the episode began [s]
pose                      (T, 3) f64    robot pose (x [m], y [m], yaw [rad]) in the map frame
velocity                  (T, 2) f64    measured (v [m/s], w [rad/s])
action                    (T, 2) f64    commanded (v, w) that was executed
expert_action             (T, 2) f64    expert's (v, w) for the same state, NaN where unknown
mode                      (T,) int8     0 policy, 1 safe policy, 2 back-off (see :class:`Mode`)
min_obstacle_distance     (T,) f64      footprint distance to the nearest obstacle [m]
reward                    (T,) f64      reward of the step, NaN where none (on the robot)
r_collision               (T,) f64      collision term of the reward, NaN where unknown
contact_wall              (T,) bool     footprint touches a wall or furniture
contact_person            (T,) bool     footprint touches a person
pedestrians               (T, P, 4) f32 rows (x, y, vx, vy), NaN-padded where fewer than P
goal                      (2,) f64      final goal (x, y) [m]
meta                      () str        JSON object, see :class:`EpisodeMeta`
========================  ============  =====================================================
"""

from __future__ import annotations

import dataclasses
import enum
import io
import json
import math
import numbers
import os
import struct
import zipfile
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from nav_core.errors import NavCoreError
from nav_core.files import atomic_write

__all__ = [
    "FORMAT_VERSION",
    "Episode",
    "EpisodeMeta",
    "EpisodeRecorder",
    "Mode",
    "RecordingError",
    "load_episode",
    "save_episode",
]

FORMAT_VERSION = 1
"""Version of the on-disk layout written by this module (``meta["format_version"]``)."""

Source = Literal["sim", "robot"]


class RecordingError(NavCoreError, ValueError):
    """An episode file or a recorded step is malformed (the message names the key)."""


class Mode(enum.IntEnum):
    """Which controller produced the executed action (stored as ``int8``)."""

    POLICY = 0
    SAFE = 1
    BACKOFF = 2


_PER_STEP_VECTOR_KEYS: dict[str, int] = {"pose": 3, "velocity": 2, "action": 2, "expert_action": 2}
_PER_STEP_SCALAR_KEYS = ("t", "min_obstacle_distance", "reward", "r_collision")
_PER_STEP_BOOL_KEYS = ("contact_wall", "contact_person")
# Keys whose values must be finite, and those that may also be NaN ("unknown") but never +-inf.
_FINITE_KEYS = ("t", "pose", "velocity", "action", "goal")
_FINITE_OR_NAN_KEYS = ("expert_action", "reward", "r_collision", "pedestrians")
_ALL_KEYS = (
    "t",
    "pose",
    "velocity",
    "action",
    "expert_action",
    "mode",
    "min_obstacle_distance",
    "reward",
    "r_collision",
    "contact_wall",
    "contact_person",
    "pedestrians",
    "goal",
    "meta",
)


@dataclass
class EpisodeMeta:
    """Episode-level facts stored as JSON next to the arrays."""

    source: Source
    """Where the episode was recorded: ``"sim"`` or ``"robot"``."""
    map_name: str = ""
    """Name of the map (``"hospital"`` or a yaml file's stem)."""
    policy_name: str = ""
    """Which policy drove (``"dwa"``, a checkpoint name, ...)."""
    seed: int | None = None
    """World seed in simulation, ``None`` on the robot."""
    terminated: bool = False
    """The episode ended in a terminal state (goal reached or collision)."""
    truncated: bool = False
    """The episode was cut off (step cap, time limit, aborted trial)."""
    success: bool = False
    """The robot reached the final goal."""
    dt: float = 0.1
    """Nominal control period [s]."""
    robot_radius: float = 0.25
    """Footprint radius [m]."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Free-form JSON-serialisable details (trial scores, route name, ...)."""
    format_version: int = FORMAT_VERSION
    """Layout version; :func:`load_episode` refuses other versions."""

    def __post_init__(self) -> None:
        """Checks every field's type and range (:class:`RecordingError` naming the field), so a
        file with ``"success": "yes"`` or ``"dt": -1`` is refused, not loaded as it is."""
        if _is_int(self.format_version) and int(self.format_version) == FORMAT_VERSION:
            self.format_version = int(self.format_version)
        else:
            raise RecordingError(_version_message(self.format_version))
        if self.source not in ("sim", "robot"):
            raise RecordingError(
                f"episode meta 'source' must be 'sim' or 'robot', got {self.source!r}"
            )
        for name in ("map_name", "policy_name"):
            if not isinstance(getattr(self, name), str):
                raise RecordingError(
                    f"episode meta {name!r} must be a string, got {getattr(self, name)!r:.60}"
                )
        if self.seed is not None:
            # World seeds are u64 in the engine.
            if not (_is_int(self.seed) and 0 <= int(self.seed) < 2**64):
                raise RecordingError(
                    f"episode meta 'seed' must be null or an integer in [0, 2**64), got "
                    f"{self.seed!r:.60}"
                )
            self.seed = int(self.seed)
        for name in ("terminated", "truncated", "success"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise RecordingError(
                    f"episode meta {name!r} must be true or false, got {value!r:.60}"
                )
            setattr(self, name, bool(value))
        for name, unit in (("dt", "s"), ("robot_radius", "m")):
            value = getattr(self, name)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
                raise RecordingError(
                    f"episode meta {name!r} must be a number [{unit}], got {value!r:.60}"
                )
            try:
                number = float(value)
            except OverflowError:  # an integer beyond float range
                number = math.inf
            if not (math.isfinite(number) and number > 0):
                raise RecordingError(
                    f"episode meta {name!r} must be finite and > 0 [{unit}], got {value!r}"
                )
            setattr(self, name, number)
        if not isinstance(self.extra, dict):
            raise RecordingError(
                f"episode meta 'extra' must be a JSON object (dict), got "
                f"{type(self.extra).__name__}"
            )

    def to_json(self) -> str:
        """Serialise to a JSON object string (:class:`RecordingError` if not serialisable)."""
        try:
            return json.dumps(dataclasses.asdict(self), sort_keys=True, allow_nan=True)
        except (TypeError, ValueError) as exc:
            raise RecordingError(
                f"episode meta is not JSON-serialisable ({exc}); keep 'extra' to str, numbers, "
                "bools, lists and dicts"
            ) from exc

    @classmethod
    def from_json(cls, text: str) -> EpisodeMeta:
        """Parse and check the ``meta`` string of an episode file: every field present, of its
        type and in its range (:class:`RecordingError` naming the field)."""
        try:
            raw = json.loads(text)
        except (ValueError, RecursionError) as exc:  # JSONDecodeError, over-long integers
            raise RecordingError(f"episode 'meta' is not valid JSON: {exc}") from exc
        if not isinstance(raw, dict):
            raise RecordingError(f"episode 'meta' must be a JSON object, got {type(raw).__name__}")
        version = raw.get("format_version")
        if not (_is_int(version) and version == FORMAT_VERSION):
            raise RecordingError(_version_message(version))
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(raw) - known)
        if unknown:
            raise RecordingError(
                f"episode 'meta' has unknown keys {unknown}; known: {sorted(known)}"
            )
        # A writer always stores every field: a missing one is damage, not its default.
        missing = sorted(known - set(raw))
        if missing:
            raise RecordingError(f"episode 'meta' lacks keys {missing}")
        return cls(**raw)


@dataclass
class Episode:
    """One recorded episode; constructing it validates every shape (see module docstring)."""

    t: npt.NDArray[np.float64]
    pose: npt.NDArray[np.float64]
    velocity: npt.NDArray[np.float64]
    action: npt.NDArray[np.float64]
    expert_action: npt.NDArray[np.float64]
    mode: npt.NDArray[np.int8]
    min_obstacle_distance: npt.NDArray[np.float64]
    reward: npt.NDArray[np.float64]
    r_collision: npt.NDArray[np.float64]
    contact_wall: npt.NDArray[np.bool_]
    contact_person: npt.NDArray[np.bool_]
    pedestrians: npt.NDArray[np.float32]
    goal: npt.NDArray[np.float64]
    meta: EpisodeMeta

    def __post_init__(self) -> None:
        self.t = _as_array("t", self.t, np.float64)
        if self.t.ndim != 1:
            raise RecordingError(f"episode 't' must have shape (T,), got {self.t.shape}")
        n = self.t.shape[0]
        for key, width in _PER_STEP_VECTOR_KEYS.items():
            arr = _as_array(key, getattr(self, key), np.float64)
            _check_shape(key, arr, (n, width))
            setattr(self, key, arr)
        for key in _PER_STEP_SCALAR_KEYS[1:]:
            arr = _as_array(key, getattr(self, key), np.float64)
            _check_shape(key, arr, (n,))
            setattr(self, key, arr)
        for key in _PER_STEP_BOOL_KEYS:
            arr = _as_array(key, getattr(self, key), np.bool_)
            _check_shape(key, arr, (n,))
            setattr(self, key, arr)
        # The values are checked before the cast to int8, which would wrap 256 round to 0.
        mode = _as_array("mode", self.mode, np.int64)
        _check_shape("mode", mode, (n,))
        valid = {int(m) for m in Mode}
        bad = sorted({int(m) for m in np.unique(mode)} - valid)
        if bad:
            raise RecordingError(f"episode 'mode' holds {bad}; valid values are {sorted(valid)}")
        self.mode = mode.astype(np.int8)
        peds = _as_array("pedestrians", self.pedestrians, np.float32)
        if peds.ndim != 3 or peds.shape[0] != n or peds.shape[2] != 4:
            raise RecordingError(
                f"episode 'pedestrians' must have shape (T={n}, P, 4), got {peds.shape}"
            )
        self.pedestrians = peds
        goal = _as_array("goal", self.goal, np.float64)
        _check_shape("goal", goal, (2,))
        self.goal = goal
        for key in _FINITE_KEYS:
            _check_finite(key, getattr(self, key), allow_nan=False)
        for key in _FINITE_OR_NAN_KEYS:
            _check_finite(key, getattr(self, key), allow_nan=True)
        if n > 1 and not np.all(np.diff(self.t) >= 0.0):
            raise RecordingError("episode 't' must be non-decreasing")
        if not isinstance(self.meta, EpisodeMeta):
            raise RecordingError(f"episode 'meta' must be an EpisodeMeta, got {type(self.meta)}")

    @property
    def n_steps(self) -> int:
        """Number of recorded steps ``T``."""
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first to the last step [s] (0 for fewer than two steps)."""
        return float(self.t[-1] - self.t[0]) if self.n_steps > 1 else 0.0

    def path_length(self) -> float:
        """Length of the driven path [m] (sum of distances between consecutive poses)."""
        if self.n_steps < 2:
            return 0.0
        return float(np.sum(np.hypot(*np.diff(self.pose[:, :2], axis=0).T)))


def _is_int(value: object) -> bool:
    """An integer, not a bool (``True == 1`` would pass for a version or a seed)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _version_message(version: object) -> str:
    return (
        f"episode format_version is {version!r:.60}; this nav_core reads version "
        f"{FORMAT_VERSION} only (re-record, or use the nav_core release that wrote it)"
    )


def _as_array(key: str, value: Any, dtype: type[np.generic]) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"episode {key!r} is not array-like: {exc}") from exc
    if dtype is np.bool_ and arr.dtype != np.bool_:
        if arr.size and not np.isin(arr, (0, 1)).all():
            raise RecordingError(f"episode {key!r} must be boolean, got values other than 0/1")
    elif dtype is np.int64 and arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise RecordingError(f"episode {key!r} must be integer, got dtype {arr.dtype}")
    elif (
        dtype in (np.float32, np.float64)
        and arr.size
        and not (
            np.issubdtype(arr.dtype, np.floating)
            or np.issubdtype(arr.dtype, np.integer)
            or arr.dtype == np.bool_
        )
    ):
        raise RecordingError(f"episode {key!r} must be numeric, got dtype {arr.dtype}")
    with np.errstate(over="ignore"):  # beyond float32: inf, which the finiteness checks refuse
        return np.ascontiguousarray(arr, dtype=dtype)


def _check_finite(key: str, arr: np.ndarray, *, allow_nan: bool) -> None:
    bad = ~np.isfinite(arr)
    if allow_nan:
        bad &= ~np.isnan(arr)
    if bad.any():
        at = tuple(int(i) for i in np.argwhere(bad)[0])
        what = "finite or NaN (unknown)" if allow_nan else "finite"
        raise RecordingError(
            f"episode {key!r} must be {what}, got {arr[at]} at index {at if len(at) > 1 else at[0]}"
        )


def _check_shape(key: str, arr: np.ndarray, shape: tuple[int, ...]) -> None:
    if arr.shape != shape:
        raise RecordingError(f"episode {key!r} must have shape {shape}, got {arr.shape}")


def save_episode(episode: Episode, path: str | os.PathLike[str]) -> Path:
    """Write ``episode`` to ``path`` (``.npz``, compressed) atomically; return the path.

    The file is written to a temporary file in the same directory, flushed to disk and then
    renamed over ``path``, so a reader never sees a half-written episode and a crash never
    destroys an earlier file of the same name.
    """
    target = Path(path)
    if target.suffix != ".npz":
        raise RecordingError(f"episode files end in '.npz', got {str(target)!r}")
    arrays: dict[str, Any] = {key: getattr(episode, key) for key in _ALL_KEYS if key != "meta"}
    arrays["meta"] = np.array(episode.meta.to_json())
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write(target, buf.getvalue(), parents=True)


def load_episode(path: str | os.PathLike[str]) -> Episode:
    """Read and validate one episode file written by :func:`save_episode`.

    Raises :class:`RecordingError` naming the file and the key for anything malformed: not an
    intact ``.npz`` archive (truncated, a flipped bit: every array's CRC-32 is checked, a
    ``.npy`` file), a missing key, a wrong shape, dtype or value (non-finite poses, an unknown
    mode), a meta field of the wrong type or range, or another format version;
    ``FileNotFoundError`` if ``path`` does not exist.
    """
    source = Path(path)
    arrays = _read_archive(source)
    meta_arr = arrays.pop("meta")
    if meta_arr.shape != () or meta_arr.dtype.kind != "U":
        raise RecordingError(
            f"{source}: episode 'meta' must be a 0-d string array, got {meta_arr.dtype} "
            f"{meta_arr.shape}"
        )
    try:
        return Episode(meta=EpisodeMeta.from_json(str(meta_arr)), **arrays)
    except RecordingError as exc:
        raise RecordingError(f"{source}: {exc}") from exc


_NPY_MAGIC = b"\x93NUMPY"
# What zipfile and zlib raise on a damaged archive (a flipped flag bit may even claim an
# unsupported compression method or encryption).
_ZIP_ERRORS = (
    OSError,
    EOFError,
    ValueError,
    zipfile.BadZipFile,
    zlib.error,
    struct.error,
    NotImplementedError,
    RuntimeError,
)


def _read_archive(source: Path) -> dict[str, np.ndarray]:
    """The arrays of an episode file by key; :class:`RecordingError` naming the file (and the
    key) for anything but an intact ``.npz`` archive of plain arrays."""
    try:
        with open(source, "rb") as fh:
            head = fh.read(len(_NPY_MAGIC))
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise RecordingError(f"{source}: not a readable .npz episode file ({exc})") from exc
    if head == _NPY_MAGIC:
        raise RecordingError(
            f"{source}: not a readable .npz episode file (a single .npy array, not an archive)"
        )
    try:
        archive = zipfile.ZipFile(source)
    except _ZIP_ERRORS as exc:
        raise RecordingError(f"{source}: not a readable .npz episode file ({exc})") from exc
    with archive:
        names = set(archive.namelist())
        missing = [key for key in _ALL_KEYS if f"{key}.npy" not in names]
        if missing:
            raise RecordingError(
                f"{source}: episode file lacks keys {missing} (expected {list(_ALL_KEYS)})"
            )
        return {key: _read_member(source, archive, key) for key in _ALL_KEYS}


def _read_member(source: Path, archive: zipfile.ZipFile, key: str) -> np.ndarray:
    try:
        raw = archive.read(f"{key}.npy")  # checks the member's CRC-32: a flipped bit is caught
    except _ZIP_ERRORS as exc:
        raise RecordingError(f"{source}: episode {key!r} is damaged ({exc})") from exc
    buf = io.BytesIO(raw)
    try:
        version = np.lib.format.read_magic(buf)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(buf)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(buf)
        else:
            raise ValueError(f"npy format version {version}, expected 1.0 or 2.0")
        if dtype.hasobject:
            raise ValueError("it holds Python objects, which are never unpickled")
        # The header's shape against the bytes there are: no allocation for a damaged shape.
        data_bytes = len(raw) - buf.tell()
        if math.prod(shape) * dtype.itemsize != data_bytes:
            raise ValueError(f"{data_bytes} data bytes for shape {shape} of {dtype}")
        buf.seek(0)
        return np.lib.format.read_array(buf, allow_pickle=False)
    except (ValueError, EOFError, SyntaxError, TypeError, OverflowError, MemoryError) as exc:
        raise RecordingError(f"{source}: episode {key!r} is not a readable array ({exc})") from exc


class EpisodeRecorder:
    """Collects one episode step by step, then writes it with :meth:`save`.

    Example::

        rec = EpisodeRecorder(goal=(3.0, 4.0), source="sim", map_name="hospital", seed=0)
        for each step:
            rec.append(t=..., pose=..., velocity=..., action=..., mode=Mode.POLICY, ...)
        rec.save("runs/ep_000.npz", terminated=True, success=True)
    """

    def __init__(
        self,
        goal: Sequence[float] | np.ndarray,
        *,
        source: Source,
        map_name: str = "",
        policy_name: str = "",
        seed: int | None = None,
        dt: float = 0.1,
        robot_radius: float = 0.25,
        extra: Mapping[str, Any] | None = None,
    ) -> None:
        if source not in ("sim", "robot"):
            raise RecordingError(f"source must be 'sim' or 'robot', got {source!r}")
        goal_arr = np.asarray(goal, dtype=np.float64)
        if goal_arr.shape != (2,):
            raise RecordingError(f"goal must be (x, y), got shape {goal_arr.shape}")
        _check_finite("goal", goal_arr, allow_nan=False)
        self.goal = goal_arr
        self.meta = EpisodeMeta(  # checks every field (dt > 0, ...)
            source=source,
            map_name=map_name,
            policy_name=policy_name,
            seed=seed,
            dt=dt,
            robot_radius=robot_radius,
            extra=dict(extra or {}),
        )
        self._rows: dict[str, list[Any]] = {key: [] for key in _ALL_KEYS if key not in ("goal",)}
        self._rows.pop("meta")

    def __len__(self) -> int:
        return len(self._rows["t"])

    def append(
        self,
        *,
        t: float,
        pose: Sequence[float] | np.ndarray,
        velocity: Sequence[float] | np.ndarray,
        action: Sequence[float] | np.ndarray,
        expert_action: Sequence[float] | np.ndarray | None = None,
        mode: int | Mode = Mode.POLICY,
        min_obstacle_distance: float = float("nan"),
        reward: float = float("nan"),
        r_collision: float = float("nan"),
        contact_wall: bool = False,
        contact_person: bool = False,
        pedestrians: np.ndarray | None = None,
    ) -> None:
        """Add one step (validated before anything is stored).

        ``expert_action=None`` stores NaN; ``pedestrians`` is ``(P, 4)`` or None for none.
        """
        vectors: dict[str, np.ndarray] = {}
        for key, value in (("pose", pose), ("velocity", velocity), ("action", action)):
            arr = np.asarray(value, dtype=np.float64)
            if arr.shape != (_PER_STEP_VECTOR_KEYS[key],):
                raise RecordingError(
                    f"{key} must have shape ({_PER_STEP_VECTOR_KEYS[key]},), got {arr.shape}"
                )
            vectors[key] = arr
        expert = (
            np.full(2, np.nan) if expert_action is None else np.asarray(expert_action, np.float64)
        )
        if expert.shape != (2,):
            raise RecordingError(f"expert_action must have shape (2,), got {expert.shape}")
        if int(mode) not in {int(m) for m in Mode}:
            raise RecordingError(f"mode must be one of {[m.name for m in Mode]}, got {mode!r}")
        peds = (
            np.zeros((0, 4), np.float32)
            if pedestrians is None
            else np.asarray(pedestrians, dtype=np.float32)
        )
        if peds.ndim != 2 or peds.shape[1] != 4:
            raise RecordingError(f"pedestrians must have shape (P, 4), got {peds.shape}")
        # What load_episode would refuse is refused here, before the episode is lost at save.
        one = {
            k: np.atleast_1d(np.float64(v))
            for k, v in (("reward", reward), ("r_collision", r_collision), ("t", t))
        }
        for key, arr in {**vectors, "t": one["t"]}.items():
            _check_finite(key, arr, allow_nan=False)
        unknowable: dict[str, np.ndarray] = {
            "expert_action": expert,
            "pedestrians": peds,
            "reward": one["reward"],
            "r_collision": one["r_collision"],
        }
        for key, arr in unknowable.items():
            _check_finite(key, arr, allow_nan=True)
        if self._rows["t"] and float(t) < self._rows["t"][-1]:
            raise RecordingError(
                f"t must be non-decreasing, got {float(t)} after {self._rows['t'][-1]}"
            )
        for key, arr in vectors.items():
            self._rows[key].append(arr)
        self._rows["expert_action"].append(expert)
        self._rows["t"].append(float(t))
        self._rows["mode"].append(int(mode))
        self._rows["min_obstacle_distance"].append(float(min_obstacle_distance))
        self._rows["reward"].append(float(reward))
        self._rows["r_collision"].append(float(r_collision))
        self._rows["contact_wall"].append(bool(contact_wall))
        self._rows["contact_person"].append(bool(contact_person))
        self._rows["pedestrians"].append(peds)

    def to_episode(
        self,
        *,
        terminated: bool = False,
        truncated: bool = False,
        success: bool = False,
        extra: Mapping[str, Any] | None = None,
    ) -> Episode:
        """Build the :class:`Episode` of everything appended so far."""
        n = len(self)
        peds_rows: list[np.ndarray] = self._rows["pedestrians"]
        p_max = max((p.shape[0] for p in peds_rows), default=0)
        peds = np.full((n, p_max, 4), np.nan, dtype=np.float32)
        for i, p in enumerate(peds_rows):
            peds[i, : p.shape[0]] = p
        meta = dataclasses.replace(
            self.meta,
            terminated=bool(terminated),
            truncated=bool(truncated),
            success=bool(success),
            extra={**self.meta.extra, **(extra or {})},
        )
        return Episode(
            t=np.asarray(self._rows["t"], np.float64),
            pose=np.asarray(self._rows["pose"], np.float64).reshape(n, 3),
            velocity=np.asarray(self._rows["velocity"], np.float64).reshape(n, 2),
            action=np.asarray(self._rows["action"], np.float64).reshape(n, 2),
            expert_action=np.asarray(self._rows["expert_action"], np.float64).reshape(n, 2),
            mode=np.asarray(self._rows["mode"], np.int8),
            min_obstacle_distance=np.asarray(self._rows["min_obstacle_distance"], np.float64),
            reward=np.asarray(self._rows["reward"], np.float64),
            r_collision=np.asarray(self._rows["r_collision"], np.float64),
            contact_wall=np.asarray(self._rows["contact_wall"], np.bool_),
            contact_person=np.asarray(self._rows["contact_person"], np.bool_),
            pedestrians=peds,
            goal=self.goal.copy(),
            meta=meta,
        )

    def save(
        self,
        path: str | os.PathLike[str],
        *,
        terminated: bool = False,
        truncated: bool = False,
        success: bool = False,
        extra: Mapping[str, Any] | None = None,
    ) -> Path:
        """Write the episode atomically to ``path`` (see :func:`save_episode`)."""
        episode = self.to_episode(
            terminated=terminated, truncated=truncated, success=success, extra=extra
        )
        return save_episode(episode, path)
