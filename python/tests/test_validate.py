"""The pattern validator's messages (spec/MODEL.md §7), through the public loaders.

Every message is asserted exactly: they are part of the spec and shared with the TypeScript
runtime. ``js_number`` is checked against node's own ``String(x)``.
"""

from __future__ import annotations

import json
import math
import random
import shutil
import struct
import subprocess

import pytest

import respira
from respira import PatternError, load_layer, load_pattern
from respira import library as library_module
from respira.errors import js_number, show

GESTURES = respira.gestures()
KINDS = "linear, sine, keyframe, spline, hold"
LAYER_FIELDS = "name, cycle, rate, depth, repeat, balance, irregularity"
GESTURE_LIST = "laugh, sigh, startle, yawn"


# ----- helpers ------------------------------------------------------------------------------
def problems(raw, gestures=GESTURES, path: str = "") -> list[str]:
    """The problems ``load_pattern`` reports (it must refuse ``raw``)."""
    with pytest.raises(PatternError) as info:
        load_pattern(raw, gestures, path)
    error = info.value
    assert str(error) == "\n".join(error.problems)
    return error.problems


def layer_problems(raw, gestures=GESTURES, path: str = "layer") -> list[str]:
    """The problems ``load_layer`` reports (it must refuse ``raw``)."""
    with pytest.raises(PatternError) as info:
        load_layer(raw, gestures, path)
    return info.value.problems


def linear(**fields) -> dict:
    """A one-layer pattern with a linear cycle and the given layer fields."""
    return {"layers": [{"cycle": {"kind": "linear"}, **fields}]}


def cycle(**cycle_fields) -> dict:
    """A one-layer pattern with the given cycle."""
    return {"layers": [{"cycle": cycle_fields}]}


def frames(*pairs) -> list[dict]:
    return [{"time": t, "volume": v} for t, v in pairs]


def keyframed(times, kind="keyframe", domain=None, **layer_fields) -> dict:
    c = {"kind": kind, "keyframes": frames(*[(t, 0.1 + 0.1 * (i % 2)) for i, t in enumerate(times)])}
    if domain is not None:
        c["domain"] = domain
    return {"layers": [{"cycle": c, **layer_fields}]}


def parse(text: str):
    """JSON as Python's json module reads it (NaN, Infinity and -Infinity included)."""
    return json.loads(text)


# ----- §7 numeric ranges: one rule per case -------------------------------------------------
RANGE_CASES = [
    # rate outside [1, 120] breaths/min
    ("rate below 1", linear(rate=0.5), "layers[0].rate: 0.5 is outside [1, 120] breaths/min"),
    ("rate above 120", linear(rate=200), "layers[0].rate: 200 is outside [1, 120] breaths/min"),
    ("rate negative", linear(rate=-15), "layers[0].rate: -15 is outside [1, 120] breaths/min"),
    # volumes outside [0, 1]
    (
        "keyframe volume above 1",
        cycle(kind="keyframe", keyframes=frames((0, 0.1), (0.5, 1.5), (1, 0.1))),
        "layers[0].cycle.keyframes[1].volume: 1.5 is outside [0, 1]",
    ),
    (
        "keyframe volume below 0",
        cycle(kind="spline", keyframes=frames((0, -0.1), (1, 0.5))),
        "layers[0].cycle.keyframes[0].volume: -0.1 is outside [0, 1]",
    ),
    # depths outside [0, 1]
    ("depth low below 0", linear(depth=[-0.1, 0.2]), "layers[0].depth[0]: -0.1 is outside [0, 1]"),
    ("depth high above 1", linear(depth=[0.1, 1.2]), "layers[0].depth[1]: 1.2 is outside [0, 1]"),
    # pauses outside [0, 30] s
    (
        "post-inspiratory pause above 30 s",
        cycle(kind="linear", post_inspiratory_pause=31),
        "layers[0].cycle.post_inspiratory_pause: 31 is outside [0, 30] s",
    ),
    (
        "post-expiratory pause negative",
        cycle(kind="sine", post_expiratory_pause=-1),
        "layers[0].cycle.post_expiratory_pause: -1 is outside [0, 30] s",
    ),
    (
        "pause on a keyframe cycle",
        cycle(kind="keyframe", keyframes=frames((0, 0), (1, 1)), post_inspiratory_pause=30.5),
        "layers[0].cycle.post_inspiratory_pause: 30.5 is outside [0, 30] s",
    ),
    # absolute lengths and holds outside (0, 60] s
    (
        "absolute keyframe time beyond 60 s",
        cycle(kind="keyframe", domain="absolute", keyframes=frames((0, 0.1), (61, 0.5))),
        "layers[0].cycle.keyframes[1].time: 61 is outside [0, 60] s",
    ),
    ("hold of 0 s", cycle(kind="hold", duration=0), "layers[0].cycle.duration: 0 is outside [0.05, 60] s"),
    (
        "hold beyond 60 s",
        cycle(kind="hold", duration=60.5),
        "layers[0].cycle.duration: 60.5 is outside [0.05, 60] s",
    ),
    (
        "hold negative",
        cycle(kind="hold", duration=-2),
        "layers[0].cycle.duration: -2 is outside [0.05, 60] s",
    ),
    # ie_ratio outside [0.1, 10]
    (
        "ie_ratio below 0.1",
        cycle(kind="linear", ie_ratio=0.05),
        "layers[0].cycle.ie_ratio: 0.05 is outside [0.1, 10]",
    ),
    (
        "ie_ratio above 10",
        cycle(kind="sine", ie_ratio=11),
        "layers[0].cycle.ie_ratio: 11 is outside [0.1, 10]",
    ),
    # irregularity outside [0, 0.5]
    ("irregularity above 0.5", linear(irregularity=0.6), "layers[0].irregularity: 0.6 is outside [0, 0.5]"),
    ("irregularity negative", linear(irregularity=-0.1), "layers[0].irregularity: -0.1 is outside [0, 0.5]"),
    # balances outside [0, 1]
    ("layer balance above 1", linear(balance=1.5), "layers[0].balance: 1.5 is outside [0, 1]"),
    ("pattern balance below 0", {"balance": -0.5, **linear()}, "balance: -0.5 is outside [0, 1]"),
    # relative keyframe times outside [0, 1]
    (
        "relative time beyond 1",
        keyframed([0, 0.5, 1.5]),
        "layers[0].cycle.keyframes[2].time: 1.5 is outside [0, 1]",
    ),
    ("negative time", keyframed([-0.5, 1]), "layers[0].cycle.keyframes[0].time: -0.5 is outside [0, 1]"),
]


@pytest.mark.parametrize(("raw", "message"), [c[1:] for c in RANGE_CASES], ids=[c[0] for c in RANGE_CASES])
def test_out_of_range_values_are_rejected(raw, message):
    assert problems(raw) == [message]


REPEAT_CASES = [
    ("zero", 0, "layers[0].repeat: 0 is outside [1, 1000000]"),
    ("above a million", 1_000_001, "layers[0].repeat: 1000001 is outside [1, 1000000]"),
    ("negative", -3, "layers[0].repeat: -3 is outside [1, 1000000]"),
    ("fraction", 1.5, 'layers[0].repeat: 1.5 is not a whole number or "infinite"'),
    ("other word", "forever", 'layers[0].repeat: "forever" is not a whole number or "infinite"'),
    ("capitalised", "Infinite", 'layers[0].repeat: "Infinite" is not a whole number or "infinite"'),
    ("bool", True, 'layers[0].repeat: true is not a whole number or "infinite"'),
    ("null", None, 'layers[0].repeat: null is not a whole number or "infinite"'),
    ("list", [2], 'layers[0].repeat: [2] is not a whole number or "infinite"'),
    ("NaN", math.nan, 'layers[0].repeat: NaN is not a whole number or "infinite"'),
    ("Infinity", math.inf, 'layers[0].repeat: Infinity is not a whole number or "infinite"'),
]


@pytest.mark.parametrize(
    ("value", "message"), [c[1:] for c in REPEAT_CASES], ids=[c[0] for c in REPEAT_CASES]
)
def test_bad_repeat_of_an_inner_layer(value, message):
    # layers[0] is not last, so a bad value is reported once, as itself
    raw = {"layers": [{"cycle": {"kind": "linear"}, "repeat": value}, {"cycle": {"kind": "linear"}}]}
    assert problems(raw) == [message]


def test_a_bad_repeat_of_the_last_layer_is_reported_once():
    assert problems(linear(repeat=0)) == ["layers[0].repeat: 0 is outside [1, 1000000]"]
    assert problems(linear(repeat="forever")) == [
        'layers[0].repeat: "forever" is not a whole number or "infinite"'
    ]


def test_range_boundaries_are_accepted():
    ok = {
        "layers": [
            {
                "cycle": {
                    "kind": "linear",
                    "ie_ratio": 0.1,
                    "post_inspiratory_pause": 0,
                    "post_expiratory_pause": 30,
                },
                "rate": 1,
                "depth": [0, 1],
                "repeat": 1,
                "balance": 0,
                "irregularity": 0,
            },
            {
                "cycle": {"kind": "sine", "ie_ratio": 10, "post_inspiratory_pause": 30},
                "rate": 120,
                "depth": [0.999, 1],
                "repeat": 1_000_000,
                "balance": 1,
                "irregularity": 0.5,
            },
            {"cycle": {"kind": "hold", "duration": 60}, "repeat": 2.0},
            {"cycle": {"kind": "hold", "duration": 0.05}},
            {"cycle": {"kind": "keyframe", "domain": "absolute", "keyframes": frames((0, 0), (60, 1))}},
            {"cycle": {"kind": "spline", "keyframes": frames((0, 1), (1, 0))}, "repeat": "infinite"},
        ],
        "balance": 1,
    }
    pattern = load_pattern(ok)
    rates = [layer.rate for layer in pattern.layers]
    assert rates[:2] == [1.0, 120.0]
    assert [layer.repeat for layer in pattern.layers] == [1, 1_000_000, 2, 1, 1, math.inf]
    assert isinstance(pattern.layers[2].repeat, int)
    assert pattern.layers[4].cycle.length == 60.0
    assert pattern.balance == 1.0


# ----- §7 keyframe ordering ----------------------------------------------------------------
def test_the_example_message_of_the_model():
    raw = {
        "layers": [
            {"cycle": {"kind": "linear"}, "repeat": 2},
            {
                "cycle": {
                    "kind": "keyframe",
                    "keyframes": frames((0, 0.1), (0.2, 0.3), (0.5, 0.2), (0.4, 0.25), (1, 0.1)),
                }
            },
        ]
    }
    assert problems(raw) == ["layers[1].cycle.keyframes[3].time: 0.4 is before 0.5"]


def test_duplicate_keyframe_times():
    assert problems(keyframed([0, 0.5, 0.5, 1])) == [
        "layers[0].cycle.keyframes[2].time: 0.5 repeats the time of keyframes[1]"
    ]


def test_duplicate_absolute_zero():
    assert problems(keyframed([0, 0], domain="absolute")) == [
        "layers[0].cycle.keyframes[1].time: 0 repeats the time of keyframes[0]"
    ]


def test_first_time_must_be_zero():
    assert problems(keyframed([0.1, 1])) == [
        "layers[0].cycle.keyframes[0].time: 0.1 must be 0 (a cycle starts at the onset of inspiration)"
    ]
    assert problems(keyframed([0.5, 2], domain="absolute")) == [
        "layers[0].cycle.keyframes[0].time: 0.5 must be 0 (a cycle starts at the onset of inspiration)"
    ]


def test_relative_last_time_must_be_one():
    assert problems(keyframed([0, 0.4, 0.9], kind="spline")) == [
        "layers[0].cycle.keyframes[2].time: 0.9 must be 1 (the end of a relative cycle)"
    ]
    assert problems(keyframed([0, 0.9], domain="relative")) == [
        "layers[0].cycle.keyframes[1].time: 0.9 must be 1 (the end of a relative cycle)"
    ]


def test_absolute_last_time_sets_the_length():
    pattern = load_pattern(keyframed([0, 0.7, 2.5], domain="absolute"))
    assert pattern.layers[0].cycle.length == 2.5


def test_a_bad_time_breaks_the_ordering_chain_without_extra_messages():
    # keyframes[1] is out of range: keyframes[2] is compared with nothing
    assert problems(keyframed([0, 7, 0.5, 1])) == ["layers[0].cycle.keyframes[1].time: 7 is outside [0, 1]"]
    # an out-of-range last time is not also "must be 1"
    assert problems(keyframed([0, 1.5])) == ["layers[0].cycle.keyframes[1].time: 1.5 is outside [0, 1]"]


def test_several_ordering_problems():
    assert problems(keyframed([0.2, 0.1, 0.1, 0.8])) == [
        "layers[0].cycle.keyframes[0].time: 0.2 must be 0 (a cycle starts at the onset of inspiration)",
        "layers[0].cycle.keyframes[1].time: 0.1 is before 0.2",
        "layers[0].cycle.keyframes[2].time: 0.1 repeats the time of keyframes[1]",
        "layers[0].cycle.keyframes[3].time: 0.8 must be 1 (the end of a relative cycle)",
    ]


# ----- §7 fields that do not apply --------------------------------------------------------------
def test_rate_on_an_absolute_cycle():
    raw = keyframed([0, 1, 2], domain="absolute", rate=20)
    assert problems(raw) == [
        "layers[0].rate: not used by an absolute cycle (its keyframe times set the rate)"
    ]
    raw = keyframed([0, 1, 2], kind="spline", domain="absolute", rate=999)
    assert problems(raw) == [
        "layers[0].rate: not used by an absolute cycle (its keyframe times set the rate)"
    ]


def test_rate_on_a_relative_keyframe_cycle_is_allowed():
    assert load_pattern(keyframed([0, 1], rate=20)).layers[0].rate == 20.0
    assert load_pattern(keyframed([0, 1], domain="relative", rate=20)).layers[0].rate == 20.0


def test_fields_a_hold_does_not_use():
    raw = {
        "layers": [
            {
                "cycle": {"kind": "hold", "duration": 1},
                "rate": 10,
                "depth": [0.1, 0.2],
                "repeat": 1,
                "balance": 0.5,
                "irregularity": 0.1,
            },
            {"cycle": {"kind": "linear"}},
        ]
    }
    assert problems(raw) == [
        "layers[0].rate: not used by a hold",
        "layers[0].depth: not used by a hold (it keeps the volume it starts from)",
        "layers[0].irregularity: not used by a hold",
    ]


def test_a_hold_may_set_a_balance():
    layer = load_layer({"cycle": {"kind": "hold", "duration": 2}, "balance": 0.2})[0]
    assert layer.balance == 0.2
    assert layer.cycle.length == 2.0


def test_depth_must_rise():
    assert problems(linear(depth=[0.3, 0.2])) == ["layers[0].depth: [0.3, 0.2] must rise (low < high)"]
    assert problems(linear(depth=[0.2, 0.2])) == ["layers[0].depth: [0.2, 0.2] must rise (low < high)"]


@pytest.mark.parametrize(
    ("depth", "shown"),
    [
        ([0.1], "[0.1]"),
        ([0.1, 0.2, 0.3], "[0.1, 0.2, 0.3]"),
        ([], "[]"),
        ("0.05-0.25", '"0.05-0.25"'),
        (None, "null"),
        ({"low": 0.1, "high": 0.2}, "an object"),
        (0.2, "0.2"),
        ([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7], "a list of 7"),
        ([[0.1, 0.2]], "a list of 1"),
    ],
)
def test_depth_must_be_a_pair(depth, shown):
    assert problems(linear(depth=depth)) == [f"layers[0].depth: {shown} is not a [low, high] pair"]


def test_depth_values_must_be_numbers():
    assert problems(linear(depth=["0.1", None])) == [
        'layers[0].depth[0]: "0.1" is not a number',
        "layers[0].depth[1]: null is not a number",
    ]


# ----- §7 layer order -------------------------------------------------------------------------
def test_an_infinite_layer_that_is_not_last():
    raw = {
        "layers": [
            {"cycle": {"kind": "linear"}, "repeat": "infinite"},
            {"cycle": {"kind": "sine"}},
            {"cycle": {"kind": "linear"}},
        ]
    }
    assert problems(raw) == [
        'layers[0].repeat: "infinite" hides the layers after it (layers[1] would never play)'
    ]
    raw["layers"][0]["repeat"] = 1
    raw["layers"][1]["repeat"] = "infinite"
    assert problems(raw) == [
        'layers[1].repeat: "infinite" hides the layers after it (layers[2] would never play)'
    ]


def test_a_last_layer_that_ends():
    assert problems(linear(repeat=3)) == [
        'layers[0].repeat: 3 ends the pattern: the last layer must repeat "infinite"'
    ]
    raw = {"layers": [{"cycle": {"kind": "linear"}}, {"cycle": {"kind": "linear"}, "repeat": 1}]}
    assert problems(raw) == ['layers[1].repeat: 1 ends the pattern: the last layer must repeat "infinite"']


def test_repeat_defaults():
    raw = {"layers": [{"cycle": {"kind": "linear"}}, {"cycle": {"kind": "sine"}}]}
    pattern = load_pattern(raw)
    assert [layer.repeat for layer in pattern.layers] == [1, math.inf]
    assert load_layer({"cycle": {"kind": "linear"}})[0].repeat == 1
    # a layer loaded on its own may repeat forever, and may end
    assert load_layer({"cycle": {"kind": "linear"}, "repeat": "infinite"})[0].repeat == math.inf


def test_a_gesture_cannot_be_last():
    assert problems({"layers": [{"cycle": {"kind": "linear"}, "repeat": 1}, {"gesture": "sigh"}]}) == [
        "layers[1]: a gesture cannot be the last layer (it ends; the last layer repeats forever)"
    ]


def test_unknown_gesture_names():
    raw = {"layers": [{"gesture": "hiccup"}, {"cycle": {"kind": "linear"}}]}
    assert problems(raw) == [f'layers[0].gesture: "hiccup" is not a gesture (one of {GESTURE_LIST})']
    assert problems(raw, gestures={"cough": ()}) == [
        'layers[0].gesture: "hiccup" is not a gesture (one of cough)'
    ]
    assert problems(raw, gestures=None) == [
        'layers[0].gesture: "hiccup" is not a gesture (no gestures were given)'
    ]
    assert problems({"layers": [{"gesture": "Sigh"}, {"cycle": {"kind": "linear"}}]}) == [
        f'layers[0].gesture: "Sigh" is not a gesture (one of {GESTURE_LIST})'
    ]


@pytest.mark.parametrize(
    ("name", "shown"),
    [(3, "3"), (None, "null"), (True, "true"), (["sigh"], '["sigh"]'), ({"name": "sigh"}, "an object")],
)
def test_gesture_names_of_other_types(name, shown):
    raw = {"layers": [{"gesture": name}, {"cycle": {"kind": "linear"}}]}
    assert problems(raw) == [f"layers[0].gesture: {shown} is not a gesture (one of {GESTURE_LIST})"]


def test_a_gesture_reference_expands_to_the_gesture():
    pattern = load_pattern({"layers": [{"gesture": "sigh"}, {"cycle": {"kind": "linear"}}]}, GESTURES)
    assert pattern.layers[0] == GESTURES["sigh"][0]
    assert len(pattern.layers) == len(GESTURES["sigh"]) + 1


def test_a_gesture_reference_takes_no_other_field():
    raw = {"layers": [{"gesture": "sigh", "repeat": "infinite", "rate": 3}, {"cycle": {"kind": "linear"}}]}
    assert problems(raw) == [
        "layers[0].repeat: unknown field (expected one of gesture)",
        "layers[0].rate: unknown field (expected one of gesture)",
    ]


# ----- unknown fields, kinds, domains -----------------------------------------------------------
def test_unknown_pattern_field():
    assert problems({"colour": "blue", **linear()}) == [
        "colour: unknown field (expected one of name, description, balance, layers)"
    ]


def test_unknown_layer_field():
    assert problems(linear(speed=3)) == [f"layers[0].speed: unknown field (expected one of {LAYER_FIELDS})"]
    # fields are case-sensitive
    assert problems(linear(Rate=3)) == [f"layers[0].Rate: unknown field (expected one of {LAYER_FIELDS})"]


@pytest.mark.parametrize(
    ("c", "field", "expected"),
    [
        (
            {"kind": "linear", "domain": "absolute"},
            "domain",
            "kind, ie_ratio, post_inspiratory_pause, post_expiratory_pause",
        ),
        (
            {"kind": "sine", "keyframes": []},
            "keyframes",
            "kind, ie_ratio, post_inspiratory_pause, post_expiratory_pause",
        ),
        (
            {"kind": "keyframe", "keyframes": frames((0, 0), (1, 1)), "ie_ratio": 2},
            "ie_ratio",
            "kind, domain, keyframes, post_inspiratory_pause, post_expiratory_pause",
        ),
        (
            {"kind": "spline", "keyframes": frames((0, 0), (1, 1)), "duration": 2},
            "duration",
            "kind, domain, keyframes, post_inspiratory_pause, post_expiratory_pause",
        ),
        (
            {"kind": "hold", "duration": 1, "post_inspiratory_pause": 1},
            "post_inspiratory_pause",
            "kind, duration",
        ),
    ],
)
def test_unknown_cycle_fields(c, field, expected):
    assert problems({"layers": [{"cycle": c}]}) == [
        f"layers[0].cycle.{field}: unknown field (expected one of {expected})"
    ]


def test_unknown_keyframe_field():
    c = {"kind": "keyframe", "keyframes": [{"time": 0, "volume": 0, "ease": "in"}, {"time": 1, "volume": 1}]}
    assert problems({"layers": [{"cycle": c}]}) == [
        "layers[0].cycle.keyframes[0].ease: unknown field (expected one of time, volume)"
    ]


@pytest.mark.parametrize(
    ("kind", "shown"),
    [
        ("square", '"square"'),
        ("Linear", '"Linear"'),
        (3, "3"),
        (None, "null"),
        (False, "false"),
        (["linear"], '["linear"]'),
        ({}, "an object"),
        ("", '""'),
    ],
)
def test_unknown_kinds(kind, shown):
    assert problems(cycle(kind=kind, rate=2)) == [f"layers[0].cycle.kind: {shown} is not one of {KINDS}"]


def test_unknown_kind_still_checks_the_layer():
    raw = {"layers": [{"cycle": {"kind": "square"}, "rate": 500, "depth": [0.5, 0.1]}]}
    assert problems(raw) == [
        f'layers[0].cycle.kind: "square" is not one of {KINDS}',
        "layers[0].rate: 500 is outside [1, 120] breaths/min",
        "layers[0].depth: [0.5, 0.1] must rise (low < high)",
    ]


@pytest.mark.parametrize(
    ("domain", "shown"), [("seconds", '"seconds"'), (None, "null"), (1, "1"), ("Absolute", '"Absolute"')]
)
def test_unknown_domains(domain, shown):
    c = {"kind": "keyframe", "domain": domain, "keyframes": frames((0, 0), (2, 1))}
    assert problems({"layers": [{"cycle": c}]}) == [
        f"layers[0].cycle.domain: {shown} is not one of relative, absolute"
    ]


def test_with_an_unknown_domain_times_are_checked_against_the_absolute_limit():
    c = {"kind": "keyframe", "domain": "sec", "keyframes": frames((0, 0), (70, 1))}
    assert problems({"layers": [{"cycle": c}]}) == [
        'layers[0].cycle.domain: "sec" is not one of relative, absolute',
        "layers[0].cycle.keyframes[1].time: 70 is outside [0, 60] s",
    ]


# ----- missing fields -----------------------------------------------------------------------
def test_missing_fields():
    assert problems({}) == ["layers: missing (a pattern needs at least one layer)"]
    assert problems({"name": "x"}) == ["layers: missing (a pattern needs at least one layer)"]
    assert problems({"layers": [{}]}) == ["layers[0].cycle: missing"]
    assert problems({"layers": [{"cycle": {}}]}) == [f"layers[0].cycle.kind: missing (one of {KINDS})"]
    assert problems(cycle(kind="hold")) == ["layers[0].cycle.duration: missing (seconds)"]
    assert problems(cycle(kind="keyframe")) == [
        "layers[0].cycle.keyframes: missing (a list of {time, volume})"
    ]
    assert problems(cycle(kind="spline", domain="absolute")) == [
        "layers[0].cycle.keyframes: missing (a list of {time, volume})"
    ]


def test_missing_keyframe_members():
    c = {"kind": "keyframe", "keyframes": [{"time": 0}, {"volume": 0.2}, {}]}
    assert problems({"layers": [{"cycle": c}]}) == [
        "layers[0].cycle.keyframes[0].volume: missing",
        "layers[0].cycle.keyframes[1].time: missing",
        "layers[0].cycle.keyframes[2].time: missing",
        "layers[0].cycle.keyframes[2].volume: missing",
    ]


def test_missing_cycle_still_checks_the_other_fields():
    raw = {"layers": [{"name": 7, "rate": 0, "repeat": 0}, {"cycle": {"kind": "linear"}}]}
    assert problems(raw) == [
        "layers[0].name: 7 is not a string",
        "layers[0].cycle: missing",
        "layers[0].rate: 0 is outside [1, 120] breaths/min",
        "layers[0].repeat: 0 is outside [1, 1000000]",
    ]


# ----- wrong types ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("raw", "shown"),
    [
        ([1, 2], "[1, 2]"),
        ("linear", '"linear"'),
        (None, "null"),
        (3, "3"),
        (True, "true"),
        ([{"layers": []}], "a list of 1"),
    ],
)
def test_a_pattern_must_be_an_object(raw, shown):
    assert problems(raw) == [f"pattern: {shown} is not an object"]


@pytest.mark.parametrize(
    ("layers", "shown"),
    [
        ([], "[]"),
        ({}, "an object"),
        (None, "null"),
        ("neutral", '"neutral"'),
        (1, "1"),
        ({"cycle": {"kind": "linear"}}, "an object"),
    ],
)
def test_layers_must_be_a_non_empty_list(layers, shown):
    assert problems({"layers": layers}) == [f"layers: {shown} is not a non-empty list of layers"]


@pytest.mark.parametrize(
    ("layer", "shown"),
    [
        ("linear", '"linear"'),
        (None, "null"),
        (15, "15"),
        ([{"cycle": {"kind": "linear"}}], "a list of 1"),
        (False, "false"),
    ],
)
def test_a_layer_must_be_an_object(layer, shown):
    assert problems({"layers": [layer, {"cycle": {"kind": "linear"}}]}) == [
        f"layers[0]: {shown} is not an object"
    ]
    assert problems({"layers": [layer]}) == [f"layers[0]: {shown} is not an object"]
    assert layer_problems(layer) == [f"layer: {shown} is not an object"]


@pytest.mark.parametrize(
    ("c", "shown"), [("linear", '"linear"'), (None, "null"), (["linear"], '["linear"]'), (0, "0")]
)
def test_a_cycle_must_be_an_object(c, shown):
    assert problems({"layers": [{"cycle": c}]}) == [f"layers[0].cycle: {shown} is not an object"]


NOT_NUMBERS = [
    ("15", '"15"'),
    (True, "true"),
    (False, "false"),
    (None, "null"),
    ([15], "[15]"),
    ({"bpm": 15}, "an object"),
    ("", '""'),
    ([], "[]"),
]


@pytest.mark.parametrize(("value", "shown"), NOT_NUMBERS)
def test_numbers_of_the_wrong_type(value, shown):
    assert problems(linear(rate=value)) == [f"layers[0].rate: {shown} is not a number"]
    assert problems(linear(irregularity=value)) == [f"layers[0].irregularity: {shown} is not a number"]
    assert problems(linear(balance=value)) == [f"layers[0].balance: {shown} is not a number"]
    assert problems({"balance": value, **linear()}) == [f"balance: {shown} is not a number"]
    assert problems(cycle(kind="linear", ie_ratio=value)) == [
        f"layers[0].cycle.ie_ratio: {shown} is not a number"
    ]
    assert problems(cycle(kind="sine", post_expiratory_pause=value)) == [
        f"layers[0].cycle.post_expiratory_pause: {shown} is not a number"
    ]
    assert problems(cycle(kind="hold", duration=value)) == [
        f"layers[0].cycle.duration: {shown} is not a number"
    ]
    c = {"kind": "keyframe", "keyframes": [{"time": 0, "volume": value}, {"time": 1, "volume": 0.2}]}
    assert problems({"layers": [{"cycle": c}]}) == [
        f"layers[0].cycle.keyframes[0].volume: {shown} is not a number"
    ]
    c = {"kind": "keyframe", "keyframes": [{"time": 0, "volume": 0.1}, {"time": value, "volume": 0.2}]}
    assert problems({"layers": [{"cycle": c}]}) == [
        f"layers[0].cycle.keyframes[1].time: {shown} is not a number"
    ]


@pytest.mark.parametrize(
    ("value", "shown"), [(3, "3"), (None, "null"), (True, "true"), (["a"], '["a"]'), ({}, "an object")]
)
def test_names_and_descriptions_must_be_strings(value, shown):
    assert problems({"name": value, "description": value, **linear()}) == [
        f"name: {shown} is not a string",
        f"description: {shown} is not a string",
    ]
    assert problems(linear(name=value)) == [f"layers[0].name: {shown} is not a string"]


@pytest.mark.parametrize(
    ("keyframes", "shown"),
    [
        ({"time": 0, "volume": 0}, "an object"),
        ([], "[]"),
        (None, "null"),
        ("0,1", '"0,1"'),
        ([{"time": 0, "volume": 0}], "a list of 1"),
    ],
)
def test_keyframes_must_be_a_list_of_two_or_more(keyframes, shown):
    assert problems(cycle(kind="spline", keyframes=keyframes)) == [
        f"layers[0].cycle.keyframes: {shown} is not a list of at least 2 keyframes"
    ]


def test_keyframes_must_be_objects():
    c = {
        "kind": "keyframe",
        "keyframes": [[0, 0.1], {"time": 0.5, "volume": 0.3}, 1, {"time": 1, "volume": 0}],
    }
    assert problems({"layers": [{"cycle": c}]}) == [
        "layers[0].cycle.keyframes[0]: [0, 0.1] is not a {time, volume} object",
        "layers[0].cycle.keyframes[2]: 1 is not a {time, volume} object",
    ]


# ----- NaN and infinities --------------------------------------------------------------------
@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e400", "-1e400"])
def test_non_finite_numbers(literal):
    shown = {
        "NaN": "NaN",
        "Infinity": "Infinity",
        "-Infinity": "-Infinity",
        "1e400": "Infinity",
        "-1e400": "-Infinity",
    }[literal]
    raw = parse(
        f'{{"balance": {literal}, "layers": [{{"cycle": {{"kind": "linear", "ie_ratio": {literal},'
        f' "post_inspiratory_pause": {literal}}}, "rate": {literal}, "depth": [{literal}, 0.3],'
        f' "repeat": {literal}, "balance": {literal}, "irregularity": {literal}}}]}}'
    )
    assert problems(raw) == [
        f"balance: {shown} is not a finite number",
        f"layers[0].cycle.ie_ratio: {shown} is not a finite number",
        f"layers[0].cycle.post_inspiratory_pause: {shown} is not a finite number",
        f"layers[0].rate: {shown} is not a finite number",
        f"layers[0].depth[0]: {shown} is not a finite number",
        f'layers[0].repeat: {shown} is not a whole number or "infinite"',
        f"layers[0].balance: {shown} is not a finite number",
        f"layers[0].irregularity: {shown} is not a finite number",
    ]


def test_non_finite_keyframes_and_holds():
    raw = parse(
        '{"layers": [{"cycle": {"kind": "hold", "duration": Infinity}, "repeat": 1},'
        ' {"cycle": {"kind": "keyframe", "keyframes": [{"time": NaN, "volume": NaN},'
        ' {"time": 0.5, "volume": -Infinity}, {"time": Infinity, "volume": 0.2}]}}]}'
    )
    assert problems(raw) == [
        "layers[0].cycle.duration: Infinity is not a finite number",
        "layers[1].cycle.keyframes[0].time: NaN is not a finite number",
        "layers[1].cycle.keyframes[0].volume: NaN is not a finite number",
        "layers[1].cycle.keyframes[1].volume: -Infinity is not a finite number",
        "layers[1].cycle.keyframes[2].time: Infinity is not a finite number",
    ]


def test_integers_too_large_for_a_double_are_infinite():
    # JSON.parse reads them as Infinity; Python's json keeps exact integers
    huge = "1" + "0" * 400
    raw = parse(
        f'{{"layers": [{{"cycle": {{"kind": "hold", "duration": {huge}}}, "repeat": {huge}}},'
        f' {{"cycle": {{"kind": "linear"}}, "rate": -{huge}}}]}}'
    )
    assert problems(raw) == [
        "layers[0].cycle.duration: Infinity is not a finite number",
        'layers[0].repeat: Infinity is not a whole number or "infinite"',
        "layers[1].rate: -Infinity is not a finite number",
    ]


def test_large_exact_integers_are_shown_as_doubles():
    assert problems(linear(rate=2**53 + 1)) == [
        "layers[0].rate: 9007199254740992 is outside [1, 120] breaths/min"
    ]
    assert problems(linear(rate=10**21)) == ["layers[0].rate: 1e+21 is outside [1, 120] breaths/min"]
    raw = {"layers": [{"cycle": {"kind": "linear"}, "repeat": 10**30}, {"cycle": {"kind": "linear"}}]}
    assert problems(raw) == ["layers[0].repeat: 1e+30 is outside [1, 1000000]"]


# ----- value formatting in messages -------------------------------------------------------------
@pytest.mark.parametrize(
    ("rate", "shown"),
    [
        (200.0, "200"),
        (0.1 + 0.2, "0.30000000000000004"),
        (1e-7, "1e-7"),
        (0.000001, "0.000001"),
        (120.00000000000001, "120.00000000000001"),
        (-0.0, "0"),
        (1e21, "1e+21"),
        (123456789.125, "123456789.125"),
        (5e-324, "5e-324"),
        (1.7976931348623157e308, "1.7976931348623157e+308"),
        (150, "150"),
    ],
)
def test_numbers_are_shown_as_ecmascript_does(rate, shown):
    assert problems(linear(rate=rate)) == [f"layers[0].rate: {shown} is outside [1, 120] breaths/min"]


def test_strings_are_shown_as_json():
    assert problems(cycle(kind='Li"né\\ar')) == [
        f'layers[0].cycle.kind: "Li\\"né\\\\ar" is not one of {KINDS}'
    ]
    assert problems(cycle(kind="tab\there")) == [f'layers[0].cycle.kind: "tab\\there" is not one of {KINDS}']


def test_show_lists_and_objects():
    assert show([0.05, 0.25]) == "[0.05, 0.25]"
    assert show([1, "a", None, True]) == '[1, "a", null, true]'
    assert show([1, 2, 3, 4, 5, 6]) == "[1, 2, 3, 4, 5, 6]"
    assert show([1, 2, 3, 4, 5, 6, 7]) == "a list of 7"
    assert show([[1]]) == "a list of 1"
    assert show([{}]) == "a list of 1"
    assert show({}) == "an object"


# ----- several problems, in document order --------------------------------------------------
def test_every_problem_is_reported_in_document_order():
    raw = {
        "name": 1,
        "balance": 2,
        "extra": True,
        "layers": [
            {
                "cycle": {
                    "kind": "keyframe",
                    "keyframes": [
                        {"time": 0.2, "volume": 0.1},
                        {"time": 0.1, "volume": 1.2},
                        {"time": 0.9, "volume": 0.1},
                    ],
                    "post_expiratory_pause": 40,
                },
                "rate": 0,
                "repeat": "infinite",
                "balance": 3,
                "irregularity": 1,
            },
            {"gesture": "nope"},
            "oops",
            {"cycle": {"kind": "linear", "ie_ratio": 20}, "depth": [0.4, 0.2], "repeat": 5},
        ],
    }
    assert problems(raw) == [
        "extra: unknown field (expected one of name, description, balance, layers)",
        "name: 1 is not a string",
        "balance: 2 is outside [0, 1]",
        "layers[0].cycle.keyframes[0].time: 0.2 must be 0 (a cycle starts at the onset of inspiration)",
        "layers[0].cycle.keyframes[1].time: 0.1 is before 0.2",
        "layers[0].cycle.keyframes[1].volume: 1.2 is outside [0, 1]",
        "layers[0].cycle.keyframes[2].time: 0.9 must be 1 (the end of a relative cycle)",
        "layers[0].cycle.post_expiratory_pause: 40 is outside [0, 30] s",
        "layers[0].rate: 0 is outside [1, 120] breaths/min",
        'layers[0].repeat: "infinite" hides the layers after it (layers[1] would never play)',
        "layers[0].balance: 3 is outside [0, 1]",
        "layers[0].irregularity: 1 is outside [0, 0.5]",
        f'layers[1].gesture: "nope" is not a gesture (one of {GESTURE_LIST})',
        'layers[2]: "oops" is not an object',
        "layers[3].cycle.ie_ratio: 20 is outside [0.1, 10]",
        "layers[3].depth: [0.4, 0.2] must rise (low < high)",
        'layers[3].repeat: 5 ends the pattern: the last layer must repeat "infinite"',
    ]


def test_layer_fields_are_checked_in_their_documented_order():
    # the order of the keys in the document does not matter: fields are checked in the order of
    # the "expected one of" list (name, cycle, rate, depth, repeat, balance, irregularity)
    raw = {
        "irregularity": 9,
        "balance": 9,
        "repeat": 0,
        "depth": 9,
        "rate": 0,
        "cycle": {"kind": "x"},
        "name": 9,
        "zzz": 1,
    }
    assert layer_problems(raw) == [
        f"layer.zzz: unknown field (expected one of {LAYER_FIELDS})",
        "layer.name: 9 is not a string",
        f'layer.cycle.kind: "x" is not one of {KINDS}',
        "layer.rate: 0 is outside [1, 120] breaths/min",
        "layer.depth: 9 is not a [low, high] pair",
        "layer.repeat: 0 is outside [1, 1000000]",
        "layer.balance: 9 is outside [0, 1]",
        "layer.irregularity: 9 is outside [0, 0.5]",
    ]


def test_cycle_fields_are_checked_in_their_documented_order():
    c = {"post_expiratory_pause": -1, "post_inspiratory_pause": -1, "ie_ratio": 0, "kind": "sine"}
    assert problems({"layers": [{"cycle": c}]}) == [
        "layers[0].cycle.ie_ratio: 0 is outside [0.1, 10]",
        "layers[0].cycle.post_inspiratory_pause: -1 is outside [0, 30] s",
        "layers[0].cycle.post_expiratory_pause: -1 is outside [0, 30] s",
    ]
    c = {"post_inspiratory_pause": 99, "keyframes": frames((0, 0), (1, 2)), "domain": "x", "kind": "spline"}
    assert problems({"layers": [{"cycle": c}]}) == [
        'layers[0].cycle.domain: "x" is not one of relative, absolute',
        "layers[0].cycle.keyframes[1].volume: 2 is outside [0, 1]",
        "layers[0].cycle.post_inspiratory_pause: 99 is outside [0, 30] s",
    ]


# ----- paths: load_layer and the library prefixes -----------------------------------------------
def test_load_layer_paths():
    assert layer_problems({"cycle": {"kind": "linear"}, "rate": 500}) == [
        "layer.rate: 500 is outside [1, 120] breaths/min"
    ]
    assert layer_problems({"cycle": {"kind": "hold"}}, path="push") == [
        "push.cycle.duration: missing (seconds)"
    ]
    assert layer_problems({"gesture": "hiccup"}) == [
        f'layer.gesture: "hiccup" is not a gesture (one of {GESTURE_LIST})'
    ]
    assert load_layer({"gesture": "yawn"}, GESTURES) == GESTURES["yawn"]


def test_prefixed_pattern_paths():
    where = "states.pain.pattern"
    assert problems(3, path=where) == [f"{where}: 3 is not an object"]
    assert problems({}, path=where) == [f"{where}.layers: missing (a pattern needs at least one layer)"]
    assert problems({"layers": []}, path=where) == [f"{where}.layers: [] is not a non-empty list of layers"]
    raw = {
        "balance": 7,
        "foo": 1,
        "layers": [
            {"cycle": {"kind": "keyframe", "keyframes": frames((0, 0), (0.5, 0.3), (0.3, 0.2), (1, 0))}},
            {"gesture": "sigh"},
        ],
    }
    assert problems(raw, path=where) == [
        f"{where}.foo: unknown field (expected one of name, description, balance, layers)",
        f"{where}.balance: 7 is outside [0, 1]",
        f"{where}.layers[0].cycle.keyframes[2].time: 0.3 is before 0.5",
        f"{where}.layers[1]: a gesture cannot be the last layer (it ends; the last layer repeats forever)",
    ]


@pytest.fixture
def broken_library(tmp_path, monkeypatch):
    """A copy of spec/ whose affects.json the test may break; the library reloads from it."""
    source = library_module.spec_dir()
    for name in ("affects.json", "study.json"):
        shutil.copy(source / name, tmp_path / name)
    monkeypatch.setattr(library_module, "spec_dir", lambda: tmp_path)
    library_module._library.cache_clear()
    yield tmp_path
    library_module._library.cache_clear()


def edit_affects(folder, change) -> None:
    path = folder / "affects.json"
    doc = json.loads(path.read_text(encoding="utf-8"))
    change(doc)
    path.write_text(json.dumps(doc), encoding="utf-8")


def test_library_problems_carry_where_they_live(broken_library):
    def change(doc):
        doc["gestures"]["sigh"]["layers"][0]["cycle"]["keyframes"][1]["volume"] = 1.38
        doc["gestures"]["yawn"]["layers"][0]["repeat"] = "infinite"
        doc["states"]["pain"]["pattern"]["layers"][0]["rate"] = 400
        doc["states"]["disgust"]["event"]["layers"][1]["cycle"]["keyframes"][1]["time"] = 90
        doc["states"]["joy"]["pattern"]["layers"][0]["gesture"] = "giggle"

    edit_affects(broken_library, change)
    with pytest.raises(PatternError) as info:
        respira.affects()
    assert info.value.problems == [
        "gestures.sigh.layers[0].cycle.keyframes[1].volume: 1.38 is outside [0, 1]",
        'gestures.yawn: a gesture must end (no layer may repeat "infinite")',
        "states.pain.pattern.layers[0].rate: 400 is outside [1, 120] breaths/min",
        "states.disgust.event.layers[1].cycle.keyframes[1].time: 90 is outside [0, 60] s",
        f'states.joy.pattern.layers[0].gesture: "giggle" is not a gesture (one of {GESTURE_LIST})',
    ]


def test_library_neutral_path(broken_library):
    edit_affects(broken_library, lambda doc: doc["neutral"]["layers"][0].update(depth=[0.25, 0.05]))
    with pytest.raises(PatternError) as info:
        respira.neutral()
    assert info.value.problems == ["neutral.layers[0].depth: [0.25, 0.05] must rise (low < high)"]


def test_the_shipped_library_loads():
    library_module._library.cache_clear()
    table = respira.affects()
    assert list(table) == list(library_module.STATES)
    assert table["pain"].pattern.layers[0].cycle.post_inspiratory_pause == 1.0
    assert sorted(respira.gestures()) == GESTURE_LIST.split(", ")


# ----- js_number against node's String(x) -------------------------------------------------------
def _curated() -> list[float]:
    values = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.1,
        0.5,
        0.05,
        0.25,
        0.3,
        1 / 3,
        2 / 3,
        0.1 + 0.2,
        100.0,
        123.456,
        1e-6,
        1e-7,
        1.5e-7,
        9.99e-7,
        0.000001234,
        1e20,
        1e21,
        1.5e21,
        123456789012345680000.0,
        999999999999999900000.0,
        2.0**53,
        2.0**53 + 2,
        2.0**63,
        2.0**-1074,
        2.0**-1022,
        1.7976931348623157e308,
        5e-324,
        4.35,
        0.7,
        60.0,
        120.0,
        120.00000000000001,
        1e-300,
        1e300,
        -123e-20,
        12345.6789e10,
        0.000123,
        1.0000000000000002,
        0.9999999999999999,
        1e16,
        1e15 + 0.3,
    ]
    values += [10.0**k for k in range(-325, 309)]
    values += [1.2345678901234567 * 10.0**k for k in range(-30, 30)]
    rng = random.Random(20100101)
    while len(values) < 3000:
        (x,) = struct.unpack("<d", rng.getrandbits(64).to_bytes(8, "little"))
        if math.isfinite(x):
            values.append(x)
    values += [round(rng.uniform(-200, 200), rng.randrange(0, 8)) for _ in range(500)]
    values += [math.inf, -math.inf, math.nan]
    return values


def _node_strings(sources: list[str]) -> list[str]:
    script = (
        "const xs = JSON.parse(require('fs').readFileSync(0, 'utf8'));"
        "process.stdout.write(JSON.stringify(xs.map((s) => String(Number(s)))));"
    )
    done = subprocess.run(
        ["node", "-e", script],
        input=json.dumps(sources),
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    return json.loads(done.stdout)


def _source(x: float) -> str:
    """``x`` as text that ``Number()`` reads back to the same double."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    return repr(x)


def test_js_number_matches_ecmascript_string():
    values = _curated()
    expected = _node_strings([_source(x) for x in values])
    mismatches = [
        (x, js_number(x), want) for x, want in zip(values, expected, strict=True) if js_number(x) != want
    ]
    assert mismatches == []


def test_js_number_of_python_integers_matches_ecmascript():
    ints = [
        0,
        1,
        -1,
        15,
        1000000,
        2**53,
        2**53 + 1,
        2**64,
        -(2**70) + 3,
        10**21,
        10**21 - 1,
        10**22,
        12345678901234567890,
        10**308,
        10**309,
        -(10**400),
    ]
    expected = _node_strings([str(i) for i in ints])
    assert [js_number(i) for i in ints] == expected
    assert expected[-2:] == ["Infinity", "-Infinity"]


def test_js_number_of_bools():
    assert js_number(True) == "true"
    assert js_number(False) == "false"
