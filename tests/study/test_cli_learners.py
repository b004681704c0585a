"""``hrcstudy learners compare``: a protocol override reaches the station; a bad one is one line and exit 2."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from study.cli import app

ROOT = Path(__file__).resolve().parents[2]
GOLA = str(ROOT / "protocols" / "gola_hrc.yaml")


@pytest.mark.parametrize(("override", "message"), [
    ("apparatus.camera_placement.azimuth_deg=60,90", "--set apparatus.camera_placement.azimuth_deg=60,90: learners compare takes one value per key"),
    ("apparatus.camera_placement.azimuth_deg=400", "--set apparatus.camera_placement.azimuth_deg=400: apparatus"),
    ("apparatus.camera_placment.azimuth_deg=60", "camera_placment"),
])
def test_a_bad_override_is_one_line_and_exit_2(override, message, tmp_path):
    result = CliRunner().invoke(app, ["learners", "compare", GOLA, "--set", override, "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_an_override_changes_what_the_learner_sees_but_not_the_truth(tmp_path):
    """The truth lattice is the worker's own (the camera does not move it); the perceived CAPs move with the camera."""
    def compare(folder: str, *sets: str) -> pd.DataFrame:
        args = ["learners", "compare", GOLA, "--shipped", "1", "--pool", "0", "--learners", "grid", "-q", "--out", str(tmp_path / folder)]
        for s in sets:
            args += ["--set", s]
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 0, result.output
        return pd.read_csv(tmp_path / folder / "runs.csv")

    front = compare("front")
    side = compare("side", "apparatus.camera_placement.azimuth_deg=60")
    truth = ["cap_true_fixed", "cap_true_optimum", "optimum_height_m", "optimum_pitch_deg"]
    pd.testing.assert_frame_equal(front[truth], side[truth])
    # from the front the grid's 18 noisy cycles pick another pose than from 60 deg (values of this seed)
    assert (front.loc[0, "height_m"], front.loc[0, "pitch_deg"]) != (side.loc[0, "height_m"], side.loc[0, "pitch_deg"])


def test_no_workers_is_one_line_and_exit_2(tmp_path):
    result = CliRunner().invoke(app, ["learners", "compare", GOLA, "--shipped", "0", "--pool", "0", "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert "no workers to compare (--shipped 0 and --pool 0" in result.output
    assert "Traceback" not in result.output and "internal error" not in result.output
    assert not (tmp_path / "out").exists()
