"""Gaussian-process Bayesian optimisation of the board pose (``learner: {kind: bayesian}``).

The alternative the GOLA-HRC paper cites and did not try (Snoek, Larochelle and Adams,
*Practical Bayesian Optimization of Machine Learning Algorithms*, NeurIPS 2012): a
Gaussian process models the worker's CAP over (height, pitch) from noisy task cycles, and
each next cycle goes where the expected improvement over the model's best is largest
(or the knowledge gradient, below).

* **Space**: the workspace box scaled to the unit square (height and pitch as fractions
  of their ranges), so length scales are unit-free.
* **First cycles**: the start pose (``p0_m``, ``o0_deg``: Table 1's, the Fixed pose) and
  ``initial_cycles - 1`` points of a scrambled Sobol sequence (SciPy), seeded.
* **Model** (scikit-learn's ``GaussianProcessRegressor``): a constant times a Matérn
  kernel (``matern_nu``, default 5/2) with one length scale per axis, plus a white-noise term for the cycle-to-cycle
  noise of the perceived CAP (lifter and posture noise); targets standardised;
  hyper-parameters by maximum marginal likelihood, with ``optimizer_restarts`` seeded
  restarts.
  With ``trend: quadratic`` the kernel also has a polynomial term, a quadratic trend in
  height and pitch fitted with the rest (Rasmussen and Williams, *Gaussian Processes for
  Machine Learning*, 2006, sec. 2.7), so the model's mean keeps the landscape's bowl shape
  where the cycles are few, such as at the workspace's edges.
* **Next cycle**: the maximum of the expected improvement (Jones, Schonlau and Welch,
  1998) over the model's lowest mean at the measured poses (the noisy-incumbent form),
  searched on a ``candidate_step_m`` × ``candidate_step_deg`` lattice of the workspace;
  or, with ``acquisition: knowledge_gradient``, the maximum of the knowledge gradient
  (Frazier, Powell and Dayanik, *The knowledge-gradient policy for correlated normal
  beliefs*, INFORMS J. Computing 21, 2009) on a ``kg_step_m`` × ``kg_step_deg`` lattice:
  how far one more cycle at a pose is expected to lower the model's lowest mean on that
  lattice, averaged over ``kg_samples`` equally spaced quantiles of the cycle's outcome;
  the last ``exploit_cycles`` cycles (default none) go to the lowest posterior mean instead.
* **Learnt pose**: the lowest posterior mean on that lattice after the last cycle
  (before three cycles: the lowest CAP measured).
* **Stop**: after ``max_cycles`` task cycles (the budget); there is no early stop.

Every random number (Sobol scrambling, restarts) comes from seeds drawn from the
generator the run is given; the same state gives the same poses bit for bit.
"""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
from pydantic import Field

from apparatus.gola.board_frame import BoardWorkspace
from apparatus.gola.learners.interface import CheckedCycles, Evaluate, LearnerResult, TracePoint, from_unit_box, to_unit_box
from apparatus.interface import Params


class BayesianParams(Params):
    """Settings of the Bayesian-optimisation learner (module docstring)."""

    kind: Literal["bayesian"] = Field(description="the learner: Gaussian-process Bayesian optimisation (expected improvement or knowledge gradient)")
    max_cycles: int = Field(18, ge=2, le=200, description="budget: task cycles before the learner stops [cycles]")
    initial_cycles: int = Field(5, ge=3, le=50, description="cycles before the model chooses: the start pose, then scrambled Sobol points [cycles]")
    p0_m: float = Field(1.055, ge=0.0, le=2.5, description="start pose height, the first cycle [m] (the GOLA-HRC paper's P_0)")
    o0_deg: float = Field(0.0, ge=-90.0, le=90.0, description="start pose pitch, the first cycle [deg] (the GOLA-HRC paper's O_0)")
    candidate_step_m: float = Field(0.01, gt=0.0, le=0.5, description="height spacing of the lattice the acquisition and the learnt pose are searched on [m]")
    candidate_step_deg: float = Field(1.0, gt=0.0, le=45.0, description="pitch spacing of that lattice [deg]")
    xi: float = Field(0.01, ge=0.0, le=1.0, description="expected-improvement margin, in standard deviations of the measured CAPs")
    noise_bounds: tuple[float, float] = Field((1e-4, 1.0), description="range of the white-noise variance, in units of the standardised CAP's variance")
    optimizer_restarts: int = Field(2, ge=0, le=20, description="seeded restarts of the marginal-likelihood fit")
    length_scale_bounds: tuple[float, float] = Field((0.05, 5.0), description="range of the kernel's length scales, as fractions of the height and pitch ranges")
    matern_nu: Literal[0.5, 1.5, 2.5] = Field(
        2.5, description="smoothness of the Matérn kernel: 2.5 twice differentiable, 1.5 once (CAP is piecewise linear in the joint angles, "
        "so its landscape has kinks), 0.5 continuous only")
    output_transform: Literal["none", "yeo_johnson"] = Field(
        "none", description="transform of the measured CAPs before the model: none, or a fitted Yeo-Johnson power transform "
        "(output warping, as HEBO does: a few steep high values weigh less; the log's model_mean and model_sd are then in its units)")
    acquisition: Literal["expected_improvement", "knowledge_gradient"] = Field(
        "expected_improvement", description="how the next cycle is chosen: the largest expected improvement over the best measured pose, or "
        "the largest knowledge gradient, the expected fall of the model's lowest mean that one more cycle there would bring "
        "(it values what the cycle teaches about the pose to leave, which is what the learner is judged by)")
    kg_step_m: float = Field(0.05, gt=0.0, le=0.5, description="height spacing of the coarser lattice the knowledge gradient is computed on [m]")
    kg_step_deg: float = Field(5.0, gt=0.0, le=45.0, description="pitch spacing of that lattice [deg]")
    kg_samples: int = Field(32, ge=4, le=1024, description="outcomes of the one more cycle the knowledge gradient averages over: "
                            "equally spaced quantiles of the normal, so no random numbers")
    exploit_cycles: int = Field(0, ge=0, le=50, description="last cycles that go to the lowest posterior mean instead of the acquisition's choice [cycles]")
    trend: Literal["none", "quadratic"] = Field(
        "none", description="the model's trend: none (a constant mean, as Snoek et al. 2012), or a quadratic in height and pitch whose "
        "coefficients the model fits with the rest (a polynomial kernel term: Rasmussen and Williams 2006, sec. 2.7), which carries "
        "the bowl of a worker's CAP landscape out to the workspace's edges, where most optima lie")
    recommend: Literal["posterior_mean", "measured"] = Field(
        "posterior_mean", description="learnt pose: the lowest posterior mean on the lattice, or the measured pose with the lowest posterior mean")


def _lattice(workspace: BoardWorkspace, step_m: float, step_deg: float) -> np.ndarray:
    """(N, 2) candidate poses every ``step_m`` [m] and ``step_deg`` [deg], in unit-box coordinates."""
    heights = np.arange(workspace.height_min_m, workspace.height_max_m + 1e-9, step_m)
    pitches = np.arange(workspace.pitch_min_deg, workspace.pitch_max_deg + 1e-9, step_deg)
    hh, pp = np.meshgrid(heights, pitches, indexing="ij")
    u = (hh.ravel() - workspace.height_min_m) / (workspace.height_max_m - workspace.height_min_m)
    v = (pp.ravel() - workspace.pitch_min_deg) / (workspace.pitch_max_deg - workspace.pitch_min_deg)
    return np.column_stack([u, v])


def _centred(x: np.ndarray) -> np.ndarray:
    """Unit-box coordinates moved to the box's centre: the quadratic trend's prior is then the same at every edge."""
    return x - 0.5


def _model(params: BayesianParams, seed: int):
    """The Gaussian process; with a trend, a pipeline that centres the inputs first (both take ``predict(x, return_std=...)``)."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, DotProduct, Exponentiation, Matern, WhiteKernel
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import FunctionTransformer

    kernel = (ConstantKernel(1.0, (1e-2, 1e2)) * Matern(length_scale=(0.3, 0.3), length_scale_bounds=params.length_scale_bounds, nu=params.matern_nu)
              + WhiteKernel(0.1, noise_level_bounds=params.noise_bounds))
    if params.trend == "quadratic":
        # (x.x' + 1)^2 spans 1, u, v, u^2, v^2 and uv: a Bayesian quadratic regression whose prior scale is fitted with the rest
        kernel = kernel + ConstantKernel(0.1, (1e-3, 1e2)) * Exponentiation(DotProduct(sigma_0=1.0, sigma_0_bounds="fixed"), 2)
    gp = GaussianProcessRegressor(kernel=kernel, normalize_y=True, n_restarts_optimizer=params.optimizer_restarts, random_state=seed)
    if params.trend == "none":
        return gp
    return make_pipeline(FunctionTransformer(_centred), gp)


def _expected_improvement(mean: np.ndarray, sd: np.ndarray, best: float, xi: float) -> np.ndarray:
    """EI of minimisation: ``E[max(best - xi - f, 0)]`` for ``f ~ N(mean, sd^2)``."""
    from scipy.stats import norm

    gain = best - xi - mean
    z = np.divide(gain, sd, out=np.zeros_like(gain), where=sd > 0)
    return np.where(sd > 0, gain * norm.cdf(z) + sd * norm.pdf(z), np.maximum(gain, 0.0))


def _noise_variance(model) -> float:
    """The fitted white-noise variance of a model from :func:`_model`, in the targets' units."""
    from sklearn.gaussian_process.kernels import WhiteKernel

    gp = model[-1] if hasattr(model, "steps") else model
    level = sum(k.noise_level for k in gp.kernel_.get_params().values() if isinstance(k, WhiteKernel))
    # normalize_y: the kernel is fitted to the targets divided by their SD, which scikit-learn keeps only as _y_train_std
    return float(level) * float(gp._y_train_std) ** 2


def _knowledge_gradient(mean: np.ndarray, cov: np.ndarray, noise: float, samples: int) -> np.ndarray:
    """Knowledge gradient (N,) of one cycle at each of N points, the lowest mean taken over the same points.

    After a cycle at ``c`` with outcome ``y`` the posterior mean becomes
    ``mean + latent[:, c] (y - mean[c]) / var_y[c]``, where ``latent`` is the covariance of
    the noise-free CAP and ``var_y = diag(cov)`` the outcome's variance, so that
    ``(y - mean[c]) / sqrt(var_y[c])`` is standard normal. The knowledge gradient is the
    expected fall of the lowest mean, here averaged over ``samples`` equally spaced
    quantiles of that normal.

    Args:
        mean: (N,) posterior mean.
        cov: (N, N) posterior covariance of an outcome at each point (the white noise on its diagonal).
        noise: the white-noise variance on that diagonal, in the same units.
        samples: quantiles averaged over.
    """
    from scipy.stats import norm

    var_y = np.clip(np.diag(cov), 1e-12, None)
    latent = cov - noise * np.eye(len(mean))
    change = latent / np.sqrt(var_y)[None, :]  # column c: change of the mean per standard-normal unit of a cycle at c
    z = norm.ppf((np.arange(samples) + 0.5) / samples)
    lowest = mean.min()
    return np.array([lowest - np.min(mean[:, None] + change[:, c, None] * z[None, :], axis=0).mean() for c in range(len(mean))])


def _transformed(y: np.ndarray, kind: str) -> np.ndarray:
    """The model's targets: the CAPs, or their Yeo-Johnson transform (monotone: the order of poses is kept)."""
    if kind == "none":
        return y
    from sklearn.preprocessing import PowerTransformer

    return PowerTransformer(method="yeo-johnson", standardize=True).fit_transform(y.reshape(-1, 1)).ravel()


class BayesianLearner:
    """Gaussian-process Bayesian optimisation as a :class:`~apparatus.gola.learners.interface.Learner`."""

    kind = "bayesian"

    def __init__(self, params: BayesianParams) -> None:
        self.params = params

    def run(self, evaluate: Evaluate, workspace: BoardWorkspace, rng: np.random.Generator) -> LearnerResult:
        """Up to ``max_cycles`` cycles; one log row per cycle (the pose, its CAP, the model there, the pose it would leave)."""
        from threadpoolctl import threadpool_limits

        # a model of a few points: threaded BLAS only adds contention (10x slower on a shared 2-core machine)
        with threadpool_limits(1):
            return self._run(evaluate, workspace, rng)

    def _run(self, evaluate: Evaluate, workspace: BoardWorkspace, rng: np.random.Generator) -> LearnerResult:
        from scipy.stats import qmc

        params = self.params
        seeds = rng.integers(1, 2**31 - 1, size=2)
        cycles = CheckedCycles(evaluate, workspace)
        candidates = _lattice(workspace, params.candidate_step_m, params.candidate_step_deg)
        coarse = _lattice(workspace, params.kg_step_m, params.kg_step_deg) if params.acquisition == "knowledge_gradient" else None
        n_init = min(params.initial_cycles, params.max_cycles)
        with warnings.catch_warnings():
            # SciPy warns when n is not a power of 2: the balance it means is for integration;
            # a handful of scrambled Sobol points is still spread over the box, which is all a first design needs
            warnings.filterwarnings("ignore", message="The balance properties of Sobol", category=UserWarning)
            sobol = qmc.Sobol(d=2, scramble=True, seed=int(seeds[0])).random(max(n_init - 1, 1))
        start = tuple(float(v) for v in workspace.clip(params.p0_m, params.o0_deg))
        planned = [start, *(from_unit_box(workspace, *u) for u in sobol[: n_init - 1])]

        x: list[tuple[float, float]] = []  # measured poses in unit-box coordinates
        measured: list[tuple[float, float]] = []
        y: list[float] = []
        rows: list[dict[str, float]] = []
        trace: list[TracePoint] = []
        learnt = start
        gp = None
        targets = np.empty(0)  # the model's targets, set with each fit
        for k in range(params.max_cycles):
            model_mean = model_sd = acquisition = float("nan")
            if k < n_init or gp is None:
                u = planned[k]
            else:
                exploit = k >= params.max_cycles - params.exploit_cycles
                if params.acquisition == "knowledge_gradient" and not exploit:
                    points = coarse
                    mean, cov = gp.predict(coarse, return_cov=True)
                    score, sd = _knowledge_gradient(mean, cov, _noise_variance(gp), params.kg_samples), np.sqrt(np.diag(cov))
                else:
                    points = candidates
                    mean, sd = gp.predict(candidates, return_std=True)
                    best = float(gp.predict(np.array(x)).min())
                    score = _expected_improvement(mean, sd, best, params.xi * float(np.std(targets)))
                i = int(np.argmin(mean)) if exploit else int(np.argmax(score))
                u, model_mean, model_sd, acquisition = points[i], float(mean[i]), float(sd[i]), float(score[i])
                u = from_unit_box(workspace, *u)
            p, o, cap = cycles(*u)
            x.append(to_unit_box(workspace, p, o))
            measured.append((p, o))
            y.append(cap)
            if len(y) >= 3:
                # one fit per cycle: it gives the pose to leave now and the next cycle's acquisition
                targets = _transformed(np.array(y), params.output_transform)
                gp = self._fit(np.array(x), targets, int(seeds[1]) + k)
                if params.recommend == "posterior_mean":
                    learnt = from_unit_box(workspace, *candidates[int(np.argmin(gp.predict(candidates)))])
                else:
                    learnt = measured[int(np.argmin(gp.predict(np.array(x))))]
            else:
                learnt = measured[int(np.argmin(y))]
            trace.append(TracePoint(cycles.count, *learnt))
            rows.append({"height_m": p, "pitch_deg": o, "cap": cap, "model_mean": model_mean, "model_sd": model_sd,
                         params.acquisition: acquisition, "learnt_height_m": learnt[0], "learnt_pitch_deg": learnt[1]})
        return LearnerResult(kind=self.kind, height_m=learnt[0], pitch_deg=learnt[1], cycles=cycles.count, converged=False,
                             rows=tuple(rows), row_cycles=tuple(range(cycles.count)), trace=tuple(trace))

    def _fit(self, x: np.ndarray, y: np.ndarray, seed: int):
        gp = _model(self.params, seed)
        with warnings.catch_warnings():
            # a hyper-parameter on its bound is expected with few cycles; the fit is still used
            warnings.simplefilter("ignore")
            gp.fit(x, y)
        return gp


__all__ = ["BayesianLearner", "BayesianParams"]
