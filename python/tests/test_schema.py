"""The JSON Schemas of spec/schema/ against the shipped documents and the pattern validator.

The schema expresses what JSON Schema can; the validator enforces the rest (spec/MODEL.md §7).
So every pattern the validator accepts must satisfy the schema, and every pattern the schema
rejects must be rejected by the validator.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, find, given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator
from referencing import Registry, Resource

import respira
from respira import PatternError, load_layer, load_pattern
from respira import validate as rules
from respira.avatar import face
from respira.avatar.errors import AvatarError
from respira.library import STATES, spec_dir
from respira.validate import check_pattern

SPEC = spec_dir()
SCHEMAS = SPEC / "schema"
GESTURES = respira.gestures()


def read(path: Path):
    return json.loads(path.read_text(encoding="utf-8"))


def schema_files() -> list[Path]:
    return sorted(SCHEMAS.glob("*.schema.json"))


# Each schema is registered at its file URI, so relative references resolve as an editor resolves them.
REGISTRY = Registry().with_resources(
    [(path.as_uri(), Resource.from_contents(read(path))) for path in schema_files()]
)


def validator(name: str, pointer: str = "") -> Draft202012Validator:
    uri = (SCHEMAS / name).as_uri() + (f"#{pointer}" if pointer else "")
    return Draft202012Validator({"$ref": uri}, registry=REGISTRY)


PATTERN = validator("pattern.schema.json")
LAYER_ENTRY = validator("pattern.schema.json", "/$defs/layerEntry")
AFFECTS = validator("affects.schema.json")
STUDY = validator("study.schema.json")
FACES = validator("faces.schema.json")
PATTERN_SCHEMA = read(SCHEMAS / "pattern.schema.json")


def schema_errors(v: Draft202012Validator, doc) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in v.iter_errors(doc)]


def model_problems(raw) -> list[str]:
    try:
        load_pattern(raw, GESTURES)
    except PatternError as error:
        return error.problems
    return []


# ----- the schemas themselves ---------------------------------------------------------------------
SCHEMA_NAMES = [
    "pattern.schema.json",
    "affects.schema.json",
    "study.schema.json",
    "faces.schema.json",
    "presets.schema.json",
    "evidence.schema.json",
    "bones.schema.json",
]


def test_every_schema_is_tested():
    # command.schema.json (respira serve): against the server in tests/serve/test_command_schema.py
    assert [p.name for p in schema_files()] == sorted(
        [*SCHEMA_NAMES, "vectors.schema.json", "command.schema.json"]
    )


@pytest.mark.parametrize("name", SCHEMA_NAMES)
def test_schemas_are_valid_draft_2020_12(name):
    schema = read(SCHEMAS / name)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(schema)
    assert schema.get("description")


def _property_schemas(node, where="#"):
    """Every schema that documents an object member (under ``properties``), with where it is."""
    if isinstance(node, dict):
        for key, sub in node.get("properties", {}).items():
            if isinstance(sub, dict):
                yield f"{where}/properties/{key}", sub
        for key, sub in node.items():
            yield from _property_schemas(sub, f"{where}/{key}")
    elif isinstance(node, list):
        for i, sub in enumerate(node):
            yield from _property_schemas(sub, f"{where}/{i}")


def _resolve_local(schema: dict, root: dict) -> dict:
    ref = schema.get("$ref", "")
    if ref.startswith("#/$defs/"):
        return root["$defs"][ref.removeprefix("#/$defs/")]
    return schema


@pytest.mark.parametrize("name", SCHEMA_NAMES)
def test_every_documented_field_has_a_description(name):
    root = read(SCHEMAS / name)
    undocumented = []
    for where, sub in _property_schemas(root):
        # the kind-specific cycle variants repeat `kind`, documented once on the cycle
        if "$defs/" in where and where.endswith("/properties/kind") and "/$defs/cycle/" not in where:
            continue
        # if/then/else branches only narrow fields documented elsewhere
        if any(
            part in where for part in ("/if/", "/then/", "/else/", "/contains/", "/prefixItems/", "/not/")
        ):
            continue
        external = not sub.get("$ref", "#").startswith("#")  # documented in its own file
        if not (external or sub.get("description") or _resolve_local(sub, root).get("description")):
            undocumented.append(where)
    assert undocumented == []


def test_schema_ranges_are_the_validators():
    d = PATTERN_SCHEMA["$defs"]
    layer = d["layer"]["properties"]
    assert (layer["rate"]["minimum"], layer["rate"]["maximum"]) == rules.RATE_RANGE
    assert layer["irregularity"]["maximum"] == rules.IRREGULARITY_MAX
    assert d["repeat"]["anyOf"][0]["maximum"] == rules.REPEAT_MAX
    ie = d["periodicCycle"]["properties"]["ie_ratio"]
    assert (ie["minimum"], ie["maximum"]) == rules.IE_RANGE
    for pause in ("postInspiratoryPause", "postExpiratoryPause"):
        assert (d[pause]["minimum"], d[pause]["maximum"]) == (0, rules.PAUSE_MAX)
    hold = d["holdCycle"]["properties"]["duration"]
    assert (hold["minimum"], hold["maximum"]) == (rules.LENGTH_MIN, rules.LENGTH_MAX)
    assert d["keyframe"]["properties"]["time"]["maximum"] == rules.LENGTH_MAX
    assert d["cycle"]["properties"]["kind"]["enum"] == list(respira.cycle.KINDS)
    assert d["keyframeCycle"]["properties"]["domain"]["enum"] == list(respira.cycle.DOMAINS)
    assert sorted(PATTERN_SCHEMA["properties"]) == sorted(rules.PATTERN_FIELDS)
    assert sorted(layer) == sorted(rules.LAYER_FIELDS)
    for kind, variant in (("linear", "periodicCycle"), ("keyframe", "keyframeCycle"), ("hold", "holdCycle")):
        assert sorted(d[variant]["properties"]) == sorted(rules.CYCLE_FIELDS[kind])


def test_schema_defaults_are_the_loaders():
    d = PATTERN_SCHEMA["$defs"]
    layer = load_layer({"cycle": {"kind": "linear"}})[0]
    assert layer.rate == d["layer"]["properties"]["rate"]["default"]
    assert layer.irregularity == d["layer"]["properties"]["irregularity"]["default"]
    assert layer.repeat == 1
    assert layer.depth == (0.05, 0.25)
    assert layer.cycle.post_inspiratory_pause == d["postInspiratoryPause"]["default"]
    assert layer.cycle.post_expiratory_pause == d["postExpiratoryPause"]["default"]
    ie = d["periodicCycle"]["properties"]["ie_ratio"]["default"]
    assert layer.cycle.taus[1] == ie / (1 + ie)
    frames = [{"time": 0, "volume": 0.1}, {"time": 1, "volume": 0.3}]
    kf = load_layer({"cycle": {"kind": "keyframe", "keyframes": frames}})[0]
    assert kf.cycle.domain == d["keyframeCycle"]["properties"]["domain"]["default"]
    assert kf.depth == (0.1, 0.3)


# ----- the shipped documents ----------------------------------------------------------------------
def test_affects_json_satisfies_its_schema():
    assert schema_errors(AFFECTS, read(SPEC / "affects.json")) == []


def test_study_json_satisfies_its_schema():
    assert schema_errors(STUDY, read(SPEC / "study.json")) == []


def test_faces_json_satisfies_its_schema():
    assert schema_errors(FACES, read(SPEC / "faces.json")) == []


def test_bones_json_satisfies_its_schema():
    assert schema_errors(validator("bones.schema.json"), read(SPEC / "bones.json")) == []
    broken = copy.deepcopy(read(SPEC / "bones.json"))
    broken["central"]["neck"].append("Neck_01")  # bases are lower case alphanumerics
    assert schema_errors(validator("bones.schema.json"), broken)


def test_the_faces_schema_names_the_loaders_units_and_study_faces():
    schema = read(SCHEMAS / "faces.schema.json")
    assert tuple(schema["$defs"]["preset"]["propertyNames"]["enum"]) == face.ARKIT_UNITS
    assert tuple(schema["properties"]["presets"]["required"]) == face.STUDY_PRESETS


BAD_FACES = [
    ("not an object", lambda d: d.__setitem__("presets", [])),
    ("no presets", lambda d: d.__setitem__("presets", {})),
    ("a study face missing", lambda d: d["presets"].pop("startle")),
    ("an unknown unit", lambda d: d["presets"]["joy"].__setitem__("smileBig", 0.5)),
    ("a weight above 1", lambda d: d["presets"]["anger"].__setitem__("browDownLeft", 1.5)),
    ("a negative weight", lambda d: d["presets"]["anger"].__setitem__("browDownLeft", -0.1)),
    ("a weight as text", lambda d: d["presets"]["fear"].__setitem__("eyeWideLeft", "high")),
    ("a weight as a boolean", lambda d: d["presets"]["fear"].__setitem__("eyeWideLeft", True)),
    ("a preset that is a list", lambda d: d["presets"].__setitem__("smirk", ["mouthLeft"])),
    ("another version", lambda d: d.__setitem__("version", 2)),
    ("no version", lambda d: d.pop("version")),
    ("an unknown top-level field", lambda d: d.__setitem__("units", 52)),
    ("a description that is not text", lambda d: d.__setitem__("description", 7)),
]


@pytest.mark.parametrize("change", [c for _, c in BAD_FACES], ids=[n for n, _ in BAD_FACES])
def test_broken_faces_are_rejected_by_the_schema_and_the_loader(change):
    doc = copy.deepcopy(read(SPEC / "faces.json"))
    change(doc)
    assert schema_errors(FACES, doc) != []
    with pytest.raises(AvatarError):
        face.validate_presets(doc)


def test_an_extra_preset_is_accepted_by_both():
    doc = copy.deepcopy(read(SPEC / "faces.json"))
    doc["presets"]["smirk"] = {"mouthLeft": 0.4, "mouthSmileLeft": 0.3}
    assert schema_errors(FACES, doc) == []
    assert face.validate_presets(doc)["smirk"] == {"mouthLeft": 0.4, "mouthSmileLeft": 0.3}


@pytest.mark.parametrize("doc", ["affects.json", "study.json", "faces.json", "presets/respira2026.json"])
def test_documents_name_their_schema(doc):
    target = (SPEC / doc).parent / read(SPEC / doc)["$schema"]
    assert target.resolve().is_file()
    assert target.resolve().parent == SCHEMAS.resolve()


def preset_patterns() -> list[tuple[str, dict]]:
    doc = read(SPEC / "affects.json")
    found = [("neutral", doc["neutral"])]
    for name in STATES:
        state = doc["states"][name]
        found.append((f"states.{name}.pattern", state["pattern"]))
        if "event" in state:
            found.append((f"states.{name}.event", state["event"]))
    return found


PRESETS = preset_patterns()


def test_every_state_is_covered():
    assert len(PRESETS) == 1 + 14 + 3


@pytest.mark.parametrize(("where", "raw"), PRESETS, ids=[w for w, _ in PRESETS])
def test_every_preset_pattern_satisfies_the_pattern_schema(where, raw):
    assert schema_errors(PATTERN, raw) == []
    assert model_problems(raw) == []


@pytest.mark.parametrize("name", sorted(read(SPEC / "affects.json")["gestures"]))
def test_every_gesture_layer_satisfies_the_layer_schema(name):
    for raw in read(SPEC / "affects.json")["gestures"][name]["layers"]:
        assert schema_errors(LAYER_ENTRY, raw) == []
        load_layer(raw, GESTURES)


def test_schema_examples_are_valid():
    affects_schema = read(SCHEMAS / "affects.schema.json")
    for example in affects_schema["properties"]["gestures"]["examples"]:
        doc = copy.deepcopy(read(SPEC / "affects.json"))
        doc["gestures"] = example
        assert schema_errors(AFFECTS, doc) == []
    for example in PATTERN_SCHEMA["$defs"]["depth"]["examples"]:
        assert schema_errors(PATTERN, {"layers": [{"cycle": {"kind": "linear"}, "depth": example}]}) == []


# ----- broken documents the schemas reject -------------------------------------------------------
def _affects(change):
    doc = copy.deepcopy(read(SPEC / "affects.json"))
    change(doc)
    return doc


def _study(change):
    doc = copy.deepcopy(read(SPEC / "study.json"))
    change(doc)
    return doc


BAD_AFFECTS = [
    ("a state missing", lambda d: d["states"].pop("joy")),
    ("an unknown state", lambda d: d["states"].__setitem__("awe", d["states"]["joy"])),
    ("a state without paper", lambda d: d["states"]["pain"].pop("paper")),
    ("a state with an unknown field", lambda d: d["states"]["pain"].__setitem__("face", "pain")),
    (
        "a bad event pattern",
        lambda d: d["states"]["disgust"]["event"]["layers"][0]["cycle"].__setitem__("duration", 0),
    ),
    ("a bad neutral", lambda d: d["neutral"]["layers"][0].__setitem__("rate", 0)),
    ("no neutral", lambda d: d.pop("neutral")),
    (
        "an infinite gesture layer",
        lambda d: d["gestures"]["sigh"]["layers"][0].__setitem__("repeat", "infinite"),
    ),
    ("a gesture without layers", lambda d: d["gestures"]["sigh"].__setitem__("layers", [])),
    ("a gesture with a bad layer", lambda d: d["gestures"]["laugh"]["layers"][0].__setitem__("balance", 2)),
    ("a gesture with an unknown field", lambda d: d["gestures"]["yawn"].__setitem__("repeat", 2)),
    ("an unknown top-level field", lambda d: d.__setitem__("extra", 1)),
    ("another version", lambda d: d.__setitem__("version", 2)),
]


@pytest.mark.parametrize("change", [c for _, c in BAD_AFFECTS], ids=[n for n, _ in BAD_AFFECTS])
def test_broken_affects_are_rejected(change):
    assert schema_errors(AFFECTS, _affects(change)) != []


BAD_STUDY = [
    ("a state missing", lambda d: d["states"].pop("pain")),
    ("an unknown state", lambda d: d["states"].__setitem__("awe", d["states"]["pain"])),
    ("an event face without an event time", lambda d: d["states"]["disgust"].pop("event_time")),
    ("a zero duration", lambda d: d["states"]["joy"].__setitem__("duration", 0)),
    ("a negative event time", lambda d: d["states"]["startle"].__setitem__("event_time", -1)),
    ("a face weight above 1", lambda d: d["states"]["fear"]["face"].__setitem__("weight", 1.5)),
    ("an unknown timing", lambda d: d["states"]["fear"]["face"].__setitem__("timing", "later")),
    ("a face without a preset", lambda d: d["states"]["fear"]["face"].pop("preset")),
    ("a face with an unknown field", lambda d: d["states"]["fear"]["face"].__setitem__("colour", "red")),
    ("a stimulus with an unknown field", lambda d: d["states"]["fear"].__setitem__("length", 6)),
    ("a duration as text", lambda d: d["states"]["fear"].__setitem__("duration", "6 s")),
    ("another control", lambda d: d.__setitem__("control", "panic")),
]


@pytest.mark.parametrize("change", [c for _, c in BAD_STUDY], ids=[n for n, _ in BAD_STUDY])
def test_broken_studies_are_rejected(change):
    assert schema_errors(STUDY, _study(change)) != []


# ----- patterns: the schema and the validator agree -----------------------------------------------
def lin(**fields):
    return {"cycle": {"kind": "linear"}, **fields}


def one(**fields):
    return {"layers": [lin(**fields)]}


def kf(*times, kind="keyframe", **cycle):
    return {
        "kind": kind,
        "keyframes": [{"time": t, "volume": 0.1 + 0.2 * (i % 2)} for i, t in enumerate(times)],
        **cycle,
    }


BASE = lin()
HOLD = {"kind": "hold", "duration": 1}

# (id, pattern, the path of the validator's first problem)
INVALID = [
    ("no layers", {}, "layers"),
    ("empty layers", {"layers": []}, "layers"),
    ("layers not a list", {"layers": BASE}, "layers"),
    ("not an object", [BASE], "pattern"),
    ("unknown pattern field", {"layers": [BASE], "speed": 1}, "speed"),
    ("pattern name not a string", {"layers": [BASE], "name": 3}, "name"),
    ("pattern balance above 1", {"layers": [BASE], "balance": 1.5}, "balance"),
    ("layer not an object", {"layers": ["linear"]}, "layers[0]"),
    ("unknown layer field", one(speed=2), "layers[0].speed"),
    ("layer name not a string", one(name=False), "layers[0].name"),
    ("missing cycle", {"layers": [{"rate": 10}]}, "layers[0].cycle"),
    ("cycle not an object", {"layers": [{"cycle": "linear"}]}, "layers[0].cycle"),
    ("missing kind", {"layers": [{"cycle": {}}]}, "layers[0].cycle.kind"),
    ("unknown kind", {"layers": [{"cycle": {"kind": "square"}}]}, "layers[0].cycle.kind"),
    ("rate below 1", one(rate=0.5), "layers[0].rate"),
    ("rate above 120", one(rate=121), "layers[0].rate"),
    ("rate as text", one(rate="15"), "layers[0].rate"),
    ("rate as bool", one(rate=True), "layers[0].rate"),
    ("rate null", one(rate=None), "layers[0].rate"),
    ("depth of three", one(depth=[0.1, 0.2, 0.3]), "layers[0].depth"),
    ("depth of one", one(depth=[0.1]), "layers[0].depth"),
    ("depth above 1", one(depth=[0.1, 1.1]), "layers[0].depth[1]"),
    ("depth below 0", one(depth=[-0.1, 0.1]), "layers[0].depth[0]"),
    ("depth as text", one(depth="0.1 0.2"), "layers[0].depth"),
    ("repeat 0", {"layers": [lin(repeat=0), BASE]}, "layers[0].repeat"),
    ("repeat fraction", {"layers": [lin(repeat=2.5), BASE]}, "layers[0].repeat"),
    ("repeat above a million", {"layers": [lin(repeat=1_000_001), BASE]}, "layers[0].repeat"),
    ("repeat word", {"layers": [lin(repeat="always"), BASE]}, "layers[0].repeat"),
    ("layer balance negative", one(balance=-0.1), "layers[0].balance"),
    ("irregularity above 0.5", one(irregularity=0.6), "layers[0].irregularity"),
    (
        "ie_ratio below 0.1",
        {"layers": [{"cycle": {"kind": "linear", "ie_ratio": 0.05}}]},
        "layers[0].cycle.ie_ratio",
    ),
    (
        "ie_ratio above 10",
        {"layers": [{"cycle": {"kind": "sine", "ie_ratio": 10.5}}]},
        "layers[0].cycle.ie_ratio",
    ),
    (
        "pause above 30 s",
        {"layers": [{"cycle": {"kind": "linear", "post_inspiratory_pause": 31}}]},
        "layers[0].cycle.post_inspiratory_pause",
    ),
    (
        "pause negative",
        {"layers": [{"cycle": kf(0, 1, post_expiratory_pause=-1)}]},
        "layers[0].cycle.post_expiratory_pause",
    ),
    (
        "ie_ratio on a keyframe cycle",
        {"layers": [{"cycle": kf(0, 1, ie_ratio=2)}]},
        "layers[0].cycle.ie_ratio",
    ),
    (
        "keyframes on a linear cycle",
        {"layers": [{"cycle": {"kind": "linear", "keyframes": []}}]},
        "layers[0].cycle.keyframes",
    ),
    (
        "domain on a sine cycle",
        {"layers": [{"cycle": {"kind": "sine", "domain": "relative"}}]},
        "layers[0].cycle.domain",
    ),
    ("unknown domain", {"layers": [{"cycle": kf(0, 1, domain="seconds")}]}, "layers[0].cycle.domain"),
    ("missing keyframes", {"layers": [{"cycle": {"kind": "spline"}}]}, "layers[0].cycle.keyframes"),
    ("one keyframe", {"layers": [{"cycle": kf(0)}]}, "layers[0].cycle.keyframes"),
    (
        "keyframes not a list",
        {"layers": [{"cycle": {"kind": "keyframe", "keyframes": {"time": 0}}}]},
        "layers[0].cycle.keyframes",
    ),
    (
        "keyframe not an object",
        {"layers": [{"cycle": {"kind": "keyframe", "keyframes": [[0, 0], [1, 1]]}}]},
        "layers[0].cycle.keyframes[0]",
    ),
    (
        "keyframe without volume",
        {"layers": [{"cycle": {"kind": "keyframe", "keyframes": [{"time": 0}, {"time": 1, "volume": 0}]}}]},
        "layers[0].cycle.keyframes[0].volume",
    ),
    (
        "keyframe without time",
        {"layers": [{"cycle": {"kind": "keyframe", "keyframes": [{"time": 0, "volume": 0}, {"volume": 0}]}}]},
        "layers[0].cycle.keyframes[1].time",
    ),
    (
        "keyframe with an unknown field",
        {
            "layers": [
                {
                    "cycle": {
                        "kind": "keyframe",
                        "keyframes": [{"time": 0, "volume": 0, "ease": 1}, {"time": 1, "volume": 1}],
                    }
                }
            ]
        },
        "layers[0].cycle.keyframes[0].ease",
    ),
    (
        "keyframe volume above 1",
        {
            "layers": [
                {
                    "cycle": {
                        "kind": "keyframe",
                        "keyframes": [{"time": 0, "volume": 0}, {"time": 1, "volume": 2}],
                    }
                }
            ]
        },
        "layers[0].cycle.keyframes[1].volume",
    ),
    ("first time not 0", {"layers": [{"cycle": kf(0.1, 1)}]}, "layers[0].cycle.keyframes[0].time"),
    (
        "first absolute time not 0",
        {"layers": [{"cycle": kf(1, 2, domain="absolute")}]},
        "layers[0].cycle.keyframes[0].time",
    ),
    ("negative time", {"layers": [{"cycle": kf(0, -0.5, 1)}]}, "layers[0].cycle.keyframes[1].time"),
    (
        "relative time above 1",
        {"layers": [{"cycle": kf(0, 2, kind="spline")}]},
        "layers[0].cycle.keyframes[1].time",
    ),
    (
        "relative cycle not ending at 1",
        {"layers": [{"cycle": kf(0, 0.5, 0.9)}]},
        "layers[0].cycle.keyframes[2].time",
    ),
    (
        "absolute time above 60 s",
        {"layers": [{"cycle": kf(0, 61, domain="absolute")}]},
        "layers[0].cycle.keyframes[1].time",
    ),
    ("hold without duration", {"layers": [{"cycle": {"kind": "hold"}}]}, "layers[0].cycle.duration"),
    ("hold of 0 s", {"layers": [{"cycle": {"kind": "hold", "duration": 0}}]}, "layers[0].cycle.duration"),
    (
        "hold above 60 s",
        {"layers": [{"cycle": {"kind": "hold", "duration": 61}}]},
        "layers[0].cycle.duration",
    ),
    (
        "hold with a pause",
        {"layers": [{"cycle": {**HOLD, "post_expiratory_pause": 1}}]},
        "layers[0].cycle.post_expiratory_pause",
    ),
    ("rate on a hold", {"layers": [{"cycle": HOLD, "rate": 10}]}, "layers[0].rate"),
    ("depth on a hold", {"layers": [{"cycle": HOLD, "depth": [0.1, 0.2]}]}, "layers[0].depth"),
    ("irregularity on a hold", {"layers": [{"cycle": HOLD, "irregularity": 0.1}]}, "layers[0].irregularity"),
    (
        "rate on an absolute cycle",
        {"layers": [{"cycle": kf(0, 2, domain="absolute"), "rate": 30}]},
        "layers[0].rate",
    ),
    (
        "rate on an absolute spline",
        {"layers": [{"cycle": kf(0, 2, kind="spline", domain="absolute"), "rate": 30}]},
        "layers[0].rate",
    ),
    ("two infinite layers", {"layers": [lin(repeat="infinite"), lin(repeat="infinite")]}, "layers[0].repeat"),
    ("a single layer that ends", one(repeat=3), "layers[0].repeat"),
    ("a single gesture", {"layers": [{"gesture": "sigh"}]}, "layers[0]"),
    (
        "gesture reference with another field",
        {"layers": [{"gesture": "sigh", "repeat": 2}, BASE]},
        "layers[0].repeat",
    ),
    ("gesture name not a string", {"layers": [{"gesture": 3}, BASE]}, "layers[0].gesture"),
]


@pytest.mark.parametrize(("raw", "first_path"), [c[1:] for c in INVALID], ids=[c[0] for c in INVALID])
def test_invalid_patterns_are_rejected_by_both(raw, first_path):
    assert schema_errors(PATTERN, raw) != []
    found = model_problems(raw)
    assert found, "the validator accepted it"
    assert found[0].split(": ", 1)[0] == first_path


VALID = [
    ("minimal", {"layers": [{"cycle": {"kind": "linear"}}]}),
    (
        "every field at its limits",
        {
            "name": "",
            "description": "limits",
            "balance": 0,
            "layers": [
                {
                    "name": "a",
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
                    "cycle": {"kind": "sine", "ie_ratio": 10},
                    "rate": 120,
                    "depth": [0.5, 0.5000001],
                    "repeat": 1_000_000,
                    "balance": 1,
                    "irregularity": 0.5,
                },
                {"cycle": {"kind": "hold", "duration": 60}, "balance": 0.3},
                {"cycle": {"kind": "hold", "duration": 0.05}, "repeat": 2.0},
                {"cycle": kf(0, 60, domain="absolute")},
                {"cycle": kf(0, 0.25, 1, kind="spline", domain="relative", post_inspiratory_pause=30)},
                {"cycle": {"kind": "linear"}, "repeat": "infinite"},
            ],
        },
    ),
    (
        "relative keyframes with a rate",
        {"layers": [{"cycle": kf(0, 0.3, 0.6, 1), "rate": 20, "depth": [0.1, 0.3]}]},
    ),
    (
        "absolute spline with pauses",
        {
            "layers": [
                {
                    "cycle": kf(
                        0,
                        1.2,
                        3.3,
                        kind="spline",
                        domain="absolute",
                        post_inspiratory_pause=0.6,
                        post_expiratory_pause=0.2,
                    ),
                    "repeat": 2,
                },
                BASE,
            ]
        },
    ),
    ("a hold as the base", {"layers": [{"cycle": HOLD, "repeat": "infinite"}]}),
    ("gestures before the base", {"layers": [{"gesture": "sigh"}, {"gesture": "laugh"}, lin(rate=15)]}),
    (
        "integers and floats",
        {
            "layers": [
                lin(rate=15, depth=[0, 1], repeat=3),
                lin(rate=15.5, repeat=1.0),
                {"cycle": kf(0.0, 1.0)},
            ]
        },
    ),
    (
        "flat keyframes",
        {
            "layers": [
                {
                    "cycle": {
                        "kind": "keyframe",
                        "keyframes": [{"time": 0, "volume": 0.2}, {"time": 1, "volume": 0.2}],
                    }
                }
            ]
        },
    ),
    ("pattern balance", {"balance": 0.7, "layers": [BASE]}),
]


@pytest.mark.parametrize("raw", [c[1] for c in VALID], ids=[c[0] for c in VALID])
def test_valid_patterns_are_accepted_by_both(raw):
    assert schema_errors(PATTERN, raw) == []
    assert model_problems(raw) == []


# What JSON Schema cannot express: the schema lets these through, the validator does not.
ONLY_THE_VALIDATOR = [
    (
        "unsorted times",
        {"layers": [{"cycle": kf(0, 0.6, 0.4, 1)}]},
        ["layers[0].cycle.keyframes[2].time: 0.4 is before 0.6"],
    ),
    (
        "duplicate times",
        {"layers": [{"cycle": kf(0, 0.5, 0.5, 1)}]},
        ["layers[0].cycle.keyframes[2].time: 0.5 repeats the time of keyframes[1]"],
    ),
    (
        "relative time 1 not last",
        {"layers": [{"cycle": kf(0, 1, 0.5)}]},
        [
            "layers[0].cycle.keyframes[2].time: 0.5 is before 1",
            "layers[0].cycle.keyframes[2].time: 0.5 must be 1 (the end of a relative cycle)",
        ],
    ),
    ("falling depth", one(depth=[0.4, 0.1]), ["layers[0].depth: [0.4, 0.1] must rise (low < high)"]),
    ("empty depth range", one(depth=[0.2, 0.2]), ["layers[0].depth: [0.2, 0.2] must rise (low < high)"]),
    (
        "infinite layer before the last",
        {"layers": [lin(repeat="infinite"), lin()]},
        ['layers[0].repeat: "infinite" hides the layers after it (layers[1] would never play)'],
    ),
    (
        "last of two layers ends",
        {"layers": [lin(), lin(repeat=2)]},
        ['layers[1].repeat: 2 ends the pattern: the last layer must repeat "infinite"'],
    ),
    (
        "last of two layers is a gesture",
        {"layers": [lin(repeat=1), {"gesture": "yawn"}]},
        ["layers[1]: a gesture cannot be the last layer (it ends; the last layer repeats forever)"],
    ),
    (
        "unknown gesture",
        {"layers": [{"gesture": "hiccup"}, BASE]},
        ['layers[0].gesture: "hiccup" is not a gesture (one of laugh, sigh, startle, yawn)'],
    ),
    ("NaN", one(rate=math.nan), ["layers[0].rate: NaN is not a finite number"]),
]


@pytest.mark.parametrize(
    ("raw", "expected"), [c[1:] for c in ONLY_THE_VALIDATOR], ids=[c[0] for c in ONLY_THE_VALIDATOR]
)
def test_rules_only_the_validator_enforces(raw, expected):
    assert schema_errors(PATTERN, raw) == []
    assert model_problems(raw) == expected


# ----- property: whatever the validator accepts, the schema accepts -------------------------------
def unit(lo: float = 0.0, hi: float = 1.0):
    return st.floats(min_value=lo, max_value=hi, allow_nan=False)


@st.composite
def increasing(draw, n: int, hi: float) -> list[float]:
    """n strictly increasing times from 0 up to at most ``hi``."""
    inner = draw(st.lists(unit(0.0, hi), min_size=n - 1, max_size=n - 1, unique=True))
    times = [0.0] + sorted(t for t in inner if t > 0)
    return times if len(times) >= 2 else [0.0, hi]


@st.composite
def valid_cycles(draw) -> dict:
    kind = draw(st.sampled_from(["linear", "sine", "keyframe", "spline", "hold"]))
    if kind == "hold":
        return {"kind": kind, "duration": draw(unit(1e-6, 60.0))}
    c: dict = {"kind": kind}
    if kind in ("keyframe", "spline"):
        domain = draw(st.sampled_from([None, "relative", "absolute"]))
        if domain:
            c["domain"] = domain
        times = draw(increasing(draw(st.integers(2, 5)), 60.0 if domain == "absolute" else 1.0))
        if domain != "absolute":
            times[-1] = 1.0
        c["keyframes"] = [{"time": t, "volume": draw(unit())} for t in times]
    elif draw(st.booleans()):
        c["ie_ratio"] = draw(unit(0.1, 10.0))
    for key in ("post_inspiratory_pause", "post_expiratory_pause"):
        if draw(st.booleans()):
            c[key] = draw(unit(0.0, 30.0))
    return c


@st.composite
def valid_layers(draw, last: bool) -> dict:
    if not last and draw(st.integers(0, 4)) == 0:
        return {"gesture": draw(st.sampled_from(sorted(GESTURES)))}
    c = draw(valid_cycles())
    layer: dict = {"cycle": c}
    hold = c["kind"] == "hold"
    if not hold and c.get("domain") != "absolute" and draw(st.booleans()):
        layer["rate"] = draw(st.one_of(unit(1.0, 120.0), st.integers(1, 120)))
    if not hold and draw(st.booleans()):
        lo, hi = sorted(draw(st.lists(unit(), min_size=2, max_size=2, unique=True)))
        layer["depth"] = [lo, hi]
    if not hold and draw(st.booleans()):
        layer["irregularity"] = draw(unit(0.0, 0.5))
    if draw(st.booleans()):
        layer["balance"] = draw(unit())
    if last:
        if draw(st.booleans()):
            layer["repeat"] = "infinite"
    elif draw(st.booleans()):
        layer["repeat"] = draw(st.sampled_from([1, 2, 3.0, 1_000_000]))
    if draw(st.booleans()):
        layer["name"] = draw(st.text(max_size=5))
    return layer


@st.composite
def valid_patterns(draw) -> dict:
    n = draw(st.integers(1, 4))
    raw: dict = {"layers": [draw(valid_layers(i == n - 1)) for i in range(n)]}
    if draw(st.booleans()):
        raw["balance"] = draw(unit())
    if draw(st.booleans()):
        raw["name"] = draw(st.text(max_size=5))
    return raw


def _slots(node, out):
    """Every (container, key) of the document, for the mutations."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, sub in items:
        out.append((node, key))
        _slots(sub, out)
    return out


REPLACEMENTS = st.one_of(
    st.sampled_from(
        [
            -1,
            0,
            0.05,
            0.1,
            0.5,
            1,
            1.5,
            2,
            10,
            10.5,
            30,
            30.5,
            60,
            60.5,
            61,
            120,
            121,
            1_000_001,
            "infinite",
            "relative",
            "absolute",
            "hold",
            "linear",
            "sigh",
            "x",
            None,
            True,
            False,
            [],
            [0.1, 0.2],
            [0.2, 0.1],
            {},
            {"kind": "hold", "duration": 1},
        ]
    ),
    st.floats(min_value=-1, max_value=130, allow_nan=False),
)
NEW_KEYS = st.sampled_from(
    [
        "repeat",
        "rate",
        "depth",
        "domain",
        "duration",
        "ie_ratio",
        "time",
        "volume",
        "gesture",
        "cycle",
        "irregularity",
        "post_inspiratory_pause",
        "extra",
    ]
)


@st.composite
def patterns(draw) -> dict:
    """A valid pattern with up to three random mutations: members replaced, deleted or added, lists
    reversed."""
    raw = draw(valid_patterns())
    for _ in range(draw(st.integers(0, 3))):
        container, key = draw(st.sampled_from(_slots(raw, [])))
        action = draw(st.sampled_from(["replace", "replace", "delete", "add", "reverse"]))
        if action == "reverse":  # unsorted keyframes, falling depths, the base layer first
            target = container[key] if isinstance(container[key], list) else container
            if isinstance(target, list):
                target.reverse()
        elif action == "replace":
            container[key] = copy.deepcopy(draw(REPLACEMENTS))
        elif action == "delete":
            del container[key]
        else:
            target = container[key] if isinstance(container[key], dict) else container
            if isinstance(target, dict):
                target[draw(NEW_KEYS)] = copy.deepcopy(draw(REPLACEMENTS))
        if not raw:
            break
    return raw


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(patterns())
def test_the_schema_is_never_stricter_than_the_validator(raw):
    model_ok = check_pattern(raw, GESTURES) == []
    schema_ok = PATTERN.is_valid(raw)
    assert schema_ok or not model_ok, schema_errors(PATTERN, raw)


@pytest.mark.parametrize(("model_ok", "schema_ok"), [(True, True), (False, False), (False, True)])
def test_the_property_strategy_reaches_each_outcome(model_ok, schema_ok):
    # the property above means something only if the strategy produces patterns of each kind;
    # (False, True) are the rules only the validator can see (ordering, low < high, …)
    found = find(
        patterns(),
        lambda raw: (check_pattern(raw, GESTURES) == [], PATTERN.is_valid(raw)) == (model_ok, schema_ok),
        settings=settings(max_examples=3000, database=None, phases=[Phase.generate]),
    )
    assert (model_problems(found) == []) == model_ok
