"""Where instruments (questionnaires) are found: ids of the instrument files a protocol may name.

Built-in instruments live in ``protocols/instruments/<id>.yaml`` beside the package; a
protocol adds its own with ``instruments.files`` (paths relative to the protocol file).
An instrument's id is its file name without the suffix.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

BUILTIN_DIR = Path(__file__).resolve().parents[2] / "protocols" / "instruments"
SUFFIXES = (".yaml", ".yml", ".json")


def instrument_paths(base_dir: Path, extra_files: Iterable[str]) -> dict[str, Path]:
    """Instrument id -> file, built-ins first, then the protocol's own files (which win)."""
    found: dict[str, Path] = {}
    if BUILTIN_DIR.is_dir():
        for path in sorted(BUILTIN_DIR.iterdir()):
            if path.suffix in SUFFIXES:
                found[path.stem] = path
    for name in extra_files:
        path = base_dir / name
        if path.is_file():
            found[path.stem] = path
    return found


def available_instruments(base_dir: Path, extra_files: Iterable[str]) -> set[str]:
    """Ids of every instrument a protocol in ``base_dir`` may name."""
    return set(instrument_paths(base_dir, extra_files))
