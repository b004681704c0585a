"""The learners' goal: the fraction of the available true-CAP improvement each recovers, and in how many task cycles.

Runs ``hrcstudy learners compare protocols/gola_hrc.yaml --pool 0`` (every learner on the
shipped study's 20 virtual workers, docs/learners.md) into a folder and prints, per
learner, the fraction of the improvement between the Fixed pose and each worker's lattice
optimum that it recovers (95 % bootstrap CI) and its mean task cycles. Goal: a learner that
recovers at least 80 % in at most 18 task cycles (GOLA-HRC with Table 1: 6 % in 29 cycles
here; docs/learners.md). ``--from DIR`` prints the figures of a comparison already written there.

    python benchmarks/bench_learners.py [--out DIR] [--from DIR] [--shipped N] [--learners NAMES] [--set KEY=VALUE ...]

With ``--set apparatus.camera_placement.azimuth_deg=90`` the camera films the workers from
their side instead of from the front (docs/learners.md, "Where the camera stands").

Takes about 15 CPU minutes (each worker: a 252-pose truth lattice and about 150 task
cycles of the simulated station for the seven learners), much longer on a loaded machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="where the comparison goes (default: a temporary folder)")
    parser.add_argument("--from", dest="existing", type=Path, default=None, help="print the figures of a comparison already in DIR")
    parser.add_argument("--shipped", type=int, default=None, help="only the protocol's first N workers")
    parser.add_argument("--learners", default=None, help="comma-separated learners (default: all)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="a protocol override for the comparison, e.g. apparatus.camera_placement.azimuth_deg=90 (repeatable)")
    args = parser.parse_args()

    import pandas as pd

    from apparatus.gola.learners.comparison_summary import goal_lines

    if args.existing is not None:
        folder = args.existing
    else:
        folder = args.out or Path(tempfile.mkdtemp(prefix="bench_learners_"))
        command = [sys.executable, "-m", "study.cli", "learners", "compare", str(ROOT / "protocols" / "gola_hrc.yaml"),
                   "--out", str(folder), "--pool", "0", "--quiet"]
        command += ["--shipped", str(args.shipped)] if args.shipped is not None else []
        command += ["--learners", args.learners] if args.learners else []
        for override in args.sets:
            command += ["--set", override]
        started = time.perf_counter()
        subprocess.run(command, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        print(f"comparison: {time.perf_counter() - started:.0f} s wall, in {folder}")
    table = pd.read_csv(folder / "summary.csv")
    for line in goal_lines(table):
        print(line)


if __name__ == "__main__":
    main()
