"""Read a trial's MCAP recording (written by :mod:`study.recording`) into arrays and tables.

This module is also the single definition of the file's layout (topics, schemas, metadata
records), which the writer imports, so reader and writer cannot drift apart. It imports
nothing from ``apparatus``: the analysis reads recordings through it.

File layout (one file per trial attempt)
----------------------------------------
=============================  ===========================  ==================================
topic                          schema (encoding)            content
=============================  ===========================  ==================================
``/skeleton/<name>/joints``    ``foxglove.PointCloud``      the raw ``(17, 3)`` joints [m]:
                               (protobuf)                   17 points, float64 x, y, z,
                                                            stride 24 B, Human3.6M order
``/skeleton/<name>/scene``     ``foxglove.SceneUpdate``     spheres at the joints and a
                               (protobuf)                   line list of the bones (3D panel)
``/tf``                        ``foxglove.FrameTransform``  pose of a child frame in its
                               (protobuf)                   parent (robot links, end effector)
``/wrench/<name>``             ``hrcstudy.Wrench`` (JSON)   force [N] and torque [N m]
``/scalars/<name>``            ``hrcstudy.Scalar`` (JSON)   ``{"t": s, "value": float|null}``
``/events``                    ``foxglove.Log`` (protobuf)  study events (INFO level)
``/camera/<name>/image``       ``foxglove.CompressedImage`` JPEG camera frames
=============================  ===========================  ==================================

Every channel carries MCAP channel metadata ``hrcstudy.kind`` and ``hrcstudy.name`` so the
reader never parses topic strings. Message log times are ``start_time_ns + t * 1e9`` (Unix
epoch, ns) where ``t`` is seconds since the trial started and ``start_time_ns`` is stored in
the ``hrcstudy.trial`` metadata record; readers return ``t`` in seconds.

Truncated files
---------------
A writer killed mid-trial leaves no summary or footer, and its last chunk is unfinished.
Every reader here walks the file front to back with ``mcap``'s :class:`StreamReader`
(non-seeking iteration), keeps each chunk only if it decodes whole and passes its CRC, and
stops at the first record that does not: everything in finished chunks is returned, and
:attr:`RecordingSummary.complete` (or ``DataFrame.attrs["complete"]``) says whether the file
was closed properly.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
import pandas as pd
import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_protobuf.decoder import DecoderFactory

FORMAT_VERSION = "1"
"""Version of this layout, stored in the ``hrcstudy.recording`` metadata record."""

WORLD_FRAME = "world"
"""Frame id of the world frame (z up, x forward, y the worker's left) in every message."""

N_JOINTS = 17
"""Joints per skeleton (Human3.6M order; names are stored in the file's metadata)."""

TRIAL_METADATA = "hrcstudy.trial"
RECORDING_METADATA = "hrcstudy.recording"
END_METADATA = "hrcstudy.trial_end"
REQUIRED_TRIAL_KEYS: tuple[str, ...] = ("study_id", "participant", "condition", "repetition", "attempt", "seed")
"""Keys every ``hrcstudy.trial`` metadata record has (plus ``start_time_ns``)."""

KIND_KEY = "hrcstudy.kind"
NAME_KEY = "hrcstudy.name"

ChannelKind = Literal["scalar", "skeleton_joints", "skeleton_scene", "transform", "wrench", "event", "image", "other"]

TRANSFORM_TOPIC = "/tf"
EVENT_TOPIC = "/events"


def scalar_topic(name: str) -> str:
    """Topic of scalar channel ``name``."""
    return f"/scalars/{name}"


def skeleton_joints_topic(name: str) -> str:
    """Topic of the raw joint array of skeleton ``name``."""
    return f"/skeleton/{name}/joints"


def skeleton_scene_topic(name: str) -> str:
    """Topic of the 3D scene (spheres and bones) of skeleton ``name``."""
    return f"/skeleton/{name}/scene"


def wrench_topic(name: str) -> str:
    """Topic of wrench ``name``."""
    return f"/wrench/{name}"


def image_topic(name: str) -> str:
    """Topic of camera ``name``."""
    return f"/camera/{name}/image"


SCALAR_SCHEMA: dict[str, Any] = {
    "title": "hrcstudy.Scalar",
    "description": "One sample of a named scalar channel of a trial.",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "Time since the trial started [s]"},
        "value": {"type": ["number", "null"], "description": "Sample value; null if not finite"},
    },
    "required": ["t", "value"],
}
"""JSON schema of ``/scalars/<name>`` messages (plots in Foxglove as ``/scalars/<name>.value``)."""

_VECTOR3_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
    "required": ["x", "y", "z"],
}

WRENCH_SCHEMA: dict[str, Any] = {
    "title": "hrcstudy.Wrench",
    "description": (
        "Force and torque acting in a frame. Foxglove publishes no wrench schema; the field "
        "names follow ROS geometry_msgs/Wrench so plots read /wrench/<name>.force.z."
    ),
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "Time since the trial started [s]"},
        "frame_id": {"type": "string", "description": "Frame the wrench is expressed in"},
        "force": {**_VECTOR3_SCHEMA, "description": "Force [N]"},
        "torque": {**_VECTOR3_SCHEMA, "description": "Torque [N m]"},
    },
    "required": ["t", "frame_id", "force", "torque"],
}
"""JSON schema of ``/wrench/<name>`` messages."""


class RecordingError(Exception):
    """A trial recording cannot be written, read or exported (message names file and field)."""


@dataclass(frozen=True)
class ChannelInfo:
    """One channel of a recording.

    Attributes:
        topic: MCAP topic.
        kind: what the channel holds (from its ``hrcstudy.kind`` metadata; "other" if absent).
        name: the channel's own name (scalar name, skeleton name, camera name, ...), "" if none.
        schema_name: e.g. "foxglove.SceneUpdate", "hrcstudy.Scalar".
        message_encoding: "protobuf" or "json".
        message_count: messages readable in the file.
        t_start: time of the first readable message [s since trial start], NaN if none.
        t_end: time of the last readable message [s since trial start], NaN if none.
    """

    topic: str
    kind: ChannelKind
    name: str
    schema_name: str
    message_encoding: str
    message_count: int
    t_start: float
    t_end: float


@dataclass(frozen=True)
class RecordingSummary:
    """What a recording holds, read as far as its finished chunks go.

    Attributes:
        path: the file.
        complete: True when the writer closed the file (footer and summary present); False
            for a file whose writer was killed (only its finished chunks are read).
        status: "finished", "aborted: <reason>" from the trial-end record, or None when the
            file has none (a killed writer).
        start_time_ns: wall-clock trial start [ns since Unix epoch] (0 if not a trial file).
        metadata: MCAP metadata records, name -> {key: value}.
        channels: the channels, in order of first appearance.
        message_count: readable messages.
        t_start: first readable message [s since trial start], NaN if none.
        t_end: last readable message [s since trial start], NaN if none.
    """

    path: Path
    complete: bool
    status: str | None
    start_time_ns: int
    metadata: dict[str, dict[str, str]]
    channels: tuple[ChannelInfo, ...]
    message_count: int
    t_start: float
    t_end: float


class SkeletonSeries(NamedTuple):
    """A skeleton's samples: ``t`` (N,) [s since trial start] and ``joints`` (N, 17, 3) [m]."""

    t: np.ndarray
    joints: np.ndarray


@dataclass(frozen=True)
class ImageFrame:
    """One camera frame: time [s since trial start], encoded bytes, frame id and format."""

    t: float
    data: bytes
    frame_id: str
    format: str


# Exceptions the mcap parsers raise on a cut-off or half-written record: a short read
# (EndOfFile, struct.error), the u64-max length the foxglove writer leaves on an unfinished
# chunk (RecordLengthLimitExceeded), truncated compressed data (ZstdError, lz4's
# RuntimeError) or a chunk whose CRC does not match (CRCValidationError, a ValueError).
_TRUNCATION_ERRORS = (McapError, struct.error, ValueError, RuntimeError, zstandard.ZstdError)

_MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass
class _Scan:
    complete: bool
    metadata: dict[str, dict[str, str]]
    channels: dict[int, Channel]
    schemas: dict[int, Schema]
    counts: dict[int, int]
    first_ns: dict[int, int]
    last_ns: dict[int, int]
    kept: list[Message]

    @property
    def start_time_ns(self) -> int:
        raw = self.metadata.get(TRIAL_METADATA, {}).get("start_time_ns")
        return int(raw) if raw is not None else 0


def _scan(path: str | Path, keep: Callable[[Channel], bool] | None = None) -> _Scan:
    """Walk ``path`` front to back, keeping messages of channels for which ``keep`` is true.

    Stops at the first record that is cut off or does not decode (a killed writer) and
    reports whether the footer was reached.
    """
    path = Path(path)
    try:
        stream = path.open("rb")
    except OSError as err:
        raise RecordingError(f"cannot open recording {path}: {err.strerror}") from err
    scan = _Scan(False, {}, {}, {}, {}, {}, {}, [])
    with stream:
        if stream.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            raise RecordingError(f"{path} is not an MCAP file (bad magic)")
        stream.seek(0)
        size = os.fstat(stream.fileno()).st_size
        # A record can never be longer than the file; this turns the placeholder length of
        # an unfinished chunk into an error instead of an attempt to read 16 EiB.
        reader = StreamReader(stream, emit_chunks=True, record_size_limit=size)
        records = reader.records
        keep_ids: dict[int, bool] = {}
        saw_footer = False
        while True:
            try:
                record = next(records)
                inner = breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) else [record]
            except StopIteration:
                # StreamReader stops only after the footer and the closing magic.
                scan.complete = saw_footer
                break
            except _TRUNCATION_ERRORS:
                return scan
            for rec in inner:
                if isinstance(rec, Message):
                    cid = rec.channel_id
                    if cid in scan.counts:
                        scan.counts[cid] += 1
                        scan.first_ns[cid] = min(scan.first_ns[cid], rec.log_time)
                        scan.last_ns[cid] = max(scan.last_ns[cid], rec.log_time)
                    else:
                        scan.counts[cid] = 1
                        scan.first_ns[cid] = scan.last_ns[cid] = rec.log_time
                    if keep is not None:
                        wanted = keep_ids.get(cid)
                        if wanted is None:
                            channel = scan.channels.get(cid)
                            if channel is None:
                                raise RecordingError(f"{path}: message on channel {cid} before its channel record")
                            wanted = keep_ids[cid] = keep(channel)
                        if wanted:
                            scan.kept.append(rec)
                elif isinstance(rec, Channel):
                    scan.channels.setdefault(rec.id, rec)
                elif isinstance(rec, Schema):
                    scan.schemas.setdefault(rec.id, rec)
                elif isinstance(rec, Metadata):
                    scan.metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Footer):
                    saw_footer = True
    return scan


def _kind(channel: Channel) -> ChannelKind:
    kind = channel.metadata.get(KIND_KEY, "other")
    return kind if kind in ("scalar", "skeleton_joints", "skeleton_scene", "transform", "wrench", "event", "image") else "other"  # type: ignore[return-value]


def _seconds(log_time_ns: int, start_ns: int) -> float:
    return (log_time_ns - start_ns) / 1e9


def summarize(path: str | Path) -> RecordingSummary:
    """Channels, message counts, time range, metadata and completeness of a recording."""
    scan = _scan(path)
    start = scan.start_time_ns
    infos = []
    for cid, channel in scan.channels.items():
        schema = scan.schemas.get(channel.schema_id)
        count = scan.counts.get(cid, 0)
        infos.append(
            ChannelInfo(
                topic=channel.topic,
                kind=_kind(channel),
                name=channel.metadata.get(NAME_KEY, ""),
                schema_name=schema.name if schema is not None else "",
                message_encoding=channel.message_encoding,
                message_count=count,
                t_start=_seconds(scan.first_ns[cid], start) if count else float("nan"),
                t_end=_seconds(scan.last_ns[cid], start) if count else float("nan"),
            )
        )
    total = sum(scan.counts.values())
    end = scan.metadata.get(END_METADATA)
    return RecordingSummary(
        path=Path(path),
        complete=scan.complete,
        status=end.get("status") if end is not None else None,
        start_time_ns=start,
        metadata=scan.metadata,
        channels=tuple(infos),
        message_count=total,
        t_start=_seconds(min(scan.first_ns.values()), start) if total else float("nan"),
        t_end=_seconds(max(scan.last_ns.values()), start) if total else float("nan"),
    )


def list_channels(path: str | Path) -> tuple[ChannelInfo, ...]:
    """The channels of a recording with their readable message counts and time ranges."""
    return summarize(path).channels


def time_range(path: str | Path) -> tuple[float, float]:
    """(first, last) message time [s since trial start]; (NaN, NaN) if no message is readable."""
    summary = summarize(path)
    return summary.t_start, summary.t_end


def is_complete(path: str | Path) -> bool:
    """True when the recording was closed by its writer (footer present)."""
    return _scan(path).complete


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    """MCAP metadata records, name -> {key: value} (``hrcstudy.trial`` holds the trial identity)."""
    return _scan(path).metadata


class _Decoded(NamedTuple):
    t: float
    channel: Channel
    message: Any


def _read_kind(path: str | Path, kind: ChannelKind, names: Iterable[str] | None = None) -> tuple[_Scan, list[_Decoded]]:
    """Decode the messages of channels of ``kind`` (restricted to ``names``), sorted by time."""
    wanted = None if names is None else set(names)

    def keep(channel: Channel) -> bool:
        return _kind(channel) == kind and (wanted is None or channel.metadata.get(NAME_KEY, "") in wanted)

    scan = _scan(path, keep)
    if wanted is not None:
        present = {c.metadata.get(NAME_KEY, "") for c in scan.channels.values() if _kind(c) == kind}
        missing = sorted(wanted - present)
        if missing:
            raise RecordingError(f"{path}: no {kind} channel named {missing}; available: {sorted(present)}")
    factory = DecoderFactory()
    decoders: dict[int, Callable[[bytes], Any]] = {}
    start = scan.start_time_ns
    out: list[_Decoded] = []
    for message in scan.kept:
        channel = scan.channels[message.channel_id]
        decode = decoders.get(channel.id)
        if decode is None:
            decode = decoders[channel.id] = _decoder(factory, channel, scan.schemas.get(channel.schema_id), path)
        out.append(_Decoded(_seconds(message.log_time, start), channel, decode(message.data)))
    out.sort(key=lambda d: d.t)
    return scan, out


def _decoder(factory: DecoderFactory, channel: Channel, schema: Schema | None, path: str | Path) -> Callable[[bytes], Any]:
    if channel.message_encoding == "json":
        return json.loads
    decode = factory.decoder_for(channel.message_encoding, schema)
    if decode is None:
        raise RecordingError(f"{path}: cannot decode topic {channel.topic} (encoding {channel.message_encoding!r})")
    return decode


def _frame(columns: dict[str, Any], scan: _Scan, path: str | Path) -> pd.DataFrame:
    frame = pd.DataFrame(columns)
    frame.attrs["complete"] = scan.complete
    frame.attrs["path"] = str(path)
    return frame


def read_scalars(path: str | Path, names: Iterable[str] | None = None, *, wide: bool = False) -> pd.DataFrame:
    """Scalar channels as a long table ``t`` [s], ``channel``, ``value`` (NaN where not finite).

    Args:
        path: the recording.
        names: scalar names to read (all when None); an absent name is an error.
        wide: return one column per name indexed by ``t`` instead (NaN where a name has no
            sample at that time).

    ``attrs["complete"]`` tells whether the file was closed by its writer.
    """
    scan, decoded = _read_kind(path, "scalar", names)
    t = np.fromiter((d.t for d in decoded), float, len(decoded))
    channel = [d.channel.metadata.get(NAME_KEY, "") for d in decoded]
    value = np.fromiter((np.nan if d.message["value"] is None else d.message["value"] for d in decoded), float, len(decoded))
    long = _frame({"t": t, "channel": pd.Series(channel, dtype=object), "value": value}, scan, path)
    if not wide:
        return long
    table = long.pivot_table(index="t", columns="channel", values="value", aggfunc="last", dropna=False)
    table.columns.name = None
    table.attrs.update(long.attrs)
    return table


def read_skeletons(path: str | Path, name: str) -> SkeletonSeries:
    """Raw joints of skeleton ``name``: ``t`` (N,) [s since trial start], ``joints`` (N, 17, 3) [m]."""
    _, decoded = _read_kind(path, "skeleton_joints", [name])
    t = np.fromiter((d.t for d in decoded), float, len(decoded))
    joints = np.empty((len(decoded), N_JOINTS, 3))
    for i, d in enumerate(decoded):
        cloud = d.message
        layout = [(f.name, f.offset, f.type) for f in cloud.fields]
        # PackedElementField.NumericType FLOAT64 == 8 in foxglove's PackedElementField.proto.
        if layout != [("x", 0, 8), ("y", 8, 8), ("z", 16, 8)] or cloud.point_stride != 24 or len(cloud.data) != 24 * N_JOINTS:
            raise RecordingError(f"{path}: skeleton '{name}' sample {i} is not 17 float64 xyz points")
        joints[i] = np.frombuffer(cloud.data, dtype="<f8").reshape(N_JOINTS, 3)
    return SkeletonSeries(t, joints)


def read_transforms(path: str | Path, child: str | None = None) -> pd.DataFrame:
    """Frame transforms: ``t`` [s], ``parent``, ``child``, ``x``, ``y``, ``z`` [m], ``qw``, ``qx``, ``qy``, ``qz``.

    Args:
        path: the recording.
        child: keep only this child frame (all when None).
    """
    scan, decoded = _read_kind(path, "transform")
    rows = [
        (d.t, m.parent_frame_id, m.child_frame_id, m.translation.x, m.translation.y, m.translation.z, m.rotation.w, m.rotation.x, m.rotation.y, m.rotation.z)
        for d in decoded
        for m in (d.message,)
        if child is None or m.child_frame_id == child
    ]
    cols = ("t", "parent", "child", "x", "y", "z", "qw", "qx", "qy", "qz")
    data = {c: [r[i] for r in rows] for i, c in enumerate(cols)}
    frame = _frame(data, scan, path)
    return frame.astype({c: float for c in cols if c not in ("parent", "child")})


def read_wrenches(path: str | Path, name: str | None = None) -> pd.DataFrame:
    """Wrenches: ``t`` [s], ``name``, ``fx``, ``fy``, ``fz`` [N], ``tx``, ``ty``, ``tz`` [N m]."""
    scan, decoded = _read_kind(path, "wrench", None if name is None else [name])
    cols = ("t", "name", "fx", "fy", "fz", "tx", "ty", "tz")
    rows = []
    for d in decoded:
        f, tq = d.message["force"], d.message["torque"]
        rows.append((d.t, d.channel.metadata.get(NAME_KEY, ""), f["x"], f["y"], f["z"], tq["x"], tq["y"], tq["z"]))
    data = {c: [r[i] for r in rows] for i, c in enumerate(cols)}
    frame = _frame(data, scan, path)
    return frame.astype({c: float for c in cols if c != "name"})


def read_events(path: str | Path) -> pd.DataFrame:
    """Study events: ``t`` [s since trial start], ``level`` (foxglove.Log level name), ``text``."""
    scan, decoded = _read_kind(path, "event")
    levels = {0: "UNKNOWN", 1: "DEBUG", 2: "INFO", 3: "WARNING", 4: "ERROR", 5: "FATAL"}
    frame = _frame(
        {
            "t": np.fromiter((d.t for d in decoded), float, len(decoded)),
            "level": pd.Series([levels.get(d.message.level, str(d.message.level)) for d in decoded], dtype=object),
            "text": pd.Series([d.message.message for d in decoded], dtype=object),
        },
        scan,
        path,
    )
    return frame


def read_images(path: str | Path, name: str) -> list[ImageFrame]:
    """Frames of camera ``name`` in time order."""
    _, decoded = _read_kind(path, "image", [name])
    return [ImageFrame(d.t, bytes(d.message.data), d.message.frame_id, d.message.format) for d in decoded]


__all__ = [
    "ChannelInfo",
    "ImageFrame",
    "RecordingError",
    "RecordingSummary",
    "SkeletonSeries",
    "is_complete",
    "list_channels",
    "read_events",
    "read_images",
    "read_metadata",
    "read_scalars",
    "read_skeletons",
    "read_transforms",
    "read_wrenches",
    "summarize",
    "time_range",
]
