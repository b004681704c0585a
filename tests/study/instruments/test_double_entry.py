"""Double data entry: a second independent keying and the list of every mismatch."""

import json

import pytest

from study.instruments.answers import EntryError
from study.instruments.csv_import import import_csv
from study.instruments.double_entry import Mismatch, compare_entries, mismatch_report, resolve_mismatch
from study.instruments.entry_terminal import enter
from study.instruments.model import AnswerError, load_instrument
from study.instruments.files import BUILTIN_DIR
from study.store import open_store

HRC = load_instrument(BUILTIN_DIR / "hrc_questionnaire.yaml")
FORM = {"good_coworker": 6, "not_adapted": 1, "prefer_alone": 0, "trying_to_help": 5, "matches_expectations": 4,
        "helped_posture": 7, "exhausted_for_hours": 2, "comfortable_pickup": 6, "chronic_pain": 1}


def _csv(tmp_path, name, pid, cond, answers, entry):
    path = tmp_path / name
    lines = ["participant_id,condition,block,instrument,item,value,entry"]
    lines += [f"{pid},{cond},1,hrc_questionnaire,{k},{v},{entry}" for k, v in answers.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_mismatches_listed_then_resolved(study_dir, tmp_path):
    import_csv(study_dir, _csv(tmp_path, "first.csv", "P01", "A", FORM, 1), imported_by="ra1")
    import_csv(study_dir, _csv(tmp_path, "p2.csv", "P02", "A", FORM, 1), imported_by="ra1")
    assert compare_entries(study_dir) == []  # nothing double-entered yet

    # The second typist keys P01's form at the terminal, misreading two answers.
    typed = {**FORM, "prefer_alone": 6, "chronic_pain": 7}
    lines: list[str] = []

    def keyboard(prompt: str) -> str:
        shown = next(line for line in reversed(lines) if line.startswith("["))
        text = shown.split("] ", 1)[1]
        return str(typed[next(it.id for it in HRC.items if it.text == text)])

    enter(study_dir, "P01", "A", instrument="hrc_questionnaire", entry=2, entered_by="ra2", input_fn=keyboard, output_fn=lines.append)
    assert not any("saved:" in line for line in lines)  # entry 1's values are never shown
    # P02's form is keyed only in part (the typist stops after 7 items), with one misreading.
    typed = {**FORM, "good_coworker": 5}
    count = iter(range(100))
    enter(study_dir, "P02", "A", instrument="hrc_questionnaire", entry=2, entered_by="ra2",
          input_fn=lambda prompt: "q" if next(count) == 7 else keyboard(prompt), output_fn=lines.append)
    found = compare_entries(study_dir)
    store = open_store(study_dir)
    order = {r.participant_id: json.loads(r.item_order) for r in store.table("administrations").itertuples()
             if r.condition == "A" and r.instrument == "hrc_questionnaire" and r.participant_id in ("P01", "P02")}
    status = store.table("administrations").set_index(["participant_id", "condition", "instrument"])["status"]
    store.close()
    assert found[:2] == sorted([Mismatch("P01", "A", 1, "hrc_questionnaire", "prefer_alone", 0.0, 6.0),
                                Mismatch("P01", "A", 1, "hrc_questionnaire", "chronic_pain", 1.0, 7.0)], key=lambda m: order["P01"].index(m.item))
    unkeyed = order["P02"][7:]
    expected = [Mismatch("P02", "A", 1, "hrc_questionnaire", item, float(FORM[item]), 5.0 if item == "good_coworker" else None)
                for item in order["P02"] if item == "good_coworker" or item in unkeyed]
    assert found[2:] == expected
    assert status[("P01", "A", "hrc_questionnaire")] == "complete"  # entry 2 never changes the status
    report = mismatch_report(study_dir)
    assert len(found) == 2 + 2 + ("good_coworker" not in unkeyed)
    assert report[-1] == f"{len(found)} mismatch(es); 2 of 2 entered administration(s) have a second entry"
    assert f"P02 A block 1 hrc_questionnaire {unkeyed[-1]}: entry 1 = {FORM[unkeyed[-1]]}, entry 2 = missing" in report

    with pytest.raises(EntryError, match="needs a reason"):
        resolve_mismatch(study_dir, found[0], 0, resolved_by="pi", reason=" ")
    with pytest.raises(AnswerError):
        resolve_mismatch(study_dir, found[0], 9, resolved_by="pi", reason="checked paper form")
    # The paper forms show that entry 1 was right every time.
    for m in found:
        resolve_mismatch(study_dir, m, m.entry1, resolved_by="pi", reason="checked paper form")
    assert compare_entries(study_dir) == []
    store = open_store(study_dir)
    events = store.table("events")
    store.close()
    fixes = events[(events.kind == "answer_corrected") & (events.actor == "pi")]
    assert all("reason: checked paper form" in m for m in fixes["message"])
    n_fixed = 3 - ("good_coworker" in unkeyed)
    assert len(fixes) == n_fixed and ((events.kind == "answer_entered") & (events.actor == "pi")).sum() == 2  # the unkeyed ones
