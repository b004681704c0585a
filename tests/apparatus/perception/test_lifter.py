"""Lifting with a trained network: whole sequences, streaming, missing joints, missing weights."""

from __future__ import annotations

import numpy as np
import pytest

from apparatus.perception import PerceptionError
from apparatus.perception.lifter import Lifter, StreamingLifter, load_lifter
from apparatus.perception.temporal_model import TemporalModel
from tests.apparatus.perception.lifter_models import randomised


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
