"""The lifting network: receptive fields, shapes, shared weights, VideoPose3D's layout and input normalisation."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from apparatus.perception.temporal_model import TemporalModel, image_coordinates, normalize_screen_coordinates
from tests.apparatus.perception.lifter_models import official_state_dict, randomised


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


def test_state_dict_keys_are_the_official_names():
    model = TemporalModel(filter_widths=(3, 3, 3), channels=8)
    assert set(model.state_dict()) == set(official_state_dict(8, (3, 3, 3)))


def test_normalisation_matches_videopose3d():
    w, h = 1000, 500
    # X / w * 2 - [1, h / w]: the image corners map to (-1, -0.5) and (1, 0.5).
    np.testing.assert_allclose(normalize_screen_coordinates(np.array([[0.0, 0.0], [1000.0, 500.0]]), w, h), [[-1.0, -0.5], [1.0, 0.5]])
    px = np.random.default_rng(0).uniform(0, 1000, (5, 17, 2))
    np.testing.assert_allclose(image_coordinates(normalize_screen_coordinates(px, w, h), w, h), px)
