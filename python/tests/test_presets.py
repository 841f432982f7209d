"""Preset sets (spec/presets/*.json, spec/MODEL.md §11): the overlay applied to the paper's files,
its errors, and what the loaded respira2026 set is. What each set's presets show against the
evidence is python/tests/test_evidence.py; the breathing of the set in both runtimes is pinned by
spec/vectors/presets/respira2026.json.
"""

from __future__ import annotations

import copy
import json
import shutil

import numpy as np
import pytest

import respira
from respira import PatternError, UnknownNameError
from respira import library as library_module
from respira.library import PRESET_SETS, apply_presets, read_presets
from respira.timeline import timeline

SPEC = library_module.spec_dir()
BASE = read_presets("paper2010")[:2]
OVERLAY = json.loads((SPEC / "presets" / "respira2026.json").read_text(encoding="utf-8"))


def test_every_set_but_the_papers_has_its_file():
    assert PRESET_SETS[0] == respira.DEFAULT_PRESETS == "paper2010"
    files = sorted(p.stem for p in (SPEC / "presets").glob("*.json"))
    assert files == sorted(PRESET_SETS[1:])


@pytest.mark.parametrize("presets", PRESET_SETS)
def test_each_set_loads_all_fourteen_states(presets):
    table = respira.affects(presets)
    assert list(table) == list(respira.STATES)
    assert {a.presets for a in table.values()} == {presets}


def test_the_default_is_the_papers_and_unchanged():
    assert respira.affects() == respira.affects("paper2010")
    assert all(a.change is None and a.still == () for a in respira.affects().values())
    assert respira.state("relaxation").duration == 14.0


def test_unknown_sets_are_named():
    for call in (
        lambda: respira.affects("paper2011"),
        lambda: respira.state("joy", "Respira2026"),
        lambda: respira.affect("joy", None),
        lambda: timeline("joy", presets="x"),
    ):
        with pytest.raises(UnknownNameError, match=r"presets: .* is not one of paper2010, respira2026"):
            call()


def test_the_second_set_is_what_its_file_says():
    ours = respira.affects("respira2026")
    assert ours["relaxation"].duration == 30.0 and ours["sadness"].duration == 24.0
    assert ours["surprise"].still == ("suspension",) and ours["disgust"].still == ("suspension",)
    relaxation = ours["relaxation"].pattern.layers[0]
    assert (relaxation.rate, relaxation.balance) == (8, 0.3)
    assert relaxation.cycle.taus[1] == pytest.approx(0.6 / 1.6)  # I:E 0.6: the peak at 0.375 of the breath
    assert ours["focus"].pattern.layers[0].rate == 20
    assert [layer.name for layer in ours["sadness"].pattern.layers] == ["slow", "sigh", "sadness"]
    assert ours["panic"].pattern.layers[0].irregularity == 0.1
    # surprise keeps the paper's breathing: only its staging changes
    assert ours["surprise"].pattern == respira.state("surprise").pattern
    assert ours["surprise"].event == respira.state("surprise").event
    for name, change in OVERLAY["changes"].items():
        assert ours[name].change == change["reason"]


def test_a_sets_gestures_are_its_own():
    paper, ours = respira.gestures(), respira.gestures("respira2026")
    assert set(paper) == set(ours)
    assert ours["sigh"] == paper["sigh"] and ours["laugh"] != paper["laugh"]
    # the set's joy plays the set's laugh: nine pulses 1/4.6 s apart
    laugh = [layer for layer in respira.state("joy", "respira2026").pattern.layers if layer.name == "laugh"]
    assert laugh[0] == ours["laugh"][0]
    b = respira.Breather(respira.neutral(), gestures=ours)
    b.gesture("laugh", "immediate")
    t = np.arange(0, 3.0, 1 / 200)
    v = []
    for _ in t:
        b.update(1 / 200)
        v.append(b.volume())
    v = np.array(v)
    peaks = t[1:-1][(v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:])]
    assert len(peaks) >= 9
    assert np.diff(peaks[1:9]).mean() == pytest.approx(1 / 4.6, abs=0.01)


def test_the_timeline_plays_the_set():
    tl = timeline("relaxation", presets="respira2026", fps=30)
    assert tl.duration == 30.0 and tl.seconds == 30.0
    assert tl.balance[-1] == pytest.approx(0.3)
    control = timeline("relaxation", "control", presets="respira2026", fps=30)
    assert control.seconds == 30.0 and control.balance[-1] == pytest.approx(0.5)
    assert timeline("relaxation", fps=30).seconds == 14.0


def apply(change):
    doc = copy.deepcopy(OVERLAY)
    change(doc)
    return apply_presets(*copy.deepcopy(BASE), doc)


BROKEN = [
    ("a field no set has", lambda d: d.update(extra=1), "presets.extra: not a field of a preset set"),
    ("another base", lambda d: d.update(base="respira2026"), 'presets.base: "respira2026" is not paper2010'),
    ("no name", lambda d: d.pop("name"), "presets.name: null is not a name"),
    ("changes not an object", lambda d: d.update(changes=[]), "presets.changes: expected an object, got []"),
    (
        "an unknown state",
        lambda d: d["changes"].update(glee={"reason": "r", "sources": ["s"]}),
        'changes.glee: "glee" is not one of excitement, relaxation',
    ),
    (
        "a change without its reason",
        lambda d: d["changes"]["focus"].pop("reason"),
        "changes.focus.reason: a change needs its reason (text)",
    ),
    (
        "a change without sources",
        lambda d: d["changes"]["focus"].update(sources=[]),
        "changes.focus.sources: a change needs its sources (a list of source ids)",
    ),
    (
        "an unknown field of a change",
        lambda d: d["changes"]["focus"].update(rate=20),
        "changes.focus.rate: not a field of a change",
    ),
    (
        "an unknown stimulus field",
        lambda d: d["changes"]["focus"].update(stimulus={"length": 6}),
        "changes.focus.stimulus.length: not a field of a stimulus",
    ),
]


#: The same overlays, with the same problems, are checked in js/test/presets.test.ts (the twins).
SHAPES = [
    ("a gesture that is not an object", lambda d: d["gestures"].update(laugh=5),
     ["presets.gestures.laugh: expected an object with a list of layers, got 5"]),
    ("a gesture without layers", lambda d: d["gestures"].update(laugh={}),
     ["presets.gestures.laugh: expected an object with a list of layers, got an object"]),
    ("a pattern that is null", lambda d: d["changes"]["focus"].update(pattern=None),
     ["changes.focus.pattern: expected a pattern object, got null"]),
    ("a duration that is text", lambda d: d["changes"]["relaxation"]["stimulus"].update(duration="x"),
     ['changes.relaxation.stimulus.duration: "x" is not a length in (0, 3600] s']),
    ("a negative duration", lambda d: d["changes"]["sadness"]["stimulus"].update(duration=-1),
     ["changes.sadness.stimulus.duration: -1 is not a length in (0, 3600] s"]),
    ("a face that is a number", lambda d: d["changes"]["focus"].update(stimulus={"face": 3}),
     ["changes.focus.stimulus.face: expected an object (preset, weight, timing), got 3"]),
    ("a face with bad fields", lambda d: d["changes"]["focus"].update(
        stimulus={"face": {"preset": "", "weight": 2, "timing": "later", "size": 1}}),
     ["changes.focus.stimulus.face.size: not a field of a face",
      'changes.focus.stimulus.face.preset: "" is not a preset name',
      "changes.focus.stimulus.face.weight: 2 is not a weight in [0, 1]",
      'changes.focus.stimulus.face.timing: "later" is not one of constant, event, gesture']),
    ("an event time that is text", lambda d: d["changes"]["surprise"]["stimulus"].update(event_time="2"),
     ['changes.surprise.stimulus.event_time: "2" is not a time ≥ 0 s']),
    ("no name, base or changes", lambda d: [d.pop(k) for k in ("name", "base", "changes")],
     ["presets.name: null is not a name", "presets.base: null is not paper2010",
      "presets.changes: expected an object, got null"]),
]  # fmt: skip


@pytest.mark.parametrize(("change", "problems"), [b[1:] for b in SHAPES], ids=[b[0] for b in SHAPES])
def test_a_misshapen_overlay_is_named_not_a_crash(change, problems):
    with pytest.raises(PatternError) as info:
        apply(change)
    assert info.value.problems == problems


def test_an_event_after_the_video_is_named(spec_copy):
    edit_set(spec_copy, lambda d: d["changes"]["surprise"]["stimulus"].update(event_time=12))
    with pytest.raises(PatternError) as info:
        respira.affects("respira2026")
    assert info.value.problems == [
        "study.states.surprise.event_time: 12 is not before the video's end (10 s)"
    ]


def test_an_overlay_that_is_not_an_object_is_named(spec_copy):
    (spec_copy / "presets" / "respira2026.json").write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(PatternError, match=r"presets: expected an object, got \[1, 2\]"):
        respira.affects("respira2026")


@pytest.mark.parametrize(("change", "message"), [b[1:] for b in BROKEN], ids=[b[0] for b in BROKEN])
def test_a_broken_overlay_names_what_is_wrong(change, message):
    with pytest.raises(PatternError) as info:
        apply(change)
    assert any(p.startswith(message) for p in info.value.problems), info.value.problems


def test_every_problem_of_an_overlay_at_once():
    def change(d):
        d["changes"]["focus"].pop("reason")
        d["changes"]["joy"]["sources"] = "filippelli2001"
        d["extra"] = True

    with pytest.raises(PatternError) as info:
        apply(change)
    assert len(info.value.problems) == 3


def test_applying_leaves_the_papers_documents_alone():
    before = copy.deepcopy(BASE)
    apply_presets(*BASE, OVERLAY)
    assert BASE == before


@pytest.fixture
def spec_copy(tmp_path, monkeypatch):
    """A copy of spec/'s presets the test may break; the library reloads from it."""
    for name in ("affects.json", "study.json"):
        shutil.copy(SPEC / name, tmp_path / name)
    shutil.copytree(SPEC / "presets", tmp_path / "presets")
    monkeypatch.setattr(library_module, "spec_dir", lambda: tmp_path)
    library_module._library.cache_clear()
    yield tmp_path
    library_module._library.cache_clear()


def edit_set(folder, change) -> None:
    path = folder / "presets" / "respira2026.json"
    doc = json.loads(path.read_text(encoding="utf-8"))
    change(doc)
    path.write_text(json.dumps(doc), encoding="utf-8")


def test_a_still_layer_must_exist(spec_copy):
    edit_set(spec_copy, lambda d: d["changes"]["surprise"]["stimulus"].update(still=["suspensoin"]))
    with pytest.raises(PatternError) as info:
        respira.affects("respira2026")
    assert info.value.problems == [
        'study.states.surprise.still: "suspensoin" names no layer of the pattern or event'
    ]
    assert respira.affects()["surprise"].still == ()  # the paper's set is unharmed


def test_a_broken_pattern_in_a_set_has_its_library_path(spec_copy):
    edit_set(spec_copy, lambda d: d["changes"]["focus"]["pattern"]["layers"][0].update(rate=0))
    with pytest.raises(PatternError) as info:
        respira.affects("respira2026")
    assert info.value.problems == ["states.focus.pattern.layers[0].rate: 0 is outside [1, 120] breaths/min"]


def test_the_files_name_must_be_the_sets(spec_copy):
    edit_set(spec_copy, lambda d: d.update(name="other"))
    with pytest.raises(PatternError, match='presets.name: "other" is not respira2026, the file\'s name'):
        respira.affects("respira2026")
