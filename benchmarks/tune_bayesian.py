"""Choose the Bayesian learner's settings on tuning workers: neither the shipped study's nor the comparison's pool.

The learner comparison (``hrcstudy learners compare``, docs/learners.md) reports each
learner on the shipped study's 20 virtual workers; choosing a learner's settings on those
same workers would fit the noise of that one population. This script draws ``--workers``
workers from the same population model with another seed (``--seed``, default 20261218,
so neither the shipped workers nor the pool of the comparison), runs each variant of the
Bayesian learner on them through the simulated station, with the camera where ``--azimuth``
puts it, and prints the comparison table: the settings to ship are chosen from it, and only
then is the shipped population run (docs/learners.md, "Tuning").

    python benchmarks/tune_bayesian.py [--workers 20] [--seed S] [--azimuth DEG] [--set KEY=VALUE ...] [--variants NAMES] [--out DIR]

With two or more variants it also prints each against the first, paired over the workers.

About 25 CPU seconds per worker and variant plus 5 s per worker for its truth lattice.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]

VARIANTS: dict[str, dict] = {
    "defaults": {},
    "xi_0": {"xi": 0.0},
    "length_0.2": {"length_scale_bounds": (0.2, 5.0)},
    "initial_4": {"initial_cycles": 4},
    "initial_8": {"initial_cycles": 8},
    "measured": {"recommend": "measured"},
    "matern_1.5": {"matern_nu": 1.5},
    "matern_0.5": {"matern_nu": 0.5},
    "exploit_3": {"exploit_cycles": 3},
    "yeo_johnson": {"output_transform": "yeo_johnson"},
    "length_0.02": {"length_scale_bounds": (0.02, 5.0)},
    "quadratic": {"trend": "quadratic"},
    "knowledge_gradient": {"acquisition": "knowledge_gradient"},
}
"""Each variant's settings that differ from :class:`BayesianParams`' defaults."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=20, help="tuning workers drawn from the population model")
    parser.add_argument("--seed", type=int, default=20261218, help="protocol seed the tuning workers are drawn with (not the shipped study's)")
    parser.add_argument("--azimuth", type=float, default=0.0, help="camera azimuth around the worker [deg] (0: in front, as the shipped protocol)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="another protocol override, e.g. apparatus.learner_input=true (repeatable)")
    parser.add_argument("--out", type=Path, default=None, help="also write the runs (one row per worker and variant) to DIR/runs.csv")
    parser.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, from {', '.join(VARIANTS)}")
    args = parser.parse_args()

    from apparatus import registry
    from apparatus.gola.learners.bayesian import BayesianParams
    from apparatus.gola.learners.comparison import compare
    from apparatus.gola.learners.comparison_summary import markdown, summary
    from study.cli.learner_commands import comparison_workers
    from study.loading import load_protocol
    from study.overrides import Override, parse_single_sets, variant

    names = [n.strip() for n in args.variants.split(",") if n.strip()]
    shipped = load_protocol(ROOT / "protocols" / "gola_hrc.yaml")
    if args.seed == shipped.protocol.seed:
        raise SystemExit(f"--seed {args.seed} is the shipped study's: its workers are the ones the comparison reports")
    loaded = variant(shipped, [Override("seed", args.seed), Override("apparatus.camera_placement.azimuth_deg", args.azimuth),
                               *parse_single_sets(args.sets, "tune_bayesian")])
    learners = {name: BayesianParams(kind="bayesian", **VARIANTS[name]) for name in names}
    station = registry.build(loaded.protocol.apparatus)
    try:
        with tempfile.TemporaryDirectory() as workdir:
            workers = comparison_workers(loaded, station, args.workers, Path(workdir), shipped=0)
            result = compare(station, workers, learners, loaded.protocol.apparatus.workspace)
    finally:
        station.close()
    print(f"tuning workers: {args.workers} drawn with seed {args.seed}; camera azimuth {args.azimuth:g} deg"
          + "".join(f"; --set {s}" for s in args.sets))
    for name in names:
        print(f"  {name}: {VARIANTS[name] or 'BayesianParams defaults'}")
    print(markdown(summary(result)))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        result.runs.to_csv(args.out / "runs.csv", index=False)
    for line in paired_lines(result.runs, names):
        print(line)


def paired_lines(runs, names: list[str], resamples: int = 2000, seed: int = 0) -> list[str]:
    """Each variant against the first, paired over workers: mean true-CAP regret difference, 95 % bootstrap CI, wins."""
    import numpy as np

    from apparatus.gola.learners.comparison_summary import bootstrap_ci

    wide = runs.pivot(index="participant_id", columns="learner", values="regret")
    lines = []
    for name in names[1:]:
        diff = (wide[name] - wide[names[0]]).to_numpy(float)
        low, high = bootstrap_ci(diff, np.mean, np.random.default_rng(seed), resamples)
        lines.append(f"{name} - {names[0]}: regret {diff.mean():+.3f} [{low:+.3f}, {high:+.3f}] (paired, {diff.size} workers; "
                     f"lower for {int(np.sum(diff < -1e-9))}, higher for {int(np.sum(diff > 1e-9))})")
    return lines


if __name__ == "__main__":
    main()
