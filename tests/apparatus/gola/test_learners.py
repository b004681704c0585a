"""Every board-pose learner on analytic CAP bowls: minimum within budget, seeds, reach limits, the log."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

from apparatus.gola.board_frame import BoardWorkspace
from apparatus.gola.conditions import GolaConditionSettings
from apparatus.gola.learners.bayesian import BayesianParams
from apparatus.gola.learners.choice import LEARNER_KINDS, LearnerParams, learner_for
from apparatus.gola.learners.cmaes import CmaesParams
from apparatus.gola.learners.gola import GolaParams, run_gola
from apparatus.gola.learners.grid import GridLearner, GridParams
from apparatus.gola.learners.interface import Learner, LearnerError
from apparatus.gola.station_spec import GolaSimSpec

WORKSPACE = BoardWorkspace()
P_STAR, O_STAR = 1.25, 30.0


def bowl(height_m: float, pitch_deg: float) -> float:
    """Minimum 4.0 at (1.25 m, 30 deg): 20 CAP/m^2 and 6 CAP/rad^2 (the GOLA-HRC tests' bowl)."""
    return 4.0 + 20.0 * (height_m - P_STAR) ** 2 + 6.0 * math.radians(pitch_deg - O_STAR) ** 2


class Recording:
    def __init__(self, f, noise: float = 0.0, seed: int = 0):
        self.f, self.noise, self.rng = f, noise, np.random.default_rng(seed)
        self.calls: list[tuple[float, float, float]] = []

    def __call__(self, height_m: float, pitch_deg: float) -> float:
        value = self.f(height_m, pitch_deg) + self.noise * self.rng.normal()
        self.calls.append((height_m, pitch_deg, value))
        return value


# each learner with the budget it is tested at, and the true-CAP regret it must reach on the clean bowl
BUDGETS = {
    "gola_normalised": (GolaParams(step_scale="normalised", eps=0.01, max_iterations=30), 90, 0.05),
    "bayesian": (BayesianParams(kind="bayesian", max_cycles=18, optimizer_restarts=0, candidate_step_m=0.02, candidate_step_deg=2.0), 18, 0.05),
    "cmaes": (CmaesParams(kind="cmaes", max_cycles=60), 60, 0.05),
    # the 21 x 12 lattice (0.05 m x 10 deg) holds the minimum itself
    "grid": (GridParams(kind="grid", heights=21, pitches=12, max_cycles=252), 252, 1e-9),
}


FAST = {"bayesian": {"optimizer_restarts": 0, "candidate_step_m": 0.05, "candidate_step_deg": 5.0}}
"""Settings that keep a test of the Bayesian learner's bookkeeping quick (fewer candidates, one fit per cycle)."""


@pytest.mark.parametrize("name", BUDGETS)
def test_each_learner_finds_the_bowls_minimum_within_its_budget(name):
    params, budget, tolerance = BUDGETS[name]
    f = Recording(bowl)
    result = learner_for(params).run(f, WORKSPACE, np.random.default_rng(1))
    assert result.cycles == len(f.calls) <= budget
    assert bowl(result.height_m, result.pitch_deg) - 4.0 < tolerance


@pytest.mark.parametrize("kind", ["bayesian", "cmaes"])
def test_same_seed_same_result_and_another_seed_another(kind):
    params = TypeAdapter(LearnerParams).validate_python({"kind": kind, "max_cycles": 8, **FAST.get(kind, {})})

    def run(seed: int):
        return learner_for(params).run(Recording(bowl, noise=0.3, seed=5), WORKSPACE, np.random.default_rng(seed))

    first, again, other = run(3), run(3), run(4)
    # repr: the model's fields are NaN before it is fitted, and NaN != NaN
    assert repr(first.rows) == repr(again.rows) and (first.height_m, first.pitch_deg) == (again.height_m, again.pitch_deg)
    assert repr(first.rows) != repr(other.rows)


def test_cmaes_leaves_numpys_global_state_as_it_was():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    learner_for(CmaesParams(kind="cmaes", max_cycles=6)).run(bowl, WORKSPACE, np.random.default_rng(0))
    assert (np.random.get_state()[1] == before).all()


def far_corner(height_m: float, pitch_deg: float) -> float:
    """A bowl whose minimum (2.2 m, 120 deg) lies outside the reach: the best reachable pose is the box's corner."""
    return 4.0 + 20.0 * (height_m - 2.2) ** 2 + 6.0 * math.radians(pitch_deg - 120.0) ** 2


@pytest.mark.parametrize("kind", LEARNER_KINDS)
def test_every_pose_asked_for_and_left_is_inside_the_reach(kind):
    ws = BoardWorkspace(height_min_m=0.8, height_max_m=1.4, pitch_min_deg=-10.0, pitch_max_deg=50.0)
    params = TypeAdapter(LearnerParams).validate_python({"kind": kind, **FAST.get(kind, {})} if kind != "gola" else {})
    f = Recording(far_corner, noise=0.2)
    result = learner_for(params).run(f, ws, np.random.default_rng(2))
    for p, o, _ in f.calls:
        assert ws.contains(p, o), (p, o)
    assert ws.contains(result.height_m, result.pitch_deg)
    for point in result.trace:
        assert ws.contains(point.height_m, point.pitch_deg)


@pytest.mark.parametrize("kind", ["bayesian", "cmaes", "grid"])
def test_the_log_has_one_row_per_probe_in_order_and_the_trace_follows_it(kind):
    params = TypeAdapter(LearnerParams).validate_python({"kind": kind, "max_cycles": 14, **FAST.get(kind, {})})
    f = Recording(bowl, noise=0.2)
    result = learner_for(params).run(f, WORKSPACE, np.random.default_rng(0))
    assert result.kind == kind and isinstance(learner_for(params), Learner)
    assert result.cycles == 14 == len(result.rows) == len(result.trace)
    assert result.row_cycles == tuple(range(14))
    assert [(r["height_m"], r["pitch_deg"], r["cap"]) for r in result.rows] == f.calls
    assert [t.cycles for t in result.trace] == list(range(1, 15))
    assert (result.trace[-1].height_m, result.trace[-1].pitch_deg) == (result.height_m, result.pitch_deg)
    assert all((r["learnt_height_m"], r["learnt_pitch_deg"]) == (t.height_m, t.pitch_deg) for r, t in zip(result.rows, result.trace))


def test_gola_as_a_learner_is_run_gola_with_one_row_per_iteration_and_its_centre_cycle():
    params = GolaParams(max_iterations=5)
    result = learner_for(params).run(bowl, WORKSPACE, np.random.default_rng(0))
    expected = run_gola(bowl, params, clip=WORKSPACE.clip)
    assert [dict(r) for r in result.rows] == [dict(r.values) for r in expected.log_rows()]
    assert result.row_cycles == tuple(3 * t for t in range(expected.iterations)) and result.cycles == 3 * expected.iterations
    assert (result.height_m, result.pitch_deg) == (expected.height_m, expected.pitch_deg)
    # after an iteration that did not stop, the pose it would leave is where the update moved the board
    assert [(t.height_m, t.pitch_deg) for t in result.trace[:-1]] == [(r.P, r.O) for r in expected.log[1:]]


def test_grid_measures_the_lattice_height_major_and_stops_at_the_budget():
    f = Recording(bowl)
    result = GridLearner(GridParams(kind="grid", heights=3, pitches=2, max_cycles=4)).run(f, WORKSPACE, np.random.default_rng(0))
    assert [(p, o) for p, o, _ in f.calls] == [(0.6, -30.0), (0.6, 80.0), (1.1, -30.0), (1.1, 80.0)]
    # the bowl is 9.0 at (1.1 m, 80 deg) and 11.0 at (1.1 m, -30 deg): the lowest measured is kept
    assert not result.converged and (result.height_m, result.pitch_deg) == (1.1, 80.0)


@pytest.mark.parametrize("kind", LEARNER_KINDS)
def test_a_non_finite_cap_is_a_learner_error(kind):
    params = TypeAdapter(LearnerParams).validate_python({"kind": kind})
    with pytest.raises(LearnerError, match="non-finite CAP"):
        learner_for(params).run(lambda p, o: float("nan"), WORKSPACE, np.random.default_rng(0))


# -- the protocol's learner section ------------------------------------------------------------
def test_a_learner_section_without_kind_is_gola_so_older_protocols_mean_what_they_meant():
    spec = GolaSimSpec.model_validate({"kind": "gola_sim", "learner": {"eps": 0.2}})
    assert isinstance(spec.learner, GolaParams) and spec.learner.eps == 0.2 and spec.learner.kind == "gola"
    assert isinstance(GolaSimSpec(kind="gola_sim").learner, GolaParams)


def test_an_unknown_learner_kind_lists_the_kinds():
    with pytest.raises(ValidationError, match=r"unknown learner kind \(choose one of: gola, bayesian, cmaes, grid\)"):
        GolaSimSpec.model_validate({"kind": "gola_sim", "learner": {"kind": "bo"}})


def test_a_learner_setting_of_another_kind_is_refused():
    with pytest.raises(ValidationError, match="eps"):
        GolaSimSpec.model_validate({"kind": "gola_sim", "learner": {"kind": "bayesian", "eps": 0.3}})


def test_a_condition_names_its_learner_only_when_learnt():
    settings = GolaConditionSettings(placement="learnt", learner={"kind": "bayesian", "max_cycles": 10})
    assert isinstance(settings.learner, BayesianParams) and settings.learner.max_cycles == 10
    with pytest.raises(ValidationError, match="a learner is for placement 'learnt', not 'fixed'"):
        GolaConditionSettings(placement="fixed", learner={"kind": "grid"})


# -- GOLA-HRC's gradient conventions -------------------------------------------------------------
def test_normalised_steps_do_not_depend_on_the_pitch_unit():
    radian = run_gola(bowl, GolaParams(step_scale="normalised", pitch_unit="radian"), clip=WORKSPACE.clip)
    degree = run_gola(bowl, GolaParams(step_scale="normalised", pitch_unit="degree"), clip=WORKSPACE.clip)
    assert len(radian.log) == len(degree.log) > 1
    np.testing.assert_allclose([(r.P, r.O, r.step_h, r.step_a) for r in radian.log], [(r.P, r.O, r.step_h, r.step_a) for r in degree.log], rtol=1e-12)
    np.testing.assert_allclose([r.values("radian")["grad_o_per_deg"] for r in radian.log], [r.values("degree")["grad_o_per_deg"] for r in degree.log],
                               rtol=1e-12)


def shallow(height_m: float, pitch_deg: float) -> float:
    """A shallower bowl: 5 CAP/m^2 and 6 CAP/rad^2, minimum at (1.25 m, 30 deg)."""
    return 4.0 + 5.0 * (height_m - P_STAR) ** 2 + 6.0 * math.radians(pitch_deg - O_STAR) ** 2


def test_normalised_steps_follow_the_slope_where_absolute_ones_saturate():
    # first iteration: CAP falls 0.18 across the 0.15 m height probe, 1.2 CAP/m
    absolute = run_gola(shallow, GolaParams(max_iterations=1)).log[0]
    normalised = run_gola(shallow, GolaParams(max_iterations=1, step_scale="normalised")).log[0]
    assert absolute.step_h == pytest.approx(0.2)  # 1.1 * 1.2 CAP/m = 1.3 m, clipped to s_p
    fraction = 1.1 * abs(normalised.grad_p) * 0.2  # l * |CAP per largest step|
    assert fraction < 1.0 and normalised.step_h == pytest.approx(fraction * 0.2)
    assert normalised.step_a == pytest.approx(min(1.1 * abs(normalised.grad_o) * math.pi / 180 * 30.0, 1.0) * 30.0)


def test_per_degree_the_pitch_barely_moves():
    per_degree = run_gola(bowl, GolaParams(max_iterations=1, pitch_unit="degree")).log[0]
    assert 0.0 < per_degree.step_a < 0.1  # 1.1 * (CAP change / 20 deg) in degrees


def test_the_bayesian_learner_may_leave_a_measured_pose():
    params = BayesianParams(kind="bayesian", max_cycles=8, recommend="measured", **FAST["bayesian"])
    f = Recording(bowl, noise=0.2)
    result = learner_for(params).run(f, WORKSPACE, np.random.default_rng(0))
    assert (result.height_m, result.pitch_deg) in [(p, o) for p, o, _ in f.calls]


def test_exploit_cycles_go_to_the_pose_the_model_would_leave():
    """Each of the last ``exploit_cycles`` cycles measures the lowest posterior mean of the fit before it."""
    params = BayesianParams(kind="bayesian", max_cycles=10, exploit_cycles=3, **FAST["bayesian"])
    rows = learner_for(params).run(Recording(bowl, noise=0.2), WORKSPACE, np.random.default_rng(0)).rows
    for before, row in zip(rows[6:9], rows[7:10]):
        assert (row["height_m"], row["pitch_deg"]) == pytest.approx((before["learnt_height_m"], before["learnt_pitch_deg"]))
    # before them the expected improvement chooses, and it chose elsewhere at least once
    assert any((r["height_m"], r["pitch_deg"]) != pytest.approx((b["learnt_height_m"], b["learnt_pitch_deg"])) for b, r in zip(rows[4:6], rows[5:7]))


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5])
def test_the_kernels_smoothness_is_the_settings(nu):
    from apparatus.gola.learners.bayesian import _model

    kernel = _model(BayesianParams(kind="bayesian", matern_nu=nu), 0).kernel
    assert kernel.k1.k2.nu == nu
    with pytest.raises(ValidationError):
        BayesianParams(kind="bayesian", matern_nu=2.0)


def test_the_yeo_johnson_targets_keep_the_order_of_the_caps_and_the_learner_still_finds_the_bowl():
    from apparatus.gola.learners.bayesian import _transformed

    y = np.array([7.9, 6.6, 9.4, 6.9, 12.0, 7.1])
    t = _transformed(y, "yeo_johnson")
    assert list(np.argsort(t)) == list(np.argsort(y)) and abs(t.mean()) < 1e-9 and t.std() == pytest.approx(1.0)
    assert _transformed(y, "none") is y
    params, budget, tolerance = BUDGETS["bayesian"]
    params = params.model_copy(update={"output_transform": "yeo_johnson"})
    result = learner_for(params).run(Recording(bowl), WORKSPACE, np.random.default_rng(1))
    assert bowl(result.height_m, result.pitch_deg) - 4.0 < tolerance


def edge_bowl(u: np.ndarray) -> np.ndarray:
    """A quadratic bowl in unit-box coordinates whose centre (0.5, 1.2) lies beyond the pitch limit (v = 1)."""
    return 6.0 + 4.0 * (u[:, 0] - 0.5) ** 2 + 3.0 * (u[:, 1] - 1.2) ** 2


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # noise-free targets put the noise level on its bound
def test_the_quadratic_trend_carries_the_bowl_to_the_edge_where_a_constant_mean_falls_back():
    """Fitted on cycles in the box's middle, the trend's model predicts the CAP at the pitch limit; the plain one does not."""
    from apparatus.gola.learners.bayesian import _model

    grid = np.linspace(0.2, 0.6, 4)
    x = np.array([(a, b) for a in grid for b in grid])
    edge = np.column_stack([np.linspace(0.0, 1.0, 11), np.ones(11)])
    errors = {}
    for trend in ("none", "quadratic"):
        model = _model(BayesianParams(kind="bayesian", trend=trend), 0)
        model.fit(x, edge_bowl(x))
        mean, sd = model.predict(edge, return_std=True)
        assert mean.shape == sd.shape == (11,)
        errors[trend] = float(np.max(np.abs(mean - edge_bowl(edge))))
    assert errors["quadratic"] < 0.05 < 0.3 < errors["none"], errors


@pytest.mark.parametrize("update", [{"trend": "quadratic"}, {"acquisition": "knowledge_gradient"}], ids=lambda u: next(iter(u.values())))
def test_with_a_trend_or_the_knowledge_gradient_the_learner_still_finds_the_bowl(update):
    params, budget, tolerance = BUDGETS["bayesian"]
    f = Recording(bowl)
    result = learner_for(params.model_copy(update=update)).run(f, WORKSPACE, np.random.default_rng(1))
    assert result.cycles == len(f.calls) == budget
    assert bowl(result.height_m, result.pitch_deg) - 4.0 < tolerance


def test_the_knowledge_gradient_of_independent_beliefs_is_the_closed_form():
    """Frazier, Powell and Dayanik (SIAM J. Control Optim. 47, 2008), independent normal beliefs, minimising:
    KG(x) = s f(-|mean_x - min_{x' != x} mean_x'| / s), f(z) = z Phi(z) + phi(z), s = var_x / sqrt(var_x + noise)."""
    from scipy.stats import norm

    from apparatus.gola.learners.bayesian import _knowledge_gradient

    mean = np.array([6.8, 7.0, 7.4, 6.9])
    latent = np.array([0.04, 0.25, 0.09, 0.01])
    noise = 0.02
    kg = _knowledge_gradient(mean, np.diag(latent + noise), noise, samples=1024)
    for x in range(4):
        s = latent[x] / math.sqrt(latent[x] + noise)
        z = -abs(mean[x] - np.delete(mean, x).min()) / s
        assert kg[x] == pytest.approx(s * (z * norm.cdf(z) + norm.pdf(z)), abs=2e-4)
    assert int(np.argmax(kg)) == 1  # the most uncertain, though not the lowest mean


def test_the_log_names_the_knowledge_gradient_of_each_chosen_pose():
    params = BayesianParams(kind="bayesian", max_cycles=8, acquisition="knowledge_gradient", kg_step_m=0.1, kg_step_deg=10.0, **FAST["bayesian"])
    result = learner_for(params).run(Recording(bowl, noise=0.2), WORKSPACE, np.random.default_rng(0))
    chosen = result.rows[-1]
    assert "expected_improvement" not in chosen and chosen["knowledge_gradient"] >= 0.0
    assert math.isnan(result.rows[0]["knowledge_gradient"])  # the first cycles are the start pose and Sobol points
