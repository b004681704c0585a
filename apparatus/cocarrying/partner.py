"""The virtual human partner of the simulated seed-001 co-carrying study.

Seed 001 (Sec. III-B.3) has six subjects (height 1.70 ± 0.18 m, arm 0.54 ± 0.09 m) carry a
box with the robot; on the way they stand on a brick and then step back behind obstacle 1
(5-12.5 s, Figs 6 and 8); in EIB-C obstacles 2 and 3 block the robot's base and the
subjects pull the box along +x (up to ~40 N) and lift it (~20 N along +z at 12-16 s,
Fig. 10). This module is that subject, as a small behavioural model that drives the
simulation through the box handle and nothing else.

Frames. World frame of the demonstration (z up). The partner stands across the box from
the robot, at larger x, facing -x: its sagittal plane is the world xz plane, its forward
axis is -x and its right is +y. The sagittal model is seed 001's (Fig. 2b): pelvis
origin, trunk l_t = pelvis -> shoulder, upper arm l_u, forearm l_f (lengths from
:func:`apparatus.body.anthropometry.dimensions`, as :class:`SegmentLengths.from_subject`),
back, shoulder and elbow flexion q = (q1, q2, q3), positive in flexion. In pelvis
coordinates (u forward, w up) the wrist is::

    S = l_t (sin q1, cos q1)
    E = S + l_u (sin(q2 - q1), -cos(q2 - q1))
    W = E + l_f (sin(q2 - q1 + q3), -cos(q2 - q1 + q3))

which is eq 10 of the seed mapped to the xoz plane (:func:`planar_wrist` equals
:func:`apparatus.ergonomics.gamma.wrist_position`; a test checks it).

Model, per 2 ms tick (all documented choices of this project, not the seed's):

1. **Posture (own IK).** The right hand grips the handle, so the wrist is at the handle.
   Given the pelvis, the handle in pelvis coordinates (u, w) fixes two of the three
   angles; the third is chosen by a preference cost
   ``C(q) = sum_i w_i (q_i - q_pref,i)^2 + w_lock (q_lock - q3)_+^2 + w_reach (shortfall / 1 cm)^2``
   (the middle term: people avoid locking the elbow straight; it also keeps the optimum off
   the reach boundary, where q3(q1) has a square-root singularity) over the back angle q1 (the 2-link arm is solved in closed form, elbow flexing forward). The
   minimum is found by a grid at reset and then followed by one safeguarded Newton step
   per tick from the previous solution (deterministic). If the handle is out of reach
   the arm points straight at it and ``reach_error_m`` says by how much.
2. **Stance.** The partner walks with the box: its pelvis follows the handle *as it saw
   it one reaction delay ago* (first order, ``walk_time_constant_s`` along y,
   ``stance_time_constant_s`` along x), keeping the right shoulder's sagittal plane on
   the handle (pelvis y = handle y - shoulder width / 2) and its preferred reach d
   (pelvis -> handle along its forward axis; d_pref = the reach of its preferred posture).
   The pelvis height is the standing hip height (0.530 H), plus the brick, minus a squat:
   the complied squat (item 4) and a *reach squat* — when the handle is too low to reach
   with the back flexed at most ``squat_back_flexion_deg``, the partner bends its knees by
   the missing height (first order, ``stance_time_constant_s``, at most
   ``max_reach_squat_m``), as one does to pick a box off a low table.
3. **Course.** Brick: between ``brick_on_s`` and ``brick_off_s`` the partner stands on a
   ``brick_height_m`` brick (minimum-jerk steps of ``step_duration_s``). Obstacle 1: from
   ``step_back_start_s`` the partner steps back (+x, away from the robot) by
   ``step_back_m`` over the window to ``step_back_end_s`` and then stays behind that
   line (pelvis x >= line) for the rest of the trial. Event times carry a per-trial jitter.
4. **Compliance with the ergonomic force.** The partner takes F_ergo (what the robot uses
   to guide it, given in the world frame) as advice to move its body so that the wrist
   goes the way F_ergo points: its reach changes by ``dd/dt = c F_fwd`` and it squats
   (bends its knees, up to ``max_squat_m``; it can rise ``max_rise_m``) by ``ds/dt =
   -c F_up``, where F_fwd, F_up are F_ergo along its forward and up axes and c is its
   *compliance gain* [m/(N s)]; both relax to 0 with ``habit_time_constant_s`` when the
   advice stops. The robot meanwhile moves the handle by the admittance (eqs 18-22), so
   both sides reduce e. With c = 0 the partner ignores the advice.
5. **Hand force (what the F/T sensor reads).** The partner's hand is an impedance: it
   holds the handle where it expected it one reaction delay ago, ``F = K_h (handle(t -
   delay) - handle(t))`` (a small drag when the robot leads), plus, only when the course
   has obstacles 2 and 3 (EIB-C), voluntary forces: it watches the robot base and, when
   the base's footprint (looked ahead ``look_ahead_m`` along +y) comes within
   ``clearance_m`` of an obstacle, pulls the box along +x with up to its *pull strength*
   (linear in the clearance deficit over ``pull_ramp_m``); in the lift window it lifts
   with ``lift_fraction`` of its pull strength along +z. Voluntary forces rise and fall
   with ``force_time_constant_s`` after the reaction delay; the total is capped at
   ``hand_force_limit_n``. The station applies this force at the ``partner_handle`` site
   (``xfrc_applied``); F_inter is then read back from the simulated wrist F/T sensor.

Traits (sampled per subject at enrolment, :func:`sample_traits`): preferred posture
q_pref [deg], compliance gain c [m/(N s)], pull strength [N], reaction delay [s].

Indices: ``gamma_i = |q_i - q_d,i| / (q_max,i - q_d,i)`` (eq 11), ``gamma_max`` (eq 12) and
``e = W(q_d) - W(q)`` (eq 13), computed here in closed form for speed (tests compare with
:mod:`apparatus.ergonomics.gamma`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, NamedTuple

import numpy as np
from pydantic import Field, model_validator

from apparatus.body.anthropometry import BodyDimensions, dimensions
from apparatus.body.kinematics import INDEX, N_POSE, body_points
from apparatus.ergonomics.gamma import ErgoIndexConfig
from apparatus.errors import ApparatusError
from apparatus.interface import Params, Subject

Vec3 = tuple[float, float, float]
NonNegative = Annotated[float, Field(ge=0)]
Positive = Annotated[float, Field(gt=0)]

BACK_RANGE_DEG = (-30.0, 90.0)
"""Back flexion the IK may use [deg] (extension to full flexion)."""
SHOULDER_RANGE_DEG = (-60.0, 180.0)
"""Shoulder flexion range [deg]; outside it the IK cost rises steeply."""
_GRID_STEP_DEG = 1.0
_NEWTON_STEP_DEG = 0.25
_MAX_STEP_DEG = 4.0
_REACH_SCALE_M = 0.01
_LIMIT_WEIGHT = 100.0
_DEG = 180.0 / math.pi
_NEAR_STRAIGHT_RAD = math.radians(10.0)
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_GOLDEN_ITERATIONS = 14  # 8 deg bracket -> 0.01 deg


class PartnerError(ApparatusError):
    """Bad partner parameters, traits or inputs."""


class Obstacle(Params):
    """An axis-aligned floor rectangle the robot's base must not enter [m, world frame]."""

    x_min: float = Field(..., description="near edge along x [m]")
    x_max: float = Field(..., description="far edge along x [m]")
    y_min: float = Field(..., description="near edge along y [m]")
    y_max: float = Field(..., description="far edge along y [m]")

    @model_validator(mode="after")
    def _ordered(self) -> Obstacle:
        if not (self.x_min < self.x_max and self.y_min < self.y_max):
            raise ValueError(f"obstacle edges must be ordered: x {self.x_min}..{self.x_max}, y {self.y_min}..{self.y_max}")
        return self


class CourseParams(Params):
    """The co-carrying course of seed 001 (Figs 6, 8): brick, obstacle 1, obstacles 2 and 3.

    Times are trial times [s]; the defaults follow the seed's 5-12.5 s brick/step-back
    episode and its 12-16 s lift. Obstacle rectangles are in the demonstration's world
    frame; the defaults lie beside the robot base's nominal path (behind it, at -x) and
    overlap its back edge by 0.05-0.15 m: obstacle 2 is in view (within the look-ahead)
    from the start and reached at ~8 s, obstacle 3 is passed at ~11-16 s.
    """

    brick_on_s: float = Field(5.0, ge=0, description="when the partner steps onto the brick [s]")
    brick_off_s: float = Field(9.0, ge=0, description="when it steps down again [s]")
    brick_height_m: float = Field(0.12, ge=0, le=0.3, description="brick height (seed: raised ~0.1-0.15 m) [m]")
    step_duration_s: float = Field(0.6, gt=0, le=3, description="duration of stepping up or down [s]")
    step_back_start_s: float = Field(9.5, ge=0, description="start of the step back behind obstacle 1 [s]")
    step_back_end_s: float = Field(12.5, ge=0, description="end of the step back (seed: 12.5 s) [s]")
    step_back_m: float = Field(0.25, ge=0, le=1.0, description="how far behind its stance the partner must stay [m]")
    timing_jitter_s: float = Field(0.15, ge=0, le=1.0, description="SD of the per-trial jitter of each event time [s]")
    obstacles: tuple[Obstacle, ...] = Field(
        (
            Obstacle(x_min=-1.50, x_max=-0.95, y_min=0.90, y_max=1.20),
            Obstacle(x_min=-1.50, x_max=-0.95, y_min=1.50, y_max=1.80),
        ),
        description="obstacles 2 and 3 (present only when a condition switches them on)",
    )
    clearance_m: float = Field(0.10, ge=0, le=1, description="clearance the partner wants between base and obstacle [m]")
    look_ahead_m: float = Field(0.5, ge=0, le=3, description="how far ahead (+y) the partner checks the base's path [m]")
    pull_ramp_m: float = Field(0.05, gt=0, le=1, description="clearance deficit at which the pull saturates [m]")
    lift_start_s: float = Field(12.0, ge=0, description="start of the lift in the cluttered course (seed Fig. 10) [s]")
    lift_end_s: float = Field(16.0, ge=0, description="end of the lift [s]")

    @model_validator(mode="after")
    def _ordered_times(self) -> CourseParams:
        pairs = (("brick_on_s", "brick_off_s"), ("step_back_start_s", "step_back_end_s"), ("lift_start_s", "lift_end_s"))
        for a, b in pairs:
            if getattr(self, a) >= getattr(self, b):
                raise ValueError(f"{a}={getattr(self, a)} must be before {b}={getattr(self, b)}")
        return self


class PartnerParams(Params):
    """Population of virtual partners: trait distributions and fixed behaviour constants."""

    preferred_posture_mean_deg: Vec3 = Field(
        (6.0, 10.0, 60.0), description="population mean of the preferred back, shoulder, elbow flexion [deg]"
    )
    preferred_posture_sd_deg: tuple[NonNegative, NonNegative, NonNegative] = Field(
        (3.0, 6.0, 12.0), description="population SD of the preferred posture [deg] (draws clipped to +-2 SD)"
    )
    posture_weights: tuple[Positive, Positive, Positive] = Field(
        (4.0, 1.0, 0.25), description="IK preference weights of back, shoulder, elbow deviations [1/deg^2]"
    )
    elbow_lock_deg: float = Field(
        15.0, ge=0, le=90, description="elbow flexion below which the IK adds a lock-aversion cost [deg]"
    )
    elbow_lock_weight: float = Field(20.0, ge=0, description="weight of (elbow_lock - q3)^2 below elbow_lock [1/deg^2]")
    reach_weight: float = Field(
        1e6, gt=0, description="IK cost of a 1 cm reach shortfall, in units of 1 deg^2 of preference cost [1]"
    )
    compliance_gain_range: tuple[NonNegative, NonNegative] = Field(
        (0.002, 0.008), description="uniform range of the compliance gain c [m/(N s)]"
    )
    pull_strength_mean_n: float = Field(40.0, ge=0, le=200, description="mean voluntary pull strength (seed Fig. 10: ~40 N) [N]")
    pull_strength_sd_n: float = Field(4.0, ge=0, le=50, description="SD of the pull strength [N] (clipped to +-2 SD)")
    lift_fraction: float = Field(0.5, ge=0, le=2, description="lift force / pull strength (seed Fig. 10: 20 N vs 40 N) [1]")
    reaction_delay_range_s: tuple[NonNegative, NonNegative] = Field(
        (0.15, 0.35), description="uniform range of the reaction delay [s]"
    )
    walk_time_constant_s: float = Field(0.25, gt=0, le=5, description="lag of walking after the box along y [s]")
    stance_time_constant_s: float = Field(0.5, gt=0, le=5, description="lag of the stance distance along x [s]")
    max_walk_speed_m_s: float = Field(1.5, gt=0, le=5, description="pelvis speed limit per axis [m/s]")
    habit_time_constant_s: float = Field(30.0, gt=0, description="relaxation of the complied stance back to the habit [s]")
    max_reach_change_m: float = Field(0.4, ge=0, le=1, description="largest complied change of the reach [m]")
    max_squat_m: float = Field(0.10, ge=0, le=0.4, description="deepest complied squat (pelvis lowered) [m]")
    max_rise_m: float = Field(0.02, ge=0, le=0.1, description="highest complied rise (on the toes) [m]")
    squat_back_flexion_deg: float = Field(
        60.0, ge=0, le=90, description="back flexion beyond which the partner bends its knees to reach a low handle [deg]"
    )
    max_reach_squat_m: float = Field(0.35, ge=0, le=0.6, description="deepest squat to reach a low handle [m]")
    hand_stiffness_n_per_m: float = Field(150.0, ge=0, le=5000, description="K_h of the hand's follow impedance [N/m]")
    force_time_constant_s: float = Field(0.25, gt=0, le=5, description="rise/fall time of voluntary forces [s]")
    hand_force_limit_n: float = Field(80.0, gt=0, le=500, description="cap on the total hand force [N]")
    rate_hz: float = Field(500.0, gt=0, le=10_000, description="update rate 1/dt [Hz]")

    @model_validator(mode="after")
    def _ranges(self) -> PartnerParams:
        for name in ("compliance_gain_range", "reaction_delay_range_s"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name}: lower {lo} above upper {hi}")
        return self


@dataclass(frozen=True)
class PartnerTraits:
    """One partner's individual traits (sampled once, stored as participant attributes).

    Attributes:
        preferred_posture_deg: habitual back, shoulder, elbow flexion (3,) [deg].
        compliance_gain: c of the compliance model [m/(N s)].
        pull_strength_n: largest voluntary pull [N].
        reaction_delay_s: delay of walking, stance and voluntary forces [s].
    """

    preferred_posture_deg: Vec3
    compliance_gain: float
    pull_strength_n: float
    reaction_delay_s: float

    def as_attributes(self) -> dict[str, float]:
        """Traits as flat participant attributes (names carry units)."""
        q1, q2, q3 = self.preferred_posture_deg
        return {
            "partner_preferred_back_deg": q1,
            "partner_preferred_shoulder_deg": q2,
            "partner_preferred_elbow_deg": q3,
            "partner_compliance_gain_m_per_n_s": self.compliance_gain,
            "partner_pull_strength_n": self.pull_strength_n,
            "partner_reaction_delay_s": self.reaction_delay_s,
        }


def sample_traits(params: PartnerParams, rng: np.random.Generator) -> PartnerTraits:
    """Draw one partner's traits; four draws in a fixed order (same generator -> same traits)."""
    mean = np.asarray(params.preferred_posture_mean_deg)
    sd = np.asarray(params.preferred_posture_sd_deg)
    posture = mean + sd * np.clip(rng.standard_normal(3), -2.0, 2.0)
    compliance = float(rng.uniform(*params.compliance_gain_range))
    pull = params.pull_strength_mean_n + params.pull_strength_sd_n * float(np.clip(rng.standard_normal(), -2.0, 2.0))
    delay = float(rng.uniform(*params.reaction_delay_range_s))
    return PartnerTraits(
        preferred_posture_deg=(float(posture[0]), float(posture[1]), float(posture[2])),
        compliance_gain=compliance,
        pull_strength_n=max(pull, 0.0),
        reaction_delay_s=delay,
    )


@dataclass(frozen=True)
class CourseTiming:
    """One trial's event times [s] (the course's times plus that trial's jitter)."""

    brick_on_s: float
    brick_off_s: float
    step_back_start_s: float
    step_back_end_s: float
    lift_start_s: float
    lift_end_s: float

    @classmethod
    def draw(cls, course: CourseParams, rng: np.random.Generator | None) -> CourseTiming:
        """Course times with an independent N(0, jitter) per event (order kept); None: no jitter."""
        names = ("brick_on_s", "brick_off_s", "step_back_start_s", "step_back_end_s", "lift_start_s", "lift_end_s")
        times = np.array([getattr(course, n) for n in names])
        if rng is not None and course.timing_jitter_s > 0:
            times = times + course.timing_jitter_s * rng.standard_normal(times.shape[0])
        times = np.maximum(times, 0.0)
        for i in (1, 3, 5):  # each window keeps a positive length
            times[i] = max(times[i], times[i - 1] + 0.5)
        return cls(*(float(t) for t in times))


class PartnerPosture(NamedTuple):
    """What the partner's posture is at one instant.

    Attributes:
        q_deg: back, shoulder, elbow flexion (3,) [deg].
        gamma: eq 11 per joint (3,) [1].
        gamma_max: eq 12 [1].
        e_world: eq 13's wrist displacement to the most ergonomic wrist, world frame (3,) [m].
        reach_error_m: distance from the wrist to the handle in the sagittal plane [m] (0 when reachable).
    """

    q_deg: tuple[float, float, float]
    gamma: tuple[float, float, float]
    gamma_max: float
    e_world: tuple[float, float, float]
    reach_error_m: float


def planar_wrist(q_rad: tuple[float, float, float], trunk: float, upper_arm: float, forearm: float) -> tuple[float, float]:
    """Wrist (u forward, w up) [m] in the pelvis frame at angles q (3,) [rad] (seed eq 10 in the xoz plane)."""
    q1, q2, q3 = q_rad
    a_u = q2 - q1
    a_f = a_u + q3
    return (
        trunk * math.sin(q1) + upper_arm * math.sin(a_u) + forearm * math.sin(a_f),
        trunk * math.cos(q1) - upper_arm * math.cos(a_u) - forearm * math.cos(a_f),
    )


def footprint_overlap(
    obstacles: tuple[Obstacle, ...],
    base: tuple[float, float, float],
    size_m: tuple[float, float],
    look_ahead_m: float = 0.0,
    clearance_m: float = 0.0,
) -> float:
    """Depth [m] by which the robot base's back (-x) edge is within ``clearance_m`` of an obstacle's far (+x) edge.

    The footprint is the axis-aligned bound of the base box (``size_m`` = x length, y
    width) at pose ``base`` = (x [m], y [m], yaw [rad]), stretched ``look_ahead_m`` along
    +y (the course direction); only obstacles it overlaps along y count. With zero look-ahead
    and clearance this is the base's intrusion into the obstacles; 0 when clear.
    """
    rects = tuple((ob.x_min, ob.x_max, ob.y_min, ob.y_max) for ob in obstacles)
    return _overlap(rects, base, size_m, look_ahead_m, clearance_m)


def _overlap(
    rects: tuple[tuple[float, float, float, float], ...],
    base: tuple[float, float, float],
    size_m: tuple[float, float],
    look_ahead_m: float,
    clearance_m: float,
) -> float:
    """:func:`footprint_overlap` on plain (x_min, x_max, y_min, y_max) tuples (the per-tick path)."""
    bx, by, yaw = base
    length, width = size_m
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    hx = 0.5 * (c * length + s * width)
    hy = 0.5 * (s * length + c * width)
    y_lo, y_hi = by - hy, by + hy + look_ahead_m
    back = bx - hx
    worst = 0.0
    for x_min, x_max, y_min, y_max in rects:
        if y_max < y_lo or y_min > y_hi or x_min > bx + hx:
            continue
        depth = x_max + clearance_m - back
        if depth > worst:
            worst = depth
    return worst


def _min_jerk(u: float) -> float:
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return 1.0
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def _preference_cost(
    trunk: float, upper_arm: float, forearm: float, preferred: tuple[float, float, float],
    weights: tuple[float, float, float], reach_weight: float, shoulder_range: tuple[float, float],
    elbow_lock: float = 0.0, elbow_lock_weight: float = 0.0,
):
    """The IK's cost C(q1) and arm as a closure over one body (the hot loop avoids attribute look-ups).

    Returns ``cost(q1, u, w) -> (C, q2, q3, shortfall)``: the 2-link arm reaching (u, w)
    [m] from the shoulder at back angle q1 [rad] in closed form (elbow flexing forward;
    straight towards the target when out of reach), and its preference cost.
    """
    sin, cos, sqrt, atan2, acos, pi = math.sin, math.cos, math.sqrt, math.atan2, math.acos, math.pi
    lt, lu, lf = trunk, upper_arm, forearm
    reach, fold = lu + lf, abs(lu - lf)
    lu2, lf2 = lu * lu, lf * lf
    inv_elbow = 1.0 / (2.0 * lu * lf)
    p1, p2, p3 = preferred
    w1, w2, w3 = weights
    lo, hi = shoulder_range
    w_limit = _LIMIT_WEIGHT * w2

    def cost(q1: float, u: float, w: float) -> tuple[float, float, float, float]:
        dx = u - lt * sin(q1)
        dz = w - lt * cos(q1)
        r2 = dx * dx + dz * dz
        r = sqrt(r2)
        phi = atan2(dx, -dz)
        if r >= reach:
            q2, q3, short = phi + q1, 0.0, r - reach
        elif r <= fold:
            q2, q3, short = phi + q1, pi, fold - r
        else:
            c3 = (lu2 + lf2 - r2) * inv_elbow
            cb = (lu2 + r2 - lf2) / (2.0 * lu * r)
            q3 = pi - acos(-1.0 if c3 < -1.0 else (1.0 if c3 > 1.0 else c3))
            q2 = phi - acos(-1.0 if cb < -1.0 else (1.0 if cb > 1.0 else cb)) + q1
            short = 0.0
        d1, d2, d3 = q1 - p1, q2 - p2, q3 - p3
        c = w1 * d1 * d1 + w2 * d2 * d2 + w3 * d3 * d3 + reach_weight * short * short
        if q3 < elbow_lock:
            c += elbow_lock_weight * (elbow_lock - q3) ** 2
        if q2 < lo:
            c += w_limit * (lo - q2) ** 2
        elif q2 > hi:
            c += w_limit * (q2 - hi) ** 2
        return c, q2, q3, short

    return cost


class VirtualPartner:
    """One partner in one trial: posture by IK, stance, compliance and hand force.

    Args:
        body: the partner's dimensions (from the Subject's height and arm length).
        traits: its individual traits.
        params: population constants (time constants, gains, limits).
        course: the course (brick, obstacle 1, obstacles 2 and 3).
        timing: this trial's event times.
        obstacles_on: whether obstacles 2 and 3 are in the course (EIB-C); voluntary
            pulls and the lift happen only then.
        index: the ergonomic-index parameters (q_d, q_max, clipping).

    Call :meth:`reset` once, then per tick :meth:`observe` (posture at the current
    handle) and :meth:`update` (advance by dt; returns the hand force to apply).
    """

    def __init__(
        self,
        body: BodyDimensions,
        traits: PartnerTraits,
        params: PartnerParams,
        course: CourseParams,
        timing: CourseTiming,
        obstacles_on: bool,
        index: ErgoIndexConfig | None = None,
    ) -> None:
        self.body = body
        self.traits = traits
        self.params = params
        self.course = course
        self.timing = timing
        self.obstacles_on = bool(obstacles_on)
        self.index = index or ErgoIndexConfig()
        self.dt = 1.0 / params.rate_hz
        self.trunk = body.pelvis_to_thorax
        self.upper_arm = body.upper_arm
        self.forearm = body.forearm
        self.hip_height = body.standing_hip_height
        self.half_shoulder = 0.5 * body.shoulder_width
        self._reach = self.upper_arm + self.forearm
        self._fold = abs(self.upper_arm - self.forearm)
        self._pref = tuple(math.radians(v) for v in traits.preferred_posture_deg)
        w = params.posture_weights
        deg2 = (180.0 / math.pi) ** 2
        self._w = (w[0] * deg2, w[1] * deg2, w[2] * deg2)
        self._w_reach = params.reach_weight / _REACH_SCALE_M**2
        self._back_lo, self._back_hi = (math.radians(v) for v in BACK_RANGE_DEG)
        self._sh_lo, self._sh_hi = (math.radians(v) for v in SHOULDER_RANGE_DEG)
        self._q_d = tuple(math.radians(v) for v in self.index.q_d_deg)
        self._gamma_scale = tuple(math.radians(m - d) for m, d in zip(self.index.q_max_deg, self.index.q_d_deg))
        self._clip = self.index.clip
        self._ergo_wrist = planar_wrist(self._q_d, self.trunk, self.upper_arm, self.forearm)
        self.preferred_reach_m = planar_wrist(self._pref, self.trunk, self.upper_arm, self.forearm)[0]
        self._cost = _preference_cost(
            self.trunk, self.upper_arm, self.forearm, self._pref, self._w, self._w_reach, (self._sh_lo, self._sh_hi),
            math.radians(params.elbow_lock_deg), params.elbow_lock_weight * deg2,
        )
        self._h = math.radians(_NEWTON_STEP_DEG)
        self._max_step = math.radians(_MAX_STEP_DEG)
        self.base_size_m: tuple[float, float] = (0.98, 0.72)
        """Footprint (x length, y width) [m] of the robot base the partner watches; set by the station."""
        self._delay_ticks = max(0, int(round(traits.reaction_delay_s / self.dt)))
        dt = self.dt
        self._compliance_dt = traits.compliance_gain * dt
        self._relax = dt / params.habit_time_constant_s
        self._squat_lo, self._squat_hi = -params.max_squat_m, params.max_rise_m
        self._vmax = params.max_walk_speed_m_s * dt
        self._k_stance = min(1.0, dt / params.stance_time_constant_s)
        self._k_walk = min(1.0, dt / params.walk_time_constant_s)
        self._k_force = min(1.0, dt / params.force_time_constant_s)
        self._lift_n = params.lift_fraction * traits.pull_strength_n
        self._hand_stiffness = params.hand_stiffness_n_per_m
        self._force_limit = params.hand_force_limit_n
        self._rects = tuple((ob.x_min, ob.x_max, ob.y_min, ob.y_max) for ob in course.obstacles)
        self._look_ahead, self._clearance = course.look_ahead_m, course.clearance_m
        self._pull_ramp = course.pull_ramp_m
        q = math.radians(params.squat_back_flexion_deg)
        self._squat_shoulder = (self.trunk * math.sin(q), self.trunk * math.cos(q))
        # Plain floats of the models read every tick (attribute chains cost in the 500 Hz loop).
        self._reach2 = self._reach * self._reach
        self._max_reach_squat = params.max_reach_squat_m
        self._max_reach_change = params.max_reach_change_m
        self._pull_n = traits.pull_strength_n
        self._delay_s = traits.reaction_delay_s
        self._step_back_start = timing.step_back_start_s
        self._lift_window = (timing.lift_start_s, timing.lift_end_s)
        self._brick_on = timing.brick_on_s
        self._brick_done = timing.brick_off_s + course.step_duration_s
        self._ready = False

    # ------------------------------------------------------------------ set-up

    def reset(self, handle: np.ndarray) -> None:
        """Start the trial at time 0 at rest, in the preferred stance for the handle (3,) [m]."""
        h = np.asarray(handle, dtype=float)
        if h.shape != (3,) or not np.all(np.isfinite(h)):
            raise PartnerError(f"handle must be a finite (3,) position, got {h!r}")
        hx, hy, hz = (float(v) for v in h)
        self.time = 0.0
        self.pelvis = [hx + self.preferred_reach_m, hy - self.half_shoulder, self.hip_height]
        self.reach_change_m = 0.0
        self.squat_m = 0.0
        self.reach_squat_m = self._reach_drop(hx, hz)
        self.pelvis[2] = self.hip_height - self.reach_squat_m
        self.voluntary = [0.0, 0.0, 0.0]
        self.hand_force = (0.0, 0.0, 0.0)
        self.step_back_line: float | None = None
        self._step_back_from = 0.0
        self._seen = [(hx, hy, hz, 0.0)] * (self._delay_ticks + 1)
        self._seen_index = 0
        u, w = self._target(hx, hz)
        self._q1 = self._grid_q1(u, w)
        q2, q3, _ = self._arm(self._q1, u, w)
        self.q = (self._q1, q2, q3)
        self._ready = True

    # ------------------------------------------------------------------ course

    def brick_offset(self, t: float) -> float:
        """Height of the brick under the partner at time t [m] (0 off the brick)."""
        if t <= self._brick_on or t >= self._brick_done:
            return 0.0
        c, tm = self.course, self.timing
        d = c.step_duration_s
        return c.brick_height_m * (_min_jerk((t - tm.brick_on_s) / d) - _min_jerk((t - tm.brick_off_s) / d))

    def _line(self, t: float) -> float | None:
        tm = self.timing
        if t < tm.step_back_start_s:
            return None
        if self.step_back_line is None:
            self._step_back_from = self.pelvis[0]
            self.step_back_line = self._step_back_from + self.course.step_back_m
        u = (t - tm.step_back_start_s) / (tm.step_back_end_s - tm.step_back_start_s)
        return self._step_back_from + self.course.step_back_m * _min_jerk(u)

    def _reach_drop(self, hx: float, hz: float, brick: float = 0.0) -> float:
        """Knee bend [m] (>= 0) that brings a low handle into reach with the back at the squat flexion.

        ``brick``: height of the brick under the partner now [m].
        """
        u = self.pelvis[0] - hx
        w = hz - (self.hip_height + brick)
        sx, sz = self._squat_shoulder
        dx = u - sx
        reach2 = self._reach2
        if dx * dx >= reach2:
            return self._max_reach_squat if w < sz else 0.0
        lowest = sz - math.sqrt(reach2 - dx * dx)
        drop = lowest - w
        return 0.0 if drop <= 0.0 else min(drop, self._max_reach_squat)

    # ------------------------------------------------------------------ posture

    def _target(self, hx: float, hz: float) -> tuple[float, float]:
        """Handle in the pelvis sagittal frame: (forward = -x, up) [m]."""
        return self.pelvis[0] - hx, hz - self.pelvis[2]

    def _arm(self, q1: float, u: float, w: float) -> tuple[float, float, float]:
        """Closed-form 2-link arm for back angle q1: (q2, q3, shortfall) [rad, rad, m]."""
        return self._cost(q1, u, w)[1:]

    def _grid_q1(self, u: float, w: float) -> float:
        """Global minimum of the preference cost over the back angle (1 deg grid, then Newton)."""
        step = math.radians(_GRID_STEP_DEG)
        n = int(round((self._back_hi - self._back_lo) / step))
        best, best_cost = self._back_lo, math.inf
        for k in range(n + 1):
            q1 = self._back_lo + k * step
            c = self._cost(q1, u, w)[0]
            if c < best_cost:
                best, best_cost = q1, c
        return self._golden(best - step, best + step, u, w)[0]

    def _newton(self, q1: float, u: float, w: float) -> tuple[float, float, float, float]:
        """One safeguarded Newton step on the preference cost (central differences, step <= 4 deg).

        Returns the new back angle and its arm (q1, q2, q3, shortfall). The result is the
        Newton point if it lowers the cost, else the best of the three probes, so the cost
        never rises; at most four cost evaluations. If a long Newton step fails (the cost is
        far from quadratic, e.g. at the reach boundary), and near full arm extension (a probe out of
        reach or with the elbow within ``_NEAR_STRAIGHT_RAD`` of straight) q3(q1) has a
        square-root singularity that finite differences cannot follow; there a golden-section
        search over +-``_MAX_STEP_DEG`` is used instead (:meth:`_golden`).
        """
        h = self._h
        lo, hi = self._back_lo, self._back_hi
        cost = self._cost
        here = cost(q1, u, w)
        plus = cost(q1 + h, u, w) if q1 + h <= hi else here
        minus = cost(q1 - h, u, w) if q1 - h >= lo else here
        near = _NEAR_STRAIGHT_RAD
        if here[2] < near or plus[2] < near or minus[2] < near:
            return self._golden(q1 - self._max_step, q1 + self._max_step, u, w)
        c0, cp, cm = here[0], plus[0], minus[0]
        grad = (cp - cm) / (2.0 * h)
        curv = (cp - 2.0 * c0 + cm) / (h * h)
        max_step = self._max_step
        step = -grad / curv if curv > 0.0 else (-max_step if grad > 0.0 else max_step)
        step = max(-max_step, min(max_step, step))
        best_q, best = q1, here
        if cp < best[0]:
            best_q, best = q1 + h, plus
        if cm < best[0]:
            best_q, best = q1 - h, minus
        if abs(step) > 1e-9:
            cand = max(lo, min(hi, q1 + step))
            trial = cost(cand, u, w)
            if trial[0] <= best[0]:
                best_q, best = cand, trial
            elif abs(step) > 2.0 * h:  # the cost is far from quadratic here (the reach cliff)
                return self._golden(q1 - max_step, q1 + max_step, u, w)
        return best_q, best[1], best[2], best[3]

    def _golden(self, a: float, b: float, u: float, w: float) -> tuple[float, float, float, float]:
        """Golden-section minimum of the preference cost over back angles [a, b] (clipped to the range) [rad]."""
        a, b = max(a, self._back_lo), min(b, self._back_hi)
        cost = self._cost
        r = _GOLDEN
        x1, x2 = b - r * (b - a), a + r * (b - a)
        f1, f2 = cost(x1, u, w)[0], cost(x2, u, w)[0]
        for _ in range(_GOLDEN_ITERATIONS):
            if f1 <= f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - r * (b - a)
                f1 = cost(x1, u, w)[0]
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + r * (b - a)
                f2 = cost(x2, u, w)[0]
        q1 = x1 if f1 <= f2 else x2
        _, q2, q3, short = cost(q1, u, w)
        return q1, q2, q3, short

    def observe(self, handle: np.ndarray) -> PartnerPosture:
        """Posture, ergonomic index and wrist displacement with the hand on the handle (3,) [m]."""
        if not self._ready:
            raise PartnerError("call reset() before observe()")
        hx, _, hz = np.asarray(handle, dtype=float).tolist()
        u = self.pelvis[0] - hx
        w = hz - self.pelvis[2]
        q1, q2, q3, short = self._newton(self._q1, u, w)
        self._q1 = q1
        self.q = (q1, q2, q3)
        a_u = q2 - q1
        a_f = a_u + q3
        lt, lu, lf = self.trunk, self.upper_arm, self.forearm
        sin, cos = math.sin, math.cos
        wu = lt * sin(q1) + lu * sin(a_u) + lf * sin(a_f)
        ww = lt * cos(q1) - lu * cos(a_u) - lf * cos(a_f)
        ergo = self._ergo_wrist
        qd, sc = self._q_d, self._gamma_scale
        g1, g2, g3 = abs(q1 - qd[0]) / sc[0], abs(q2 - qd[1]) / sc[1], abs(q3 - qd[2]) / sc[2]
        if self._clip:
            g1, g2, g3 = min(g1, 1.0), min(g2, 1.0), min(g3, 1.0)
        top = g1 if g1 > g2 else g2
        return PartnerPosture(
            (q1 * _DEG, q2 * _DEG, q3 * _DEG), (g1, g2, g3), g3 if g3 > top else top, (wu - ergo[0], 0.0, ergo[1] - ww), short
        )

    # ------------------------------------------------------------------ dynamics

    def base_clearance_deficit(self, base: tuple[float, float, float]) -> float:
        """How much closer [m] than ``clearance_m`` the base (x, y, yaw) comes to an obstacle, looking ahead (0 if clear)."""
        if not self.obstacles_on:
            return 0.0
        return _overlap(self._rects, base, self.base_size_m, self._look_ahead, self._clearance)

    def update(self, handle: np.ndarray, base: tuple[float, float, float], f_ergo: tuple[float, float, float]) -> tuple[float, float, float]:
        """Advance one tick: perception, compliance, stance, hand force.

        Args:
            handle: handle position now (3,) [m].
            base: robot base pose (x [m], y [m], yaw [rad]) now.
            f_ergo: the ergonomic force the robot applies now, world frame (3,) [N] (zeros in NA).

        Returns:
            The hand force on the handle for the next step, world frame (3,) [N].
        """
        if not self._ready:
            raise PartnerError("call reset() before update()")
        hx, hy, hz = np.asarray(handle, dtype=float).tolist()
        obstacles_on = self.obstacles_on
        deficit = _overlap(self._rects, base, self.base_size_m, self._look_ahead, self._clearance) if obstacles_on else 0.0
        # Ring buffer of what the partner perceived: the oldest entry is one delay old.
        seen, i = self._seen, self._seen_index
        seen[i] = (hx, hy, hz, deficit)
        i = i + 1 if i + 1 < len(seen) else 0
        self._seen_index = i
        sx, sy, sz, seen_deficit = seen[i]
        t, dt = self.time, self.dt

        # Compliance: move the body so that the wrist goes where F_ergo points.
        gain = self._compliance_dt
        relax = self._relax
        lim = self._max_reach_change
        reach = self.reach_change_m * (1.0 - relax) - gain * float(f_ergo[0])
        self.reach_change_m = -lim if reach < -lim else (lim if reach > lim else reach)
        squat = self.squat_m * (1.0 - relax) - gain * float(f_ergo[2])
        self.squat_m = self._squat_lo if squat < self._squat_lo else (self._squat_hi if squat > self._squat_hi else squat)

        # Stance: follow the handle as seen one reaction delay ago.
        pelvis, vmax = self.pelvis, self._vmax
        target_x = sx + self.preferred_reach_m + self.reach_change_m
        line = self._line(t) if t >= self._step_back_start else None
        if line is not None and target_x < line:
            target_x = line
        step_x = (target_x - pelvis[0]) * self._k_stance
        step_y = (sy - self.half_shoulder - pelvis[1]) * self._k_walk
        pelvis[0] += -vmax if step_x < -vmax else (vmax if step_x > vmax else step_x)
        pelvis[1] += -vmax if step_y < -vmax else (vmax if step_y > vmax else step_y)
        if line is not None and pelvis[0] < line:
            pelvis[0] = line
        t_next = t + dt
        brick = 0.0 if t_next <= self._brick_on or t_next >= self._brick_done else self.brick_offset(t_next)
        self.reach_squat_m += (self._reach_drop(hx, hz, brick) - self.reach_squat_m) * self._k_stance
        pelvis[2] = self.hip_height + brick + self.squat_m - self.reach_squat_m

        # Voluntary forces (cluttered course only), through the delay and a first-order rise.
        vol = self.voluntary
        k = self._k_force
        if obstacles_on:
            target_x = self._pull_n * min(1.0, seen_deficit / self._pull_ramp)
            lag = t - self._delay_s
            lift_start, lift_end = self._lift_window
            target_z = self._lift_n if lift_start <= lag < lift_end else 0.0
            vol[0] += (target_x - vol[0]) * k
            vol[2] += (target_z - vol[2]) * k

        kh = self._hand_stiffness
        fx = kh * (sx - hx) + vol[0]
        fy = kh * (sy - hy) + vol[1]
        fz = kh * (sz - hz) + vol[2]
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        if norm > self._force_limit:
            scale = self._force_limit / norm
            fx, fy, fz = fx * scale, fy * scale, fz * scale
        self.hand_force = (fx, fy, fz)
        self.time = t_next
        return self.hand_force

    # ------------------------------------------------------------------ skeleton

    def skeleton(self) -> np.ndarray:
        """The partner's H36M skeleton (17, 3) [m], world frame, at the last observed posture.

        Built with :func:`apparatus.body.kinematics.body_points`: facing -x (yaw 180 deg),
        both arms at (q2, q3) (two hands on the handle), knees bent for the squat, lifted by
        the brick. :meth:`skeleton_state` and :func:`skeletons` give the same in batches.
        """
        return skeletons(self.body, np.array([self.skeleton_state()]))[0]

    def skeleton_state(self) -> tuple[float, float, float, float, float, float, float]:
        """What :meth:`skeleton` is drawn from, as plain floats (:data:`SKELETON_STATE`): the
        joint angles q1, q2, q3 [rad], the pelvis x, y, z [m] and the squat left by the reach [m]."""
        q1, q2, q3 = self.q
        x, y, z = self.pelvis
        return q1, q2, q3, x, y, z, self.reach_squat_m - self.squat_m


SKELETON_STATE: tuple[str, ...] = ("q1", "q2", "q3", "pelvis_x", "pelvis_y", "pelvis_z", "reach_drop")
"""The columns of :meth:`VirtualPartner.skeleton_state` (a control loop keeps them per tick
and draws the skeletons it records in one batch with :func:`skeletons`)."""


def skeletons(body: BodyDimensions, states: np.ndarray) -> np.ndarray:
    """Skeletons (n, 17, 3) [m] of the partner states (n, 7) of :meth:`VirtualPartner.skeleton_state`.

    One batched forward-kinematics call: 15 poses cost about as much as 1.5 single ones.
    """
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] != len(SKELETON_STATE):
        raise ValueError(f"skeletons: expected partner states (n, {len(SKELETON_STATE)}) {SKELETON_STATE}, got {states.shape}")
    poses = np.zeros((len(states), N_POSE))
    angles = np.degrees(states[:, :3])
    poses[:, INDEX["pelvis_x"]] = states[:, 3]
    poses[:, INDEX["pelvis_y"]] = states[:, 4]
    poses[:, INDEX["pelvis_yaw"]] = 180.0
    poses[:, INDEX["trunk_flexion"]] = angles[:, 0]
    # Legs bend so that the hip drops by the reach's squat (none when the partner squats for F_ergo).
    drop = np.maximum(states[:, 6], 0.0)
    bend = np.degrees(np.arccos(np.maximum(1.0 - drop / (body.thigh + body.shank), -1.0)))
    for side in ("right", "left"):
        poses[:, INDEX[f"{side}_shoulder_flexion"]] = angles[:, 1]
        poses[:, INDEX[f"{side}_elbow_flexion"]] = angles[:, 2]
        poses[:, INDEX[f"{side}_hip_flexion"]] = bend
        poses[:, INDEX[f"{side}_knee_flexion"]] = 2.0 * bend
    joints = body_points(body, poses).joints
    # The pelvis at the partner's height (brick, squat and rise on the toes included).
    joints[..., 2] += (states[:, 5] - joints[:, 0, 2])[:, None]
    return joints


def partner_body(subject: Subject) -> BodyDimensions:
    """The partner's dimensions from the Subject's height, mass, sex and arm length."""
    return dimensions(subject.height_m, subject.mass_kg, subject.sex, subject.arm_length_m)


__all__ = [
    "CourseParams",
    "CourseTiming",
    "Obstacle",
    "PartnerError",
    "PartnerParams",
    "PartnerPosture",
    "PartnerTraits",
    "SKELETON_STATE",
    "VirtualPartner",
    "footprint_overlap",
    "partner_body",
    "planar_wrist",
    "sample_traits",
    "skeletons",
]
