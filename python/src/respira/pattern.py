"""Layers and patterns: immutable data, built from validated JSON (raw → validated → compiled)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .cycle import Cycle
from .errors import PatternError, show
from .validate import IRREGULARITY_MAX, RATE_RANGE, REPEAT_MAX, Checker, check_layer, check_pattern

INFINITE = math.inf
DEFAULT_RATE = 15.0  # breaths per minute


@dataclass(frozen=True)
class Layer:
    """One entry of a pattern: a cycle played ``repeat`` times.

    rate: breaths/min for relative cycles, in [1, 120] (ignored by absolute cycles and holds).
    depth: (low, high) volumes in [0, 1]; the cycle's shape spans them (default: the cycle's
        ``natural_depth``: 0.05–0.25 for linear and sine, the keyframes' own range otherwise).
    repeat: whole number ≥ 1, or ``math.inf``.
    balance: thoracic share in [0, 1] while this layer plays; ``None`` keeps the breather's.
    irregularity: breath-to-breath variation of period and amplitude, in [0, 0.5].

    Built directly, a layer is checked like one loaded from JSON (:class:`PatternError`).
    """

    cycle: Cycle
    name: str = "layer"
    rate: float = DEFAULT_RATE
    depth: tuple[float, float] | None = None
    repeat: float = 1
    balance: float | None = None
    irregularity: float = 0.0

    def __post_init__(self) -> None:
        if self.depth is None and isinstance(self.cycle, Cycle):
            object.__setattr__(self, "depth", self.cycle.natural_depth)
        c = Checker()
        if not isinstance(self.cycle, Cycle):
            c.add("cycle", f"{show(self.cycle)} is not a Cycle")
        if not isinstance(self.name, str):
            c.add("name", f"{show(self.name)} is not a string")
        c.value(self.rate, "rate", *RATE_RANGE, unit="breaths/min")
        depth = self.depth
        if not isinstance(depth, tuple) or len(depth) != 2:
            c.add("depth", f"{show(depth)} is not a (low, high) pair")
        elif isinstance(self.cycle, Cycle) and self.cycle.kind != "hold":
            lo = c.value(depth[0], "depth[0]", 0.0, 1.0)
            hi = c.value(depth[1], "depth[1]", 0.0, 1.0)
            flat = max(self.cycle.shape) == 0.0  # e.g. flat keyframes: their depth is (v, v)
            if lo is not None and hi is not None and not (lo < hi or (flat and lo == hi)):
                c.add("depth", f"{show(list(depth))} must rise (low < high)")
        if self.repeat != INFINITE and (
            isinstance(self.repeat, bool)
            or not isinstance(self.repeat, int)
            or not 1 <= self.repeat <= REPEAT_MAX
        ):
            c.add("repeat", f"{show(self.repeat)} is not a whole number in [1, {REPEAT_MAX}] or math.inf")
        if self.balance is not None:
            c.value(self.balance, "balance", 0.0, 1.0)
        c.value(self.irregularity, "irregularity", 0.0, IRREGULARITY_MAX)
        if c.problems:
            raise PatternError(c.problems)


@dataclass(frozen=True)
class Pattern:
    """Layers in play order (``layers[0]`` plays first; the last repeats forever)."""

    layers: tuple[Layer, ...]
    name: str = "pattern"
    description: str = ""
    balance: float | None = None

    def __post_init__(self) -> None:
        c = Checker()
        layers = self.layers
        if not isinstance(layers, tuple) or not layers or not all(isinstance(x, Layer) for x in layers):
            c.add("layers", "expected a non-empty tuple of Layers")
        else:
            for i, layer in enumerate(layers[:-1]):
                if layer.repeat == INFINITE:
                    c.add(
                        f"layers[{i}].repeat",
                        f"infinite hides the layers after it (layers[{i + 1}] would never play)",
                    )
            if layers[-1].repeat != INFINITE:
                c.add(
                    f"layers[{len(layers) - 1}].repeat",
                    f"{show(layers[-1].repeat)} ends the pattern: the last layer must repeat forever",
                )
        if self.balance is not None:
            c.value(self.balance, "balance", 0.0, 1.0)
        if c.problems:
            raise PatternError(c.problems)


Gestures = Mapping[str, tuple[Layer, ...]]


def build_cycle(raw: dict) -> Cycle:
    kind = raw["kind"]
    if kind == "hold":
        return Cycle.hold(float(raw["duration"]))
    pause_in = float(raw.get("post_inspiratory_pause", 0.0))
    pause_ex = float(raw.get("post_expiratory_pause", 0.0))
    if kind in ("linear", "sine"):
        return Cycle.periodic(kind, float(raw.get("ie_ratio", 1.0)), pause_in, pause_ex)
    frames = raw["keyframes"]
    return Cycle.keyframes(
        kind,
        raw.get("domain", "relative"),
        tuple(float(f["time"]) for f in frames),
        tuple(float(f["volume"]) for f in frames),
        pause_in,
        pause_ex,
    )


def build_layer(raw: dict, default_name: str, default_repeat: float) -> Layer:
    cycle = build_cycle(raw["cycle"])
    depth = raw.get("depth")
    rep = raw.get("repeat", "infinite" if default_repeat == INFINITE else default_repeat)
    return Layer(
        cycle=cycle,
        name=raw.get("name", default_name),
        rate=float(raw.get("rate", DEFAULT_RATE)),
        depth=(float(depth[0]), float(depth[1])) if depth else cycle.natural_depth,
        repeat=INFINITE if rep == "infinite" else int(rep),
        balance=float(raw["balance"]) if "balance" in raw else None,
        irregularity=float(raw.get("irregularity", 0.0)),
    )


def _expand(raw_layers: list, gestures: Gestures, pattern_name: str) -> tuple[Layer, ...]:
    """Build the layers, expanding gesture references; unnamed layers are named after the
    pattern (``panic``, or ``pain[0]``, ``pain[1]`` when there are several)."""
    layers: list[Layer] = []
    for i, raw in enumerate(raw_layers):
        if "gesture" in raw:
            layers.extend(gestures[raw["gesture"]])
        else:
            last = i == len(raw_layers) - 1
            default = pattern_name if len(raw_layers) == 1 else f"{pattern_name}[{i}]"
            layers.append(build_layer(raw, default, INFINITE if last else 1))
    return tuple(layers)


def load_pattern(raw: object, gestures: Gestures | None = None, path: str = "") -> Pattern:
    """Validate and build a pattern; raises :class:`PatternError` listing every problem.

    gestures: the names a ``{"gesture": name}`` layer may use (``respira.gestures()`` for the
    library's); none by default.
    """
    gestures = gestures or {}
    problems = check_pattern(raw, gestures, path)
    if problems:
        raise PatternError(problems)
    assert isinstance(raw, dict)
    name = raw.get("name", "pattern")
    return Pattern(
        layers=_expand(raw["layers"], gestures, name),
        name=name,
        description=raw.get("description", ""),
        balance=float(raw["balance"]) if "balance" in raw else None,
    )


def load_layer(raw: object, gestures: Gestures | None = None, path: str = "layer") -> tuple[Layer, ...]:
    """Validate and build one layer (default ``repeat`` 1) or a gesture reference's layers."""
    gestures = gestures or {}
    problems = check_layer(raw, gestures, path)
    if problems:
        raise PatternError(problems)
    assert isinstance(raw, dict)
    if "gesture" in raw:
        return gestures[raw["gesture"]]
    return (build_layer(raw, raw.get("name", "layer"), 1),)
