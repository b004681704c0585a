"""Riemannian dynamic movement primitive of seed 001 (Sec. II-A, eqs 1-5).

The wrist pose is split into seven channels: position p (3, Cartesian), the angle θ of
the orientation quaternion q = (cos θ/2, sin θ/2 · v) (1, Cartesian) and its rotation axis
v on the sphere S² (3 ambient coordinates). With time t in seconds:

* eq 1 (p and θ):   τ ż = α_c (β_c (g − y) − z) + f(s),     τ ẏ = z
* eq 2 (v on S²):   τ λ̇ = α_r (β_r Log_v(v_g) − λ) + d(v_g, v_0) f_v(s),
                    v ← Exp_v(λ dt / τ),   λ transported along the step
* eqs 3-4:          f(s) = Σ ω_i ψ_i(s) / Σ ψ_i(s),   ψ_i(s) = exp(−h_i (s − c_i)²)
* eq 5:             τ ṡ = −α_s s,   s(0) = 1

Deviations from the letter of the paper, all deliberate:

* Eq 2 writes a scalar λ along the geodesic, d(v_g, v_i). A scalar can only move v along
  the great circle towards v_g, so it cannot reproduce an axis path that leaves that
  circle. Here λ is a tangent vector in T_v S² (ambient coordinates), the attractor uses
  the log map Log_v(v_g) (whose norm is the geodesic distance d = arccos(v_gᵀ v)), f_v is a
  tangent vector (three weight columns instead of one), v is advanced with the exponential
  map and λ is parallel-transported with it. On the geodesic to v_g this reduces to eq 2.
* Not a deviation, but a consequence worth knowing: the forcing terms have no
  s·(g − y_0) factor, exactly as eqs 1 and 3 are printed (eq 2 keeps its d(v_g, v_0)
  scaling), so a new start or goal is taken up by the critically damped attractor within
  ~1 s (natural frequency √(α_c β_c)/τ = 5 rad/s with the paper's values) and the rest
  of the motion is the demonstration shifted; the offset is not spread over the motion.
* τ: time is in seconds and the demonstration's own time stamps are used, so the DMP is a
  continuous-time system independent of the 60 Hz recording and the 500 Hz controller
  (``step(dt)`` with any dt). The paper's "τ = 5 to fill the 60 Hz/500 Hz gap" is read as:
  learn and execute with τ = 5 s, which makes a 22.5 s demonstration execute in 22.5 s and
  gives the attractor a 0.2 s time constant. Execution lasts T_demo · τ_exec / τ_learn, so
  changing τ (offline or online) stretches time as the paper says.
* The angle/axis split is ambiguous: (θ, v), (−θ, −v) and θ + 2πk (the quaternion's double
  cover, q ≡ −q) are the same rotation. Angles are signed and continuous (they may leave
  [0, π], e.g. exceed π) and axes continuous: each sample takes the representation whose
  axis is closest to the previous axis and whose angle is closest to the previous angle.
  When θ ≈ 0 (|sin θ/2| < 5e-7) the axis is undefined and the previous one is kept.
* The RBF evaluation clamps s at the last centre, so after the demonstrated duration the
  forcing stays at its learned final value (≈ 0, the demonstration ends at rest) instead of
  underflowing.

Reachability and similarity follow the paper's Sec. III-C.2: final absolute errors to the
goal (position per axis [mm], angle [deg], axis geodesic [deg]) and Pearson's correlation
per channel between a generated and the demonstrated trajectory (time-normalised).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from apparatus.cocarrying.demonstration import Demonstration
from apparatus.errors import ApparatusError
from apparatus.interface import Params

_add_reduce = np.add.reduce

AXIS_UNDEFINED_BELOW = 5e-7
"""|sin(θ/2)| below which the rotation axis is undefined and the previous one is kept [1]."""
AXIS_SCALING_MIN_RAD = 1e-6
"""Demonstrated d(v_g, v_0) below which eq 2's forcing is not scaled (it would divide by ~0) [rad]."""


class DmpError(ApparatusError):
    """Bad input to, or misuse of, the Riemannian DMP."""


class DmpParams(Params):
    """Parameters of seed 001's Riemannian DMP (Sec. III-C.1)."""

    n_basis: int = Field(100, ge=2, le=5000, description="number N of radial basis functions of eqs 3-4 [1]")
    alpha_c: float = Field(50.0, gt=0.0, description="α_c of eq 1 (position and angle) [1]")
    beta_c: float = Field(12.5, gt=0.0, description="β_c of eq 1; α_c = 4 β_c is critical damping [1]")
    alpha_r: float = Field(50.0, gt=0.0, description="α_r of eq 2 (axis on S²) [1]")
    beta_r: float = Field(12.5, gt=0.0, description="β_r of eq 2; α_r = 4 β_r is critical damping [1]")
    tau: float = Field(5.0, gt=0.0, le=1e4, description="τ of eqs 1, 2, 5 used to learn and, by default, to execute [s]")
    alpha_s: float = Field(
        1.0, gt=0.0, le=50.0, description="α_s of eq 5; s falls to exp(-α_s T/τ) at the demo's end T [1]"
    )
    basis_overlap: float = Field(
        0.5, gt=0.0, lt=1.0, description="value of two neighbouring basis functions midway between their centres [1]"
    )


# ------------------------------------------------------------------ S² geometry


def sphere_distance(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Geodesic distance arccos(xᵀy) between unit vectors, shapes (..., 3) -> (...) [rad].

    Computed as atan2(|x × y|, xᵀy), which stays accurate near 0 and π.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return np.arctan2(np.linalg.norm(np.cross(x, y), axis=-1), np.sum(x * y, axis=-1))


def _perpendicular(x: np.ndarray) -> np.ndarray:
    """A deterministic unit vector orthogonal to unit x, shape (..., 3)."""
    basis = np.eye(3)[np.argmin(np.abs(x), axis=-1)]
    p = basis - np.sum(basis * x, axis=-1, keepdims=True) * x
    return p / np.linalg.norm(p, axis=-1, keepdims=True)


def sphere_log(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Log map of S² at x: the tangent vector at x pointing to y with norm d(x, y), (..., 3).

    For antipodal points (y = −x) every direction is a geodesic; a deterministic one
    (towards the coordinate axis least aligned with x) is returned with norm π.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    c = np.sum(x * y, axis=-1, keepdims=True)
    u = y - c * x
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    d = np.arctan2(n, c)
    safe = n > 1e-12
    out = np.where(safe, u * (d / np.where(safe, n, 1.0)), 0.0)
    antipodal = (~safe) & (c < 0.0)
    if np.any(antipodal):
        out = np.where(antipodal, math.pi * _perpendicular(x), out)
    return out


def sphere_exp(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Exponential map of S² at x applied to tangent vector u, (..., 3); the result is unit."""
    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    safe = n > 1e-15
    y = np.cos(n) * x + np.where(safe, np.sin(n) / np.where(safe, n, 1.0), 1.0) * u
    return y / np.linalg.norm(y, axis=-1, keepdims=True)


def sphere_transport(x: np.ndarray, y: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Parallel transport of tangent vector u from T_x S² to T_y S² along the geodesic, (..., 3)."""
    x, y, u = (np.asarray(a, dtype=float) for a in (x, y, u))
    log = sphere_log(x, y)
    d = np.linalg.norm(log, axis=-1, keepdims=True)
    safe = d > 1e-15
    e = np.where(safe, log / np.where(safe, d, 1.0), 0.0)
    eu = np.sum(e * u, axis=-1, keepdims=True)
    return u + (np.cos(d) - 1.0) * eu * e - np.sin(d) * eu * x


# ------------------------------------------------------------- angle/axis split


def quaternion_to_angle_axis(
    quaternion: np.ndarray, reference_angle: float = 0.0, reference_axis: np.ndarray | None = None
) -> tuple[float, np.ndarray]:
    """Split a unit quaternion (4,) w-x-y-z into a signed angle [rad] and a unit axis (3,).

    Of the equivalent representations ((θ, v), (−θ, −v), θ + 2πk; q and −q) the one
    whose axis is closest to ``reference_axis`` and whose angle is closest to
    ``reference_angle`` is returned. If |sin θ/2| < :data:`AXIS_UNDEFINED_BELOW` the axis
    is undefined and ``reference_axis`` is returned as the axis (default +z when None).
    """
    q = np.asarray(quaternion, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-12:
        raise DmpError(f"quaternion: expected a finite non-zero (4,) w-x-y-z array, got shape {q.shape}")
    q = q / np.linalg.norm(q)
    xyz = q[1:]
    n = float(np.linalg.norm(xyz))
    if n < AXIS_UNDEFINED_BELOW:
        axis = np.array([0.0, 0.0, 1.0]) if reference_axis is None else _unit(reference_axis, "reference_axis")
        angle = 0.0 if q[0] > 0 else 2.0 * math.pi
    else:
        axis = xyz / n
        if reference_axis is not None and float(axis @ _unit(reference_axis, "reference_axis")) < 0.0:
            axis = -axis
            n = -n
        angle = 2.0 * math.atan2(n, q[0])
    angle += 2.0 * math.pi * round((reference_angle - angle) / (2.0 * math.pi))
    return angle, axis


def quaternions_to_angle_axis(quaternions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a quaternion sequence (T, 4) w-x-y-z into continuous angles (T,) and axes (T, 3).

    Each sample uses the previous one as reference (see :func:`quaternion_to_angle_axis`),
    so sign flips of the input (q vs −q) and passes through θ = 0 or π leave angle and
    axis continuous. The first sample takes the smallest |θ|; if its axis is undefined it
    takes the first defined axis of the sequence.
    """
    q = np.asarray(quaternions, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise DmpError(f"quaternions: shape {q.shape}, expected (T, 4) w-x-y-z")
    norms = np.linalg.norm(q[:, 1:], axis=1) / np.linalg.norm(q, axis=1)
    defined = np.flatnonzero(norms >= AXIS_UNDEFINED_BELOW)
    axis = q[defined[0], 1:] / np.linalg.norm(q[defined[0], 1:]) if defined.size else np.array([0.0, 0.0, 1.0])
    angles = np.empty(q.shape[0])
    axes = np.empty((q.shape[0], 3))
    angle = 0.0
    for k in range(q.shape[0]):
        angle, axis = quaternion_to_angle_axis(q[k], angle, axis)
        angles[k] = angle
        axes[k] = axis
    return angles, axes


def angle_axis_to_quaternion(angle: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Quaternion(s) w-x-y-z (..., 4) of signed angle(s) (...) [rad] about unit axis(es) (..., 3)."""
    angle = np.asarray(angle, dtype=float)
    axis = np.asarray(axis, dtype=float)
    half = 0.5 * angle[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def _unit(vector: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(vector, dtype=float)
    n = np.linalg.norm(v) if v.shape == (3,) else 0.0
    if not np.isfinite(n) or n < 1e-12:
        raise DmpError(f"{name}: expected a finite non-zero (3,) vector, got {np.array2string(v.ravel()[:6], separator=', ')}")
    return v / n


# ----------------------------------------------------------------- trajectories


@dataclass(frozen=True, eq=False)
class DmpTrajectory:
    """A sampled pose trajectory (generated by the DMP, or the demonstration itself).

    Attributes:
        t: time since the start [s], (K,).
        position: wrist position [m], (K, 3).
        velocity: wrist linear velocity [m/s], (K, 3).
        quaternion: wrist orientation w-x-y-z, (K, 4).
        angle: signed quaternion angle θ [rad], (K,).
        axis: unit rotation axis v, (K, 3).
        phase: canonical phase s, (K,).
        goal_position: position goal g_p [m], (3,).
        goal_angle: angle goal θ_g [rad].
        goal_axis: axis goal v_g, (3,).
        time_scale: τ_exec / τ_learn (1 for the demonstration).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    angle: np.ndarray
    axis: np.ndarray
    phase: np.ndarray
    goal_position: np.ndarray
    goal_angle: float
    goal_axis: np.ndarray
    time_scale: float


@dataclass(frozen=True)
class Reachability:
    """Final absolute errors to the goal (seed 001, Sec. III-C.2).

    Attributes:
        position_error_mm: |p(T) − g_p| per axis x, y, z [mm], (3,).
        angle_error_deg: |θ(T) − θ_g| [deg].
        axis_error_deg: geodesic d(v(T), v_g) [deg].
        orientation_error_deg: rotation angle between q(T) and the goal orientation [deg].
    """

    position_error_mm: np.ndarray
    angle_error_deg: float
    axis_error_deg: float
    orientation_error_deg: float


@dataclass(frozen=True)
class Similarity:
    """Pearson correlation per channel between two trajectories (seed 001, Sec. III-C.2).

    Attributes:
        position: x, y, z, (3,).
        angle: θ.
        axis: axis components x, y, z, (3,).
    A channel constant in either trajectory has no correlation (NaN).
    """

    position: np.ndarray
    angle: float
    axis: np.ndarray

    @property
    def minimum(self) -> float:
        """Smallest correlation over all seven channels (NaN channels ignored)."""
        return float(np.nanmin(np.concatenate([self.position, [self.angle], self.axis])))


def reachability(trajectory: DmpTrajectory) -> Reachability:
    """Final position, angle, axis and orientation errors of ``trajectory`` to its goal."""
    p_error = np.abs(trajectory.position[-1] - trajectory.goal_position) * 1000.0
    goal_q = angle_axis_to_quaternion(np.asarray(trajectory.goal_angle), trajectory.goal_axis)
    dot = abs(float(trajectory.quaternion[-1] @ goal_q))
    return Reachability(
        position_error_mm=p_error,
        angle_error_deg=math.degrees(abs(float(trajectory.angle[-1]) - trajectory.goal_angle)),
        axis_error_deg=math.degrees(float(sphere_distance(trajectory.axis[-1], trajectory.goal_axis))),
        orientation_error_deg=math.degrees(2.0 * math.acos(min(1.0, dot))),
    )


def similarity(trajectory: DmpTrajectory, reference: DmpTrajectory) -> Similarity:
    """Pearson correlation per channel of ``trajectory`` with ``reference``.

    ``trajectory`` is resampled (linear interpolation) at the reference's times scaled by
    the ratio of their time scales, so a slowed-down execution is compared with the
    demonstration on a common normalised time axis.
    """
    times = reference.t * (trajectory.time_scale / reference.time_scale)
    if times[-1] > trajectory.t[-1] + 1e-9:
        raise DmpError(
            f"similarity: trajectory lasts {trajectory.t[-1]:.3f} s, the reference needs {times[-1]:.3f} s"
        )

    def corr(a: np.ndarray, b: np.ndarray) -> float:
        a = np.interp(times, trajectory.t, a)
        if np.ptp(a) == 0.0 or np.ptp(b) == 0.0:
            return float("nan")
        return float(np.corrcoef(a, b)[0, 1])

    return Similarity(
        position=np.array([corr(trajectory.position[:, i], reference.position[:, i]) for i in range(3)]),
        angle=corr(trajectory.angle, reference.angle),
        axis=np.array([corr(trajectory.axis[:, i], reference.axis[:, i]) for i in range(3)]),
    )


# -------------------------------------------------------------------------- DMP


class RiemannianDmp:
    """Seed 001's Riemannian DMP: learned once from one demonstration, then executed.

    Build with :meth:`learn` (or :meth:`from_demonstration`), then either :meth:`rollout`
    a whole trajectory or :meth:`reset` and call :meth:`step` once per control tick. A
    step costs one 100-element exp, one (7, 100) dot product and ~100 scalar operations;
    nothing is re-allocated per step except Python floats.
    """

    def __init__(
        self,
        params: DmpParams,
        centers: np.ndarray,
        widths: np.ndarray,
        weights: np.ndarray,
        demonstration: DmpTrajectory,
        axis_amplitude: float,
    ) -> None:
        """Use :meth:`learn`; this stores an already learned model.

        Args:
            params: the parameters it was learned with.
            centers: RBF centres c_i in phase, (N,), decreasing from 1.
            widths: RBF widths h_i, (N,).
            weights: ω for channels x, y, z, θ, v_x, v_y, v_z, (N, 7).
            demonstration: the demonstration as a :class:`DmpTrajectory`.
            axis_amplitude: demonstrated d(v_g, v_0) [rad] (1 if below
                :data:`AXIS_SCALING_MIN_RAD`: eq 2's forcing then goes unscaled).
        """
        self.params = params
        self.centers = np.array(centers, dtype=float)
        self.widths = np.array(widths, dtype=float)
        self.weights = np.array(weights, dtype=float)
        for a in (self.centers, self.widths, self.weights):
            a.setflags(write=False)
        self.demonstration = demonstration
        self.axis_amplitude = float(axis_amplitude)
        self._scaled_axis = axis_amplitude >= AXIS_SCALING_MIN_RAD
        self._c_min = float(self.centers[-1])
        self._neg_h = -self.widths
        self._weights_t = np.ascontiguousarray(self.weights.T)  # (7, N) for one dot per step
        self._psi = np.empty(self.centers.shape[0])
        self._forcing = np.empty(7)
        # params is frozen: the per-step gains once, as floats (same products as per step)
        self._ac, self._abc = params.alpha_c, params.alpha_c * params.beta_c
        self._ar, self._abr = params.alpha_r, params.alpha_r * params.beta_r
        self._dt_cached = -1.0
        self._tau_cached = -1.0
        self._decay = 1.0
        self._k = 0.0
        self.reset()

    # ------------------------------------------------------------------ learning

    @classmethod
    def learn(
        cls, t: np.ndarray, position: np.ndarray, quaternion: np.ndarray, params: DmpParams = DmpParams()
    ) -> RiemannianDmp:
        """Learn the DMP from one demonstration.

        Args:
            t: sample times [s], (T,), strictly increasing, T >= 5. The demonstration
                should start and end at rest (the attractor's equilibrium).
            position: wrist positions [m], (T, 3).
            quaternion: wrist orientations w-x-y-z, (T, 4) (signs may flip between samples).
            params: DMP parameters; ``params.tau`` is the learning τ.

        Forcing targets come from eq 1/eq 2 solved for f with finite-difference
        derivatives (second order; on S² via log maps and parallel transport); weights by
        LWR: ω_i = Σ_k ψ_i(s_k) f_k / Σ_k ψ_i(s_k). RBF centres are equally spaced in time
        over the demonstration, c_i = exp(−α_s t_i / τ); widths make neighbours meet at
        ``params.basis_overlap``.
        """
        t = np.asarray(t, dtype=float)
        position = np.asarray(position, dtype=float)
        quaternion = np.asarray(quaternion, dtype=float)
        if t.ndim != 1 or t.shape[0] < 5:
            raise DmpError(f"t: shape {t.shape}, expected (T,) with T >= 5")
        if position.shape != (t.shape[0], 3):
            raise DmpError(f"position: shape {position.shape}, expected ({t.shape[0]}, 3)")
        if quaternion.shape != (t.shape[0], 4):
            raise DmpError(f"quaternion: shape {quaternion.shape}, expected ({t.shape[0]}, 4) w-x-y-z")
        for name, a in (("t", t), ("position", position), ("quaternion", quaternion)):
            if not np.all(np.isfinite(a)):
                raise DmpError(f"{name}: contains non-finite values")
        if np.any(np.diff(t) <= 0):
            raise DmpError("t: must be strictly increasing")
        norms = np.linalg.norm(quaternion, axis=1, keepdims=True)
        if np.any(norms < 1e-12):
            raise DmpError(f"quaternion: sample {int(np.argmin(norms))} is zero")
        quaternion = quaternion / norms
        p = params
        tau = p.tau
        time = t - t[0]
        duration = float(time[-1])
        phase = np.exp(-p.alpha_s * time / tau)

        angle, axis = quaternions_to_angle_axis(quaternion)
        cartesian = np.column_stack([position, angle])  # (T, 4)
        velocity = np.gradient(cartesian, time, axis=0, edge_order=2)
        acceleration = np.gradient(velocity, time, axis=0, edge_order=2)
        goal = cartesian[-1]
        f_cart = tau**2 * acceleration - p.alpha_c * (p.beta_c * (goal - cartesian) - tau * velocity)

        axis_velocity, axis_acceleration = _sphere_derivatives(time, axis)
        axis_goal = axis[-1]
        amplitude = float(sphere_distance(axis_goal, axis[0]))
        f_axis = tau**2 * axis_acceleration - p.alpha_r * (p.beta_r * sphere_log(axis, axis_goal) - tau * axis_velocity)
        if amplitude >= AXIS_SCALING_MIN_RAD:
            f_axis /= amplitude
        else:
            amplitude = 1.0

        center_times = np.linspace(0.0, duration, p.n_basis)
        centers = np.exp(-p.alpha_s * center_times / tau)
        spacing = np.abs(np.diff(centers))
        spacing = np.append(spacing, spacing[-1])
        widths = -4.0 * math.log(p.basis_overlap) / spacing**2
        psi = np.exp(-widths[None, :] * (phase[:, None] - centers[None, :]) ** 2)  # (T, N)
        mass = psi.sum(axis=0)
        if np.any(mass < 1e-12):
            raise DmpError(
                f"learn: a basis function covers no sample ({t.shape[0]} samples for n_basis={p.n_basis}); "
                "lower n_basis or resample the demonstration"
            )
        targets = np.column_stack([f_cart, f_axis])  # (T, 7)
        weights = (psi.T @ targets) / mass[:, None]

        quaternion_continuous = angle_axis_to_quaternion(angle, axis)
        demo = DmpTrajectory(
            t=time,
            position=position.copy(),
            velocity=velocity[:, :3],
            quaternion=quaternion_continuous,
            angle=angle,
            axis=axis,
            phase=phase,
            goal_position=position[-1].copy(),
            goal_angle=float(angle[-1]),
            goal_axis=axis_goal.copy(),
            time_scale=1.0,
        )
        return cls(p, centers, widths, weights, demo, amplitude)

    @classmethod
    def from_demonstration(cls, demonstration: Demonstration, params: DmpParams = DmpParams()) -> RiemannianDmp:
        """Learn from a demonstration's wrist pose (``t``, ``wrist_position``, ``wrist_quaternion``)."""
        return cls.learn(demonstration.t, demonstration.wrist_position, demonstration.wrist_quaternion, params)

    # ----------------------------------------------------------------- execution

    @property
    def demo_duration(self) -> float:
        """Length of the demonstration [s]."""
        return float(self.demonstration.t[-1])

    @property
    def duration(self) -> float:
        """Execution length at the current τ: T_demo · τ / τ_learn [s]."""
        return self.demo_duration * self._tau / self.params.tau

    def reset(
        self,
        start_position: np.ndarray | None = None,
        start_quaternion: np.ndarray | None = None,
        goal_position: np.ndarray | None = None,
        goal_quaternion: np.ndarray | None = None,
        tau: float | None = None,
    ) -> None:
        """Start a new execution at rest, at s = 1, time 0.

        Args:
            start_position: start p_0 [m], (3,); default the demonstrated start.
            start_quaternion: start orientation w-x-y-z, (4,); default the demonstrated start.
            goal_position: goal p_g [m], (3,); default the demonstrated goal.
            goal_quaternion: goal orientation w-x-y-z, (4,); default the demonstrated goal.
            tau: execution τ [s]; default ``params.tau`` (then the execution lasts as long
                as the demonstration).

        Start and goal orientations are split into angle and axis with the demonstrated
        start and goal as references (closest equivalent representation).
        """
        demo = self.demonstration
        p0 = demo.position[0] if start_position is None else _vector(start_position, 3, "start_position")
        pg = demo.goal_position if goal_position is None else _vector(goal_position, 3, "goal_position")
        if start_quaternion is None:
            theta0, v0 = float(demo.angle[0]), demo.axis[0]
        else:
            theta0, v0 = quaternion_to_angle_axis(_vector(start_quaternion, 4, "start_quaternion"), demo.angle[0], demo.axis[0])
        if goal_quaternion is None:
            theta_g, vg = demo.goal_angle, demo.goal_axis
        else:
            theta_g, vg = quaternion_to_angle_axis(_vector(goal_quaternion, 4, "goal_quaternion"), demo.goal_angle, demo.goal_axis)
        self._y = [float(p0[0]), float(p0[1]), float(p0[2]), float(theta0)]
        self._z = [0.0, 0.0, 0.0, 0.0]
        self._g = [float(pg[0]), float(pg[1]), float(pg[2]), float(theta_g)]
        v0 = v0 / np.linalg.norm(v0)
        vg = vg / np.linalg.norm(vg)
        self._v = [float(v0[0]), float(v0[1]), float(v0[2])]
        self._axis0 = list(self._v)
        self._lam = [0.0, 0.0, 0.0]
        self._vg = [float(vg[0]), float(vg[1]), float(vg[2])]
        self._axis_scale = float(sphere_distance(vg, v0)) if self._scaled_axis else 1.0
        self._s = 1.0
        self._t = 0.0
        self.set_tau(self.params.tau if tau is None else tau)

    def set_tau(self, tau: float) -> None:
        """Change the execution τ [s] now (online time scaling)."""
        tau = float(tau)
        if not (math.isfinite(tau) and tau > 0.0):
            raise DmpError(f"tau: {tau!r} must be a positive number of seconds")
        self._tau = tau

    def set_goal(self, goal_position: np.ndarray | None = None, goal_quaternion: np.ndarray | None = None) -> None:
        """Move the goal online; the orientation is split with the current goal as reference.

        Eq 2's forcing scale d(v_g, v_0) is updated with the new axis goal.
        """
        if goal_position is not None:
            pg = _vector(goal_position, 3, "goal_position")
            self._g[0:3] = [float(pg[0]), float(pg[1]), float(pg[2])]
        if goal_quaternion is not None:
            theta_g, vg = quaternion_to_angle_axis(_vector(goal_quaternion, 4, "goal_quaternion"), self._g[3], np.array(self._vg))
            self._g[3] = float(theta_g)
            self._vg = [float(vg[0]), float(vg[1]), float(vg[2])]
            if self._scaled_axis:
                self._axis_scale = float(sphere_distance(vg, np.array(self._axis0)))

    def set_position_state(self, position: np.ndarray, velocity: np.ndarray | None = None) -> None:
        """Overwrite the position channels' state (e.g. feed back seed 001's eqs 21-22).

        Args:
            position: new p [m], (3,).
            velocity: new ṗ [m/s], (3,), stored as z = τ ṗ; None keeps z.
        """
        p = _vector(position, 3, "position")
        self._y[0:3] = [float(p[0]), float(p[1]), float(p[2])]
        if velocity is not None:
            v = _vector(velocity, 3, "velocity")
            self._z[0:3] = [float(v[0]) * self._tau, float(v[1]) * self._tau, float(v[2]) * self._tau]

    def step(self, dt: float) -> None:
        """Advance the DMP by ``dt`` seconds (semi-implicit Euler; exact canonical decay).

        Reads of :attr:`position`, :attr:`quaternion` etc. afterwards give the new state.
        """
        tau = self._tau
        if dt != self._dt_cached or tau != self._tau_cached:
            if not dt > 0.0:
                raise DmpError(f"dt: {dt!r} must be a positive number of seconds")
            self._decay = math.exp(-self.params.alpha_s * dt / tau)
            self._k = dt / tau
            self._dt_cached = dt
            self._tau_cached = tau
        k = self._k
        s = self._s
        psi = self._psi
        np.subtract(self.centers, s if s > self._c_min else self._c_min, out=psi)
        np.multiply(psi, psi, out=psi)
        np.multiply(psi, self._neg_h, out=psi)
        np.exp(psi, out=psi)
        np.dot(self._weights_t, psi, out=self._forcing)
        inv = 1.0 / _add_reduce(psi)  # = psi.sum() without its Python-level wrapper
        f = self._forcing.tolist()

        # eq 1: position x, y, z and angle θ
        ac, abc = self._ac, self._abc
        # unrolled over the four channels (same operations, same order as a loop)
        y0, y1, y2, y3 = self._y
        z0, z1, z2, z3 = self._z
        g0, g1, g2, g3 = self._g
        f0, f1, f2, f3, f4, f5, f6 = f
        z0 += (abc * (g0 - y0) - ac * z0 + f0 * inv) * k
        z1 += (abc * (g1 - y1) - ac * z1 + f1 * inv) * k
        z2 += (abc * (g2 - y2) - ac * z2 + f2 * inv) * k
        z3 += (abc * (g3 - y3) - ac * z3 + f3 * inv) * k
        y0 += z0 * k
        y1 += z1 * k
        y2 += z2 * k
        y3 += z3 * k
        self._y = [y0, y1, y2, y3]
        self._z = [z0, z1, z2, z3]

        # eq 2 on S² via the log map (see module docstring)
        vx, vy, vz = self._v
        lx, ly, lz = self._lam
        gx, gy, gz = self._vg
        c = vx * gx + vy * gy + vz * gz
        ux, uy, uz = gx - c * vx, gy - c * vy, gz - c * vz
        sn = math.sqrt(ux * ux + uy * uy + uz * uz)
        if sn > 1e-12:
            d = math.atan2(sn, c) / sn
            ux, uy, uz = ux * d, uy * d, uz * d
        elif c > 0.0:
            ux = uy = uz = 0.0
        else:
            ux, uy, uz = self._antipodal_direction()
        fs = self._axis_scale * inv
        fx, fy, fz = f4 * fs, f5 * fs, f6 * fs
        fv = fx * vx + fy * vy + fz * vz
        ar, abr = self._ar, self._abr
        lx += (abr * ux - ar * lx + fx - fv * vx) * k
        ly += (abr * uy - ar * ly + fy - fv * vy) * k
        lz += (abr * uz - ar * lz + fz - fv * vz) * k
        lv = lx * vx + ly * vy + lz * vz
        lx, ly, lz = lx - lv * vx, ly - lv * vy, lz - lv * vz
        speed = math.sqrt(lx * lx + ly * ly + lz * lz)
        step = speed * k
        if step > 1e-15:
            ex, ey, ez = lx / speed, ly / speed, lz / speed
            cs, sn = math.cos(step), math.sin(step)
            nx, ny, nz = cs * vx + sn * ex, cs * vy + sn * ey, cs * vz + sn * ez
            norm = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx * norm, ny * norm, nz * norm
            # transport of λ along its own geodesic: it stays the geodesic's tangent
            tx, ty, tz = cs * ex - sn * vx, cs * ey - sn * vy, cs * ez - sn * vz
            tn = nx * tx + ny * ty + nz * tz
            self._v = [nx, ny, nz]
            self._lam = [(tx - tn * nx) * speed, (ty - tn * ny) * speed, (tz - tn * nz) * speed]
        else:
            self._lam = [lx, ly, lz]

        self._s = s * self._decay
        self._t += dt

    def _antipodal_direction(self) -> tuple[float, float, float]:
        """Log direction (norm π) when v is antipodal to v_g: along λ, else a fixed perpendicular."""
        v = np.array(self._v)
        lam = np.array(self._lam)
        lam -= (lam @ v) * v
        n = float(np.linalg.norm(lam))
        direction = lam / n if n > 1e-12 else _perpendicular(v)
        return tuple(float(x) * math.pi for x in direction)

    def rollout(
        self,
        dt: float = 0.002,
        duration: float | None = None,
        start_position: np.ndarray | None = None,
        start_quaternion: np.ndarray | None = None,
        goal_position: np.ndarray | None = None,
        goal_quaternion: np.ndarray | None = None,
        tau: float | None = None,
    ) -> DmpTrajectory:
        """Reset (see :meth:`reset`) and integrate with fixed ``dt`` [s] for ``duration`` [s].

        ``duration`` defaults to :attr:`duration` (the demonstration's length scaled by
        τ / τ_learn). Uses :meth:`step`, so it matches online execution exactly.
        """
        self.reset(start_position, start_quaternion, goal_position, goal_quaternion, tau)
        total = self.duration if duration is None else float(duration)
        n = int(round(total / dt))
        if n < 1:
            raise DmpError(f"duration: {total!r} s is shorter than one step of {dt!r} s")
        ys = np.empty((n + 1, 4))
        zs = np.empty((n + 1, 4))
        vs = np.empty((n + 1, 3))
        ss = np.empty(n + 1)
        ts = np.empty(n + 1)
        for i in range(n + 1):
            if i:
                self.step(dt)
            ys[i] = self._y
            zs[i] = self._z
            vs[i] = self._v
            ss[i] = self._s
            ts[i] = self._t
        return DmpTrajectory(
            t=ts,
            position=ys[:, :3],
            velocity=zs[:, :3] / self._tau,
            quaternion=angle_axis_to_quaternion(ys[:, 3], vs),
            angle=ys[:, 3].copy(),
            axis=vs,
            phase=ss,
            goal_position=np.array(self._g[:3]),
            goal_angle=self._g[3],
            goal_axis=np.array(self._vg),
            time_scale=self._tau / self.params.tau,
        )

    # --------------------------------------------------------------------- state

    @property
    def time(self) -> float:
        """Time since :meth:`reset` [s]."""
        return self._t

    @property
    def phase(self) -> float:
        """Canonical phase s (eq 5)."""
        return self._s

    @property
    def tau(self) -> float:
        """Current execution τ [s]."""
        return self._tau

    @property
    def position(self) -> np.ndarray:
        """Reference position p [m], (3,) (a new array)."""
        return np.array(self._y[:3])

    @property
    def velocity(self) -> np.ndarray:
        """Reference linear velocity ṗ = z / τ [m/s], (3,)."""
        r = 1.0 / self._tau
        z = self._z
        return np.array([z[0] * r, z[1] * r, z[2] * r])

    @property
    def angle(self) -> float:
        """Signed quaternion angle θ [rad]."""
        return self._y[3]

    @property
    def axis(self) -> np.ndarray:
        """Unit rotation axis v, (3,)."""
        return np.array(self._v)

    @property
    def quaternion(self) -> np.ndarray:
        """Reference orientation w-x-y-z, (4,) (sign continuous along the execution)."""
        half = 0.5 * self._y[3]
        s = math.sin(half)
        return np.array([math.cos(half), s * self._v[0], s * self._v[1], s * self._v[2]])

    @property
    def angular_velocity(self) -> np.ndarray:
        """Reference angular velocity in the world frame [rad/s], (3,).

        ω = θ̇ v + sin θ v̇ + (1 − cos θ) v × v̇, with θ̇ = z_θ / τ and v̇ = λ / τ.
        """
        theta = self._y[3]
        r = 1.0 / self._tau
        vx, vy, vz = self._v
        dx, dy, dz = self._lam[0] * r, self._lam[1] * r, self._lam[2] * r
        rate, sn, vc = self._z[3] * r, math.sin(theta), 1.0 - math.cos(theta)
        return np.array(
            [
                rate * vx + sn * dx + vc * (vy * dz - vz * dy),
                rate * vy + sn * dy + vc * (vz * dx - vx * dz),
                rate * vz + sn * dz + vc * (vx * dy - vy * dx),
            ]
        )

    def reference_floats(self) -> tuple[float, ...]:
        """The reference state as 13 Python floats, for a control loop that allocates no arrays.

        ``(p_x, p_y, p_z, ṗ_x, ṗ_y, ṗ_z, q_w, q_x, q_y, q_z, ω_x, ω_y, ω_z)``: the values of
        :attr:`position` [m], :attr:`velocity` [m/s], :attr:`quaternion` (w-x-y-z) and
        :attr:`angular_velocity` [rad/s], bit for bit (the same operations).
        """
        y0, y1, y2, theta = self._y
        z0, z1, z2, z3 = self._z
        vx, vy, vz = self._v
        lx, ly, lz = self._lam
        r = 1.0 / self._tau
        half = 0.5 * theta
        s = math.sin(half)
        dx, dy, dz = lx * r, ly * r, lz * r
        rate, sn, vc = z3 * r, math.sin(theta), 1.0 - math.cos(theta)
        return (
            y0, y1, y2,
            z0 * r, z1 * r, z2 * r,
            math.cos(half), s * vx, s * vy, s * vz,
            rate * vx + sn * dx + vc * (vy * dz - vz * dy),
            rate * vy + sn * dy + vc * (vz * dx - vx * dz),
            rate * vz + sn * dz + vc * (vx * dy - vy * dx),
        )

    @property
    def goal_position(self) -> np.ndarray:
        """Current position goal [m], (3,)."""
        return np.array(self._g[:3])

    @property
    def goal_quaternion(self) -> np.ndarray:
        """Current orientation goal w-x-y-z, (4,), as the DMP represents it."""
        return angle_axis_to_quaternion(np.asarray(self._g[3]), np.array(self._vg))


def _sphere_derivatives(time: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and covariant acceleration of a curve on S² (T, 3) sampled at ``time`` (T,).

    Central differences of log maps (one-sided at the ends); the acceleration differences
    velocities parallel-transported to the middle sample.
    """
    vel = np.empty_like(axis)
    span = time[2:] - time[:-2]
    vel[1:-1] = (sphere_log(axis[1:-1], axis[2:]) - sphere_log(axis[1:-1], axis[:-2])) / span[:, None]
    vel[0] = sphere_log(axis[0], axis[1]) / (time[1] - time[0])
    vel[-1] = -sphere_log(axis[-1], axis[-2]) / (time[-1] - time[-2])
    acc = np.empty_like(axis)
    ahead = sphere_transport(axis[2:], axis[1:-1], vel[2:])
    behind = sphere_transport(axis[:-2], axis[1:-1], vel[:-2])
    acc[1:-1] = (ahead - behind) / span[:, None]
    acc[0] = (sphere_transport(axis[1], axis[0], vel[1]) - vel[0]) / (time[1] - time[0])
    acc[-1] = (vel[-1] - sphere_transport(axis[-2], axis[-1], vel[-2])) / (time[-1] - time[-2])
    return vel, acc


def _vector(value: np.ndarray, size: int, name: str) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (size,) or not np.all(np.isfinite(v)):
        raise DmpError(f"{name}: expected a finite ({size},) array, got shape {v.shape} {np.array2string(v.ravel()[:6], separator=', ')}")
    if size == 4 and np.linalg.norm(v) < 1e-12:
        raise DmpError(f"{name}: zero quaternion")
    return v


__all__ = [
    "AXIS_UNDEFINED_BELOW",
    "DmpError",
    "DmpParams",
    "DmpTrajectory",
    "Reachability",
    "RiemannianDmp",
    "Similarity",
    "angle_axis_to_quaternion",
    "quaternion_to_angle_axis",
    "quaternions_to_angle_axis",
    "reachability",
    "similarity",
    "sphere_distance",
    "sphere_exp",
    "sphere_log",
    "sphere_transport",
]
