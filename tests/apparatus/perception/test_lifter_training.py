"""Training loop: lowers the loss, is deterministic, resumes bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from apparatus.perception import PerceptionError
from apparatus.perception.checkpoint import load_checkpoint
from apparatus.perception.synthetic import SyntheticDataParams, generate, held_out_params
from apparatus.perception.train import TrainConfig, TrainProgress, build_model, fit, train, validation_mpjpe_mm


def tiny(**update) -> TrainConfig:
    return TrainConfig(
        **{
            "data": SyntheticDataParams(seed=0, sequences=40, frames=24),
            "validation": held_out_params(seed=1, sequences=8),
            "filter_widths": (3, 3),
            "channels": 32,
            "epochs": 3,
            "batch_size": 128,
            "threads": 1,
            **update,
        }
    )


def test_training_on_a_tiny_set_lowers_the_loss(tmp_path):
    config = tiny(epochs=5, learning_rate=3e-3)
    data, validation = generate(config.data), generate(config.validation)
    model = build_model(config)
    before = validation_mpjpe_mm(model, validation)
    reports: list[TrainProgress] = []
    result = fit(model, data.normalized_inputs(), data.targets, config, tmp_path / "tiny.pt", validation=validation, progress=reports.append)
    losses = [row["train_mpjpe_mm"] for row in result.history]
    assert losses[-1] < 0.6 * losses[0]
    assert result.validation_mpjpe_mm < 0.85 * before
    # One report per batch plus one closing each epoch, the closing ones with validation.
    batches = int(np.ceil(40 * 24 / 128))
    assert len(reports) == 5 * (batches + 1)
    assert [r.validation_mpjpe_mm is not None for r in reports].count(True) == 5
    ckpt = load_checkpoint(tmp_path / "tiny.pt")
    assert ckpt.epoch == 5 and ckpt.optimizer is None  # final file stripped of optimizer state
    assert ckpt.metadata["training"]["config"] == config.model_dump(mode="json")


def test_same_seed_same_weights_and_resume_is_bit_identical(tmp_path):
    config = tiny()
    train(config, tmp_path / "a.pt")
    train(config, tmp_path / "b.pt")

    class Interrupt(Exception):
        """Stands for a user pressing Ctrl-C mid-training."""

    def stop_after_first_epoch(report: TrainProgress) -> None:
        if report.validation_mpjpe_mm is not None and report.epoch == 1:
            raise Interrupt

    with pytest.raises(Interrupt):
        train(config, tmp_path / "c.pt", progress=stop_after_first_epoch)
    assert load_checkpoint(tmp_path / "c.pt").epoch == 1
    resumed = train(config, tmp_path / "c.pt", resume=tmp_path / "c.pt")
    assert [row["epoch"] for row in resumed.history] == [1, 2, 3]
    a, b, c = (load_checkpoint(tmp_path / f"{n}.pt").model.state_dict() for n in "abc")
    for key in a:
        assert torch.equal(a[key], b[key]), key
        assert torch.equal(a[key], c[key]), key


def test_global_torch_generator_is_left_alone(tmp_path):
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    train(tiny(epochs=1), tmp_path / "g.pt")
    assert torch.equal(torch.rand(3), expected)


def test_resume_needs_the_same_config_and_optimizer_state(tmp_path):
    train(tiny(epochs=1), tmp_path / "kept.pt", keep_optimizer=True)
    with pytest.raises(PerceptionError, match="these fields differ: channels"):
        train(tiny(epochs=1, channels=16), tmp_path / "r2.pt", resume=tmp_path / "kept.pt")
    longer = train(tiny(epochs=2), tmp_path / "r3.pt", resume=tmp_path / "kept.pt")
    assert [row["epoch"] for row in longer.history] == [1, 2]
    train(tiny(epochs=1), tmp_path / "stripped.pt")
    with pytest.raises(PerceptionError, match="cannot resume"):
        train(tiny(epochs=2), tmp_path / "r4.pt", resume=tmp_path / "stripped.pt")


def test_fit_checks_shapes(tmp_path):
    config = tiny()
    with pytest.raises(PerceptionError, match=r"\(S, T, 17, 2\)"):
        fit(build_model(config), np.zeros((2, 30, 17, 3)), np.zeros((2, 30, 17, 3)), config, tmp_path / "x.pt")


def test_module_entries_train_and_evaluate(tmp_path, capsys):
    import json

    import yaml

    from apparatus.perception import evaluate as evaluate_module
    from apparatus.perception import train as train_module

    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(tiny(epochs=1).model_dump(mode="json")))
    out = tmp_path / "cli.pt"
    assert train_module.main(["--out", str(out), "--config", str(config), "--seed", "4"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["checkpoint"] == str(out) and len(printed["history"]) == 1
    assert load_checkpoint(out).metadata["training"]["config"]["seed"] == 4
    assert evaluate_module.main(["--model", str(out), "--sequences", "2", "--seed", "5"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["sequences"] == 2 and figures["mpjpe_mm"] > 0
