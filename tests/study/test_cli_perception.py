"""``hrcstudy perception evaluate`` and ``train`` through the CLI."""

import json

from typer.testing import CliRunner

from study.cli import app


def test_evaluate_prints_the_shipped_models_figures():
    res = CliRunner().invoke(app, ["perception", "evaluate", "--sequences", "8"])
    assert res.exit_code == 0, res.output
    figures = json.loads(res.output[res.output.index("{"):])
    assert 20.0 < figures["mpjpe_mm"] < 60.0 and figures["p_mpjpe_mm"] < figures["mpjpe_mm"]


def test_train_without_out_is_refused():
    res = CliRunner().invoke(app, ["perception", "train"])
    assert res.exit_code == 2
