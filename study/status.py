"""``hrcstudy status``: who and what is done, what is next."""

from __future__ import annotations

from dataclasses import dataclass

from study.store import Store


@dataclass(frozen=True)
class ParticipantStatus:
    participant_id: str
    trials_done: int
    trials_total: int
    administrations_due: int
    next_step: str  # e.g. "Fixed, repetition 2" or "done"


def study_status(store: Store) -> list[ParticipantStatus]:
    """Progress of every participant, in enrolment order."""
    admin = store.administrations()
    out = []
    for subject in store.subjects():
        trials = store.trials(subject.participant_id)
        done = sum(t.status == "complete" for t in trials)
        mine = admin[admin["participant_id"] == subject.participant_id] if not admin.empty else admin
        due = mine[mine["status"] != "complete"] if not mine.empty else mine
        pending = [t for t in trials if t.status != "complete"]
        if pending:
            t = pending[0]
            note = " (interrupted; will re-run)" if t.status in ("incomplete", "running") else ""
            nxt = f"{t.condition}, block {t.block}, repetition {t.repetition}{note}"
        elif len(due):
            first = due.iloc[0]
            nxt = f"questionnaire {first['instrument']} after {first['condition']}"
        else:
            nxt = "done"
        out.append(ParticipantStatus(subject.participant_id, done, len(trials), len(due), nxt))
    return out
