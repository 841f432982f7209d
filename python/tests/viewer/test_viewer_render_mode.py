"""The render mode (docs/render-mode.md): the breathing rate measured from rendered pixels,
deterministic frames, the staging of the study, bad options, screenshots at minimum and maximum
volume (out/screenshots/viewer/)."""

from __future__ import annotations

import numpy as np
import pytest
from viewer_helpers import GRAB, Watched, dominant_rate, png, render_frames


@pytest.fixture(scope="module")
def render_page(chromium, server):
    """One render-mode page for the whole module (stage() starts afresh each time)."""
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
def render(render_page):
    w = render_page
    w.errors.clear()
    w.missing.clear()
    yield w.page
    # the only resource allowed to fail is the model that the bad-option test names on purpose
    assert all("/models/none.glb" in u for u in w.missing), w.missing
    errors = [e for e in w.errors if not (w.missing and "status of 404" in e)]
    assert errors == [], errors


# idle motion off: it moves the chest region too (its sway is 0.06–0.33 Hz), and this measures
# the breathing; test_idle_motion_… shows that idle motion is there and seeded.
@pytest.mark.parametrize(
    ("state", "condition", "seconds", "fps", "expected", "tolerance"),
    [
        ("panic", "expressive", 6, 10, 60, 3),
        ("neutral", "expressive", 16, 5, 15, 2),
        ("panic", "control", 16, 5, 15, 2),
    ],
)
def test_the_chest_breathes_at_the_pattern_rate(render, state, condition, seconds, fps, expected, tolerance):
    times = [i / fps for i in range(int(seconds * fps))]
    frames = render_frames(
        render,
        {"state": state, "condition": condition, "width": 160, "height": 120, "fps": fps, "idle": False},
        times,
    )
    bpm, share, motion = dominant_rate(frames, fps)
    assert motion > 3, f"the chest region hardly changes (std {motion:.2f})"
    assert share > 0.5, f"no dominant rhythm (share {share:.2f} at {bpm:.1f} bpm)"
    assert abs(bpm - expected) <= tolerance, (
        f"{state}/{condition}: {bpm:.2f} breaths/min, expected {expected}"
    )


def test_frames_are_deterministic_and_seekable(render):
    opts = {"state": "joy", "condition": "expressive", "width": 120, "height": 90, "fps": 30, "seed": 7}
    shot = lambda: render.evaluate(GRAB)  # noqa: E731
    staged = render.evaluate("o => respiraRender.stage(o)", opts)
    region = staged.pop("chestRegion")
    assert staged == {"duration": 3, "eventTime": None, "frames": 90, "presets": "paper2010"}
    x0, y0, x1, y1 = region  # between the shoulders, from the base of the neck down
    assert 0.25 < x0 < 0.45 and 0.55 < x1 < 0.75 and 0.25 < y0 < 0.4 and y1 == 1
    render.evaluate("respiraRender.seek(1.2).then(() => respiraRender.frame())")
    a = shot()
    # forwards in frames, backwards, off the grid and back: the same pixels at 1.2 s
    render.evaluate("""async () => { for (let i = 0; i <= 36; i++) await respiraRender.seek(i / 30); }""")
    render.evaluate("respiraRender.frame()")
    assert shot() == a
    render.evaluate(
        "respiraRender.seek(2.5).then(() => respiraRender.seek(0.517)).then(() => respiraRender.seek(1.2))"
        ".then(() => respiraRender.frame())"
    )
    assert shot() == a
    # another stage in between, then the same stimulus again
    render.evaluate("o => respiraRender.stage(o)", {**opts, "state": "anger", "width": 64, "height": 64})
    render.evaluate(
        "o => respiraRender.stage(o).then(() => respiraRender.seek(1.2)).then(() => respiraRender.frame())",
        opts,
    )
    assert shot() == a
    assert render.evaluate("respiraRender.state().time") == 1.2
    # a different time shows something else
    render.evaluate("respiraRender.seek(1.25).then(() => respiraRender.frame())")
    assert shot() != a


def test_idle_motion_is_on_by_default_and_a_function_of_the_seed(render):
    base = {"state": "neutral", "condition": "control", "width": 120, "height": 90, "fps": 10}
    t = [4.0]  # also exercises a seek over many steps
    still = render_frames(render, {**base, "idle": False}, t)[0]
    seven = render_frames(render, {**base, "seed": 7}, t)[0]
    seven_again = render_frames(render, {**base, "seed": 7, "idle": True}, t)[0]
    eight = render_frames(render, {**base, "seed": 8}, t)[0]
    a, b, c, d = (np.asarray(x, dtype=float) for x in (still, seven, seven_again, eight))
    assert np.array_equal(b, c)
    # the calibrated idle motion is subtle (docs/rendering.md): a few hundredths of a grey level on
    # average at 120×90; without it, or with the same seed, the frames are identical (exactly 0)
    assert np.abs(a - b).mean() > 0.01, "idle motion changes nothing"
    assert np.abs(b - d).mean() > 0.01, "the seed changes nothing"
    # at t = 0 idle motion has already a pose (a function of t, not of how long it ran)
    zero = render_frames(render, {**base, "seed": 7}, [0.0, 4.0, 0.0])
    assert zero[0].tobytes() == zero[2].tobytes() and zero[1].tobytes() == seven.tobytes()


def volume_and_face(page, options, times):
    return page.evaluate(
        """async ([o, times]) => {
        await respiraRender.stage(o);
        const out = [];
        for (const t of times) { await respiraRender.seek(t); out.push(respiraRender.state()); }
        return out;
    }""",
        [options, times],
    )


@pytest.mark.parametrize(
    ("state", "unit"), [("relief", "mouthFunnel"), ("boredom", "jawOpen"), ("joy", "mouthSmileLeft")]
)
def test_gesture_faces_follow_the_gesture_in_both_conditions(render, state, unit):
    opts = {"state": state, "condition": "expressive", "width": 32, "height": 32, "fps": 30, "idle": False}
    times = [i / 30 for i in range(0, 150)]
    exp = volume_and_face(render, opts, times)
    ctl = volume_and_face(render, {**opts, "condition": "control"}, times)
    face = np.array([s["weights"].get(unit, 0.0) for s in exp])
    assert face.max() > 0.3 and face[0] == 0.0
    assert np.array_equal(face, [s["weights"].get(unit, 0.0) for s in ctl]), (
        "control: the same face and timing"
    )
    volume = np.array([s["volume"] for s in exp])
    peak = times[int(np.argmax(volume))]
    rising = [i for i in range(1, len(times)) if times[i] < peak]
    # the face comes in with the deep inspiration: it rises while the chest rises
    assert np.corrcoef(face[rising], volume[rising])[0, 1] > 0.9
    assert max(v["volume"] for v in ctl) <= 0.25 + 1e-9  # the control breathes quietly


def test_joy_chuckles_pulse_the_jaw(render):
    times = [i / 60 for i in range(0, 180)]
    states = volume_and_face(
        render,
        {"state": "joy", "condition": "expressive", "width": 32, "height": 32, "fps": 60, "idle": False},
        times,
    )
    jaw = np.array([s["weights"].get("jawOpen", 0.0) for s in states])
    during = jaw[(np.array(times) > 0.6) & (np.array(times) < 2.2)]
    peaks = np.sum((during[1:-1] > during[:-2]) & (during[1:-1] >= during[2:]))
    assert peaks == 7, f"{peaks} jaw pulses, expected one per chuckle (7)"


def test_the_event_happens_at_event_time(render):
    times = [0.5, 0.99, 1.0, 1.1, 1.25, 2.0, 2.5]
    exp = volume_and_face(
        render,
        {"state": "startle", "condition": "expressive", "width": 32, "height": 32, "fps": 25, "idle": False},
        times,
    )
    ctl = volume_and_face(
        render,
        {"state": "startle", "condition": "control", "width": 32, "height": 32, "fps": 25, "idle": False},
        times,
    )
    wide = [s["weights"].get("eyeWideLeft", 0.0) for s in exp]
    assert wide[0] == wide[1] == 0 and wide[3] > 0.5 and wide[4] > 0.9
    assert wide == [s["weights"].get("eyeWideLeft", 0.0) for s in ctl]
    vol = [s["volume"] for s in exp]
    # the gasp: from 0.15 at the event up to 0.35 in 0.25 s, then suspended for 1 s
    assert vol[2] == pytest.approx(0.15) and vol[4] == pytest.approx(0.35) and vol[5] == pytest.approx(0.35)
    assert [s["volume"] for s in ctl][4] == pytest.approx(0.05 + 0.2 * (1.25 / 2))


def test_the_startle_pulls_the_head_back_with_the_gasp(render):
    frames = render_frames(
        render,
        {"state": "startle", "condition": "control", "width": 160, "height": 120, "fps": 25, "idle": False},
        [0.96, 1.0, 1.28, 2.2],
    )
    a = [np.asarray(f.convert("L"), dtype=float) for f in frames]
    head = (slice(0, 40), slice(40, 120))  # the upper part of the frame
    assert np.abs(a[0] - a[1])[head].mean() < 0.05  # no event yet (control breathes slowly)
    assert np.abs(a[1] - a[2])[head].mean() > 1.0  # the head is pulled back
    # the neck only, as the paper says: the chest (the lower half, between the shoulders) hardly
    # moves with it — a tenth of the head's change (the neck's skin at the collar is the rest)
    chest = (slice(60, 120), slice(55, 95))
    assert np.abs(a[1] - a[2])[chest].mean() < 0.1 * np.abs(a[1] - a[2])[head].mean()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            {"state": "calm", "condition": "expressive", "width": 64, "height": 64, "fps": 30},
            'state: "calm" is not one of neutral, excitement',
        ),
        (
            {"state": "joy", "condition": "both", "width": 64, "height": 64, "fps": 30},
            'condition: "both" is not one of',
        ),
        ({"state": "joy", "condition": "control", "width": 8, "height": 64, "fps": 30}, "width: 8 is not"),
        (
            {"state": "joy", "condition": "control", "width": 64, "height": 5000, "fps": 30},
            "height: 5000 is not",
        ),
        ({"state": "joy", "condition": "control", "width": 64, "height": 64, "fps": 500}, "fps: 500 is not"),
        ({"state": "joy", "condition": "control", "width": 64, "height": 64, "fps": 0.5}, "fps: 0.5 is not"),
        ({"state": "joy", "condition": "control", "width": 64.5, "height": 64, "fps": 30}, "width: 64.5"),
        (
            {"state": "joy", "condition": "control", "width": 64, "height": 64, "fps": 30, "seed": -1},
            "seed: -1",
        ),
        (
            {"state": "joy", "condition": "control", "width": 64, "height": 64, "fps": 30, "idle": "yes"},
            'idle: "yes"',
        ),
        ({"state": "joy", "condition": "control", "width": 64, "height": 64}, "fps: missing"),
        (
            {"state": "joy", "condition": "control", "width": 64, "height": 64, "fps": 30, "speed": 2},
            "speed: unknown option",
        ),
        (
            {
                "state": "joy",
                "condition": "control",
                "width": 64,
                "height": 64,
                "fps": 30,
                "model": "/models/none.glb",
            },
            'could not load the model "/models/none.glb": HTTP 404 Not Found',
        ),
    ],
)
def test_bad_options_are_refused_by_name_and_the_page_keeps_working(render, options, message):
    error = render.evaluate("o => respiraRender.stage(o).then(() => 'staged', e => e.message)", options)
    assert message in error, error
    ok = render.evaluate("""() => respiraRender.stage({state: 'panic', condition: 'expressive',
        width: 40, height: 30, fps: 10})
        .then(r => respiraRender.seek(0.5).then(() => respiraRender.frame()).then(() => r))""")
    assert ok.pop("chestRegion") is not None
    assert ok == {"duration": 6, "eventTime": None, "frames": 60, "presets": "paper2010"}


def test_a_model_that_cannot_breathe_is_refused_and_one_that_can_is_staged(render, models, avatar):
    import shutil

    shutil.copy(avatar, models / "copy.glb")
    staged = render.evaluate(
        "o => respiraRender.stage(o)",
        {
            "state": "fear",
            "condition": "expressive",
            "width": 32,
            "height": 32,
            "fps": 10,
            "model": "/models/copy.glb",
        },
    )
    assert staged.pop("chestRegion") is not None
    assert staged == {"duration": 6, "eventTime": None, "frames": 60, "presets": "paper2010"}
    (models / "plain.gltf").write_text(
        '{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"name": "Empty"}]}'
    )
    error = render.evaluate(
        "o => respiraRender.stage(o).then(() => 'staged', e => e.message)",
        {
            "state": "fear",
            "condition": "expressive",
            "width": 32,
            "height": 32,
            "fps": 10,
            "model": "/models/plain.gltf",
        },
    )
    assert error.startswith('respiraRender.stage: model: "plain.gltf" has no breathing morph targets'), error
    assert "respira avatar add-breathing plain.gltf" in error


def test_bad_seeks_are_refused(render):
    render.evaluate(
        "respiraRender.stage({state: 'joy', condition: 'control', width: 32, height: 32, fps: 30})"
    )
    for bad in ("-1", "NaN", "'1'", "1e9"):
        error = render.evaluate(f"respiraRender.seek({bad}).then(() => 'ok', e => e.message)")
        assert error.startswith("respiraRender.seek: t: "), error


def test_screenshots_at_minimum_and_maximum_volume(render, shots):
    # relaxation: 10 breaths/min, 5–40 %: minimum at 0 s, maximum at 3 s
    frames = render_frames(
        render,
        {"state": "relaxation", "condition": "expressive", "width": 640, "height": 480, "fps": 30, "seed": 1},
        [0.0, 3.0],
    )
    frames[0].save(shots / "render-relaxation-volume-min.png")
    frames[1].save(shots / "render-relaxation-volume-max.png")
    a, b = (np.asarray(f.convert("L"), dtype=float) for f in frames)
    assert np.abs(a - b)[120:360, 220:420].mean() > 0.5
    startle = render_frames(
        render,
        {"state": "startle", "condition": "expressive", "width": 640, "height": 480, "fps": 30, "seed": 1},
        [1.3],
    )
    startle[0].save(shots / "render-startle-gasp.png")
    assert png(render.evaluate(GRAB)).size == (640, 480)


def test_a_read_frame_is_the_picture_in_yuv420p(render):
    """frame({read: "yuv420p"}) gives the same picture as the canvas shows, converted to
    BT.709 limited-range yuv420p (Y plane, then U and V), rows top to bottom."""
    w, h = 160, 120
    render.evaluate(
        "o => respiraRender.stage(o)",
        {"state": "fear", "condition": "expressive", "width": w, "height": h, "fps": 30},
    )
    render.evaluate("respiraRender.seek(1.0).then(() => respiraRender.frame())")
    rgb = np.asarray(png(render.evaluate(GRAB)).convert("RGB"), dtype=float) / 255
    data = np.array(
        render.evaluate("respiraRender.frame({read: 'yuv420p'}).then(b => Array.from(b))"), dtype=float
    )
    assert data.shape == (w * h * 3 // 2,)
    kr, kb = 0.2126, 0.0722
    luma = rgb @ np.array([kr, 1 - kr - kb, kb])
    y = data[: w * h].reshape(h, w)
    assert np.abs(y - (16 + 219 * luma)).max() <= 1.0
    block = rgb.reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3))
    block_luma = block @ np.array([kr, 1 - kr - kb, kb])
    u = data[w * h : w * h * 5 // 4].reshape(h // 2, w // 2)
    v = data[w * h * 5 // 4 :].reshape(h // 2, w // 2)
    assert np.abs(u - (128 + 224 * (block[..., 2] - block_luma) / (2 * (1 - kb)))).max() <= 1.5
    assert np.abs(v - (128 + 224 * (block[..., 0] - block_luma) / (2 * (1 - kr)))).max() <= 1.5
    assert y.std() > 10 and np.ptp(v) > 10  # a picture with a face in it, not a blank frame


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ("{read: 'rgb'}", 'read: "rgb" is not "yuv420p"'),
        ("{read: 'yuv420p', present: true}", "cannot be combined"),
        ("{present: 1}", "present: 1 is not true or false"),
        ("{fast: true}", "fast: unknown option"),
        ("'now'", 'options: "now" is not an object'),
    ],
)
def test_bad_frame_options(render, options, words):
    render.evaluate(
        "o => respiraRender.stage(o)",
        {"state": "joy", "condition": "control", "width": 64, "height": 48, "fps": 30},
    )
    message = render.evaluate(f"respiraRender.frame({options}).then(() => null, e => e.message)")
    assert message is not None and words in message and message.startswith("respiraRender.frame: ")


def test_a_vrm_whose_breathing_targets_are_expressions_still_breathes(render, models, avatar):
    """add-breathing registers breathChest/breathBelly as VRM expressions (for VRM apps); three-vrm's
    expression update must not set them back to 0 after the breathing is written."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "avatar"))
    import humanoids

    from respira.avatar.addbreathing import add_breathing
    from respira.avatar.gltf import load

    vrm = humanoids.vrm1(avatar, models / "expressions.vrm", face_targets=False)  # as VRoid's
    add_breathing(vrm, models / "expressions-breathing.vrm")
    custom = load(models / "expressions-breathing.vrm").json["extensions"]["VRMC_vrm"]["expressions"][
        "custom"
    ]
    assert {"breathChest", "breathBelly"} <= set(custom)
    options = {"state": "relaxation", "condition": "expressive", "width": 160, "height": 120, "fps": 10}
    frames = render_frames(
        render, {**options, "idle": False, "model": "/models/expressions-breathing.vrm"}, [0, 2.4]
    )
    a, b = (np.asarray(f.convert("L"), dtype=float) for f in frames)
    chest = (slice(40, 120), slice(50, 110))
    assert np.abs(a - b)[chest].mean() > 0.5  # the chest moved from 5 % to 40 % of its volume
