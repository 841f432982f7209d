"""``respira study verify`` on synthetic stimuli: videos drawn here (a torso that breathes as a
pattern says, a head and arms that sway, blinking eyes), encoded by the renderer's encoder.

What a video shows is measured from its pixels alone; these tests check that right videos pass
and wrong ones fail, for the reason expected.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from render_helpers import synthetic_video

from respira.cli import main
from respira.render import verify
from respira.render.errors import RenderError


@pytest.fixture(scope="module")
def videos(tmp_path_factory):
    """Short synthetic stimuli: panic 5 s, disgust 4.5 s (its 1 s suspension at 2–3 s), startle 5 s."""
    folder = tmp_path_factory.mktemp("synthetic")
    for name, seconds in (("panic", 5.0), ("disgust", 4.5), ("startle", 5.0)):
        for cond in ("control", "expressive"):
            synthetic_video(folder / f"{name}_{cond}.mp4", name, cond, seconds=seconds)
    return folder


def by_file(results):
    return {r.path.name: r for r in results}


def failed(result):
    return {c.name for c in result.checks if not c.ok}


def test_right_videos_pass(videos):
    results = by_file(verify.verify_folder(videos, allow_short=True))
    assert len(results) == 6
    for r in results.values():
        assert r.ok, verify.table([r])
        assert r.pattern_source == "pair"
        assert r.shape_r > 0.95
    assert results["panic_expressive.mp4"].rate.bpm == pytest.approx(60, abs=1)
    assert results["panic_control.mp4"].rate.bpm == pytest.approx(15, abs=1)
    assert results["startle_expressive.mp4"].rate.bpm == pytest.approx(35, abs=1)
    assert results["panic_expressive.mp4"].amplitude == pytest.approx(0.77, rel=0.2)
    assert results["startle_expressive.mp4"].amplitude == pytest.approx(1.53, rel=0.2)
    # the suspensions are seen as stillness, and nothing else is still
    disgust = results["disgust_expressive.mp4"]
    assert len(disgust.still) == 1 and disgust.still[0][0] < 2.3 and disgust.still[0][1] > 2.7
    startle = results["startle_expressive.mp4"]
    assert len(startle.still) == 1 and startle.still[0][0] < 1.6 and startle.still[0][1] > 1.9
    for name in ("panic_control.mp4", "panic_expressive.mp4", "disgust_control.mp4", "startle_control.mp4"):
        assert results[name].still == []


def test_the_measured_signal_follows_the_volume(videos):
    r = by_file(verify.verify_folder(videos, allow_short=True, states=["startle"]))["startle_expressive.mp4"]
    n = min(len(r.signal), len(r.expect.volume))
    assert np.abs(r.signal[:n] - r.expect.volume[:n]).max() < 0.05  # volume units (0–1)


def test_a_control_under_an_expressive_name_fails(videos, tmp_path):
    shutil.copy(videos / "panic_control.mp4", tmp_path / "panic_control.mp4")
    shutil.copy(videos / "panic_control.mp4", tmp_path / "panic_expressive.mp4")
    for cond in ("control", "expressive"):
        shutil.copy(videos / f"startle_{cond}.mp4", tmp_path)
    results = by_file(verify.verify_folder(tmp_path, allow_short=True))
    assert results["panic_control.mp4"].ok and results["startle_expressive.mp4"].ok
    wrong = results["panic_expressive.mp4"]
    assert not wrong.ok
    assert {"rate", "shape"} <= failed(wrong)
    assert wrong.rate.bpm == pytest.approx(15, abs=1)  # what it shows: the control's breathing
    # the two panic videos are the same: no difference to find the chest in, so the pattern is
    # startle's (same camera, same body)
    assert wrong.pattern_source == "borrowed"


def test_alone_a_wrong_video_still_fails(videos, tmp_path):
    shutil.copy(videos / "panic_control.mp4", tmp_path / "panic_expressive.mp4")
    r = verify.verify_folder(tmp_path, allow_short=True)[0]
    assert r.pattern_source == "single:expressive" and not r.ok


def test_swapped_conditions_fail(videos, tmp_path):
    shutil.copy(videos / "disgust_control.mp4", tmp_path / "disgust_expressive.mp4")
    shutil.copy(videos / "disgust_expressive.mp4", tmp_path / "disgust_control.mp4")
    results = by_file(verify.verify_folder(tmp_path, allow_short=True))
    assert "suspension" in failed(results["disgust_expressive.mp4"])  # no stillness at 2–3 s
    assert "stillness" in failed(results["disgust_control.mp4"])  # still where it should breathe


def test_the_wrong_state_fails(videos, tmp_path):
    shutil.copy(videos / "startle_expressive.mp4", tmp_path / "panic_expressive.mp4")
    r = verify.verify_folder(tmp_path, allow_short=True)[0]
    assert not r.ok and {"rate", "shape"} <= failed(r)


def test_lengths(videos):
    r = by_file(verify.verify_folder(videos, states=["panic"]))["panic_expressive.mp4"]  # 5 s of 6 s
    assert failed(r) == {"length"}
    assert "5.00 s of 6 s" in next(c.detail for c in r.checks if c.name == "length")


def test_no_videos(tmp_path):
    (tmp_path / "notes.txt").write_text("nothing")
    (tmp_path / "calm_control.mp4").write_bytes(b"")  # not a state of the study
    with pytest.raises(RenderError, match="no <state>_<condition>.mp4 videos"):
        verify.verify_folder(tmp_path)
    with pytest.raises(RenderError, match="not a folder"):
        verify.verify_folder(tmp_path / "missing")


def test_a_broken_video(tmp_path):
    (tmp_path / "panic_control.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42 not really a video")
    with pytest.raises(RenderError, match="panic_control.mp4"):
        verify.verify_folder(tmp_path)


def test_the_command(videos, tmp_path, capsys):
    assert (
        main(
            [
                "study",
                "verify",
                str(videos),
                "--allow-short",
                "--states",
                "panic,startle",
                "--plots",
                str(tmp_path / "plots"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "4 of 4 videos show what their pattern says" in out
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["panic.png", "startle.png"]
    assert main(["study", "verify", str(videos), "--states", "panic"]) == 1  # shorter than the study's
    capsys.readouterr()
    shutil.copy(videos / "panic_control.mp4", tmp_path / "panic_expressive.mp4")
    shutil.copy(videos / "panic_control.mp4", tmp_path / "panic_control.mp4")
    for cond in ("control", "expressive"):
        shutil.copy(videos / f"disgust_{cond}.mp4", tmp_path)
    assert main(["study", "verify", str(tmp_path), "--allow-short", "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] is False
    bad = next(v for v in doc["videos"] if v["file"] == "panic_expressive.mp4")
    assert bad["expected_rate"] == 60 and abs(bad["rate"] - 15) < 1
    assert main(["study", "verify", str(tmp_path / "nowhere")]) == 2
