"""Independent random streams derived from one study seed.

Every stochastic step gets its own ``numpy.random.Generator`` from
``SeedSequence(entropy=seed, spawn_key=key)``, where ``key`` names the step (e.g.
``("trial", participant_index, "Learnt", block, repetition)``). Streams therefore do not
depend on the order in which steps run, which is what lets a resumed study reproduce an
uninterrupted one bit for bit.
"""

from __future__ import annotations

import zlib

import numpy as np


def _key_part(part: int | str) -> int:
    if isinstance(part, bool):
        raise TypeError("seed key parts are ints or strings, not bools")
    if isinstance(part, int):
        if part < 0:
            raise ValueError(f"seed key part must be >= 0, got {part}")
        return part
    # crc32 is stable across Python runs and platforms (hash() is salted per process).
    return zlib.crc32(part.encode("utf-8"))


def generator(seed: int, *key: int | str) -> np.random.Generator:
    """Return the generator for the step named by ``key`` in the study seeded with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=tuple(_key_part(k) for k in key)))
