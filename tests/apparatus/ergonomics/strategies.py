"""Hypothesis strategies shared by the ergonomics tests."""

from __future__ import annotations

from hypothesis import strategies as st

from tests.apparatus.ergonomics.postures import Posture


def _angle(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _pair(lo: float, hi: float) -> st.SearchStrategy[tuple[float, float]]:
    return st.tuples(_angle(lo, hi), _angle(lo, hi))


postures = st.builds(
    Posture,
    trunk_flexion=_angle(-30, 90),
    trunk_side_bend=_angle(-30, 30),
    trunk_twist=_angle(-40, 40),
    neck_flexion=_angle(-40, 50),
    neck_side_bend=_angle(-30, 30),
    neck_twist=_angle(-60, 60),
    arm_flexion=_pair(-50, 170),
    arm_abduction=_pair(-20, 80),
    shoulder_raise=_pair(-10, 30),
    elbow_flexion=_pair(0, 150),
    hip_flexion=_pair(0, 90),
    knee_flexion=_pair(0, 120),
    foot_lift=_pair(0, 0.3),
)
"""Random working postures within typical ranges of motion."""

yaws = _angle(-180, 180)
shifts = st.tuples(_angle(-5, 5), _angle(-5, 5), _angle(-0.5, 0.5))
