"""VideoPose3D-style lifting network: sequences of 2D keypoints -> root-relative 3D joints.

Architecture (Pavllo et al., CVPR 2019, "3D human pose estimation in video with temporal
convolutions and semi-supervised training"; layout of ``common/model.py`` of
facebookresearch/VideoPose3D, rewritten here, not copied):

* ``expand_conv``: Conv1d(17 x 2 -> C, kernel w0, no bias) -> ``expand_bn`` -> ReLU ->
  Dropout(p);
* for each further filter width ``w_i`` (i >= 1), a residual block with dilation
  ``d_i = w0 w1 ... w_{i-1}``: ``layers_conv[2(i-1)]`` Conv1d(C -> C, kernel w_i,
  dilation d_i, no bias) -> ``layers_bn[2(i-1)]`` -> ReLU -> Dropout, then
  ``layers_conv[2(i-1)+1]`` Conv1d(C -> C, kernel 1, no bias) -> ``layers_bn[..]`` -> ReLU
  -> Dropout, plus the block input cropped to the output length (centre crop; right crop
  when causal);
* ``shrink``: Conv1d(C -> 17 x 3, kernel 1, with bias).

BatchNorm momentum 0.1, dropout 0.25 and C = 1024 are the published defaults. The
receptive field is ``1 + sum_i (w_i - 1) d_i``: 27 frames for widths (3, 3, 3), 243 for
(3, 3, 3, 3, 3). Parameter names are those of VideoPose3D, so its ``model_pos`` state
dicts load unchanged (:func:`load_checkpoint`).

Two ways to run the same weights:

* :meth:`TemporalModel.forward`: dilated convolutions over a whole sequence, one output
  per input frame past the receptive field (inference on sequences);
* :meth:`TemporalModel.forward_strided`: VideoPose3D's ``TemporalModelOptimized1f``, in
  which every convolution strides by its width instead of dilating, so a window of exactly
  one receptive field gives one output frame for a fraction of the work (training, and
  streaming inference one frame at a time).

Inputs are pixel coordinates normalised as VideoPose3D does,
``X / w * 2 - [1, h / w]`` (:func:`normalize_screen_coordinates`), in the Human3.6M
17-joint order of :mod:`apparatus.ergonomics.skeleton`. Outputs are joint positions in the
camera frame (x right, y down, z forward) in metres, relative to the pelvis.
"""

from __future__ import annotations

import os
import pickle
import re
import tempfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from apparatus.ergonomics.skeleton import MIRROR_PAIRS, N_JOINTS
from apparatus.perception import PerceptionError
from apparatus.perception.camera import Camera, root_translation
from apparatus.perception.detector_noise import hold_last_valid

SHIPPED_MODEL = Path(__file__).resolve().parent / "models" / "lifter_27f.pt"
"""The small 27-frame model shipped with the package (see ``models/README.md``)."""

_LEFT = [left for _, left in MIRROR_PAIRS]
_RIGHT = [right for right, _ in MIRROR_PAIRS]
_FLIP_ORDER = list(range(N_JOINTS))
for _r, _l in MIRROR_PAIRS:
    _FLIP_ORDER[_r], _FLIP_ORDER[_l] = _l, _r


def normalize_screen_coordinates(pixels: np.ndarray, width_px: int, height_px: int) -> np.ndarray:
    """VideoPose3D's input normalisation ``X / w * 2 - [1, h / w]``.

    Maps ``u in [0, w]`` to ``[-1, 1]`` and ``v`` to ``[-h/w, h/w]`` (aspect ratio kept).

    Args:
        pixels: ``(..., 2)`` pixel coordinates.
        width_px: image width [px].
        height_px: image height [px].
    """
    px = np.asarray(pixels, dtype=float)
    if px.shape[-1] != 2:
        raise PerceptionError(f"normalize_screen_coordinates: expected (..., 2), got {px.shape}")
    return px / width_px * 2.0 - np.array([1.0, height_px / width_px])


def image_coordinates(normalized: np.ndarray, width_px: int, height_px: int) -> np.ndarray:
    """Inverse of :func:`normalize_screen_coordinates`: ``(..., 2)`` -> pixels."""
    return (np.asarray(normalized, dtype=float) + np.array([1.0, height_px / width_px])) * width_px / 2.0


class TemporalModel(nn.Module):
    """The VideoPose3D temporal convolutional model (see the module docstring).

    Args:
        num_joints_in: input joints (17).
        in_features: features per input joint (2: normalised u, v).
        num_joints_out: output joints (17).
        filter_widths: odd kernel widths, e.g. (3, 3, 3) -> 27 frames.
        causal: if True, every convolution looks only at past frames (no latency).
        dropout: dropout probability after every ReLU.
        channels: width C of every hidden layer.
    """

    def __init__(
        self,
        num_joints_in: int = N_JOINTS,
        in_features: int = 2,
        num_joints_out: int = N_JOINTS,
        filter_widths: tuple[int, ...] = (3, 3, 3),
        causal: bool = False,
        dropout: float = 0.25,
        channels: int = 1024,
    ):
        super().__init__()
        widths = tuple(int(w) for w in filter_widths)
        if not widths or any(w < 1 or w % 2 == 0 for w in widths):
            raise PerceptionError(f"filter_widths must be odd positive integers, got {filter_widths}")
        if channels < 1:
            raise PerceptionError(f"channels must be >= 1, got {channels}")
        if not 0.0 <= dropout < 1.0:
            raise PerceptionError(f"dropout must be in [0, 1), got {dropout}")
        self.num_joints_in = num_joints_in
        self.in_features = in_features
        self.num_joints_out = num_joints_out
        self.filter_widths = widths
        self.causal = causal
        self.channels = channels
        self.dropout_probability = dropout

        self.drop = nn.Dropout(dropout)
        self.relu = nn.ReLU(inplace=True)
        self.expand_conv = nn.Conv1d(num_joints_in * in_features, channels, widths[0], bias=False)
        self.expand_bn = nn.BatchNorm1d(channels, momentum=0.1)
        convs: list[nn.Module] = []
        norms: list[nn.Module] = []
        # pads[i]: frames each side consumed by layer i; shifts[i]: how far a causal layer
        # moves its window into the past (0 when not causal).
        self.pads = [widths[0] // 2]
        self.shifts = [widths[0] // 2 if causal else 0]
        self.dilations: list[int] = []
        dilation = widths[0]
        for width in widths[1:]:
            self.pads.append((width - 1) * dilation // 2)
            self.shifts.append((width // 2) * dilation if causal else 0)
            self.dilations.append(dilation)
            convs.append(nn.Conv1d(channels, channels, width, dilation=dilation, bias=False))
            norms.append(nn.BatchNorm1d(channels, momentum=0.1))
            convs.append(nn.Conv1d(channels, channels, 1, bias=False))
            norms.append(nn.BatchNorm1d(channels, momentum=0.1))
            dilation *= width
        self.layers_conv = nn.ModuleList(convs)
        self.layers_bn = nn.ModuleList(norms)
        self.shrink = nn.Conv1d(channels, num_joints_out * 3, 1)

    @property
    def receptive_field(self) -> int:
        """Input frames that determine one output frame."""
        return 1 + 2 * sum(self.pads)

    @property
    def architecture(self) -> dict[str, Any]:
        """The constructor arguments, as plain values (stored in checkpoints)."""
        return {
            "num_joints_in": self.num_joints_in,
            "in_features": self.in_features,
            "num_joints_out": self.num_joints_out,
            "filter_widths": list(self.filter_widths),
            "causal": self.causal,
            "dropout": self.dropout_probability,
            "channels": self.channels,
        }

    def _check_input(self, x: torch.Tensor, exact_frames: bool) -> None:
        if x.ndim != 4 or x.shape[2] != self.num_joints_in or x.shape[3] != self.in_features:
            raise PerceptionError(
                f"lifter input: expected (batch, frames, {self.num_joints_in}, {self.in_features}), got {tuple(x.shape)}"
            )
        frames, rf = x.shape[1], self.receptive_field
        if exact_frames and frames != rf:
            raise PerceptionError(f"forward_strided: expected exactly {rf} frames (the receptive field), got {frames}")
        if frames < rf:
            raise PerceptionError(f"lifter input: {frames} frames is fewer than the receptive field of {rf}")

    def _to_channels(self, x: torch.Tensor) -> torch.Tensor:
        return x.reshape(x.shape[0], x.shape[1], -1).permute(0, 2, 1)

    def _from_channels(self, x: torch.Tensor) -> torch.Tensor:
        return x.permute(0, 2, 1).reshape(x.shape[0], -1, self.num_joints_out, 3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Dilated model over whole sequences.

        Args:
            x: ``(N, T, 17, 2)`` normalised 2D keypoints, ``T >= receptive_field``.

        Returns:
            ``(N, T - receptive_field + 1, 17, 3)`` root-relative camera-frame joints [m];
            output ``i`` belongs to input frame ``i + receptive_field // 2`` (non-causal) or
            ``i + receptive_field - 1`` (causal).
        """
        self._check_input(x, exact_frames=False)
        h = self.drop(self.relu(self.expand_bn(self.expand_conv(self._to_channels(x)))))
        for i in range(len(self.filter_widths) - 1):
            pad, shift = self.pads[i + 1], self.shifts[i + 1]
            residual = h[:, :, pad + shift : h.shape[2] - pad + shift]
            h = self.drop(self.relu(self.layers_bn[2 * i](self.layers_conv[2 * i](h))))
            h = residual + self.drop(self.relu(self.layers_bn[2 * i + 1](self.layers_conv[2 * i + 1](h))))
        return self._from_channels(self.shrink(h))

    def forward_strided(self, x: torch.Tensor) -> torch.Tensor:
        """The single-frame variant (``TemporalModelOptimized1f``) on the same weights.

        Args:
            x: ``(N, receptive_field, 17, 2)`` normalised 2D keypoints.

        Returns:
            ``(N, 1, 17, 3)``: the pose at the window's centre frame (its last when causal).
        """
        self._check_input(x, exact_frames=True)
        h = F.conv1d(self._to_channels(x), self.expand_conv.weight, None, stride=self.filter_widths[0])
        h = self.drop(self.relu(self.expand_bn(h)))
        for i, width in enumerate(self.filter_widths[1:]):
            # The strided layer sees groups of `width` consecutive positions; the residual is
            # the group's centre (causal: its last) position, as in the dilated model.
            start = self.shifts[i + 1] // self.dilations[i] + width // 2
            residual = h[:, :, start::width]
            conv = self.layers_conv[2 * i]
            h = self.drop(self.relu(self.layers_bn[2 * i](F.conv1d(h, conv.weight, None, stride=width))))
            h = residual + self.drop(self.relu(self.layers_bn[2 * i + 1](self.layers_conv[2 * i + 1](h))))
        return self._from_channels(self.shrink(h))


def _infer_architecture(state: dict[str, torch.Tensor], causal: bool, dropout: float) -> dict[str, Any]:
    """Constructor arguments of :class:`TemporalModel` read off the shapes of a state dict."""
    try:
        expand = state["expand_conv.weight"]
        shrink = state["shrink.weight"]
    except KeyError as exc:
        raise PerceptionError(f"model_pos has no {exc.args[0]!r}: not a VideoPose3D TemporalModel state dict") from exc
    channels, inputs, first_width = expand.shape
    widths = [int(first_width)]
    i = 0
    while f"layers_conv.{2 * i}.weight" in state:
        widths.append(int(state[f"layers_conv.{2 * i}.weight"].shape[2]))
        i += 1
    if inputs % 2 != 0 or shrink.shape[0] % 3 != 0:
        raise PerceptionError(f"model_pos: input width {inputs} / output width {shrink.shape[0]} are not 2 x joints / 3 x joints")
    return {
        "num_joints_in": int(inputs // 2),
        "in_features": 2,
        "num_joints_out": int(shrink.shape[0] // 3),
        "filter_widths": widths,
        "causal": causal,
        "dropout": dropout,
        "channels": int(channels),
    }


@dataclass
class Checkpoint:
    """A loaded lifter checkpoint.

    Attributes:
        model: the network with its weights, in eval mode.
        epoch: epochs trained (as recorded).
        lr: learning rate at save time.
        optimizer: optimizer state dict, or None.
        random_state: whatever the file recorded as random state (VideoPose3D: a numpy
            RandomState; this package: a dict of generator states), or None.
        metadata: other entries of the file (this package: ``training`` and ``metrics``).
    """

    model: TemporalModel
    epoch: int
    lr: float
    optimizer: dict[str, Any] | None = None
    random_state: Any = None
    metadata: dict[str, Any] = field(default_factory=dict)


def _read(path: Path, trusted: bool) -> dict[str, Any]:
    if not path.is_file():
        raise PerceptionError(f"lifter checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=not trusted)
    except pickle.UnpicklingError as exc:
        found = re.search(r"Unsupported global: GLOBAL ([\w.]+)", str(exc))
        if not trusted and found:
            raise PerceptionError(
                f"{path}: refusing to unpickle the Python object {found.group(1)} (only tensors and plain data load "
                "by default); official VideoPose3D checkpoints pickle a numpy RandomState, so load them with "
                "trusted=True (CLI: --trusted) only if you trust where the file came from"
            ) from exc
        raise PerceptionError(f"{path}: not a readable torch checkpoint ({type(exc).__name__})") from exc
    except (RuntimeError, EOFError, OSError, ValueError) as exc:
        raise PerceptionError(f"{path}: not a readable torch checkpoint ({str(exc).strip().splitlines()[0][:160]})") from exc
    if not isinstance(payload, dict) or "model_pos" not in payload:
        raise PerceptionError(f"{path}: not a VideoPose3D checkpoint (expected a dict with key 'model_pos')")
    return payload


def load_checkpoint(path: str | Path, trusted: bool = False, causal: bool = False, dropout: float = 0.25) -> Checkpoint:
    """Load a checkpoint in VideoPose3D's format (keys epoch, lr, random_state, optimizer,
    model_pos, model_traj) or this package's (the same plus ``architecture``).

    The architecture is this package's ``architecture`` entry when present, otherwise read
    off the ``model_pos`` weight shapes (official files do not record it; ``causal`` and
    ``dropout`` cannot be seen in the weights and are taken from the arguments).

    Args:
        path: the file.
        trusted: False (default) loads with ``torch.load(weights_only=True)``, which
            executes no pickled code but rejects official VideoPose3D files (they pickle a
            numpy RandomState); True uses ``weights_only=False``: only for files whose
            source you trust, since unpickling can run arbitrary code.
        causal: causal convolutions, for official files.
        dropout: dropout probability, for official files (irrelevant in eval mode).

    Raises:
        PerceptionError: missing file, untrusted content, or weights that do not fit.
    """
    path = Path(path)
    payload = _read(path, trusted)
    state = payload["model_pos"]
    if not isinstance(state, dict):
        raise PerceptionError(f"{path}: model_pos is {type(state).__name__}, expected a state dict")
    state = {(k[len("module.") :] if k.startswith("module.") else k): v for k, v in state.items()}
    architecture = payload.get("architecture") or _infer_architecture(state, causal, dropout)
    try:
        model = TemporalModel(**{**architecture, "filter_widths": tuple(architecture["filter_widths"])})
    except TypeError as exc:
        raise PerceptionError(f"{path}: bad architecture entry {architecture!r} ({exc})") from exc
    result = model.load_state_dict(state, strict=False)
    if result.missing_keys or result.unexpected_keys:
        raise PerceptionError(
            f"{path}: model_pos does not fit a TemporalModel{tuple(architecture['filter_widths'])}: "
            f"missing {result.missing_keys[:5]}, unexpected {result.unexpected_keys[:5]}"
        )
    model.eval()
    known = {"epoch", "lr", "random_state", "optimizer", "model_pos", "model_traj", "architecture"}
    return Checkpoint(
        model=model,
        epoch=int(payload.get("epoch", 0) or 0),
        lr=float(payload.get("lr", 0.0) or 0.0),
        optimizer=payload.get("optimizer"),
        random_state=payload.get("random_state"),
        metadata={k: v for k, v in payload.items() if k not in known},
    )


def save_checkpoint(
    path: str | Path,
    model: TemporalModel,
    *,
    epoch: int,
    lr: float,
    optimizer: dict[str, Any] | None = None,
    random_state: dict[str, Any] | None = None,
    **metadata: Any,
) -> None:
    """Write a checkpoint in VideoPose3D's key layout plus ``architecture`` and ``metadata``.

    Everything stored is tensors or plain Python data, so the file loads with
    ``weights_only=True``. The write is atomic (temporary file, then rename).
    """
    path = Path(path)
    payload = {
        "epoch": int(epoch),
        "lr": float(lr),
        "random_state": random_state,
        "optimizer": optimizer,
        "model_pos": {k: v.detach().clone() for k, v in model.state_dict().items()},
        "model_traj": None,
        "architecture": model.architecture,
        **metadata,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name, suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        torch.save(payload, tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _flip_normalized(keypoints: np.ndarray) -> np.ndarray:
    flipped = keypoints[..., _FLIP_ORDER, :].copy()
    flipped[..., 0] *= -1.0
    return flipped


class Lifter:
    """Inference wrapper: pixel keypoints of one camera -> root-relative camera-frame joints.

    Args:
        model: a trained :class:`TemporalModel` (put in eval mode here).
        test_time_flip: average the prediction with that of the mirrored input, as
            VideoPose3D does for its published figures (doubles the cost).
    """

    def __init__(self, model: TemporalModel, test_time_flip: bool = False):
        self.model = model.eval()
        self.test_time_flip = test_time_flip

    @property
    def receptive_field(self) -> int:
        return self.model.receptive_field

    def _padding(self) -> tuple[int, int]:
        pad, shift = sum(self.model.pads), sum(self.model.shifts)
        return pad + shift, pad - shift

    def _predict(self, normalized: np.ndarray, strided: bool) -> np.ndarray:
        batch = normalized[None] if normalized.ndim == 3 else normalized
        if self.test_time_flip:
            batch = np.concatenate([batch, _flip_normalized(batch)], axis=0)
        with torch.no_grad():
            x = torch.from_numpy(np.ascontiguousarray(batch, dtype=np.float32))
            y = (self.model.forward_strided(x) if strided else self.model(x)).numpy().astype(float)
        if self.test_time_flip:
            half = y.shape[0] // 2
            unflipped = y[half:][..., _FLIP_ORDER, :]
            unflipped[..., 0] *= -1.0
            y = (y[:half] + unflipped) / 2.0
        y = y - y[..., :1, :]
        return y[0] if normalized.ndim == 3 else y

    def lift(self, keypoints_px: np.ndarray, width_px: int, height_px: int) -> np.ndarray:
        """Lift whole sequences (edges padded by repeating the first/last frame, as VideoPose3D).

        Args:
            keypoints_px: ``(T, 17, 2)`` or ``(B, T, 17, 2)`` pixel keypoints; NaN (missing)
                joints are filled with their last valid position.
            width_px: image width [px].
            height_px: image height [px].

        Returns:
            ``(T, 17, 3)`` or ``(B, T, 17, 3)`` camera-frame joints relative to the pelvis [m]
            (the network's own pelvis output, trained towards 0, is subtracted).
        """
        kp = np.asarray(keypoints_px, dtype=float)
        if kp.ndim not in (3, 4) or kp.shape[-2:] != (N_JOINTS, 2):
            raise PerceptionError(f"lift: expected (T, 17, 2) or (B, T, 17, 2) keypoints, got {kp.shape}")
        if np.isnan(kp).any():
            kp = hold_last_valid(kp)
            if np.isnan(kp).any():
                raise PerceptionError("lift: a joint is missing in every frame of the sequence")
        normalized = normalize_screen_coordinates(kp, width_px, height_px)
        left, right = self._padding()
        widths = [(0, 0)] * normalized.ndim
        widths[-3] = (left, right)
        padded = np.pad(normalized, widths, mode="edge")
        return self._predict(padded, strided=False)

    def lift_world(self, keypoints_px: np.ndarray, camera: Camera) -> np.ndarray:
        """Lift a ``(T, 17, 2)`` sequence seen by ``camera`` to world-frame joints ``(T, 17, 3)`` [m].

        The pelvis is placed where the lifted skeleton best reprojects onto the keypoints
        (:func:`~apparatus.perception.camera.root_translation`), then the skeleton is moved
        into the world with the camera's pose. Angles need only the rotation; heights (the
        elbow) need the placement too.
        """
        kp = np.asarray(keypoints_px, dtype=float)
        relative = self.lift(kp, camera.width_px, camera.height_px)
        root = root_translation(relative, kp, camera.intrinsics)
        return camera.to_world(relative + root[..., None, :])


class StreamingLifter:
    """Lift one frame at a time with the strided variant (for live cameras).

    A non-causal model needs ``receptive_field // 2`` future frames, so the estimate of a
    frame comes out that many frames after it arrives (a causal model answers at once).
    The start is padded by repeating the first frame and :meth:`flush` pads the end with
    the last, so a stream gives exactly one estimate per frame, equal to :meth:`Lifter.lift`
    of the whole sequence.

    Args:
        lifter: the model wrapper.
        width_px: image width [px].
        height_px: image height [px].
    """

    def __init__(self, lifter: Lifter, width_px: int, height_px: int):
        self.lifter = lifter
        self.width_px = width_px
        self.height_px = height_px
        self._left, self._right = lifter._padding()
        self._window: deque[np.ndarray] = deque(maxlen=lifter.receptive_field)
        self._pending: deque[Any] = deque()
        self._last: np.ndarray | None = None

    def push(self, keypoints_px: np.ndarray, tag: Any = None) -> list[tuple[Any, np.ndarray]]:
        """Add a ``(17, 2)`` frame (NaN joints: last valid value) tagged e.g. with its timestamp.

        Returns:
            ``(tag, joints (17, 3))`` pairs whose estimates became available (0 or 1).
        """
        kp = np.asarray(keypoints_px, dtype=float)
        if kp.shape != (N_JOINTS, 2):
            raise PerceptionError(f"push: expected (17, 2) keypoints, got {kp.shape}")
        frame = normalize_screen_coordinates(kp, self.width_px, self.height_px)
        if np.isnan(frame).any():
            if self._last is None:
                raise PerceptionError("push: the first frame has missing joints; nothing to hold them at")
            frame = np.where(np.isnan(frame), self._last, frame)
        if self._last is None:
            self._window.extend([frame] * self._left)
        self._last = frame
        self._pending.append(tag)
        return self._step(frame)

    def _step(self, frame: np.ndarray) -> list[tuple[Any, np.ndarray]]:
        self._window.append(frame)
        if len(self._window) < self._window.maxlen:
            return []
        joints = self.lifter._predict(np.stack(self._window), strided=True)[0]
        return [(self._pending.popleft(), joints)]

    def flush(self) -> list[tuple[Any, np.ndarray]]:
        """Pad the end with the last frame and return the estimates still owed."""
        out: list[tuple[Any, np.ndarray]] = []
        while self._pending and self._last is not None:
            out.extend(self._step(self._last))
        self._window.clear()
        self._last = None
        return out


def load_lifter(path: str | Path | None = None, trusted: bool = False, test_time_flip: bool = False) -> Lifter:
    """A :class:`Lifter` from a checkpoint file (default: the shipped 27-frame model).

    Raises:
        PerceptionError: naming the file to supply (and how to make one) when it is missing.
    """
    target = SHIPPED_MODEL if path is None else Path(path)
    if not target.is_file():
        raise PerceptionError(
            f"lifter weights not found: {target}; supply a checkpoint there (train one with "
            "`hrcstudy perception train --out <file>` or `python -m apparatus.perception.train --out <file>`)"
        )
    return Lifter(load_checkpoint(target, trusted=trusted).model, test_time_flip=test_time_flip)


__all__ = [
    "SHIPPED_MODEL",
    "Checkpoint",
    "Lifter",
    "StreamingLifter",
    "TemporalModel",
    "image_coordinates",
    "load_checkpoint",
    "load_lifter",
    "normalize_screen_coordinates",
    "save_checkpoint",
]
