"""Plots: the files written, their pixel size, that they show curves, and the data they draw."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from matplotlib.image import imread

import respira
from respira.cli import main
from respira.plot import volume as plot
from respira.timeline import stimulus as curve

STATES = [
    "neutral",
    "excitement",
    "relaxation",
    "focus",
    "pain",
    "relief",
    "boredom",
    "anger",
    "fear",
    "panic",
    "disgust",
    "surprise",
    "startle",
    "sadness",
    "joy",
]
C0 = np.array([0x1F, 0x77, 0xB4]) / 255.0  # matplotlib's first colour: the curves
EVENT = np.array([0xC0, 0x39, 0x2B]) / 255.0


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def share(path, rgb: np.ndarray, tol: float = 0.04) -> float:
    """Fraction of the image's pixels of colour ``rgb``."""
    image = imread(path)[..., :3]
    return float(np.mean(np.all(np.abs(image - rgb) < tol, axis=-1)))


def test_plot_one_state(tmp_path, capsys):
    out = tmp_path / "surprise.png"
    assert main(["plot", "surprise", "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert png_size(out) == (1100, 480)
    assert out.stat().st_size > 20_000
    assert share(out, C0) > 0.002  # the curve is drawn
    assert share(out, EVENT) > 0.0003  # and the eliciting event's line
    assert share(out, np.ones(3), 0.01) > 0.6  # on a white background


def test_plot_several_states_and_control(tmp_path):
    out = tmp_path / "three.png"
    assert main(["plot", "excitement", "relaxation", "panic", "-o", str(out), "--with-control"]) == 0
    assert png_size(out) == (1100, 480)
    for colour in ("#ff7f0e", "#2ca02c"):  # C1, C2: one line per state
        rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)]) / 255.0
        assert share(out, rgb) > 0.001
    control = tmp_path / "control.png"
    assert main(["plot", "panic", "--condition", "control", "-o", str(control)]) == 0
    assert png_size(control) == (1100, 480)


def test_plot_a_pattern_file(tmp_path):
    pattern = tmp_path / "mine.json"
    pattern.write_text('{"layers": [{"cycle": {"kind": "sine"}, "rate": 20, "depth": [0.1, 0.6]}]}')
    out = tmp_path / "mine.png"
    assert main(["plot", str(pattern), "-o", str(out), "--seconds", "5"]) == 0
    assert png_size(out) == (1100, 480) and share(out, C0) > 0.002


def test_plot_all(tmp_path, capsys):
    folder = tmp_path / "plots"
    assert main(["plot", "--all", "-o", str(folder), "--fps", "60"]) == 0
    printed = capsys.readouterr().out.split()
    names = sorted(p.name for p in folder.iterdir())
    assert names == sorted([f"{s}.png" for s in STATES] + ["all.png"])
    assert len(printed) == 16
    for state in STATES:
        path = folder / f"{state}.png"
        assert png_size(path) == (1100, 480)
        assert share(path, C0) > 0.002, state
    assert png_size(folder / "all.png") == (1600, 1500)
    assert share(folder / "all.png", C0) > 0.004
    # 5 rows × 3 columns of small multiples, each with its curve
    image = imread(folder / "all.png")[60:1440, :, :3]
    curve_px = np.all(np.abs(image - C0) < 0.04, axis=-1)
    for r in range(5):
        for c in range(3):
            cell = curve_px[r * 276 : (r + 1) * 276, c * 533 : (c + 1) * 533]
            assert cell.mean() > 0.002, (r, c)
    assert share(folder / "all.png", EVENT) > 0.0002  # disgust, surprise, startle


def test_figure1(tmp_path):
    out = tmp_path / "figure1.png"
    assert main(["plot", "--figure1", "-o", str(out)]) == 0
    assert png_size(out) == (1200, 460)
    assert share(out, C0) > 0.005


def test_figure1_draws_the_engine_cycles():
    # (a) one neutral cycle: 15 bpm (4 s), 5-25 %
    t, v, end = plot._one_cycle(respira.neutral().layers)
    assert end == pytest.approx(4.0)
    assert v.min() == pytest.approx(0.05) and v.max() == pytest.approx(0.25)
    assert t[np.argmax(v)] == pytest.approx(2.0, abs=1e-3)
    # (b) the startle gesture: quick inspiration to 35 %, 1 s inspiratory pause, expiration
    startle = respira.gestures()["startle"]
    t, v, end = plot._one_cycle(startle)
    assert end == pytest.approx(1.75)
    top = t[np.abs(v - 0.35) < 1e-12]
    assert top.min() == pytest.approx(0.25, abs=2e-3)
    assert top.max() - top.min() == pytest.approx(1.0, abs=2e-3)
    kt, kv = plot.knots(startle[0])
    assert kt.tolist() == pytest.approx([0.0, 0.25, 1.25, 1.75])
    assert kv.tolist() == pytest.approx([0.05, 0.35, 0.35, 0.05])
    assert plot._given(startle[0]).tolist() == [True, True, False, True]
    kt, kv = plot.knots(respira.neutral().layers[0])
    assert kt.tolist() == pytest.approx([0.0, 2.0, 4.0]) and kv.tolist() == pytest.approx([0.05, 0.25, 0.05])


def test_layer_change_labels():
    labels = plot.change_labels(curve.timeline("startle", fps=30))
    assert [t for t, _ in labels] == pytest.approx([1.0, 2.75])
    assert labels[0][1] == "startle 0.75 s +1 s pause"
    assert labels[1][1] == "startle breathing: 35 bpm 5–35 %"
    labels = plot.change_labels(curve.timeline("pain", fps=30))
    assert labels == [(pytest.approx(2.5), "pain: 40 bpm 5–40 %")]
    assert plot.describe(respira.affect("pain")) == "40 bpm 5–40 % +1 s pause → 40 bpm 5–40 %"


def test_plot_refuses_bad_outputs(tmp_path, capsys):
    assert main(["plot", "joy", "-o", str(tmp_path / "joy.jpg")]) == 2
    assert "-o" in capsys.readouterr().err
    assert main(["plot", "joy", "-o", str(tmp_path / "missing" / "joy.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError):
        plot.plot_timelines([], tmp_path / "x.png")
