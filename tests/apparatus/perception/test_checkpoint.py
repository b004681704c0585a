"""Lifter checkpoints: VideoPose3D's files (and their trust), DataParallel prefixes, bad files, our own round trip."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from apparatus.perception import PerceptionError
from apparatus.perception.checkpoint import load_checkpoint, save_checkpoint
from apparatus.perception.temporal_model import TemporalModel
from tests.apparatus.perception.lifter_models import official_state_dict, randomised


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
