"""Store round trips, the append-only audit trail and schema versioning."""

import sqlite3

import pytest

from apparatus.interface import LogRow, Measure, Subject
from study.errors import StoreError
from study.plan import PlannedTrial
from study.store import open_store
from study.store.interface import Provenance, Response
from study.store.schema import LATEST


def _prov() -> Provenance:
    return Provenance("2026-01-01T00:00:00+00:00", "s", "p.yaml", "text", "abc", 7, "scripted", "0.1.0", None, "3.11", "linux")


@pytest.fixture
def store(tmp_path):
    s = open_store(tmp_path / "study", create=True)
    subjects = [Subject("P01", 0, "female", 1.6, 60.0, None), Subject("P02", 1, None, 1.8, None, 0.6)]
    trials = [PlannedTrial("P01", 0, 1, 1, "A", 1), PlannedTrial("P01", 1, 1, 1, "A", 2), PlannedTrial("P02", 0, 1, 1, "A", 1)]
    s.initialise(_prov(), subjects, "simulated", trials)
    yield s
    s.close()


def test_wal_mode_and_version(store):
    assert store.connection().execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert store.schema_version() == LATEST


def test_round_trip(store):
    assert store.provenance() == _prov()
    assert [s.participant_id for s in store.subjects()] == ["P01", "P02"]
    assert store.subjects()[1] == Subject("P02", 1, None, 1.8, None, 0.6)
    session = store.begin_session()
    trial = store.trials("P01")[0]
    attempt = store.start_attempt(trial.trial_id, session, "rec.mcap")
    store.complete_trial(trial, attempt, [Measure("cap", 4.25, "1"), Measure("nan", float("nan"))], [LogRow("it", 0, {"x": 1.5})], ["note"], session)
    m = store.table("measures")
    assert m[["participant_id", "condition", "block", "repetition", "measure", "value", "unit"]].values.tolist()[0] == ["P01", "A", 1, 1, "cap", 4.25, "1"]
    assert m["value"].isna().tolist() == [False, True]
    assert store.trials("P01")[0].status == "complete"
    assert store.table("attempts")["recording"].tolist() == ["rec.mcap"]
    store.put_condition_outcome("P01", "A", 1, [Measure("learnt_height_m", 1.1, "m")], [LogRow("gola", 0, {"P": 1.0})])
    store.put_condition_outcome("P01", "A", 1, [Measure("learnt_height_m", 1.1, "m")], [LogRow("gola", 0, {"P": 1.0})])  # resume: idempotent
    assert len(store.table("measures")) == 3
    with pytest.raises(StoreError, match="not deterministic"):
        store.put_condition_outcome("P01", "A", 1, [Measure("learnt_height_m", 1.2, "m")], [])
    store.put_participant_outcome("P01", {"trait": "neck", "gain": 0.5}, [], [])
    assert set(store.table("participant_attributes")["name"]) == {"trait", "gain"}
    store.ensure_administrations("P01", "A", 1, ["q"])
    store.complete_administration("P01", "A", 1, "q", [Response("P01", "A", 1, "q", "i1", 3, "synthetic", "model")], ["i1"], True, session)
    assert store.table("responses")["value"].tolist() == [3.0]
    assert store.administrations("P01")["status"].tolist() == ["complete"]


def test_failed_write_leaves_nothing(store):
    session = store.begin_session()
    trial = store.trials("P01")[0]
    attempt = store.start_attempt(trial.trial_id, session, None)
    with pytest.raises(sqlite3.IntegrityError):
        # the same measure twice violates the unique key: the whole trial write rolls back
        store.complete_trial(trial, attempt, [Measure("cap", 1.0), Measure("cap", 2.0)], [], [], session)
    assert store.table("measures").empty
    assert store.trials("P01")[0].status == "running"


def test_events_are_append_only(store):
    store.log_event("note", "hello", actor="tester", old_value=1, new_value=2)
    db = store.connection()
    with pytest.raises(sqlite3.IntegrityError, match="append-only"):
        db.execute("UPDATE events SET message = 'x'")
    with pytest.raises(sqlite3.IntegrityError, match="append-only"):
        db.execute("DELETE FROM events")
    ev = store.table("events")
    assert ev.iloc[-1][["kind", "actor", "message", "old_value", "new_value"]].tolist() == ["note", "tester", "hello", "1", "2"]


def test_interrupted_trials_are_recovered(store):
    s1 = store.begin_session()
    t = store.trials("P01")[0]
    store.start_attempt(t.trial_id, s1, None)
    s2 = store.begin_session()
    rows = store.recover_interrupted(s2)
    assert [r.trial_id for r in rows] == [t.trial_id]
    assert store.trials("P01")[0].status == "incomplete"
    assert store.table("attempts")["status"].tolist() == ["incomplete"]
    assert store.start_attempt(t.trial_id, s2, None) == 2


def test_refuses_newer_schema(tmp_path):
    s = open_store(tmp_path, create=True)
    s.connection().execute(f"PRAGMA user_version = {LATEST + 1}")
    s.close()
    with pytest.raises(StoreError, match="newer than this program"):
        open_store(tmp_path)


def test_missing_study(tmp_path):
    with pytest.raises(StoreError, match="no study here"):
        open_store(tmp_path / "nothing")


def test_cannot_initialise_twice(store):
    with pytest.raises(StoreError, match="already holds a study"):
        store.initialise(_prov(), [], "simulated", [])
