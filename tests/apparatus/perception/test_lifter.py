"""Lifting network: receptive fields, shapes, shared weights, checkpoint formats, inference."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from apparatus.perception import PerceptionError
from apparatus.perception.checkpoint import load_checkpoint, save_checkpoint
from apparatus.perception.lifter import Lifter, StreamingLifter, load_lifter
from apparatus.perception.temporal_model import TemporalModel, image_coordinates, normalize_screen_coordinates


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


@pytest.mark.parametrize(
    ("widths", "field"),
    [((3, 3, 3), 27), ((3, 3, 3, 3, 3), 243), ((5, 3), 15), ((1,), 1)],
)
def test_receptive_field(widths, field):
    # VideoPose3D: 27 frames for (3, 3, 3), 243 for (3, 3, 3, 3, 3); generally
    # 1 + sum_i (w_i - 1) * prod_{k<i} w_k.
    assert TemporalModel(filter_widths=widths, channels=8).receptive_field == field


@pytest.mark.parametrize("widths", [(3, 3, 3), (3, 3, 3, 3, 3)])
@pytest.mark.parametrize("causal", [False, True])
def test_output_shapes_and_strided_variant_shares_weights(widths, causal):
    model = randomised(TemporalModel(filter_widths=widths, channels=16, causal=causal))
    rf = model.receptive_field
    x = torch.randn(2, rf + 9, 17, 2, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        full = model(x)
        single = torch.cat([model.forward_strided(x[:, i : i + rf]) for i in range(10)], dim=1)
    assert full.shape == (2, 10, 17, 3)
    assert model.forward_strided(x[:, :rf]).shape == (2, 1, 17, 3)
    torch.testing.assert_close(single, full, rtol=1e-5, atol=1e-6)


def test_architecture_follows_videopose3d():
    m = TemporalModel(filter_widths=(3, 3, 3, 3, 3))  # the published 243-frame model, C = 1024
    assert m.expand_conv.weight.shape == (1024, 34, 3) and m.expand_conv.bias is None
    assert [c.dilation[0] for c in m.layers_conv[::2]] == [3, 9, 27, 81]
    assert all(c.kernel_size == (1,) for c in m.layers_conv[1::2])
    assert all(bn.momentum == 0.1 for bn in m.layers_bn) and m.expand_bn.momentum == 0.1
    assert m.drop.p == 0.25
    assert m.shrink.weight.shape == (51, 1024, 1) and m.shrink.bias is not None
    # 34*1024*3 + 9 BN * 2 * 1024 + 4 * (3 + 1) * 1024^2 + (51 * 1024 + 51): the 16.95 M
    # trainable parameters of VideoPose3D's 243-frame model.
    assert sum(p.numel() for p in m.parameters()) == 16_952_371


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


def test_official_checkpoint_layout_loads_and_is_explicit_about_trust(tmp_path):
    state = official_state_dict(channels=32, widths=(3, 3, 3, 3, 3))
    path = tmp_path / "pretrained_h36m_cpn.bin"
    # The dict VideoPose3D's run.py saves; random_state is a numpy RandomState.
    torch.save(
        {"epoch": 80, "lr": 0.001 * 0.95**80, "random_state": np.random.RandomState(1234), "optimizer": {}, "model_pos": state, "model_traj": None},
        path,
    )
    with pytest.raises(PerceptionError, match=r"refusing to unpickle the Python object numpy\.random.*trusted=True"):
        load_checkpoint(path)
    ckpt = load_checkpoint(path, trusted=True)
    assert ckpt.epoch == 80
    assert ckpt.model.filter_widths == (3, 3, 3, 3, 3) and ckpt.model.channels == 32
    assert ckpt.model.receptive_field == 243
    loaded = ckpt.model.state_dict()
    assert set(loaded) == set(state)
    for key, value in state.items():
        assert torch.equal(loaded[key], value), key


def test_state_dict_keys_are_the_official_names():
    model = TemporalModel(filter_widths=(3, 3, 3), channels=8)
    assert set(model.state_dict()) == set(official_state_dict(8, (3, 3, 3)))


def test_dataparallel_prefix_and_mismatched_weights(tmp_path):
    state = {f"module.{k}": v for k, v in official_state_dict(16, (3, 3, 3)).items()}
    good = tmp_path / "dp.bin"
    torch.save({"epoch": 1, "lr": 1e-3, "random_state": None, "optimizer": None, "model_pos": state, "model_traj": None}, good)
    assert load_checkpoint(good).model.receptive_field == 27  # plain data: no trust needed
    del state["module.layers_bn.3.running_var"]
    bad = tmp_path / "bad.bin"
    torch.save({"epoch": 1, "lr": 1e-3, "model_pos": state}, bad)
    with pytest.raises(PerceptionError, match="missing"):
        load_checkpoint(bad)
    with pytest.raises(PerceptionError, match="not found"):
        load_checkpoint(tmp_path / "absent.bin")
    (tmp_path / "garbage.bin").write_bytes(b"not a checkpoint")
    for trusted in (False, True):
        with pytest.raises(PerceptionError, match="not a readable torch checkpoint"):
            load_checkpoint(tmp_path / "garbage.bin", trusted=trusted)
    torch.save({"weights": 1}, tmp_path / "other.bin")
    with pytest.raises(PerceptionError, match="model_pos"):
        load_checkpoint(tmp_path / "other.bin")


def test_own_checkpoint_round_trip_loads_without_trust(tmp_path):
    model = randomised(TemporalModel(filter_widths=(3, 3), channels=8, causal=True))
    path = tmp_path / "own.pt"
    save_checkpoint(path, model, epoch=3, lr=0.5, training={"note": "x"})
    ckpt = load_checkpoint(path)
    assert ckpt.model.causal and ckpt.model.filter_widths == (3, 3)
    assert ckpt.epoch == 3 and ckpt.lr == 0.5 and ckpt.metadata["training"] == {"note": "x"}
    x = torch.randn(1, 9, 17, 2)
    with torch.no_grad():
        torch.testing.assert_close(ckpt.model(x), model(x))


def test_normalisation_matches_videopose3d():
    w, h = 1000, 500
    # X / w * 2 - [1, h / w]: the image corners map to (-1, -0.5) and (1, 0.5).
    np.testing.assert_allclose(normalize_screen_coordinates(np.array([[0.0, 0.0], [1000.0, 500.0]]), w, h), [[-1.0, -0.5], [1.0, 0.5]])
    px = np.random.default_rng(0).uniform(0, 1000, (5, 17, 2))
    np.testing.assert_allclose(image_coordinates(normalize_screen_coordinates(px, w, h), w, h), px)


def test_streaming_equals_whole_sequence_and_missing_joints_are_held():
    rng = np.random.default_rng(2)
    lifter = Lifter(randomised(TemporalModel(filter_widths=(3, 3), channels=16)), test_time_flip=True)
    kp = rng.uniform(0, 1000, (30, 17, 2))
    kp[5, 3] = np.nan
    whole = lifter.lift(kp, 1000, 1000)
    assert whole.shape == (30, 17, 3)
    np.testing.assert_allclose(whole[:, 0], 0.0, atol=1e-12)  # root-relative
    held = kp.copy()
    held[5, 3] = held[4, 3]
    np.testing.assert_allclose(lifter.lift(held, 1000, 1000), whole)
    stream = StreamingLifter(lifter, 1000, 1000)
    out = []
    for t in range(30):
        out += stream.push(kp[t], t)
    assert len(out) == 30 - 4  # the 9-frame model answers 4 frames late
    out += stream.flush()
    assert [t for t, _ in out] == list(range(30))
    np.testing.assert_allclose(np.stack([j for _, j in out]), whole, atol=1e-5)


def test_missing_lifter_weights_name_the_file(tmp_path):
    with pytest.raises(PerceptionError, match=r"lifter weights not found: .*absent\.pt.*perception train"):
        load_lifter(tmp_path / "absent.pt")
