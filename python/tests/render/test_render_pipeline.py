"""The rendering pipeline (Chromium → frames → ffmpeg) on a stand-in of the viewer's render mode:
a tiny WebGL page (fixtures/standin) with the same ``window.respiraRender`` API that draws a
breathing figure from respira.curve's timelines. The real viewer: test_render_viewer.py.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from respira.cli import main
from respira.render import browser, verify
from respira.render.errors import BrowserNotFound, DiskSpaceError, PageError, RenderError
from respira.render.render import Job, RenderSession, render_one
from respira.render.verify import read_video


@pytest.fixture(scope="module")
def renderer(chromium, standin):
    with RenderSession(chromium, standin) as r:
        yield r


def test_a_stimulus(renderer, tmp_path):
    events = []
    job = Job("startle", "expressive", tmp_path / "startle_expressive.mp4", (160, 120), 30, seconds=2.0)
    [result] = renderer.render([job], progress=events.append)
    assert result.path == job.path and result.frames == 60
    info, frames = read_video(result.path)
    assert (info.frames, info.size, info.fps, info.codec) == (60, (160, 120), 30.0, "h264")
    assert events[0].kind == "start" and events[-1].kind == "done" and events[-1].result is result
    done = [e.done for e in events if e.kind == "frames"]
    assert done == sorted(done) and done[-1] == 60
    # the picture is upright (the figure's head near the top, background in the corners)
    assert frames[0, 5:25, 70:90].mean() > frames[0, 5:25, 0:10].mean() + 30


def test_same_input_same_frames(renderer, chromium, standin, tmp_path):
    jobs = [
        Job("panic", "expressive", tmp_path / f"{k}" / "panic_expressive.mp4", (160, 120), seconds=1.0)
        for k in ("a", "b")
    ]
    first = renderer.render([jobs[0]])[0]
    with RenderSession(chromium, standin) as other:  # another browser, another profile
        second = other.render([jobs[1]])[0]
    assert first.frames_digest == second.frames_digest
    assert jobs[0].path.read_bytes() == jobs[1].path.read_bytes()
    np.testing.assert_array_equal(read_video(jobs[0].path)[1], read_video(jobs[1].path)[1])
    other_seed = Job("panic", "expressive", tmp_path / "c.mp4", (160, 120), seconds=1.0, seed=7)
    different = renderer.render([other_seed])
    assert different[0].frames_digest != first.frames_digest


def test_pages_at_once_give_the_same_videos(renderer, tmp_path):
    names = [("joy", "control"), ("joy", "expressive"), ("anger", "control")]

    def jobs(k):
        return [Job(s, c, tmp_path / k / f"{s}_{c}.mp4", (160, 120), seconds=1.0) for s, c in names]

    one = renderer.render(jobs("1"))
    two = renderer.render(jobs("2"), workers=2)
    assert [r.frames_digest for r in one] == [r.frames_digest for r in two]
    assert [r.job.state for r in two] == ["joy", "joy", "anger"]


def test_short_renders_pass_verify(renderer, tmp_path):
    jobs = [
        Job(s, c, tmp_path / f"{s}_{c}.mp4", (320, 240), seconds=secs)
        for s, secs in (("panic", 5.0), ("startle", 5.0))
        for c in ("control", "expressive")
    ]
    renderer.render(jobs, workers=2)
    results = verify.verify_folder(tmp_path, allow_short=True)
    assert all(r.ok for r in results), verify.table(results)


def test_a_page_error_is_clear_and_the_renderer_starts_afresh(renderer, chromium, standin, tmp_path):
    """A page error in one worker stops the render, removes both unfinished videos, and leaves
    no frame loop behind: the next render (same renderer) gives the frames a fresh one gives."""
    jobs = [
        Job("fear", "control", tmp_path / "a" / "fear_control.mp4", (160, 120), seconds=1.0),
        Job("joy", "expressive", tmp_path / "a" / "joy_expressive.mp4", (160, 120), seconds=3.0),
    ]
    page = renderer._page(0, (160, 120))
    page.page.evaluate(
        "() => { window.respiraRender.seek = async () => { throw new Error('the scene broke'); }; }"
    )
    with pytest.raises(PageError, match="the scene broke"):
        renderer.render(jobs, workers=2)
    assert os.listdir(tmp_path / "a") == []
    again = [Job(j.state, j.condition, tmp_path / "b" / j.path.name, j.size, seconds=j.seconds) for j in jobs]
    digests = [r.frames_digest for r in renderer.render(again, workers=2)]
    with RenderSession(chromium, standin) as fresh:
        assert digests == [r.frames_digest for r in fresh.render(again, workers=2)]


def test_a_missing_browser(standin, tmp_path):
    with pytest.raises(BrowserNotFound, match="not an executable file"):
        render_one(
            Job("joy", "control", tmp_path / "j.mp4", (160, 120), seconds=1.0),
            chromium=tmp_path / "no-chromium",
            dist=standin,
        )
    assert os.listdir(tmp_path) == []


def test_not_enough_space_to_start(renderer, small_disk):
    job = Job("panic", "expressive", small_disk / "panic_expressive.mp4", (320, 240), seconds=2.0)
    with pytest.raises(DiskSpaceError, match="not enough free disk space"):
        renderer.render([job])
    assert os.listdir(small_disk) == []


def test_a_disk_that_fills_up_while_rendering(renderer, small_disk, monkeypatch):
    from respira.render import encode

    monkeypatch.setattr(encode, "MARGIN_BYTES", 0)  # let it start: the estimate is fine
    (small_disk / "ballast").write_bytes(b"\0" * (4 * 2**20 - 40 * 1024))  # leave 40 kB
    jobs = [
        Job("panic", c, small_disk / f"panic_{c}.mp4", (320, 240), seconds=6.0)
        for c in ("control", "expressive")
    ]
    monkeypatch.setattr(encode, "BYTES_PER_PIXEL_SECOND", 0.001)
    with pytest.raises(DiskSpaceError, match="the disk is full"):
        renderer.render(jobs, workers=2)
    assert sorted(os.listdir(small_disk)) == ["ballast"]  # no video, no .partial


def test_the_commands(standin, chromium, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RESPIRA_VIEWER_DIST", str(standin))
    monkeypatch.setenv("RESPIRA_CHROMIUM", str(chromium))
    out = tmp_path / "one.mp4"
    assert (
        main(
            ["render", "joy", "--condition", "control", "-o", str(out), "--size", "160x120", "--seconds", "1"]
        )
        == 0
    )
    assert read_video(out)[0].frames == 30
    assert "wrote" in capsys.readouterr().err
    study = tmp_path / "study"
    assert (
        main(
            [
                "study",
                "render",
                "--out",
                str(study),
                "--size",
                "320x240",
                "--states",
                "panic,joy",
                "--seconds",
                "3",
            ]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "4 videos" in err
    names = sorted(p.name for p in study.iterdir())
    assert names == [
        "contact-sheet.png",
        "joy_control.mp4",
        "joy_expressive.mp4",
        "manifest.json",
        "pairs",
        "panic_control.mp4",
        "panic_expressive.mp4",
        "plots",
    ]
    assert sorted(p.name for p in (study / "pairs").iterdir()) == ["joy.mp4", "panic.mp4"]
    pair, _ = read_video(study / "pairs" / "panic.mp4")
    assert pair.size == (640, 240) and pair.frames == 90
    assert main(["study", "verify", str(study), "--allow-short"]) == 0
    for argv, words in (
        (["render", "calm"], "'calm' is not one of the 14 states"),
        (["render", "joy", "--size", "640x481"], "odd"),
        (["render", "joy", "--condition", "both"], "not control or expressive"),
        (["render", "joy", "--chromium", str(tmp_path / "none")], "not an executable"),
        (["study", "render", "--states", "joy,calm"], "'calm'"),
        (["study", "frobnicate"], "invalid choice"),
    ):
        assert main(argv) == 2, argv
        assert words in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_rasterisers(renderer, chromium, standin, tmp_path, monkeypatch):
    """llvmpipe by default, SwiftShader on request, each checked by asking the browser; a
    browser that does not give the rasteriser asked for is an error, not other pixels."""
    assert "llvmpipe" in renderer.browser.renderer
    job = Job("anger", "expressive", tmp_path / "anger_expressive.mp4", (160, 120), seconds=1.0)
    with RenderSession(chromium, standin, gl="swiftshader") as other:
        assert "SwiftShader" in other.browser.renderer
        [result] = other.render([job])
    assert result.frames == 30 and read_video(job.path)[0].frames == 30
    flags, _ = browser.GL["swiftshader"]
    monkeypatch.setitem(browser.GL, "llvmpipe", (flags, "llvmpipe"))  # as if Mesa's EGL were missing
    with pytest.raises(RenderError, match=r"WebGL is '.*SwiftShader.*', not llvmpipe") as info:
        RenderSession(chromium, standin)
    assert "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri" in str(info.value)
    assert "--gl swiftshader" in str(info.value)


def test_each_state_has_its_own_idle_motion(renderer, tmp_path):
    """Panic's control and fear's are the same face and the same neutral breathing for 6 s: only
    their idle motion (seeded per state) tells them apart; a state's two videos share theirs."""

    def job(name, condition, seed=0):
        return Job(
            name,
            condition,
            tmp_path / f"{seed}" / f"{name}_{condition}.mp4",
            (160, 120),
            seconds=1.0,
            seed=seed,
        )

    def seed(*args):
        return job(*args).stage_options()["seed"]

    assert seed("panic", "control") == seed("panic", "expressive")
    assert seed("panic", "control") != seed("fear", "control")
    assert seed("panic", "control", 1) != seed("panic", "control")
    panic, fear = renderer.render([job("panic", "control"), job("fear", "control")])
    assert panic.frames_digest != fear.frames_digest
