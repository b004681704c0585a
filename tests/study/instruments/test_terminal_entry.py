"""``questionnaire enter`` driven through its prompts: bad answers re-asked, back, resume, audit."""

import json
import re

import pytest

from study.instruments.answers import AdministrationKey, EntryError
from study.instruments.entry_terminal import enter
from study.instruments.model import load_instrument
from study.instruments.files import BUILTIN_DIR
from study.store import open_store

HRC = load_instrument(BUILTIN_DIR / "hrc_questionnaire.yaml")
TLX = load_instrument(BUILTIN_DIR / "nasa_tlx.yaml")
HRC_ANSWERS = {"good_coworker": 6, "not_adapted": 1, "prefer_alone": 0, "trying_to_help": 5, "matches_expectations": 4,
               "helped_posture": 7, "exhausted_for_hours": 2, "comfortable_pickup": 6, "chronic_pain": 1}
TLX_ANSWERS = {"mental_demand": 30, "physical_demand": 75, "temporal_demand": 20, "performance": 15, "effort": 60, "frustration": 5}
HEADER = re.compile(r"^\[(\d+)/(\d+)\] (.*)$")


class Terminal:
    """Plays a person at the keyboard: a scripted token per prompt; '=' types the intended answer."""

    def __init__(self, script):
        self.script = list(script)
        self.lines: list[str] = []
        self.prompts: list[str] = []
        self.asked: list[str] = []  # item id shown at each prompt

    def output(self, line: str) -> None:
        self.lines.append(line)

    def current(self) -> str:
        for i in range(len(self.lines) - 1, -1, -1):
            m = HEADER.match(self.lines[i])
            if m:
                text = m.group(3)
                for inst in (HRC, TLX):
                    for it in inst.items:
                        if text in (it.text, f"{it.label}: {it.text}"):
                            return it.id
                # a pair: the next line names the two factors
                first, second = re.findall(r"\d = ([A-Za-z ]+?)(?:\s{2,}|$)", self.lines[i + 1])
                ids = {TLX.label(x): x for x in TLX_ANSWERS}
                return f"pair.{ids[first]}.{ids[second]}"
        raise AssertionError("no item shown")

    def input(self, prompt: str) -> str:
        self.prompts.append(prompt)
        self.asked.append(self.current())
        if not self.script:
            raise EOFError
        token = self.script.pop(0)
        if token != "=":
            return token
        item = self.asked[-1]
        if item.startswith("pair."):
            _, a, b = item.split(".")
            return "1" if TLX_ANSWERS[a] >= TLX_ANSWERS[b] else "2"  # the more demanding one
        return str({**HRC_ANSWERS, **TLX_ANSWERS}[item])


def _run(study_dir, term, **kw):
    kw.setdefault("instrument", "hrc_questionnaire")
    return enter(study_dir, "P01", "A", entered_by="ra1", input_fn=term.input, output_fn=term.output, **kw)


def _table(study_dir, name):
    store = open_store(study_dir)
    try:
        return store.table(name)
    finally:
        store.close()


def test_bad_answers_are_asked_again_back_and_resume(study_dir):
    term = Terminal(["x", "9", "", "2.5", "=", "=", "b", "", "=", "q"])
    summary = _run(study_dir, term)
    assert summary.stopped and summary.answered == 3 and summary.corrected == 0
    assert summary.summary() == "3 answers saved, 0 corrected, 0 questionnaire(s) completed; stopped (resume with the same command)"
    first = term.asked[0]
    assert term.asked[:5] == [first] * 5  # asked again after each refused answer
    assert f"not accepted: {first}: 'x' is not a number" in term.lines
    assert f"not accepted: {first}: 9 is outside 0..7" in term.lines
    assert "an answer is required" in term.lines
    assert f"not accepted: {first}: 2.5 is not one of 0..7 in steps of 1" in term.lines
    second, third = term.asked[5], term.asked[6]
    assert term.asked[7] == second and term.asked[8] == third  # 'b' went back, Enter kept the saved answer
    assert f"    (saved: {HRC_ANSWERS[second]}; Enter keeps it)" in term.lines
    assert term.prompts[0] == "answer 0-7 (b = back, q = stop): "
    adm = _table(study_dir, "administrations").set_index(["participant_id", "condition", "instrument"]).loc[("P01", "A", "hrc_questionnaire")]
    assert adm["status"] == "in_progress"
    order = json.loads(adm["item_order"])
    assert order[:3] == [first, second, third] and sorted(order) == sorted(HRC_ANSWERS)

    again = Terminal(["="] * 6)
    summary = _run(study_dir, again)
    assert "resuming at item 4 of 9" in again.lines
    assert again.asked == order[3:]
    assert summary.answered == 6 and not summary.stopped
    assert summary.completed == [str(AdministrationKey("P01", "A", 1, "hrc_questionnaire"))]
    r = _table(study_dir, "responses")
    assert dict(zip(r["item"], r["value"])) == {k: float(v) for k, v in HRC_ANSWERS.items()}
    assert set(r["source"]) == {"terminal"} and set(r["entered_by"]) == {"ra1"} and set(r["entry"]) == {1}
    events = _table(study_dir, "events")
    entered = events[events.kind == "answer_entered"]
    assert len(entered) == 9 and set(entered["actor"]) == {"ra1"} and entered["old_value"].isna().all()
    assert (events.kind == "administration_complete").sum() == 1
    adm = _table(study_dir, "administrations").set_index(["participant_id", "condition", "instrument"]).loc[("P01", "A", "hrc_questionnaire")]
    assert adm["status"] == "complete" and json.loads(adm["item_order"]) == order

    done = Terminal([])
    _run(study_dir, done)
    assert done.lines == [f"{AdministrationKey('P01', 'A', 1, 'hrc_questionnaire')}: already complete"]


def test_tlx_in_the_terminal_with_a_correction(study_dir):
    term = Terminal(["37", "=", "b", "85"] + ["="] * 5 + ["3"] + ["="] * 15)
    summary = _run(study_dir, term, instrument="nasa_tlx")
    assert "not accepted: mental_demand: 37 is not one of 0..100 in steps of 5" in term.lines
    assert any(line.startswith("not accepted: pair.") and line.endswith("answer 1 or 2, not '3'") for line in term.lines)
    assert term.prompts[0] == "answer 0-100 in steps of 5 (b = back, q = stop): "
    # refused, saved, back from physical_demand, corrected, on again
    assert term.asked[:6] == ["mental_demand", "mental_demand", "physical_demand", "mental_demand", "physical_demand", "temporal_demand"]
    assert summary.answered == 21 and summary.corrected == 1
    r = _table(study_dir, "responses")
    stored = dict(zip(r["item"], r["value"]))
    assert stored["mental_demand"] == 85.0 and len(stored) == 21
    events = _table(study_dir, "events")
    fix = events[events.kind == "answer_corrected"]
    assert len(fix) == 1 and json.loads(fix["old_value"].iloc[0]) == 30.0 and json.loads(fix["new_value"].iloc[0]) == 85.0
    assert fix["actor"].iloc[0] == "ra1"
    assert "nasa_tlx block 1 mental_demand entry 1: 30 -> 85 (terminal)" == fix["message"].iloc[0]


def test_unknown_participant_and_condition(study_dir):
    with pytest.raises(EntryError, match="no participant 'P99' in this study"):
        enter(study_dir, "P99", "A", input_fn=lambda p: "", output_fn=lambda s: None)
    with pytest.raises(EntryError, match=r"no questionnaire for P01 after Z; administrations: hrc_questionnaire after A \(block 1, due\), nasa_tlx after A"):
        enter(study_dir, "P01", "Z", input_fn=lambda p: "", output_fn=lambda s: None)
