"""The methods paragraph of a report, generated from the stored protocol and data."""

from __future__ import annotations

from analysis.study_data import StudyData

_SCHEMES = {
    "random": "randomised for each participant (a seeded permutation per participant)",
    "latin_square": "counterbalanced with a cyclic Latin square",
    "balanced_latin_square": "counterbalanced with a Williams balanced Latin square (first-order carry-over balanced)",
    "fixed": "the same for every participant",
}

_TESTS = {
    "between_conditions": "Kruskal-Wallis tests across conditions (tie-corrected H, epsilon-squared) followed by Steel-Dwass all-pairs comparisons; Shapiro-Wilk and Anderson-Darling tests per condition",
    "paired_vs_reference": "two-sided Wilcoxon signed-rank tests against the reference condition (exact for small n, zero differences dropped)",
    "instrument_scores": "the instrument's scores tested as named in the analysis",
    "participant_measures": "descriptive statistics",
    "learning_curves": "learning curves of the per-iteration log",
    "trial_timeseries": "recorded time series of one participant's trials",
    "log_curves": "curves of a per-step log",
}


def _mean_sd(values) -> str:
    values = values.dropna()
    if values.empty:
        return "not recorded"
    return f"{values.mean():.2f} ± {values.std(ddof=1):.2f}" if len(values) > 1 else f"{values.mean():.2f}"


def methods_paragraphs(data: StudyData) -> list[str]:
    p = data.protocol
    people = data.participants
    n = len(people)
    sexes = people["sex"].value_counts().to_dict()
    sex_text = f" ({sexes.get('female', 0)} female, {sexes.get('male', 0)} male)" if sexes else ""
    kind = "simulated participants (virtual workers sampled from the protocol's anthropometric distributions)" if (people["source"] == "simulated").all() else "participants"
    first = (f"{n} {kind}{sex_text}, height {_mean_sd(people['height_m'])} m"
             + (f", mass {_mean_sd(people['mass_kg'])} kg" if people["mass_kg"].notna().any() else "")
             + (f", arm length {_mean_sd(people['arm_length_m'])} m" if people["arm_length_m"].notna().any() else "") + ".")
    conds = ", ".join(p.condition_names())
    design = (f"Within-subject design with {len(p.conditions)} conditions ({conds}). The order of conditions was "
              f"{_SCHEMES[p.design.counterbalancing.value]}. Each condition was run {p.design.repetitions} time(s) in a row"
              + (f", in {p.design.blocks} blocks" if p.design.blocks > 1 else "") + ".")
    if p.instruments.after_each_condition:
        design += f" After each condition participants answered: {', '.join(p.instruments.after_each_condition)}."
    done = int((data.trials["status"] == "complete").sum())
    design += f" {done} of {len(data.trials)} planned trials are complete."
    tests = sorted({spec.kind for spec in p.analyses})
    stats = "Analyses: " + "; ".join(_TESTS[t] for t in tests) + "." if tests else "The protocol names no analyses."
    return [first, design, stats, f"Apparatus: {data.provenance.apparatus_kind}; study seed {data.provenance.seed}."]
