"""BreatherBatch: many breathers with numpy, equal to as many Breathers (python/src/respira/batch.py)."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import respira
from respira import AT_CYCLE_END, IMMEDIATE, TARGETS, Breather, BreatherBatch, CommandError, PatternError
from respira.batch import KINDS, _mix32, _noise
from respira.cycle import Cycle
from respira.noise import mix32, noise
from respira.pattern import INFINITE, Layer, Pattern, load_pattern

TOL = 1e-9


# ----- helpers ------------------------------------------------------------------------------
def pattern_of(
    cycle: dict,
    *,
    irregularity: float = 0.0,
    layer_balance: float | None = None,
    balance: float | None = None,
    rate: float | None = None,
) -> Pattern:
    layer: dict = {"name": "crowd", "cycle": cycle, "irregularity": irregularity}
    if layer_balance is not None:
        layer["balance"] = layer_balance
    if rate is not None:
        layer["rate"] = rate
    raw: dict = {"name": "crowd", "layers": [layer]}
    if balance is not None:
        raw["balance"] = balance
    return load_pattern(raw)


KEYFRAMES = [
    {"time": 0, "volume": 0.1},
    {"time": 0.3, "volume": 0.45},
    {"time": 0.4, "volume": 0.4},
    {"time": 0.7, "volume": 0.2},
    {"time": 1, "volume": 0.15},
]


def cycle_of(kind: str, pause_in: float = 0.0, pause_ex: float = 0.0) -> dict:
    raw: dict = {"kind": kind}
    if kind in ("keyframe", "spline"):
        raw["keyframes"] = KEYFRAMES
    if pause_in:
        raw["post_inspiratory_pause"] = pause_in
    if pause_ex:
        raw["post_expiratory_pause"] = pause_ex
    return raw


def twins(pattern: Pattern, n: int, rates, depths, seeds, phases=None, balance: float = 0.5):
    """A batch and the n Breathers it must equal (Breather i advanced by its phase shift)."""
    batch = BreatherBatch(pattern, n, rates=rates, depths=depths, seeds=seeds, phases=phases, balance=balance)
    return batch, breathers_of(pattern, n, rates, depths, seeds, phases, balance)


def breathers_of(pattern: Pattern, n: int, rates, depths, seeds, phases=None, balance: float = 0.5):
    """The n Breathers breathers 0…n−1 of a batch must equal."""
    layer = pattern.layers[0]
    cycle = layer.cycle
    breathers = []
    for i in range(n):
        depth = (float(depths[i][0]), float(depths[i][1]))
        own = dataclasses.replace(layer, rate=float(rates[i]), depth=depth)
        b = Breather(Pattern((own,), balance=pattern.balance), seed=int(seeds[i]), balance=balance)
        if phases is not None and phases[i] > 0:
            period = 60.0 / rates[i]
            if layer.irregularity > 0:
                period *= 1.0 + layer.irregularity * noise(int(seeds[i]), 0, 0, 0)
            b.update(phases[i] * (period + cycle.post_inspiratory_pause + cycle.post_expiratory_pause))
        breathers.append(b)
    return breathers


def assert_same(batch: BreatherBatch, breathers: list[Breather], weights: bool = True) -> None:
    v = batch.volume()
    assert v.shape == (len(breathers),) and v.dtype == np.float64
    expect = np.array([b.volume() for b in breathers])
    np.testing.assert_allclose(v, expect, rtol=0, atol=TOL)
    if weights:
        w = batch.weights()
        assert w.shape == (len(breathers), 2)
        expect_w = np.array([[b.weights()[name] for name in TARGETS] for b in breathers])
        np.testing.assert_allclose(w, expect_w, rtol=0, atol=TOL)


def command_both(batch, breathers, command) -> None:
    kind, sel, args = command
    mask = np.zeros(len(breathers), dtype=bool)
    mask[sel] = True
    if kind == "rate":
        values, transition = args
        batch.set_rate(np.asarray(values), transition, where=mask)
        for j, i in enumerate(sel):
            breathers[i].set_rate(values[j], transition)
    else:
        lows, highs, transition, ramp = args
        batch.set_depth(np.asarray(lows), np.asarray(highs), transition, ramp, where=mask)
        for j, i in enumerate(sel):
            breathers[i].set_depth(lows[j], highs[j], transition, ramp)


# ----- strategies ---------------------------------------------------------------------------
fraction = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def cycles(draw, kind=None, pauses=True):
    kind = kind or draw(st.sampled_from(KINDS))
    raw: dict = {"kind": kind}
    if kind in ("linear", "sine"):
        if draw(st.booleans()):
            raw["ie_ratio"] = draw(st.floats(0.25, 4.0))
    else:
        inner = draw(st.lists(st.floats(0.02, 0.98), max_size=5, unique=True))
        times = [0.0, *sorted(round(x, 3) for x in inner), 1.0]
        times = sorted(set(times))
        volumes = draw(st.lists(fraction, min_size=len(times), max_size=len(times)))
        raw["keyframes"] = [{"time": t, "volume": v} for t, v in zip(times, volumes, strict=True)]
    if pauses and draw(st.booleans()):
        raw["post_inspiratory_pause"] = draw(st.floats(0.0, 1.5))
        raw["post_expiratory_pause"] = draw(st.floats(0.0, 1.5))
    return raw


@st.composite
def depth_pairs(draw, n):
    out = []
    for _ in range(n):
        lo = draw(st.floats(0.0, 0.9))
        hi = draw(st.floats(lo + 0.01, 1.0))
        out.append((lo, hi))
    return out


@st.composite
def commands(draw, n):
    sel = sorted(draw(st.sets(st.integers(0, n - 1), min_size=1, max_size=n)))
    transition = draw(st.sampled_from([AT_CYCLE_END, IMMEDIATE]))
    if draw(st.booleans()):
        rates = draw(st.lists(st.floats(1.0, 120.0), min_size=len(sel), max_size=len(sel)))
        return ("rate", sel, (rates, transition))
    pairs = draw(depth_pairs(len(sel)))
    ramp = draw(st.sampled_from([0.05, 0.5, draw(st.floats(0.05, 5.0))]))  # phases shift time by ≤ 60 s
    return ("depth", sel, ([p[0] for p in pairs], [p[1] for p in pairs], transition, ramp))


@st.composite
def scenarios(draw, phased=False):
    n = draw(st.integers(1, 4))
    cycle = draw(cycles())
    irregularity = 0.0 if draw(st.booleans()) else draw(st.floats(0.0, 0.5))
    layer_balance = draw(st.none() | fraction)
    pattern = pattern_of(
        cycle, irregularity=irregularity, layer_balance=layer_balance, balance=draw(st.none() | fraction)
    )
    rates = draw(st.lists(st.floats(1.0, 120.0), min_size=n, max_size=n))
    depths = draw(depth_pairs(n))
    seeds = draw(st.lists(st.integers(0, 2**32 - 1), min_size=n, max_size=n))
    phases = draw(st.lists(st.floats(0.0, 0.999), min_size=n, max_size=n)) if phased else None
    dt = st.floats(0.0, 0.5) | st.floats(0.0, 30.0) | st.just(0.0)
    steps = draw(st.lists(st.tuples(dt, st.none() | commands(n)), min_size=1, max_size=40))
    return pattern, n, rates, depths, seeds, phases, draw(fraction), steps


# ----- equality with Breathers --------------------------------------------------------------
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_batch_equals_breathers(scenario):
    pattern, n, rates, depths, seeds, _, balance, steps = scenario
    batch, breathers = twins(pattern, n, rates, depths, seeds, balance=balance)
    assert_same(batch, breathers)
    for dt, command in steps:
        if command is not None:
            command_both(batch, breathers, command)
            assert_same(batch, breathers)
        batch.update(dt)
        for b in breathers:
            b.update(dt)
        assert_same(batch, breathers)
        np.testing.assert_allclose(batch.rates, [b.state()["layers"][0]["rate"] for b in breathers])
        np.testing.assert_allclose(
            batch.depths(), [b.state()["layers"][0]["depth"] for b in breathers], rtol=0, atol=TOL
        )


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(phased=True))
def test_phases_equal_breathers_started_there(scenario):
    pattern, n, rates, depths, seeds, phases, balance, steps = scenario
    batch, breathers = twins(pattern, n, rates, depths, seeds, phases, balance=balance)
    assert_same(batch, breathers)
    for dt, command in steps:
        if command is not None:
            command_both(batch, breathers, command)
        batch.update(dt)
        for b in breathers:
            b.update(dt)
        assert_same(batch, breathers)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("irregularity", [0.0, 0.3])
def test_every_kind_over_a_minute_of_frames(kind, irregularity):
    n = 24
    rng = np.random.default_rng(7)
    pattern = pattern_of(cycle_of(kind, 0.4, 0.2), irregularity=irregularity)
    rates = rng.uniform(5, 90, n)
    lows = rng.uniform(0.0, 0.3, n)
    depths = np.stack([lows, lows + rng.uniform(0.05, 0.6, n)], axis=1)
    seeds = rng.integers(0, 2**32, n)
    batch, breathers = twins(pattern, n, rates, depths, seeds)
    for step in range(1500):
        dt = float(rng.choice([1 / 60, 1 / 30, 0.0, rng.uniform(0, 0.2), rng.uniform(0, 3)]))
        if step % 150 == 75:
            command_both(
                batch,
                breathers,
                ("rate", list(range(0, n, 2)), (list(rng.uniform(2, 100, len(range(0, n, 2)))), IMMEDIATE)),
            )
        if step % 150 == 100:
            command_both(
                batch,
                breathers,
                (
                    "rate",
                    list(range(1, n, 3)),
                    (list(rng.uniform(2, 100, len(range(1, n, 3)))), AT_CYCLE_END),
                ),
            )
        if step % 200 == 30:
            sel = list(range(n))
            lo = list(rng.uniform(0.0, 0.3, n))
            hi = [x + 0.3 for x in lo]
            command_both(batch, breathers, ("depth", sel, (lo, hi, IMMEDIATE, 0.8)))
        if step % 200 == 130:
            sel = list(range(0, n, 4))
            lo = list(rng.uniform(0.0, 0.3, len(sel)))
            hi = [x + 0.1 for x in lo]
            command_both(batch, breathers, ("depth", sel, (lo, hi, AT_CYCLE_END, 0.5)))
        batch.update(dt)
        for b in breathers:
            b.update(dt)
        assert_same(batch, breathers)
    assert batch.time > 60.0


@pytest.mark.parametrize("kind", ["keyframe", "spline"])
@pytest.mark.parametrize("knots", [2, 3, 66, 90])  # both interval seeks: comparisons and searchsorted
def test_many_and_few_knots(kind, knots):
    rng = np.random.default_rng(knots)
    times = np.concatenate(
        [[0.0], np.sort(rng.choice(np.arange(1, 1000), knots - 2, replace=False)) / 1000, [1.0]]
    )
    frames = [
        {"time": float(t), "volume": float(v)} for t, v in zip(times, rng.uniform(0, 1, knots), strict=True)
    ]
    pattern = pattern_of({"kind": kind, "keyframes": frames}, irregularity=0.2)
    n = 5
    batch, breathers = twins(pattern, n, rng.uniform(20, 60, n), [(0.1, 0.6)] * n, np.arange(n))
    for _ in range(400):
        dt = float(rng.uniform(0, 0.1))
        batch.update(dt)
        for b in breathers:
            b.update(dt)
        assert_same(batch, breathers)


def test_a_layer_balance_wins_from_the_start_like_a_breathers():
    pattern = pattern_of(cycle_of("sine"), layer_balance=0.2, balance=0.7)
    batch, breathers = twins(pattern, 3, [15, 20, 30], [(0.05, 0.25)] * 3, [0, 1, 2], balance=0.9)
    for _ in range(90):
        np.testing.assert_array_equal(batch.balance(), [b.balance() for b in breathers])
        assert_same(batch, breathers)
        batch.update(1 / 60)
        for b in breathers:
            b.update(1 / 60)
    np.testing.assert_array_equal(batch.balance(), [0.2, 0.2, 0.2])


def test_balance_per_breather_and_pattern_balance():
    pattern = pattern_of(cycle_of("linear"))
    batch = BreatherBatch(pattern, 3, balance=[0.0, 0.5, 1.0])
    batch.update(1.0)
    w = batch.weights()
    v = batch.volume()
    np.testing.assert_allclose(w, np.stack([[0, 1], [1, 1], [1, 0]]) * v[:, None], atol=0)
    # a pattern balance wins over the constructor's, as for Breather
    batch = BreatherBatch(pattern_of(cycle_of("linear"), balance=0.25), 2, balance=[0.0, 1.0])
    np.testing.assert_array_equal(batch.balance(), [0.25, 0.25])


# ----- the batch on its own -----------------------------------------------------------------
def test_phase_is_the_start_position_in_the_cycle():
    phases = np.array([0.0, 0.1, 0.25, 0.5, 0.75, 0.9])
    for kind in KINDS:
        cycle = pattern_of(cycle_of(kind)).layers[0].cycle
        batch = BreatherBatch(pattern_of(cycle_of(kind)), len(phases), depths=(0.1, 0.5), phases=phases)
        expect = [0.1 + 0.4 * cycle(float(p)) for p in phases]
        np.testing.assert_allclose(batch.volume(), expect, atol=1e-12)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(phased=True), st.randoms(use_true_random=False))
def test_frame_rate_independent(scenario, rnd):
    pattern, n, rates, depths, seeds, phases, balance, steps = scenario
    coarse, fine = (
        BreatherBatch(pattern, n, rates=rates, depths=depths, seeds=seeds, phases=phases, balance=balance)
        for _ in range(2)
    )
    for dt, command in steps:
        for batch in (coarse, fine):
            if command is not None:
                kind, sel, args = command
                if kind == "rate":
                    batch.set_rate(args[0], args[1], where=sel)
                else:
                    batch.set_depth(args[0], args[1], args[2], args[3], where=sel)
        coarse.update(dt)
        while coarse.time - fine.time > 1e-3:  # many small random steps to the same time
            fine.update(rnd.uniform(0.0, min(0.25, coarse.time - fine.time)))
        fine.update(max(0.0, coarse.time - fine.time))
        assert fine.time == pytest.approx(coarse.time, abs=1e-12)
        np.testing.assert_allclose(fine.volume(), coarse.volume(), rtol=0, atol=TOL)
        np.testing.assert_allclose(fine.weights(), coarse.weights(), rtol=0, atol=TOL)


def test_one_long_step_wraps_many_cycles_exactly():
    pattern = pattern_of(cycle_of("spline", 0.3, 0.1), irregularity=0.4)
    rates = np.array([120.0, 60.0, 7.0, 1.0])
    seeds = np.arange(4)
    depths = [(0.05, 0.25)] * 4
    steps, breathers = twins(pattern, 4, rates, depths, seeds)
    for _ in range(6000):
        steps.update(1 / 60)
        for b in breathers:
            b.update(1 / 60)
    jump = BreatherBatch(pattern, 4, rates=rates, depths=depths, seeds=seeds)
    jump.update(steps.time)  # about 200 cycle ends for the first breather in one update
    assert jump.time == steps.time == breathers[0].time
    np.testing.assert_allclose(jump.volume(), [b.volume() for b in breathers], atol=TOL)
    np.testing.assert_allclose(jump.volume(), steps.volume(), atol=TOL)


def test_reads_are_pure():
    batch = BreatherBatch(pattern_of(cycle_of("sine")), 5, rates=np.linspace(10, 50, 5))
    batch.update(0.7)
    batch.set_depth(0.2, 0.6, IMMEDIATE)
    batch.update(0.1)
    first = batch.volume().copy(), batch.weights().copy(), batch.depths().copy()
    second = batch.volume(), batch.weights(), batch.depths()
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)


def test_irregular_breaths_differ_by_seed_and_are_reproducible():
    pattern = pattern_of(cycle_of("linear"), irregularity=0.3)
    a = BreatherBatch(pattern, 50, seeds=np.arange(50))
    b = BreatherBatch(pattern, 50, seeds=np.arange(50))
    for _ in range(600):
        a.update(1 / 30)
        b.update(1 / 30)
    np.testing.assert_array_equal(a.volume(), b.volume())
    assert np.unique(np.round(a.volume(), 9)).size > 40


def test_vectorised_noise_is_noise_py():
    rng = np.random.default_rng(3)
    x = rng.integers(0, 2**32, 5000, dtype=np.uint64).astype(np.uint32)
    x[:4] = [0, 1, 0xFFFFFFFF, 0x9E3779B9]
    np.testing.assert_array_equal(_mix32(x), [mix32(int(v)) for v in x])
    seeds = x[:500]
    runs = rng.integers(0, 2**32, 500, dtype=np.uint64).astype(np.uint32)
    h = _mix32(_mix32(seeds ^ np.uint32(0x9E3779B9)) ^ np.uint32(0))
    for c in (0, 1):
        np.testing.assert_array_equal(
            _noise(h, runs, c), [noise(int(s), 0, int(r), c) for s, r in zip(seeds, runs, strict=True)]
        )


def test_at_cycle_end_waits_for_each_breathers_own_cycle_end():
    batch = BreatherBatch(pattern_of(cycle_of("linear")), 2, rates=15, phases=[0.0, 0.5])
    batch.update(1.0)
    batch.set_rate(60)
    np.testing.assert_array_equal(batch.rates, [15, 15])
    batch.update(1.0 + 1e-9)  # breather 1 ends its cycle at t = 2
    np.testing.assert_array_equal(batch.rates, [15, 60])
    batch.update(2.0)  # breather 0 at t = 4
    np.testing.assert_array_equal(batch.rates, [60, 60])


def test_immediate_rate_keeps_the_volume_and_where_selects():
    batch = BreatherBatch(
        pattern_of(cycle_of("sine", 0.5, 0.5)), 6, rates=np.linspace(8, 40, 6), phases=np.linspace(0, 0.9, 6)
    )
    batch.update(0.9)
    before = batch.volume()
    batch.set_rate([100.0, 2.0], IMMEDIATE, where=[1, 4])
    np.testing.assert_allclose(batch.volume(), before, atol=1e-12)
    np.testing.assert_allclose(batch.rates, [8, 100, 20.8, 27.2, 2, 40])


# ----- bad input ----------------------------------------------------------------------------
LINEAR = pattern_of(cycle_of("linear"))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rates": [15, 20]}, r"rates: an array of shape \(2,\) is not a number or an array of shape \(3,\)"),
        ({"rates": [[15], [20], [30]]}, r"rates: an array of shape \(3, 1\)"),
        ({"rates": [15, math.nan, 20]}, r"rates\[1\]: NaN is not a finite number"),
        ({"rates": math.inf}, r"rates: Infinity is not a finite number"),
        ({"rates": [15, 20, 121]}, r"rates\[2\]: 121 is outside \[1, 120\] breaths/min"),
        ({"rates": 0.5}, r"rates: 0.5 is outside \[1, 120\] breaths/min"),
        ({"rates": "fast"}, r"rates: \"fast\" is not a number"),
        ({"rates": True}, r"rates: true is not a number"),
        ({"depths": (0.3, 0.2)}, r"depths: \[0.3, 0.2\] must rise \(low < high\)"),
        ({"depths": [(0.1, 0.2), (0.2, 0.2), (0.1, 0.3)]}, r"depths\[1\]: \[0.2, 0.2\] must rise"),
        ({"depths": [(0.1, 0.2), (0.2, 1.2), (0.1, 0.3)]}, r"depths\[1\]\[1\]: 1.2 is outside \[0, 1\]"),
        ({"depths": [(0.1, 0.2), (0.2, 0.3), (math.nan, 0.3)]}, r"depths\[2\]\[0\]: NaN is not a finite"),
        ({"depths": (0.1, 0.2, 0.3)}, r"depths: an array of shape \(3,\) is not a pair"),
        ({"depths": np.zeros((3, 3))}, r"depths: an array of shape \(3, 3\)"),
        ({"seeds": -1}, r"seeds: -1 is not an integer in \[0, 4294967295\]"),
        ({"seeds": 2**32}, r"seeds: 4294967296 is not an integer"),
        ({"seeds": [0, 1, 2**40]}, r"seeds\[2\]: 1099511627776 is not an integer"),
        ({"seeds": [0, 1.5, 2]}, r"seeds: an array of float64 is not an integer"),
        ({"seeds": [0, 1]}, r"seeds: an array of shape \(2,\)"),
        ({"phases": 1.0}, r"phases: 1 is outside \[0, 1\)"),
        ({"phases": [0, -0.1, 0]}, r"phases\[1\]: -0.1 is outside \[0, 1\)"),
        ({"phases": [0, 0, math.nan]}, r"phases\[2\]: NaN is not a finite number"),
        ({"balance": 1.5}, r"balance: 1.5 is outside \[0, 1\]"),
    ],
)
def test_bad_constructor_arguments(kwargs, message):
    with pytest.raises(CommandError, match=message):
        BreatherBatch(LINEAR, 3, **kwargs)


@pytest.mark.parametrize("n", [0, -2, 2.5, True, "3"])
def test_bad_n(n):
    with pytest.raises(CommandError, match=r"^n: .* is not a whole number ≥ 1"):
        BreatherBatch(LINEAR, n)


def test_patterns_a_batch_cannot_play():
    with pytest.raises(PatternError, match=r"layers: BreatherBatch plays one looping layer; \"pain\" has 2"):
        BreatherBatch(respira.affect("pain"), 3)
    with pytest.raises(PatternError, match=r"\"relief\" has 2 layers"):
        BreatherBatch(respira.affect("relief"), 3)
    hold = Pattern((Layer(Cycle.hold(2.0), repeat=INFINITE),))
    with pytest.raises(
        PatternError,
        match=r"layers\[0\].cycle.kind: \"hold\" is not one of linear, sine, "
        r"keyframe, spline",
    ):
        BreatherBatch(hold, 3)
    absolute = pattern_of(
        {
            "kind": "keyframe",
            "domain": "absolute",
            "keyframes": [{"time": 0, "volume": 0.1}, {"time": 2, "volume": 0.3}, {"time": 4, "volume": 0.1}],
        }
    )
    with pytest.raises(PatternError, match=r"layers\[0\].cycle.domain: \"absolute\" is not \"relative\""):
        BreatherBatch(absolute, 3)
    with pytest.raises(PatternError, match=r"layers\[0\].repeat: 3 ends the pattern"):
        Pattern((Layer(Cycle.periodic("sine"), repeat=3),))  # not even a Pattern
    with pytest.raises(CommandError, match=r"pattern: expected a Pattern, not Layer"):
        BreatherBatch(Layer(Cycle.periodic("sine"), repeat=3), 3)


def assert_refused(batch: BreatherBatch, call, message: str) -> None:
    twin = BreatherBatch(LINEAR, batch.n, rates=np.linspace(10, 30, batch.n))
    twin.update(batch.time)
    np.testing.assert_array_equal(twin.volume(), batch.volume())
    with pytest.raises(CommandError, match=message):
        call(batch)
    for _ in range(100):  # nothing changed: it still breathes as its twin
        batch.update(0.1)
        twin.update(0.1)
        np.testing.assert_array_equal(batch.volume(), twin.volume())
    np.testing.assert_array_equal(batch.rates, twin.rates)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda b: b.update(-1.0), r"dt: -1 is not a finite number of seconds ≥ 0"),
        (lambda b: b.update(math.nan), r"dt: NaN is not a finite number"),
        (lambda b: b.update(math.inf), r"dt: Infinity is not a finite number"),
        (lambda b: b.update("1"), r"dt: str is not a finite number"),
        (lambda b: b.set_rate(200), r"rates: 200 is outside \[1, 120\] breaths/min"),
        (lambda b: b.set_rate([20, math.nan, 20, 20], IMMEDIATE), r"rates\[1\]: NaN is not a finite number"),
        (
            lambda b: b.set_rate([20, 30]),
            r"rates: an array of shape \(2,\) is not a number or an array of "
            r"shape \(4,\)",
        ),
        (lambda b: b.set_rate([20, 30, 40], where=[0, 1]), r"shape \(2,\)"),
        (lambda b: b.set_rate(20, "later"), r"transition: \"later\" is not one of at_cycle_end, immediate"),
        (lambda b: b.set_rate(20, where=[0, 4]), r"where\[1\]: 4 is outside \[0, 3\]"),
        (lambda b: b.set_rate(20, where=[1, 1]), r"where: an index appears more than once"),
        (
            lambda b: b.set_rate(20, where=[True, False]),
            r"where: a mask of shape \(2,\) is not of shape \(4,\)",
        ),
        (lambda b: b.set_rate(20, where=[0.5]), r"where: expected a boolean mask"),
        (lambda b: b.set_depth(0.3, 0.2, IMMEDIATE), r"depth: \[0.3, 0.2\] must rise \(low < high\)"),
        (lambda b: b.set_depth([0.1, 0.3, 0.1, 0.1], 0.25), r"depth\[1\]: \[0.3, 0.25\] must rise"),
        (lambda b: b.set_depth(-0.1, 0.2), r"low: -0.1 is outside \[0, 1\]"),
        (lambda b: b.set_depth(0.1, [0.2, 0.2, 2.0, 0.2]), r"high\[2\]: 2 is outside \[0, 1\]"),
        (lambda b: b.set_depth(0.1, 0.3, IMMEDIATE, ramp=61), r"ramp: 61 is outside \[0.05, 60\] s"),
        (lambda b: b.set_depth(0.1, 0.3, IMMEDIATE, ramp=math.nan), r"ramp: NaN is not a finite number"),
        (lambda b: b.set_depth(0.1, 0.3, "soon"), r"transition: \"soon\" is not one of"),
    ],
)
def test_refused_commands_leave_the_batch_as_it_was(call, message):
    batch = BreatherBatch(LINEAR, 4, rates=np.linspace(10, 30, 4))
    batch.update(1.3)
    assert_refused(batch, call, message)


def test_the_callers_arrays_are_not_kept():
    rates = np.full(3, 20.0)
    depths = np.tile([0.1, 0.3], (3, 1))
    batch = BreatherBatch(LINEAR, 3, rates=rates, depths=depths)
    rates[:] = 100.0
    depths[:] = 0.9
    batch.update(1.0)
    np.testing.assert_array_equal(batch.rates, [20.0, 20.0, 20.0])
    np.testing.assert_array_equal(batch.depths(), np.tile([0.1, 0.3], (3, 1)))


def test_exported_from_the_package():
    assert respira.BreatherBatch is BreatherBatch
    assert "BreatherBatch" in respira.__all__


def test_a_boundary_within_the_snap_is_reached_as_a_breather_reaches_it():
    # 240 frames of 1/60 s add up to 3.9999999999999907 s, 1e-14 short of neutral's cycle end at
    # 4 s: within the snap (MODEL.md §5) the cycle has ended, so an at_cycle_end change given
    # now applies to the cycle that starts at 4 s, for the batch as for a Breather.
    neutral = respira.neutral()
    batch, breather = BreatherBatch(neutral, 1), Breather(neutral)
    for _ in range(240):
        batch.update(1 / 60)
        breather.update(1 / 60)
    assert 4.0 - 1e-10 < batch.time < 4.0
    batch.set_rate(30)
    breather.set_rate(30)
    for _ in range(30):
        batch.update(1 / 60)
        breather.update(1 / 60)
        assert batch.volume()[0] == pytest.approx(breather.volume(), abs=1e-9)


# ----- speak, blend_to, set_balance ---------------------------------------------------------
WORDS = ["hello", "there,", "how", "are", "you", "doing", "today?", "fine.", "breathing", "slowly"]


def topmost(b: Breather, accepts):
    """The entry a Breather's set_rate / set_depth addresses (what the batch's rates, depths read)."""
    return next(e for e in reversed(b._stack) if accepts(e))


def rates_of(breathers: list[Breather]) -> list[float]:
    return [topmost(b, lambda e: e.layer.cycle.relative).rate for b in breathers]


def depths_of(breathers: list[Breather]) -> list[tuple[float, float]]:
    return [topmost(b, lambda e: e.layer.cycle.kind != "hold").depth(b.time) for b in breathers]


@st.composite
def utterances(draw):
    if draw(st.booleans()):
        words = draw(st.lists(st.sampled_from(WORDS), min_size=1, max_size=8))
        return respira.utterance_from_text(" ".join(words), rate=draw(st.floats(2.0, 8.0)))
    count = draw(st.integers(1, 6))
    # in milliseconds: a Breather advanced by a phase shift counts the words from a later time,
    # and durations like 5e-324 would end at once there but not at the batch's time
    gaps = draw(st.lists(st.integers(0, 2000), min_size=count, max_size=count))
    durations = [d / 1000 for d in draw(st.lists(st.integers(0, 1000), min_size=count, max_size=count))]
    starts = list(np.cumsum(gaps) / 1000)
    return respira.load_utterance(
        {
            "words": [
                {"text": draw(st.sampled_from(WORDS)), "start": float(s), "duration": d}
                for s, d in zip(starts, durations, strict=True)
            ]
        }
    )


@st.composite
def blend_targets(draw):
    if draw(st.booleans()):
        return respira.affect_at(draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0)))
    kind = draw(st.sampled_from(["linear", "sine"]))
    return pattern_of(
        draw(cycles(kind=kind)),
        irregularity=draw(st.sampled_from([0.0, 0.2])),
        layer_balance=draw(st.none() | fraction),
        balance=draw(st.none() | fraction),
        rate=draw(st.floats(4.0, 60.0)),
    )


@st.composite
def stack_commands(draw, n):
    """set_rate / set_depth (as before), set_balance, speak and blend_to, to a few breathers."""
    sel = sorted(draw(st.sets(st.integers(0, n - 1), min_size=1, max_size=n)))
    kind = draw(st.sampled_from(["rate", "depth", "balance", "speak", "blend"]))
    if kind in ("rate", "depth"):
        return draw(commands(n))
    if kind == "balance":
        values = draw(st.lists(fraction, min_size=len(sel), max_size=len(sel)))
        return ("balance", sel, (values, draw(st.sampled_from([0.05, 1.0, draw(st.floats(0.05, 5.0))]))))
    if kind == "speak":
        pause = draw(st.sampled_from([0.25, draw(st.floats(0.05, 1.0))]))
        max_group = draw(st.none() | st.floats(0.5, 8.0))
        return ("speak", sel, (draw(utterances()), pause, max_group))
    return ("blend", sel, (draw(blend_targets()), draw(st.floats(0.05, 20.0))))


def command_all(batch, breathers, command) -> None:
    kind, sel, args = command
    if kind in ("rate", "depth"):
        command_both(batch, breathers, command)
    elif kind == "balance":
        values, ramp = args
        batch.set_balance(np.asarray(values), ramp, where=sel)
        for j, i in enumerate(sel):
            breathers[i].set_balance(values[j], ramp)
    elif kind == "speak":
        utterance, pause, max_group = args
        batch.speak(utterance, pause=pause, max_group=max_group, where=sel)
        for i in sel:
            breathers[i].speak(utterance, pause=pause, max_group=max_group)
    else:
        pattern, seconds = args
        batch.blend_to(pattern, seconds, where=sel)
        for i in sel:
            breathers[i].blend_to(pattern, seconds)


@st.composite
def stack_scenarios(draw, phased=False):
    pattern, n, rates, depths, seeds, phases, balance, _ = draw(scenarios(phased=phased))
    dt = st.floats(0.0, 0.5) | st.floats(0.0, 10.0) | st.just(0.0) | st.just(1 / 60)
    steps = draw(st.lists(st.tuples(dt, st.none() | stack_commands(n)), min_size=1, max_size=30))
    return pattern, n, rates, depths, seeds, phases, balance, steps


def assert_all_same(batch, breathers) -> None:
    assert_same(batch, breathers)
    np.testing.assert_allclose(batch.balance(), [b.balance() for b in breathers], rtol=0, atol=TOL)
    np.testing.assert_allclose(batch.rates, rates_of(breathers), rtol=0, atol=TOL)
    np.testing.assert_allclose(batch.depths(), depths_of(breathers), rtol=0, atol=TOL)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stack_scenarios())
def test_speak_blend_to_and_set_balance_equal_breathers(scenario):
    pattern, n, rates, depths, seeds, _, balance, steps = scenario
    batch, breathers = twins(pattern, n, rates, depths, seeds, balance=balance)
    for dt, command in steps:
        if command is not None:
            command_all(batch, breathers, command)
            assert_all_same(batch, breathers)
        batch.update(dt)
        for b in breathers:
            b.update(dt)
        assert_all_same(batch, breathers)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stack_scenarios(phased=True))
def test_speak_blend_to_and_set_balance_with_phases(scenario):
    pattern, n, rates, depths, seeds, phases, balance, steps = scenario
    batch, breathers = twins(pattern, n, rates, depths, seeds, phases, balance=balance)
    for dt, command in steps:
        if command is not None:
            command_all(batch, breathers, command)
        batch.update(dt)
        for b in breathers:
            b.update(dt)
        assert_all_same(batch, breathers)


UTTERANCE = respira.utterance_from_text("One short phrase, and then another one.")


ORIGIN = respira.affect_at(0, 0)


@pytest.mark.parametrize(
    "call",
    [
        lambda b: b.set_balance(1.5),
        lambda b: b.set_balance(math.nan),
        lambda b: b.set_balance("left"),
        lambda b: b.set_balance(True),
        lambda b: b.set_balance(0.3, 0.0),
        lambda b: b.set_balance(0.3, math.inf),
        lambda b: b.speak("hello"),
        lambda b: b.speak(UTTERANCE, pause=0.0),
        lambda b: b.speak(UTTERANCE, pause="x"),
        lambda b: b.speak(UTTERANCE, max_group=61),
        lambda b: b.blend_to("panic", 2.0),
        lambda b: b.blend_to(ORIGIN, 0.0),
        lambda b: b.blend_to(ORIGIN, 601),
        lambda b: b.blend_to(ORIGIN, None),
        lambda b: b.blend_to(respira.affect("pain"), 2.0),
        lambda b: b.blend_to(respira.affect("joy"), 2.0),
    ],
)
def test_bad_arguments_give_a_breathers_message_and_change_nothing(call):
    breather = Breather(LINEAR)
    with pytest.raises(CommandError) as expected:
        call(breather)
    batch = BreatherBatch(LINEAR, 4, rates=np.linspace(10, 30, 4))
    batch.update(1.3)
    message = str(expected.value)
    assert "\n" not in message
    assert_refused(batch, call, "^" + re.escape(message) + "$")
    assert not batch._solo  # nobody left the arrays


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda b: b.set_balance([0.2, 0.3]),
            r"balance: an array of shape \(2,\) is not a number or an array",
        ),
        (lambda b: b.set_balance([0.2, 1.3], where=[0, 2]), r"balance\[1\]: 1.3 is outside \[0, 1\]"),
        (lambda b: b.set_balance(0.2, where=[5]), r"where\[0\]: 5 is outside \[0, 3\]"),
        (lambda b: b.speak(UTTERANCE, where=[0, 0]), r"where: an index appears more than once"),
        (lambda b: b.blend_to(respira.affect_at(0, 0), 2.0, where=[True]), r"where: a mask of shape \(1,\)"),
    ],
)
def test_bad_selections_and_arrays_are_refused(call, message):
    batch = BreatherBatch(LINEAR, 4, rates=np.linspace(10, 30, 4))
    batch.update(0.4)
    assert_refused(batch, call, message)


def test_a_speaker_returns_to_the_arrays_when_its_speech_is_over():
    pattern = pattern_of(cycle_of("spline", 0.3, 0.2), irregularity=0.3)
    rates = np.array([12.0, 15.0, 20.0, 25.0, 30.0])
    depths = [(0.1, 0.4)] * 5
    batch, breathers = twins(pattern, 5, rates, depths, np.arange(5), balance=0.3)
    for _ in range(100):
        batch.update(1 / 60)
        for b in breathers:
            b.update(1 / 60)
    batch.set_depth(0.2, 0.5, IMMEDIATE, 3.0, where=[1])
    breathers[1].set_depth(0.2, 0.5, IMMEDIATE, 3.0)
    batch.speak(UTTERANCE, where=[1, 3])
    for i in (1, 3):
        breathers[i].speak(UTTERANCE)
    batch.set_balance([0.8, 0.1], 2.0, where=[3, 4])
    breathers[3].set_balance(0.8, 2.0)
    breathers[4].set_balance(0.1, 2.0)
    assert sorted(batch._solo) == [1, 3]
    for _ in range(60 * 20):
        batch.update(1 / 60)
        for b in breathers:
            b.update(1 / 60)
        assert_all_same(batch, breathers)
        if batch.time > 100 / 60 + UTTERANCE.end + 0.1:
            assert not batch._solo  # back in the arrays once the speech was over
    assert not batch._solo


def test_a_blended_breather_stays_on_its_own_and_the_others_in_the_arrays():
    pattern = respira.neutral()
    batch, breathers = twins(pattern, 4, [15.0] * 4, [(0.05, 0.25)] * 4, np.arange(4))
    target = respira.affect_at(0.6, 0.9)
    batch.blend_to(target, 6.0, where=[2])
    breathers[2].blend_to(target, 6.0)
    for _ in range(60 * 30):
        batch.update(1 / 60)
        for b in breathers:
            b.update(1 / 60)
        assert_all_same(batch, breathers)
    assert list(batch._solo) == [2]
    assert batch.rates[2] == target.layers[0].rate


# ----- the conformance vectors in the batch's scope (as js/test/batch.test.ts plays them) ---
VECTORS = Path(__file__).resolve().parents[2] / "spec" / "vectors"
BATCH_COMMANDS = ("set_rate", "set_depth", "set_balance", "speak", "blend_to")


def in_scope(case: dict) -> Pattern | None:
    """The case's pattern when a batch can play it (one looping relative breathing layer; only
    updates, samples and the batch's commands; no refused step), else None."""
    if not all(
        "error" not in s and ("update" in s or "sample" in s or s.get("command") in BATCH_COMMANDS)
        for s in case["steps"]
    ):
        return None
    pattern = load_pattern(case["input"]["pattern"], respira.gestures())
    if len(pattern.layers) != 1:
        return None
    layer = pattern.layers[0]
    ok = layer.cycle.kind in KINDS and layer.cycle.relative and layer.repeat == INFINITE
    return pattern if ok else None


def vector_cases() -> list[tuple[str, dict, Pattern, float]]:
    out = []
    for path in sorted(VECTORS.glob("*/**/*.json")):
        name = path.relative_to(VECTORS).as_posix()
        if name.startswith("validation/"):
            continue
        doc = json.loads(path.read_text(encoding="utf-8"))
        for case in doc["cases"]:
            pattern = in_scope(case)
            if pattern is not None:
                out.append((name, case, pattern, doc.get("tolerance") or TOL))
    return out


VECTOR_CASES = vector_cases()


def test_the_vectors_in_scope_cover_every_command():
    assert len(VECTOR_CASES) >= 60
    areas = {name.split("/")[0] for name, *_ in VECTOR_CASES}
    assert {"cycles", "time", "params", "boundaries", "irregularity", "presets", "speech", "blend"} <= areas
    for command in BATCH_COMMANDS:
        assert any(s.get("command") == command for _, c, *_ in VECTOR_CASES for s in c["steps"])


@pytest.mark.parametrize(("name", "case", "pattern", "tolerance"), VECTOR_CASES, ids=lambda x: str(x)[:80])
def test_a_vector_played_by_a_batch_of_copies(name, case, pattern, tolerance):
    layer = pattern.layers[0]
    seed = case["input"].get("seed", 0)
    balance = case["input"].get("balance", 0.5)
    lo, hi = layer.depth
    flat = not lo < hi  # a flat keyframe cycle: only its own depth (v, v) is allowed
    rates = [layer.rate, layer.rate, layer.rate, min(120.0, layer.rate * 1.3)]
    depths = [(lo, hi)] * 3 + [(lo, hi) if flat else (lo / 2, (hi + 1) / 2)]
    seeds = [seed, (seed + 1) % 2**32, (seed + 2) % 2**32, (seed + 3) % 2**32]
    phases = [0.0, 0.37, 0.81, 0.5]
    batch = BreatherBatch(
        pattern, 4, rates=rates, depths=None if flat else depths, seeds=seeds, phases=phases, balance=balance
    )
    breathers = breathers_of(pattern, 4, rates, depths, seeds, phases, balance)
    samples = 0
    for step in case["steps"]:
        if "update" in step:
            dts = step["update"] if isinstance(step["update"], list) else [step["update"]]
            for _ in range(step.get("count", 1)):
                for dt in dts:
                    batch.update(dt)
                    for b in breathers:
                        b.update(dt)
        elif "sample" in step:
            assert_same(batch, breathers)
            want = case["expect"][samples]
            samples += 1
            w = batch.weights()[0]
            got = [batch.time, batch.volume()[0], w[0], w[1]]
            expect = [
                want["time"],
                want["volume"],
                want["weights"]["breathChest"],
                want["weights"]["breathBelly"],
            ]
            np.testing.assert_allclose(got, expect, rtol=0, atol=min(tolerance, TOL))
        else:
            command = step["command"]
            transition = step.get("transition", AT_CYCLE_END)
            for target in (batch, *breathers):
                if command == "set_rate":
                    target.set_rate(step["rate"], transition)
                elif command == "set_depth":
                    target.set_depth(*step["depth"], transition, step.get("ramp", 0.5))
                elif command == "set_balance":
                    target.set_balance(step["balance"], step.get("ramp", 1.0))
                elif command == "speak":
                    options = {k: step[k] for k in ("pause", "max_group") if k in step}
                    target.speak(respira.load_utterance(step["utterance"]), **options)
                else:
                    to = (
                        load_pattern(step["pattern"], respira.gestures())
                        if "pattern" in step
                        else respira.affect_at(step["valence"], step["arousal"])
                    )
                    target.blend_to(to, step["seconds"])
    assert samples == len(case["expect"])
