"""Reverse coding and TLX weighting against hand-computed cases.

NASA's paper-and-pencil manual has a worked example, but its numbers could not be
checked here, so every expected value below is computed by hand (the arithmetic is
written beside each assert).
"""

from itertools import combinations

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from study.instruments.model import load_instrument
from study.instruments.scoring import SCORE_COLUMNS, ScoringError, pair_weights, score_answers, score_responses
from study.instruments.files import BUILTIN_DIR

HRC = load_instrument(BUILTIN_DIR / "hrc_questionnaire.yaml")
TLX = load_instrument(BUILTIN_DIR / "nasa_tlx.yaml")
SUBSCALES = ["mental_demand", "physical_demand", "temporal_demand", "performance", "effort", "frustration"]


def _choices_from_ranking(ranking: list[str]) -> dict[str, float]:
    """Pair answers of someone who always picks the subscale ranked higher."""
    rank = {name: i for i, name in enumerate(ranking)}
    return {p.id: 0.0 if rank[p.first] < rank[p.second] else 1.0 for p in TLX.pairs}


def test_hrc_aspects_with_reverse_coding():
    answers = {"good_coworker": 6, "not_adapted": 2, "prefer_alone": 1,
               "trying_to_help": 5, "matches_expectations": 4, "helped_posture": 6,
               "exhausted_for_hours": 3, "comfortable_pickup": 7, "chronic_pain": 0}
    scores = {k: v for k, (v, _) in score_answers(HRC, answers).items()}
    assert scores["partnership"] == pytest.approx((6 + (7 - 2) + (7 - 1)) / 3)  # 17/3 = 5.667
    assert scores["performance"] == pytest.approx((5 + 4 + 6) / 3)  # 5, no reversed item
    assert scores["safety"] == pytest.approx(((7 - 3) + 7 + (7 - 0)) / 3)  # 6


def test_acquiescence_cancels_on_reverse_coded_pairs():
    # Agreeing 7 with everything: positive items score 7, negative ones 0.
    scores = score_answers(HRC, {it.id: 7 for it in HRC.items})
    assert scores["partnership"][0] == pytest.approx((7 + 0 + 0) / 3)
    assert scores["safety"][0] == pytest.approx((0 + 7 + 0) / 3)


def test_tlx_raw_and_weighted_hand_computed():
    ratings = {"mental_demand": 70, "physical_demand": 20, "temporal_demand": 45, "performance": 35, "effort": 60, "frustration": 10}
    # MD > EF > TD > PE > FR > PD in every pair -> weights 5, 4, 3, 2, 1, 0.
    choices = _choices_from_ranking(["mental_demand", "effort", "temporal_demand", "performance", "frustration", "physical_demand"])
    answers = {**ratings, **choices}
    weights = pair_weights(TLX, answers)
    assert weights == {"mental_demand": 5, "physical_demand": 0, "temporal_demand": 3, "performance": 2, "effort": 4, "frustration": 1}
    scores = {k: v for k, (v, _) in score_answers(TLX, answers).items()}
    assert scores["raw_tlx"] == pytest.approx((70 + 20 + 45 + 35 + 60 + 10) / 6)  # 240/6 = 40
    assert scores["weighted_tlx"] == pytest.approx((70 * 5 + 20 * 0 + 45 * 3 + 35 * 2 + 60 * 4 + 10 * 1) / 15)  # 805/15 = 53.667
    assert scores["performance"] == 35  # Good..Poor, not reversed


def test_tlx_intransitive_choices():
    # A cyclic tournament: every subscale wins 2 or 3 of its 5 pairs.
    order = SUBSCALES
    choices = {}
    for p in TLX.pairs:
        i, j = order.index(p.first), order.index(p.second)
        choices[p.id] = 0.0 if (j - i) % 6 in (1, 2) or (j - i) % 6 == 3 and i < 3 else 1.0
    ratings = dict(zip(SUBSCALES, [10, 20, 30, 40, 50, 60]))
    weights = pair_weights(TLX, {**ratings, **choices})
    assert sum(weights.values()) == 15 and set(weights.values()) <= {2, 3}
    expected = sum(ratings[k] * weights[k] for k in SUBSCALES) / 15
    assert score_answers(TLX, {**ratings, **choices})["weighted_tlx"][0] == pytest.approx(expected)


def test_higher_performance_rating_means_more_workload():
    base = {**dict.fromkeys(SUBSCALES, 50), **_choices_from_ranking(SUBSCALES)}
    worse = {**base, "performance": 90}
    assert score_answers(TLX, worse)["raw_tlx"][0] > score_answers(TLX, base)["raw_tlx"][0]
    assert score_answers(TLX, worse)["weighted_tlx"][0] > score_answers(TLX, base)["weighted_tlx"][0]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 20), min_size=6, max_size=6), st.lists(st.booleans(), min_size=15, max_size=15))
def test_weights_sum_to_15_and_weighted_lies_between_ratings(steps, picks):
    ratings = {k: 5.0 * s for k, s in zip(SUBSCALES, steps)}
    choices = {p.id: float(b) for p, b in zip(TLX.pairs, picks)}
    weights = pair_weights(TLX, {**ratings, **choices})
    assert sum(weights.values()) == 15 and all(0 <= w <= 5 for w in weights.values())
    weighted = score_answers(TLX, {**ratings, **choices})["weighted_tlx"][0]
    assert min(ratings.values()) - 1e-9 <= weighted <= max(ratings.values()) + 1e-9


def test_equal_ratings_give_equal_raw_and_weighted():
    answers = {**dict.fromkeys(SUBSCALES, 35.0), **{p.id: 0.0 for p in TLX.pairs}}
    s = score_answers(TLX, answers)
    assert s["raw_tlx"][0] == s["weighted_tlx"][0] == 35.0


def test_missing_answer_is_an_error():
    with pytest.raises(ScoringError, match="pair.mental_demand.physical_demand is unanswered"):
        pair_weights(TLX, dict.fromkeys(SUBSCALES, 10))


def _rows(pid, cond, inst, answers, source="web"):
    return [{"participant_id": pid, "condition": cond, "block": 1, "instrument": inst, "item": k, "entry": 1,
             "value": float(v), "source": source, "entered_by": "x", "entered_at": "t"} for k, v in answers.items()]


def test_score_responses_long_format_marks_synthetic_and_skips_incomplete():
    hrc = {it.id: 4 for it in HRC.items}
    tlx = {**dict.fromkeys(SUBSCALES, 50), **_choices_from_ranking(SUBSCALES)}
    rows = _rows("P01", "A", "hrc_questionnaire", hrc) + _rows("P01", "A", "nasa_tlx", tlx, source="synthetic")
    rows += _rows("P02", "A", "hrc_questionnaire", {"good_coworker": 3})  # incomplete: not scored
    second = _rows("P01", "A", "hrc_questionnaire", {"good_coworker": 0})  # entry 2 is never scored
    for r in second:
        r["entry"] = 2
    out = score_responses(pd.DataFrame(rows + second), {"hrc_questionnaire": HRC, "nasa_tlx": TLX})
    assert list(out.columns) == SCORE_COLUMNS
    assert out["score"].tolist() == ["partnership", "performance", "safety", "mental_demand", "physical_demand", "temporal_demand",
                                     "performance", "effort", "frustration", "raw_tlx", "weighted_tlx"]
    hrc_scores = out[out.instrument == "hrc_questionnaire"]
    assert hrc_scores["value"].tolist() == pytest.approx([(4 + 3 + 3) / 3, 4.0, (3 + 4 + 3) / 3])
    assert not hrc_scores["synthetic"].any() and out[out.instrument == "nasa_tlx"]["synthetic"].all()
    assert set(out["participant_id"]) == {"P01"}


def test_all_pairs_are_distinct_combinations():
    assert {(p.first, p.second) for p in TLX.pairs} == set(combinations(SUBSCALES, 2))
