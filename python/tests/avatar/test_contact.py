"""The contact sheet: expressions and breathing rendered offline (EGL, no GPU).

The sheet is written to ``$RESPIRA_CONTACT_SHEET`` when set (``make demo`` looks at it), else
to pytest's temporary folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from respira.avatar import contact
from respira.avatar.character import Character
from respira.avatar.render import Camera, SheetRenderer


@pytest.fixture(scope="module")
def sheet(avatar_glb, tmp_path_factory):
    out = Path(os.environ.get("RESPIRA_CONTACT_SHEET") or tmp_path_factory.mktemp("contact") / "avatar.png")
    return contact.contact_sheet(avatar_glb, out)


def test_sheet_is_written(sheet):
    from PIL import Image

    img = Image.open(sheet)
    assert img.width > 1500 and img.height > 1200
    a = np.asarray(img.convert("RGB")).astype(int)
    assert a.std() > 20  # not blank


def test_expressions_render_differently(avatar):
    r = SheetRenderer(160, 160, 1)
    views = {
        n: np.asarray(v).astype(int)
        for n, v in zip(
            ["neutral", "fear", "joy"],
            contact.face_views(avatar, ["neutral", "fear", "joy"], 160, r),
            strict=True,
        )
    }
    for n in ("fear", "joy"):
        changed = np.abs(views[n] - views["neutral"]).sum(axis=2) > 30
        assert changed.mean() > 0.005, n


def test_breathing_is_visible_in_profile(avatar):
    r = SheetRenderer(200, 300, 1)
    views = contact.breathing_views(avatar, 200, r)
    diff = np.asarray(views[2])
    red = (diff[..., 0] > 200) & (diff[..., 1] < 60) & (diff[..., 2] < 60)
    assert red.sum() > 150  # the body's outline grows between volume 0 and 1
    rows = np.flatnonzero(red.any(axis=1))
    assert rows.max() - rows.min() > 60  # chest and belly, not a single spot


def test_renderer_draws_a_triangle():
    from respira.avatar.render import DrawMesh

    p = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0, 0.5, 0]], float)
    n = np.tile([0, 0, 1.0], (3, 1))
    img = SheetRenderer(64, 64, 1, (0, 0, 0)).render(
        [DrawMesh(p, n, np.array([[0, 1, 2]]), color=(1, 0, 0, 1))], Camera(eye=(0, 0, 2), target=(0, 0, 0))
    )
    a = np.asarray(img)
    assert a[32, 32, 0] > 150 and a[32, 32, 0] > 2 * a[32, 32, 1] and a[2, 2].max() == 0


def test_character_applies_targets_by_name(avatar):
    base = avatar.morphed({})
    moved = avatar.morphed({"breathChest": 0.5})
    i = avatar.target_index("breathChest")
    assert np.allclose(moved[0], base[0] + 0.5 * avatar.primitives[0].targets[i])
    assert contact.breath_weights(0.3, 0.75) == {"breathChest": 0.3, "breathBelly": pytest.approx(0.15)}
    with pytest.raises(KeyError):
        avatar.morphed({"nope": 1.0})
    assert isinstance(avatar, Character)
