"""Stimulus timelines reproduce the paper's Study -> Conditions numbers, measured from the samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

import respira
from respira.timeline import stimulus as curve

FPS = 600.0  # fine sampling: a sampled extreme is within slope/FPS of the true one
TOL = 2.0 / FPS  # time resolution of a measurement made from samples

# The paper's video lengths (Study -> Conditions), in seconds.
VIDEO = {
    "excitement": 7,
    "relaxation": 14,
    "focus": 6,
    "pain": 7,
    "relief": 7,
    "boredom": 7,
    "anger": 5,
    "fear": 6,
    "panic": 6,
    "disgust": 9,
    "surprise": 10,
    "startle": 6,
    "sadness": 15,
    "joy": 3,
}

# States whose expressive condition is one steady pattern: (rate bpm, low, high).
STEADY = {
    "neutral": (15, 0.05, 0.25),
    "excitement": (40, 0.05, 0.40),
    "relaxation": (10, 0.05, 0.40),
    "focus": (35, 0.05, 0.17),
    "anger": (40, 0.05, 0.40),
    "fear": (40, 0.05, 0.40),
    "panic": (60, 0.05, 0.20),
    "sadness": (11, 0.05, 0.40),
}


# ----- measurements made on the samples only --------------------------------------------------
def minima(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Times of local minima of the sampled curve (the first sample when the curve rises from it)."""
    out = []
    for i in range(len(v) - 1):
        if v[i + 1] > v[i] and (i == 0 or v[i - 1] > v[i]):
            out.append(t[i])
    return np.asarray(out)


def plateaus(t: np.ndarray, v: np.ndarray, min_len: float = 0.1) -> list[tuple[float, float, float]]:
    """(start, end, value) of runs of exactly equal samples lasting at least ``min_len`` s."""
    out = []
    i = 0
    while i < len(v):
        j = i
        while j + 1 < len(v) and abs(v[j + 1] - v[i]) < 1e-12:
            j += 1
        if t[j] - t[i] >= min_len:
            out.append((float(t[i]), float(t[j]), float(v[i])))
        i = j + 1
    return out


def window(tl: curve.Timeline, t0: float, t1: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    keep = (tl.t >= t0 - 1e-12) & (tl.t <= t1 + 1e-12)
    return tl.t[keep], tl.volume[keep]


def sampled_rate(times: np.ndarray) -> float:
    """Breaths per minute from the first to the last of successive minima."""
    assert len(times) >= 2, f"need two minima, got {times}"
    return 60.0 * (len(times) - 1) / (times[-1] - times[0])


def onset_times(tl: curve.Timeline, layer: str | None = None) -> np.ndarray:
    return np.asarray(
        [e.time for e in tl.events if e.type == "inspiration_onset" and (layer is None or e.layer == layer)]
    )


def rate_tolerance(rate: float, span_breaths: int) -> float:
    """The error in bpm of a rate measured over ``span_breaths`` breaths to within TOL seconds."""
    period = 60.0 / rate
    return 60.0 / (span_breaths * period - TOL) * span_breaths - rate


# ----- the steady states -------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(STEADY))
def test_steady_states_rate_and_depth(name):
    rate, lo, hi = STEADY[name]
    tl = curve.timeline(name, fps=FPS)
    mins = minima(tl.t, tl.volume)
    n = len(mins) - 1
    assert n >= 1
    assert sampled_rate(mins) == pytest.approx(rate, abs=rate_tolerance(rate, n))
    assert np.diff(mins) == pytest.approx(60.0 / rate, abs=TOL)
    # the events give the same breaths, exactly
    onsets = onset_times(tl)
    assert np.diff(onsets) == pytest.approx(60.0 / rate, abs=1e-9)
    assert onsets[: len(mins)] == pytest.approx(mins, abs=TOL)
    slope = (hi - lo) / (30.0 / rate)
    assert tl.volume.min() == pytest.approx(lo, abs=slope / FPS + 1e-12)
    assert tl.volume.max() == pytest.approx(hi, abs=slope / FPS + 1e-12)
    assert plateaus(tl.t, tl.volume) == []  # linear I:E 1:1, no pauses


@pytest.mark.parametrize("name", sorted(VIDEO))
def test_default_length_is_the_video(name):
    tl = curve.timeline(name)
    assert tl.seconds == VIDEO[name] == respira.state(name).duration
    assert tl.duration == VIDEO[name]
    assert len(tl) == round(VIDEO[name] * 30) + 1
    assert tl.t[0] == 0.0 and tl.t[-1] == pytest.approx(VIDEO[name], abs=1e-12)
    assert np.diff(tl.t) == pytest.approx(1 / 30, abs=1e-12)
    assert sum(VIDEO.values()) == 108


def test_defaults_outside_the_study():
    assert curve.timeline("neutral").seconds == 10.0
    pattern = respira.load_pattern({"name": "mine", "layers": [{"cycle": {"kind": "linear"}, "rate": 20}]})
    tl = curve.timeline(pattern, fps=10)
    assert tl.name == "mine" and tl.seconds == 10.0 and tl.duration is None and len(tl) == 101
    assert np.diff(onset_times(tl)) == pytest.approx(3.0)
    tl = curve.timeline(pattern, seconds=2.5, fps=4)
    assert len(tl) == 11 and tl.t[-1] == 2.5


# ----- the states with structure -----------------------------------------------------------
def test_pain_one_second_plateau_at_the_top_then_fast_deep():
    tl = curve.timeline("pain", fps=FPS)
    flats = plateaus(tl.t, tl.volume)
    assert len(flats) == 1
    start, end, value = flats[0]
    assert value == pytest.approx(0.40, abs=1e-9)  # at the top of the breath
    assert end - start == pytest.approx(1.0, abs=TOL)
    assert start == pytest.approx(0.75, abs=TOL)  # the end of a 40 bpm inspiration
    t, v = window(tl, end)
    mins = minima(t, v)
    assert mins[0] == pytest.approx(2.5, abs=TOL)  # 0.75 + 1 s pause + 0.75 s expiration
    assert sampled_rate(mins) == pytest.approx(40, abs=rate_tolerance(40, len(mins) - 1))
    assert v.min() == pytest.approx(0.05, abs=1e-3) and v.max() == pytest.approx(0.40, abs=1e-3)
    assert tl.seconds == 7


@pytest.mark.parametrize("name, expiration, rate", [("disgust", 1.5, 15), ("surprise", 1.2, 27)])
def test_suspension_one_second_from_the_event(name, expiration, rate):
    tl = curve.timeline(name, fps=FPS)
    event = respira.state(name).event_time
    assert tl.event_time == event == 2.0
    flats = plateaus(tl.t, tl.volume)
    assert len(flats) == 1
    start, end, value = flats[0]
    assert start == pytest.approx(event, abs=TOL)  # suspended when the event occurs
    assert end - start == pytest.approx(1.0, abs=TOL)  # for 1 second
    assert value == pytest.approx(0.25, abs=1e-9)  # at the top of the neutral breath
    before = tl.volume[(tl.t > event - 0.2) & (tl.t < event - 1e-9)]
    assert np.all(np.diff(before) > 0)  # breathing in until the event
    # then the expiration proceeds, down to 5 % in `expiration` s
    t, v = window(tl, end)
    mins = minima(t, v)
    assert mins[0] == pytest.approx(event + 1.0 + expiration, abs=TOL)
    assert v[0] > v[1]  # expiring right after the suspension
    assert v.min() == pytest.approx(0.05, abs=1e-3)
    # and the rate that follows (surprise: up to 27 bpm; disgust: normal breathing)
    t, v = window(tl, mins[0])
    later = minima(t, v)
    if len(later) >= 2:
        assert sampled_rate(later) == pytest.approx(rate, abs=rate_tolerance(rate, len(later) - 1))
    following = onset_times(tl, "surprise" if name == "surprise" else "neutral")
    following = following[following > event]
    assert np.diff(following) == pytest.approx(60.0 / rate, abs=1e-9)
    assert following[0] == pytest.approx(event + 1.0 + expiration, abs=1e-9)
    assert v.max() == pytest.approx(0.25, abs=1e-3)


def test_surprise_rate_after_the_event_is_27_from_samples():
    tl = curve.timeline("surprise", fps=FPS)
    t, v = window(tl, 4.2)
    mins = minima(t, v)
    assert len(mins) == 3  # 4.2, 6.42, 8.64 within the 10 s video
    assert sampled_rate(mins) == pytest.approx(27, abs=rate_tolerance(27, 2))


def test_startle_quick_rise_after_the_event():
    tl = curve.timeline("startle", fps=FPS)
    event = 1.0
    assert tl.event_time == event == respira.state("startle").event_time
    at = float(np.interp(event, tl.t, tl.volume))
    assert at == pytest.approx(0.15, abs=1e-9)  # in the middle of the first neutral inspiration
    slope = np.diff(tl.volume) * FPS
    neutral_slope = 0.20 / 2.0
    before = slope[(tl.t[1:] <= event)]
    after = slope[(tl.t[1:] > event) & (tl.t[1:] <= event + 0.25)]
    assert before.max() == pytest.approx(neutral_slope, rel=1e-6)
    assert after.min() > 5 * neutral_slope  # a quick inspiration, right away
    reached = tl.t[np.argmax(tl.volume >= 0.35 - 1e-9)]
    assert reached == pytest.approx(event + 0.25, abs=TOL)
    flats = plateaus(tl.t, tl.volume)
    assert len(flats) == 1
    start, end, value = flats[0]
    assert value == pytest.approx(0.35, abs=1e-9) and end - start == pytest.approx(1.0, abs=TOL)
    # then fast (35 bpm) and deep (5-35 %) breathing
    t, v = window(tl, end)
    mins = minima(t, v)
    assert mins[0] == pytest.approx(event + 1.75, abs=TOL)
    assert sampled_rate(mins) == pytest.approx(35, abs=rate_tolerance(35, len(mins) - 1))
    t, v = window(tl, mins[0])
    assert v.min() == pytest.approx(0.05, abs=1e-3) and v.max() == pytest.approx(0.35, abs=2e-3)


@pytest.mark.parametrize("name, peak, top", [("relief", 2.1, 0.72), ("boredom", 2.4, 0.85)])
def test_sigh_and_yawn_deep_inspiration_quick_expiration(name, peak, top):
    tl = curve.timeline(name, fps=FPS)
    i = int(np.argmax(tl.volume))
    assert tl.volume[i] == pytest.approx(top, abs=1e-6)  # a deep inspiration
    assert tl.t[i] == pytest.approx(peak, abs=TOL)
    mins = minima(tl.t, tl.volume)
    back = mins[mins > peak][0]  # the end of the expiration
    held = sum(e - s for s, e, _ in plateaus(tl.t, tl.volume))
    assert back - peak - held < 0.5 * peak  # the expiration is much quicker than the inspiration
    t, v = window(tl, back)
    assert v.max() == pytest.approx(0.25, abs=1e-3)  # then neutral breathing
    assert np.diff(onset_times(tl, "neutral")) == pytest.approx(4.0, abs=1e-9)


def test_yawn_holds_the_air():
    tl = curve.timeline("boredom", fps=FPS)
    ((start, end, value),) = plateaus(tl.t, tl.volume)
    assert value == pytest.approx(0.85, abs=1e-9)
    assert start == pytest.approx(2.4, abs=TOL) and end - start == pytest.approx(0.6, abs=TOL)


def test_joy_inspiration_then_chuckles():
    tl = curve.timeline("joy", fps=FPS)
    assert tl.seconds == 3
    i = int(np.argmax(tl.volume))
    assert tl.t[i] == pytest.approx(0.6, abs=TOL) and tl.volume[i] == pytest.approx(0.55, abs=1e-6)
    t, v = window(tl, 0.6, 2.6)
    falling = np.diff(v) < 0
    drops = int(np.sum(falling[1:] & ~falling[:-1])) + int(falling[0])
    assert drops == 7  # seven convulsive chuckles
    assert v[-1] == pytest.approx(0.05, abs=1e-6)
    # the chuckles convulse the chest as in the study: balance 0.5 drives both targets fully
    mid = (tl.t >= 0.0) & (tl.t <= 2.6)
    assert tl.weights["breathChest"][mid] == pytest.approx(tl.volume[mid], abs=1e-9)
    assert tl.weights["breathBelly"][mid] == pytest.approx(tl.volume[mid], abs=1e-9)
    assert tl.balance[mid] == pytest.approx(0.5)


# ----- conditions, weights, events ---------------------------------------------------------
@pytest.mark.parametrize("name", sorted(VIDEO))
def test_control_is_neutral_with_the_same_length(name):
    ctl = curve.timeline(name, "control", fps=60)
    ref = curve.timeline("neutral", seconds=VIDEO[name], fps=60)
    assert ctl.condition == "control" and ctl.seconds == VIDEO[name]
    assert np.array_equal(ctl.volume, ref.volume)
    assert ctl.events == ref.events
    assert ctl.event_time == respira.state(name).event_time  # the face still reacts to it
    assert ctl.event is None


def test_expressive_differs_from_control_for_every_state():
    for name in VIDEO:
        a = curve.timeline(name, fps=60)
        b = curve.timeline(name, "control", fps=60)
        assert np.max(np.abs(a.volume - b.volume)) > 0.05, name


def test_weights_follow_the_balance():
    tl = curve.timeline("panic", fps=50)
    assert np.array_equal(tl.weights["breathChest"], tl.volume)
    assert np.array_equal(tl.weights["breathBelly"], tl.volume)
    tl = curve.timeline("panic", fps=50, balance=0.75)
    assert tl.weights["breathChest"] == pytest.approx(tl.volume)
    assert tl.weights["breathBelly"] == pytest.approx(0.5 * tl.volume)
    assert set(tl.weights) == set(respira.TARGETS)


@pytest.mark.parametrize("name", ["surprise", "startle", "disgust"])
def test_event_is_applied_at_its_exact_time_whatever_the_frame_rate(name):
    coarse = curve.timeline(name, fps=7.7)  # 2.0 s and 1.0 s fall between samples
    fine = curve.timeline(name, fps=15.4)
    assert fine.volume[::2] == pytest.approx(coarse.volume, abs=1e-9)
    assert [(e.type, e.layer) for e in fine.events] == [(e.type, e.layer) for e in coarse.events]
    assert [e.time for e in fine.events] == pytest.approx([e.time for e in coarse.events], abs=1e-9)
    event = respira.state(name).event_time
    pushed = [e.time for e in coarse.events if e.type == "layer_pushed" and e.time > 0]
    assert pushed[0] == event


def test_event_after_the_end_is_not_applied():
    tl = curve.timeline("surprise", seconds=1.5, fps=30)
    assert all(e.type != "layer_popped" for e in tl.events)
    assert tl.events[-1].time <= 1.5


def test_events_are_in_time_order_and_within_the_timeline():
    for name in ["neutral", *VIDEO]:
        tl = curve.timeline(name, fps=30)
        times = [e.time for e in tl.events]
        assert times == sorted(times)
        assert times[-1] <= tl.seconds + 1e-12


def test_changes_name_the_layer_left_playing():
    tl = curve.timeline("surprise", fps=30)
    changes = tl.changes()
    assert [c.layer for c in changes] == ["neutral", "suspension", "expiration", "surprise"]
    assert [c.time for c in changes] == pytest.approx([0.0, 2.0, 3.0, 4.2], abs=1e-9)


def test_bad_arguments():
    with pytest.raises(respira.UnknownNameError, match=r'^state: "x" is not one of neutral, excitement, '):
        curve.timeline("x")
    with pytest.raises(respira.RespiraError, match="condition"):
        curve.timeline("panic", "later")
    for seconds in (0, -1, 3601, math.nan, math.inf):
        with pytest.raises(respira.RespiraError, match="seconds"):
            curve.timeline("panic", seconds=seconds)
    for fps in (0, -30, 1001, math.nan):
        with pytest.raises(respira.RespiraError, match="fps"):
            curve.timeline("panic", fps=fps)
    with pytest.raises(respira.RespiraError):
        curve.timeline(42)  # type: ignore[arg-type]


def test_csv_and_json_of_a_timeline():
    tl = curve.timeline("focus", fps=10)
    lines = tl.to_csv().splitlines()
    assert lines[0] == "t,volume,breathChest,breathBelly"
    assert len(lines) == 61 + 1
    row = [float(x) for x in lines[10].split(",")]
    assert row == pytest.approx(
        [tl.t[9], tl.volume[9], tl.weights["breathChest"][9], tl.weights["breathBelly"][9]], abs=1e-9
    )
    doc = tl.to_json()
    assert doc["state"] == "focus" and doc["fps"] == 10 and len(doc["samples"]) == 61
    assert doc["samples"][5]["volume"] == tl.volume[5]
