"""spec/evidence.json against the presets of every preset set: each preset measured from the
engine's output (its stimulus timeline, respira.Breather run over the video's length) and checked
against every row of its state, relative to neutral breathing (the control condition of the same
length). A set other than paper2010 also names, per change, what it ``shows``: checked the same way.

A row whose preset ``agrees`` must show the row's direction (and bound or magnitude); one that
``contradicts`` must not — the contradiction is asserted, not hidden; ``not-modelled`` means the
preset leaves the measure where neutral has it.
"""

from __future__ import annotations

import json
from collections import Counter
from functools import cache

import pytest
from jsonschema import Draft202012Validator

from respira.library import PRESET_SETS, STATES, read_presets, spec_dir, state
from respira.timeline import timeline
from respira.timeline.measures import MEASURES, direction, measure

SPEC = spec_dir()
DOC = json.loads((SPEC / "evidence.json").read_text(encoding="utf-8"))
SCHEMA = json.loads((SPEC / "schema" / "evidence.schema.json").read_text(encoding="utf-8"))
ROWS = DOC["rows"]
FPS = 120


SETS = [p for p in PRESET_SETS if p != "paper2010"]


@cache
def measured(name: str, condition: str, presets: str = "paper2010") -> dict[str, float]:
    return measure(timeline(name, condition, fps=FPS, presets=presets))


def agreement(row: dict, presets: str = "paper2010") -> tuple[bool, str]:
    """Whether the set's preset shows what the row says, and what was measured."""
    m = row["measure"]
    value = measured(row["state"], "expressive", presets)[m]
    neutral = measured(row["state"], "control", presets)[m]
    got = direction(value, neutral)
    ok = got == row["direction"]
    what = f"{m} {value:.4g} against neutral {neutral:.4g}: {got}"
    bound = row.get("bound")
    if ok and bound is not None:
        ok = value / neutral <= bound["ratio_max"]
        what += f", ratio {value / neutral:.3g} (bound {bound['ratio_max']})"
    magnitude = row["magnitude"] or {}
    if ok and "tolerance" in magnitude:
        ok = abs(value - magnitude["value"]) <= magnitude["tolerance"] * magnitude["value"]
        what += f", against {magnitude['value']} {magnitude['unit']} ± {magnitude['tolerance']:.0%}"
    return ok, what


def test_the_file_matches_its_schema():
    Draft202012Validator.check_schema(SCHEMA)
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in Draft202012Validator(SCHEMA).iter_errors(DOC)]
    assert errors == []


def test_rows_are_unique_and_name_known_sources_measures_and_states():
    ids = Counter(r["id"] for r in ROWS)
    assert [i for i, n in ids.items() if n > 1] == []
    assert set(DOC["measures"]) == set(MEASURES)
    for r in ROWS:
        assert r["id"] == f"{r['state']}/{r['measure']}/{r['source']}"
        assert r["source"] in DOC["sources"] and r["state"] in STATES
        if r["locator"] is None:  # an unchecked page or table is said so
            assert "No page or table" in r["note"]


def test_every_state_has_evidence_and_every_source_is_used():
    assert {r["state"] for r in ROWS} == set(STATES)
    assert {r["source"] for r in ROWS} == set(DOC["sources"])


def test_recalled_and_chosen_content_says_so():
    for r in ROWS:
        if r["basis"] == "recall":
            assert "to be checked" in r["note"], r["id"]
        if "bound" in r or "tolerance" in (r["magnitude"] or {}):
            assert "ours" in (r.get("bound", {}).get("choice", "") + r["note"]), r["id"]


@pytest.mark.parametrize("presets", PRESET_SETS)
@pytest.mark.parametrize("row", ROWS, ids=lambda r: r["id"])
def test_each_preset_set_against_the_row(row, presets):
    expect = row["presets"][presets]["expect"]
    ok, what = agreement(row, presets)
    if expect == "agrees":
        assert ok, f"{row['id']} ({presets}): expected to agree, measured {what}"
    elif expect == "contradicts":
        assert not ok, (
            f"{row['id']} ({presets}): documented as a contradiction, but the preset agrees: {what}"
        )
    else:
        m = row["measure"]
        value = measured(row["state"], "expressive", presets)[m]
        neutral = measured(row["state"], "control", presets)[m]
        assert direction(value, neutral) == "none", (
            f"{row['id']} ({presets}): not modelled, but measured {what}"
        )


def test_every_row_speaks_of_every_set():
    assert all(set(r["presets"]) == set(PRESET_SETS) for r in ROWS)


def test_the_documented_contradictions():
    def contradictions(presets: str) -> list[str]:
        return sorted(r["id"] for r in ROWS if r["presets"][presets]["expect"] == "contradicts")

    assert contradictions("paper2010") == ["focus/rate/boiten1998", "joy/depth/boiten1998"]
    # the second set answers the overdone focus; joy's depth stays a contradiction (see its reason)
    assert contradictions("respira2026") == ["joy/depth/boiten1998"]


@pytest.mark.parametrize("presets", SETS)
def test_a_set_names_real_sources_and_measures(presets):
    _, _, overlay = read_presets(presets)
    for name, change in overlay["changes"].items():
        assert set(change["sources"]) <= set(DOC["sources"]), name
        assert {s["measure"] for s in change["shows"]} <= set(MEASURES), name


def shows(presets: str) -> list[tuple[str, dict]]:
    _, _, overlay = read_presets(presets)
    return [(name, s) for name, change in overlay["changes"].items() for s in change["shows"]]


@pytest.mark.parametrize(
    ("presets", "name", "claim"),
    [(p, n, c) for p in SETS for n, c in shows(p)],
    ids=lambda x: x if isinstance(x, str) else f"{x['measure']}-{x['direction']}",
)
def test_what_each_change_shows(presets, name, claim):
    m = claim["measure"]
    value = measured(name, "expressive", presets)[m]
    neutral = measured(name, "control", presets)[m]
    assert direction(value, neutral) == claim["direction"], (
        f"{name} ({presets}): {m} {value:.4g} vs {neutral:.4g}"
    )


@pytest.mark.parametrize("presets", SETS)
def test_a_change_changes_something_and_the_rest_is_the_papers(presets):
    _, _, overlay = read_presets(presets)
    for name in STATES:
        ours, paper = state(name, presets), state(name)
        same = (ours.pattern, ours.event, ours.duration, ours.event_time, ours.face, ours.still) == (
            paper.pattern,
            paper.event,
            paper.duration,
            paper.event_time,
            paper.face,
            paper.still,
        )
        assert same == (name not in overlay["changes"]), name
        assert (ours.change is None) == (name not in overlay["changes"]), name


def test_the_measures_see_what_the_presets_are():
    excitement = measured("excitement", "expressive")
    assert excitement["rate"] == pytest.approx(40.0)
    assert excitement["depth"] == pytest.approx(0.35, abs=0.01)
    assert excitement["ie_ratio"] == pytest.approx(1.0, abs=0.01)
    assert measured("joy", "expressive")["pulse_frequency"] == pytest.approx(4.0, rel=0.02)
    assert measured("disgust", "expressive")["pauses"] > 0 and measured("disgust", "control")["pauses"] == 0
    neutral = measured("excitement", "control")
    assert neutral["rate"] == pytest.approx(15.0) and neutral["variability"] == 0
