"""The learners' comparison summarised: a table with confidence intervals, a figure, the goal.

Per (population, learner), over its workers (``n``):

* ``cycles``: mean task cycles used, 95 % bootstrap CI;
* ``regret``: mean true-CAP regret at the learnt pose against the worker's lattice
  optimum, 95 % bootstrap CI;
* ``recovered``: the fraction of the available improvement recovered, pooled over the
  workers as ``mean(Fixed − learnt) / mean(Fixed − optimum)`` (a ratio of means: a worker
  whose Fixed pose is nearly optimal cannot dominate it), 95 % bootstrap CI;
* ``worse``: the fraction of workers whose learnt pose is worse than Fixed, 95 % Wilson
  score interval.

Bootstrap: ``resamples`` resamples of the workers with replacement, percentile intervals,
from a generator seeded with ``seed`` (the same tables give the same intervals).

The goal: a learner that recovers at least 80 % of the available improvement in at most
18 task cycles on the shipped population (GOLA-HRC with Table 1 recovers far less).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from apparatus.gola.learners.comparison import LABELS, Comparison

GOAL_RECOVERED = 0.80
"""The goal's fraction of the available improvement."""
GOAL_CYCLES = 18
"""The goal's budget [task cycles]."""


def bootstrap_ci(values: np.ndarray, statistic, rng: np.random.Generator, resamples: int) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of ``statistic`` over ``values`` (n,), resampled ``resamples`` times from ``rng``."""
    n = len(values)
    picks = rng.integers(0, n, size=(resamples, n))
    stats = np.array([statistic(values[p]) for p in picks])
    return float(np.nanpercentile(stats, 2.5)), float(np.nanpercentile(stats, 97.5))


def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion (Wilson, 1927)."""
    if n == 0:
        return float("nan"), float("nan")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def summary(comparison: Comparison, *, resamples: int = 2000, seed: int = 0) -> pd.DataFrame:
    """One row per (population, learner) in the runs' order (module docstring)."""
    rows = []
    runs = comparison.runs
    for (population, learner), group in runs.groupby(["population", "learner"], sort=False):
        rng = np.random.default_rng(seed)
        cycles = group["cycles"].to_numpy(float)
        regret = group["regret"].to_numpy(float)
        gains = np.column_stack([(group["cap_true_fixed"] - group["cap_true"]).to_numpy(float), group["available"].to_numpy(float)])

        def ratio(g: np.ndarray) -> float:
            return float(g[:, 0].mean() / g[:, 1].mean()) if g[:, 1].mean() > 0 else float("nan")

        worse = int(group["worse_than_fixed"].sum())
        rows.append({
            "population": population, "learner": learner, "label": LABELS.get(learner, learner), "n": len(group),
            "cycles": cycles.mean(), **dict(zip(("cycles_lo", "cycles_hi"), bootstrap_ci(cycles, np.mean, rng, resamples))),
            "regret": regret.mean(), **dict(zip(("regret_lo", "regret_hi"), bootstrap_ci(regret, np.mean, rng, resamples))),
            "recovered": ratio(gains), **dict(zip(("recovered_lo", "recovered_hi"), bootstrap_ci(gains, ratio, rng, resamples))),
            "worse": worse / len(group), **dict(zip(("worse_lo", "worse_hi"), wilson(worse, len(group)))),
            "cap_true_fixed": group["cap_true_fixed"].mean(), "cap_true_optimum": group["cap_true_optimum"].mean(),
            "cap_true": group["cap_true"].mean(),
        })
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    """The summary as the Markdown table of docs/learners.md."""
    lines = ["| population | learner | n | task cycles | true-CAP regret | improvement recovered | worse than Fixed |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in table.itertuples():
        lines.append(f"| {r.population} | {r.label} | {r.n} | {r.cycles:.1f} [{r.cycles_lo:.1f}, {r.cycles_hi:.1f}] "
                     f"| {r.regret:.2f} [{r.regret_lo:.2f}, {r.regret_hi:.2f}] "
                     f"| {100 * r.recovered:.0f} % [{100 * r.recovered_lo:.0f}, {100 * r.recovered_hi:.0f}] "
                     f"| {100 * r.worse:.0f} % [{100 * r.worse_lo:.0f}, {100 * r.worse_hi:.0f}] |")
    return "\n".join(lines) + "\n"


def goal_lines(table: pd.DataFrame, population: str = "shipped") -> list[str]:
    """One line per learner of ``population``: its recovered fraction and cycles, and whether it meets the goal."""
    out = []
    for r in table[table["population"] == population].itertuples():
        met = r.recovered >= GOAL_RECOVERED and r.cycles <= GOAL_CYCLES
        out.append(f"{r.label}: recovers {100 * r.recovered:.0f} % [{100 * r.recovered_lo:.0f}, {100 * r.recovered_hi:.0f}] "
                   f"of the available improvement in {r.cycles:.1f} task cycles"
                   f" ({'meets' if met else 'misses'} the goal: >= {100 * GOAL_RECOVERED:.0f} % in <= {GOAL_CYCLES})")
    return out


def figure(comparison: Comparison, table: pd.DataFrame, path: Path) -> None:
    """Mean true-CAP regret against task cycles, one panel per population; a marker at each learner's mean stop."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    populations = list(dict.fromkeys(comparison.curves["population"]))
    fig, axes = plt.subplots(1, len(populations), figsize=(5.2 * len(populations), 3.8), squeeze=False, sharey=True)
    for ax, population in zip(axes[0], populations):
        curves = comparison.curves[comparison.curves["population"] == population]
        for learner, group in curves.groupby("learner", sort=False):
            mean = group.groupby("cycles")["regret"].mean()
            # one colour per learner in every panel, whichever learners a panel has
            colour = f"C{list(LABELS).index(learner) % 10}" if learner in LABELS else None
            line, = ax.plot(mean.index, mean.to_numpy(), label=LABELS.get(learner, learner), lw=1.5, color=colour)
            row = table[(table["population"] == population) & (table["learner"] == learner)].iloc[0]
            stop = min(int(round(row.cycles)), int(mean.index.max()))
            ax.plot([stop], [mean.loc[stop]], "o", color=line.get_color(), ms=4)
        ax.axvline(GOAL_CYCLES, color="0.6", lw=0.8, ls="--")
        n = curves["participant_id"].nunique()
        ax.set_title(f"{population} population (n = {n})")
        ax.set_xlabel("task cycles")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("mean true-CAP regret")
    labelled = {}
    for ax in axes[0]:  # every learner once, though a panel may lack some
        for handle, label in zip(*ax.get_legend_handles_labels()):
            labelled.setdefault(label, handle)
    axes[0][-1].legend(labelled.values(), labelled.keys(), fontsize=7, loc="upper right")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write(comparison: Comparison, out_dir: Path, *, resamples: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Write ``runs.csv``, ``curves.csv``, ``summary.csv``, ``summary.md`` and ``regret_vs_cycles.png``; return the summary."""
    out_dir.mkdir(parents=True, exist_ok=True)
    table = summary(comparison, resamples=resamples, seed=seed)
    comparison.runs.to_csv(out_dir / "runs.csv", index=False)
    comparison.curves.to_csv(out_dir / "curves.csv", index=False)
    table.to_csv(out_dir / "summary.csv", index=False)
    (out_dir / "summary.md").write_text(markdown(table))
    figure(comparison, table, out_dir / "regret_vs_cycles.png")
    return table


__all__ = ["GOAL_CYCLES", "GOAL_RECOVERED", "bootstrap_ci", "figure", "goal_lines", "markdown", "summary", "wilson", "write"]
