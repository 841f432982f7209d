"""Validation of raw pattern JSON: every problem, with its field path and the bad value.

Messages are part of the spec (spec/MODEL.md §7) and identical in the TypeScript runtime.
"""

from __future__ import annotations

import math
from collections.abc import Collection

from .cycle import DOMAINS, KINDS
from .errors import as_double, show

RATE_RANGE = (1.0, 120.0)  # breaths per minute
IE_RANGE = (0.1, 10.0)
PAUSE_MAX = 30.0  # seconds
LENGTH_MAX = 60.0  # seconds: an absolute cycle or hold
LENGTH_MIN = 0.05  # seconds: the shortest absolute cycle or hold
KNOT_GAP = 0.001  # the closest two keyframes may be (of the cycle, or seconds if absolute)
IRREGULARITY_MAX = 0.5
REPEAT_MAX = 1_000_000

PATTERN_FIELDS = ("name", "description", "balance", "layers")
LAYER_FIELDS = ("name", "cycle", "rate", "depth", "repeat", "balance", "irregularity")
CYCLE_FIELDS = {
    "linear": ("kind", "ie_ratio", "post_inspiratory_pause", "post_expiratory_pause"),
    "sine": ("kind", "ie_ratio", "post_inspiratory_pause", "post_expiratory_pause"),
    "keyframe": ("kind", "domain", "keyframes", "post_inspiratory_pause", "post_expiratory_pause"),
    "spline": ("kind", "domain", "keyframes", "post_inspiratory_pause", "post_expiratory_pause"),
    "hold": ("kind", "duration"),
}


def join(path: str, key: str) -> str:
    """The path of field ``key`` of the object at ``path`` (``""`` is the document itself)."""
    return f"{path}.{key}" if path else key


class Checker:
    """Collects ``path: message`` problems."""

    def __init__(self) -> None:
        self.problems: list[str] = []

    def add(self, path: str, message: str) -> None:
        self.problems.append(f"{path}: {message}")

    def number(
        self, obj: dict, key: str, path: str, lo: float, hi: float, unit: str = "", lo_open: bool = False
    ) -> float | None:
        """The finite number at ``obj[key]`` within [lo, hi] (or (lo, hi]), else a problem."""
        return self.value(obj[key], join(path, key), lo, hi, unit, lo_open)

    def value(
        self, value: object, where: str, lo: float, hi: float, unit: str = "", lo_open: bool = False
    ) -> float | None:
        """``value`` as a finite number within [lo, hi] (or (lo, hi]), else a problem."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.add(where, f"{show(value)} is not a number")
            return None
        number = as_double(value)
        if not math.isfinite(number):
            self.add(where, f"{show(value)} is not a finite number")
            return None
        if number < lo or number > hi or (lo_open and number == lo):
            left = "(" if lo_open else "["
            suffix = f" {unit}" if unit else ""
            self.add(where, f"{show(value)} is outside {left}{show(lo)}, {show(hi)}]{suffix}")
            return None
        return number

    def fields(self, obj: dict, allowed: Collection[str], path: str) -> None:
        for key in obj:
            if key not in allowed:
                self.add(join(path, key), "unknown field (expected one of " + ", ".join(allowed) + ")")

    def text(self, obj: dict, key: str, path: str) -> None:
        if key in obj and not isinstance(obj[key], str):
            self.add(join(path, key), f"{show(obj[key])} is not a string")


def check_pattern(raw: object, gestures: Collection[str], path: str = "") -> list[str]:
    """Problems of a raw pattern (empty when valid). ``gestures``: names a layer may refer to."""
    c = Checker()
    root = path or "pattern"
    if not isinstance(raw, dict):
        c.add(root, f"{show(raw)} is not an object")
        return c.problems
    prefix = f"{path}." if path else ""
    c.fields(raw, PATTERN_FIELDS, path)
    c.text(raw, "name", path)
    c.text(raw, "description", path)
    if "balance" in raw:
        c.number(raw, "balance", path, 0.0, 1.0)
    layers = raw.get("layers")
    if "layers" not in raw:
        c.add(f"{prefix}layers", "missing (a pattern needs at least one layer)")
        return c.problems
    if not isinstance(layers, list) or not layers:
        c.add(f"{prefix}layers", f"{show(layers)} is not a non-empty list of layers")
        return c.problems
    for i, layer in enumerate(layers):
        last = i == len(layers) - 1
        check_layer(layer, gestures, f"{prefix}layers[{i}]", c, place="last" if last else f"layers[{i + 1}]")
    return c.problems


def check_layer(
    raw: object, gestures: Collection[str], path: str, c: Checker | None = None, place: str | None = None
) -> list[str]:
    """Problems of one raw layer (or ``{"gesture": name}`` reference).

    ``place``: ``None`` for a layer on its own; in a pattern, ``"last"`` for its last layer (which
    must repeat forever), else the label of the layer after it (which an infinite one would hide).
    """
    c = c or Checker()
    if not isinstance(raw, dict):
        c.add(path, f"{show(raw)} is not an object")
        return c.problems
    if "gesture" in raw:
        c.fields(raw, ("gesture",), path)
        name = raw["gesture"]
        if not isinstance(name, str) or name not in gestures:
            known = "one of " + ", ".join(sorted(gestures)) if gestures else "no gestures were given"
            c.add(f"{path}.gesture", f"{show(name)} is not a gesture ({known})")
        if place == "last":
            c.add(path, "a gesture cannot be the last layer (it ends; the last layer repeats forever)")
        return c.problems
    c.fields(raw, LAYER_FIELDS, path)
    c.text(raw, "name", path)
    if "cycle" in raw:
        kind, domain = check_cycle(raw["cycle"], f"{path}.cycle", c)
    else:
        c.add(f"{path}.cycle", "missing")
        kind, domain = None, None
    if "rate" in raw:
        if kind is not None and (kind == "hold" or domain == "absolute"):
            what = "a hold" if kind == "hold" else "an absolute cycle (its keyframe times set the rate)"
            c.add(f"{path}.rate", f"not used by {what}")
        else:
            c.number(raw, "rate", path, *RATE_RANGE, unit="breaths/min")
    if "depth" in raw:
        if kind == "hold":
            c.add(f"{path}.depth", "not used by a hold (it keeps the volume it starts from)")
        else:
            check_depth(raw["depth"], f"{path}.depth", c)
    if "repeat" in raw:
        rep = raw["repeat"]
        problem = repeat_problem(rep)
        if problem:
            c.add(f"{path}.repeat", problem)
        elif place == "last" and rep != "infinite":
            c.add(f"{path}.repeat", f'{show(rep)} ends the pattern: the last layer must repeat "infinite"')
        elif place not in (None, "last") and rep == "infinite":
            c.add(f"{path}.repeat", f'"infinite" hides the layers after it ({place} would never play)')
    if "balance" in raw:
        c.number(raw, "balance", path, 0.0, 1.0)
    if "irregularity" in raw:
        if kind == "hold":
            c.add(f"{path}.irregularity", "not used by a hold")
        else:
            c.number(raw, "irregularity", path, 0.0, IRREGULARITY_MAX)
    return c.problems


def repeat_problem(rep: object) -> str | None:
    """What is wrong with a layer's ``repeat`` value (``None`` when it is valid)."""
    if rep == "infinite":
        return None
    if isinstance(rep, bool) or not isinstance(rep, (int, float)):
        return f'{show(rep)} is not a whole number or "infinite"'
    number = as_double(rep)
    if not (math.isfinite(number) and number.is_integer()):
        return f'{show(rep)} is not a whole number or "infinite"'
    if not 1 <= rep <= REPEAT_MAX:
        return f"{show(rep)} is outside [1, {REPEAT_MAX}]"
    return None


def check_depth(value: object, path: str, c: Checker) -> None:
    if not isinstance(value, list) or len(value) != 2:
        c.add(path, f"{show(value)} is not a [low, high] pair")
        return
    lo = c.value(value[0], f"{path}[0]", 0.0, 1.0)
    hi = c.value(value[1], f"{path}[1]", 0.0, 1.0)
    if lo is not None and hi is not None and not lo < hi:
        c.add(path, f"{show(value)} must rise (low < high)")


def check_cycle(raw: object, path: str, c: Checker) -> tuple[str | None, str | None]:
    """Check a raw cycle; returns its (kind, domain) when those are known."""
    if not isinstance(raw, dict):
        c.add(path, f"{show(raw)} is not an object")
        return None, None
    kind = raw.get("kind")
    if "kind" not in raw:
        c.add(f"{path}.kind", "missing (one of " + ", ".join(KINDS) + ")")
        return None, None
    if kind not in KINDS:
        c.add(f"{path}.kind", f"{show(kind)} is not one of " + ", ".join(KINDS))
        return None, None
    c.fields(raw, CYCLE_FIELDS[kind], path)
    if kind == "hold":
        if "duration" not in raw:
            c.add(f"{path}.duration", "missing (seconds)")
        else:
            c.number(raw, "duration", path, LENGTH_MIN, LENGTH_MAX, unit="s")
        return kind, "absolute"
    if kind in ("linear", "sine"):
        if "ie_ratio" in raw:
            c.number(raw, "ie_ratio", path, *IE_RANGE)
        domain: str | None = "relative"
    else:
        domain = raw.get("domain", "relative")
        if domain not in DOMAINS:
            c.add(f"{path}.domain", f"{show(domain)} is not one of " + ", ".join(DOMAINS))
            domain = None
        check_keyframes(raw, path, domain, c)
    for key in ("post_inspiratory_pause", "post_expiratory_pause"):
        if key in raw:
            c.number(raw, key, path, 0.0, PAUSE_MAX, unit="s")
    return kind, domain


def check_keyframes(raw: dict, path: str, domain: str | None, c: Checker) -> None:
    where = f"{path}.keyframes"
    frames = raw.get("keyframes")
    if "keyframes" not in raw:
        c.add(where, "missing (a list of {time, volume})")
        return
    if not isinstance(frames, list) or len(frames) < 2:
        c.add(where, f"{show(frames)} is not a list of at least 2 keyframes")
        return
    previous: float | None = None
    for j, frame in enumerate(frames):
        fpath = f"{where}[{j}]"
        if not isinstance(frame, dict):
            c.add(fpath, f"{show(frame)} is not a {{time, volume}} object")
            previous = None
            continue
        c.fields(frame, ("time", "volume"), fpath)
        for key in ("time", "volume"):
            if key not in frame:
                c.add(f"{fpath}.{key}", "missing")
        t = None
        if "time" in frame:
            hi = 1.0 if domain == "relative" else LENGTH_MAX
            t = c.number(frame, "time", fpath, 0.0, hi, unit="" if domain == "relative" else "s")
        if t is not None:
            if j == 0 and t != 0.0:
                c.add(f"{fpath}.time", f"{show(t)} must be 0 (a cycle starts at the onset of inspiration)")
            if previous is not None:
                if t < previous:
                    c.add(f"{fpath}.time", f"{show(t)} is before {show(previous)}")
                elif t == previous:
                    c.add(f"{fpath}.time", f"{show(t)} repeats the time of keyframes[{j - 1}]")
                elif t - previous < KNOT_GAP:
                    c.add(f"{fpath}.time", f"{show(t)} is less than {show(KNOT_GAP)} after {show(previous)}")
            if j == len(frames) - 1 and domain == "relative" and t != 1.0:
                c.add(f"{fpath}.time", f"{show(t)} must be 1 (the end of a relative cycle)")
            if j == len(frames) - 1 and domain == "absolute" and 0.0 < t < LENGTH_MIN:
                c.add(f"{fpath}.time", f"{show(t)} is shorter than the shortest cycle ({show(LENGTH_MIN)} s)")
        if "volume" in frame:
            c.number(frame, "volume", fpath, 0.0, 1.0)
        previous = t
