"""Properties of the breathing fields, independent of any particular body."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from respira.avatar import breathing as br


def _frame_and_body(rng):
    """A crude torso: an elliptic cylinder from the hips (y 0) to the neck (y 0.58)."""
    h = rng.uniform(-0.1, 1.1, 4000) * 0.58
    a = rng.uniform(0, 2 * np.pi, 4000)
    pts = np.stack([0.16 * np.sin(a), h, 0.05 + 0.11 * np.cos(a)], axis=1)
    joints = {
        "hip_l": (0.1, 0.0, 0.0),
        "hip_r": (-0.1, 0.0, 0.0),
        "neck": (0.0, 0.58, 0.0),
        "shoulder_l": (0.2, 0.5, 0.0),
        "shoulder_r": (-0.2, 0.5, 0.0),
    }
    return pts, {k: np.array(v) for k, v in joints.items()}


def test_mask():
    w = np.array([0.0, 0.05, 0.2, br.LIMB_CUTOFF, 0.6, 1.0])
    m = br.torso_mask(w)
    assert m[0] == 1.0 and np.all(m[3:] == 0.0) and np.all(np.diff(m) <= 0)


def test_mask_diffusion_keeps_limbs_still():
    # a strip of triangles: trunk on the left, limb on the right
    n = 20
    tris = np.array(
        [[i, i + 1, i + n] for i in range(n - 1)] + [[i + 1, i + n + 1, i + n] for i in range(n - 1)]
    )
    limb = np.r_[np.linspace(0, 1, n), np.linspace(0, 1, n)]
    m = br.torso_mask(limb, tris)
    assert np.all(m[limb >= br.LIMB_CUTOFF] == 0) and m[0] > 0.5
    assert np.all(np.diff(m[:n]) <= 1e-12)  # fades monotonically towards the limb
    assert np.all(m <= br.torso_mask(limb) + 1e-12)


def test_frame_axes():
    _, j = _frame_and_body(np.random.default_rng(0))
    f = br.TorsoFrame.from_joints(**j)
    assert np.allclose(f.left, [1, 0, 0]) and np.allclose(f.up, [0, 1, 0])
    assert np.allclose(f.forward, [0, 0, 1])
    assert f.length == pytest.approx(0.58) and f.shoulder_half_width == pytest.approx(0.2)


def _rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.01, 100.0))
def test_fields_follow_rotation_scale_and_translation(seed, scale):
    """The same body in other units and axes gets the same targets, transformed."""
    rng = np.random.default_rng(seed)
    pts, j = _frame_and_body(rng)
    mask = np.ones(len(pts))
    base = br.breathing_fields(pts, br.TorsoFrame.from_joints(**j), mask)
    r, t = _rotation(rng), rng.normal(size=3)
    move = lambda p: scale * (np.asarray(p) @ r.T) + t  # noqa: E731
    frame = br.TorsoFrame.from_joints(**{k: move(v) for k, v in j.items()})
    moved = br.breathing_fields(move(pts), frame, mask)
    for name in br.TARGET_NAMES:
        assert np.allclose(moved[name], scale * (base[name] @ r.T), atol=1e-9 * scale)


def test_fields_vanish_outside_the_trunk_and_where_masked():
    pts, j = _frame_and_body(np.random.default_rng(1))
    f = br.TorsoFrame.from_joints(**j)
    mask = (pts[:, 0] > 0).astype(float)  # the right half is "limb"
    fields = br.breathing_fields(pts, f, mask)
    h = pts[:, 1] / 0.58
    for d in fields.values():
        assert np.all(d[mask == 0] == 0)
        assert np.all(d[h < -0.05] == 0) and np.all(d[h > 1.15] == 0)


def test_chest_expands_belly_pushes_forward():
    pts, j = _frame_and_body(np.random.default_rng(2))
    f = br.TorsoFrame.from_joints(**j)
    fields = br.breathing_fields(pts, f, np.ones(len(pts)))
    front = (pts[:, 2] > 0.15) & (np.abs(pts[:, 0]) < 0.02)
    nip = front & (np.abs(pts[:, 1] / 0.58 - br.LEVELS["nipple"]) < 0.02)
    nav = front & (np.abs(pts[:, 1] / 0.58 - br.LEVELS["navel"]) < 0.02)
    assert fields[br.CHEST][nip, 2].min() > 0 and fields[br.CHEST][nip, 1].min() > 0
    assert fields[br.BELLY][nav, 2].min() > 0.02
    back = pts[:, 2] < -0.05
    assert np.abs(fields[br.BELLY][back, 2]).max() < 1e-3
    assert np.abs(fields[br.CHEST][back, 2]).max() < 2e-3
