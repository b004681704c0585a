"""The root ``hrcstudy`` command, its consoles and exit codes, and the guard every command runs under.

The guard (:func:`guarded`) is what keeps "one line, never a traceback": every error a
user can cause becomes one line on stderr and a non-zero exit status.

==============  ===========================================================================
exit status     meaning
==============  ===========================================================================
0               done
1               the command failed (the line says why); what was stored is consistent
2               invalid input: a protocol, CSV or option (one line per problem)
3               the apparatus could not be built; nothing was run
4               another process writes this study
70              an internal error (a bug): one line, and the traceback with ``HRCSTUDY_TRACEBACK=1``
130             interrupted (Ctrl-C); run the same command again to resume
==============  ===========================================================================
"""

from __future__ import annotations

import errno
import functools
import os
import sqlite3
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import typer
from rich.console import Console
from typer.core import TyperCommand

from apparatus.errors import ApparatusError
from study import __version__
from study.errors import ProtocolError, StudyError
from study.lock import StudyLockedError

if TYPE_CHECKING:
    from rich.progress import Progress

EXIT_FAILED = 1
EXIT_INVALID = 2
EXIT_NOT_BUILT = 3
EXIT_LOCKED = 4
EXIT_INTERNAL = 70
EXIT_INTERRUPTED = 130

CONTEXT = {"help_option_names": ["-h", "--help"]}

err = Console(stderr=True, highlight=False)
out = Console(highlight=False)

F = TypeVar("F", bound=Callable[..., Any])


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hrcstudy {__version__}")
        raise typer.Exit()


app = typer.Typer(add_completion=False, no_args_is_help=True, context_settings=CONTEXT, rich_markup_mode=None,
                  help="Run human-robot-collaboration ergonomics studies from protocol files.")


@app.callback()
def _root(version: bool = typer.Option(False, "--version", "-V", callback=_version, is_eager=True, help="print the version and exit")) -> None:
    """Run human-robot-collaboration ergonomics studies from protocol files."""


def progress_bar(quiet: bool) -> Progress:
    """A rich progress bar on stderr: description, bar, done of total, elapsed, ETA; off when quiet or not a terminal."""
    # imported here: every command imports this module, and only run, power and sweep draw a bar
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TextColumn("eta"), TimeRemainingColumn(), console=err, disable=quiet or not err.is_terminal)


def fail(message: str, code: int = EXIT_FAILED) -> None:
    """Print ``message`` on stderr and exit with ``code``."""
    typer.echo(message, err=True)
    raise typer.Exit(code)


def _os_message(exc: OSError) -> str:
    where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
    if exc.errno == errno.ENOSPC:
        return (f"the disk is full{where}: what was stored before stays consistent (every trial and answer is written in one "
                "transaction; a trial cut off by this runs again); free space and run the same command again")
    if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        return f"cannot write{where}: {exc.strerror}; reading commands (status, export to another folder, report --to) still work"
    return f"{exc.strerror or exc}{where}"


def guarded(command: F) -> F:
    """Run a command with every error a user can cause turned into one line and an exit status."""

    @functools.wraps(command)
    def run(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except (typer.Exit, typer.Abort):
            raise
        except ProtocolError as exc:
            for line in exc.problems:
                typer.echo(line, err=True)
            raise typer.Exit(EXIT_INVALID) from None
        except StudyLockedError as exc:
            fail(str(exc), EXIT_LOCKED)
        except (StudyError, ApparatusError) as exc:
            fail(str(exc))
        except sqlite3.DatabaseError as exc:
            full = "full" in str(exc)
            fail(_os_message(OSError(errno.ENOSPC, "disk full")) if full else
                 f"the study's database failed: sqlite: {exc}; nothing more was written. Run `hrcstudy check` on the study folder")
        except OSError as exc:
            fail(_os_message(exc))
        except KeyboardInterrupt:
            fail("interrupted; what was stored is kept: run the same command again to resume", EXIT_INTERRUPTED)
        except Exception as exc:  # a bug: still one line, unless asked for the traceback
            if os.environ.get("HRCSTUDY_TRACEBACK"):
                raise
            fail(f"internal error (please report it): {type(exc).__name__}: {exc}; set HRCSTUDY_TRACEBACK=1 for the traceback", EXIT_INTERNAL)

    return run  # type: ignore[return-value]


class Command(TyperCommand):
    """A command whose help names arguments as POSIX usage does: ``hrcstudy export [OPTIONS] STUDY_DIR``, ``[NAME]``
    for an optional argument, ``NAME...`` for one or more; an argument's metavar stands for its type, as an option's
    does (Typer alone writes ``{STUDY_DIR}`` and ``STUDY_DIR <path>``)."""

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        for param in self.get_params(ctx):
            if param.param_type_name != "argument":
                pieces += param.get_usage_pieces(ctx)
                continue
            name = param.metavar or param.name.upper()
            name = name if param.required else f"[{name}]"
            pieces.append(name + ("..." if param.nargs != 1 else ""))
        return pieces

    def format_options(self, ctx: Any, formatter: Any) -> None:
        rows: dict[str, list[tuple[str, str]]] = {"argument": [], "option": []}
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx)
            if record is None or param.param_type_name not in rows:
                continue
            if param.param_type_name == "argument" and param.metavar:
                record = (param.metavar + ("..." if param.nargs != 1 else ""), record[1])
            rows[param.param_type_name].append(record)
        for title, kind in (("Arguments", "argument"), ("Options", "option")):
            if rows[kind]:
                with formatter.section(title):
                    formatter.write_dl(rows[kind])


def command(name: str | None = None, parent: typer.Typer = app, **kwargs: Any) -> Callable[[F], F]:
    """Register a guarded command called ``name`` (default: the function's) on ``parent`` (the root app by default)."""
    def register(function: F) -> F:
        parent.command(name, cls=Command, context_settings={**CONTEXT, **kwargs.pop("context_settings", {})}, **kwargs)(guarded(function))
        return function

    return register


def group(name: str, help: str) -> typer.Typer:
    """A command group (``hrcstudy <name> ...``) under the root app."""
    sub = typer.Typer(no_args_is_help=True, help=help, context_settings=CONTEXT, rich_markup_mode=None)
    app.add_typer(sub, name=name)
    return sub
