"""``hrcstudy export``: write a study's tidy tables as CSV or Parquet files."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from study.store import open_store
from study.tables import TIDY_TABLES, tidy


def export_study(study_dir: Path, out_dir: Path, fmt: Literal["csv", "parquet"]) -> list[Path]:
    """Write every tidy table of the study in ``study_dir`` to ``out_dir``; return the files."""
    store = open_store(study_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for name in TIDY_TABLES:
            frame = tidy(store, name)
            path = out_dir / f"{name}.{fmt}"
            tmp = path.with_suffix(path.suffix + ".tmp")
            if fmt == "csv":
                frame.to_csv(tmp, index=False)
            else:
                frame.to_parquet(tmp, index=False)
            tmp.replace(path)  # never leave a half-written table behind
            written.append(path)
        return written
    finally:
        store.close()
