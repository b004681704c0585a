"""Synthetic responders: virtual participants answer from what they experienced.

The model (parameters in each instrument file's ``synthetic`` section; all quantities
on the item's response range scaled to [0, 1]):

1. **Experience.** For every driver ``k`` (``measure``, ``low``, ``high``) read the
   participant's stored measure in this condition and block: the mean over the
   condition's trials (trial-level rows), or else the condition-level value. Map it to
   ``e_k = clip((x - low) / (high - low), 0, 1)``.
2. **Individual traits**, drawn once per participant from
   ``study.seeding.generator(seed, "synthetic_respondent", participant_index)`` and
   therefore the same in every condition and instrument: a response bias
   ``b = bias_sd * z_b`` (acquiescence: the same shift on every item, negatively worded
   ones included, which is what reverse coding cancels) and a sensitivity
   ``g = exp(gain_sd * z_g)``, with ``z_b, z_g ~ N(0, 1)``.
3. **Item latent.** ``u_j = baseline_j + g * sum_k loading_jk * e_k + b + eps_j`` with
   ``eps_j ~ N(0, noise_sd)`` drawn from the generator the runner passes for this
   administration.
4. **Ordinal answer.** ``y_j = min + step * round(clip(u_j, 0, 1) * (max - min) / step)``:
   the nearest allowed answer.
5. **Pairwise choices** (NASA-TLX weights): pair ``(a, b)`` chooses ``a`` with
   probability ``1 / (1 + exp(-(u_a - u_b) / pair_temperature))``: the subscale felt as
   more demanding is more often named the bigger contributor to workload.
6. **Presentation order** is drawn first from the same generator, as for a person.

Every answer is stored with ``source = "synthetic"`` and ``entered_by =
"synthetic_responder"``; the runner marks the administration ``synthetic``. Baselines
and loadings in the built-in files are modelling assumptions giving the direction of
the papers' findings; they are not fitted to any published data.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from apparatus.interface import Subject
from study.errors import StudyError
from study.instruments.answers import presentation_order
from study.instruments.model import Driver, Instrument
from study.seeding import generator
from study.store.interface import Response

SOURCE = "synthetic"
ACTOR = "synthetic_responder"


class SyntheticRespondent:
    """A :class:`study.runner.Respondent` answering every instrument from the model above.

    Args:
        instruments: instrument id -> instrument; each needs a ``synthetic`` section.
        drivers: driver name -> :class:`Driver` replacing the files' drivers of that name
            (to point the built-in files at another apparatus's measures).

    Raises:
        StudyError: if an instrument has no synthetic model.
    """

    def __init__(self, instruments: Mapping[str, Instrument], drivers: Mapping[str, Driver] | None = None):
        missing = [name for name, inst in instruments.items() if inst.synthetic is None]
        if missing:
            raise StudyError(f"instrument(s) {', '.join(missing)} have no synthetic section; a simulated study cannot answer them")
        self.instruments = dict(instruments)
        self.drivers = dict(drivers or {})

    @classmethod
    def for_protocol(cls, loaded, drivers: Mapping[str, Driver] | None = None) -> SyntheticRespondent:
        """The respondent for a loaded protocol's instruments (``study.loading.LoadedProtocol``)."""
        from study.instruments.library import protocol_instruments

        return cls(protocol_instruments(loaded), drivers)

    def answer(self, store, subject: Subject, condition: str, block: int, instrument: str, rng: np.random.Generator) -> tuple[list[Response], list[str]]:
        """Answers of ``subject`` to ``instrument`` after ``condition`` in ``block``, and their presentation order."""
        inst = self.instruments.get(instrument)
        if inst is None:
            raise StudyError(f"the synthetic responder has no instrument {instrument!r} (has: {', '.join(self.instruments)})")
        model = inst.synthetic
        if model is None:
            raise StudyError(f"instrument {instrument!r} has no synthetic section")
        order = presentation_order(inst, rng)
        prov = store.provenance()
        if prov is None:
            raise StudyError("the store holds no study (no provenance)")
        traits = generator(int(prov.seed), "synthetic_respondent", subject.index).standard_normal(2)
        bias = model.bias_sd * float(traits[0])
        gain = math.exp(model.gain_sd * float(traits[1]))
        drivers = {name: self.drivers.get(name, drv) for name, drv in model.drivers.items()}
        experience = {name: experience_level(store, subject.participant_id, condition, block, drv) for name, drv in drivers.items()}
        latent: dict[str, float] = {}
        for it in inst.items:
            link = model.items[it.id]
            shift = sum(loading * experience[name] for name, loading in link.loadings.items())
            latent[it.id] = link.baseline + gain * shift + bias + model.noise_sd * float(rng.standard_normal())
        values: dict[str, float] = {}
        s = inst.scale
        for it in inst.items:
            steps = round(min(max(latent[it.id], 0.0), 1.0) * (s.max - s.min) / s.step)
            values[it.id] = s.min + steps * s.step
        for pair in inst.pairs:
            p_first = 1.0 / (1.0 + math.exp(-(latent[pair.first] - latent[pair.second]) / model.pair_temperature))
            values[pair.id] = 0.0 if float(rng.random()) < p_first else 1.0
        responses = [Response(subject.participant_id, condition, block, instrument, item, values[item], SOURCE, ACTOR) for item in inst.answer_ids]
        return responses, list(order)


def experience_level(store, participant_id: str, condition: str, block: int, driver: Driver) -> float:
    """The driver's measure for this participant and condition, mapped onto [0, 1].

    Raises:
        StudyError: if the measure is not stored for that condition (naming those that are).
    """
    db = store.connection()
    rows = db.execute(
        "SELECT repetition, value FROM measures WHERE participant_id = ? AND condition = ? AND block = ? AND measure = ?",
        (participant_id, condition, block, driver.measure),
    ).fetchall()
    trial_values = [v for rep, v in rows if rep is not None and v is not None]
    level_values = [v for rep, v in rows if rep is None and v is not None]
    values = trial_values or level_values
    if not values:
        known = [r[0] for r in db.execute(
            "SELECT DISTINCT measure FROM measures WHERE participant_id = ? AND condition = ? AND block = ? ORDER BY measure",
            (participant_id, condition, block))]
        raise StudyError(
            f"synthetic responder: measure {driver.measure!r} is not stored for {participant_id} in {condition} (block {block}); "
            f"stored: {', '.join(known) or 'none'}. Name another measure in the instrument's synthetic.drivers"
        )
    x = float(np.mean(values))
    return min(max((x - driver.low) / (driver.high - driver.low), 0.0), 1.0)
