"""Expression presets (spec/faces.json) and the rule that applies them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from respira.avatar import face
from respira.avatar.errors import AvatarError
from respira.errors import UnknownNameError


def test_faces_json_is_valid_and_complete():
    presets = face.load_presets()
    assert set(face.STUDY_PRESETS) <= set(presets)
    assert all(set(p) <= set(face.ARKIT_UNITS) for p in presets.values())


def test_expression_weights_scale_mix_and_clamp():
    p = {"a": {"jawOpen": 0.8, "eyeWideLeft": 0.5}, "b": {"jawOpen": 0.6}}
    assert face.expression_weights(p, "a", 0.5) == {"jawOpen": 0.4, "eyeWideLeft": 0.25}
    assert face.expression_weights(p, {"a": 1.0, "b": 1.0})["jawOpen"] == 1.0
    with pytest.raises(UnknownNameError, match="unknown expression 'c'; known: a, b"):
        face.expression_weights(p, "c")


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d["presets"]["joy"].update(smile=1.0), "presets.joy.smile: not an ARKit face unit"),
        (
            lambda d: d["presets"]["joy"].update(jawOpen=1.5),
            "presets.joy.jawOpen: weight 1.5 is not a number",
        ),
        (lambda d: d["presets"].pop("yawn"), "missing the study's faces ['yawn']"),
        (lambda d: d.update(version=2), "version: expected 1"),
    ],
)
def test_bad_faces_files_are_refused(tmp_path, mutate, message):
    doc = json.loads(face.faces_path().read_text())
    mutate(doc)
    f = tmp_path / "faces.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(AvatarError) as err:
        face.load_presets(f)
    assert message in str(err.value)


def test_rigid_fit_recovers_a_rotation():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 3))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    r, t = face.rigid_fit(a, a @ q.T + [1, 2, 3])
    assert np.allclose(r, q) and np.allclose(t, [1, 2, 3])


def test_eyeball_faces_forward_and_is_closed():
    p, n, uv, tri = face.eyeball(np.zeros(3), 0.012, (0, 0, 1))
    assert np.allclose(np.linalg.norm(p, axis=1), 0.012)
    assert np.allclose(uv[0], [0.5, 0.5])  # the pole (iris centre) looks forward
    assert p[0][2] == pytest.approx(0.012)
    c = p[tri].mean(axis=1)
    fn = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    assert np.all(np.einsum("ij,ij->i", fn, c) > 0)  # counter-clockwise seen from outside
