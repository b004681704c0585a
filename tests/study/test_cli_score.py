"""``hrcstudy score`` on a real file of skeleton frames, and on a broken one."""

import pandas as pd
from typer.testing import CliRunner

from apparatus.ergonomics.frames_io import write_frames
from study.cli import app
from tests.apparatus.ergonomics.postures import Posture, skeleton


def test_score_writes_one_row_per_frame(tmp_path):
    frames = [skeleton(Posture()), skeleton(Posture(trunk_flexion=30.0)), skeleton(Posture(trunk_flexion=70.0))]
    path = tmp_path / "frames.csv"
    write_frames(path, __import__("numpy").stack(frames))
    out = tmp_path / "scores.csv"
    res = CliRunner().invoke(app, ["score", str(path), "--to", str(out)])
    assert res.exit_code == 0, res.output
    table = pd.read_csv(out)
    assert len(table) == 3
    # RULA trunk: upright 1, 20-60 deg 3, > 60 deg 4 (McAtamney & Corlett 1993)
    assert table["rula_trunk"].tolist() == [1, 3, 4]
    assert table["trunk_flexion_deg"].round(6).tolist() == [0.0, 30.0, 70.0]
    assert table["cap"].is_monotonic_increasing


def test_score_bad_file_is_one_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("pelvis_x,pelvis_y\n1,2\n")
    res = CliRunner().invoke(app, ["score", str(path)])
    assert res.exit_code == 2
    assert len(res.output.strip().splitlines()) == 1 and str(path) in res.output
