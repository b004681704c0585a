"""Every learner on the same virtual workers: task cycles, true-CAP regret, improvement recovered.

For each worker of the simulated station (enrolled as a study enrols them):

* **truth**: the CAP of the worker's noise-free posture (no camera, no lifter;
  :meth:`apparatus.gola.station.GolaStation.true_cap`) on a ``grid_step_m`` ×
  ``grid_step_deg`` lattice of the workspace (0.05 m × 10°: 21 × 12 poses by default);
  its lowest value is the worker's **optimum**; the **Fixed** pose is the GOLA-HRC paper's
  (1.055 m, 0°);
* **each learner** runs through :func:`apparatus.gola.procedure.learn`, exactly as a
  ``learnt`` condition does: every probe is one task cycle of the station, with the
  posture noise of the virtual worker and the detector and lifter noise of perception,
  learning from the perceived CAP. Every learner of one worker gets the same generator
  (the same seed), so the noise streams are common to all learners;
* per run: task cycles used; **regret** = true CAP at the learnt pose − the optimum
  (negative when the learnt pose beats the lattice); **available** improvement = true CAP
  at Fixed − the optimum; **recovered** = (Fixed − learnt) / available; **worse than
  Fixed** when the learnt pose's true CAP exceeds Fixed's;
* per run and per cycle count ``k``: the regret at the pose the learner would have left
  after ``k`` cycles (its trace; the start pose before its first row), for the figure.

:mod:`apparatus.gola.learners.comparison_summary` turns the two tables into the
comparison table with confidence intervals and the figure.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pandas as pd

from apparatus.gola.board_frame import BoardWorkspace
from apparatus.gola.learners.bayesian import BayesianParams
from apparatus.gola.learners.choice import LearnerParams
from apparatus.gola.learners.cmaes import CmaesParams
from apparatus.gola.learners.gola import GolaParams
from apparatus.gola.learners.grid import GridParams
from apparatus.gola.learners.interface import LearnerResult
from apparatus.gola.procedure import Station, learn
from apparatus.interface import Subject

COMPARED: dict[str, LearnerParams] = {
    "gola": GolaParams(),
    "gola_degree": GolaParams(pitch_unit="degree"),
    "gola_normalised": GolaParams(step_scale="normalised"),
    "bayesian": BayesianParams(kind="bayesian"),
    "bayesian_kg": BayesianParams(kind="bayesian", acquisition="knowledge_gradient"),
    "cmaes": CmaesParams(kind="cmaes"),
    "grid": GridParams(kind="grid"),
}
"""The compared learners by name: GOLA-HRC with Table 1 (as the shipped study), per degree,
with normalised steps; the Bayesian learner with its defaults (expected improvement) and with the
knowledge gradient; CMA-ES and the grid with their defaults (18 task cycles each)."""

LABELS = {"gola": "GOLA-HRC (Table 1)", "gola_degree": "GOLA-HRC, pitch per degree", "gola_normalised": "GOLA-HRC, normalised steps",
          "bayesian": "Bayesian (GP, EI)", "bayesian_kg": "Bayesian (GP, KG)", "cmaes": "CMA-ES", "grid": "Grid 6 × 3"}
"""How the table and the figure name each compared learner."""

FIXED_POSE = (1.055, 0.0)
"""The GOLA-HRC paper's Fixed pose (P [m], O [deg])."""


class TruthStation(Station, Protocol):
    """A station that also knows a worker's true CAP (the simulated one)."""

    def true_cap(self, subject: Subject, height_m: float, pitch_deg: float) -> float:
        """CAP of the worker's noise-free posture at (P [m], O [deg])."""


@dataclass(frozen=True)
class Worker:
    """A virtual worker of the comparison, already enrolled in the station.

    Attributes:
        subject: the worker.
        population: which set it belongs to (``"shipped"``, ``"pool"``).
        seed: seed of the generator every learner's run on this worker gets.
    """

    subject: Subject
    population: str
    seed: int


@dataclass(frozen=True)
class Comparison:
    """The comparison's two tables.

    Attributes:
        runs: one row per (worker, learner): ``population, participant_id, learner, cycles,
            converged, height_m, pitch_deg, cap_true, cap_true_fixed, cap_true_optimum,
            optimum_height_m, optimum_pitch_deg, regret, available, recovered, worse_than_fixed``.
        curves: one row per (worker, learner, cycles ``k`` = 0..``max_cycles``):
            ``population, participant_id, learner, cycles, regret``.
    """

    runs: pd.DataFrame
    curves: pd.DataFrame


class _Truth:
    """A worker's true CAP, each pose computed once."""

    def __init__(self, station: TruthStation, subject: Subject) -> None:
        self._station, self._subject = station, subject
        self._known: dict[tuple[float, float], float] = {}

    def __call__(self, height_m: float, pitch_deg: float) -> float:
        key = (round(float(height_m), 9), round(float(pitch_deg), 7))
        if key not in self._known:
            self._station.reset_warm_start()
            self._known[key] = self._station.true_cap(self._subject, *key)
        return self._known[key]


def lattice(workspace: BoardWorkspace, step_m: float = 0.05, step_deg: float = 10.0) -> list[tuple[float, float]]:
    """The truth lattice over the workspace, ends included: (P [m], O [deg]) pairs, height-major."""
    heights = np.round(np.arange(workspace.height_min_m, workspace.height_max_m + 1e-9, step_m), 9)
    pitches = np.round(np.arange(workspace.pitch_min_deg, workspace.pitch_max_deg + 1e-9, step_deg), 7)
    return [(float(h), float(a)) for h in heights for a in pitches]


def _curve(result: LearnerResult, start: tuple[float, float], max_cycles: int) -> list[tuple[float, float]]:
    """Per cycle count 0..max_cycles, the pose the run would have left then."""
    poses, pose, points = [], start, list(result.trace)
    for k in range(max_cycles + 1):
        while points and points[0].cycles <= k:
            pose = (points[0].height_m, points[0].pitch_deg)
            points.pop(0)
        poses.append((result.height_m, result.pitch_deg) if k >= result.cycles else pose)
    return poses


def compare(station: TruthStation, workers: Sequence[Worker], learners: Mapping[str, LearnerParams], workspace: BoardWorkspace,
            *, grid_step_m: float = 0.05, grid_step_deg: float = 10.0, max_cycles: int = 36,
            progress: Callable[[str], None] | None = None) -> Comparison:
    """Run every learner on every worker (module docstring).

    Args:
        station: the simulated station, the workers enrolled.
        workers: who, and the seed of their runs.
        learners: name -> settings (e.g. :data:`COMPARED`).
        workspace: the reachable box (the station's).
        grid_step_m, grid_step_deg: the truth lattice's spacing [m], [deg].
        max_cycles: the curves' last cycle count [cycles].
        progress: called with one line per finished run.
    """
    runs, curves = [], []
    for worker in workers:
        subject = worker.subject
        truth = _Truth(station, subject)
        values = [(truth(p, o), p, o) for p, o in lattice(workspace, grid_step_m, grid_step_deg)]
        optimum, opt_h, opt_a = min(values)
        fixed = truth(*workspace.clip(*FIXED_POSE))
        available = fixed - optimum
        for name, params in learners.items():
            station.reset_warm_start()
            result = learn(station, subject, params, workspace, np.random.default_rng(worker.seed)).result
            cap = truth(result.height_m, result.pitch_deg)
            # before its first row a learner leaves its start pose (the grid has none: the Fixed pose)
            start = workspace.clip(getattr(params, "p0_m", FIXED_POSE[0]), getattr(params, "o0_deg", FIXED_POSE[1]))
            base = {"population": worker.population, "participant_id": subject.participant_id, "learner": name}
            runs.append({**base, "cycles": result.cycles, "converged": result.converged, "height_m": result.height_m,
                         "pitch_deg": result.pitch_deg, "cap_true": cap, "cap_true_fixed": fixed, "cap_true_optimum": optimum,
                         "optimum_height_m": opt_h, "optimum_pitch_deg": opt_a, "regret": cap - optimum, "available": available,
                         "recovered": (fixed - cap) / available if available > 0 else float("nan"),
                         "worse_than_fixed": bool(cap > fixed + 1e-9)})
            for k, pose in enumerate(_curve(result, (float(start[0]), float(start[1])), max_cycles)):
                curves.append({**base, "cycles": k, "regret": truth(*pose) - optimum})
            if progress is not None:
                progress(f"{worker.population} {subject.participant_id} {name}: {result.cycles} cycles, regret {cap - optimum:.3f}")
    return Comparison(pd.DataFrame(runs), pd.DataFrame(curves))


__all__ = ["COMPARED", "FIXED_POSE", "LABELS", "Comparison", "TruthStation", "Worker", "compare", "lattice"]
