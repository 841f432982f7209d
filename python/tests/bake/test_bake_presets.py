"""Baking a preset set other than the paper's: the set's breathing and its gestures' faces, and
the clip says which set it is (``extras.respira.presets``)."""

from __future__ import annotations

import numpy as np
import pytest

from respira import state
from respira.bake import bake_clip
from respira.bake import face as faces
from respira.cli import main


def test_a_sets_clip_is_the_sets_breathing():
    ours = bake_clip(state("relaxation", "respira2026"), fps=60)
    paper = bake_clip("relaxation", fps=60)
    assert ours.presets == "respira2026" and paper.presets == "paper2010"
    assert bake_clip("neutral").presets is None
    assert ours.length == pytest.approx(30.0)  # whole 7.5 s breaths covering the set's 30 s video
    assert paper.length == pytest.approx(18.0)  # whole 6 s breaths covering the paper's 14 s
    # balance 0.3: the belly moves fully, the chest at 60 %
    chest, belly = ours.weights["breathChest"], ours.weights["breathBelly"]
    assert np.ptp(chest) / np.ptp(belly) == pytest.approx(0.6, abs=0.02)


def test_the_laughs_face_follows_the_sets_laugh():
    paper = faces.gesture_timing("laugh")
    ours = faces.gesture_timing("laugh", "respira2026")
    assert len(ours.pulses) == 9 and len(paper.pulses) != 9
    assert np.diff([a for a, _ in ours.pulses]).mean() == pytest.approx(1 / 4.6, abs=1e-3)
    tracks = faces.tracks(state("joy", "respira2026"), [])
    assert tracks[0].gesture.pulses == ours.pulses


def test_the_command_takes_a_set(tmp_path, capsys, monkeypatch):
    err = None
    code = main(["bake", "joy", "--presets", "paper2011", "-o", str(tmp_path / "x.glb")])
    err = capsys.readouterr().err
    assert code == 2 and "--presets: invalid choice: 'paper2011'" in err
