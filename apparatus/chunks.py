"""A control loop's per-tick samples, buffered and handed to a Recorder a chunk at a time.

At 500 Hz a recorder call per tick and channel costs more than the numbers it stores
(issue 8's < 10 % overhead): each call checks its inputs, converts the time and looks up
its channel. :class:`ChunkBuffer` keeps the samples of a fixed set of columns in one
list, so a tick costs one append, and the station passes full
chunks to :meth:`apparatus.interface.Recorder.scalar_chunk` (and ``wrench_chunk``).
Samples still buffered when the process dies are lost: keep chunks short (~0.5 s).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class ChunkBuffer:
    """Rows of ``columns`` values with their times, up to ``rows`` at a time.

    Args:
        columns: column names, in row order.
        rows: capacity; :meth:`append` reports when the buffer is full.

    Rows are kept as the tuples given and become one float64 array in :meth:`take`: in a
    500 Hz loop, appending a tuple costs a tenth of converting it (measured in
    ``benchmarks/bench_trial_recording.py``), and converting a chunk at once is cheaper
    than converting its rows one by one.
    """

    __slots__ = ("columns", "_rows", "_t", "_capacity")

    def __init__(self, columns: Sequence[str], rows: int) -> None:
        if rows < 1:
            raise ValueError(f"a chunk buffer needs at least 1 row, got {rows}")
        self.columns = tuple(columns)
        self._capacity = rows
        self._rows: list[Sequence[float]] = []
        self._t: list[float] = []

    def append(self, t: float, values: Sequence[float]) -> bool:
        """Add the row ``values`` (len(columns),) at time ``t`` [s]; True when the buffer is now full.

        Raises:
            ValueError: the row does not have one value per column (a value that is not a
                number is found by :meth:`take`).
        """
        if len(values) != len(self.columns):
            raise ValueError(f"a row of {len(self.columns)} columns {self.columns[:3]}... got {len(values)} values")
        self._rows.append(values)
        self._t.append(t)
        return len(self._t) >= self._capacity

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows held: times (n,) [s] and values (n, len(columns)) float64; empties the buffer.

        Raises:
            ValueError: a value is not a number (the buffer is emptied all the same).
        """
        rows, times = self._rows, self._t
        self._rows, self._t = [], []
        values = np.array(rows, dtype=float) if rows else np.empty((0, len(self.columns)))
        return np.array(times, dtype=float), values

    def __len__(self) -> int:
        return len(self._t)


__all__ = ["ChunkBuffer"]
