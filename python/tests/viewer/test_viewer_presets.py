"""The viewer's preset sets (issue 17, part 3): the render mode stages a stimulus of either set
(`stage({presets})`, default paper2010; an unknown name is refused by name), the stimulus's
length follows the set (relaxation 30 s in respira2026) and the chest breathes its rate; in
respira2026's surprise the staging pauses idle motion during the suspension — the joints the
page writes (``respiraRender.state().joints``) stand still there and move outside it, and the
whole picture stands still (blinks aside), while paper2010's keep moving; the live page takes
``?presets=`` and the panel's choice. Screenshots: out/screenshots/viewer/presets-*.png."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from viewer_helpers import Watched, dominant_rate, render_frames

SETS = ["paper2010", "respira2026"]


@pytest.fixture(scope="module")
def presets_page(chromium, server):
    context = chromium.new_context(viewport={"width": 640, "height": 480})
    page = context.new_page()
    page.set_default_timeout(60_000)
    w = Watched(page)
    page.goto(server.url + "?mode=render")
    page.wait_for_function("window.respiraRender !== undefined")
    page.evaluate("respiraRender.ready")
    yield w
    context.close()


@pytest.fixture
def render(presets_page):
    w = presets_page
    w.errors.clear()
    yield w.page
    assert w.errors == [], w.errors


def states_at(page, options: dict, times) -> list[dict]:
    return page.evaluate(
        """async ([o, times]) => {
        await respiraRender.stage(o);
        const out = [];
        for (const t of times) { await respiraRender.seek(t); out.push(respiraRender.state()); }
        return out;
    }""",
        [options, list(times)],
    )


def joint_rows(states: list[dict]) -> np.ndarray:
    """One row per sample: every joint angle (radians) and finger curl, in a fixed order."""
    keys = sorted(states[0]["joints"])
    rows = []
    for s in states:
        row = []
        for k in keys:
            v = s["joints"][k]
            row.extend(v if isinstance(v, list) else [v])
        rows.append(row)
    return np.array(rows)


def degrees_per_second(rows: np.ndarray, times: np.ndarray) -> float:
    """The idle motion's speed: Σ over channels of |Δangle|, per second, in degrees."""
    if len(rows) < 2:
        return 0.0
    return float(np.abs(np.diff(rows, axis=0)).sum() / (times[-1] - times[0]) * 180 / math.pi)


def test_stage_names_the_set_and_the_length_follows_it(render):
    base = {"state": "relaxation", "condition": "expressive", "width": 32, "height": 32, "fps": 10}
    default = render.evaluate("o => respiraRender.stage(o)", base)
    assert (default["duration"], default["frames"], default["presets"]) == (14, 140, "paper2010")
    for condition in ("expressive", "control"):
        new = render.evaluate(
            "o => respiraRender.stage(o)", {**base, "condition": condition, "presets": "respira2026"}
        )
        assert (new["duration"], new["frames"], new["presets"]) == (30, 300, "respira2026")
    # the other states keep their lengths unless the set changes them (sadness: 24 s)
    for state, lengths in {"surprise": (10, 10), "sadness": (15, 24), "joy": (3, 3)}.items():
        got = [
            render.evaluate("o => respiraRender.stage(o)", {**base, "state": state, "presets": p})["duration"]
            for p in SETS
        ]
        assert tuple(got) == lengths, state


def test_respira2026_relaxation_breathes_8_a_minute_for_30_s(render, shots):
    fps = 5
    options = {
        "state": "relaxation",
        "condition": "expressive",
        "width": 160,
        "height": 120,
        "fps": fps,
        "idle": False,
        "presets": "respira2026",
    }
    times = [i / fps for i in range(30 * fps)]
    frames = render_frames(render, options, times)
    bpm, share, motion = dominant_rate(frames, fps)
    assert motion > 3 and share > 0.5, (bpm, share, motion)
    assert abs(bpm - 8) <= 1, f"{bpm:.2f} breaths/min, expected 8"
    # the volume: four breaths of 5–40 % in the 30 s (the paper's: 10/min, 5–40 %, 14 s)
    vol = [s["volume"] for s in states_at(render, options, [i / 4 for i in range(120)])]
    assert max(vol) == pytest.approx(0.40, abs=0.01) and min(vol) == pytest.approx(0.05, abs=0.01)
    ups = sum(1 for a, b in zip(vol, vol[1:], strict=False) if a < 0.225 <= b)
    assert ups == 4


def test_surprise_pauses_idle_motion_during_the_suspension_in_respira2026(render):
    fps = 30
    times = np.array([i / fps for i in range(0, 5 * fps + 1)])
    base = {"state": "surprise", "condition": "expressive", "width": 32, "height": 32, "fps": fps, "seed": 3}
    speeds = {}
    for presets in SETS:
        rows = joint_rows(states_at(render, {**base, "presets": presets}, times))
        assert rows.shape[1] == 8 * 3 + 2  # eight joints and two finger curls
        inside = (times >= 2.0) & (times <= 3.0)
        before = times <= 1.8
        after = times >= 3.2
        speeds[presets] = {
            "before": degrees_per_second(rows[before], times[before]),
            "inside": degrees_per_second(rows[inside], times[inside]),
            "after": degrees_per_second(rows[after], times[after]),
        }
        spread = np.ptp(rows[inside], axis=0).max()
        if presets == "respira2026":
            assert spread < 1e-12, f"the idle joints move by {spread} rad during the suspension"
        else:
            assert spread > 1e-3, "paper2010's idle motion goes on through the suspension"
        # outside the suspension the joints move in both sets, and by the same motion before it
        assert np.ptp(rows[before], axis=0).max() > 1e-3 and np.ptp(rows[after], axis=0).max() > 1e-3
        # no jump anywhere: the largest step per frame is that of the free motion
        assert np.abs(np.diff(rows, axis=0)).max() < 0.01
    assert speeds["respira2026"]["before"] == pytest.approx(speeds["paper2010"]["before"], rel=0.05)
    assert speeds["respira2026"]["inside"] == 0
    assert speeds["paper2010"]["inside"] > 0.5 * speeds["paper2010"]["before"]
    print("idle motion, degrees/s (Σ over 26 channels):", speeds)
    # the control condition keeps its idle motion (no suspension to hide)
    ctl = joint_rows(states_at(render, {**base, "condition": "control", "presets": "respira2026"}, times))
    assert np.ptp(ctl[(times >= 2.0) & (times <= 3.0)], axis=0).max() > 1e-3


def test_the_whole_picture_stands_still_during_the_suspension(render, shots):
    """Breathing suspended, the face held, idle motion paused: frames 0.5 s apart inside the
    suspension are the same pixels (a seed without a blink there); in paper2010 they are not."""
    base = {"state": "surprise", "condition": "expressive", "width": 320, "height": 240, "fps": 30}
    seed = next(
        s
        for s in range(50)
        if all(
            st["weights"].get("eyeBlinkLeft", 0) == 0
            for st in states_at(render, {**base, "seed": s, "presets": "respira2026"}, [2.4, 2.6, 2.8, 2.95])
        )
    )
    same = {}
    for presets in SETS:
        frames = render_frames(render, {**base, "seed": seed, "presets": presets}, [1.5, 2.45, 2.95, 3.6])
        a = [np.asarray(f.convert("L"), dtype=float) for f in frames]
        same[presets] = np.abs(a[1] - a[2]).mean()
        assert np.abs(a[0] - a[3]).mean() > 0  # the breathing and the sway move before and after
        if presets == "respira2026":
            frames[1].save(shots / "presets-respira2026-surprise-suspension.png")
            frames[3].save(shots / "presets-respira2026-surprise-after.png")
    assert same["respira2026"] == 0, same
    assert same["paper2010"] > 0.001, same


def test_an_unknown_set_is_refused_and_the_page_keeps_working(render):
    base = {"state": "joy", "condition": "control", "width": 32, "height": 32, "fps": 10}
    for bad, shown in (("respira2025", '"respira2025"'), ("", '""'), (7, "7")):
        error = render.evaluate(
            "o => respiraRender.stage(o).then(() => 'staged', e => e.message)", {**base, "presets": bad}
        )
        assert error == f"respiraRender.stage: presets: {shown} is not one of paper2010, respira2026"
    staged = render.evaluate("o => respiraRender.stage(o)", {**base, "presets": "respira2026"})
    assert staged["presets"] == "respira2026" and staged["duration"] == 3


# ----- the live page ----------------------------------------------------------------------------


def live(open_page, server, query: str = ""):
    w = open_page(server.url + query, 1280, 800)
    w.page.wait_for_function("window.respiraViewer !== undefined")
    w.page.evaluate("respiraViewer.ready")
    return w


def controller(page, name: str):
    return page.locator(".lil-controller").filter(
        has=page.locator(".lil-name", has_text=re.compile(f"^{re.escape(name)}$"))
    )


def test_the_live_page_takes_the_set_from_the_url_and_the_panel(open_page, server, shots):
    w = live(open_page, server, "?presets=respira2026&state=relaxation")
    page = w.page
    perf = page.evaluate("respiraViewer.performance()")
    assert (perf["presets"], perf["state"], perf["duration"]) == ("respira2026", "relaxation", 30)
    assert page.locator("#presets-name").inner_text() == "respira2026"
    assert page.locator("#paper").inner_text().startswith("The paper (paper2010): Slow")
    assert "respira2026 changes this state" in page.locator("#change").inner_text()
    select = controller(page, "preset set").locator("select")
    assert select.locator("option").all_inner_texts() == SETS
    assert select.input_value() == "respira2026"
    # the breathing controls show the set's relaxation: 8/min, balance 0.3, I:E 0.6
    for name, value in (
        ("rate (breaths/min)", "8"),
        ("balance (1 chest, 0 belly)", "0.3"),
        ("I:E ratio", "0.6"),
    ):
        assert controller(page, name).locator("input").last.input_value() == value, name
    page.screenshot(path=str(shots / "presets-live-respira2026-relaxation.png"))
    select.select_option("paper2010")
    page.wait_for_function("respiraViewer.performance().presets === 'paper2010'")
    perf = page.evaluate("respiraViewer.performance()")
    assert (perf["state"], perf["duration"]) == ("relaxation", 14)
    assert page.locator("#presets-name").inner_text() == "paper2010"
    assert page.locator("#paper").inner_text().startswith("Slow")
    assert page.locator("#change").is_hidden()
    assert "presets=paper2010" in page.url and "state=relaxation" in page.url
    # a state the set does not change says nothing more
    page.evaluate("respiraViewer.setState('anger', 'expressive', 'respira2026')")
    assert page.evaluate("respiraViewer.performance().presets") == "respira2026"
    assert page.locator("#change").is_hidden()
    error = page.evaluate(
        "() => { try { respiraViewer.setState('joy', 'expressive', 'x'); } catch (e) { return e.message; } }"
    )
    assert error == 'setState: presets: "x" is not one of paper2010, respira2026'
    assert w.errors == []


def test_a_bad_presets_parameter_is_said_and_ignored(open_page, server):
    w = live(open_page, server, "?presets=respira&state=surprise")
    page = w.page
    assert page.evaluate("respiraViewer.performance().presets") == "paper2010"
    assert any(
        'presets: "respira" is not one of paper2010, respira2026; ignored' in m
        for m in page.evaluate("respiraViewer.messages()")
    )
    assert w.errors == []
