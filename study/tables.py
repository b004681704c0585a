"""Tidy tables of a stored study, one row per observation (what ``export`` writes).

Columns (documented in docs/data.md):

* ``participants``: participant_id, index, sex, height_m, mass_kg, arm_length_m, source,
  then one column per participant attribute the apparatus stored.
* ``trials``: participant_id, seq, block, position, condition, repetition, status,
  attempts, started_at, ended_at.
* ``measures``: participant_id, condition, block, repetition, measure, value, unit
  (condition and repetition empty for participant-level, repetition empty for
  condition-level measures).
* ``logs``: participant_id, condition, block, log, step, field, value.
* ``responses``: participant_id, condition, block, instrument, item, entry, value,
  source, entered_by, entered_at.
* ``events``: the audit trail.
"""

from __future__ import annotations

import pandas as pd

from study.store import Store

TIDY_TABLES = ("participants", "trials", "measures", "logs", "responses", "events")


def tidy(store: Store, name: str) -> pd.DataFrame:
    """One tidy table by name (see the module docstring)."""
    if name == "participants":
        p = store.table("participants").rename(columns={"idx": "index"}).sort_values("index")
        attrs = store.table("participant_attributes")
        if not attrs.empty:
            attrs = attrs.assign(value=attrs["value_text"].where(attrs["value_text"].notna(), attrs["value_num"]))
            wide = attrs.pivot(index="participant_id", columns="name", values="value").reset_index()
            p = p.merge(wide, on="participant_id", how="left")
        return p.reset_index(drop=True)
    if name == "trials":
        t = store.table("trials").drop(columns=["trial_id"])
        return t.sort_values(["participant_id", "seq"]).reset_index(drop=True)
    if name == "measures":
        m = store.table("measures")
        for col in ("block", "repetition"):
            m[col] = m[col].astype("Int64")
        order = ["participant_id", "condition", "block", "repetition", "measure"]
        return m.sort_values(order, na_position="first").reset_index(drop=True)
    if name == "logs":
        lg = store.table("logs")
        lg["block"] = lg["block"].astype("Int64")
        return lg.sort_values(["participant_id", "condition", "log", "step", "field"], na_position="first").reset_index(drop=True)
    if name == "responses":
        r = store.table("responses")
        return r.sort_values(["participant_id", "block", "condition", "instrument", "item", "entry"]).reset_index(drop=True)
    if name == "events":
        return store.table("events")
    raise ValueError(f"no tidy table {name!r} (tables: {', '.join(TIDY_TABLES)})")
