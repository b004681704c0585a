"""Write a trial's time series to one MCAP file while the trial runs, in Foxglove's schemas.

:class:`McapTrialRecorder` implements :class:`apparatus.interface.Recorder` (plus camera
frames, :meth:`McapTrialRecorder.image`). It writes with the ``foxglove-sdk`` MCAP writer:

* Foxglove's published protobuf schemas, as shipped in ``foxglove-sdk``, for what Foxglove
  draws: ``foxglove.SceneUpdate`` (skeleton spheres and bones), ``foxglove.PointCloud`` (the
  raw joint array, lossless float64), ``foxglove.FrameTransform``, ``foxglove.Log`` (study
  events) and ``foxglove.CompressedImage``. Foxglove opens the file with its 3D, Image, Log
  and Plot panels and no setup.
* JSON schemas of this project (``hrcstudy.Scalar``, ``hrcstudy.Wrench``, defined in
  :mod:`study.timeseries`) for scalars and wrenches: Foxglove has no wrench schema, and a
  JSON ``{"t", "value"}`` message per scalar name plots as ``/scalars/<name>.value``.

Why foxglove-sdk rather than the ``mcap`` package's writer: typed messages are encoded in
Rust (this module logs a 500 Hz tick of skeleton + 10 scalars + wrench + transform in
tens of microseconds, see ``benchmarks/bench_recording.py`` and ``docs/recording.md``),
and its writer streams each chunk to the file as it fills, patching the chunk's length when
the chunk is finished. A killed process therefore leaves every finished chunk on disk,
followed by one unfinished chunk whose length field still holds a placeholder, which
:mod:`study.timeseries` recognises and skips. The ``mcap`` package's Python writer keeps the
open chunk in memory and is ~3x slower (FACTS.md: ~140k against ~455k messages/s).

Crash safety: chunks are small (:attr:`RecordingParams.chunk_size_bytes`) and the writer is
flushed (current chunk finished, bytes handed to the OS) every
:attr:`RecordingParams.flush_interval_s` of trial time, so a SIGKILL loses at most the last
chunk, i.e. at most ``flush_interval_s`` of data. Data handed to the OS survives the death of
the process, not a power cut (no fsync).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from importlib.metadata import version
from pathlib import Path
from types import TracebackType
from typing import Literal

import foxglove
import numpy as np
from foxglove.channels import (
    CompressedImageChannel,
    FrameTransformChannel,
    LogChannel,
    PointCloudChannel,
    SceneUpdateChannel,
)
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove.messages import (
    Color,
    CompressedImage,
    FrameTransform,
    LinePrimitive,
    LinePrimitiveLineType,
    Log,
    LogLevel,
    PackedElementField,
    PackedElementFieldNumericType,
    Point3,
    PointCloud,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)
from pydantic import Field

from apparatus.ergonomics.skeleton import BONES, JOINTS
from apparatus.interface import Params
from study.timeseries import (
    END_METADATA,
    EVENT_TOPIC,
    FORMAT_VERSION,
    KIND_KEY,
    N_JOINTS,
    NAME_KEY,
    RECORDING_METADATA,
    REQUIRED_TRIAL_KEYS,
    SCALAR_SCHEMA,
    TRANSFORM_TOPIC,
    TRIAL_METADATA,
    WORLD_FRAME,
    WRENCH_SCHEMA,
    RecordingError,
    image_topic,
    scalar_topic,
    skeleton_joints_topic,
    skeleton_scene_topic,
    wrench_topic,
)


class RecordingParams(Params):
    """How a trial is written to MCAP."""

    chunk_size_bytes: int = Field(
        128 * 1024,
        ge=4 * 1024,
        le=64 * 1024 * 1024,
        description="Target uncompressed chunk size [B]; a SIGKILL loses at most the chunk being filled",
    )
    flush_interval_s: float | None = Field(
        1.0,
        gt=0.0,
        description="Finish the current chunk at least this often [s of trial time]; None: only when full",
    )
    compression: Literal["zstd", "lz4", "none"] = Field("zstd", description="Chunk compression")
    scene_rate_hz: float | None = Field(
        50.0,
        gt=0.0,
        description=(
            "Highest rate of each skeleton's SceneUpdate [Hz]; None: one per skeleton() call. "
            "The raw joint array is always written at every call."
        ),
    )
    joint_radius_m: float = Field(0.03, gt=0.0, le=0.5, description="Radius of the joint spheres in the 3D scene [m]")
    bone_thickness_m: float = Field(0.015, gt=0.0, le=0.5, description="Width of the bone lines in the 3D scene [m]")


_COMPRESSION = {"zstd": MCAPCompression.Zstd, "lz4": MCAPCompression.Lz4, "none": None}

_SKELETON_COLOURS = {
    "true": Color(r=0.20, g=0.75, b=0.30, a=1.0),
    "estimated": Color(r=1.00, g=0.55, b=0.10, a=1.0),
}
_OTHER_COLOURS = (
    Color(r=0.25, g=0.55, b=1.00, a=1.0),
    Color(r=0.85, g=0.25, b=0.85, a=1.0),
    Color(r=0.60, g=0.60, b=0.60, a=1.0),
)

_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
_ORIGIN = Pose(position=Vector3(x=0.0, y=0.0, z=0.0), orientation=_IDENTITY)
_XYZ_FLOAT64 = [
    PackedElementField(name=axis, offset=8 * i, type=PackedElementFieldNumericType.Float64) for i, axis in enumerate("xyz")
]
_BONE_INDICES = [index for bone in BONES for index in bone]
_JPEG_MAGIC = b"\xff\xd8"

_SLACK_S = 1e-6
"""Tolerance of rate limits and flush times [s]: keeps a 500 Hz tick grid (t = k / 500 in
floating point) on a 50 Hz or 10 Hz grid instead of slipping a tick whenever 0.2 + 0.1
rounds above 0.3."""


def _json_number(value: float) -> bytes:
    """``value`` as a JSON number; null for NaN and infinities (JSON has no literal for them)."""
    v = float(value)
    return b"%r" % v if math.isfinite(v) else b"null"


class McapTrialRecorder:
    """A :class:`apparatus.interface.Recorder` that writes one trial attempt to an MCAP file.

    Args:
        path: the file to create; it must not exist (a re-run writes a new file, so a
            finished attempt is never overwritten).
        start_time_ns: wall-clock time at which the trial started [ns since Unix epoch];
            message log times are ``start_time_ns + t * 1e9``.
        metadata: the trial's identity, written as the ``hrcstudy.trial`` MCAP metadata
            record; must hold ``study_id``, ``participant_id``, ``condition``, ``repetition``,
            ``attempt`` and ``seed`` (more keys are kept); values are stored as strings.
        params: chunking, flushing, scene rate and drawing sizes.

    Raises:
        RecordingError: the file exists or cannot be created, or metadata lacks a key.

    Use as a context manager; leaving the block closes the file (writing the summary,
    indexes and footer) and records ``status`` "finished", or "aborted: <exception>" if the
    block raised. Not thread-safe: call it from the thread that runs the trial.
    """

    def __init__(
        self,
        path: str | Path,
        start_time_ns: int,
        metadata: Mapping[str, object],
        params: RecordingParams | None = None,
    ) -> None:
        self.path = Path(path)
        self.params = params if params is not None else RecordingParams()
        if start_time_ns < 0:
            raise RecordingError(f"start_time_ns must be >= 0 ns, got {start_time_ns}")
        missing = [key for key in REQUIRED_TRIAL_KEYS if key not in metadata]
        if missing:
            raise RecordingError(f"recording {self.path}: metadata lacks {missing} (needs {list(REQUIRED_TRIAL_KEYS)})")
        self.start_time_ns = int(start_time_ns)
        self._context = foxglove.Context()
        options = MCAPWriteOptions(
            compression=_COMPRESSION[self.params.compression],
            chunk_size=self.params.chunk_size_bytes,
            profile="",
            # Compress in the calling thread: no helper threads competing with the trial.
            compression_threads=0,
        )
        try:
            self._writer = foxglove.open_mcap(self.path, allow_overwrite=False, context=self._context, writer_options=options)
        except FileExistsError as err:
            raise RecordingError(f"recording {self.path} already exists; a new attempt needs a new file") from err
        except OSError as err:
            raise RecordingError(f"cannot create recording {self.path}: {err}") from err
        trial = {str(key): str(value) for key, value in metadata.items()}
        trial["start_time_ns"] = str(self.start_time_ns)
        self._writer.write_metadata(TRIAL_METADATA, trial)
        self._writer.write_metadata(
            RECORDING_METADATA,
            {
                "format_version": FORMAT_VERSION,
                "writer": f"hrcstudy study.recording (foxglove-sdk {version('foxglove-sdk')})",
                "joint_names": ",".join(JOINTS),
                "world_frame": WORLD_FRAME,
                "world_axes": "x forward, y left of the worker, z up [m]",
                "scene_rate_hz": "every call" if self.params.scene_rate_hz is None else repr(self.params.scene_rate_hz),
                "chunk_size_bytes": str(self.params.chunk_size_bytes),
                "flush_interval_s": "none" if self.params.flush_interval_s is None else repr(self.params.flush_interval_s),
            },
        )
        self._closed = False
        self._scene_period_s = None if self.params.scene_rate_hz is None else 1.0 / self.params.scene_rate_hz
        self._next_flush_t = self.params.flush_interval_s if self.params.flush_interval_s is not None else math.inf
        self._scalar_channels: dict[str, foxglove.Channel] = {}
        # name -> the channel's BaseChannel.log: JSON bytes go straight to the Rust writer,
        # skipping foxglove.Channel.log's per-message type checks (half a scalar's cost).
        self._scalar_logs: dict[str, Callable[[bytes, int], None]] = {}
        self._wrench_channels: dict[str, tuple[foxglove.Channel, bytes]] = {}
        self._wrench_logs: dict[str, Callable[[bytes, int], None]] = {}
        self._joint_channels: dict[str, PointCloudChannel] = {}
        self._scene_channels: dict[str, SceneUpdateChannel] = {}
        self._next_scene_t: dict[str, float] = {}
        self._colours: dict[str, Color] = {}
        self._image_channels: dict[str, CompressedImageChannel] = {}
        self._transform_channel: FrameTransformChannel | None = None
        self._event_channel: LogChannel | None = None
        self._joint_size = Vector3(x=2 * self.params.joint_radius_m, y=2 * self.params.joint_radius_m, z=2 * self.params.joint_radius_m)

    # -- time -------------------------------------------------------------------------

    def _log_time(self, t: float) -> int:
        """Log time [ns] of trial time ``t`` [s]; finishes the open chunk when a flush is due."""
        if self._closed:
            raise RecordingError(f"recording {self.path} is closed")
        if not math.isfinite(t):
            raise RecordingError(f"recording {self.path}: time must be finite, got t={t!r} s")
        log_time = self.start_time_ns + round(t * 1e9)
        if log_time < 0:
            raise RecordingError(f"recording {self.path}: t={t!r} s is before the Unix epoch")
        if t + _SLACK_S >= self._next_flush_t:
            self._writer.flush()
            self._next_flush_t = t + self.params.flush_interval_s  # type: ignore[operator]
        return log_time

    @staticmethod
    def _stamp(log_time: int) -> Timestamp:
        return Timestamp(sec=log_time // 1_000_000_000, nsec=log_time % 1_000_000_000)

    def _json_channel(self, topic: str, schema: dict, kind: str, name: str, extra: dict[str, str] | None = None) -> foxglove.Channel:
        metadata = {KIND_KEY: kind, NAME_KEY: name, **(extra or {})}
        return foxglove.Channel(topic, schema=schema, context=self._context, metadata=metadata)

    # -- Recorder protocol ------------------------------------------------------------

    def scalars(self, t: float, values: Mapping[str, float]) -> None:
        """Record named scalars at ``t`` [s]: one ``hrcstudy.Scalar`` message per name.

        Non-finite values are stored as JSON null and read back as NaN.
        """
        log_time = self._log_time(t)
        prefix = b'{"t":%r,"value":' % float(t)
        logs = self._scalar_logs
        isfinite = math.isfinite
        for name, value in values.items():
            log = logs.get(name)
            if log is None:
                channel = self._scalar_channels[name] = self._json_channel(scalar_topic(name), SCALAR_SCHEMA, "scalar", name)
                log = logs[name] = channel.base.log
            v = float(value)
            log(prefix + (b"%r}" % v if isfinite(v) else b"null}"), log_time)

    def skeleton(self, name: str, t: float, joints: np.ndarray) -> None:
        """Record skeleton ``name``'s ``(17, 3)`` world-frame joints [m] at ``t`` [s].

        The raw array goes to ``/skeleton/<name>/joints`` at every call; the 3D scene to
        ``/skeleton/<name>/scene`` at most at :attr:`RecordingParams.scene_rate_hz`. Joints
        that are not finite are stored as they are in the raw array and left out of the scene.
        """
        log_time = self._log_time(t)
        arr = np.asarray(joints, dtype=np.float64)
        if arr.shape != (N_JOINTS, 3):
            raise RecordingError(f"skeleton '{name}': expected joints of shape ({N_JOINTS}, 3), got {arr.shape}")
        stamp = self._stamp(log_time)
        channel = self._joint_channels.get(name)
        if channel is None:
            channel = self._joint_channels[name] = PointCloudChannel(
                skeleton_joints_topic(name),
                context=self._context,
                metadata={KIND_KEY: "skeleton_joints", NAME_KEY: name, "joint_names": ",".join(JOINTS), "units": "m"},
            )
            self._scene_channels[name] = SceneUpdateChannel(
                skeleton_scene_topic(name), context=self._context, metadata={KIND_KEY: "skeleton_scene", NAME_KEY: name}
            )
            self._next_scene_t[name] = -math.inf
            self._colours[name] = _SKELETON_COLOURS.get(name, _OTHER_COLOURS[len(self._colours) % len(_OTHER_COLOURS)])
        channel.log(
            PointCloud(timestamp=stamp, frame_id=WORLD_FRAME, pose=_ORIGIN, point_stride=24, fields=_XYZ_FLOAT64, data=arr.astype("<f8", copy=False).tobytes()),
            log_time=log_time,
        )
        if t + _SLACK_S >= self._next_scene_t[name]:
            self._next_scene_t[name] = -math.inf if self._scene_period_s is None else t + self._scene_period_s
            self._scene_channels[name].log(self._scene(name, stamp, arr), log_time=log_time)

    def _scene(self, name: str, stamp: Timestamp, arr: np.ndarray) -> SceneUpdate:
        colour = self._colours[name]
        points = arr.tolist()
        finite = bool(np.isfinite(arr).all())
        if finite:
            shown = points
            indices = _BONE_INDICES
        else:
            ok = np.isfinite(arr).all(axis=1)
            shown = [p for p, good in zip(points, ok) if good]
            renumber = np.cumsum(ok) - 1
            indices = [int(renumber[i]) for a, b in BONES if ok[a] and ok[b] for i in (a, b)]
        spheres = [
            SpherePrimitive(pose=Pose(position=Vector3(x=x, y=y, z=z), orientation=_IDENTITY), size=self._joint_size, color=colour)
            for x, y, z in shown
        ]
        bones = LinePrimitive(
            type=LinePrimitiveLineType.LineList,
            pose=_ORIGIN,
            thickness=self.params.bone_thickness_m,
            scale_invariant=False,
            points=[Point3(x=x, y=y, z=z) for x, y, z in shown],
            color=colour,
            indices=indices,
        )
        entity = SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id=f"skeleton/{name}", spheres=spheres, lines=[bones])
        return SceneUpdate(entities=[entity])

    def transform(self, parent: str, child: str, t: float, translation: np.ndarray, quaternion_wxyz: np.ndarray) -> None:
        """Record the pose of frame ``child`` in ``parent`` at ``t`` [s] on ``/tf``.

        Args:
            translation: (3,) [m].
            quaternion_wxyz: (4,) unit quaternion, w first (stored in Foxglove's x, y, z, w fields).
        """
        log_time = self._log_time(t)
        p = np.asarray(translation, dtype=float)
        q = np.asarray(quaternion_wxyz, dtype=float)
        if p.shape != (3,) or q.shape != (4,):
            raise RecordingError(f"transform {parent}->{child}: expected translation (3,) and quaternion (4,), got {p.shape} and {q.shape}")
        # Plain floats: indexing numpy arrays element by element costs more than the message.
        px, py, pz = p.tolist()
        qw, qx, qy, qz = q.tolist()
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if not abs(norm - 1.0) <= 1e-6:
            raise RecordingError(f"transform {parent}->{child}: quaternion norm is {norm!r}, expected 1")
        if self._transform_channel is None:
            self._transform_channel = FrameTransformChannel(TRANSFORM_TOPIC, context=self._context, metadata={KIND_KEY: "transform", NAME_KEY: ""})
        self._transform_channel.log(
            FrameTransform(
                timestamp=self._stamp(log_time),
                parent_frame_id=parent,
                child_frame_id=child,
                translation=Vector3(x=px, y=py, z=pz),
                rotation=Quaternion(x=qx, y=qy, z=qz, w=qw),
            ),
            log_time=log_time,
        )

    def wrench(self, name: str, t: float, force: np.ndarray, torque: np.ndarray) -> None:
        """Record wrench ``name`` at ``t`` [s]: force (3,) [N], torque (3,) [N m] in frame ``name``."""
        log_time = self._log_time(t)
        f = np.asarray(force, dtype=float)
        tq = np.asarray(torque, dtype=float)
        if f.shape != (3,) or tq.shape != (3,):
            raise RecordingError(f"wrench '{name}': expected force (3,) and torque (3,), got {f.shape} and {tq.shape}")
        entry = self._wrench_channels.get(name)
        if entry is None:
            channel = self._json_channel(wrench_topic(name), WRENCH_SCHEMA, "wrench", name, {"force_units": "N", "torque_units": "N m"})
            entry = self._wrench_channels[name] = (channel, json.dumps(name).encode())
            self._wrench_logs[name] = channel.base.log
        frame = entry[1]
        fx, fy, fz = (_json_number(v) for v in f.tolist())
        tx, ty, tz = (_json_number(v) for v in tq.tolist())
        self._wrench_logs[name](
            b'{"t":%r,"frame_id":%b,"force":{"x":%b,"y":%b,"z":%b},"torque":{"x":%b,"y":%b,"z":%b}}' % (float(t), frame, fx, fy, fz, tx, ty, tz),
            log_time,
        )

    def event(self, t: float, text: str) -> None:
        """Record a study event at ``t`` [s] as an INFO ``foxglove.Log`` on ``/events``."""
        log_time = self._log_time(t)
        if self._event_channel is None:
            self._event_channel = LogChannel(EVENT_TOPIC, context=self._context, metadata={KIND_KEY: "event", NAME_KEY: ""})
        self._event_channel.log(
            Log(timestamp=self._stamp(log_time), level=LogLevel.Info, message=str(text), name="hrcstudy", file="", line=0),
            log_time=log_time,
        )

    def image(self, name: str, t: float, jpeg_bytes: bytes, frame_id: str) -> None:
        """Record a JPEG frame of camera ``name`` at ``t`` [s] as ``foxglove.CompressedImage``.

        ``frame_id`` is the camera's optical frame (publish its pose with :meth:`transform`
        for the 3D panel to place it).
        """
        log_time = self._log_time(t)
        data = bytes(jpeg_bytes)
        if not data.startswith(_JPEG_MAGIC):
            raise RecordingError(f"image '{name}': data is not JPEG (starts with {data[:4]!r})")
        channel = self._image_channels.get(name)
        if channel is None:
            channel = self._image_channels[name] = CompressedImageChannel(
                image_topic(name), context=self._context, metadata={KIND_KEY: "image", NAME_KEY: name}
            )
        channel.log(CompressedImage(timestamp=self._stamp(log_time), frame_id=frame_id, data=data, format="jpeg"), log_time=log_time)

    # -- lifetime ---------------------------------------------------------------------

    def flush(self) -> None:
        """Finish the open chunk and hand everything written so far to the operating system."""
        if not self._closed:
            self._writer.flush()

    def close(self, status: str = "finished") -> None:
        """Write the ``hrcstudy.trial_end`` record with ``status``, then the summary and footer.

        Idempotent: closing a closed recorder does nothing.
        """
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.write_metadata(END_METADATA, {"status": status})
        finally:
            self._writer.close()
            channels: list = [
                *self._scalar_channels.values(),
                *(channel for channel, _ in self._wrench_channels.values()),
                *self._joint_channels.values(),
                *self._scene_channels.values(),
                *self._image_channels.values(),
            ]
            channels += [c for c in (self._transform_channel, self._event_channel) if c is not None]
            for channel in channels:
                channel.close()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._closed

    def __enter__(self) -> McapTrialRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close("finished" if exc_type is None else f"aborted: {exc_type.__name__}: {exc}")


__all__ = ["McapTrialRecorder", "RecordingError", "RecordingParams"]
