"""``hrcstudy export``: write a study's tidy tables (and instrument scores) as CSV or Parquet files."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from study.store import open_store
from study.tables import TIDY_TABLES, tidy


def _write(frame, path: Path, fmt: str) -> Path:
    tmp = path.with_suffix(path.suffix + ".tmp")
    if fmt == "csv":
        frame.to_csv(tmp, index=False)
    else:
        frame.to_parquet(tmp, index=False)
    tmp.replace(path)  # never leave a half-written table behind
    return path


def export_study(study_dir: Path, out_dir: Path, fmt: Literal["csv", "parquet"]) -> list[Path]:
    """Write every tidy table of the study in ``study_dir`` to ``out_dir``; return the files."""
    store = open_store(study_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for name in TIDY_TABLES:
            written.append(_write(tidy(store, name), out_dir / f"{name}.{fmt}", fmt))
        if not store.table("responses").empty:
            from study.instruments.scoring import score_study

            written.append(_write(score_study(study_dir), out_dir / f"scores.{fmt}", fmt))
        return written
    finally:
        store.close()
