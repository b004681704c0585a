"""``hrcstudy serve``: the questionnaire web app for a lab tablet (server-rendered HTML).

Pages:

* ``/experimenter`` — every participant's trials and questionnaires, what is due next,
  and a link that opens the participant page (refreshes itself every 10 s).
* ``/p/{participant}`` — sends the participant to their next due questionnaire.
* ``/p/{participant}/{condition}/{block}/{instrument}`` — one instrument: every item on
  one page in the administration's presentation order, large touch targets, every item
  required. NASA-TLX subscales are 21-mark scales and its 15 pairs two-button choices.
  Each answer is stored the moment it is chosen (a small script posts it to ``/answer``);
  a reload shows what was saved; the submit button (which also works without the
  script) checks that every item is answered and completes the administration.

Values outside an item's scale are refused by the server whatever the page sent. The
participant sees neither the condition's name nor the aspects (the seed's participants
"did not know the aspects"). The app binds 127.0.0.1 unless told otherwise: it has no
login and must not be exposed to a network.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any
from urllib.parse import quote

from fastapi import FastAPI, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse
from fastapi.templating import Jinja2Templates

from study.errors import StudyError
from study.instruments.answers import (AdministrationKey, EntryError, get_administration, list_administrations,
                                       open_administration, save_answers, saved_answers)
from study.instruments.library import StudyInstruments, study_instruments
from study.instruments.model import PAIR_PREFIX, AnswerError, Instrument, format_value
from study.status import study_status
from study.store import open_store

TEMPLATES = Jinja2Templates(directory=str(Path(__file__).resolve().parent / "templates"))
PARTICIPANT_ACTOR = "participant"


def create_app(study_dir: str | Path) -> FastAPI:
    """The web app serving the study in ``study_dir``.

    Raises:
        StudyError: if there is no study in ``study_dir``.
    """
    study_dir = Path(study_dir)
    store = open_store(study_dir)
    try:
        instruments = study_instruments(store, study_dir)
        prov = store.provenance()
        study_id = prov.study_id if prov else str(study_dir)
    finally:
        store.close()
    app = FastAPI(title=f"hrcstudy questionnaires — {study_id}", docs_url=None, redoc_url=None, openapi_url=None)

    @app.get("/")
    def root() -> RedirectResponse:
        return RedirectResponse("/experimenter", status_code=303)

    @app.get("/experimenter", response_class=HTMLResponse)
    def experimenter(request: Request) -> HTMLResponse:
        store = open_store(study_dir)
        try:
            rows = _progress(store, instruments)
        finally:
            store.close()
        return TEMPLATES.TemplateResponse(request, "experimenter.html", {"study_id": study_id, "rows": rows})

    @app.get("/p/{participant_id}")
    def next_due(request: Request, participant_id: str):
        store = open_store(study_dir)
        try:
            mine = list_administrations(store, participant_id, instruments.order)
            known = store.connection().execute("SELECT 1 FROM participants WHERE participant_id = ?", (participant_id,)).fetchone()
        finally:
            store.close()
        if not known:
            return _message(request, "Unknown participant", f"There is no participant {participant_id!r} in this study.", 404)
        due = [a for a in mine if a.status != "complete" and not a.synthetic]
        if due:
            return RedirectResponse(_form_url(due[0].key), status_code=303)
        return _message(request, "Thank you", "There is no questionnaire for you to fill in right now.", 200)

    @app.get("/p/{participant_id}/{condition}/{block}/{instrument}", response_class=HTMLResponse)
    def form(request: Request, participant_id: str, condition: str, block: int, instrument: str):
        return _render_form(request, AdministrationKey(participant_id, condition, block, instrument), {}, [])

    @app.post("/p/{participant_id}/{condition}/{block}/{instrument}/answer")
    async def answer(request: Request, participant_id: str, condition: str, block: int, instrument: str):
        data = await request.form()
        key = AdministrationKey(participant_id, condition, block, instrument)
        item, value = str(data.get("item", "")), str(data.get("value", ""))
        store = open_store(study_dir)
        try:
            inst = instruments[instrument]
            if get_administration(store, key).status == "complete":
                return JSONResponse({"error": "this questionnaire is already complete"}, status_code=409)
            result = save_answers(store, key, inst, {item: value}, entry=1, source="web", entered_by=PARTICIPANT_ACTOR)
        except (AnswerError, EntryError, StudyError) as exc:
            return JSONResponse({"error": str(exc)}, status_code=422)
        finally:
            store.close()
        return JSONResponse({"saved": item, "value": float(value), "complete": result.completed})

    @app.post("/p/{participant_id}/{condition}/{block}/{instrument}/submit")
    async def submit(request: Request, participant_id: str, condition: str, block: int, instrument: str):
        data = await request.form()
        key = AdministrationKey(participant_id, condition, block, instrument)
        try:
            inst = instruments[instrument]
        except StudyError as exc:
            return _message(request, "Not found", str(exc), 404)
        given = {k: str(v) for k, v in data.items() if k in inst.answer_ids and str(v) != ""}
        errors: list[str] = []
        for k, v in given.items():
            try:
                inst.check_answer(k, v)
            except AnswerError as exc:
                errors.append(str(exc))
        store = open_store(study_dir)
        try:
            stored = saved_answers(store, key, 1)
            missing = [a for a in inst.answer_ids if a not in given and a not in stored]
            if missing:
                errors.append(f"please answer every item ({len(missing)} still open)")
            if errors:
                return _render_form(request, key, given, errors, status=422)
            try:
                if get_administration(store, key).status != "complete":
                    save_answers(store, key, inst, given, entry=1, source="web", entered_by=PARTICIPANT_ACTOR)
            except (AnswerError, EntryError) as exc:
                return _render_form(request, key, given, [str(exc)], status=422)
        finally:
            store.close()
        return RedirectResponse(f"/p/{quote(participant_id, safe='')}", status_code=303)

    def _render_form(request: Request, key: AdministrationKey, given: dict[str, str], errors: list[str], status: int = 200):
        store = open_store(study_dir)
        try:
            try:
                inst = instruments[key.instrument]
                adm = get_administration(store, key)
            except (EntryError, StudyError) as exc:
                return _message(request, "Not found", str(exc), 404)
            if adm.synthetic:
                return _message(request, "Nothing to fill in", "This questionnaire was answered by the synthetic responder.", 409)
            if adm.status == "complete" and not errors:
                return _message(request, "Already done", "This questionnaire is complete. Thank you.", 200,
                                next_url=f"/p/{quote(key.participant_id, safe='')}")
            order = open_administration(store, key, inst, instruments.seed, PARTICIPANT_ACTOR)
            saved = {k: format_value(v) for k, v in saved_answers(store, key, 1).items()}
            mine = list_administrations(store, key.participant_id, instruments.order)
        finally:
            store.close()
        values = {**saved, **given}
        position = next((i for i, a in enumerate(mine) if a.key == key), 0)
        context = {
            "inst": inst, "key": key, "errors": errors, "values": values, "saved_ids": set(saved),
            "ratings": [_rating_view(inst, a) for a in order if not a.startswith(PAIR_PREFIX)],
            "pairs": [_pair_view(inst, a) for a in order if a.startswith(PAIR_PREFIX)],
            "form_url": _form_url(key), "n_done": sum(a.status == "complete" for a in mine), "n_total": len(mine),
            "position": position + 1,
        }
        return TEMPLATES.TemplateResponse(request, "participant_form.html", context, status_code=status)

    return app


def _message(request: Request, title: str, text: str, status: int, next_url: str | None = None) -> HTMLResponse:
    return TEMPLATES.TemplateResponse(request, "message.html", {"title": title, "text": text, "next_url": next_url}, status_code=status)


def _form_url(key: AdministrationKey) -> str:
    return "/p/" + "/".join(quote(str(part), safe="") for part in (key.participant_id, key.condition, key.block, key.instrument))


def _rating_view(inst: Instrument, item_id: str) -> dict[str, Any]:
    item = inst.item(item_id)
    anchors = inst.anchors(item_id)
    lo, hi = inst.scale.min, inst.scale.max
    return {
        "id": item_id, "label": item.label, "text": item.text, "definition": item.definition,
        "choices": [format_value(v) for v in inst.scale.values()],
        "low": anchors.get(lo, format_value(lo)), "high": anchors.get(hi, format_value(hi)),
        "ticks": inst.scale.n_points > 11,
        "middle": format_value(lo + (hi - lo) / 2) if inst.scale.on_grid(lo + (hi - lo) / 2) else None,
    }


def _pair_view(inst: Instrument, pair_id: str) -> dict[str, Any]:
    pair = inst.pair(pair_id)
    return {"id": pair_id, "choices": [("0", inst.label(pair.first)), ("1", inst.label(pair.second))]}


def _progress(store, instruments: StudyInstruments) -> list[dict[str, Any]]:
    adm = list_administrations(store, None, instruments.order)
    rows = []
    for st in study_status(store):
        mine = [a for a in adm if a.key.participant_id == st.participant_id]
        due = [a for a in mine if a.status != "complete" and not a.synthetic]
        rows.append({
            "participant_id": st.participant_id, "url": f"/p/{quote(st.participant_id, safe='')}",
            "trials": f"{st.trials_done}/{st.trials_total}",
            "questionnaires": f"{sum(a.status == 'complete' for a in mine)}/{len(mine)}",
            "in_progress": sum(a.status == "in_progress" for a in mine),
            "synthetic": sum(a.synthetic for a in mine),
            "next_questionnaire": (f"{due[0].key.instrument} after {due[0].key.condition} (block {due[0].key.block})" if due else "none"),
            "next_step": st.next_step,
        })
    return rows


def serve(study_dir: str | Path, host: str = "127.0.0.1", port: int = 8000) -> None:
    """Run the web app for ``study_dir`` until interrupted (binds ``host``; 127.0.0.1 by default)."""
    import uvicorn

    uvicorn.run(create_app(study_dir), host=host, port=port, log_level="info")
