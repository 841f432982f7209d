"""Engine benchmark: prints a Markdown table of costs, each against a baseline timed in the same run.

(a) one ``Breather.update(1/60)`` (and ``update`` + ``weights()``) against a bare Python function
    doing the triangle-wave arithmetic for one breather; target ≤ 5 µs per update.
(b) ``BreatherBatch`` of 100,000 breathers (``update`` + ``volume()``, ``update`` + ``weights()``; and
    ``update`` + ``weights()`` with 1,000 of them speaking, against the same with none)
    in breather-updates per second, against plain numpy doing the bare triangle wave on 100,000;
    target ≥ 10 million breather-updates/s on one core.

Every figure is the median of several rounds timed with ``time.perf_counter``; the whole run takes
well under a minute. Usage: ``python bench/bench_engine.py`` (or ``make bench``).
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time

import numpy as np

import respira
from respira import Breather, BreatherBatch
from respira.pattern import load_pattern

DT = 1.0 / 60.0
ROUNDS = 9
CALLS = 50_000  # single-breather calls per round
CROWD = 100_000
FRAMES = 60  # batch frames per round
SINGLE_TARGET_US = 5.0
BATCH_TARGET = 10e6  # breather-updates per second


def median_seconds(run_round, rounds: int = ROUNDS) -> float:
    """Median wall time of ``run_round()`` over ``rounds`` (after one warm-up round)."""
    run_round()
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        run_round()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


# ----- (a) one breather ---------------------------------------------------------------------
def triangle_step(state: list[float], dt: float) -> float:
    """The baseline: one breather's triangle wave, advanced and evaluated, in bare Python."""
    phase = state[0] + dt * state[1] / 60.0
    if phase >= 1.0:
        phase -= 1.0
    state[0] = phase
    lo, hi = state[2], state[3]
    return lo + (hi - lo) * (1.0 - abs(2.0 * phase - 1.0))


def bench_single() -> dict[str, float]:
    breather = Breather(respira.neutral())

    def updates() -> None:
        update = breather.update
        for _ in range(CALLS):
            update(DT)

    def updates_weights() -> None:
        update, weights = breather.update, breather.weights
        for _ in range(CALLS):
            update(DT)
            weights()

    state = [0.0, 15.0, 0.05, 0.25]

    def baseline() -> None:
        step = triangle_step
        for _ in range(CALLS):
            step(state, DT)

    return {
        name: median_seconds(fn) / CALLS * 1e6
        for name, fn in (("update", updates), ("update_weights", updates_weights), ("baseline", baseline))
    }


# ----- (b) a crowd --------------------------------------------------------------------------
def spline_pattern():
    return load_pattern(
        {
            "name": "crowd",
            "layers": [
                {
                    "irregularity": 0.2,
                    "cycle": {
                        "kind": "spline",
                        "post_expiratory_pause": 0.3,
                        "keyframes": [
                            {"time": 0, "volume": 0.05},
                            {"time": 0.35, "volume": 0.3},
                            {"time": 0.45, "volume": 0.28},
                            {"time": 0.8, "volume": 0.1},
                            {"time": 1, "volume": 0.05},
                        ],
                    },
                }
            ],
        }
    )


def bench_batch(pattern, n: int = CROWD) -> dict[str, float]:
    rng = np.random.default_rng(1)
    rates = rng.uniform(10.0, 30.0, n)
    phases = rng.uniform(0.0, 1.0, n)
    batch = BreatherBatch(pattern, n, rates=rates, phases=phases, seeds=np.arange(n))

    def update_volume() -> None:
        for _ in range(FRAMES):
            batch.update(DT)
            batch.volume()

    def update_weights() -> None:
        for _ in range(FRAMES):
            batch.update(DT)
            batch.weights()

    def update_only() -> None:
        for _ in range(FRAMES):
            batch.update(DT)

    per_second = {
        name: n * FRAMES / median_seconds(fn)
        for name, fn in (
            ("update_volume", update_volume),
            ("update_weights", update_weights),
            ("update", update_only),
        )
    }
    per_second["bytes"] = sum(v.nbytes for v in _arrays(batch)) / n
    return per_second


SPEAKERS = 1_000  # of the crowd, given speak (each on a Breather of its own while it speaks)
SENTENCE = (
    "Good evening, everyone, and welcome to the square. The lights will come on in a minute, "
    "so please stay where you are, keep the aisles clear, and enjoy the show."
)


def bench_speaking(pattern, n: int = CROWD, speakers: int = SPEAKERS) -> float:
    """update + weights() of a batch whose first ``speakers`` breathers speak a sentence again at
    the start of every round (so that they are on their own throughout), in breather-updates/s."""
    rng = np.random.default_rng(1)
    batch = BreatherBatch(
        pattern, n, rates=rng.uniform(10.0, 30.0, n), phases=rng.uniform(0.0, 1.0, n), seeds=np.arange(n)
    )
    utterance = respira.utterance_from_text(SENTENCE)
    assert utterance.end > FRAMES * DT
    who = np.arange(speakers)

    def update_weights() -> None:
        batch.speak(utterance, where=who)
        for _ in range(FRAMES):
            batch.update(DT)
            batch.weights()

    return n * FRAMES / median_seconds(update_weights)


def _arrays(batch: BreatherBatch):
    for value in vars(batch).values():
        if isinstance(value, np.ndarray) and value.shape[:1] == (batch.n,):
            yield value
        elif isinstance(value, tuple):
            yield from (v for v in value if isinstance(v, np.ndarray) and v.shape[:1] == (batch.n,))


def bench_numpy_baseline(n: int = CROWD) -> float:
    """Plain numpy: the bare triangle wave of ``n`` breathers, advanced and evaluated."""
    rng = np.random.default_rng(1)
    rate = rng.uniform(10.0, 30.0, n)
    phase = rng.uniform(0.0, 1.0, n)
    lo = np.full(n, 0.05)
    hi = np.full(n, 0.25)

    def frames() -> None:
        nonlocal phase
        for _ in range(FRAMES):
            phase = phase + DT * rate / 60.0
            phase = phase - np.floor(phase)  # wrap
            lo + (hi - lo) * (1.0 - np.abs(2.0 * phase - 1.0))

    return n * FRAMES / median_seconds(frames)


# ----- report -------------------------------------------------------------------------------
def main() -> None:
    t_start = time.perf_counter()
    single = bench_single()
    base = bench_numpy_baseline()
    crowds = (
        ("linear (neutral)", bench_batch(respira.neutral())),
        ("sine", bench_batch(load_pattern({"layers": [{"cycle": {"kind": "sine"}}]}))),
        ("spline, pause, irregularity 0.2", bench_batch(spline_pattern())),
    )
    speaking = bench_speaking(respira.neutral())

    print(
        f"Python {platform.python_version()} ({platform.machine()}), numpy {np.__version__}, "
        f"os.cpu_count() = {os.cpu_count()}, OPENBLAS_CORETYPE = "
        f"{os.environ.get('OPENBLAS_CORETYPE', '(not set)')}; numpy's element-wise operations "
        "run on one thread."
    )
    print()
    print("| measurement | value | baseline (same run) | cost ÷ baseline cost | target | met |")
    print("|---|---:|---:|---:|---|:-:|")

    b = single["baseline"]
    for key, label in (
        ("update", "`Breather.update(1/60)`, neutral"),
        ("update_weights", "`Breather.update(1/60)` + `weights()`"),
    ):
        us = single[key]
        print(
            f"| {label} | {us:.2f} µs/call | {b:.3f} µs/call (Python triangle wave) | "
            f"{us / b:.1f}× | ≤ {SINGLE_TARGET_US:g} µs | "
            f"{'yes' if us <= SINGLE_TARGET_US else '**no**'} |"
        )
    for label, res in crowds:
        for key, what in (
            ("update_volume", "update + `volume()`"),
            ("update_weights", "update + `weights()`"),
            ("update", "update alone"),
        ):
            rate = res[key]
            if key == "update":  # no baseline: the baseline always evaluates
                print(
                    f"| `BreatherBatch` of {CROWD:,}, {label}: {what} | {rate / 1e6:.0f} M breather-updates/s"
                    " | — | — | — | — |"
                )
                continue
            print(
                f"| `BreatherBatch` of {CROWD:,}, {label}: {what} | {rate / 1e6:.1f} M breather-updates/s | "
                f"{base / 1e6:.1f} M/s (numpy triangle wave) | {base / rate:.1f}× | "
                f"≥ {BATCH_TARGET / 1e6:g} M/s | {'yes' if rate >= BATCH_TARGET else '**no**'} |"
            )
        print(f"| `BreatherBatch`, {label}: memory | {res['bytes']:.0f} bytes/breather | — | — | — | — |")
    quiet = crowds[0][1]["update_weights"]
    met = "yes" if speaking >= BATCH_TARGET else "**no**"
    print(
        f"| `BreatherBatch` of {CROWD:,}, linear (neutral), {SPEAKERS:,} of them speaking: "
        f"update + `weights()` | {speaking / 1e6:.1f} M breather-updates/s | "
        f"{quiet / 1e6:.1f} M/s (the same, none speaking) | {quiet / speaking:.1f}× | "
        f"≥ {BATCH_TARGET / 1e6:g} M/s | {met} |"
    )
    print()
    print(
        f"Median of {ROUNDS} rounds ({CALLS:,} calls or {FRAMES} frames of 1/60 s each); "
        f"rates 10–30 breaths/min, random phases; total {time.perf_counter() - t_start:.1f} s."
    )
    if single["update"] > SINGLE_TARGET_US:
        print(
            "\nSingle-breather update is above target: profile with "
            "`python -m cProfile -s tottime bench/bench_engine.py`.",
            file=sys.stderr,
        )


if __name__ == "__main__":
    main()
