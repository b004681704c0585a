"""``questionnaire import``: a bad file lists every error and imports nothing; a good one imports once."""

import pandas as pd
import pytest

from study.instruments.csv_import import CsvImportError, import_csv
from study.instruments.model import load_instrument
from study.instruments.files import BUILTIN_DIR
from study.store import open_store

HRC = load_instrument(BUILTIN_DIR / "hrc_questionnaire.yaml")
TLX = load_instrument(BUILTIN_DIR / "nasa_tlx.yaml")
HEADER = "participant_id,condition,block,instrument,item,value,entry"


def _tables(study_dir):
    store = open_store(study_dir)
    try:
        return store.table("responses"), store.table("administrations"), store.table("events")
    finally:
        store.close()


def _good_rows() -> list[str]:
    rows = [f"P01,A,1,hrc_questionnaire,{it.id},{i % 8},1" for i, it in enumerate(HRC.items)]
    ratings = dict(zip([it.id for it in TLX.items], [40, 80, 25, 10, 65, 5]))
    rows += [f"P01,A,1,nasa_tlx,{k},{v},1" for k, v in ratings.items()]
    # Pairs keyed as the name circled on the paper form.
    rows += [f"P01,A,1,nasa_tlx,{p.id},{p.first if ratings[p.first] >= ratings[p.second] else p.second},1" for p in TLX.pairs]
    rows += [f"P02,B,1,hrc_questionnaire,{it.id},{7 - i % 8},1" for i, it in enumerate(HRC.items)]
    return rows


def test_good_file_imports_atomically_and_twice_is_once(study_dir, tmp_path):
    path = tmp_path / "forms.csv"
    path.write_text("\n".join([HEADER, *_good_rows()]) + "\n")
    report = import_csv(study_dir, path, imported_by="ra2")
    assert (report.rows, report.new, report.unchanged, report.administrations_completed) == (39, 39, 0, 3)
    assert report.summary() == f"{path}: 39 rows; 39 answers imported, 0 already stored; 3 questionnaire(s) completed"
    responses, admins, events = _tables(study_dir)
    assert len(responses) == 39 and set(responses["source"]) == {"csv"} and set(responses["entered_by"]) == {"ra2"}
    done = admins[admins.status == "complete"]
    assert sorted(zip(done.participant_id, done.condition, done.instrument)) == [
        ("P01", "A", "hrc_questionnaire"), ("P01", "A", "nasa_tlx"), ("P02", "B", "hrc_questionnaire")]
    tlx = responses[responses.instrument == "nasa_tlx"].set_index("item")["value"]
    assert tlx["pair.mental_demand.physical_demand"] == 1.0 and tlx["pair.mental_demand.temporal_demand"] == 0.0
    assert (events.kind == "answer_entered").sum() == 39

    again = import_csv(study_dir, path, imported_by="ra2")
    assert (again.new, again.unchanged, again.administrations_completed) == (0, 39, 0)
    responses2, _, events2 = _tables(study_dir)
    pd.testing.assert_frame_equal(responses, responses2)
    assert (events2.kind == "answer_entered").sum() == 39
    assert (events2.kind == "csv_import").sum() == 2 and again.sha256 == report.sha256


def test_bad_file_reports_every_error_and_imports_nothing(study_dir, tmp_path):
    rows = [
        "P01,A,1,hrc_questionnaire,good_coworker,6,1",            # 2 ok, but the form lacks its other items
        "P01,A,1,hrc_questionnaire,not_adapted,8,1",              # 3 out of range
        "P01,A,1,hrc_questionnaire,prefer_alone,two,1",           # 4 not a number
        "P01,A,1,hrc_questionnaire,good_coworker,5,1",            # 5 duplicate of row 2
        "P99,A,1,hrc_questionnaire,good_coworker,5,1",            # 6 unknown participant
        "P01,Z,1,hrc_questionnaire,good_coworker,5,1",            # 7 no such condition
        "P01,A,one,hrc_questionnaire,good_coworker,5,1",          # 8 block not a number
        "P01,A,1,hrc_questionnaire,good_co_worker,5,1",           # 9 unknown item
        "P01,A,1,nasa_tlx,pair.mental_demand.effort,frustration,1",  # 10 not one of the pair
        "P01,A,1,nasa_tlx,effort,35,3",                           # 11 bad entry
        "P01,A,1,,chronic_pain,3,1",                              # 12 empty instrument
        "P01,A,1,hrc_questionnaire,chronic_pain",                 # 13 too few fields
        "P01,A,1,nasa_tlx,effort,37,1",                           # 14 off the 5-step grid
    ]
    path = tmp_path / "bad.csv"
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    with pytest.raises(CsvImportError) as exc:
        import_csv(study_dir, path)
    p = str(path)
    assert exc.value.problems == [
        f"{p}:row 3, column 'value': not_adapted: 8 is outside 0..7",
        f"{p}:row 4, column 'value': prefer_alone: 'two' is not a number",
        f"{p}:row 5, column 'item': good_coworker of hrc_questionnaire for P01 after A (block 1) entry 1 is also on row 2",
        f"{p}:row 6, column 'participant_id': no participant 'P99' in this study",
        f"{p}:row 7, column 'condition': no hrc_questionnaire is due for P01 after 'Z' in block 1 (due after: A, B, C, D)",
        f"{p}:row 8, column 'block': 'one' is not a whole number",
        f"{p}:row 9, column 'item': hrc_questionnaire has no item 'good_co_worker' (items: {', '.join(HRC.answer_ids)})",
        f"{p}:row 10, column 'value': pair.mental_demand.effort: 'frustration' is neither 'mental_demand' nor 'effort' (nor the codes 0, 1)",
        f"{p}:row 11, column 'entry': '3' is not 1 or 2",
        f"{p}:row 12, column 'instrument': empty",
        f"{p}:row 13: 5 fields, the header has 7",
        f"{p}:row 14, column 'value': effort: 37 is not one of 0..100 in steps of 5",
        f"{p}:row 2, column 'item': hrc_questionnaire for P01 after A (block 1) entry 1 lacks 8 answer(s): "
        "not_adapted, prefer_alone, trying_to_help, matches_expectations, helped_posture, exhausted_for_hours, comfortable_pickup, chronic_pain",
    ]
    responses, admins, events = _tables(study_dir)
    assert responses.empty and set(admins["status"]) == {"due"}
    assert not events["kind"].isin(["answer_entered", "csv_import"]).any()


def test_header_problems(study_dir, tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("participant_id,condition,instrument,item,vaule\nP01,A,hrc_questionnaire,good_coworker,3\n")
    with pytest.raises(CsvImportError) as exc:
        import_csv(study_dir, path)
    assert exc.value.problems == [
        f"{path}:row 1: missing column(s) block, value (required: participant_id, condition, block, instrument, item, value)",
        f"{path}:row 1, column 'vaule': unknown column (columns: participant_id, condition, block, instrument, item, value, entry, entered_by)",
    ]
    empty = tmp_path / "e.csv"
    empty.write_text("")
    with pytest.raises(CsvImportError, match="the file is empty"):
        import_csv(study_dir, empty)


def test_a_file_contradicting_stored_answers_is_refused(study_dir, tmp_path):
    good = tmp_path / "forms.csv"
    good.write_text("\n".join([HEADER, *_good_rows()]) + "\n")
    import_csv(study_dir, good)
    changed = [r.replace("P02,B,1,hrc_questionnaire,good_coworker,7,1", "P02,B,1,hrc_questionnaire,good_coworker,3,1") for r in _good_rows()]
    path = tmp_path / "changed.csv"
    path.write_text("\n".join([HEADER, *changed]) + "\n")
    before = _tables(study_dir)[0]
    with pytest.raises(CsvImportError) as exc:
        import_csv(study_dir, path)
    assert exc.value.problems == [f"{path}:row 32, column 'value': good_coworker of hrc_questionnaire for P02 after B (block 1) entry 1 "
                                  "is stored as 7; the file says 3 (correct it instead of importing)"]
    pd.testing.assert_frame_equal(before, _tables(study_dir)[0])
