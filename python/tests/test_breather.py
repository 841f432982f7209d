"""The breather against hand-computed expectations (spec/MODEL.md §3–§6)."""

from __future__ import annotations

import math

import pytest

import respira
from respira import Breather, CommandError, load_layer, load_pattern

NEUTRAL = {"layers": [{"name": "quiet", "cycle": {"kind": "linear"}, "rate": 15, "depth": [0.05, 0.25]}]}


def neutral() -> Breather:
    return Breather(load_pattern(NEUTRAL))


def advance(b: Breather, seconds: float, dt: float = 1 / 64) -> None:
    n = round(seconds / dt)
    for _ in range(n):
        b.update(dt)


def types(events) -> list[str]:
    return [e.type for e in events]


def test_neutral_linear_cycle_follows_the_triangle():
    b = neutral()
    for t, v in [(0.5, 0.1), (1.0, 0.15), (2.0, 0.25), (3.0, 0.15), (4.0, 0.05), (5.0, 0.15)]:
        advance(b, t - b.time)
        assert b.time == pytest.approx(t)
        assert b.volume() == pytest.approx(v, abs=1e-12)
        assert b.weights() == pytest.approx({"breathChest": v, "breathBelly": v})


def test_events_of_one_cycle_and_their_exact_times():
    b = neutral()
    b.update(1.3)
    b.update(3.0)
    ev = b.drain_events()
    assert [(e.time, e.type, e.layer, e.completed) for e in ev] == [
        (0.0, "layer_pushed", "quiet", 0),
        (0.0, "inspiration_onset", "quiet", 0),
        (2.0, "inspiration_peak", "quiet", 0),
        (4.0, "cycle_end", "quiet", 1),
        (4.0, "inspiration_onset", "quiet", 1),
    ]
    assert b.drain_events() == []


def test_relative_keyframes_are_time_warped_to_the_rate_and_absolute_ones_set_it():
    frames = [{"time": 0, "volume": 0.1}, {"time": 0.25, "volume": 0.5}, {"time": 1, "volume": 0.1}]
    rel = Breather(
        load_pattern({"layers": [{"cycle": {"kind": "keyframe", "keyframes": frames}, "rate": 30}]})
    )
    rel.update(0.5)  # 30 bpm → 2 s cycle; τ = 0.25 at 0.5 s
    assert rel.volume() == pytest.approx(0.5)
    secs = [{"time": 0, "volume": 0.1}, {"time": 0.5, "volume": 0.5}, {"time": 3, "volume": 0.1}]
    ab = Breather(
        load_pattern({"layers": [{"cycle": {"kind": "keyframe", "domain": "absolute", "keyframes": secs}}]})
    )
    ab.update(3.0)
    assert [e.time for e in ab.drain_events() if e.type == "cycle_end"] == [3.0]
    ab.update(0.5)
    assert ab.volume() == pytest.approx(0.5)


def test_post_inspiratory_pause_holds_the_peak_and_lengthens_the_cycle():
    pain = Breather(respira.affect("pain"))  # 40 bpm: T = 1.5 s, I = 0.75 s, pause 1 s
    samples = {}
    for t in (0.75, 1.0, 1.5, 1.75, 2.125, 2.5):
        pain.update(t - pain.time)
        samples[t] = pain.volume()
    assert samples[0.75] == samples[1.0] == samples[1.5] == samples[1.75] == pytest.approx(0.40)
    assert samples[2.125] == pytest.approx(0.225)
    assert samples[2.5] == pytest.approx(0.05)
    ends = [e.time for e in pain.drain_events() if e.type == "cycle_end"]
    assert ends == [2.5]
    pain.update(1.5)  # then plain 40 bpm
    assert [e.time for e in pain.drain_events() if e.type == "cycle_end"] == [4.0]


def test_ie_ratio_moves_the_peak():
    b = Breather(load_pattern({"layers": [{"cycle": {"kind": "linear", "ie_ratio": 0.5}, "rate": 20}]}))
    b.update(1.0)  # 3 s cycle, inspiration 1 s
    assert b.volume() == pytest.approx(0.25)
    assert [e.time for e in b.drain_events() if e.type == "inspiration_peak"] == [1.0]


def test_repetitions_are_counted_and_the_layer_below_resumes_at_its_cycle_start():
    b = neutral()
    fast = load_layer(
        {"name": "fast", "cycle": {"kind": "linear"}, "rate": 60, "depth": [0.05, 0.2], "repeat": 3}
    )
    b.push(fast)  # at the end of the neutral cycle (t = 4)
    b.update(3.0)
    assert b.layers == ["quiet"]
    b.update(1.0)
    assert b.layers == ["fast", "quiet"]
    b.update(3.0)
    ev = b.drain_events()
    fast_ends = [e for e in ev if e.type == "cycle_end" and e.layer == "fast"]
    assert [e.time for e in fast_ends] == [5.0, 6.0, 7.0]
    assert [e.completed for e in fast_ends] == [1, 2, 3]
    popped = [e for e in ev if e.type == "layer_popped"]
    assert [(e.time, e.layer, e.completed) for e in popped] == [(7.0, "fast", 3)]
    assert b.layers == ["quiet"]
    assert (7.0, "inspiration_onset", "quiet") in [(e.time, e.type, e.layer) for e in ev]
    b.update(1.0)
    assert b.volume() == pytest.approx(0.15)  # quiet restarted at 7 s


def test_order_of_events_at_one_boundary():
    b = neutral()
    b.push(load_layer({"name": "one", "cycle": {"kind": "linear"}, "rate": 30, "repeat": 1}))
    b.update(4.0)
    b.drain_events()
    b.push(load_layer({"name": "two", "cycle": {"kind": "linear"}, "rate": 30, "repeat": 1}))
    b.update(2.0)
    ev = [(e.type, e.layer) for e in b.drain_events() if e.time == 6.0]
    assert ev == [
        ("cycle_end", "one"),
        ("layer_popped", "one"),
        ("layer_pushed", "two"),
        ("inspiration_onset", "two"),
    ]


def test_immediate_push_starts_from_the_current_volume():
    b = neutral()
    b.update(1.0)  # 0.15, inspiring
    deep = load_layer({"name": "deep", "cycle": {"kind": "linear"}, "rate": 30, "depth": [0.05, 0.45]})
    b.push(deep, "immediate")
    assert b.volume() == pytest.approx(0.15)
    b.update(0.5)  # halfway through deep's 1 s inspiration: lerp(0.15, 0.45, 0.5)
    assert b.volume() == pytest.approx(0.30)
    b.update(0.5)
    assert b.volume() == pytest.approx(0.45)
    b.update(0.5)  # the anchor is gone: plain expiration
    assert b.volume() == pytest.approx(0.25)


def test_suspension_holds_the_volume_then_breathing_resumes_from_it():
    b = neutral()
    b.update(3.0)  # expiring, 0.15
    b.suspend(1.0)
    b.update(0.5)
    assert b.volume() == pytest.approx(0.15)
    b.update(0.5)
    assert b.layers == ["quiet"]
    assert b.volume() == pytest.approx(0.15)  # resumed at its cycle start, anchored
    b.update(1.0)  # τ_1 = 0.5: lerp(0.15, 0.25, 0.5)
    assert b.volume() == pytest.approx(0.20)


@pytest.mark.parametrize("at, expect_rise", [(1.0, True), (3.0, True)])
def test_startle_rises_quickly_from_wherever_the_breath_is(at, expect_rise):
    b = neutral()
    b.update(at)
    v0 = b.volume()
    b.gesture("startle")
    b.update(0.125)
    assert b.volume() == pytest.approx((v0 + 0.35) / 2)
    b.update(0.125 + 0.5)  # in the 1 s suspension after the peak
    assert b.volume() == pytest.approx(0.35)


def test_immediate_rate_change_keeps_the_phase_and_the_volume():
    b = neutral()
    b.update(1.0)  # τ = 0.25, volume 0.15
    b.set_rate(30, "immediate")  # 2 s cycle: τ = 0.25 ↔ local 0.5 s
    assert b.volume() == pytest.approx(0.15)
    b.update(0.5)
    assert b.volume() == pytest.approx(0.25)
    b.update(1.0)
    assert [e.time for e in b.drain_events() if e.type == "cycle_end"] == [pytest.approx(2.5)]


def test_rate_change_at_cycle_end_waits_for_the_next_cycle():
    b = neutral()
    b.update(1.0)
    b.set_rate(30)
    b.update(3.0)  # the 4 s cycle is unchanged
    assert [e.time for e in b.drain_events() if e.type == "cycle_end"] == [4.0]
    b.update(2.0)
    assert [e.time for e in b.drain_events() if e.type == "cycle_end"] == [6.0]


def test_depth_glides_when_changed_immediately():
    b = neutral()
    b.update(2.0)  # peak 0.25
    b.set_depth(0.05, 0.45, "immediate", ramp=1.0)
    assert b.volume() == pytest.approx(0.25)
    b.update(0.5)  # τ = 0.625 → shape 0.75; hi = 0.25 + 0.2 * smoothstep(0.5) = 0.35
    assert b.volume() == pytest.approx(0.05 + 0.30 * 0.75)


def test_balance_follows_the_layer_and_glides_back():
    b = neutral()
    b.update(4.0)
    belly = load_layer(
        {"name": "belly laugh", "cycle": {"kind": "linear"}, "rate": 60, "repeat": 3, "balance": 0.3}
    )
    b.push(belly, "immediate")  # balance 0.3 while it plays
    assert b.balance() == pytest.approx(0.5)
    b.update(1.0)
    assert b.balance() == pytest.approx(0.3)
    w = b.weights()
    assert w["breathChest"] == pytest.approx(0.6 * b.volume())
    assert w["breathBelly"] == pytest.approx(b.volume())
    b.update(3.0)  # it ended at 7 s; back to 0.5 over 1 s
    assert b.layers == ["quiet"]
    assert b.balance() == pytest.approx(0.5)


def test_set_pattern_immediately_replaces_the_stack_without_a_jump():
    b = neutral()
    b.update(1.0)
    b.set_pattern(respira.affect("panic"), "immediate")
    assert b.volume() == pytest.approx(0.15)
    ev = b.drain_events()
    assert types(ev[-3:]) == ["layer_popped", "layer_pushed", "inspiration_onset"]
    b.update(0.5)
    assert b.volume() == pytest.approx(0.20)  # panic's peak, 0.5 s in


def test_queued_pop_removes_the_layer_that_was_on_top():
    b = neutral()
    b.push(
        load_layer({"name": "deep", "cycle": {"kind": "linear"}, "rate": 30, "repeat": "infinite"}),
        "immediate",
    )
    b.pop()
    b.update(1.0)
    assert b.layers == ["deep", "quiet"]
    b.update(1.0)
    assert b.layers == ["quiet"]
    with pytest.raises(CommandError, match="base layer cannot be popped"):
        b.pop("immediate")


def test_refused_commands_change_nothing():
    b = neutral()
    b.update(1.25)
    before = b.state()
    for bad in (
        lambda: b.set_rate(0),
        lambda: b.set_rate(math.nan),
        lambda: b.set_rate(200),
        lambda: b.set_depth(0.3, 0.2),
        lambda: b.push([]),
        lambda: b.pop(),
        lambda: b.gesture("sneeze"),
        lambda: b.suspend(0),
        lambda: b.update(-1),
        lambda: b.update(math.inf),
        lambda: b.set_pattern("panic"),
        lambda: b.push(load_layer({"cycle": {"kind": "hold", "duration": 1}}), "later"),
    ):
        with pytest.raises(respira.RespiraError):
            bad()
    assert b.state() == before
    assert (
        str(pytest.raises(CommandError, b.set_rate, 200).value) == "rate: 200 is outside [1, 120] breaths/min"
    )
    assert (
        str(pytest.raises(respira.UnknownNameError, b.gesture, "sneeze").value)
        == 'gesture: "sneeze" is not one of laugh, sigh, startle, yawn'
    )


def test_irregularity_is_seeded_and_reproducible():
    raw = {"layers": [{"cycle": {"kind": "sine"}, "rate": 20, "irregularity": 0.3}]}

    def ends(seed):
        b = Breather(load_pattern(raw), seed=seed)
        b.update(30.0)
        return [e.time for e in b.drain_events() if e.type == "cycle_end"]

    assert ends(7) == ends(7)
    assert ends(7) != ends(8)
    times = ends(7)
    periods = [b - a for a, b in zip([0.0] + times[:-1], times, strict=True)]
    assert all(3.0 * 0.7 - 1e-9 <= p <= 3.0 * 1.3 + 1e-9 for p in periods)
    assert max(periods) - min(periods) > 0.3


def test_unknown_state_lists_the_valid_ones():
    with pytest.raises(respira.UnknownNameError) as info:
        respira.affect("glee")
    assert str(info.value).startswith('state: "glee" is not one of neutral, excitement, relaxation')


def test_queued_pushes_count_towards_the_stack_limit():
    b = neutral()
    one = load_layer({"cycle": {"kind": "linear"}, "rate": 60})
    for _ in range(63):
        b.push(one)  # 1 + 63 = 64 once they apply
    with pytest.raises(CommandError, match="the stack holds at most 64 layers"):
        b.push(one)
    b.update(4.0)
    assert len(b.layers) == 64
    b.set_pattern(respira.neutral(), "immediate")
    for _ in range(64):
        b.set_pattern(respira.neutral())
    with pytest.raises(CommandError, match=r"^set_pattern: 64 commands already wait for the cycle end$"):
        b.set_pattern(respira.neutral())


def test_odd_arguments_get_messages_not_crashes():
    b = neutral()
    for call, message in [
        (lambda: b.update(True), "dt: true is outside [0, 3600] s"),
        (lambda: b.set_rate(10**400), "rate: Infinity is not a finite number"),
        (lambda: b.gesture(["sigh"]), 'gesture: ["sigh"] is not one of laugh, sigh, startle, yawn'),
        (
            lambda: respira.affect(["panic"]),
            'state: ["panic"] is not one of neutral, excitement, relaxation, focus, pain, relief, boredom, '
            "anger, fear, panic, disgust, surprise, startle, sadness, joy",
        ),
        (lambda: respira.Layer("sine"), 'cycle: "sine" is not a Cycle'),
    ]:
        with pytest.raises(respira.RespiraError) as info:
            call()
        assert str(info.value).splitlines()[0] == message
