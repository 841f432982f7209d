"""One bone-name table (spec/bones.json) for add-breathing and the viewer: add-breathing's
by-name stage finds on every skeleton of viewer/test/fixtures/bone-skeletons.json what it found
before the table became data (the fixture's ``python``), except where the viewer's knowledge was
merged in (listed below), and what the viewer's rig.ts finds there — viewer/test/rig.test.ts
runs the same skeletons through it — is this resolver's answer in the viewer's joints."""

from __future__ import annotations

import json

import pytest
from bone_fixture import OUT, doc_of, generated_names, python_roles, shared_roles

from respira.avatar import bones
from respira.library import spec_dir

FIXTURE = json.loads(OUT.read_text(encoding="utf-8"))["skeletons"]
TABLE = json.loads((spec_dir() / "bones.json").read_text(encoding="utf-8"))

BY_ID = {s["id"]: s for s in FIXTURE}


def before(s: dict) -> dict[str, int]:
    """What add-breathing found before, and what it gained from the viewer's table: a namespace
    ending in ``|`` (``Armature|Chest``: the same as ``Chest``) and Blender's ``neck.001``."""
    roles = dict(s["python"]["roles"])
    if len(s["nodes"]) == 1 and not roles:
        name = s["nodes"][0][0]
        if bones.normalise(name) == "neck001":
            roles = {"neck": 0}
        elif "|" in name and f"name: {name.rsplit('|', 1)[1]}" in BY_ID:
            roles = dict(BY_ID[f"name: {name.rsplit('|', 1)[1]}"]["python"]["roles"])
    return roles


def _named(s: dict, roles: dict[str, int]) -> dict[str, str]:
    return {r: s["nodes"][i][0] for r, i in roles.items()}


def test_the_fixture_covers_every_source():
    ids = [s["id"] for s in FIXTURE]
    for prefix, at_least in (("test_bones: ", 20), ("rig.test.ts: ", 7), ("name: ", 900)):
        assert sum(i.startswith(prefix) for i in ids) >= at_least, prefix
    assert len(ids) == len(set(ids))
    # and the generated names are still those of the table
    want = {f"name: {n}" for n in generated_names(TABLE["central"], TABLE["sided"])}
    assert want <= set(ids), sorted(want - set(ids))[:5]


@pytest.mark.parametrize("s", FIXTURE, ids=[s["id"] for s in FIXTURE])
def test_add_breathing_finds_what_it_found(s):
    now = python_roles(s["nodes"])
    assert _named(s, now["roles"]) == _named(s, before(s))
    assert now["scheme"] == s["python"]["scheme"]


def test_lower_arms_are_found_for_the_viewer_only():
    doc = doc_of([["mixamorig:LeftArm", -1, "j"], ["mixamorig:LeftForeArm", 0, "j"]])
    found, _ = bones.by_name(doc, [0, 1], bones.parents_of(doc))
    assert found == {"leftUpperArm": 0, "leftLowerArm": 1}
    assert "leftLowerArm" not in bones.ROLES


@pytest.mark.parametrize("s", FIXTURE, ids=[s["id"] for s in FIXTURE])
def test_the_fixtures_shared_roles_are_current(s):
    """``shared`` is what the viewer's resolveNames is checked against: this resolver's answer."""
    assert shared_roles(s["nodes"]) == s["shared"]
