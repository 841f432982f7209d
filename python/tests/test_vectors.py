"""The conformance vectors (spec/vectors/, format in spec/vectors/README.md) replayed on the engine.

Every file is checked against spec/schema/vectors.schema.json, every case is replayed with the
README's rules (one test per case), and the files must be what the generator writes
now (tools/vectors/generate.py), so that stale vectors fail.
"""

from __future__ import annotations

import copy
import importlib.util
import json
import math
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator

from respira import PatternError, gestures, load_pattern
from respira.script import play

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "spec" / "vectors"
SCHEMA = ROOT / "spec" / "schema" / "vectors.schema.json"
PATTERN_SCHEMA = ROOT / "spec" / "schema" / "pattern.schema.json"
GENERATOR = ROOT / "tools" / "vectors" / "generate.py"

MIN_SCENARIOS = 60
MIN_VALIDATION = 15


def vector_files() -> list[Path]:
    return sorted(VECTORS.glob("*/**/*.json"))


def rel(path: Path) -> str:
    return path.relative_to(VECTORS).as_posix()


def load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def all_cases() -> list[tuple[str, dict, float | None]]:
    out = []
    for path in vector_files():
        doc = load(path)
        for case in doc["cases"]:
            out.append((rel(path), case, doc.get("tolerance")))
    return out


CASES = all_cases()
SCENARIOS = [c for c in CASES if not c[0].startswith("validation/")]
VALIDATIONS = [c for c in CASES if c[0].startswith("validation/")]


def case_id(item: tuple[str, dict, float | None]) -> str:
    return f"{item[0]}: {item[1]['description']}"


# ----- the README's runner ----------------------------------------------------------------


def replay(case: dict) -> list[dict]:
    """Perform a scenario's steps with the one scenario player; returns the samples. Raises
    AssertionError when an error step does not raise exactly its message or leaves the breather
    changed."""
    samples, problems = play(case)
    assert not problems, "; ".join(problems)
    return samples


def close(a: float, b: float, tol: float) -> bool:
    return math.isfinite(a) and abs(a - b) <= tol


def compare(expect: list[dict], got: list[dict], tol: float) -> None:
    """Raise AssertionError at the first difference (README: Comparison)."""
    assert len(got) == len(expect), f"{len(got)} samples, expected {len(expect)}"
    for want, have in zip(expect, got, strict=True):
        where = f"sample {want['label']!r}"
        assert have["label"] == want["label"], f"{where}: label {have['label']!r}"
        assert close(have["time"], want["time"], tol), f"{where}: time {have['time']!r} != {want['time']!r}"
        assert close(have["volume"], want["volume"], tol), (
            f"{where}: volume {have['volume']!r} != {want['volume']!r}"
        )
        assert set(have["weights"]) == set(want["weights"]), f"{where}: weights {sorted(have['weights'])}"
        for target, value in want["weights"].items():
            assert close(have["weights"][target], value, tol), (
                f"{where}: {target} {have['weights'][target]!r} != {value!r}"
            )
        assert len(have["events"]) == len(want["events"]), (
            f"{where}: {len(have['events'])} events, expected {len(want['events'])}: {have['events']}"
        )
        for j, (e, w) in enumerate(zip(have["events"], want["events"], strict=True)):
            assert (e["type"], e["layer"], e["completed"]) == (w["type"], w["layer"], w["completed"]), (
                f"{where}: event {j} is {e}, expected {w}"
            )
            assert close(e["time"], w["time"], tol), f"{where}: event {j} time {e['time']!r} != {w['time']!r}"


def check_validation(case: dict) -> None:
    try:
        load_pattern(case["pattern"], gestures(), case.get("path", ""))
        problems: list[str] = []
    except PatternError as error:
        problems = error.problems
    assert problems == case["problems"]


# ----- the tests --------------------------------------------------------------------------


def test_the_vector_schema_is_a_valid_draft_2020_12_schema():
    Draft202012Validator.check_schema(load(SCHEMA))


@pytest.mark.parametrize("path", vector_files(), ids=rel)
def test_vector_file_matches_the_schema(path: Path):
    validator = Draft202012Validator(load(SCHEMA))
    errors = sorted(validator.iter_errors(load(path)), key=lambda e: list(e.absolute_path))
    assert not errors, "\n".join(f"{list(e.absolute_path)}: {e.message[:300]}" for e in errors[:5])


@pytest.mark.parametrize("item", SCENARIOS, ids=case_id)
def test_scenario(item):
    _, case, tolerance = item
    samples = [s["sample"] for s in case["steps"] if "sample" in s]
    assert samples == [e["label"] for e in case["expect"]], "every sample step has one expectation"
    compare(case["expect"], replay(case), tolerance)


@pytest.mark.parametrize("item", VALIDATIONS, ids=case_id)
def test_validation(item):
    check_validation(item[1])


def test_there_are_enough_cases_in_every_area():
    assert len(SCENARIOS) >= MIN_SCENARIOS
    assert len(VALIDATIONS) >= MIN_VALIDATION
    areas = {path.split("/")[0] for path, _, _ in CASES}
    assert {
        "cycles",
        "time",
        "stack",
        "transitions",
        "anchor",
        "params",
        "irregularity",
        "events",
        "boundaries",
        "errors",
        "presets",
        "validation",
    } <= areas
    ids = [case_id(c) for c in CASES]
    assert len(ids) == len(set(ids)), "case descriptions are unique within a file"


def test_input_patterns_and_loading_validation_patterns_satisfy_the_pattern_schema():
    validator = Draft202012Validator(load(PATTERN_SCHEMA))
    patterns = [(case_id(c), c[1]["input"]["pattern"]) for c in SCENARIOS]
    patterns += [(case_id(c), c[1]["pattern"]) for c in VALIDATIONS if not c[1]["problems"]]
    bad = [(name, e.message[:200]) for name, p in patterns for e in validator.iter_errors(p)]
    assert not bad, bad[:5]


def _generator():
    spec = importlib.util.spec_from_file_location("respira_vectors_generate", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_vectors_are_what_the_generator_writes_now(tmp_path: Path):
    generate = _generator()
    generate.write(tmp_path, generate.build())
    fresh = {p.relative_to(tmp_path).as_posix(): p.read_bytes() for p in sorted(tmp_path.glob("*/**/*.json"))}
    on_disk = {rel(p): p.read_bytes() for p in vector_files()}
    assert sorted(on_disk) == sorted(fresh), "the set of vector files differs: run `make vectors`"
    stale = [name for name in fresh if fresh[name] != on_disk[name]]
    assert not stale, f"stale vectors (run `make vectors` and review the diff): {stale}"


QUIET = {"layers": [{"name": "quiet", "cycle": {"kind": "linear"}}]}


@pytest.mark.parametrize(
    ("steps", "complaint"),
    [
        ([{"update": -1}], "unexpected CommandError"),
        (
            [{"command": "set_rate", "rate": 200, "error": "rate: 200 is too fast"}],
            "expected 'rate: 200 is too fast'",
        ),
        (
            [{"command": "set_rate", "rate": 20, "error": "rate: 20 is outside [1, 120] breaths/min"}],
            "nothing was raised",
        ),
        ([{"update": 4 - 1e-10}, {"sample": "at the edge of the snap before 4 s"}], "would hang on rounding"),
    ],
)
def test_the_generator_refuses_to_write_when_a_scenario_misbehaves(tmp_path: Path, steps, complaint, capsys):
    generate = _generator()
    generate.FILES["bad/scenario.json"] = (
        "a bad scenario",
        [{"description": "misbehaves", "input": {"pattern": QUIET}, "steps": steps}],
    )
    with pytest.raises(generate.ScenarioError, match="1 of"):
        generate.build()
    assert generate.main(["--out", str(tmp_path)]) == 1
    assert complaint in capsys.readouterr().err
    assert not list(tmp_path.iterdir()), "nothing is written"


# ----- the runner itself can fail -----------------------------------------------------------


def _scenario(path: str, description_part: str) -> tuple[dict, float]:
    for name, case, tol in SCENARIOS:
        if name == path and description_part in case["description"]:
            return copy.deepcopy(case), tol
    raise LookupError(description_part)


@pytest.mark.parametrize(
    "corrupt",
    ["volume", "weight", "time", "event type", "event time", "label", "missing event", "missing sample"],
)
def test_the_comparison_catches_a_corrupted_expectation(corrupt: str):
    case, tol = _scenario("events/order.json", "one instant with everything")
    got = replay(case)
    compare(case["expect"], got, tol)  # intact: passes
    want = case["expect"]
    last = want[-2]
    if corrupt == "volume":
        last["volume"] += 10 * tol
    elif corrupt == "weight":
        last["weights"]["breathBelly"] -= 10 * tol
    elif corrupt == "time":
        last["time"] += 10 * tol
    elif corrupt == "event type":
        last["events"][1]["type"] = "inspiration_onset"
    elif corrupt == "event time":
        last["events"][0]["time"] += 10 * tol
    elif corrupt == "label":
        last["label"] += "!"
    elif corrupt == "missing event":
        last["events"].pop()
    else:
        want.pop()
    with pytest.raises(AssertionError):
        compare(want, got, tol)


def test_the_runner_catches_a_wrong_error_message_and_a_missing_error():
    case, _ = _scenario("errors/commands.json", "set_rate 200")
    step = next(s for s in case["steps"] if "error" in s)
    step["error"] = step["error"].replace("200", "201")
    with pytest.raises(AssertionError, match="message"):
        replay(case)
    step["rate"] = 20
    with pytest.raises(AssertionError, match="nothing was raised"):
        replay(case)


def test_the_validation_check_catches_wrong_problems():
    case = copy.deepcopy(next(c for _, c, _ in VALIDATIONS if c["problems"]))
    case["problems"] = case["problems"][:-1]
    with pytest.raises(AssertionError):
        check_validation(case)
