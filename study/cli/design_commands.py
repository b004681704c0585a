"""``hrcstudy power`` and ``hrcstudy sweep``: designing a study by simulation (docs/power.md)."""

from __future__ import annotations

from pathlib import Path

import typer

from study.cli.app import EXIT_INVALID, command, fail, progress_bar

SIZES = typer.Option("6,10,20,30", "--sizes", metavar="N,N,...", help="study sizes (participants) whose power is estimated")
REPLICATES = typer.Option(1000, "--replicates", min=1, metavar="R", help="resampled studies per size")
POOL = typer.Option(None, "--pool", min=2, metavar="N", max=10_000, help="virtual participants simulated once and resampled (default: 5 x the largest size)")
ALPHA = typer.Option(0.05, "--alpha", metavar="ALPHA", help="significance level: p < alpha counts as significant")
WORKERS = typer.Option(None, "--workers", min=1, metavar="K", help="local Dask worker processes (default: one per core)")
SCHEDULER = typer.Option(None, "--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786, instead of local workers")
QUIET = typer.Option(False, "--quiet", "-q", help="no progress bar")
OUT = typer.Option(..., "--out", metavar="DIR", help="output folder (created; an existing one is resumed)")


class _Bar:
    """A rich progress bar per phase (participants simulated, studies resampled), with an ETA."""

    def __init__(self, quiet: bool):
        self.progress = progress_bar(quiet)
        self.tasks: dict[str, int] = {}

    def start(self, phase: str, total: int, done: int) -> None:
        self.tasks[phase] = self.progress.add_task(phase, total=total, completed=done)

    def advance(self, phase: str, steps: int = 1) -> None:
        self.progress.update(self.tasks[phase], advance=steps)


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(sorted({int(part) for part in text.split(",") if part.strip()}))
    except ValueError:
        sizes = ()
    if not sizes:
        fail(f"--sizes {text}: expected participant counts separated by commas, e.g. 6,10,20,30", EXIT_INVALID)
    return sizes


def _cluster(workers: int | None, scheduler: str | None):
    from study.dask_runner import ClusterChoice

    if workers is not None and scheduler:
        fail("give --workers (local processes) or --scheduler (an existing cluster), not both", EXIT_INVALID)
    return ClusterChoice(workers, scheduler)


def _options(*args, **kwargs):
    """PowerOptions of the command line; its problems are invalid input (exit 2)."""
    from study.errors import StudyError
    from study.power import PowerOptions

    try:
        return PowerOptions(*args, **kwargs)
    except StudyError as exc:
        fail(str(exc), EXIT_INVALID)


@command()
def power(
    protocol: Path = typer.Argument(..., metavar="PROTOCOL", help="protocol file (simulated participants)"),
    out_dir: Path = OUT,
    sizes: str = SIZES,
    replicates: int = REPLICATES,
    pool: int | None = POOL,
    resimulate: bool = typer.Option(False, "--resimulate", help="new virtual participants for every replicate instead of a pool (slow)"),
    alpha: float = ALPHA,
    set_: list[str] = typer.Option([], "--set", metavar="KEY=VALUE", help="replace a protocol value first (repeatable)"),
    workers: int | None = WORKERS,
    scheduler: str | None = SCHEDULER,
    quiet: bool = QUIET,
) -> None:
    """Estimate the power of every test of a protocol at several study sizes, by simulating virtual participants."""
    from study import power_report
    from study.loading import load_protocol
    from study.overrides import parse_single_sets
    from study.power import run_power

    loaded = load_protocol(protocol)
    options = _options(_sizes(sizes), replicates, pool, alpha, resimulate=resimulate, overrides=parse_single_sets(set_, "power"))
    bar = _Bar(quiet)
    with bar.progress:
        result = run_power(loaded, out_dir, options, _cluster(workers, scheduler), bar)
    for line in result.warnings:
        typer.echo(line, err=True)
    files = power_report.write(Path(out_dir), loaded, result.table, result.pool.key if result.pool else None,
                               result.seconds_per_participant, result.seconds_per_study)
    for f in files:
        typer.echo(str(f))
    reach = power_report.first_size_reaching(power_report.shown_rows(result.table))
    largest = max(options.sizes)
    for r in reach.itertuples():
        typer.echo(f"{r.analysis} | {r.measure} | {r.test}: 80 % power at n = {power_report.reached_text(r.n_for_80, largest)}")


@command()
def sweep(
    protocol: Path = typer.Argument(..., metavar="PROTOCOL", help="protocol file (simulated participants)"),
    out_dir: Path = OUT,
    set_: list[str] = typer.Option([], "--set", metavar="KEY=V1,V2,...", help="values of a protocol key to sweep (repeatable; a grid)"),
    range_: list[str] = typer.Option([], "--range", metavar="KEY=LOW:HIGH", help="an interval to sample, with --design random or lhs"),
    design: str = typer.Option("grid", "--design", metavar="grid|random|lhs", help="how points are chosen"),
    samples: int | None = typer.Option(None, "--samples", min=1, metavar="K", help="points drawn by --design random or lhs"),
    participants: int | None = typer.Option(None, "--participants", min=1, max=10_000, metavar="N",
                                            help="each point a study of this many virtual participants (default: the protocol's count)"),
    pool: int | None = typer.Option(None, "--pool", min=2, max=10_000, metavar="N", help="each point a pool of this many participants and its power"),
    sizes: str = SIZES,
    replicates: int = typer.Option(200, "--replicates", min=1, metavar="R", help="with --pool: resampled studies per size and point"),
    alpha: float = ALPHA,
    workers: int | None = WORKERS,
    scheduler: str | None = SCHEDULER,
    quiet: bool = QUIET,
) -> None:
    """Simulate the protocol at every point of a grid or sample of overridden values; one row per point in sweep.csv."""
    from study.loading import load_protocol
    from study.overrides import parse_range, parse_set, protocol_data
    from study.sweep import check_points, run_sweep
    from study.sweep_design import points as design_points

    if design not in ("grid", "random", "lhs"):
        fail(f"--design {design!r}: choose grid, random or lhs", EXIT_INVALID)
    if not set_ and not range_:
        fail("give at least one --set KEY=V1,V2 or --range KEY=LOW:HIGH", EXIT_INVALID)
    loaded = load_protocol(protocol)
    sets = [parse_set(text) for text in set_]
    ranges = [parse_range(text) for text in range_]
    found = design_points(sets, ranges, design, samples, loaded.protocol.seed, protocol_data(loaded))  # type: ignore[arg-type]
    if pool and participants:
        fail("give --participants (one study per point) or --pool (a pool and its power per point), not both", EXIT_INVALID)
    options = _options(_sizes(sizes), replicates, pool, alpha) if pool else None
    cohorts = check_points(loaded, found, ranges, pool or participants)
    bar = _Bar(quiet)
    with bar.progress:
        result = run_sweep(loaded, out_dir, found, cohorts, power=options, cluster=_cluster(workers, scheduler), progress=bar)
    for line in result.warnings:
        typer.echo(line, err=True)
    for f in result.files:
        typer.echo(str(f))
    typer.echo(f"{out_dir}: {len(found)} points")
