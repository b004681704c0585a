"""Recording overhead on the project's real 500 Hz trial: one 22.5 s EIB co-carrying trial
run with a NullRecorder and with the MCAP recorder, three times each, in one process.

What the co-carrying station records per trial: ~31 scalars and the wrist wrench every
tick, three transforms at 50 Hz and the partner skeleton at 30 Hz (issue 8's goal:
< 10 % overhead at full rate).

    python benchmarks/bench_trial_recording.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    from apparatus.cocarrying.station import CoCarryingConditionSettings, CoCarryingSimSpec, CoCarryingStation
    from apparatus.interface import NullRecorder, Subject, TrialSpec
    from study.recording import McapTrialRecorder

    station = CoCarryingStation(CoCarryingSimSpec(kind="cocarrying_sim"))
    subject = Subject("P01", 0, None, 1.70, None, 0.54)
    settings = CoCarryingConditionSettings(mode="EIB")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        station.enrol(subject, np.random.default_rng(0), work)
        station.prepare(subject, "EIB", settings, np.random.default_rng(1), work)
        trial = TrialSpec(subject, "EIB", settings, 1, 1)
        times: dict[str, list[float]] = {"without": [], "with": []}
        for k in range(3):
            t0 = time.perf_counter()
            station.run_trial(trial, np.random.default_rng(2), NullRecorder(), work)
            times["without"].append(time.perf_counter() - t0)
            meta = {"study_id": "bench", "participant_id": "P01", "condition": "EIB", "repetition": "1", "attempt": str(k + 1), "seed": "0"}
            t0 = time.perf_counter()
            with McapTrialRecorder(work / f"trial_{k}.mcap", time.time_ns(), meta) as recorder:
                station.run_trial(trial, np.random.default_rng(2), recorder, work)
            times["with"].append(time.perf_counter() - t0)
    station.close()
    without, with_ = float(np.median(times["without"])), float(np.median(times["with"]))
    ticks = station.n_ticks
    print(f"22.5 s EIB trial, {ticks} ticks at 500 Hz: {without:.2f} s without recording, {with_:.2f} s with MCAP recording")
    print(f"time with / without = x{with_ / without:.3f} ({1e6 * (with_ - without) / ticks:.1f} us of recording per tick); goal < x1.10")


if __name__ == "__main__":
    main()
