"""The virtual worker of the GOLA-HRC station: how a person stands to work at a board pose.

Given a body (:class:`~apparatus.body.anthropometry.BodyDimensions`), individual
:class:`WorkerTraits` and a :class:`BoardPose`, :func:`posture` finds the posture a worker
takes to insert wires into the board:

* both grip points at the insertion point (the board centre, ``hand_gap_m`` apart along
  the worker's left-right axis);
* eyes on the insertion point: the gaze (head forward axis pitched by the eyes) points at
  it, with the eye pitch inside the worker's eye-rotation range;
* the board face visible: the angle between the line of sight and the board normal at
  most ``max_incidence_deg``; eyes at least ``min_view_distance_m`` from the board;
* feet flat on the floor (pelvis height follows the legs), ankle dorsiflexion and
  plantarflexion within limits, centre of mass over the feet;
* the body behind the board (pelvis, spine and thorax ``trunk_clearance_m``, knees
  ``knee_clearance_m`` behind its centre) and the elbows in front of its face;
* free to step forward/back (pelvis ``x`` free) and sideways (pelvis ``y`` set to the
  board's ``y``), to squat (knee flexion) when the board is low.

Among the postures that do the task, the worker takes the one of least *discomfort*
(reported per term in :attr:`WorkerPosture.terms`): a sum of weighted squared deviations
from a neutral posture,

``D = sum_k w_k ((theta_k - theta0_k) / s_k)^2``

over trunk, neck, eye pitch, shoulder flexion / abduction / rotation, elbow, hip and knee
angles, the viewing incidence (line of sight against the board normal) and the *wrist*
angle (forearm against the insertion direction, minus the board normal), with the
neutral angles ``theta0_k`` of :data:`NEUTRAL_DEG` and reference deviations ``s_k`` of
:data:`SCALES_DEG`: a term is ``w_k`` when its angle is ``s_k`` from neutral. D is 0 at
the neutral posture; comfortable working postures score ~1-2, the seed's Fixed pose
(1.055 m, face up) ~4-6 for a 1.7 m worker, deep bending or squatting 8-12. The trait
weights ``w_k`` make the individual differences seed 000 reports: *eye-movers* keep the
neck straight and look down with their eyes, *neck-flexers* bend the neck (its Fig. 9);
*shoulder-averse* workers avoid shoulder flexion and accept neck flexion (its Fig. 10).

Modelling choices (not from the papers):

* The posture is left-right symmetric (the worker centres itself on the board by the
  free sideways step; yaw 0, facing ``+x``); trunk and neck side bend and twist are 0.
  The board normal's lateral component is ignored.
* Solved with SciPy's SLSQP on nine scaled variables (:data:`VARIABLES`) with the
  closed-form symmetric kinematics of :func:`sagittal_points`, Jacobians by one
  vectorised forward-difference batch, from deterministic warm starts (standing; also
  squatting when the board is below 0.45 H or standing fails). When no start meets
  every limit, the viewing, wrist and elbow limits become penalties (a best effort with
  the hands still on the board) and the result is flagged ``feasible=False``.
* Repetition-to-repetition variability: with an ``rng``, the neutral angles of the cost
  are perturbed by ``N(0, posture_noise_deg)`` before solving, so every repetition still
  does the task; its reported discomfort is judged against the unperturbed neutral.
* The worker-selected pose (:func:`preferred_board_pose`) solves posture and board
  height and pitch together: the worker's own optimum, which need not minimise CAP.

The task geometry, traits and board pose are defined in :mod:`apparatus.gola.worker_traits`
(its board pitch convention: 0 = face up, + towards the worker); the robot's own frame
(seed 000: ``y`` height, ``alpha`` about ``x``) must be converted to it by the caller.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
from scipy.optimize import minimize

from apparatus.body.anthropometry import MASS_FRACTIONS, BodyDimensions
from apparatus.body.kinematics import (
    COM_FOREARM,
    COM_HAND,
    COM_SHANK,
    COM_THIGH,
    COM_TRUNK,
    COM_UPPER_ARM,
    GRIP_FRACTION,
    HEEL_BEHIND_ANKLE,
    INDEX,
    N_POSE,
    BodyPose,
    body_points,
)
from apparatus.gola.worker_traits import BoardPose, BoardSearchBounds, WorkerError, WorkerTaskParams, WorkerTraits


# --------------------------------------------------------------------------- the posture problem

VARIABLES: tuple[str, ...] = (
    "pelvis_x",
    "trunk_flexion",
    "neck_flexion",
    "shoulder_flexion",
    "shoulder_abduction",
    "shoulder_rotation",
    "elbow_flexion",
    "hip_flexion",
    "knee_flexion",
)
"""Decision variables of the symmetric posture problem (arms and legs shared by both sides)."""

_VAR_SCALE = np.array([0.1, 10, 10, 10, 10, 10, 10, 10, 10], dtype=float)
_BOARD_SCALE = np.array([0.1, 10.0])
_BOUNDS_DEG = {
    "trunk_flexion": (-15.0, 90.0),
    "neck_flexion": (-25.0, 75.0),
    "shoulder_flexion": (-45.0, 170.0),
    "shoulder_abduction": (-20.0, 80.0),
    "shoulder_rotation": (-40.0, 100.0),
    "elbow_flexion": (0.0, 150.0),
    "hip_flexion": (-20.0, 110.0),
    "knee_flexion": (0.0, 140.0),
}
_STEP_BACK_M = (0.05, 1.5)  # pelvis between this far behind the board centre [m]

NEUTRAL_DEG: Mapping[str, float] = MappingProxyType({
    "trunk_flexion": 0.0,
    "neck_flexion": 0.0,
    "eye_pitch": 15.0,  # relaxed line of sight ~15 deg below the head's forward axis
    "shoulder_flexion": 0.0,
    "shoulder_abduction": 0.0,
    "shoulder_rotation": 30.0,
    "elbow_flexion": 90.0,
    "hip_flexion": 0.0,
    "knee_flexion": 0.0,
    "wrist": 30.0,  # the hand meets the board with some wrist and finger flexion
})
"""Neutral angle of each discomfort term [deg] (our choice)."""

SCALES_DEG: Mapping[str, float] = MappingProxyType({
    "trunk_flexion": 30.0,
    "neck_flexion": 25.0,
    "eye_pitch": 15.0,
    "shoulder_flexion": 45.0,
    "shoulder_abduction": 30.0,
    "shoulder_rotation": 45.0,
    "elbow_flexion": 40.0,
    "hip_flexion": 45.0,
    "knee_flexion": 45.0,
    "incidence": 35.0,
    "wrist": 35.0,
})
"""Reference deviation of each discomfort term [deg]: a term is 1 (times its weight) there."""

_NOISY = ("trunk_flexion", "neck_flexion", "eye_pitch", "shoulder_flexion", "elbow_flexion", "knee_flexion")


def _weights(traits: WorkerTraits) -> dict[str, float]:
    return {
        "trunk_flexion": traits.trunk_weight,
        "neck_flexion": traits.neck_weight,
        "eye_pitch": traits.eye_weight,
        "shoulder_flexion": traits.shoulder_weight,
        "shoulder_abduction": 0.5 * traits.shoulder_weight,
        "shoulder_rotation": 0.2,
        "elbow_flexion": 0.5,
        "hip_flexion": 0.3 * traits.knee_weight,
        "knee_flexion": traits.knee_weight,
        "incidence": traits.view_weight,
        "wrist": 1.0,
    }


def full_pose_array(x: np.ndarray, board_y: float) -> np.ndarray:
    """Expand symmetric variables ``(..., 9)`` (:data:`VARIABLES`, unscaled) to pose arrays ``(..., N_POSE)``."""
    x = np.asarray(x, dtype=float)
    q = np.zeros(x.shape[:-1] + (N_POSE,))
    q[..., INDEX["pelvis_x"]] = x[..., 0]
    q[..., INDEX["pelvis_y"]] = board_y
    q[..., INDEX["trunk_flexion"]] = x[..., 1]
    q[..., INDEX["neck_flexion"]] = x[..., 2]
    for side in ("right", "left"):
        q[..., INDEX[f"{side}_shoulder_flexion"]] = x[..., 3]
        q[..., INDEX[f"{side}_shoulder_abduction"]] = x[..., 4]
        q[..., INDEX[f"{side}_shoulder_rotation"]] = x[..., 5]
        q[..., INDEX[f"{side}_elbow_flexion"]] = x[..., 6]
        q[..., INDEX[f"{side}_hip_flexion"]] = x[..., 7]
        q[..., INDEX[f"{side}_knee_flexion"]] = x[..., 8]
    return q


class _Points(NamedTuple):
    """What the posture problem needs of a batch of symmetric postures (world frame, [m]).

    ``(m,)`` arrays for x or z components; ``(m, 3)`` for full points. The right arm stands
    for both (the left one is its mirror image about the board's ``y``).
    """

    pelvis_x: np.ndarray
    spine_x: np.ndarray
    thorax_x: np.ndarray
    knee_x: np.ndarray
    heel_x: np.ndarray
    toe_x: np.ndarray
    com_x: np.ndarray
    eye: np.ndarray  # (m, 3)
    head_forward: np.ndarray  # (m, 3)
    head_up: np.ndarray  # (m, 3)
    elbow: np.ndarray  # (m, 3) right
    grip: np.ndarray  # (m, 3) right
    forearm: np.ndarray  # (m, 3) right, unit elbow -> wrist


_TOTAL_MASS_FRACTION = sum(f * (1 if s in ("trunk", "head_neck") else 2) for s, f in MASS_FRACTIONS.items())


def _columns(*cols: np.ndarray) -> np.ndarray:
    """Stack ``(m,)`` arrays into ``(m, k)`` (cheaper than ``np.column_stack`` for small m)."""
    out = np.empty((cols[0].shape[0], len(cols)))
    for i, c in enumerate(cols):
        out[:, i] = c
    return out


def sagittal_points(dims: BodyDimensions, x: np.ndarray, board_y: float) -> _Points:
    """Closed-form kinematics of symmetric postures ``x`` (m, 9) (:data:`VARIABLES`, unscaled).

    The same geometry as :func:`~apparatus.body.kinematics.body_points` (a test checks they
    agree), written out for the symmetric case because the solver calls it thousands of
    times and the general chain of rotation matrices costs ~4x more.
    """
    m = x.shape[0]
    angles = np.empty((m, 10))
    angles[:, :8] = x[:, 1:]
    angles[:, 8] = x[:, 7] - x[:, 8]  # shank from vertical
    angles[:, 9] = x[:, 1] + x[:, 2]  # head axis from vertical
    rad = np.deg2rad(angles)
    sin, cos = np.sin(rad), np.cos(rad)
    st, sn, sf, sa, sr, se, sh, ss, sn = (sin[:, i] for i in (0, 1, 2, 3, 4, 5, 6, 8, 9))
    ct, cf, ca, cr, ce, ch, cs, cn = (cos[:, i] for i in (0, 2, 3, 4, 5, 6, 8, 9))
    px = x[:, 0]
    knee_dx = dims.thigh * sh
    ankle_dx = knee_dx + dims.shank * ss
    pz = dims.ankle_height + dims.thigh * ch + dims.shank * cs
    ankle_x = px + ankle_dx
    thorax_x = px + dims.pelvis_to_thorax * st
    thorax_z = pz + dims.pelvis_to_thorax * ct
    fwd = np.zeros((m, 3))
    fwd[:, 0], fwd[:, 2] = cn, -sn
    up = np.zeros((m, 3))
    up[:, 0], up[:, 2] = sn, cn
    eye = np.empty((m, 3))
    eye[:, 0] = thorax_x + dims.eye_forward * cn + dims.eye_up * sn
    eye[:, 1] = board_y
    eye[:, 2] = thorax_z - dims.eye_forward * sn + dims.eye_up * cn
    # Right arm in the trunk frame: Ry(-f) Rx(-a) Rz(r) applied to the segment directions.
    ux, uy, uz = sf * ca, -sa, -cf * ca
    vx, vy, vz = se * cr, se * sr, -ce  # forearm after Rz(r)
    vy, vz = vy * ca + vz * sa, -vy * sa + vz * ca  # Rx(-a)
    vx, vz = vx * cf - vz * sf, vx * sf + vz * cf  # Ry(-f)
    # To the world by Ry(t); shoulder, elbow, wrist and grip along the chain.
    upper_x, upper_z = ux * ct + uz * st, -ux * st + uz * ct
    fore = np.empty((m, 3))
    fore[:, 0], fore[:, 1], fore[:, 2] = vx * ct + vz * st, vy, -vx * st + vz * ct
    elbow = np.empty((m, 3))
    elbow[:, 0] = thorax_x + dims.upper_arm * upper_x
    elbow[:, 1] = board_y - 0.5 * dims.shoulder_width + dims.upper_arm * uy
    elbow[:, 2] = thorax_z + dims.upper_arm * upper_z
    wrist_x = elbow[:, 0] + dims.forearm * fore[:, 0]
    grip = elbow + (dims.forearm + GRIP_FRACTION * dims.hand) * fore
    fr = MASS_FRACTIONS
    com_x = (
        fr["trunk"] * (px + COM_TRUNK * (thorax_x - px))
        + fr["head_neck"] * (thorax_x + dims.eye_up * sn)
        + 2 * fr["upper_arm"] * (thorax_x + COM_UPPER_ARM * dims.upper_arm * upper_x)
        + 2 * fr["forearm"] * (elbow[:, 0] + COM_FOREARM * (wrist_x - elbow[:, 0]))
        + 2 * fr["hand"] * (wrist_x + COM_HAND * dims.hand * fore[:, 0])
        + 2 * fr["thigh"] * (px + COM_THIGH * knee_dx)
        + 2 * fr["shank"] * (px + knee_dx + COM_SHANK * (ankle_dx - knee_dx))
        + 2 * fr["foot"] * (ankle_x + (0.5 - HEEL_BEHIND_ANKLE) * dims.foot)
    ) / _TOTAL_MASS_FRACTION
    return _Points(
        pelvis_x=px,
        spine_x=px + 0.5 * dims.pelvis_to_thorax * st,
        thorax_x=thorax_x,
        knee_x=px + knee_dx,
        heel_x=ankle_x - HEEL_BEHIND_ANKLE * dims.foot,
        toe_x=ankle_x + (1.0 - HEEL_BEHIND_ANKLE) * dims.foot,
        com_x=com_x,
        eye=eye,
        head_forward=fwd,
        head_up=up,
        elbow=elbow,
        grip=grip,
        forearm=fore,
    )


class _Evaluation(NamedTuple):
    cost: np.ndarray  # (m,)
    eq: np.ndarray  # (m, 3)
    ineq: np.ndarray  # (m, k)
    eye_pitch: np.ndarray  # (m,) required eye pitch [deg]
    incidence: np.ndarray  # (m,) [deg]
    terms: np.ndarray  # (m, 11) in _TERM_NAMES order


_N_SOFT = 5
"""Inequalities (eye range, incidence, wrist, elbow in front) softened in a best-effort solve."""
_SOFT_WEIGHT = 100.0
"""Penalty per squared scaled violation (10 deg or 10 cm) in a best-effort solve."""

_TERM_NAMES = VARIABLES[1:] + ("eye_pitch", "incidence", "wrist")
_NEUTRAL_ORDER = VARIABLES[1:] + ("eye_pitch",)
_SCALE_VEC = np.array([SCALES_DEG[name] for name in _TERM_NAMES])


class _Spec(NamedTuple):
    """Everything constant during one solve, as plain floats and arrays."""

    dims: BodyDimensions
    hand_offset: np.ndarray  # (3,) right grip target minus board centre [m]
    eye_down_max: float
    eye_up_max: float
    max_incidence: float
    max_wrist: float
    elbow_standoff: float
    soft: bool
    task: WorkerTaskParams
    weights: np.ndarray  # (11,) in _TERM_NAMES order
    neutral: np.ndarray  # (11,) in _TERM_NAMES order (incidence neutral 0)


def _spec(
    dims: BodyDimensions, traits: WorkerTraits, task: WorkerTaskParams, neutral: Mapping[str, float], relax_view: bool = False
) -> _Spec:
    """Constants of one solve; ``relax_view`` turns the viewing, wrist and elbow limits
    (the first :data:`_N_SOFT` inequalities) into quadratic penalties."""
    w = _weights(traits)
    return _Spec(
        dims=dims,
        hand_offset=np.array([0.0, -0.5 * task.hand_gap_m, 0.0]),
        eye_down_max=traits.eye_down_max_deg,
        eye_up_max=traits.eye_up_max_deg,
        max_incidence=task.max_incidence_deg,
        max_wrist=task.max_wrist_deg,
        elbow_standoff=task.elbow_standoff_m,
        soft=relax_view,
        task=task,
        weights=np.array([w[name] for name in _TERM_NAMES]),
        neutral=np.array([neutral[name] for name in _NEUTRAL_ORDER] + [0.0, neutral["wrist"]]),
    )


def _evaluate(spec: _Spec, x: np.ndarray, centre: np.ndarray, normal: np.ndarray) -> _Evaluation:
    """Cost, constraints and geometry of a batch of symmetric postures ``x`` (m, 9).

    ``centre`` and ``normal`` are ``(m, 3)`` (one board per row, so board variables can be
    differentiated in the same batch). Constraints are scaled to ~1 per 10 deg or 10 cm
    (equalities: per cm) for SLSQP's conditioning.
    """
    task = spec.task
    pts = sagittal_points(spec.dims, x, float(centre[0, 1]))
    # Everything but the arms lies in the sagittal plane (the solver projects the board
    # normal onto it), so the line of sight has no lateral component.
    sx, sz = centre[:, 0] - pts.eye[:, 0], centre[:, 2] - pts.eye[:, 2]
    dist = np.hypot(sx, sz)
    sx, sz = sx / dist, sz / dist
    nx, nz = normal[:, 0], normal[:, 2]
    eye_pitch = np.degrees(np.arctan2(-(sx * pts.head_up[:, 0] + sz * pts.head_up[:, 2]), sx * pts.head_forward[:, 0] + sz * pts.head_forward[:, 2]))
    incidence = np.degrees(np.arctan2(np.abs(sx * nz - sz * nx), -(sx * nx + sz * nz)))
    fn = pts.forearm[:, 0] * nx + pts.forearm[:, 2] * nz
    wrist = np.degrees(np.arctan2(np.sqrt(np.maximum(0.0, 1.0 - fn * fn)), -fn))

    eq = (pts.grip - centre - spec.hand_offset) / 0.01
    bx = centre[:, 0]
    elbow_front = (pts.elbow[:, 0] - bx) * nx + (pts.elbow[:, 2] - centre[:, 2]) * nz - spec.elbow_standoff
    dorsi = x[:, 8] - x[:, 7]
    trunk_limit = bx - task.trunk_clearance_m
    ineq = np.empty((x.shape[0], 14))
    ineq[:, 0] = (spec.eye_down_max - eye_pitch) / 10.0
    ineq[:, 1] = (eye_pitch + spec.eye_up_max) / 10.0
    ineq[:, 2] = (spec.max_incidence - incidence) / 10.0
    ineq[:, 3] = (spec.max_wrist - wrist) / 10.0
    ineq[:, 4] = elbow_front / 0.1
    ineq[:, 5] = (dist - task.min_view_distance_m) / 0.1
    ineq[:, 6] = (trunk_limit - pts.thorax_x) / 0.1
    ineq[:, 7] = (trunk_limit - pts.spine_x) / 0.1
    ineq[:, 8] = (trunk_limit - pts.pelvis_x) / 0.1
    ineq[:, 9] = (bx - task.knee_clearance_m - pts.knee_x) / 0.1
    ineq[:, 10] = (pts.com_x - pts.heel_x - task.balance_margin_m) / 0.1
    ineq[:, 11] = (pts.toe_x - task.balance_margin_m - pts.com_x) / 0.1
    ineq[:, 12] = (task.max_dorsiflexion_deg - dorsi) / 10.0
    ineq[:, 13] = (task.max_plantarflexion_deg + dorsi) / 10.0
    dev = np.empty((x.shape[0], len(_TERM_NAMES)))
    dev[:, :8] = x[:, 1:]
    dev[:, 8] = eye_pitch
    dev[:, 9] = incidence
    dev[:, 10] = wrist
    term_values = spec.weights * ((dev - spec.neutral) / _SCALE_VEC) ** 2
    cost = term_values.sum(-1)
    if spec.soft:
        cost = cost + _SOFT_WEIGHT * np.sum(np.minimum(ineq[:, :_N_SOFT], 0.0) ** 2, -1)
        ineq = ineq[:, _N_SOFT:]
    return _Evaluation(cost, eq, ineq, eye_pitch, incidence, term_values)


@dataclass(frozen=True)
class WorkerPosture:
    """The posture a worker takes at one board pose.

    Attributes:
        pose: the full :class:`BodyPose` (eye pitch clamped to the worker's range).
        joints: ``(17, 3)`` H36M joints, world [m] (ground truth for scoring).
        eye: ``(3,)`` mid-eye point [m]; gaze: ``(3,)`` unit gaze direction.
        grips: ``(2, 3)`` grip points, right then left [m].
        discomfort: the worker's own cost D [1] (module docstring; 0 = neutral).
        terms: D split by term name [1].
        hand_error_m: largest grip-to-target distance [m].
        gaze_error_deg: angle between gaze and the line of sight to the board centre [deg].
        incidence_deg: angle between the line of sight and the board normal [deg].
        feasible: all task constraints met within tolerance.
        board: the board pose it was solved for.
    """

    pose: BodyPose
    joints: np.ndarray
    eye: np.ndarray
    gaze: np.ndarray
    grips: np.ndarray
    discomfort: float
    terms: Mapping[str, float]
    hand_error_m: float
    gaze_error_deg: float
    incidence_deg: float
    feasible: bool
    board: BoardPose = field(repr=False)


class _Problem:
    """SLSQP plumbing: scaled variables, one batched evaluation per point with its Jacobian."""

    STEP = 1e-6

    def __init__(self, dims, traits, task, neutral, board: BoardPose | None, search: BoardSearchBounds | None, relax_view: bool = False):
        self.spec = _spec(dims, traits, task, neutral, relax_view)
        self.board, self.search = board, search
        self.n_board = 0 if board is not None else 2
        if board is not None:
            n = np.array([board.normal[0], 0.0, board.normal[2]])
            norm = float(np.linalg.norm(n))
            if norm < 1e-6:
                raise WorkerError(f"board normal {board.normal!r} is horizontal-sideways; the symmetric worker cannot face it")
            self._normal = n / norm
        self.scale = np.concatenate([_VAR_SCALE, _BOARD_SCALE[: self.n_board]])
        self._key: bytes | None = None

    def split(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unscaled body variables (m, 9) and per-row board centre, normal (m, 3)."""
        x = xs * self.scale
        m = x.shape[0]
        if self.board is not None:
            return x, np.tile(self.board.centre, (m, 1)), np.tile(self._normal, (m, 1))
        assert self.search is not None
        p = np.radians(x[:, 10])
        centre = np.column_stack([np.full(m, self.search.x_m), np.full(m, self.search.y_m), x[:, 9]])
        normal = np.column_stack([-np.sin(p), np.zeros(m), np.cos(p)])
        return x[:, :9], centre, normal

    def evaluate(self, xs: np.ndarray) -> _Evaluation:
        x, centre, normal = self.split(np.atleast_2d(xs))
        return _evaluate(self.spec, x, centre, normal)

    def _update(self, z: np.ndarray) -> None:
        key = z.tobytes()
        if key == self._key:
            return
        batch = np.vstack([z, z + self.STEP * np.eye(len(z))])
        ev = self.evaluate(batch)
        self._key = key
        self.f = float(ev.cost[0])
        self.df = (ev.cost[1:] - ev.cost[0]) / self.STEP
        self.eq = ev.eq[0]
        self.deq = ((ev.eq[1:] - ev.eq[0]) / self.STEP).T
        self.ineq = ev.ineq[0]
        self.dineq = ((ev.ineq[1:] - ev.ineq[0]) / self.STEP).T

    def fun(self, z):
        self._update(z)
        return self.f

    def jac(self, z):
        self._update(z)
        return self.df

    def constraints(self) -> list[dict]:
        def upd(z, attr):
            self._update(z)
            return getattr(self, attr)

        return [
            {"type": "eq", "fun": lambda z: upd(z, "eq"), "jac": lambda z: upd(z, "deq")},
            {"type": "ineq", "fun": lambda z: upd(z, "ineq"), "jac": lambda z: upd(z, "dineq")},
        ]

    def bounds(self, board_x: float) -> list[tuple[float, float]]:
        lo = [board_x - _STEP_BACK_M[1]] + [_BOUNDS_DEG[n][0] for n in VARIABLES[1:]]
        hi = [board_x - _STEP_BACK_M[0]] + [_BOUNDS_DEG[n][1] for n in VARIABLES[1:]]
        if self.search is not None:
            lo += [self.search.height_min_m, self.search.pitch_min_deg]
            hi += [self.search.height_max_m, self.search.pitch_max_deg]
        return [(a / s, b / s) for a, b, s in zip(lo, hi, self.scale)]

    def solve(self, x0: np.ndarray, board_x: float, maxiter: int = 150):
        res = minimize(
            self.fun,
            x0 / self.scale,
            jac=self.jac,
            method="SLSQP",
            bounds=self.bounds(board_x),
            constraints=self.constraints(),
            options={"maxiter": maxiter, "ftol": 1e-6},
        )
        return res.x * self.scale


def _starts(dims: BodyDimensions, board_x: float, board_z: float) -> list[np.ndarray]:
    """Deterministic warm starts: standing, and squatting when the board is low."""
    stand = np.array([board_x - 0.40, 10.0, 15.0, 30.0, 0.0, 45.0, 80.0, 5.0, 5.0])
    squat = np.array([board_x - 0.50, 30.0, 15.0, 30.0, 0.0, 45.0, 80.0, 55.0, 85.0])
    if board_z < 0.45 * dims.height_m:
        return [squat, stand]
    return [stand, squat]


def _violation(ev: _Evaluation, k: int = 0) -> tuple[float, float]:
    """Largest equality residual [cm] and inequality violation (scaled units) of row ``k``."""
    return float(np.max(np.abs(ev.eq[k]))), float(max(0.0, -np.min(ev.ineq[k])))


_STRICT_MAXITER = 40


def _acceptable(ev: _Evaluation, task: WorkerTaskParams) -> bool:
    eq_cm, ineq = _violation(ev)
    return eq_cm * 0.01 <= task.hand_tolerance_m and ineq <= 1e-3


def _solve_board(dims, traits, task, neutral, board: BoardPose, starts: list[np.ndarray]) -> np.ndarray:
    """Best (acceptable first, then least discomfort) of the solves from ``starts`` (9,).

    If no start meets every constraint, the viewing, wrist and elbow limits become
    penalties and the worker still puts its hands on the board: a best effort, reported
    as infeasible by :func:`_result`. Strict solves stop after ``_STRICT_MAXITER``
    iterations (SLSQP spends hundreds on an infeasible problem).
    """
    problem = _Problem(dims, traits, task, neutral, board, None)
    best: tuple[tuple[bool, float], np.ndarray] | None = None
    for k, x0 in enumerate(starts):
        x = problem.solve(x0, board.centre[0], maxiter=_STRICT_MAXITER)
        ev = problem.evaluate(x / problem.scale)
        ok = _acceptable(ev, task)
        key = (not ok, float(ev.cost[0]))
        if best is None or key < best[0]:
            best = (key, x)
        if ok and k == 0 and board.centre[2] >= 0.45 * dims.height_m:
            break  # standing worked at a board that is not low: no need to try squatting
    assert best is not None
    if best[0][0]:
        relaxed = _Problem(dims, traits, task, neutral, board, None, relax_view=True)
        best = ((True, 0.0), relaxed.solve(starts[0], board.centre[0]))
    return best[1]


def _result(dims, traits, task, board: BoardPose, x: np.ndarray, ev: _Evaluation) -> WorkerPosture:
    q = full_pose_array(x, board.centre[1])
    need = float(ev.eye_pitch[0])
    q[INDEX["eye_pitch"]] = float(np.clip(need, -traits.eye_up_max_deg, traits.eye_down_max_deg))
    pose = BodyPose.from_array(q)
    pts = body_points(dims, q)
    centre = np.asarray(board.centre)
    sight = centre - pts.eye
    gaze_err = float(np.degrees(np.arctan2(np.linalg.norm(np.cross(pts.gaze, sight)), pts.gaze @ sight)))
    hand_targets = centre + np.array([[0.0, -0.5 * task.hand_gap_m, 0.0], [0.0, 0.5 * task.hand_gap_m, 0.0]])
    hand_err = float(np.max(np.linalg.norm(pts.grips - hand_targets, axis=-1)))
    # Eye limits are reported by the gaze error, not counted twice as a constraint violation.
    other = ev.ineq[0][2:]
    feasible = bool(hand_err <= task.hand_tolerance_m and gaze_err <= task.gaze_tolerance_deg and np.min(other) >= -1e-3)
    return WorkerPosture(
        pose=pose,
        joints=pts.joints,
        eye=pts.eye,
        gaze=pts.gaze,
        grips=pts.grips,
        discomfort=float(ev.cost[0]),
        terms={name: float(ev.terms[0, i]) for i, name in enumerate(_TERM_NAMES)},
        hand_error_m=hand_err,
        gaze_error_deg=gaze_err,
        incidence_deg=float(ev.incidence[0]),
        feasible=feasible,
        board=board,
    )


def posture(
    dims: BodyDimensions,
    traits: WorkerTraits,
    board_pose: BoardPose,
    rng: np.random.Generator | None = None,
    *,
    task: WorkerTaskParams | None = None,
) -> WorkerPosture:
    """The posture the worker takes to insert wires at ``board_pose``.

    Args:
        dims: body dimensions.
        traits: individual traits (discomfort weights, eye range, variability).
        board_pose: where the board is.
        rng: if given, one repetition's variability: the neutral angles of the cost are
            perturbed by ``N(0, traits.posture_noise_deg)`` (6 draws) before solving, so
            the posture still does the task. If None, the noise-free posture.
        task: task geometry; defaults to :class:`WorkerTaskParams` defaults.

    Returns:
        :class:`WorkerPosture`. Without ``rng`` the result depends only on the arguments.
    """
    task = task or WorkerTaskParams()
    centre = np.asarray(board_pose.centre)
    neutral = dict(NEUTRAL_DEG)
    if rng is not None and traits.posture_noise_deg > 0.0:
        offsets = rng.normal(0.0, traits.posture_noise_deg, size=len(_NOISY))
        for name, off in zip(_NOISY, offsets):
            neutral[name] += float(off)
    x = _solve_board(dims, traits, task, neutral, board_pose, _starts(dims, centre[0], centre[2]))
    # Discomfort and constraints are judged against the unperturbed neutral and true limits.
    ev = _Problem(dims, traits, task, NEUTRAL_DEG, board_pose, None).evaluate(x / _VAR_SCALE)
    return _result(dims, traits, task, board_pose, x, ev)


def preferred_board_pose(
    dims: BodyDimensions,
    traits: WorkerTraits,
    bounds: BoardSearchBounds | None = None,
    *,
    task: WorkerTaskParams | None = None,
) -> tuple[float, float]:
    """The board pose the worker would choose: least own discomfort (not least CAP).

    Solves posture and board height/pitch together (SLSQP, deterministic starts at three
    heights) and returns the best feasible one.

    Returns:
        ``(height_m, pitch_deg)``: board centre height above the floor [m] and pitch [deg]
        in the :meth:`BoardPose.from_height_pitch` convention, at ``bounds.x_m, y_m``.

    Raises:
        WorkerError: if no feasible board pose exists within ``bounds``.
    """
    bounds = bounds or BoardSearchBounds()
    task = task or WorkerTaskParams()
    if bounds.height_min_m > bounds.height_max_m or bounds.pitch_min_deg > bounds.pitch_max_deg:
        raise WorkerError(f"preferred_board_pose: empty search bounds {bounds!r}")
    problem = _Problem(dims, traits, task, NEUTRAL_DEG, None, bounds)
    best: tuple[float, float, float] | None = None
    for frac in (0.45, 0.60, 0.75):
        h0 = float(np.clip(frac * dims.height_m + 0.1, bounds.height_min_m, bounds.height_max_m))
        p0 = float(np.clip(30.0, bounds.pitch_min_deg, bounds.pitch_max_deg))
        x0 = np.concatenate([_starts(dims, bounds.x_m, h0)[0], [h0, p0]])
        sol = problem.solve(x0, bounds.x_m, maxiter=200)
        ev = problem.evaluate(sol / problem.scale)
        eq_cm, ineq = _violation(ev)
        if eq_cm * 0.01 <= task.hand_tolerance_m and ineq <= 1e-3:
            cost = float(ev.cost[0])
            if best is None or cost < best[0]:
                best = (cost, float(sol[9]), float(sol[10]))
    if best is None:
        raise WorkerError(f"preferred_board_pose: no feasible board pose within {bounds!r} for height {dims.height_m} m")
    return best[1], best[2]
