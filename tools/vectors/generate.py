#!/usr/bin/env python3
"""Write the conformance vectors: hand-chosen scenarios, expectations from the Python engine.

    python tools/vectors/generate.py             # rewrite spec/vectors/<area>/<topic>.json
    python tools/vectors/generate.py --out DIR   # write the tree somewhere else
    python tools/vectors/generate.py --check     # exit 1 when the files on disk are stale

The scenarios (inputs and steps) below were chosen by hand; the engine only fills in the
``expect`` samples and the validation ``problems``. Command errors carry their message written
by hand (spec/MODEL.md §7): the engine must raise exactly that and leave its state unchanged.
Nothing is written when any scenario misbehaves (an unexpected exception, a wrong or missing
error, a changed state after an error, or a sample or command placed about 1e-10 s before an
event — the edge of the engine's snap, spec/MODEL.md §5 — whose outcome would hang on rounding). The format is
described in spec/vectors/README.md. The steps are played by :class:`respira.script.Player`, the
project's one scenario player.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from fractions import Fraction
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
VECTORS = ROOT / "spec" / "vectors"
SRC = ROOT / "python" / "src"
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))

from respira import PatternError, RespiraError, gestures, load_pattern  # noqa: E402
from respira.script import Player  # noqa: E402

TOLERANCE = 1e-9
EPS = 1e-9  # the offset of edge samples around a boundary
SNAP = 1e-10  # the engine's snap: a boundary this close ahead counts as reached
NEAR = 5e-11  # a sample or command this close to the edge of the snap would hang on rounding

# ----- building blocks --------------------------------------------------------------------


def linear(kind: str = "linear", **fields) -> dict:
    return {"kind": kind, **fields}


def frames(kind: str, pairs, domain: str | None = None, **fields) -> dict:
    cycle: dict = {"kind": kind}
    if domain is not None:
        cycle["domain"] = domain
    cycle["keyframes"] = [{"time": t, "volume": v} for t, v in pairs]
    cycle.update(fields)
    return cycle


def hold(duration: float) -> dict:
    return {"kind": "hold", "duration": duration}


def layer(name: str, cycle: dict, **fields) -> dict:
    return {"name": name, "cycle": cycle, **fields}


def pattern(*layers: dict, **fields) -> dict:
    return {**fields, "layers": list(layers)}


def base(name: str = "base", **fields) -> dict:
    """Quiet breathing: linear, 15 bpm, [0.05, 0.25] (cycle 4 s, peak at 2 s)."""
    fields.setdefault("rate", 15)
    fields.setdefault("depth", [0.05, 0.25])
    return layer(name, linear(), **fields)


QUIET = pattern(base())


def label(t: float) -> str:
    return f"t={t:.6g}"


class Timeline:
    """Steps with a nominal clock, so that samples get readable labels."""

    def __init__(self) -> None:
        self.steps: list[dict] = []
        self.now = 0.0

    def play(self, until: float, dt: float = 1 / 32, every: float = 0.25) -> Timeline:
        """Update by ``dt`` up to ``until``, sampling every ``every`` seconds."""
        per = round(every / dt)
        count = round((until - self.now) / every)
        assert per >= 1 and abs(per * dt - every) < 1e-9, (dt, every)
        assert abs(count * every - (until - self.now)) < 1e-9, (self.now, until, every)
        start = self.now
        for i in range(1, count + 1):
            self.steps.append(update(dt, per))
            self.steps.append(sample(label(start + i * every)))
        self.now = until
        return self

    def at(self, t: float, take: bool = True) -> Timeline:
        """One update to nominal time ``t`` (and a sample there)."""
        if t > self.now:
            self.steps.append(update(t - self.now))
        self.now = t
        if take:
            self.steps.append(sample(label(t)))
        return self

    def edge(self, tb: float) -> Timeline:
        """Samples at tb − 1e-9 and tb + 1e-9."""
        self.steps.append(update(tb - EPS - self.now))
        self.steps.append(sample(f"t={tb:.6g}-1e-9"))
        self.steps.append(update(2 * EPS))
        self.steps.append(sample(f"t={tb:.6g}+1e-9"))
        self.now = tb + EPS
        return self

    def sample(self, text: str) -> Timeline:
        self.steps.append(sample(text))
        return self

    def do(self, which: str, /, **args) -> Timeline:
        self.steps.append(command(which, **args))
        return self

    def fail(self, message: str, which: str, /, **args) -> Timeline:
        self.steps.append({**command(which, **args), "error": message})
        return self

    def raw(self, step: dict) -> Timeline:
        self.steps.append(step)
        return self


def update(dt, count: int = 1) -> dict:
    return {"update": dt} if count == 1 else {"update": dt, "count": count}


def sample(text: str) -> dict:
    return {"sample": text}


def command(which: str, /, **args) -> dict:
    return {"command": which, **args}


def case(
    description: str, pat: dict, timeline: Timeline, seed: int | None = None, balance: float | None = None
) -> dict:
    inp: dict = {"pattern": pat}
    if seed is not None:
        inp["seed"] = seed
    if balance is not None:
        inp["balance"] = balance
    return {"description": description, "input": inp, "steps": timeline.steps}


def vcase(description: str, pat, problems: list[str] | None = None, path: str | None = None) -> dict:
    """A validation case; ``problems`` written by hand are checked against the engine."""
    out: dict = {"description": description, "pattern": pat}
    if path is not None:
        out["path"] = path
    if problems is not None:
        out["problems"] = problems
    return out


# ----- the scenarios ----------------------------------------------------------------------

FILES: dict[str, tuple[str, list[dict]]] = {}


def vectors(path: str, description: str):
    def register(fn):
        FILES[path] = (description, fn())
        return fn

    return register


@vectors("cycles/linear.json", "Linear cycles: straight segments, peak at ie_ratio/(1 + ie_ratio).")
def _linear():
    return [
        case(
            "default linear cycle (15 bpm, [0.05, 0.25]): 0.15 at 1 s, 0.25 at 2 s, 0.05 at 4 s",
            pattern(layer("quiet", linear())),
            Timeline().play(8.5, 1 / 32, 0.25),
        ),
        case(
            "ie_ratio 2 at 20 bpm: inspiration 2 s, expiration 1 s",
            pattern(layer("slow in", linear(ie_ratio=2), rate=20)),
            Timeline().play(6.5, 1 / 16, 0.25),
        ),
        case(
            "ie_ratio 0.5 at 12 bpm: quick inspiration (5/3 s), long expiration",
            pattern(layer("quick in", linear(ie_ratio=0.5), rate=12)),
            Timeline().play(10.5, 1 / 32, 0.5),
        ),
        case(
            "depth [0.1, 0.6] at 30 bpm",
            pattern(layer("deep", linear(), rate=30, depth=[0.1, 0.6])),
            Timeline().play(4.5, 1 / 64, 0.125),
        ),
    ]


@vectors("cycles/sine.json", "Sine cycles: raised cosine between the knots of the linear cycle.")
def _sine():
    return [
        case(
            "sine at 15 bpm, default depth",
            pattern(layer("sine", linear("sine"))),
            Timeline().play(8.5, 1 / 32, 0.25),
        ),
        case(
            "sine with ie_ratio 3 at 10 bpm, depth [0.05, 0.5]: peak at 4.5 s",
            pattern(layer("sine", linear("sine", ie_ratio=3), rate=10, depth=[0.05, 0.5])),
            Timeline().play(12.5, 1 / 16, 0.5),
        ),
    ]


@vectors("cycles/keyframe.json", "Keyframe cycles: piecewise linear through the knots.")
def _keyframe():
    double = [(0, 0.1), (0.2, 0.4), (0.5, 0.3), (0.7, 0.4), (1, 0.1)]
    return [
        case(
            "relative keyframes at 12 bpm; the first of two equal maxima ends inspiration (peak at 1 s)",
            pattern(layer("double", frames("keyframe", double), rate=12)),
            Timeline().play(10.5, 1 / 32, 0.25),
        ),
        case(
            "all volumes equal: a flat cycle at 0.2 has no inspiration (no onset, no peak)",
            pattern(layer("flat", frames("keyframe", [(0, 0.2), (0.5, 0.2), (1, 0.2)]), rate=20)),
            Timeline().play(7, 1 / 8, 0.5),
        ),
        case(
            "an expiration-only cycle (its first knot is the maximum): no onset, no peak, anchored runs",
            pattern(
                layer("out", frames("keyframe", [(0, 0.3), (0.5, 0.2), (1, 0.1)]), rate=20, repeat=2), base()
            ),
            Timeline().play(8, 1 / 16, 0.25),
        ),
        case(
            "an explicit depth [0, 1] rescales the knots' shape",
            pattern(
                layer("wide", frames("keyframe", [(0, 0.2), (0.4, 0.3), (1, 0.2)]), rate=15, depth=[0, 1])
            ),
            Timeline().play(8.5, 1 / 32, 0.25),
        ),
        case(
            "rising ramp: the peak is the last knot, so inspiration_peak comes with cycle_end",
            pattern(layer("ramp", frames("keyframe", [(0, 0.1), (0.5, 0.2), (1, 0.3)]), rate=30)),
            Timeline().play(6.5, 1 / 32, 0.25),
        ),
    ]


@vectors("cycles/spline.json", "Spline cycles: monotone cubic Hermite (PCHIP) through the knots.")
def _spline():
    return [
        case(
            "relative spline, five knots, 15 bpm, 60 Hz steps",
            pattern(
                layer(
                    "spline", frames("spline", [(0, 0.05), (0.3, 0.2), (0.45, 0.3), (0.7, 0.12), (1, 0.05)])
                )
            ),
            Timeline().play(8.4, 1 / 60, 0.35),
        ),
        case(
            "two knots: a straight ramp from 0.05 to 0.3",
            pattern(layer("ramp", frames("spline", [(0, 0.05), (1, 0.3)]), rate=20)),
            Timeline().play(6.5, 1 / 32, 0.25),
        ),
        case(
            "plateau and turn-back: zero slopes at flat and extreme knots",
            pattern(
                layer(
                    "plateau",
                    frames("spline", [(0, 0.1), (0.2, 0.4), (0.4, 0.4), (0.6, 0.2), (0.8, 0.25), (1, 0.1)]),
                    rate=10,
                )
            ),
            Timeline().play(12.5, 1 / 16, 0.25),
        ),
    ]


@vectors("cycles/hold.json", "Hold cycles: a suspension keeps the volume it starts from.")
def _hold():
    return [
        case(
            "a 1.5 s hold first: nothing came before, so it keeps 0.05; no onset or peak events",
            pattern(layer("hold", hold(1.5)), base()),
            Timeline().play(6.5, 1 / 32, 0.25),
        ),
        case(
            "an infinite hold as the base: 0.05 forever, a cycle_end every 2 s",
            pattern(layer("still", hold(2))),
            Timeline().play(7, 1 / 4, 0.5),
        ),
        case(
            "a hold after a deep breath keeps 0.3; the base then starts from 0.3",
            pattern(layer("deep", linear(), rate=30, depth=[0.3, 0.6]), layer("hold", hold(1)), base()),
            Timeline().play(9, 1 / 32, 0.25),
        ),
    ]


@vectors("time/relative.json", "The relative domain: keyframe times are fractions, warped to the rate.")
def _relative():
    knots = [(0, 0.1), (0.25, 0.5), (1, 0.1)]
    return [
        case(
            "relative keyframes at 30 bpm: a 2 s cycle, peak at 0.5 s",
            pattern(layer("fast", frames("keyframe", knots), rate=30)),
            Timeline().play(4.5, 1 / 64, 0.125),
        ),
        case(
            "the same keyframes at 6 bpm: a 10 s cycle, peak at 2.5 s",
            pattern(layer("slow", frames("keyframe", knots), rate=6)),
            Timeline().play(12, 1 / 8, 0.5),
        ),
        case(
            "relative spline at 40 bpm: a 1.5 s cycle",
            pattern(
                layer(
                    "quick", frames("spline", [(0, 0.05), (0.4, 0.35), (1, 0.05)], domain="relative"), rate=40
                )
            ),
            Timeline().play(3.5, 1 / 64, 0.125),
        ),
    ]


@vectors("time/absolute.json", "The absolute domain: keyframe times are seconds; the last sets the length.")
def _absolute():
    return [
        case(
            "absolute keyframes lasting 2.5 s (24 bpm): cycle ends at 2.5, 5, 7.5",
            pattern(layer("abs", frames("keyframe", [(0, 0.05), (1, 0.3), (2.5, 0.05)], domain="absolute"))),
            Timeline().play(8, 1 / 32, 0.25),
        ),
        case(
            "absolute spline lasting 4.2 s with uneven knots",
            pattern(
                layer(
                    "abs",
                    frames(
                        "spline",
                        [(0, 0.05), (0.7, 0.2), (1.6, 0.33), (3.1, 0.1), (4.2, 0.05)],
                        domain="absolute",
                    ),
                )
            ),
            Timeline().play(9, 1 / 20, 0.25),
        ),
        case(
            "absolute layer repeated twice over a relative base at 20 bpm",
            pattern(
                layer(
                    "abs",
                    frames("keyframe", [(0, 0.05), (0.5, 0.4), (1.25, 0.05)], domain="absolute"),
                    repeat=2,
                ),
                base(rate=20),
            ),
            Timeline().play(6, 1 / 32, 0.25),
        ),
    ]


@vectors("time/pauses.json", "Post-inspiratory and post-expiratory pauses (seconds, not time-warped).")
def _pauses():
    return [
        case(
            "post-inspiratory pause 1 s at 15 bpm: peak at 2, held to 3, cycle ends at 5",
            pattern(layer("p1", linear(post_inspiratory_pause=1))),
            Timeline().play(10.5, 1 / 32, 0.25),
        ),
        case(
            "post-expiratory pause 0.5 s at 15 bpm: cycle ends at 4.5",
            pattern(layer("p2", linear(post_expiratory_pause=0.5))),
            Timeline().play(9.5, 1 / 32, 0.25),
        ),
        case(
            "both pauses with ie_ratio 2 at 20 bpm: 2 s in, 0.75 s held, 1 s out, 0.5 s held",
            pattern(
                layer(
                    "both",
                    linear(ie_ratio=2, post_inspiratory_pause=0.75, post_expiratory_pause=0.5),
                    rate=20,
                )
            ),
            Timeline().play(9, 1 / 16, 0.25),
        ),
        case(
            "absolute keyframes with both pauses (0.5 s, 0.25 s)",
            pattern(
                layer(
                    "abs",
                    frames(
                        "keyframe",
                        [(0, 0.05), (1, 0.35), (2, 0.05)],
                        domain="absolute",
                        post_inspiratory_pause=0.5,
                        post_expiratory_pause=0.25,
                    ),
                )
            ),
            Timeline().play(6, 1 / 32, 0.25),
        ),
        case(
            "relative spline with a post-inspiratory pause at its interior peak",
            pattern(
                layer(
                    "sp",
                    frames(
                        "spline", [(0, 0.05), (0.4, 0.3), (0.6, 0.25), (1, 0.05)], post_inspiratory_pause=0.6
                    ),
                    rate=20,
                )
            ),
            Timeline().play(8, 1 / 20, 0.25),
        ),
        case(
            "sine with a post-expiratory pause: held at the low end",
            pattern(layer("sine", linear("sine", post_expiratory_pause=1.5), rate=30)),
            Timeline().play(7.5, 1 / 32, 0.25),
        ),
    ]


@vectors("stack/repetitions.json", "Repetitions and natural popping: exact counts.")
def _repetitions():
    return [
        case(
            "a layer repeated 3 times at 30 bpm over the base: 3 cycle_end, then layer_popped",
            pattern(layer("three", linear(), rate=30, depth=[0.05, 0.4], repeat=3), base()),
            Timeline().play(12, 1 / 16, 0.5),
        ),
        case(
            "a sequence: sine ×2, absolute keyframes ×1, hold ×2, then the base",
            pattern(
                layer("sine", linear("sine"), rate=40, repeat=2),
                layer("abs", frames("keyframe", [(0, 0.05), (0.5, 0.5), (1, 0.05)], domain="absolute")),
                layer("hold", hold(0.5), repeat=2),
                base(),
            ),
            Timeline().play(10, 1 / 32, 0.25),
        ),
        case(
            "a layer repeated 2 times pushed immediately at 1.5 s; the base resumes at its cycle start",
            QUIET,
            Timeline()
            .play(1.5, 1 / 32, 0.5)
            .do(
                "push",
                layer={"name": "two", "cycle": linear(), "rate": 40, "repeat": 2},
                transition="immediate",
            )
            .play(8, 1 / 32, 0.25),
        ),
        case(
            "a layer repeated 4 times queued at 1 s, all boundaries crossed by one 30 s update",
            QUIET,
            Timeline()
            .at(1.0)
            .do("push", layer={"name": "four", "cycle": linear(), "rate": 60, "repeat": 4})
            .at(31.0),
        ),
        case(
            "a 40-times layer at 120 bpm: 40 cycle_end found by one update of 19.75 s",
            pattern(layer("many", linear(), rate=120, repeat=40), base()),
            Timeline().at(19.75).at(20.25),
        ),
    ]


@vectors("stack/queue.json", "Queued (at_cycle_end) commands: applied at the next end in the order given.")
def _queue():
    a = {"name": "A", "cycle": linear(), "rate": 30, "depth": [0.1, 0.3], "repeat": "infinite"}
    b = {"name": "B", "cycle": linear("sine"), "rate": 60, "depth": [0.1, 0.5], "repeat": 2}
    x = {"name": "X", "cycle": linear(), "rate": 20, "depth": [0.05, 0.35], "repeat": "infinite"}
    two = pattern(layer("X", linear(), rate=20, depth=[0.05, 0.35], repeat=10), base())
    return [
        case(
            "push A then push B at cycle end: B on top plays first, then A",
            QUIET,
            Timeline().at(1.0).do("push", layer=a).do("push", layer=b).play(8, 1 / 32, 0.25),
        ),
        case(
            "push A then pop: the pop removes X, the entry on top when it was called",
            pattern(layer("X", linear(), rate=20, repeat=5), base()),
            Timeline().at(0.5).do("push", layer=a).do("pop").play(6, 1 / 32, 0.25),
        ),
        case(
            "pop then push A: X popped, then A pushed, at the same instant",
            pattern(layer("X", linear(), rate=20, repeat=5), base()),
            Timeline().at(0.5).do("pop").do("push", layer=a).play(6, 1 / 32, 0.25),
        ),
        case(
            "set_pattern then push: the new pattern, with A on top of it",
            QUIET,
            Timeline()
            .at(2.5)
            .do("set_pattern", pattern=pattern(layer("new", linear("sine"), rate=30)))
            .do("push", layer=b)
            .play(10, 1 / 32, 0.5),
        ),
        case(
            "two queued pops on [base, X, Y]: both go at Y's end",
            pattern(layer("Y", linear(), rate=30, repeat=3), layer("X", linear(), rate=20, repeat=3), base()),
            Timeline().at(0.5).do("pop").do("pop").play(6, 1 / 32, 0.25),
        ),
        case(
            "a queued pop of a layer that ends by itself does nothing more",
            pattern(layer("once", linear(), rate=30, depth=[0.05, 0.4]), base()),
            Timeline().at(0.5).do("pop", transition="at_cycle_end").play(7, 1 / 32, 0.25),
        ),
        case(
            "a push queued during a suspension applies at its end (set_balance glides at once)",
            QUIET,
            Timeline()
            .at(1.0)
            .do("suspend", seconds=1.5)
            .at(1.5)
            .do("push", layer=x)
            .do("set_balance", balance=0.9)
            .play(8, 1 / 32, 0.25),
        ),
        case(
            "set_rate at cycle end targets X on top; X is popped at that same end, so the base keeps 15 bpm",
            two,
            Timeline().at(0.5).do("set_rate", rate=30).do("pop").play(8, 1 / 32, 0.25),
        ),
        case(
            "an immediate set_pattern cancels the commands queued for the stack it replaces",
            QUIET,
            Timeline()
            .at(0.5)
            .do("push", layer=a)
            .do("set_pattern", pattern=pattern(base("slow", rate=10)))
            .at(1.0)
            .do("set_pattern", pattern=pattern(base("fast", rate=40)), transition="immediate")
            .play(8, 1 / 32, 0.25),
        ),
        case(
            "pop immediate after a queued pop removes the top, and the queued pop is cancelled",
            pattern(layer("B", linear(), rate=30, repeat=5), layer("A", linear(), rate=20, repeat=5), base()),
            Timeline().at(0.5).do("pop").do("pop", transition="immediate").play(8, 1 / 32, 0.25),
        ),
    ]


@vectors("transitions/push_pop.json", "push and pop, at cycle end and immediately.")
def _push_pop():
    deep = {"name": "deep", "cycle": linear(), "rate": 20, "depth": [0.3, 0.7], "repeat": "infinite"}
    return [
        case(
            "push with the default transition (at_cycle_end) at 1 s: applied at 4 s",
            QUIET,
            Timeline().at(1.0).do("push", layer=deep).play(9, 1 / 32, 0.25),
        ),
        case(
            "push immediate at 1 s: the deeper layer starts from 0.15",
            QUIET,
            Timeline().at(1.0).do("push", layer=deep, transition="immediate").play(5, 1 / 32, 0.125),
        ),
        case(
            "push immediate at 3 s (mid-expiration)",
            QUIET,
            Timeline().at(3.0).do("push", layer=deep, transition="immediate").play(6, 1 / 32, 0.125),
        ),
        case(
            "pop immediate at 0.75 s, mid-expiration of X; the base resumes with a new run from there",
            pattern(layer("X", linear(), rate=60, depth=[0.1, 0.5], repeat=10), base()),
            Timeline().at(0.75).do("pop", transition="immediate").play(5, 1 / 32, 0.125),
        ),
        case(
            "pop at_cycle_end (explicit) at 0.5 s: X plays to its end at 3 s",
            pattern(layer("X", linear(), rate=20, depth=[0.1, 0.5], repeat=10), base()),
            Timeline().at(0.5).do("pop", transition="at_cycle_end").play(8, 1 / 32, 0.25),
        ),
        case(
            "push a gesture reference as a layer, immediate",
            QUIET,
            Timeline()
            .at(1.0)
            .do("push", layer={"gesture": "sigh"}, transition="immediate")
            .play(7, 1 / 32, 0.25),
        ),
    ]


@vectors("transitions/set_pattern.json", "set_pattern, at cycle end and immediately.")
def _set_pattern():
    panic = pattern(layer("panic", linear(), rate=60, depth=[0.05, 0.2]), name="panic")
    pain = pattern(
        layer("pause", linear(post_inspiratory_pause=1), rate=40, depth=[0.05, 0.4]),
        layer("pain", linear(), rate=40, depth=[0.05, 0.4]),
        name="pain",
    )
    return [
        case(
            "set_pattern immediate at 1 s: popped top first, pushed bottom first, onset",
            pattern(layer("top", linear("sine"), rate=20, repeat=3), base()),
            Timeline().at(1.0).do("set_pattern", pattern=panic, transition="immediate").play(4, 1 / 32, 0.25),
        ),
        case(
            "set_pattern with the default transition at 1 s: applied at 4 s",
            QUIET,
            Timeline().at(1.0).do("set_pattern", pattern=pain).play(9, 1 / 32, 0.25),
        ),
        case(
            "set_pattern immediate with a pattern balance of 0.8: the balance glides over 1 s",
            QUIET,
            Timeline()
            .at(1.0)
            .do("set_pattern", pattern=pattern(base("chest"), balance=0.8), transition="immediate")
            .play(4, 1 / 32, 0.125),
        ),
        case(
            "set_pattern immediate to a pattern that starts with a gesture (relief)",
            QUIET,
            Timeline()
            .at(3.0)
            .do("set_pattern", pattern=pattern({"gesture": "sigh"}, base("neutral")), transition="immediate")
            .play(9, 1 / 32, 0.25),
        ),
    ]


def _gesture_case(name: str, at: float, phase: str, length: float) -> dict:
    until = at + length + 2.0
    until = math.ceil(until / 0.25) * 0.25
    return case(
        f"{name} from the current volume {phase} (t={at:g} s)",
        QUIET,
        Timeline().at(at).do("gesture", name=name).play(until, 1 / 32, 0.25),
    )


@vectors(
    "anchor/gestures.json", "Gestures start from the current volume, mid-inspiration and mid-expiration."
)
def _gestures():
    lengths = {"sigh": 3.0, "yawn": 3.9, "laugh": 2.6, "startle": 1.75}
    cases = []
    for name, length in lengths.items():
        cases.append(_gesture_case(name, 1.0, "mid-inspiration", length))
        cases.append(_gesture_case(name, 3.0, "mid-expiration", length))
    cases.append(
        case(
            "sigh queued at cycle end: starts at 4 s from 0.05",
            QUIET,
            Timeline().at(1.0).do("gesture", name="sigh", transition="at_cycle_end").play(10, 1 / 32, 0.25),
        )
    )
    cases.append(
        case(
            "startle during a startle restarts the reflex from where it is",
            QUIET,
            Timeline()
            .at(1.0)
            .do("gesture", name="startle")
            .at(1.5)
            .do("gesture", name="startle")
            .play(6, 1 / 32, 0.125),
        )
    )
    return cases


@vectors("anchor/suspend.json", "Suspensions hold the current volume; the next run starts from it.")
def _suspend():
    return [
        case(
            "suspend 1.5 s mid-inspiration (t=1): holds 0.15, then the base starts from 0.15",
            QUIET,
            Timeline().at(1.0).do("suspend", seconds=1.5).play(7, 1 / 32, 0.25),
        ),
        case(
            "suspend 1 s mid-expiration (t=3.5)",
            QUIET,
            Timeline().at(3.5).do("suspend", seconds=1).play(9, 1 / 32, 0.25),
        ),
        case(
            "suspend at_cycle_end at 1 s: holds 0.05 from 4 s to 6 s",
            QUIET,
            Timeline().at(1.0).do("suspend", seconds=2, transition="at_cycle_end").play(10, 1 / 32, 0.25),
        ),
        case(
            "suspend during a deep layer at its peak, then the layer resumes from the top",
            pattern(layer("deep", linear(), rate=20, depth=[0.2, 0.8], repeat=3), base()),
            Timeline().at(1.5).do("suspend", seconds=0.75).play(8, 1 / 32, 0.25),
        ),
    ]


@vectors(
    "anchor/depth_change.json", "Cycle-end transitions between different depths start where the chest is."
)
def _depth_change():
    return [
        case(
            "a deeper layer [0.3, 0.7] queued: at 4 s it starts from 0.05 and the offset decays",
            QUIET,
            Timeline()
            .at(1.0)
            .do(
                "push",
                layer={"name": "deep", "cycle": linear(), "rate": 15, "depth": [0.3, 0.7], "repeat": 2},
            )
            .play(14, 1 / 32, 0.25),
        ),
        case(
            "natural pop from a high layer [0.4, 0.9] back to quiet breathing",
            pattern(layer("high", frames("keyframe", [(0, 0.4), (0.5, 0.9), (1, 0.6)]), rate=30), base()),
            Timeline().play(6, 1 / 32, 0.125),
        ),
        case(
            "spline base resumed after an immediate pop of a keyframe layer",
            pattern(
                layer("kf", frames("keyframe", [(0, 0.1), (0.3, 0.5), (1, 0.1)]), rate=20, repeat=5),
                layer("base", frames("spline", [(0, 0.05), (0.45, 0.25), (1, 0.05)]), rate=15),
            ),
            Timeline().at(1.0).do("pop", transition="immediate").play(5, 1 / 32, 0.125),
        ),
    ]


@vectors("params/rate.json", "set_rate at cycle end and immediately (re-timed, keeping the position).")
def _rate():
    return [
        case(
            "set_rate 30 at 1 s (at_cycle_end): the next cycle, from 4 s, lasts 2 s",
            QUIET,
            Timeline().at(1.0).do("set_rate", rate=30).play(9, 1 / 32, 0.25),
        ),
        case(
            "set_rate 30 immediate at 1 s mid-inspiration: τ kept (0.25), the peak moves to 1.5 s",
            QUIET,
            Timeline().at(1.0).do("set_rate", rate=30, transition="immediate").play(6, 1 / 32, 0.125),
        ),
        case(
            "set_rate 7.5 immediate at 3 s mid-expiration: slower, same position",
            QUIET,
            Timeline().at(3.0).do("set_rate", rate=7.5, transition="immediate").play(12, 1 / 16, 0.5),
        ),
        case(
            "set_rate 30 immediate inside a post-inspiratory pause keeps the time already held",
            pattern(layer("p", linear(post_inspiratory_pause=1))),
            Timeline().at(2.5).do("set_rate", rate=30, transition="immediate").play(8, 1 / 32, 0.25),
        ),
        case(
            "set_rate 60 immediate inside a post-expiratory pause",
            pattern(layer("p", linear(post_expiratory_pause=1))),
            Timeline().at(4.25).do("set_rate", rate=60, transition="immediate").play(9, 1 / 32, 0.25),
        ),
        case(
            "set_rate targets the base below an absolute layer; the base resumes at the new rate",
            pattern(
                layer(
                    "abs", frames("keyframe", [(0, 0.05), (1, 0.4), (2, 0.05)], domain="absolute"), repeat=2
                ),
                base(),
            ),
            Timeline().at(1.0).do("set_rate", rate=30, transition="immediate").play(8, 1 / 32, 0.25),
        ),
        case(
            "set_rate immediate on an irregular layer keeps that breath's irregularity factor",
            pattern(layer("irr", linear(), rate=15, irregularity=0.4)),
            Timeline().at(1.0).do("set_rate", rate=20, transition="immediate").play(12, 1 / 16, 0.5),
            seed=7,
        ),
        case(
            "set_rate at cycle end, then immediate before the end: the immediate one wins",
            QUIET,
            Timeline()
            .at(0.5)
            .do("set_rate", rate=60)
            .at(1.0)
            .do("set_rate", rate=20, transition="immediate")
            .play(8, 1 / 32, 0.25),
        ),
    ]


@vectors("params/depth.json", "set_depth at cycle end and immediately (smoothstep ramp).")
def _depth():
    return [
        case(
            "set_depth [0.1, 0.5] at 1 s (at_cycle_end): from 4 s",
            QUIET,
            Timeline().at(1.0).do("set_depth", depth=[0.1, 0.5]).play(9, 1 / 32, 0.25),
        ),
        case(
            "set_depth [0.1, 0.5] immediate at 1 s with the default 0.5 s ramp",
            QUIET,
            Timeline()
            .at(1.0)
            .do("set_depth", depth=[0.1, 0.5], transition="immediate")
            .play(5, 1 / 64, 0.0625),
        ),
        case(
            "set_depth [0.02, 0.6] immediate at 2.5 s with a 2 s ramp",
            QUIET,
            Timeline()
            .at(2.5)
            .do("set_depth", depth=[0.02, 0.6], transition="immediate", ramp=2)
            .play(9, 1 / 32, 0.25),
        ),
        case(
            "set_depth immediate with the shortest ramp (0.05 s)",
            QUIET,
            Timeline()
            .at(1.0)
            .do("set_depth", depth=[0.2, 0.3], transition="immediate", ramp=0.05)
            .play(5, 1 / 32, 0.25),
        ),
        case(
            "set_depth during a suspension targets the layer below, which resumes with it",
            QUIET,
            Timeline()
            .at(1.0)
            .do("suspend", seconds=2)
            .at(1.5)
            .do("set_depth", depth=[0.1, 0.6], transition="immediate", ramp=1)
            .play(8, 1 / 32, 0.25),
        ),
        case(
            "a second immediate set_depth mid-ramp glides on from the values then",
            QUIET,
            Timeline()
            .at(1.0)
            .do("set_depth", depth=[0.1, 0.6], transition="immediate", ramp=1)
            .at(1.5)
            .do("set_depth", depth=[0.0, 0.2], transition="immediate", ramp=1)
            .play(5, 1 / 32, 0.125),
        ),
    ]


@vectors("params/balance.json", "Thoracic/abdominal balance: set_balance, pattern and layer balances.")
def _balance():
    laugh = pattern(
        layer("belly laugh", linear(), rate=30, depth=[0.1, 0.5], repeat=2, balance=0.3), base("neutral")
    )
    return [
        case(
            "set_balance 1 at 1 s with the default 1 s ramp: only the chest",
            QUIET,
            Timeline().at(1.0).do("set_balance", balance=1).play(4, 1 / 32, 0.125),
        ),
        case(
            "set_balance 0 with a 0.25 s ramp, then 0.75 with 0.5 s, mid-ramp",
            QUIET,
            Timeline()
            .at(1.0)
            .do("set_balance", balance=0, ramp=0.25)
            .at(1.125)
            .do("set_balance", balance=0.75, ramp=0.5)
            .play(3, 1 / 32, 0.0625),
        ),
        case(
            "a pattern balance 0.2 overrides the breather's 0.8",
            pattern(base(), balance=0.2),
            Timeline().play(3, 1 / 16, 0.5),
            balance=0.8,
        ),
        case(
            "the breather's balance 0.8 when the pattern sets none",
            QUIET,
            Timeline().play(3, 1 / 16, 0.5),
            balance=0.8,
        ),
        case(
            "a layer's own balance 0.3: set at the start and glides back out after its pop",
            laugh,
            Timeline().play(5, 1 / 32, 0.125),
        ),
        case(
            "set_balance while a layer with its own balance plays: takes effect when it pops",
            laugh,
            Timeline().at(0.5).do("set_balance", balance=1, ramp=0.5).play(5, 1 / 32, 0.125),
        ),
        case(
            "set_balance with the shortest ramp (0.05 s)",
            QUIET,
            Timeline().at(1.0).do("set_balance", balance=0.1, ramp=0.05).play(2, 1 / 32, 0.25),
        ),
    ]


@vectors("irregularity/seeds.json", "Breath-to-breath irregularity: reproducible from the seed.")
def _irregularity():
    irr = pattern(layer("irr", linear(), rate=15, irregularity=0.3))
    cases = [
        case(f"irregularity 0.3, seed {seed}", irr, Timeline().play(16, 1 / 16, 0.5), seed=seed)
        for seed in (0, 1, 2024, 4294967295)
    ]
    cases.append(
        case(
            "irregularity 0.5 on [0.4, 0.9]: amplitudes above 1 are clamped to 1",
            pattern(layer("big", linear(), rate=20, depth=[0.4, 0.9], irregularity=0.5)),
            Timeline().play(15, 1 / 32, 0.25),
            seed=3,
        )
    )
    cases.append(
        case(
            "an irregular spline layer pushed twice: each entry has its own serial",
            QUIET,
            Timeline()
            .at(1.0)
            .do(
                "push",
                layer={
                    "name": "irr",
                    "cycle": frames("spline", [(0, 0.05), (0.4, 0.3), (1, 0.05)]),
                    "rate": 20,
                    "irregularity": 0.4,
                    "repeat": 3,
                },
                transition="immediate",
            )
            .play(6, 1 / 32, 0.25)
            .do(
                "push",
                layer={
                    "name": "irr",
                    "cycle": frames("spline", [(0, 0.05), (0.4, 0.3), (1, 0.05)]),
                    "rate": 20,
                    "irregularity": 0.4,
                    "repeat": 3,
                },
                transition="immediate",
            )
            .play(16, 1 / 32, 0.5),
            seed=99,
        )
    )
    cases.append(
        case(
            "irregular absolute keyframes with pauses, seed 5",
            pattern(
                layer(
                    "abs",
                    frames(
                        "keyframe",
                        [(0, 0.05), (1.2, 0.4), (3, 0.05)],
                        domain="absolute",
                        post_inspiratory_pause=0.4,
                        post_expiratory_pause=0.3,
                    ),
                    irregularity=0.25,
                )
            ),
            Timeline().play(20, 1 / 16, 0.5),
            seed=5,
        )
    )
    return cases


@vectors("events/order.json", "Events: exact times, and their order at one instant (spec/MODEL.md §5–§6).")
def _events():
    ramp = layer("ramp", frames("keyframe", [(0, 0.05), (1, 0.3)]), rate=30, repeat=2)
    return [
        case(
            "initial events of a three-layer pattern: layer_pushed bottom first, onset of the top",
            pattern(layer("first", linear(), rate=30), layer("second", linear("sine"), rate=30), base()),
            Timeline().at(0.0).at(9.0),
        ),
        case(
            "one instant with everything: peak of the ending run, cycle_end, natural pop, queued push, onset",
            pattern(ramp, base()),
            Timeline()
            .at(2.5)
            .do("push", layer={"name": "next", "cycle": linear(), "rate": 60, "repeat": 1})
            .at(4.0)
            .at(6.0),
        ),
        case(
            "a queued pop and push that come due at a natural pop: the pop does nothing",
            pattern(ramp, base()),
            Timeline()
            .at(2.5)
            .do("pop")
            .do("push", layer={"name": "next", "cycle": linear(), "rate": 60})
            .at(4.0)
            .at(6.0),
        ),
        case(
            "events found by one long update carry their own times",
            pattern(layer("p1", linear(post_inspiratory_pause=0.5), rate=30, repeat=3), base()),
            Timeline().at(14.0),
        ),
        case("events are drained per sample, never twice", QUIET, Timeline().play(10, 1 / 8, 1.0)),
        case(
            "an immediate startle at 4.5 s: the interrupted base keeps its count and resumes with a new run",
            QUIET,
            Timeline().at(4.5).do("gesture", name="startle").at(7.0).at(9.0),
        ),
    ]


@vectors("boundaries/edges.json", "Samples at boundaries ± 1e-9 (the new run plays at t = tb exactly).")
def _edges():
    deep = {"name": "deep", "cycle": linear(), "rate": 30, "depth": [0.3, 0.6], "repeat": 1}
    return [
        case("cycle ends at 4 s and 8 s ± 1e-9", QUIET, Timeline().edge(4.0).edge(8.0)),
        case("inspiration peak at 2 s ± 1e-9", QUIET, Timeline().edge(2.0).at(3.0)),
        case(
            "exact boundary: one update of 4 s, then two of 2 s each",
            QUIET,
            Timeline().at(4.0).at(6.0).at(8.0),
        ),
        case(
            "pause edges ± 1e-9 (peak 2, pause end 3, expiration end 5, cycle end 5.5)",
            pattern(layer("p", linear(post_inspiratory_pause=1, post_expiratory_pause=0.5))),
            Timeline().edge(2.0).edge(3.0).edge(5.0).edge(5.5),
        ),
        case(
            "natural pop of a layer at 2 s ± 1e-9",
            pattern(layer("once", linear(), rate=30, depth=[0.1, 0.4]), base()),
            Timeline().edge(2.0).at(3.0),
        ),
        case(
            "end of a suspension ± 1e-9",
            QUIET,
            Timeline().at(1.0).do("suspend", seconds=1.25).edge(2.25).at(3.0),
        ),
        case(
            "queued deeper layer at 4 s ± 1e-9: no jump across the transition",
            QUIET,
            Timeline().at(1.0).do("push", layer=deep).edge(4.0).edge(6.0),
        ),
        case(
            "absolute keyframe cycle end at 2.5 s ± 1e-9",
            pattern(layer("abs", frames("keyframe", [(0, 0.05), (1, 0.3), (2.5, 0.05)], domain="absolute"))),
            Timeline().edge(1.0).edge(2.5),
        ),
        case(
            "set_rate immediate, then the re-timed end at 2.5 s ± 1e-9",
            QUIET,
            Timeline().at(1.0).do("set_rate", rate=40, transition="immediate").edge(1.75).edge(2.5),
        ),
        case(
            "an immediate command at exactly a boundary: after the boundary's own processing",
            QUIET,
            Timeline()
            .at(4.0)
            .do("push", layer={"name": "now", "cycle": linear(), "rate": 60}, transition="immediate")
            .at(5.5),
        ),
    ]


@vectors("boundaries/snap.json", "A boundary less than 1e-10 s ahead counts as reached (float drift).")
def _snap():
    return [
        case(
            "240 steps of 1/60 reach 3.9999999999999907: the boundary at 4 s is processed, so a push "
            "given then waits for the next end (8 s)",
            QUIET,
            Timeline()
            .raw(update(1 / 60, 240))
            .sample("after 240 frames")
            .raw(
                {
                    "command": "push",
                    "layer": {
                        "name": "deep",
                        "cycle": linear(),
                        "rate": 30,
                        "depth": [0.1, 0.5],
                        "repeat": 1,
                    },
                }
            )
            .raw(update(1 / 60, 60))
            .sample("after 300 frames")
            .raw(update(1 / 60, 240))
            .sample("after 540 frames"),
        ),
        case(
            "an immediate suspend right after a snapped boundary holds the new run's start volume",
            QUIET,
            Timeline()
            .raw(update(1 / 60, 240))
            .sample("after 240 frames")
            .raw({"command": "suspend", "seconds": 0.5})
            .raw(update(1 / 60, 15))
            .sample("in the hold")
            .raw(update(1 / 60, 30))
            .sample("after the hold"),
        ),
    ]


@vectors("framerate/steps.json", "The same scenario reached with different step sizes.")
def _steps():
    pat = pattern(
        layer("sine", linear("sine"), rate=25, repeat=2),
        layer("abs", frames("spline", [(0, 0.05), (0.9, 0.42), (2.3, 0.05)], domain="absolute")),
        layer("irr", linear(ie_ratio=0.8, post_expiratory_pause=0.2), rate=18, irregularity=0.2),
    )
    irregular = [0.013, 0.031, 0.007, 0.049, 0.0205, 0.0011, 0.0384]  # sums to 0.16
    return [
        case("60 Hz steps, samples every 17 frames", pat, Timeline().play(10.2, 1 / 60, 17 / 60), seed=11),
        case(
            "144 Hz steps, samples every 37 frames",
            pat,
            Timeline().play(37 / 144 * 40, 1 / 144, 37 / 144),
            seed=11,
        ),
        case("0.1 s steps, samples every 0.7 s", pat, Timeline().play(9.8, 0.1, 0.7), seed=11),
        case(
            "irregular steps (a list of seven repeated)",
            pat,
            Timeline()
            .raw(update(irregular, 20))
            .sample("t=3.2")
            .raw(update(irregular, 20))
            .sample("t=6.4")
            .raw(update(irregular, 20))
            .sample("t=9.6"),
            seed=11,
        ),
        case("one step of 9.7 s", pat, Timeline().at(9.7), seed=11),
        case(
            "144 Hz steps with commands issued on the way",
            QUIET,
            Timeline()
            .raw(update(1 / 144, 150))
            .do("gesture", name="sigh")
            .raw(update(1 / 144, 200))
            .sample("frame 350")
            .do("set_rate", rate=24, transition="immediate")
            .raw(update(1 / 144, 500))
            .sample("frame 850")
            .do("set_depth", depth=[0.1, 0.3], transition="immediate")
            .raw(update(1 / 144, 300))
            .sample("frame 1150"),
        ),
    ]


NEUTRAL_LAYER = {"cycle": {"kind": "linear"}, "rate": 15}


@vectors("errors/commands.json", "Refused commands: exact messages, and the breather unchanged afterwards.")
def _errors():
    def err(description: str, message: str, which: str, pat: dict = QUIET, /, **args) -> dict:
        return case(description, pat, Timeline().at(1.0).fail(message, which, **args).play(3, 1 / 32, 0.5))

    holdbase = pattern(layer("still", hold(1)))
    absbase = pattern(layer("abs", frames("keyframe", [(0, 0.05), (1, 0.3), (2, 0.05)], domain="absolute")))
    cases = [
        err("set_rate 200", "rate: 200 is outside [1, 120] breaths/min", "set_rate", rate=200),
        err("set_rate 0.5", "rate: 0.5 is outside [1, 120] breaths/min", "set_rate", rate=0.5),
        err("set_rate with a string", 'rate: "fast" is not a finite number', "set_rate", rate="fast"),
        err("set_rate with true", "rate: true is not a finite number", "set_rate", rate=True),
        err(
            "set_rate with an unknown transition",
            'transition: "later" is not one of at_cycle_end, immediate',
            "set_rate",
            rate=30,
            transition="later",
        ),
        err(
            "set_rate with no relative cycle on the stack",
            "set_rate: no layer on the stack has a relative cycle",
            "set_rate",
            absbase,
            rate=30,
        ),
        err(
            "set_depth that does not rise",
            "depth: [0.3, 0.2] must rise (low < high)",
            "set_depth",
            depth=[0.3, 0.2],
        ),
        err("set_depth below 0", "depth[0]: -0.1 is outside [0, 1]", "set_depth", depth=[-0.1, 0.2]),
        err("set_depth above 1", "depth[1]: 1.5 is outside [0, 1]", "set_depth", depth=[0.1, 1.5]),
        err(
            "set_depth with a 100 s ramp",
            "ramp: 100 is outside [0.05, 60] s",
            "set_depth",
            depth=[0.1, 0.3],
            transition="immediate",
            ramp=100,
        ),
        err(
            "set_depth with only holds on the stack",
            "set_depth: no layer on the stack has a depth",
            "set_depth",
            holdbase,
            depth=[0.1, 0.3],
        ),
        err("set_balance 1.5", "balance: 1.5 is outside [0, 1]", "set_balance", balance=1.5),
        err(
            "set_balance with a negative ramp",
            "ramp: -1 is outside [0.05, 60] s",
            "set_balance",
            balance=0.2,
            ramp=-1,
        ),
        err("pop the base", "pop: the base layer cannot be popped (it is all that is left)", "pop"),
        err(
            "unknown gesture",
            'gesture: "wave" is not one of laugh, sigh, startle, yawn',
            "gesture",
            name="wave",
        ),
        err(
            "gesture with an unknown transition",
            'transition: "now" is not one of at_cycle_end, immediate',
            "gesture",
            name="sigh",
            transition="now",
        ),
        err(
            "a gesture name that is a list",
            'gesture: ["sigh"] is not one of laugh, sigh, startle, yawn',
            "gesture",
            name=["sigh"],
        ),
        err(
            "set_rate with a number too large for a double",
            "rate: Infinity is not a finite number",
            "set_rate",
            rate=10**400,
        ),
        err("suspend 0 s", "seconds: 0 is outside [0.05, 60] s", "suspend", seconds=0),
        err("suspend -1 s", "seconds: -1 is outside [0.05, 60] s", "suspend", seconds=-1),
        err("suspend 61 s", "seconds: 61 is outside [0.05, 60] s", "suspend", seconds=61),
        err(
            "push an invalid layer",
            "layer.rate: 500 is outside [1, 120] breaths/min",
            "push",
            layer={**NEUTRAL_LAYER, "rate": 500},
        ),
        err(
            "push an unknown gesture reference",
            'layer.gesture: "wave" is not a gesture (one of laugh, sigh, startle, yawn)',
            "push",
            layer={"gesture": "wave"},
        ),
        err(
            "push with an unknown transition",
            'transition: "soon" is not one of at_cycle_end, immediate',
            "push",
            layer=NEUTRAL_LAYER,
            transition="soon",
        ),
        err(
            "set_pattern with a last layer that ends",
            'layers[0].repeat: 2 ends the pattern: the last layer must repeat "infinite"',
            "set_pattern",
            pattern={"layers": [{**NEUTRAL_LAYER, "repeat": 2}]},
        ),
        case(
            "update by true (a boolean is not a duration)",
            QUIET,
            Timeline()
            .at(1.0)
            .raw({"update": True, "error": "dt: true is outside [0, 3600] s"})
            .play(2, 1 / 32, 0.5),
        ),
        case(
            "update by more than an hour",
            QUIET,
            Timeline()
            .at(1.0)
            .raw({"update": 3601, "error": "dt: 3601 is outside [0, 3600] s"})
            .play(2, 1 / 32, 0.5),
        ),
        case(
            "update by a negative dt",
            QUIET,
            Timeline()
            .at(1.0)
            .raw({"update": -1, "error": "dt: -1 is outside [0, 3600] s"})
            .play(3, 1 / 32, 0.5),
        ),
        case(
            "a second pop when the only other layer is already targeted; the queued pop still applies",
            pattern(layer("X", linear(), rate=20, repeat=5), base()),
            Timeline()
            .at(0.5)
            .do("pop")
            .fail("pop: the base layer cannot be popped (it is all that is left)", "pop")
            .play(6, 1 / 32, 0.5),
        ),
        case(
            "a refused command leaves a queued push in place",
            QUIET,
            Timeline()
            .at(1.0)
            .do("push", layer={"name": "q", "cycle": linear(), "rate": 30, "repeat": 1})
            .fail("rate: 0 is outside [1, 120] breaths/min", "set_rate", rate=0, transition="immediate")
            .play(8, 1 / 32, 0.5),
        ),
    ]
    return cases


def _affects_doc() -> tuple[dict, dict]:
    spec = ROOT / "spec"
    doc = json.loads((spec / "affects.json").read_text(encoding="utf-8"))
    study = json.loads((spec / "study.json").read_text(encoding="utf-8"))
    return doc, study


@vectors("presets/states.json", "Every affect preset (and neutral) played for its video length, 32 Hz steps.")
def _presets():
    doc, study = _affects_doc()
    cases = [
        case(
            "neutral (the control condition) for 8 s",
            doc["neutral"],
            Timeline().at(0.25).play(8.25, 1 / 32, 0.5),
        )
    ]
    for name, state in doc["states"].items():
        if "event" in state:
            continue
        duration = float(study["states"][name]["duration"])
        cases.append(
            case(
                f"{name} for {duration:g} s",
                state["pattern"],
                Timeline().at(0.25).play(duration + 0.25, 1 / 32, 0.5),
            )
        )
    return cases


@vectors(
    "presets/events.json",
    "The event-driven presets: set_pattern(event, immediate) at the study's event time.",
)
def _preset_events():
    doc, study = _affects_doc()
    cases = []
    for name, state in doc["states"].items():
        if "event" not in state:
            continue
        stim = study["states"][name]
        at, duration = float(stim["event_time"]), float(stim["duration"])
        tl = (
            Timeline().play(at, 1 / 32, 0.5).do("set_pattern", pattern=state["event"], transition="immediate")
        )
        cases.append(
            case(
                f"{name}: event at {at:g} s, played for {duration:g} s",
                state["pattern"],
                tl.at(at + 0.25).play(duration + 0.25, 1 / 32, 0.5),
            )
        )
    return cases


def _inline(pat: dict, gesture_docs: dict) -> dict:
    """``pat`` with each ``{"gesture": name}`` layer replaced by that gesture's layers (so the
    runners, which resolve gestures from paper2010, play the set's own gestures)."""
    out = dict(pat)
    layers = []
    for raw in pat["layers"]:
        if isinstance(raw, dict) and "gesture" in raw:
            layers.extend(json.loads(json.dumps(gesture_docs[raw["gesture"]]["layers"])))
        else:
            layers.append(raw)
    out["layers"] = layers
    return out


@vectors(
    "presets/respira2026.json",
    "The respira2026 preset set (spec/presets/respira2026.json): every state whose breathing it "
    "changes, played for the set's video length (gestures inlined; events at the event time).",
)
def _respira2026():
    from respira.library import read_presets

    base, _, _ = read_presets("paper2010")
    doc, study, overlay = read_presets("respira2026")
    cases = []
    for name, state in doc["states"].items():
        replaced = {
            layer.get("gesture")
            for key in ("pattern", "event")
            for layer in state.get(key, {}).get("layers", [])
        } & set(overlay.get("gestures", {}))
        if name not in overlay["changes"] or not (
            {"pattern", "event"} & set(overlay["changes"][name]) or replaced
        ):
            continue
        stim = study["states"][name]
        duration = float(stim["duration"])
        pat = _inline(state["pattern"], doc["gestures"])
        if "event" in state:
            at = float(stim["event_time"])
            tl = Timeline().play(at, 1 / 32, 0.5)
            tl = tl.do(
                "set_pattern", pattern=_inline(state["event"], doc["gestures"]), transition="immediate"
            )
            tl = tl.at(at + 0.25).play(duration + 0.25, 1 / 32, 0.5)
            what = f"event at {at:g} s, played for {duration:g} s"
        else:
            tl = Timeline().at(0.25).play(duration + 0.25, 1 / 32, 0.5)
            what = f"played for {duration:g} s"
        cases.append(case(f"respira2026 {name}: {what}", pat, tl))
    assert base["states"] != doc["states"]
    return cases


# ----- speech (issue 14; spec/MODEL.md §12) ----------------------------------------------


def words(*triples) -> dict:
    """An utterance in Respira's form from (text, start, duration) triples (seconds)."""
    return {"words": [{"text": x, "start": s, "duration": d} for x, s, d in triples]}


SENTENCE = words(
    ("We", 0.7, 0.2),
    ("walked", 0.9, 0.35),
    ("home,", 1.25, 0.4),
    ("and", 1.95, 0.15),
    ("then", 2.1, 0.25),
    ("it", 2.35, 0.1),
    ("started", 2.45, 0.45),
    ("raining", 2.9, 0.4),
    ("hard.", 3.3, 0.5),
)
TALKING_HEAD = {
    "words": ["Hello", "there,", "how", "are", "you", "today?", "Fine."],
    "wtimes": [500, 900, 1600, 1800, 1950, 2150, 3200],
    "wdurations": [380, 420, 180, 140, 180, 520, 600],
}
TEXT = {"text": "Good morning. I hope you slept well, because today we have a long walk ahead of us."}


@vectors(
    "speech/utterances.json",
    "speak: Respira's words, TalkingHead's wtimes/wdurations (ms) and plain text; inhalations end "
    "by each group's first word, expiration never rises inside a group, the affect resumes after.",
)
def _speech_utterances():
    return [
        case(
            "words in seconds, spoken at 1 s from neutral",
            QUIET,
            Timeline().at(1.0).do("speak", utterance=SENTENCE).play(9.0, 1 / 32, 0.25),
        ),
        case(
            "TalkingHead's format (milliseconds), spoken at 2.5 s (mid-expiration)",
            QUIET,
            Timeline().at(2.5).do("speak", utterance=TALKING_HEAD).play(10.0, 1 / 32, 0.25),
        ),
        case(
            "plain text (syllables at 4.5/s, pauses at punctuation)",
            QUIET,
            Timeline().at(0.5).do("speak", utterance=TEXT).play(12.0, 1 / 30, 0.5),
        ),
        case(
            "plain text at 3 syllables/s, phrases of at most 1.5 s",
            QUIET,
            Timeline()
            .at(0.5)
            .do("speak", utterance={**TEXT, "rate": 3, "phrase": 1.5})
            .play(14.0, 1 / 30, 0.5),
        ),
        case(
            "the first word at 0: no time to inhale, the group only expires",
            QUIET,
            Timeline()
            .at(1.75)
            .do("speak", utterance=words(("Now!", 0.0, 0.4), ("Go", 0.9, 0.3), ("on.", 1.2, 0.3)))
            .play(6.0, 1 / 32, 0.25),
        ),
        case(
            "a long lead: a relaxed expiration first, then the inhalation",
            QUIET,
            Timeline()
            .at(2.0)
            .do("speak", utterance=words(("Later", 3.0, 0.5), ("on.", 3.5, 0.4)))
            .play(8.0, 1 / 32, 0.25),
        ),
    ]


@vectors(
    "speech/groups.json",
    "Breath groups: punctuation, silences ≥ pause, max_group (the longest silence that fits); the "
    "inhalation grows with the group's length.",
)
def _speech_groups():
    run_on = words(*[(f"w{i}", 0.6 + 0.3 * i + (0.12 if i in (5, 9, 14) else 0.0), 0.28) for i in range(20)])
    return [
        case(
            "a 0.3 s silence splits, a 0.2 s one does not (pause 0.25)",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=words(("a", 0.6, 0.5), ("b", 1.3, 0.5), ("c", 2.1, 0.5), ("d", 2.9, 0.5)))
            .play(7.0, 1 / 32, 0.25),
        ),
        case(
            "pause 0.15: the 0.2 s silence splits too",
            QUIET,
            Timeline()
            .at(1.0)
            .do(
                "speak",
                utterance=words(("a", 0.6, 0.5), ("b", 1.3, 0.5), ("c", 2.1, 0.5), ("d", 2.9, 0.5)),
                pause=0.15,
            )
            .play(7.0, 1 / 32, 0.25),
        ),
        case(
            "run-on words split at max_group 2.5 s at the longest silence",
            QUIET,
            Timeline().at(0.5).do("speak", utterance=run_on, max_group=2.5).play(10.0, 1 / 32, 0.25),
        ),
        case(
            "overlapping words and one of zero duration",
            QUIET,
            Timeline()
            .at(0.5)
            .do(
                "speak",
                utterance=words(
                    ("a", 0.6, 0.5), ("b", 0.9, 0.5), ("c", 1.4, 0.0), ("d,", 1.4, 0.3), ("e", 2.2, 0.6)
                ),
            )
            .play(5.0, 1 / 32, 0.25),
        ),
        case(
            "a word longer than max_group is a group alone",
            QUIET,
            Timeline()
            .at(0.5)
            .do(
                "speak",
                utterance=words(("a", 0.6, 0.3), ("looooong", 0.9, 1.4), ("b", 2.3, 0.3)),
                max_group=1.0,
            )
            .play(5.0, 1 / 32, 0.25),
        ),
    ]


@vectors(
    "speech/stack.json",
    "Speech on the stack: a startle and a suspension during speech, a sigh after, a new utterance "
    "replacing one under way, pop, set_pattern; the affect (tempo, floor, balance) shapes it.",
)
def _speech_stack():
    panic = {"layers": [{"name": "panic", "cycle": linear(), "rate": 60, "depth": [0.05, 0.2]}]}
    relaxed = {
        "layers": [{"name": "relaxed", "cycle": linear(), "rate": 10, "depth": [0.08, 0.4], "balance": 0.3}]
    }
    long_text = {
        "text": "I was thinking that we could walk along the river for a while and then find a "
        "quiet place to sit, if you like."
    }
    return [
        case(
            "a startle during a group: it plays over speech, which resumes re-planned",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=SENTENCE)
            .at(2.5)
            .do("gesture", name="startle")
            .play(9.0, 1 / 32, 0.25),
        ),
        case(
            "a suspension between groups, then speech resumes",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=SENTENCE)
            .at(2.0)
            .do("suspend", seconds=0.5)
            .play(8.0, 1 / 32, 0.25),
        ),
        case(
            "a sigh after speech",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=SENTENCE)
            .at(5.5)
            .do("gesture", name="sigh")
            .play(12.0, 1 / 32, 0.25),
        ),
        case(
            "a gesture outlasting the utterance: speech ends when it resumes",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=words(("Hi.", 0.5, 0.3)))
            .at(1.25)
            .do("gesture", name="yawn")
            .play(8.0, 1 / 32, 0.25),
        ),
        case(
            "a new utterance replaces the one under way",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=SENTENCE)
            .at(2.0)
            .do("speak", utterance=TALKING_HEAD)
            .play(8.0, 1 / 32, 0.25),
        ),
        case(
            "pop (immediate) ends speech; set_pattern at the cycle end replaces it at the group's end",
            QUIET,
            Timeline()
            .at(1.0)
            .do("speak", utterance=SENTENCE)
            .at(1.5)
            .do("pop", transition="immediate")
            .at(3.0)
            .do("speak", utterance=SENTENCE)
            .at(4.0)
            .do("set_pattern", pattern=panic)
            .play(10.0, 1 / 32, 0.25),
        ),
        case(
            "panic: short groups, quick shallow inhalations",
            panic,
            Timeline().at(1.0).do("speak", utterance=long_text).play(11.0, 1 / 32, 0.25),
        ),
        case(
            "relaxed: longer groups, deeper inhalations, its floor and balance",
            relaxed,
            Timeline().at(1.0).do("speak", utterance=long_text).play(11.0, 1 / 32, 0.25),
        ),
        case(
            "the same utterance reached with 1/7 s steps",
            QUIET,
            Timeline().at(1.0).do("speak", utterance=SENTENCE).play(8.0, 1 / 7, 1.0),
        ),
    ]


@vectors("speech/errors.json", "Refused speak commands and utterances: exact messages, nothing changed.")
def _speech_errors():
    w = {"text": "a", "start": 0.1, "duration": 0.2}
    tl = Timeline().at(1.0)
    for message, utterance, extra in (
        ("utterance: [1, 2] is not an object", [1, 2], {}),
        ("utterance.words: [] is not a non-empty list", {"words": []}, {}),
        ("utterance.speed: is not a field of an utterance (words)", {"words": [w], "speed": 1}, {}),
        ("utterance.words[0].start: -1 is outside [0, 3600] s", {"words": [{**w, "start": -1}]}, {}),
        (
            'utterance.words[0].duration: "long" is not a finite number',
            {"words": [{**w, "duration": "long"}]},
            {},
        ),
        ("utterance.words[1]: needs a start and a duration (seconds)", {"words": [w, {"text": "b"}]}, {}),
        (
            "utterance.words[1].start: starts before the word before it",
            {"words": [{**w, "start": 1.0}, w]},
            {},
        ),
        (
            "utterance.words[0].pitch: is not a field of a word (text, start, duration)",
            {"words": [{**w, "pitch": 2}]},
            {},
        ),
        (
            "utterance.wdurations: [100] is not a list of 2 numbers (one per word)",
            {"words": ["a", "b"], "wtimes": [0, 100], "wdurations": [100]},
            {},
        ),
        (
            "utterance.wtimes[1]: starts before the word before it",
            {"words": ["a", "b"], "wtimes": [300, 100], "wdurations": [100, 100]},
            {},
        ),
        (
            "utterance.words[1]: 7 is not a string",
            {"words": ["a", 7], "wtimes": [0, 100], "wdurations": [1, 1]},
            {},
        ),
        ("utterance.text: has no words", {"text": "  \n "}, {}),
        ("utterance.rate: 20 is outside [1, 10] syllables/s", {"text": "hello", "rate": 20}, {}),
        ("utterance.phrase: null is not a finite number", {"text": "hello", "phrase": None}, {}),
        ("pause: 0 is outside [0.05, 5] s", {"words": [w]}, {"pause": 0}),
        ('max_group: "long" is not a finite number', {"words": [w]}, {"max_group": "long"}),
        ("max_group: 100 is outside [0.5, 60] s", {"words": [w]}, {"max_group": 100}),
    ):
        tl.fail(message, "speak", utterance=utterance, **extra)
    tl.play(3.0, 1 / 32, 0.5)
    return [case("every refusal leaves the breather breathing as it was", QUIET, tl)]


# ----- validation -------------------------------------------------------------------------

LIN = {"cycle": {"kind": "linear"}}


@vectors("validation/patterns.json", "Pattern-level validation: structure, ordering of layers.")
def _v_patterns():
    return [
        vcase("a pattern that is not an object", [1, 2], ["pattern: [1, 2] is not an object"]),
        vcase("no layers", {"name": "empty"}),
        vcase("an empty layer list", {"layers": []}),
        vcase("an unknown pattern field", {"layers": [LIN], "loop": True}),
        vcase(
            "a name that is not a string and a balance out of range",
            {"name": 3, "balance": 1.5, "layers": [LIN]},
        ),
        vcase("an infinite layer that is not last", {"layers": [{**LIN, "repeat": "infinite"}, LIN]}),
        vcase("a last layer that ends", {"layers": [LIN, {**LIN, "repeat": 2}]}),
        vcase("a gesture as the last layer", {"layers": [LIN, {"gesture": "sigh"}]}),
        vcase("an unknown gesture reference", {"layers": [{"gesture": "wave"}, LIN]}),
        vcase("a gesture reference with extra fields", {"layers": [{"gesture": "yawn", "repeat": 2}, LIN]}),
        vcase(
            "a library pattern's problems are prefixed by where it lives",
            {"layers": [{"cycle": {"kind": "linear"}, "rate": 0}, LIN]},
            path="states.pain.pattern",
        ),
        vcase(
            "several problems, in document order",
            {
                "layers": [
                    {"cycle": {"kind": "linear", "ie_ratio": 20}, "rate": 200, "depth": [0.3, 0.2]},
                    {
                        "cycle": {
                            "kind": "keyframe",
                            "keyframes": [
                                {"time": 0, "volume": 0.1},
                                {"time": 0.5, "volume": 0.2},
                                {"time": 0.5, "volume": 0.3},
                                {"time": 0.4, "volume": 0.2},
                            ],
                        },
                        "repeat": 0,
                    },
                ]
            },
        ),
    ]


@vectors("validation/layers.json", "Layer-level validation: rates, depths, repeats, balance, irregularity.")
def _v_layers():
    def one(description: str, raw: dict, problems: list[str] | None = None) -> dict:
        return vcase(description, {"layers": [raw]}, problems)

    return [
        one("rate above 120", {**LIN, "rate": 200}, ["layers[0].rate: 200 is outside [1, 120] breaths/min"]),
        one("rate below 1", {**LIN, "rate": 0.5}),
        one("rate as a string", {**LIN, "rate": "fast"}),
        one("rate too large for a double (Infinity)", {**LIN, "rate": 10**400}),
        one("depth that does not rise", {**LIN, "depth": [0.3, 0.2]}),
        one("depth outside [0, 1]", {**LIN, "depth": [-0.1, 1.2]}),
        one("depth that is not a pair", {**LIN, "depth": [0.1]}),
        one("an unknown layer field", {**LIN, "speed": 3}),
        one("a missing cycle", {"rate": 15}),
        vcase("repeat 0 on a finite layer", {"layers": [{**LIN, "repeat": 0}, LIN]}),
        vcase(
            'repeat 1.5 and repeat "many"',
            {"layers": [{**LIN, "repeat": 1.5}, {**LIN, "repeat": "many"}, LIN]},
        ),
        vcase("repeat above 1000000", {"layers": [{**LIN, "repeat": 1000001}, LIN]}),
        one("irregularity above 0.5", {**LIN, "irregularity": 0.6}),
        one("a layer balance out of range", {**LIN, "balance": -0.2}),
        one(
            "rate on an absolute cycle",
            {
                "cycle": {
                    "kind": "keyframe",
                    "domain": "absolute",
                    "keyframes": [{"time": 0, "volume": 0.1}, {"time": 2, "volume": 0.3}],
                },
                "rate": 20,
            },
        ),
        vcase(
            "depth, rate and irregularity on a hold",
            {
                "layers": [
                    {
                        "cycle": {"kind": "hold", "duration": 1},
                        "depth": [0.1, 0.2],
                        "rate": 10,
                        "irregularity": 0.1,
                    },
                    LIN,
                ]
            },
        ),
    ]


@vectors("validation/cycles.json", "Cycle-level validation: kinds, pauses, ie ratios, holds, domains.")
def _v_cycles():
    def cyc(description: str, cycle, problems: list[str] | None = None) -> dict:
        return vcase(description, {"layers": [{"cycle": cycle}]}, problems)

    return [
        cyc(
            "an unknown kind",
            {"kind": "square"},
            ['layers[0].cycle.kind: "square" is not one of linear, sine, keyframe, spline, hold'],
        ),
        cyc("a missing kind", {"ie_ratio": 2}),
        cyc("a cycle that is not an object", "linear"),
        cyc("an unknown cycle field", {"kind": "sine", "amplitude": 2}),
        cyc("ie_ratio outside [0.1, 10]", {"kind": "linear", "ie_ratio": 20}),
        cyc(
            "pauses outside [0, 30] s",
            {"kind": "linear", "post_inspiratory_pause": -1, "post_expiratory_pause": 31},
        ),
        cyc("a hold of 0 s", {"kind": "hold", "duration": 0}),
        cyc("a hold of 61 s", {"kind": "hold", "duration": 61}),
        cyc("a hold without a duration", {"kind": "hold"}),
        cyc("keyframe fields on a linear cycle", {"kind": "linear", "keyframes": []}),
        cyc(
            "an unknown domain",
            {
                "kind": "keyframe",
                "domain": "weird",
                "keyframes": [{"time": 0, "volume": 0.1}, {"time": 1, "volume": 0.2}],
            },
        ),
    ]


@vectors("validation/keyframes.json", "Keyframe validation: order, first and last times, volumes.")
def _v_keyframes():
    def kf(
        description: str,
        pairs,
        domain: str | None = None,
        problems: list[str] | None = None,
        kind: str = "keyframe",
    ) -> dict:
        cycle: dict = {"kind": kind}
        if domain:
            cycle["domain"] = domain
        cycle["keyframes"] = pairs
        return vcase(description, {"layers": [LIN, {"cycle": cycle}]}, problems)

    def p(*pairs):
        return [{"time": t, "volume": v} for t, v in pairs]

    return [
        kf(
            "a time before the previous one (the MODEL.md example)",
            p((0, 0.1), (0.25, 0.2), (0.5, 0.3), (0.4, 0.2), (1, 0.1)),
            problems=["layers[1].cycle.keyframes[3].time: 0.4 is before 0.5"],
        ),
        kf("a repeated time", p((0, 0.1), (0.5, 0.2), (0.5, 0.3), (1, 0.1))),
        kf("a first time that is not 0", p((0.1, 0.1), (0.5, 0.2), (1, 0.1))),
        kf("a relative last time that is not 1", p((0, 0.1), (0.5, 0.2), (0.9, 0.1)), kind="spline"),
        kf("a relative time above 1", p((0, 0.1), (1.5, 0.2), (1, 0.1))),
        kf("an absolute time above 60 s", p((0, 0.1), (30, 0.2), (61, 0.1)), domain="absolute"),
        kf("a volume outside [0, 1]", p((0, -0.1), (0.5, 1.2), (1, 0.1))),
        kf("a single keyframe", p((0, 0.1))),
        kf(
            "a keyframe that is not an object, one missing its volume, one with an extra field",
            [{"time": 0, "volume": 0.1}, 0.5, {"time": 0.6}, {"time": 1, "volume": 0.1, "ease": "in"}],
        ),
        vcase("keyframes missing", {"layers": [{"cycle": {"kind": "spline"}}]}),
        kf(
            "keyframes less than 0.001 apart",
            p((0, 0.1), (0.5, 0.2), (0.5005, 0.3), (1, 0.1)),
            problems=["layers[1].cycle.keyframes[2].time: 0.5005 is less than 0.001 after 0.5"],
        ),
        kf(
            "an absolute cycle shorter than 0.05 s",
            p((0, 0.1), (0.01, 0.2), (0.02, 0.1)),
            domain="absolute",
            problems=["layers[1].cycle.keyframes[2].time: 0.02 is shorter than the shortest cycle (0.05 s)"],
        ),
    ]


@vectors("validation/valid.json", "Patterns that load (no problems): every kind and domain.")
def _v_valid():
    doc, _ = _affects_doc()
    return [
        vcase(
            "linear with every field",
            {
                "name": "all",
                "description": "d",
                "balance": 0.4,
                "layers": [
                    {
                        "name": "l",
                        "cycle": {
                            "kind": "linear",
                            "ie_ratio": 0.1,
                            "post_inspiratory_pause": 30,
                            "post_expiratory_pause": 0,
                        },
                        "rate": 120,
                        "depth": [0, 1],
                        "repeat": 1000000,
                        "balance": 1,
                        "irregularity": 0.5,
                    },
                    LIN,
                ],
            },
            [],
        ),
        vcase(
            "sine, relative keyframes, absolute spline, hold and a gesture",
            {
                "layers": [
                    {"cycle": {"kind": "sine", "ie_ratio": 10}, "rate": 1},
                    {
                        "cycle": {
                            "kind": "keyframe",
                            "keyframes": [{"time": 0, "volume": 0}, {"time": 1, "volume": 1}],
                        }
                    },
                    {
                        "cycle": {
                            "kind": "spline",
                            "domain": "absolute",
                            "keyframes": [{"time": 0, "volume": 0.2}, {"time": 60, "volume": 0.2}],
                        }
                    },
                    {"cycle": {"kind": "hold", "duration": 60}},
                    {"gesture": "startle"},
                    {"cycle": {"kind": "linear"}, "repeat": "infinite"},
                ]
            },
            [],
        ),
        vcase("the study's pain preset", doc["states"]["pain"]["pattern"], []),
    ]


# ----- running the scenarios --------------------------------------------------------------


class ScenarioError(Exception):
    """A scenario that does not behave as written: nothing may be written."""


# ----- blend_to and affect_at (issue 17; spec/MODEL.md §13) --------------------------------


@vectors(
    "blend/blend_to.json",
    "blend_to: from the end of the breath under way, depth and balance glide, each breath takes "
    "the rate, I:E, pauses and irregularity of its moment; affect_at's points of the plane.",
)
def _blend():
    sine_relaxed = pattern(
        layer(
            "slow",
            linear("sine", ie_ratio=0.5, post_expiratory_pause=0.5),
            rate=10,
            depth=[0.05, 0.4],
            irregularity=0.2,
        )
    )
    target = pattern(layer("target", linear(ie_ratio=2.0), rate=30, depth=[0.1, 0.3]))
    return [
        case(
            "blend_to affect_at (excitement's point) from neutral, given at 1 s: starts at 4 s, over 8 s",
            QUIET,
            Timeline().at(1.0).do("blend_to", valence=0.661, arousal=0.75, seconds=8).play(14, 1 / 32, 0.125),
        ),
        case(
            "blend_to from sine I:E 0.5 with a pause and irregularity to linear I:E 2 (seed 7)",
            sine_relaxed,
            Timeline().do("blend_to", pattern=target, seconds=6).play(16, 1 / 32, 0.125),
            seed=7,
        ),
        case(
            "blend_to while a sigh plays: waits for its end, from the neutral breathing under it",
            QUIET,
            Timeline()
            .at(1.0)
            .do("gesture", name="sigh")
            .at(1.5)
            .do("blend_to", valence=-0.887, arousal=-0.462, seconds=4)
            .play(12, 1 / 32, 0.125),
        ),
        case(
            "a second blend_to mid-blend starts from where the first has got to; a waiting one is superseded",
            QUIET,
            Timeline()
            .do("blend_to", valence=0.5, arousal=0.9, seconds=6)
            .at(5.0)
            .do("blend_to", valence=-1, arousal=-1, seconds=3)
            .at(5.5)
            .do("blend_to", valence=0.2, arousal=-0.3, seconds=3)
            .play(16, 1 / 32, 0.125),
        ),
        case(
            "the pattern's balance 0.2 and a layer's 0.9 glide over the blend",
            QUIET,
            Timeline()
            .do("blend_to", pattern=pattern(base("b", balance=0.9), balance=0.2), seconds=3)
            .play(10, 1 / 32, 0.25),
        ),
        case(
            "set_rate during a blend ends it (the rate set stays, depth keeps gliding)",
            QUIET,
            Timeline()
            .do("blend_to", valence=0, arousal=1, seconds=10)
            .at(6.0)
            .do("set_rate", rate=20)
            .play(14, 1 / 32, 0.25),
        ),
        case(
            "an immediate set_pattern cancels a blend still waiting",
            QUIET,
            Timeline()
            .at(1.0)
            .do("blend_to", valence=1, arousal=1, seconds=2)
            .do("set_pattern", pattern=pattern(base("other", rate=20)), transition="immediate")
            .play(8, 1 / 32, 0.25),
        ),
        case(
            "affect_at's corners and a point on the valence axis, blended in turn",
            QUIET,
            Timeline()
            .do("blend_to", valence=-1, arousal=-1, seconds=0.05)
            .at(4.0)
            .do("blend_to", valence=1, arousal=1, seconds=0.05)
            .at(12.0)
            .do("blend_to", valence=0.3, arousal=0, seconds=0.05)
            .play(20, 1 / 32, 0.25),
        ),
        case(
            "blend_to refusals: seconds, valence, arousal, a pattern of two layers, a keyframe pattern",
            QUIET,
            Timeline()
            .fail("seconds: 0 is outside [0.05, 600] s", "blend_to", valence=0, arousal=0, seconds=0)
            .fail("valence: 2 is outside [-1, 1]", "blend_to", valence=2, arousal=0, seconds=1)
            .fail('arousal: "x" is not a finite number', "blend_to", valence=0, arousal="x", seconds=1)
            .fail(
                'blend_to: pattern "two" has 2 layers; blend_to goes to one layer of steady breathing',
                "blend_to",
                pattern=pattern(base("a", repeat=1), base("b"), name="two"),
                seconds=1,
            )
            .fail(
                'blend_to: pattern "k" plays a keyframe cycle; blend_to goes to linear or sine breathing',
                "blend_to",
                pattern=pattern(layer("k", frames("keyframe", [(0, 0.05), (0.5, 0.3), (1, 0.05)])), name="k"),
                seconds=1,
            )
            .play(1, 1 / 32, 0.5),
        ),
        case(
            "after speech, a blend from an irregular spline to an irregular sine (seed 3): the blend's "
            "layer is the third the breather made, its noise counts the speech layer",
            pattern(
                layer(
                    "crowd",
                    frames("spline", [(0, 0.05), (0.4, 0.35), (1, 0.05)]),
                    rate=14,
                    irregularity=0.25,
                )
            ),
            Timeline()
            .at(1.0)
            .do("speak", utterance=SENTENCE)
            .at(2.0)
            .do("set_balance", balance=0.8, ramp=2.0)
            .at(7.0)
            .do(
                "blend_to",
                pattern=pattern(
                    layer(
                        "calm",
                        linear("sine", post_expiratory_pause=0.4),
                        rate=9,
                        depth=[0.06, 0.35],
                        irregularity=0.3,
                    )
                ),
                seconds=4,
            )
            .play(20, 1 / 32, 0.25),
            seed=3,
        ),
    ]


def run_case(scenario: dict) -> dict:
    """Play one scenario and return it with its ``expect`` samples."""
    player = Player(scenario["input"])
    breather = player.breather
    exact = Fraction(0)  # the time the steps add up to, without rounding
    moments: list[tuple[int, float, bool]] = []  # (step, time, reached exactly) of samples and commands
    for i, step in enumerate(scenario["steps"]):
        message = step.get("error")
        before = breather.state()
        if "update" not in step:
            moments.append((i, breather.time, Fraction(breather.time) == exact))
        try:
            player.step(step)
        except RespiraError as error:
            if message is None:
                raise ScenarioError(f"step {i} {step}: unexpected {type(error).__name__}: {error}") from error
            if str(error) != message:
                raise ScenarioError(f"step {i}: raised {str(error)!r}, expected {message!r}") from error
            if breather.state() != before:
                raise ScenarioError(
                    f"step {i}: the refused command changed the state: {before} → {breather.state()}"
                ) from error
            continue
        if message is not None:
            raise ScenarioError(f"step {i} {step}: expected the error {message!r}, nothing was raised")
        if "update" in step:
            dts = step["update"] if isinstance(step["update"], list) else [step["update"]]
            exact += sum((Fraction(dt) for dt in dts), Fraction(0)) * step.get("count", 1)
    player.finish(1.0)  # to find the events just after the last sample too
    for i, t, _ in moments:
        for e in player.found:  # the boundaries the updates crossed (not the commands' own events)
            ahead = e["time"] - t  # a boundary up to SNAP ahead counts as reached (MODEL.md §5)
            if abs(ahead - SNAP) < NEAR:
                raise ScenarioError(
                    f"step {i} at t={t!r} is {ahead:.3g} s before the {e['type']} at "
                    f"{e['time']!r}, at the edge of the snap: its outcome would hang on rounding"
                )
    expect = [{k: v for k, v in sample.items()} for sample in player.samples]
    return {**scenario, "expect": expect}


def run_validation(scenario: dict) -> dict:
    lib = gestures()
    try:
        load_pattern(scenario["pattern"], lib, scenario.get("path", ""))
        problems: list[str] = []
    except PatternError as error:
        problems = error.problems
    if "problems" in scenario and scenario["problems"] != problems:
        raise ScenarioError(
            f"problems {problems} differ from the ones written by hand {scenario['problems']}"
        )
    out = {k: v for k, v in scenario.items() if k != "problems"}
    out["problems"] = problems
    return out


def build() -> dict[str, str]:
    """Every vector file's text by its path under spec/vectors/; raises ScenarioError listing
    every scenario that failed."""
    out: dict[str, str] = {}
    failures: list[str] = []
    total = 0
    for path in sorted(FILES):
        description, scenarios = FILES[path]
        validation = path.startswith("validation/")
        cases = []
        for scenario in scenarios:
            total += 1
            try:
                cases.append(run_validation(scenario) if validation else run_case(scenario))
            except Exception as error:  # noqa: BLE001 - every failure is reported, nothing written
                failures.append(f"{path}: {scenario['description']}: {type(error).__name__}: {error}")
        doc: dict = {"description": description}
        if not validation:
            doc["tolerance"] = TOLERANCE
        doc["cases"] = cases
        out[path] = json.dumps(doc, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    if failures:
        raise ScenarioError(f"{len(failures)} of {total} scenarios failed:\n" + "\n".join(failures))
    return out


def write(root: Path, files: dict[str, str]) -> None:
    """Write ``files`` under ``root`` and remove vector files no scenario produces any more."""
    for stale in sorted(root.glob("*/**/*.json")):
        rel = stale.relative_to(root).as_posix()
        if rel not in files:
            stale.unlink()
    for rel in sorted(files):
        target = root / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(files[rel], encoding="utf-8")


def stale(root: Path, files: dict[str, str]) -> list[str]:
    """Paths whose file under ``root`` differs from ``files`` (or is missing, or is extra)."""
    on_disk = {p.relative_to(root).as_posix() for p in root.glob("*/**/*.json")}
    out = [
        rel
        for rel in sorted(files)
        if not (root / rel).is_file() or (root / rel).read_text(encoding="utf-8") != files[rel]
    ]
    return out + sorted(on_disk - set(files))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=VECTORS, help="root of the vector tree (default: spec/vectors/)"
    )
    parser.add_argument("--check", action="store_true", help="only report stale files (exit 1 if any)")
    args = parser.parse_args(argv)
    try:
        files = build()
    except ScenarioError as error:
        print(f"generate.py: nothing written. {error}", file=sys.stderr)
        return 1
    if args.check:
        bad = stale(args.out, files)
        for rel in bad:
            print(f"stale: {rel}", file=sys.stderr)
        return 1 if bad else 0
    write(args.out, files)
    cases = sum(len(json.loads(text)["cases"]) for text in files.values())
    print(f"wrote {len(files)} files, {cases} cases, under {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
