"""``hrcstudy power``: known powers within their intervals, the same results on any cluster, resume after kill -9."""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from study.dask_runner import ClusterChoice
from study.errors import StudyError
from study.loading import load_protocol, load_protocol_text
from study.pool_store import PoolStore
from study.power import PowerOptions, cohort_arrays, run_power
from tests.support.entry_points import environment, plugin_site

FIXTURES = Path(__file__).parent / "fixtures"
SHIFT = FIXTURES / "power_shift.yaml"
DELTA = 1.5  # conditions.B.settings.level in power_shift.yaml (A is 0)
NOISE_SD = 1.0


def _row(table: pd.DataFrame, test: str, n: int) -> pd.Series:
    rows = table[(table["test"] == test) & (table["n"] == n)]
    assert len(rows) == 1, table[["test", "n"]]
    return rows.iloc[0]


def _within(row: pd.Series, value: float) -> None:
    assert row.power_ci_low <= value <= row.power_ci_high, (value, row.power, row.power_ci_low, row.power_ci_high)


def _shift(tmp_path: Path, **replace: str) -> Path:
    text = SHIFT.read_text().replace("level: 0.5", f"level: {DELTA}")
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / "shift.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def pooled(tmp_path_factory, loopback_scheduler):
    """A pool of 60 from the normal-shift protocol, 1000 studies of 6 and 300 of 12, on the loopback cluster."""
    out = tmp_path_factory.mktemp("pooled")
    loaded = load_protocol(_shift(out))
    options = PowerOptions((6, 12), replicates=1000, pool=60)
    return loaded, out / "power", run_power(loaded, out / "power", options, ClusterChoice(scheduler=loopback_scheduler))


def test_pool_power_of_a_sign_consistent_wilcoxon_is_the_exact_hypergeometric(pooled):
    _, out, result = pooled
    store = PoolStore(out)
    arrays = cohort_arrays(result.pool, store.frames(result.pool.key))
    store.close()
    cells = arrays.cells[("score", "mean")]
    positive = cells[:, 1] > cells[:, 0]
    # Two conditions in a balanced Latin square: studies of 6 take three participants of each order.
    probability = {True: 1.0, False: 1.0}
    for order in sorted(set(arrays.sequences)):
        members = np.array([s == order for s in arrays.sequences])
        size, up = int(members.sum()), int((positive & members).sum())
        probability[True] *= math.comb(up, 3) / math.comb(size, 3)
        probability[False] *= math.comb(size - up, 3) / math.comb(size, 3)
    exact = probability[True] + probability[False]  # two-sided exact p = 2/64 < .05 only when all six signs agree
    row = _row(result.table, "Wilcoxon B vs A", 6)
    _within(row, exact)
    assert row.replicates == 1000 and row.failed == 0
    assert 0.2 < exact < 0.8  # a case that can fail: neither always nor never significant


def test_power_table_columns_and_sizes(pooled):
    _, _, result = pooled
    table = result.table
    assert list(table["n"].unique()) == [6, 12]
    assert set(table["test"]) == {"Wilcoxon B vs A", "repeated-measures ANOVA"}
    for column in ("power", "power_ci_low", "power_ci_high", "median_effect", "median_p", "replicates", "alpha"):
        assert table[column].notna().all(), column
    assert (table["power_ci_low"] <= table["power"]).all() and (table["power"] <= table["power_ci_high"]).all()
    power = table.set_index(["test", "n"])["power"]
    assert power[("repeated-measures ANOVA", 12)] > power[("repeated-measures ANOVA", 6)]
    assert result.seconds_per_participant > 0 and result.seconds_per_study > 0


def test_a_second_run_reads_the_stored_studies(pooled, loopback_scheduler):
    loaded, out, result = pooled
    again = run_power(loaded, out, PowerOptions((6, 12), replicates=1000, pool=60), ClusterChoice(scheduler=loopback_scheduler))
    pd.testing.assert_frame_equal(again.table, result.table, check_exact=True)


def test_a_pool_smaller_than_a_study_is_refused():
    with pytest.raises(StudyError, match="--pool 5: smaller than the largest size 6"):
        PowerOptions((4, 6), replicates=10, pool=5)


@pytest.mark.slow
def test_resimulated_power_matches_the_population(tmp_path, loopback_scheduler):
    loaded = load_protocol(_shift(tmp_path))
    # 200 new studies: a 99.9 % interval, so that a correct estimate fails this test once in a thousand seeds, not once in twenty
    options = PowerOptions((6,), replicates=200, resimulate=True, confidence=0.999)
    result = run_power(loaded, tmp_path / "power", options, ClusterChoice(scheduler=loopback_scheduler))
    q = stats.norm.cdf(DELTA / (math.sqrt(2.0) * NOISE_SD))
    _within(_row(result.table, "Wilcoxon B vs A", 6), q**6 + (1 - q) ** 6)
    from statsmodels.stats.power import TTestPower

    t_power = TTestPower().power(effect_size=DELTA / (math.sqrt(2.0) * NOISE_SD), nobs=6, alpha=0.05)
    _within(_row(result.table, "repeated-measures ANOVA", 6), t_power)  # with two conditions: the paired t-test


@pytest.mark.slow
def test_one_and_two_local_workers_and_a_cluster_give_identical_results(tmp_path, loopback_scheduler):
    loaded = load_protocol(_shift(tmp_path))
    options = PowerOptions((4, 6), replicates=100, pool=16)
    tables, measures = [], []
    for name, choice in (("one", ClusterChoice(workers=1)), ("two", ClusterChoice(workers=2)),
                         ("cluster", ClusterChoice(scheduler=loopback_scheduler))):
        result = run_power(loaded, tmp_path / name, options, choice)
        store = PoolStore(tmp_path / name)
        measures.append(store.frames(result.pool.key).measures)
        store.close()
        tables.append(result.table)
    for table, frame in zip(tables[1:], measures[1:]):
        pd.testing.assert_frame_equal(table, tables[0], check_exact=True)
        pd.testing.assert_frame_equal(frame, measures[0], check_exact=True)


def _stored(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as conn:
            return conn.execute("SELECT COUNT(*) FROM participants").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


@pytest.mark.slow
def test_kill_9_then_resume_equals_an_uninterrupted_run(tmp_path, loopback_scheduler):
    proto = _shift(tmp_path, **{"samples_per_trial: 1": "samples_per_trial: 1\n  trial_seconds: 0.25"})
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "study.cli", "power", str(proto), "--out", str(out), "--pool", "12", "--sizes", "4,6",
           "--replicates", "100", "--workers", "2", "--quiet"]
    env = environment(plugin_site(tmp_path, "scripted_kind", {"scripted": "tests.support.scripted:KIND"}))
    # a killed worker cannot remove its participant's temporary folder: keep those in the test's own folder
    (tmp_path / "tmp").mkdir()
    env["TMPDIR"] = str(tmp_path / "tmp")
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while _stored(out / "simulations.sqlite") < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the command and its local workers, all at once
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    before = _stored(out / "simulations.sqlite")
    assert 3 <= before < 12
    resumed = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert resumed.returncode == 0, resumed.stderr
    reference = run_power(load_protocol_text(proto.read_text(), proto), tmp_path / "reference", PowerOptions((4, 6), 100, pool=12),
                          ClusterChoice(scheduler=loopback_scheduler))
    killed = pd.read_csv(out / "power.csv")
    expected = pd.read_csv(_csv(reference.table, tmp_path / "reference.csv"))
    pd.testing.assert_frame_equal(killed, expected, check_exact=True)


def _csv(table: pd.DataFrame, path: Path) -> Path:
    table.to_csv(path, index=False)
    return path
