"""Condition orders: random, Latin square, balanced Latin square (Williams) and fixed.

All functions return orders as tuples of condition indices (0-based, into the protocol's
condition list).

* ``latin_square(n)``: the cyclic square, row ``i`` is ``(i, i+1, ..., i+n-1) mod n``:
  every condition appears once in every position (column balance).
* ``williams_design(n)``: Williams (1949). First row ``0, 1, n-1, 2, n-2, ...``, row
  ``i`` adds ``i`` mod n. For even ``n`` the ``n`` rows balance first-order carry-over:
  every ordered pair of distinct conditions occurs as neighbours exactly once. For odd
  ``n`` no single square does, so the rows are followed by their mirror images (``2n``
  sequences), in which every ordered pair occurs exactly twice.
"""

from __future__ import annotations

from enum import Enum

import numpy as np


class Scheme(str, Enum):
    """Counterbalancing schemes a protocol may name."""

    random = "random"
    latin_square = "latin_square"
    balanced_latin_square = "balanced_latin_square"
    fixed = "fixed"


def latin_square(n: int) -> tuple[tuple[int, ...], ...]:
    """Cyclic ``n × n`` Latin square, one row per sequence."""
    if n < 1:
        raise ValueError("need at least one condition")
    return tuple(tuple((i + j) % n for j in range(n)) for i in range(n))


def williams_design(n: int) -> tuple[tuple[int, ...], ...]:
    """Williams balanced Latin square: ``n`` sequences for even ``n``, ``2n`` for odd ``n``."""
    if n < 1:
        raise ValueError("need at least one condition")
    first = [0]
    lo, hi = 1, n - 1
    take_low = True
    while len(first) < n:
        if take_low:
            first.append(lo)
            lo += 1
        else:
            first.append(hi)
            hi -= 1
        take_low = not take_low
    rows = [tuple((c + i) % n for c in first) for i in range(n)]
    if n % 2 == 1:
        rows += [tuple(reversed(r)) for r in rows]
    return tuple(rows)


def sequences_needed(scheme: Scheme, n_conditions: int) -> int:
    """How many distinct sequences a scheme cycles through (participants should be a multiple)."""
    if scheme is Scheme.latin_square:
        return n_conditions
    if scheme is Scheme.balanced_latin_square:
        return len(williams_design(n_conditions))
    return 1


def balance_warning(scheme: Scheme, n_conditions: int, n_participants: int) -> str | None:
    """A sentence explaining why ``n_participants`` cannot balance the scheme, or None."""
    k = sequences_needed(scheme, n_conditions)
    if k > 1 and n_participants % k != 0:
        return (
            f"{scheme.value} with {n_conditions} conditions has {k} sequences; "
            f"{n_participants} participants is not a multiple of {k}, so the design is not balanced"
        )
    return None


def order_for(scheme: Scheme, n_conditions: int, participant_index: int, rng: np.random.Generator | None) -> tuple[int, ...]:
    """The condition order of one participant (one block).

    Args:
        scheme: counterbalancing scheme.
        n_conditions: number of conditions.
        participant_index: 0-based enrolment position (selects the square's row).
        rng: the participant's own generator, used by ``random`` only.
    """
    if scheme is Scheme.fixed:
        return tuple(range(n_conditions))
    if scheme is Scheme.random:
        if rng is None:
            raise ValueError("the random scheme needs a generator")
        return tuple(int(i) for i in rng.permutation(n_conditions))
    rows = latin_square(n_conditions) if scheme is Scheme.latin_square else williams_design(n_conditions)
    return rows[participant_index % len(rows)]
