"""Lifter checkpoints in VideoPose3D's file layout: read official files and this package's own.

A checkpoint is a ``torch.save`` dict with VideoPose3D's keys (``epoch``, ``lr``,
``random_state``, ``optimizer``, ``model_pos``, ``model_traj``); this package adds
``architecture`` (the :class:`~apparatus.perception.temporal_model.TemporalModel`
arguments) and its training metadata. Loading executes no pickled code unless the caller
trusts the file (:func:`load_checkpoint`).
"""

from __future__ import annotations

import os
import pickle
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from apparatus.perception import PerceptionError
from apparatus.perception.temporal_model import TemporalModel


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


__all__ = ["Checkpoint", "load_checkpoint", "save_checkpoint"]
