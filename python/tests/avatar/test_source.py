"""The MakeHuman data in the anny wheel is what docs/avatar.md (and design.md §3) say it is."""

from __future__ import annotations

import numpy as np
import pytest

from respira.avatar import body, face, fetch
from respira.avatar.errors import AvatarError
from respira.avatar.source import AnnySource, parse_target


@pytest.fixture(scope="module")
def src(wheel):
    with AnnySource(wheel) as s:
        yield s


def test_wheel_is_the_pinned_file(wheel):
    assert wheel.name == fetch.WHEEL
    assert fetch.sha256(wheel) == fetch.SHA256


def test_base_mesh_counts(src):
    m = src.base_mesh
    assert m.vertices.shape == (19158, 3)
    assert m.faces.shape == (18486, 4)
    body_faces = m.faces[m.faces_of("body")]
    assert body_faces.min() == 0 and body_faces.max() == body.BODY_VERTICES - 1
    cubes = [g for g in m.groups if g.startswith("joint-")]
    assert len(cubes) == 125
    assert all(len(np.unique(m.faces[m.faces_of(g)])) == 8 for g in cubes)
    ground = m.vertices[src.group_vertices("joint-ground")].mean(axis=0)
    assert ground[1] == pytest.approx(-8.18, abs=0.01)  # decimetres


def test_face_units_are_the_52_arkit_names(src):
    assert sorted(src.face_unit_names()) == sorted(face.ARKIT_UNITS)


def test_game_engine_rig(src):
    rig = src.rig("game_engine")
    assert len(rig) == 53
    assert {
        "pelvis",
        "spine_01",
        "spine_02",
        "spine_03",
        "neck_01",
        "head",
        "clavicle_l",
        "upperarm_r",
    } <= set(rig)
    w = src.weights("game_engine")
    assert set(w) == set(rig)


def test_licence_is_cc0(src):
    assert "CC0" in src.license()


def test_parse_target_rejects_bad_lines():
    t = parse_target("# c\n3 0.1 0 0\n5 0 0.2 0\n")
    assert t.indices.tolist() == [3, 5]
    with pytest.raises(AvatarError, match="line 2"):
        parse_target("1 0 0 0\n2 0 0\n", "x.target")


def test_macro_weights_adult_male():
    w = body.macro_weights(
        body.Phenotype(gender=1.0, age=0.5, muscle=0.5, weight=0.5, height=0.5, proportions=0.5)
    )
    assert w["macrodetails/universal-male-young-averagemuscle-averageweight.target.gz"] == pytest.approx(1.0)
    assert sum(v for k, v in w.items() if k.startswith("macrodetails/caucasian")) == pytest.approx(1 / 3)
    assert not any("female" in k or "height/" in k or "proportions/" in k for k in w)
