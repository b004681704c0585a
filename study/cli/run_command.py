"""``hrcstudy run``: run or resume a whole study."""

from __future__ import annotations

import time
from contextlib import nullcontext
from pathlib import Path

import typer

from apparatus import registry
from apparatus.errors import ApparatusError
from study.cli.app import EXIT_NOT_BUILT, command, fail, progress_bar


def recorder_factory(writer=None):
    """Every trial attempt is recorded to its own MCAP file (:mod:`study.recording`), by the
    writer process or, when ``writer`` is None, in this process."""
    from study.recording import McapTrialRecorder

    if writer is None:
        return lambda path, metadata: McapTrialRecorder(path, time.time_ns(), metadata)
    return lambda path, metadata: writer.open(path, time.time_ns(), metadata)


def respondent_for(loaded):
    """Synthetic responders answer the instruments of simulated participants; real ones are entered by people."""
    from study.instruments.synthetic import SyntheticRespondent
    from study.population import Enrolment

    if isinstance(loaded.protocol.participants, Enrolment) or not loaded.protocol.instruments.after_each_condition:
        return None
    return SyntheticRespondent.for_protocol(loaded)


@command()
def run(
    protocol: Path = typer.Argument(..., metavar="PROTOCOL", help="protocol file"),
    out_dir: Path = typer.Option(..., "--out", metavar="STUDY_DIR", help="study folder (created; an existing one is resumed)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
    writer_process: bool = typer.Option(
        False, "--writer-process", help="write trial recordings in a process of their own (a core to spare; the trial never waits for the disk)"),
    wait: bool = typer.Option(True, "--wait/--no-wait",
                              help="with enrolled participants, hold the session after each condition until its questionnaires are entered"),
    strict_environment: bool = typer.Option(False, "--strict-environment", help="refuse to resume with package versions other than the first run's"),
) -> None:
    """Run (or resume) a whole study."""
    from study.loading import load_protocol
    from study.operator_console import ConsoleOperator
    from study.population import Enrolment
    from study.recording import RecordingProcess
    from study.runner import run_study

    loaded = load_protocol(protocol)
    try:
        apparatus = registry.build(loaded.protocol.apparatus)
    except ApparatusError as exc:
        fail(f"{protocol}: apparatus: {exc}; nothing was run", EXIT_NOT_BUILT)
    except Exception as exc:  # an adapter of a lab's package: still one line
        fail(f"{protocol}: apparatus {loaded.protocol.apparatus.kind}: could not be built: {type(exc).__name__}: {exc}; nothing was run", EXIT_NOT_BUILT)
    p = loaded.protocol
    n_trials = p.participants.count * len(p.conditions) * p.design.repetitions * p.design.blocks
    progress = progress_bar(quiet)
    operator = ConsoleOperator(out_dir) if wait and isinstance(p.participants, Enrolment) else None
    labels = p.condition_labels()
    try:
        with progress, (RecordingProcess() if writer_process else nullcontext()) as writer:
            task = progress.add_task(p.study.id, total=n_trials)

            def advance(t) -> None:
                progress.update(task, advance=1, description=f"{p.study.id} {t.participant_id} {labels.get(t.condition, t.condition)} r{t.repetition}")

            summary = run_study(loaded, out_dir, apparatus, recorder_factory=recorder_factory(writer), respondent=respondent_for(loaded),
                                on_trial=advance, operator=operator, strict_environment=strict_environment)
    finally:
        apparatus.close()
    for line in summary.warnings:
        typer.echo(line, err=True)
    if summary.interrupted:
        typer.echo(f"resumed: {len(summary.interrupted)} interrupted trial(s) run again", err=True)
    typer.echo(f"{out_dir}: {summary.trials_run} trials run, {summary.trials_already_done} already done"
               + (f", {summary.administrations_due} questionnaires due for entry" if summary.administrations_due else "")
               + (f", {summary.administrations_skipped} questionnaires skipped" if summary.administrations_skipped else ""))
