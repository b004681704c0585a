"""Throughput and overhead of trial recording (study.recording.McapTrialRecorder).

Prints:

1. throughput of each message type written alone [messages/s];
2. the overhead of logging on a simulated 500 Hz trial: a loop whose every tick does a
   fixed amount of numpy work (``--solves`` 9x9 ``numpy.linalg.solve`` calls per tick;
   one is the issue's example, 40 take about 200 us, close to a simulated control tick
   of this project: FACTS.md gives mink + daqp IK 89 us, a DMP step 54 us, mj_step 5 us)
   and, in the logged variant, records per tick what an apparatus records: a skeleton,
   ``--scalars`` scalars, a wrench and ``--transforms`` transforms. Both variants run in
   the same process, alternating for ``--rounds`` rounds; the ratio is the median time
   with logging over the median time without, by wall clock and by process CPU time.
   Each workload runs with the skeleton scene at full rate and at ``--scene-rate-hz``
   (the raw joints are always written at full rate);
3. what the logging time per tick is made of (measured inside the logged runs).

The logging cost per tick is fixed, so the ratio falls as the work per tick grows; the
share of the 2 ms period of a 500 Hz real-time loop is printed too.

Run: ``python benchmarks/bench_recording.py`` (about two minutes on 2 cores). On a
machine shared with other jobs the figures move by up to 2x; CPU time moves less.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from study.recording import McapTrialRecorder, RecordingParams

RATE_HZ = 500.0
START_NS = 1_700_000_000_000_000_000
METADATA = {"study_id": "bench", "participant_id": "P01", "condition": "bench", "repetition": 1, "attempt": 1, "seed": 0}
PARTS = ("scalars", "skeleton", "wrench", "transforms", "close")


def _workload(rng: np.random.Generator, n_solves: int) -> Callable[[], float]:
    a = rng.standard_normal((9, 9)) + 9.0 * np.eye(9)
    b = rng.standard_normal(9)

    def work() -> float:
        acc = 0.0
        for _ in range(n_solves):
            acc += float(np.linalg.solve(a, b)[0])
        return acc

    return work


class TrialTiming(NamedTuple):
    """One simulated trial: wall and process CPU time [s], and wall time per recorder part [s]."""

    wall: float
    cpu: float
    parts: dict[str, float]


def _trial(path: Path | None, args: argparse.Namespace, n_solves: int, params: RecordingParams) -> TrialTiming:
    """Run ``args.ticks`` ticks, logging to ``path`` (None: no logging)."""
    rng = np.random.default_rng(0)
    work = _workload(rng, n_solves)
    joints = rng.standard_normal((17, 3))
    names = [f"scalar_{i}" for i in range(args.scalars)]
    frames = [f"link_{i}" for i in range(args.transforms)]
    force = np.array([1.0, 2.0, 3.0])
    torque = np.array([0.1, 0.2, 0.3])
    position = np.array([0.1, 0.2, 0.3])
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    recorder = McapTrialRecorder(path, START_NS, METADATA, params) if path is not None else None
    clock = time.perf_counter
    parts = dict.fromkeys(PARTS, 0.0)
    start, start_cpu = clock(), time.process_time()
    for k in range(args.ticks):
        t = k / RATE_HZ
        x = work()
        if recorder is not None:
            values = {name: x + i for i, name in enumerate(names)}
            c0 = clock()
            recorder.scalars(t, values)
            c1 = clock()
            recorder.skeleton("true", t, joints)
            c2 = clock()
            recorder.wrench("wrist", t, force, torque)
            c3 = clock()
            for frame in frames:
                recorder.transform("world", frame, t, position, quat)
            c4 = clock()
            parts["scalars"] += c1 - c0
            parts["skeleton"] += c2 - c1
            parts["wrench"] += c3 - c2
            parts["transforms"] += c4 - c3
    if recorder is not None:
        c0 = clock()
        recorder.close()
        parts["close"] += clock() - c0
    return TrialTiming(clock() - start, time.process_time() - start_cpu, parts)


def throughput(directory: Path, n: int) -> None:
    params = RecordingParams(scene_rate_hz=None)
    joints = np.random.default_rng(1).standard_normal((17, 3))
    vector = np.ones(3)
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    jpeg = b"\xff\xd8" + bytes(20_000)
    cases: dict[str, tuple[int, Callable[[McapTrialRecorder, float], None]]] = {
        "scalars (1 name per call)": (1, lambda r, t: r.scalars(t, {"cap": 1.0})),
        "scalars (10 names per call)": (10, lambda r, t: r.scalars(t, dict.fromkeys("abcdefghij", 1.0))),
        "transform": (1, lambda r, t: r.transform("world", "ee", t, vector, quat)),
        "wrench": (1, lambda r, t: r.wrench("wrist", t, vector, vector)),
        "event": (1, lambda r, t: r.event(t, "repetition start")),
        "skeleton, scene every call": (2, lambda r, t: r.skeleton("true", t, joints)),
        "image (20 kB)": (1, lambda r, t: r.image("front", t, jpeg, "camera_front")),
    }
    print(f"throughput, {n} calls each")
    print(f"  {'call':30s} {'messages/s':>11s} {'us/call':>8s}")
    for i, (label, (per_call, call)) in enumerate(cases.items()):
        recorder = McapTrialRecorder(directory / f"throughput_{i}.mcap", START_NS, METADATA, params)
        start = time.perf_counter()
        for k in range(n):
            call(recorder, k / RATE_HZ)
        recorder.close()
        elapsed = time.perf_counter() - start
        print(f"  {label:30s} {per_call * n / elapsed:11.0f} {elapsed / n * 1e6:8.1f}")


def overhead(directory: Path, args: argparse.Namespace) -> None:
    messages = args.scalars + 2 + 1 + args.transforms
    print(
        f"\noverhead at {RATE_HZ:.0f} Hz: {args.ticks} ticks ({args.ticks / RATE_HZ:.0f} s of trial) x {args.rounds} alternating rounds;"
        f" per tick 1 skeleton, {args.scalars} scalars, 1 wrench, {args.transforms} transform(s)"
        f" ({messages} messages with the scene, {messages - 1} without)"
    )
    print(f"  {'work/tick':>9s} {'scene':>6s} {'no log':>7s} {'log':>7s} {'wall ratio':>10s} {'CPU ratio':>9s} {'log/tick':>8s} {'of 2 ms':>7s}   log/tick by part [us]")
    counter = 0
    for n_solves in args.solves:
        for scene_rate in (None, args.scene_rate_hz):
            params = RecordingParams(scene_rate_hz=scene_rate)
            bare, logged = [], []
            for _ in range(args.rounds):
                bare.append(_trial(None, args, n_solves, params))
                counter += 1
                logged.append(_trial(directory / f"overhead_{counter}.mcap", args, n_solves, params))
            wall_bare = statistics.median(r.wall for r in bare)
            wall_log = statistics.median(r.wall for r in logged)
            cpu_ratio = statistics.median(r.cpu for r in logged) / statistics.median(r.cpu for r in bare)
            parts = {p: statistics.median(r.parts[p] for r in logged) / args.ticks * 1e6 for p in PARTS}
            cost = sum(parts.values())
            scene = "full" if scene_rate is None else f"{scene_rate:.0f} Hz"
            breakdown = " ".join(f"{p} {v:.1f}" for p, v in parts.items())
            print(
                f"  {wall_bare / args.ticks * 1e6:7.1f}us {scene:>6s} {wall_bare:6.2f}s {wall_log:6.2f}s {wall_log / wall_bare:10.3f} {cpu_ratio:9.3f}"
                f" {cost:6.1f}us {cost / (1e6 / RATE_HZ) * 100:6.2f}%   {breakdown}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000, help="ticks per simulated trial (500 Hz)")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds per configuration")
    parser.add_argument("--solves", type=int, nargs="+", default=[1, 40, 120], help="9x9 solves per tick, one workload each")
    parser.add_argument("--scalars", type=int, default=10, help="scalars per tick")
    parser.add_argument("--transforms", type=int, default=1, help="transforms per tick")
    parser.add_argument("--scene-rate-hz", type=float, default=50.0, help="the reduced scene rate to compare with full rate")
    parser.add_argument("--throughput-calls", type=int, default=20000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        throughput(Path(tmp), args.throughput_calls)
        overhead(Path(tmp), args)


if __name__ == "__main__":
    main()
