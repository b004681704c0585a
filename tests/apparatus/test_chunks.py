"""ChunkBuffer: rows in, the same rows out, a chunk at a time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apparatus.chunks import ChunkBuffer


def test_rows_come_back_in_order_and_the_buffer_reports_full():
    buffer = ChunkBuffer(("a", "b"), rows=3)
    assert [buffer.append(0.002 * k, (float(k), -float(k))) for k in range(3)] == [False, False, True]
    t, values = buffer.take()
    assert len(buffer) == 0 and t.tolist() == [0.0, 0.002, 0.004]
    np.testing.assert_array_equal(values, [[0.0, -0.0], [1.0, -1.0], [2.0, -2.0]])
    buffer.append(1.0, np.array([math.nan, math.inf]))
    t2, values2 = buffer.take()
    assert t2.tolist() == [1.0] and math.isnan(values2[0, 0]) and values2[0, 1] == math.inf
    # take() returns copies: later rows do not change what was taken.
    buffer.append(2.0, (5.0, 6.0))
    assert values.tolist()[0] == [0.0, -0.0] and buffer.take()[0].tolist() == [2.0]


def test_bad_rows_and_sizes_are_refused():
    buffer = ChunkBuffer(("a", "b"), rows=4)
    with pytest.raises(ValueError):
        buffer.append(0.0, (1.0, 2.0, 3.0))
    assert len(buffer) == 0
    with pytest.raises(ValueError, match="at least 1 row"):
        ChunkBuffer(("a",), rows=0)
