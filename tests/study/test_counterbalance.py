"""Schedule properties and golden schedules."""

import json
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from study.counterbalance import Scheme, latin_square, order_for, williams_design
from study.loading import load_protocol_text
from study.plan import resolve

GOLDEN = Path(__file__).parent / "fixtures" / "golden"


@given(st.integers(1, 12))
def test_latin_square_rows_and_columns_are_permutations(n):
    rows = latin_square(n)
    assert len(rows) == n
    for row in rows:
        assert sorted(row) == list(range(n))
    for col in range(n):
        assert sorted(r[col] for r in rows) == list(range(n))


@given(st.integers(2, 12))
def test_williams_balances_first_order_carry_over(n):
    rows = williams_design(n)
    assert len(rows) == (n if n % 2 == 0 else 2 * n)
    pairs = Counter((r[i], r[i + 1]) for r in rows for i in range(n - 1))
    expected = 1 if n % 2 == 0 else 2
    assert set(pairs) == {(a, b) for a in range(n) for b in range(n) if a != b}
    assert set(pairs.values()) == {expected}
    for col in range(n):  # every condition equally often in every position
        assert set(Counter(r[col] for r in rows).values()) == {len(rows) // n}


def test_williams_four_matches_textbook():
    # Williams (1949) design for 4 treatments, as tabulated e.g. by Bradley (1958): A B D C / B C A D / C D B A / D A C B
    assert williams_design(4) == ((0, 1, 3, 2), (1, 2, 0, 3), (2, 3, 1, 0), (3, 0, 2, 1))


def test_williams_three_uses_six_sequences():
    assert williams_design(3) == ((0, 1, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0), (0, 2, 1), (1, 0, 2))


@pytest.mark.parametrize("scheme", list(Scheme))
def test_every_participant_sees_each_condition_once_per_block(scheme, scripted_text):
    text = scripted_text.replace("balanced_latin_square", scheme.value).replace("repetitions: 2", "repetitions: 3\n  blocks: 2")
    plan = resolve(load_protocol_text(text, Path("p.yaml")).protocol)
    for subject in plan.subjects:
        trials = plan.trials_of(subject.participant_id)
        assert [t.seq for t in trials] == list(range(len(trials)))
        for block in (1, 2):
            in_block = [t for t in trials if t.block == block]
            assert Counter(t.condition for t in in_block) == {"A": 3, "B": 3, "C": 3, "D": 3}
            # repetitions of a condition run consecutively, as in both papers
            conds = [t.condition for t in in_block]
            assert conds == [c for c in plan.orders[subject.participant_id][block - 1] for _ in range(3)]


def test_fixed_order_is_protocol_order():
    assert order_for(Scheme.fixed, 3, 5, None) == (0, 1, 2)


def _schedule(text: str) -> dict:
    plan = resolve(load_protocol_text(text, Path("p.yaml")).protocol)
    return {
        "subjects": [[s.participant_id, s.sex, s.height_m, s.mass_kg] for s in plan.subjects],
        "orders": {pid: [list(o) for o in blocks] for pid, blocks in plan.orders.items()},
    }


@pytest.mark.parametrize("scheme", ["random", "balanced_latin_square"])
def test_same_seed_same_schedule_golden(scheme, scripted_text):
    text = scripted_text.replace("balanced_latin_square", scheme)
    got = _schedule(text)
    path = GOLDEN / f"schedule_{scheme}.json"
    assert got == json.loads(path.read_text()), f"schedule differs from golden file {path}"
    assert _schedule(text) == got


def test_other_seed_other_random_schedule(scripted_text):
    a = _schedule(scripted_text.replace("balanced_latin_square", "random"))
    b = _schedule(scripted_text.replace("balanced_latin_square", "random").replace("seed: 1234", "seed: 1235"))
    assert a["orders"] != b["orders"]
