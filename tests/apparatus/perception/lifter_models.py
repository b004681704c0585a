"""Test models for the lifter tests: randomised BatchNorm statistics, and VideoPose3D state dicts built without TemporalModel."""

from __future__ import annotations

import torch

from apparatus.perception.temporal_model import TemporalModel


def randomised(model: TemporalModel, seed: int = 0) -> TemporalModel:
    """Give BatchNorm non-trivial statistics so that eval-mode checks mean something."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for name, buf in model.named_buffers():
            if name.endswith("running_mean"):
                buf.copy_(torch.randn(buf.shape, generator=g) * 0.1)
            elif name.endswith("running_var"):
                buf.copy_(torch.rand(buf.shape, generator=g) + 0.5)
    return model.eval()


def official_state_dict(channels: int, widths: tuple[int, ...], seed: int = 0) -> dict[str, torch.Tensor]:
    """A ``model_pos`` state dict written from VideoPose3D's parameter names and shapes,
    without using TemporalModel."""
    g = torch.Generator().manual_seed(seed)

    def bn(prefix: str) -> dict[str, torch.Tensor]:
        return {
            f"{prefix}.weight": torch.rand(channels, generator=g) + 0.5,
            f"{prefix}.bias": torch.randn(channels, generator=g) * 0.1,
            f"{prefix}.running_mean": torch.randn(channels, generator=g) * 0.1,
            f"{prefix}.running_var": torch.rand(channels, generator=g) + 0.5,
            f"{prefix}.num_batches_tracked": torch.tensor(1000),
        }

    state = {"expand_conv.weight": torch.randn(channels, 34, widths[0], generator=g) * 0.1, **bn("expand_bn")}
    for i, w in enumerate(widths[1:]):
        state[f"layers_conv.{2 * i}.weight"] = torch.randn(channels, channels, w, generator=g) * 0.05
        state[f"layers_conv.{2 * i + 1}.weight"] = torch.randn(channels, channels, 1, generator=g) * 0.05
        state.update(bn(f"layers_bn.{2 * i}"))
        state.update(bn(f"layers_bn.{2 * i + 1}"))
    state["shrink.weight"] = torch.randn(51, channels, 1, generator=g) * 0.1
    state["shrink.bias"] = torch.randn(51, generator=g) * 0.1
    return state
