"""Recording overhead on the project's real 500 Hz trial: one 22.5 s EIB co-carrying trial
run with a NullRecorder and with the MCAP recorder, alternately, in one process.

What the co-carrying station records per trial: 31 scalars and the wrist wrench at every
tick (handed over in 0.5 s chunks), three transforms at 50 Hz, the partner skeleton at
30 Hz and the study events (issue 8's goal: < 10 % overhead at full rate).

This machine is a shared VM whose wall-clock times drift by 10 % between runs, so the runs
alternate and the figures are the fastest of each kind (the least disturbed), in wall
time and in process CPU time (which steal time of other guests does not inflate).

    python benchmarks/bench_trial_recording.py [--runs 5] [--compression zstd|lz4|none]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    from apparatus.cocarrying.station import CoCarryingConditionSettings, CoCarryingSimSpec, CoCarryingStation
    from apparatus.interface import NullRecorder, Subject, TrialSpec
    from study.recording import McapTrialRecorder, RecordingParams
    from study.timeseries import summarize

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="trials of each kind")
    parser.add_argument("--compression", choices=["zstd", "lz4", "none"], default=None, help="default: RecordingParams' default")
    args = parser.parse_args()
    params = RecordingParams() if args.compression is None else RecordingParams(compression=args.compression)

    station = CoCarryingStation(CoCarryingSimSpec(kind="cocarrying_sim"))
    subject = Subject("P01", 0, None, 1.70, None, 0.54)
    settings = CoCarryingConditionSettings(mode="EIB")
    wall: dict[str, list[float]] = {"without": [], "with": []}
    cpu: dict[str, list[float]] = {"without": [], "with": []}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        station.enrol(subject, np.random.default_rng(0), work)
        station.prepare(subject, "EIB", settings, np.random.default_rng(1), work)
        trial = TrialSpec(subject, "EIB", settings, 1, 1)
        station.run_trial(trial, np.random.default_rng(2), NullRecorder(), work)  # warm caches
        path = work / "trial_0.mcap"
        for k in range(args.runs):
            w0, c0 = time.perf_counter(), time.process_time()
            station.run_trial(trial, np.random.default_rng(2), NullRecorder(), work)
            wall["without"].append(time.perf_counter() - w0)
            cpu["without"].append(time.process_time() - c0)
            meta = {"study_id": "bench", "participant_id": "P01", "condition": "EIB", "repetition": "1", "attempt": str(k + 1), "seed": "0"}
            path = work / f"trial_{k}.mcap"
            w0, c0 = time.perf_counter(), time.process_time()
            with McapTrialRecorder(path, time.time_ns(), meta, params) as recorder:
                station.run_trial(trial, np.random.default_rng(2), recorder, work)
            wall["with"].append(time.perf_counter() - w0)
            cpu["with"].append(time.process_time() - c0)
        summary = summarize(path)
        size = path.stat().st_size
    station.close()
    ticks = station.n_ticks
    messages = summary.message_count
    samples = sum(c.sample_count for c in summary.channels)
    print(f"22.5 s EIB trial, {ticks} ticks at 500 Hz, {args.runs} runs of each kind, compression {params.compression}")
    print(f"file: {size / 1e6:.2f} MB, {messages} messages holding {samples} samples")
    for label, times in (("wall", wall), ("cpu", cpu)):
        without, with_ = min(times["without"]), min(times["with"])
        ratios = np.array(times["with"]) / np.array(times["without"])
        print(
            f"{label:4s}: {without:.3f} s without, {with_:.3f} s with recording (fastest runs): x{with_ / without:.3f} "
            f"({1e6 * (with_ - without) / ticks:.1f} us per tick, {samples / with_:.0f} samples/s); "
            f"run-pair ratios median x{np.median(ratios):.3f}, range x{ratios.min():.3f}-x{ratios.max():.3f}; goal < x1.10"
        )


if __name__ == "__main__":
    main()
