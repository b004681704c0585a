"""``hrcstudy learners compare``: every board-pose learner on the same virtual workers.

The workers are a GOLA-HRC protocol's: its participants sampled and enrolled in its
simulated station exactly as ``hrcstudy run`` does (so the shipped population is the
shipped study's), plus a larger pool sampled from the same distributions with the
protocol's seed. The station is built through the registry; the comparison itself is
:mod:`apparatus.gola.learners.comparison` (docs/learners.md).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import typer

from apparatus import registry
from apparatus.errors import ApparatusError
from study.cli.app import EXIT_INVALID, EXIT_NOT_BUILT, command, fail, group

learners_group = group("learners", "Compare the board-pose learners (GOLA-HRC, Bayesian, CMA-ES, grid) on the same virtual workers.")

POOL_PREFIX = "V"
"""Participant ids of the generated pool: V001, V002, ..."""


def comparison_workers(loaded, station, pool: int, workdir: Path, shipped: int | None = None):
    """The protocol's participants (the first ``shipped``, all when None) and a generated pool of ``pool``, enrolled in ``station``.

    Returns:
        A list of :class:`apparatus.gola.learners.comparison.Worker`.
    """
    from apparatus.gola.learners.comparison import Worker
    from study.plan import resolve
    from study.population import SexCounts, SimulatedPopulation, sample_subjects
    from study.seeding import generator

    protocol = loaded.protocol
    seed = protocol.seed
    workers = []
    for subject in resolve(protocol).subjects[:shipped]:
        station.enrol(subject, generator(seed, "enrol", subject.index), workdir)
        workers.append(Worker(subject, "shipped", int(generator(seed, "learners", "shipped", subject.index).integers(2**63))))
    if pool and isinstance(protocol.participants, SimulatedPopulation):
        spec = protocol.participants.model_copy(update={"count": pool, "id_prefix": POOL_PREFIX,
                                                        "sex": SexCounts(female=pool // 2, male=pool - pool // 2)})
        for subject in sample_subjects(spec, generator(seed, "learners", "pool")):
            station.enrol(subject, generator(seed, "learners", "pool enrol", subject.index), workdir)
            workers.append(Worker(subject, "pool", int(generator(seed, "learners", "pool", subject.index).integers(2**63))))
    return workers


@command("compare", learners_group)
def compare(
    protocol: Path = typer.Argument(Path("protocols/gola_hrc.yaml"), metavar="PROTOCOL", help="a GOLA-HRC protocol with the simulated station"),
    out_dir: Path = typer.Option(..., "--out", metavar="DIR", help="where runs.csv, curves.csv, summary.csv, summary.md and the figure go"),
    pool: int = typer.Option(30, "--pool", metavar="N", min=0, max=10_000, help="virtual workers in the generated pool, beside the protocol's"),
    shipped: int | None = typer.Option(None, "--shipped", metavar="N", min=0, help="use only the protocol's first N participants"),
    learners: str = typer.Option("gola,gola_degree,gola_normalised,bayesian,bayesian_kg,cmaes,grid", "--learners", metavar="NAMES",
                                 help="comma-separated learners to compare"),
    set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE",
                                   help="replace a protocol value first (repeatable), e.g. apparatus.camera_placement.azimuth_deg=60"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no line per run"),
) -> None:
    """Run every learner on the same virtual workers; write the tables, the comparison and the figure of regret against task cycles."""
    from apparatus.gola.learners.comparison import COMPARED, compare as run_comparison
    from apparatus.gola.learners.comparison_summary import goal_lines, write
    from study.loading import load_protocol
    from study.overrides import parse_single_sets, variant

    names = [n.strip() for n in learners.split(",") if n.strip()]
    unknown = [n for n in names if n not in COMPARED]
    if unknown or not names:
        fail(f"unknown learner(s) {', '.join(unknown) or '(none given)'} (choose from: {', '.join(COMPARED)})", EXIT_INVALID)
    loaded = variant(load_protocol(protocol), parse_single_sets(set_, "learners compare"))
    if loaded.protocol.apparatus.kind != "gola_sim":
        fail(f"{protocol}: the comparison needs the simulated GOLA-HRC station (apparatus kind gola_sim), not {loaded.protocol.apparatus.kind}",
             EXIT_INVALID)
    try:
        station = registry.build(loaded.protocol.apparatus)
    except ApparatusError as exc:
        fail(f"{protocol}: apparatus: {exc}", EXIT_NOT_BUILT)
    try:
        with tempfile.TemporaryDirectory() as workdir:
            workers = comparison_workers(loaded, station, pool, Path(workdir), shipped)
            if not workers:
                fail(f"{protocol}: no workers to compare (--shipped {shipped} and --pool {pool}: give at least one worker)", EXIT_INVALID)
            out_dir.mkdir(parents=True, exist_ok=True)  # an unwritable --out fails now, not after minutes of runs
            result = run_comparison(station, workers, {n: COMPARED[n] for n in names}, loaded.protocol.apparatus.workspace,
                                    progress=None if quiet else typer.echo)
    finally:
        station.close()
    table = write(result, out_dir)
    typer.echo((out_dir / "summary.md").read_text(), nl=False)
    for line in goal_lines(table):
        typer.echo(line)
