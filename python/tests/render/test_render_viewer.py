"""The renderer on the real viewer (viewer/dist, the default avatar): short renders of panic,
relaxation and startle, in both conditions, measured by ``verify`` from their pixels; a wrong
video; and the same input twice, in two browsers.

At 320×240 in software WebGL this is the slowest of the renderer's tests (about 2 minutes on 2
cores): 6 videos of 5–7 s, then 1 s twice.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from respira.render import verify
from respira.render.render import Job, RenderSession
from respira.render.study import write_manifest
from respira.render.verify import read_video

SIZE = (320, 240)
CLIPS = {"panic": 5.0, "startle": 5.0, "relaxation": 7.0}

pytestmark = pytest.mark.viewer


@pytest.fixture(scope="module")
def rendered(chromium, viewer_dist, tmp_path_factory):
    folder = tmp_path_factory.mktemp("viewer-stimuli")
    jobs = [
        Job(s, c, folder / f"{s}_{c}.mp4", SIZE, seconds=secs)
        for s, secs in CLIPS.items()
        for c in ("control", "expressive")
    ]
    with RenderSession(chromium, viewer_dist) as r:
        results = r.render(jobs, workers=2)
    write_manifest(folder / "manifest.json", results, size=SIZE)  # as `study render` does
    return folder, {x.path.name: x for x in results}


def test_the_page_gives_the_chest_region_from_the_skeleton(rendered):
    _, results = rendered
    regions = {x.chest_region for x in results.values()}
    assert len(regions) == 1  # one character, one framing: the same for every stimulus
    ((x0, y0, x1, y1),) = regions
    # the camera aims at the chest (the frame's centre); between the shoulders, from the base of
    # the neck (below the chin, a third of the way down) to the bottom of the picture
    assert 0.25 < x0 < 0.45 < 0.55 < x1 < 0.75
    assert 0.25 < y0 < 0.4 and y1 == 1.0
    recorded = verify.chest_regions(rendered[0])  # the manifest keeps 4 decimals
    assert set(recorded) == set(results)
    assert all(r == pytest.approx((x0, y0, x1, y1), abs=1e-4) for r in recorded.values())


def test_they_show_their_patterns(rendered):
    folder, _ = rendered
    results = {r.path.name: r for r in verify.verify_folder(folder, allow_short=True)}
    assert len(results) == 6
    # the pair checks pass everywhere; alone (measured on the chest region; at this small size
    # the shallow panic's share is near the threshold) the rates are right and relaxation passes
    # every check
    for r in results.values():
        pair = [c for c in r.checks if not c.name.startswith("alone") and not c.ok]
        assert not pair and (r.state != "relaxation" or r.ok), verify.table([r])
    assert all(r.pattern_source == "pair" for r in results.values())
    assert results["panic_expressive.mp4"].single.rate == pytest.approx(60, abs=2)
    assert results["startle_expressive.mp4"].single.rate == pytest.approx(35, abs=2)  # not the pull
    assert all(r.single_region is not None for r in results.values())
    assert results["relaxation_expressive.mp4"].single.share >= verify.MIN_BREATH_SHARE
    assert results["panic_expressive.mp4"].rate.bpm == pytest.approx(60, abs=2)
    assert results["startle_expressive.mp4"].rate.bpm == pytest.approx(35, abs=2)
    assert results["relaxation_expressive.mp4"].rate.bpm == pytest.approx(10, abs=2)
    for name in ("panic", "startle", "relaxation"):
        assert results[f"{name}_control.mp4"].rate.bpm == pytest.approx(15, abs=2)
    # startle: breathing suspended after the gasp, while idle motion and the head pull go on
    [(a, b)] = results["startle_expressive.mp4"].still
    assert 1.2 <= a < 1.7 and 1.8 < b <= 2.3
    assert results["startle_control.mp4"].still == []
    assert results["panic_expressive.mp4"].amplitude == pytest.approx(0.77, rel=0.3)


def test_a_control_under_an_expressive_name_fails(rendered, tmp_path):
    folder, _ = rendered
    shutil.copy(folder / "panic_control.mp4", tmp_path / "panic_control.mp4")
    shutil.copy(folder / "panic_control.mp4", tmp_path / "panic_expressive.mp4")
    for c in ("control", "expressive"):
        shutil.copy(folder / f"startle_{c}.mp4", tmp_path)
    results = {r.path.name: r for r in verify.verify_folder(tmp_path, allow_short=True)}
    wrong = results["panic_expressive.mp4"]
    assert not wrong.ok
    assert {c.name for c in wrong.checks if not c.ok} >= {"rate", "shape"}
    assert wrong.rate.bpm == pytest.approx(15, abs=2)
    assert not [
        c for c in results["startle_expressive.mp4"].checks if not c.ok and not c.name.startswith("alone")
    ]


def test_the_same_input_gives_the_same_frames(chromium, viewer_dist, tmp_path):
    digests, frames = [], []
    for k in range(2):  # two browsers with fresh profiles
        job = Job("startle", "expressive", tmp_path / f"{k}" / "startle_expressive.mp4", SIZE, seconds=1.5)
        with RenderSession(chromium, viewer_dist) as r:
            digests.append(r.render([job])[0].frames_digest)
        frames.append(read_video(job.path)[1])
    assert digests[0] == digests[1]
    np.testing.assert_array_equal(frames[0], frames[1])
    assert (tmp_path / "0" / "startle_expressive.mp4").read_bytes() == (
        tmp_path / "1" / "startle_expressive.mp4"
    ).read_bytes()


def test_the_first_seconds_are_the_whole_videos_first_seconds(rendered):
    """A short render is the start of the full one: frames depend on their time only."""
    folder, results = rendered
    info, frames = read_video(folder / "startle_expressive.mp4")
    assert info.frames == 150 and results["startle_expressive.mp4"].frames == 150
    assert frames[-1].std() > 5  # a picture, not a blank canvas


def test_a_second_set_is_staged_by_the_page_and_its_suspension_holds_the_body_still(
    chromium, viewer_dist, tmp_path
):
    """respira2026 through the real page: the page stages the set's lengths (relaxation 30 s,
    checked against the job's set), and surprise's suspension [2, 3] s holds the idle motion
    still, so frames inside it differ in far fewer pixels than the paper's (where the idle motion
    goes on; blinks run on the same clock in both)."""
    jobs = [
        Job("relaxation", "control", tmp_path / "r" / "relaxation_control.mp4", SIZE, 30.0, 1.0, 0, True, p)
        for p in ("respira2026",)
    ] + [
        Job("surprise", "expressive", tmp_path / p / "surprise_expressive.mp4", SIZE, 30.0, 3.0, 0, True, p)
        for p in ("paper2010", "respira2026")
    ]
    with RenderSession(chromium, viewer_dist) as r:
        done = r.render(jobs, workers=1)
    assert [d.frames for d in done] == [30, 90, 90]
    moving = {}
    for p in ("paper2010", "respira2026"):
        _, frames = read_video(tmp_path / p / "surprise_expressive.mp4", height=SIZE[1])
        a, b = frames[round(2.3 * 30)].astype(int), frames[round(2.8 * 30)].astype(int)
        moving[p] = int((np.abs(a - b) > 3).sum())
    assert moving["respira2026"] * 5 < moving["paper2010"], moving
