"""Many breathers at once, with numpy: a crowd breathing one looping layer (spec/MODEL.md §2–§5, §8).

Scope. Every breather of a :class:`BreatherBatch` plays the same single looping layer: a
:class:`~respira.pattern.Pattern` whose only layer repeats ``"infinite"`` with a ``relative``
cycle of kind ``linear``, ``sine``, ``keyframe`` or ``spline`` (pauses, ``ie_ratio`` and the
layer's irregularity included). Per breather it keeps the rate (breaths/min), the depth
(lo, hi), the seed of the irregularity, the balance and a phase offset, in flat arrays. There is
no layer stack in the arrays: no gestures, suspensions, push/pop or events — use
:class:`~respira.breather.Breather` for characters that need them. Within that scope, breather
``i`` of a batch gives the same volume and weights (within rounding, 1e-9) as a ``Breather``
playing that layer with the same rate, depth and seed, given the same ``set_rate`` /
``set_depth`` / ``set_balance`` / ``speak`` / ``blend_to`` commands at the same times, whatever
the step sizes.

``set_rate``, ``set_depth`` and ``set_balance`` act on the arrays. ``speak`` and ``blend_to``
need a stack: a breather given one leaves the arrays and is played from then on by a
``Breather`` of its own, made from its state at that moment (its run, depth and its glide,
pending changes, irregularity count, balance and its glide), so nothing jumps; the batch
advances it in ``update`` and reads it into ``volume()``, ``weights()``, ``balance()``,
``depths()`` and ``rates`` (the stacked breathers' events are not kept). A breather whose speech
is over and that plays the batch's own layer again (its stack is that one entry, nothing
queued) returns to the arrays at the next ``update``; after a ``blend_to`` it plays another
layer and stays on its own ``Breather``. The other breathers keep the arrays' speed.

Memory: 60 bytes per breather (rate, depth, the run's start, period, end and anchor, seed),
plus 16 when the layer is irregular (amplitude factor, noise hash, run count), 8 for
per-breather balances (32 more once they have glided, and 8 for per-breather base balances),
8–16 once ``at_cycle_end`` changes have been given and 32 while immediate depth changes glide
(dropped when every glide has ended), 8 once a breather has come back from its own ``Breather``
(the count of its entries, on which a later blend's noise depends); and a ``Breather`` for each
breather on its own.
"""

from __future__ import annotations

import math
import operator

import numpy as np

from .blend import blend_target
from .breather import (
    AT_CYCLE_END,
    BALANCE,
    BALANCE_RAMP,
    BLEND_RANGE,
    DEPTH_RAMP,
    MAX_DT,
    RAMP_RANGE,
    SNAP,
    TARGETS,
    Breather,
    _check_number,
    _check_transition,
)
from .entry import Entry
from .errors import CommandError, PatternError, show
from .noise import GOLDEN
from .pattern import INFINITE, Pattern
from .ramp import Ramp
from .run import Run
from .validate import RATE_RANGE

__all__ = ["KINDS", "BreatherBatch"]

#: The cycle kinds a batch plays (holds only make sense on a stack).
KINDS = ("linear", "sine", "keyframe", "spline")

#: Up to this many inner knots the interval-seek counts comparisons instead of np.searchsorted.
_FEW_KNOTS = 64
_M1 = np.uint32(0x85EBCA6B)
_M2 = np.uint32(0xC2B2AE35)
_S16 = np.uint32(16)
_S13 = np.uint32(13)


def _mix32(x: np.ndarray) -> np.ndarray:
    """MurmurHash3's 32-bit finaliser on a uint32 array (``noise.mix32``, element-wise)."""
    x = x ^ (x >> _S16)
    x *= _M1  # uint32 arithmetic wraps modulo 2**32
    x ^= x >> _S13
    x *= _M2
    x ^= x >> _S16
    return x


def _noise(h: np.ndarray, runs: np.ndarray, channel: int) -> np.ndarray:
    """``noise.noise(seed, 0, run, channel)`` given ``h = mix32(mix32(seed ^ GOLDEN) ^ 0)``."""
    g = _mix32(_mix32(h ^ runs) ^ np.uint32(channel))
    return g / 2147483648.0 - 1.0


def _scalar(name: str, value: object, lo: float, hi: float, unit: str = "") -> float:
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not math.isfinite(value)
    ):
        raise CommandError(f"{name}: {show(value)} is not a finite number")
    if not lo <= value <= hi:
        raise CommandError(
            f"{name}: {show(float(value))} is outside [{show(lo)}, {show(hi)}]" + (f" {unit}" if unit else "")
        )
    return float(value)


def _floats(
    name: str, value: object, n: int, lo: float, hi: float, unit: str = "", hi_open: bool = False
) -> np.ndarray:
    """``value`` (a number, or an array of ``n`` numbers) as a float64 array of ``n``, checked
    to be finite and in [lo, hi] (or [lo, hi) with ``hi_open``). Errors name the first bad one."""
    arr = np.asarray(value)
    if arr.dtype == np.bool_ or not (
        np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    ):
        what = show(value) if arr.ndim == 0 else f"an array of {arr.dtype}"
        raise CommandError(f"{name}: {what} is not a number or an array of {n} numbers")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape != (n,):
        raise CommandError(
            f"{name}: an array of shape {tuple(arr.shape)} is not a number or an array of shape ({n},)"
        )
    else:
        arr = arr.astype(np.float64)  # a copy: the caller's array is never kept
    scalar = np.ndim(value) == 0

    def where(i: int) -> str:
        return name if scalar else f"{name}[{i}]"

    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise CommandError(f"{where(i)}: {show(float(arr[i]))} is not a finite number")
    out = (arr < lo) | ((arr >= hi) if hi_open else (arr > hi))
    bad = np.flatnonzero(out)
    if bad.size:
        i = int(bad[0])
        interval = f"[{show(lo)}, {show(hi)}" + (")" if hi_open else "]")
        raise CommandError(
            f"{where(i)}: {show(float(arr[i]))} is outside {interval}" + (f" {unit}" if unit else "")
        )
    return arr


def _seeds(value: object, n: int) -> np.ndarray:
    """``value`` (one integer or an array of ``n``) as uint32 seeds, each checked to be in range."""
    bounds = "an integer in [0, 4294967295]"
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        if not 0 <= value <= 0xFFFFFFFF:
            raise CommandError(f"seeds: {show(int(value))} is not {bounds}")
        return np.full(n, value, dtype=np.uint32)
    arr = np.asarray(value)
    if arr.ndim == 0 or arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer):
        what = show(value) if arr.ndim == 0 else f"an array of {arr.dtype}"
        raise CommandError(f"seeds: {what} is not {bounds} or an array of {n} of them")
    if arr.shape != (n,):
        raise CommandError(
            f"seeds: an array of shape {tuple(arr.shape)} is not an integer or an array of shape ({n},)"
        )
    bad = np.flatnonzero((arr < 0) | (arr > 0xFFFFFFFF))
    if bad.size:
        i = int(bad[0])
        raise CommandError(f"seeds[{i}]: {show(int(arr[i]))} is not {bounds}")
    return arr.astype(np.uint32)


class _Solo(Breather):
    """A breather of a batch played on a stack of its own (``speak``, ``blend_to``); the batch
    keeps no events, so it emits none."""

    def _emit(self, t: float, kind: str, entry: Entry) -> None:
        pass


def _ramp_of(start: float, end: float, t0: float, duration: float) -> Ramp:
    """A Ramp from ``start`` at ``t0`` to ``end`` over ``duration`` (0: at ``end`` already)."""
    ramp = Ramp(start, t0)
    ramp.to(end, t0, duration)
    return ramp


def _check_pattern(pattern: object) -> None:
    if not isinstance(pattern, Pattern):
        raise CommandError(f"pattern: expected a Pattern, not {type(pattern).__name__}")
    if len(pattern.layers) != 1:
        raise PatternError(
            [
                f"layers: BreatherBatch plays one looping layer; {show(pattern.name)} "
                f"has {len(pattern.layers)} layers (use Breather for layer stacks)"
            ]
        )
    layer = pattern.layers[0]
    cycle = layer.cycle
    problems = []
    if cycle.kind not in KINDS:
        problems.append(
            f"layers[0].cycle.kind: {show(cycle.kind)} is not one of "
            + ", ".join(KINDS)
            + " (BreatherBatch plays breathing cycles; use Breather for holds)"
        )
    elif not cycle.relative:
        problems.append(
            f'layers[0].cycle.domain: {show(cycle.domain)} is not "relative" '
            "(a BreatherBatch sets each breather's period from its rate)"
        )
    if layer.repeat != INFINITE:
        problems.append(
            f'layers[0].repeat: {show(layer.repeat)} is not "infinite" (a BreatherBatch layer loops forever)'
        )
    if problems:
        raise PatternError(problems)


class BreatherBatch:
    """``n`` breathers playing one looping layer, advanced together with numpy.

    pattern: a Pattern of one layer that repeats ``"infinite"``, with a relative cycle of kind
        ``linear``, ``sine``, ``keyframe`` or ``spline`` (e.g. ``respira.affect("panic")``).
    n: the number of breathers (≥ 1).
    rates: breaths/min in [1, 120]; one number for all or an array of ``n`` (default: the
        layer's rate).
    depths: (lo, hi) volumes, 0 ≤ lo < hi ≤ 1; one pair for all or an array of shape (n, 2)
        (default: the layer's depth).
    seeds: 32-bit unsigned integers for the layer's irregularity; one for all or an array of
        ``n`` (default 0, as for ``Breather``: pass ``np.arange(n)`` for breaths that differ).
    phases: in [0, 1), where each breather starts: the fraction of its first run (in time,
        pauses included; that is τ when the cycle has no pauses) already played at time 0.
        One for all or an array of ``n`` (default 0: everyone starts inspiring together).
    balance: thoracic share in [0, 1], one for all or an array of ``n`` (default 0.5); as for a
        ``Breather``, the layer's ``balance`` wins over the pattern's, which wins over this.

    Breather ``i`` at batch time t plays as a ``Breather`` of that layer, rate, depth and seed
    at time t + phase_i·D_i, D_i being the length of its first run; commands act on all
    breathers or on those selected by ``where`` (a boolean mask of shape (n,) or indices).
    """

    def __init__(
        self,
        pattern: Pattern,
        n: int,
        *,
        rates: object = None,
        depths: object = None,
        seeds: object = None,
        phases: object = None,
        balance: object = BALANCE,
    ) -> None:
        _check_pattern(pattern)
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            what = show(n) if isinstance(n, (int, float)) else type(n).__name__
            raise CommandError(f"n: {what} is not a whole number ≥ 1")
        n = int(n)
        layer = pattern.layers[0]
        cycle = layer.cycle
        rate = _floats("rates", layer.rate if rates is None else rates, n, *RATE_RANGE, unit="breaths/min")
        lo, hi = self._check_depths(layer.depth if depths is None else depths, n, depths is None)
        seed = _seeds(0 if seeds is None else seeds, n)
        phase = _floats("phases", 0.0 if phases is None else phases, n, 0.0, 1.0, hi_open=True)
        base: float | np.ndarray = _floats("balance", balance, n, 0.0, 1.0)
        if np.ndim(balance) == 0:
            base = float(base[0])  # one balance for all: no array kept
        if pattern.balance is not None:  # the pattern's balance wins, as in Breather
            base = float(pattern.balance)

        self.n = n
        self.time = 0.0
        self.pattern = pattern
        self.layer = layer
        # the cycle, compiled to arrays
        self._kind = cycle.kind
        self._taus = np.asarray(cycle.taus, dtype=np.float64)
        shape = np.asarray(cycle.shape, dtype=np.float64)
        self._y0 = shape[:-1].copy()
        self._y1 = shape[1:].copy()
        self._dy = self._y1 - self._y0
        self._h = self._taus[1:] - self._taus[:-1]
        slopes = np.asarray(cycle.slopes, dtype=np.float64)
        if slopes.size:  # the PCHIP Hermite cubic of each interval as c0 + c1·a + c2·a² + c3·a³
            y0, y1, hd0, hd1 = self._y0, self._y1, self._h * slopes[:-1], self._h * slopes[1:]
            self._cubic: tuple[np.ndarray, ...] | None = (
                y0,
                hd0,
                -3.0 * y0 - 2.0 * hd0 + 3.0 * y1 - hd1,
                2.0 * y0 + hd0 - 2.0 * y1 + hd1,
            )
        else:
            self._cubic = None
        self._last_segment = len(cycle.taus) - 2
        self._peak = cycle.peak
        self._anchor_tau = max(cycle.taus[1], cycle.peak)  # MODEL §3: τa = max(τ1, τp)
        self._s0 = cycle.shape[0]
        self._pause_in = cycle.post_inspiratory_pause
        self._pause_ex = cycle.post_expiratory_pause
        self._irr = layer.irregularity
        # the balance: the base (Breather's, set by set_balance), and the balance in force, the
        # layer's when it has one, else the base; a breather starts at it (no glide at t = 0).
        # One Ramp for all while every breather has the same, else per breather: the ends, and
        # the glides' starts, times and lengths while some glide
        self._base: float | np.ndarray = base
        first = base if layer.balance is None else float(layer.balance)
        self._ramp: Ramp | None = Ramp(first) if np.ndim(first) == 0 else None  # type: ignore[arg-type]
        self._balance: np.ndarray | None = None if self._ramp is not None else first  # type: ignore[assignment]
        self._bglide: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._bglide_until = -math.inf
        # breathers given speak or blend_to, each played by a Breather of its own
        self._solo: dict[int, _Solo] = {}
        self._serials: np.ndarray | None = None  # entries a breather back from its own has made
        # per breather
        self._seed = seed
        self._rate = rate
        self._lo = lo  # the depth in force (the end of a glide while one is under way)
        self._hi = hi
        period = 60.0 / rate
        if self._irr > 0.0:
            self._hash = _mix32(_mix32(seed ^ np.uint32(GOLDEN)) ^ np.uint32(0))  # serial 0
            self._runs = np.zeros(n, dtype=np.uint32)  # runs started
            period = period * (1.0 + self._irr * _noise(self._hash, self._runs, 0))
            self._amp: np.ndarray | None = 1.0 + self._irr * _noise(self._hash, self._runs, 1)
            self._runs += np.uint32(1)
        else:
            self._hash = self._runs = self._amp = None
        start = -(phase * (period + self._pause_in + self._pause_ex))
        self._start = start
        self._period = period
        self._end = start + period + self._pause_in + self._pause_ex
        self._anchor = np.zeros(n)  # the first run has no anchor
        # allocated when first needed
        self._pending_rate: np.ndarray | None = None  # NaN: none
        self._pending_lo: np.ndarray | None = None
        self._pending_hi: np.ndarray | None = None
        self._glide: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._glide_until = -math.inf  # every glide has ended at this time

    # ----- reading ------------------------------------------------------------------------
    def __len__(self) -> int:
        return self.n

    @property
    def rates(self) -> np.ndarray:
        """The rates in force (breaths/min), a copy; pending ``at_cycle_end`` rates excluded (for a
        breather on its own, the rate of the layer ``set_rate`` addresses)."""
        out = self._rate.copy()
        for i, b in self._solo.items():
            out[i] = b._topmost(lambda e: e.layer.cycle.relative, "rates", "relative cycle").rate
        return out

    def depths(self) -> np.ndarray:
        """The depth (lo, hi) in force now, shape (n, 2) (mid-glide values during a glide; for a
        breather on its own, the depth of the layer ``set_depth`` addresses)."""
        lo, hi = self._depth(self.time, None)
        out = np.stack([lo, hi], axis=1)
        for i, b in self._solo.items():
            out[i] = b._topmost(lambda e: e.layer.cycle.kind != "hold", "depths", "depth").depth(self.time)
        return out

    def volume(self) -> np.ndarray:
        """Respiratory volume ∈ [0, 1] of every breather now, float64 of shape (n,)."""
        v = self._volume(self.time, None)
        for i, b in self._solo.items():
            v[i] = b.volume()
        return v

    def balance(self) -> np.ndarray:
        """Thoracic share ∈ [0, 1] of every breather now, shape (n,)."""
        b = self._balance_at(self.time)
        out = np.full(self.n, b) if np.ndim(b) == 0 else np.array(b, dtype=np.float64)
        for i, solo in self._solo.items():
            out[i] = solo.balance()
        return out

    def weights(self) -> np.ndarray:
        """Morph-target weights now, shape (n, 2), columns in ``TARGETS`` order
        (breathChest, breathBelly), each in [0, 1]."""
        v = self._volume(self.time, None)
        b = self._balance_at(self.time)
        out = np.empty((self.n, len(TARGETS)))
        np.multiply(v, np.minimum(1.0, 2.0 * b), out=out[:, 0])
        np.multiply(v, np.minimum(1.0, 2.0 * (1.0 - b)), out=out[:, 1])
        if self._solo:  # Breather.weights' arithmetic, over the breathers on their own at once
            m = len(self._solo)
            idx = np.fromiter(self._solo, dtype=np.intp, count=m)
            sv = np.fromiter((solo.volume() for solo in self._solo.values()), dtype=np.float64, count=m)
            sb = np.fromiter((solo.balance() for solo in self._solo.values()), dtype=np.float64, count=m)
            out[idx, 0] = sv * np.minimum(1.0, 2.0 * sb)
            out[idx, 1] = sv * np.minimum(1.0, 2.0 * (1.0 - sb))
        return out

    # ----- time ---------------------------------------------------------------------------
    def update(self, dt: float) -> None:
        """Advance every breather by ``dt`` ≥ 0 seconds, starting each one's next runs exactly at
        its cycle ends (several within one ``dt`` if it is long)."""
        if (
            isinstance(dt, (bool, np.bool_))
            or not isinstance(dt, (int, float, np.integer, np.floating))
            or not 0.0 <= dt < math.inf
        ):
            raise CommandError(
                f"dt: {show(dt) if isinstance(dt, (int, float)) else type(dt).__name__}"
                " is not a finite number of seconds ≥ 0"
            )
        t = self.time + float(dt)
        reach = t + SNAP  # a boundary this close ahead counts as reached (MODEL.md §5), as in Breather
        idx = np.flatnonzero(self._end <= reach)
        while idx.size:
            tb = self._end[idx]
            self._start_runs(idx, tb, self._volume(tb, idx))
            idx = idx[self._end[idx] <= reach]
        self.time = t
        if self._glide is not None and t >= self._glide_until:
            self._glide = None  # every glide is over: the depth is its end values from now on
        if self._bglide is not None and t >= self._bglide_until:
            self._bglide = None  # every balance glide is over
        if self._solo:
            self._update_solos(float(dt))

    def _start_runs(self, idx: np.ndarray, tb: np.ndarray, volume: np.ndarray) -> None:
        """``Entry.start_run`` for the breathers ``idx`` whose runs end at ``tb``, anchored at
        ``volume`` (their volumes at ``tb``)."""
        if self._pending_rate is not None:
            pending = self._pending_rate[idx]
            has = ~np.isnan(pending)
            if has.any():
                j = idx[has]
                self._rate[j] = pending[has]
                self._pending_rate[j] = np.nan
        if self._pending_lo is not None:
            assert self._pending_hi is not None
            pending = self._pending_lo[idx]
            has = ~np.isnan(pending)
            if has.any():
                j = idx[has]
                self._lo[j] = pending[has]
                self._hi[j] = self._pending_hi[j]
                self._pending_lo[j] = np.nan
                self._pending_hi[j] = np.nan
                if self._glide is not None:
                    self._glide[3][j] = 0.0  # a jump (duration 0)
        period = 60.0 / self._rate[idx]
        if self._irr > 0.0:
            assert self._runs is not None and self._hash is not None and self._amp is not None
            runs, h = self._runs[idx], self._hash[idx]
            period *= 1.0 + self._irr * _noise(h, runs, 0)
            amp = 1.0 + self._irr * _noise(h, runs, 1)
            self._amp[idx] = amp
            self._runs[idx] = runs + np.uint32(1)
        self._start[idx] = tb
        self._period[idx] = period
        self._end[idx] = tb + period + self._pause_in + self._pause_ex
        lo, hi = self._depth(tb, idx)
        span = hi - lo
        if self._irr > 0.0:
            span *= amp
        self._anchor[idx] = volume - (lo + span * self._s0)

    # ----- commands -----------------------------------------------------------------------
    def set_rate(self, rates: object, transition: str = AT_CYCLE_END, *, where: object = None) -> None:
        """Set the rate (breaths/min, [1, 120]) of every breather, or of those ``where`` selects
        (``rates``: one number or one per selected breather).

        ``at_cycle_end`` (default): each breather's next run uses it. ``immediate``: the run under
        way is re-timed now keeping its position (τ, or the time spent in a pause) and its
        irregularity, so the volume does not jump.
        """
        sel = self._selection(where)
        rate = _floats("rates", rates, self._count(sel), *RATE_RANGE, unit="breaths/min")
        _check_transition(transition)
        self._forward(sel, lambda b, j: b.set_rate(float(rate[j]), transition))
        if transition == AT_CYCLE_END:
            if self._pending_rate is None:
                self._pending_rate = np.full(self.n, np.nan)
            self._pending_rate[sel] = rate
            return
        if self._pending_rate is not None:
            self._pending_rate[sel] = np.nan
        t = self.time
        start, T = self._start[sel], self._period[sel]
        factor = T / (60.0 / self._rate[sel])  # keeps this breath's irregularity
        new = (60.0 / rate) * factor
        x = t - start
        p1 = self._pause_in
        xp = T * self._peak
        x2 = np.where(
            x < xp,
            x * new / T,
            np.where(
                x < xp + p1,
                new * self._peak + (x - xp),
                np.where(x < T + p1, (x - p1) * new / T + p1, new + p1 + (x - T - p1)),
            ),
        )
        start = t - x2
        self._start[sel] = start
        self._period[sel] = new
        self._end[sel] = start + new + p1 + self._pause_ex
        self._rate[sel] = rate
        self._park()

    def set_depth(
        self,
        low: object,
        high: object,
        transition: str = AT_CYCLE_END,
        ramp: float = DEPTH_RAMP,
        *,
        where: object = None,
    ) -> None:
        """Set the depth (lo, hi), 0 ≤ lo < hi ≤ 1, of every breather or of those ``where``
        selects (one number each, or one per selected breather).

        ``at_cycle_end`` (default): from each breather's next run. ``immediate``: lo and hi glide
        from their values now along smoothstep over ``ramp`` seconds ([0.05, 60]).
        """
        sel = self._selection(where)
        m = self._count(sel)
        lo = _floats("low", low, m, 0.0, 1.0)
        hi = _floats("high", high, m, 0.0, 1.0)
        bad = np.flatnonzero(~(lo < hi))
        if bad.size:
            i = int(bad[0])
            name = "depth" if np.ndim(low) == 0 and np.ndim(high) == 0 else f"depth[{i}]"
            raise CommandError(f"{name}: [{show(float(lo[i]))}, {show(float(hi[i]))}] must rise (low < high)")
        ramp = _scalar("ramp", ramp, *RAMP_RANGE, "s")
        _check_transition(transition)
        self._forward(sel, lambda b, j: b.set_depth(float(lo[j]), float(hi[j]), transition, ramp))
        if transition == AT_CYCLE_END:
            if self._pending_lo is None:
                self._pending_lo = np.full(self.n, np.nan)
                self._pending_hi = np.full(self.n, np.nan)
            assert self._pending_hi is not None
            self._pending_lo[sel] = lo
            self._pending_hi[sel] = hi
            return
        if self._pending_lo is not None:
            assert self._pending_hi is not None
            self._pending_lo[sel] = np.nan
            self._pending_hi[sel] = np.nan
        t = self.time
        if ramp > 0.0:
            lo_now, hi_now = self._depth(t, sel)
            if self._glide is None:
                self._glide = (self._lo.copy(), self._hi.copy(), np.zeros(self.n), np.zeros(self.n))
            lo0, hi0, t0, dur = self._glide
            lo0[sel] = lo_now
            hi0[sel] = hi_now
            t0[sel] = t
            dur[sel] = ramp
            self._glide_until = max(self._glide_until, t + ramp)
        elif self._glide is not None:
            self._glide[3][sel] = 0.0
        self._lo[sel] = lo
        self._hi[sel] = hi

    def set_balance(self, balance: object, ramp: float = BALANCE_RAMP, *, where: object = None) -> None:
        """Set the base balance (thoracic share, [0, 1]) of every breather or of those ``where``
        selects (one number, or one per selected breather), as ``Breather.set_balance``: used
        while the layer sets none, the balance glides there from its value now over ``ramp``
        seconds ([0.05, 60]); a layer's own balance stays in force."""
        sel = self._selection(where)
        m = self._count(sel)
        if np.ndim(balance) == 0:
            values = np.full(m, _scalar("balance", balance, 0.0, 1.0))
        else:
            values = _floats("balance", balance, m, 0.0, 1.0)
        ramp = _scalar("ramp", ramp, *RAMP_RANGE, "s")
        self._forward(sel, lambda b, j: b.set_balance(float(values[j]), ramp))
        t = self.time
        if self._ramp is not None and isinstance(sel, slice) and np.ndim(balance) == 0:
            # one for all, and it stays so
            b = float(values[0])
            self._base = b
            if self.layer.balance is None and b != self._ramp.end:
                self._ramp.to(b, t, ramp)
            return
        self._per_breather_balance()
        assert self._balance is not None
        idx = np.arange(self.n) if isinstance(sel, slice) else sel
        base = self._base
        if np.ndim(base) == 0:
            self._base = base = np.full(self.n, base)
        base[idx] = values  # type: ignore[index]
        if self.layer.balance is not None:
            return  # the layer's balance stays in force
        change = values != self._balance[idx]
        if not change.any():
            return
        j = idx[change]
        now = self._balance_at(t)
        if self._bglide is None:
            self._bglide = (self._balance.copy(), np.zeros(self.n), np.zeros(self.n))
        start, t0, dur = self._bglide
        start[j] = now[j]
        t0[j] = t
        dur[j] = ramp
        self._balance[j] = values[change]
        self._bglide_until = max(self._bglide_until, t + ramp)

    # ----- speech and blending: a stack of its own ----------------------------------------
    def speak(
        self, utterance, *, pause: float = 0.25, max_group: float | None = None, where: object = None
    ) -> None:
        """``Breather.speak`` for every breather or for those ``where`` selects: each speaks
        ``utterance`` from now (its word times count from this call), on a Breather of its own
        until the speech is over (see the module's notes)."""
        from . import speech

        sel = self._selection(where)
        if not isinstance(utterance, speech.Utterance):
            raise CommandError("speak: expected an Utterance (from load_utterance or utterance_from_text)")
        pause, max_group = speech.check_options(pause, max_group)
        for i in self._indices(sel):
            self._own(int(i)).speak(utterance, pause=pause, max_group=max_group)

    def blend_to(self, pattern: Pattern, seconds: float, *, where: object = None) -> None:
        """``Breather.blend_to`` for every breather or for those ``where`` selects: each moves to
        ``pattern``'s breathing (one linear or sine layer) over ``seconds`` ∈ [0.05, 600] from
        the end of its breath under way, on a Breather of its own from now on."""
        sel = self._selection(where)
        if not isinstance(pattern, Pattern):
            raise CommandError("blend_to: expected a Pattern")
        seconds = _check_number("seconds", seconds, *BLEND_RANGE, "s")
        blend_target(pattern)
        for i in self._indices(sel):
            self._own(int(i)).blend_to(pattern, seconds)

    def _indices(self, sel: np.ndarray | slice) -> np.ndarray:
        return np.arange(self.n) if isinstance(sel, slice) else sel

    def _forward(self, sel: np.ndarray | slice, command) -> None:
        """Give ``command(breather, j)`` to every selected breather on its own (j: its place in
        the selection)."""
        if not self._solo:
            return
        place = None
        if not isinstance(sel, slice):
            place = np.full(self.n, -1, dtype=np.intp)
            place[sel] = np.arange(sel.size)
        for i, b in self._solo.items():
            j = i if place is None else int(place[i])
            if j >= 0:
                command(b, j)

    def _park(self) -> None:
        """Keep the breathers on their own out of the arrays' cycle ends."""
        if self._solo:
            self._end[list(self._solo)] = math.inf

    def _own(self, i: int) -> _Solo:
        """Breather ``i`` on a Breather of its own (made from its state now, if not yet)."""
        solo = self._solo.get(i)
        if solo is not None:
            return solo
        t = self.time
        solo = _Solo(self.pattern, seed=int(self._seed[i]))
        entry = solo._stack[0]
        entry.rate = float(self._rate[i])
        lo, hi = float(self._lo[i]), float(self._hi[i])
        glide = self._glide
        if glide is not None and glide[3][i] > 0.0 and t < glide[2][i] + glide[3][i]:
            t0, dur = float(glide[2][i]), float(glide[3][i])
            entry.low = _ramp_of(float(glide[0][i]), lo, t0, dur)
            entry.high = _ramp_of(float(glide[1][i]), hi, t0, dur)
        else:
            entry.low, entry.high = Ramp(lo, t), Ramp(hi, t)
        if self._pending_rate is not None and not np.isnan(self._pending_rate[i]):
            entry.pending_rate = float(self._pending_rate[i])
        if self._pending_lo is not None and not np.isnan(self._pending_lo[i]):
            assert self._pending_hi is not None
            entry.pending_depth = (float(self._pending_lo[i]), float(self._pending_hi[i]))
        amp = 1.0
        if self._irr > 0.0:
            assert self._runs is not None and self._amp is not None
            entry.runs = int(self._runs[i])
            amp = float(self._amp[i])
        run = Run(self.layer.cycle, float(self._start[i]), float(self._period[i]), amp)
        run.anchor = float(self._anchor[i])
        run.peak_pending = run.peak_pending and run.peak_time > t
        entry.run = run
        solo._time = t
        solo._next = run.next_time
        if self._serials is not None:
            solo._serial = int(self._serials[i])  # (the noise of a blend's entry depends on it)
        base = self._base
        solo._base_balance = float(base if np.ndim(base) == 0 else base[i])  # type: ignore[index]
        if self._ramp is not None:
            r = self._ramp
            solo._balance = _ramp_of(r.start, r.end, r.t0, r.duration)
        else:
            assert self._balance is not None
            bg = self._bglide
            end = float(self._balance[i])
            if bg is not None and bg[2][i] > 0.0 and t < bg[1][i] + bg[2][i]:
                solo._balance = _ramp_of(float(bg[0][i]), end, float(bg[1][i]), float(bg[2][i]))
            else:
                solo._balance = Ramp(end, t)
        self._solo[i] = solo
        self._end[i] = math.inf
        return solo

    def _update_solos(self, dt: float) -> None:
        for i, solo in list(self._solo.items()):
            left = dt
            while left > MAX_DT:  # a batch's update may be longer than a Breather's
                solo.update(MAX_DT)
                left -= MAX_DT
            solo.update(left)
            stack = solo._stack
            if len(stack) == 1 and stack[0].serial == 0 and not solo._queue:
                self._back(i, solo)  # the speech is over: its own layer again, in the arrays

    def _back(self, i: int, solo: _Solo) -> None:
        """Breather ``i`` from its own Breather back into the arrays (it plays the batch's layer,
        entry 0, nothing queued)."""
        t = self.time
        entry = solo._stack[0]
        run = entry.run
        assert run is not None
        self._rate[i] = entry.rate
        self._start[i] = run.start
        self._period[i] = run.period
        self._end[i] = run.end
        self._anchor[i] = run.anchor
        if self._irr > 0.0:
            assert self._runs is not None and self._amp is not None
            self._runs[i] = entry.runs % 2**32
            self._amp[i] = run.amp
        if entry.pending_rate is not None or self._pending_rate is not None:
            if self._pending_rate is None:
                self._pending_rate = np.full(self.n, np.nan)
            self._pending_rate[i] = np.nan if entry.pending_rate is None else entry.pending_rate
        if entry.pending_depth is not None or self._pending_lo is not None:
            if self._pending_lo is None:
                self._pending_lo = np.full(self.n, np.nan)
                self._pending_hi = np.full(self.n, np.nan)
            assert self._pending_hi is not None
            lo, hi = (np.nan, np.nan) if entry.pending_depth is None else entry.pending_depth
            self._pending_lo[i] = lo
            self._pending_hi[i] = hi
        low, high = entry.low, entry.high
        self._lo[i] = low.end
        self._hi[i] = high.end
        if low.duration > 0.0 and t < low.t0 + low.duration:
            if self._glide is None:
                self._glide = (self._lo.copy(), self._hi.copy(), np.zeros(self.n), np.zeros(self.n))
            lo0, hi0, t0, dur = self._glide
            lo0[i], hi0[i], t0[i], dur[i] = low.start, high.start, low.t0, low.duration
            self._glide_until = max(self._glide_until, low.t0 + low.duration)
        elif self._glide is not None:
            self._glide[3][i] = 0.0
        r = solo._balance
        same = self._ramp is not None and (r.start, r.end, r.t0, r.duration) == (
            self._ramp.start,
            self._ramp.end,
            self._ramp.t0,
            self._ramp.duration,
        )
        if not (same and np.ndim(self._base) == 0 and solo._base_balance == self._base):
            self._per_breather_balance()
            assert self._balance is not None
            if np.ndim(self._base) == 0:
                self._base = np.full(self.n, self._base)
            self._base[i] = solo._base_balance  # type: ignore[index]
            self._balance[i] = r.end
            if r.duration > 0.0 and t < r.t0 + r.duration:
                if self._bglide is None:
                    self._bglide = (self._balance.copy(), np.zeros(self.n), np.zeros(self.n))
                start, t0, dur = self._bglide
                start[i], t0[i], dur[i] = r.start, r.t0, r.duration
                self._bglide_until = max(self._bglide_until, r.t0 + r.duration)
            elif self._bglide is not None:
                self._bglide[2][i] = 0.0
        if self._serials is None:
            self._serials = np.ones(self.n, dtype=np.int64)
        self._serials[i] = solo._serial
        del self._solo[i]

    # ----- internals ----------------------------------------------------------------------
    def _per_breather_balance(self) -> None:
        """From one balance Ramp for all to per-breather arrays (the same values)."""
        r = self._ramp
        if r is None:
            return
        self._ramp = None
        self._balance = np.full(self.n, r.end)
        if r.duration > 0.0 and self.time < r.t0 + r.duration:
            self._bglide = (np.full(self.n, r.start), np.full(self.n, r.t0), np.full(self.n, r.duration))
            self._bglide_until = r.t0 + r.duration

    def _balance_at(self, t: float) -> float | np.ndarray:
        """The balance in force at ``t``: one number for all, or an array (read only)."""
        if self._ramp is not None:
            return self._ramp.value(t)
        end = self._balance
        assert end is not None
        glide = self._bglide
        if glide is None or t >= self._bglide_until:
            return end
        start, t0, dur = glide
        done = (dur <= 0.0) | (t >= t0 + dur)
        with np.errstate(divide="ignore", invalid="ignore"):  # dur 0: those are ``done``
            a = (t - t0) / dur
            mid = start + (end - start) * a * a * (3.0 - 2.0 * a)  # Ramp.value's smoothstep
        mid = np.clip(mid, np.minimum(start, end), np.maximum(start, end))
        return np.where(done, end, np.where(t <= t0, start, mid))

    def _selection(self, where: object) -> np.ndarray | slice:
        if where is None:
            return slice(None)
        arr = np.asarray(where)
        if arr.dtype == np.bool_:
            if arr.shape != (self.n,):
                raise CommandError(f"where: a mask of shape {tuple(arr.shape)} is not of shape ({self.n},)")
            return np.flatnonzero(arr)
        if not np.issubdtype(arr.dtype, np.integer) or arr.ndim > 1:
            raise CommandError(f"where: expected a boolean mask of shape ({self.n},) or an array of indices")
        arr = arr.reshape(-1).astype(np.intp)
        bad = np.flatnonzero((arr < 0) | (arr >= self.n))
        if bad.size:
            i = int(bad[0])
            raise CommandError(f"where[{i}]: {int(arr[i])} is outside [0, {self.n - 1}]")
        if np.unique(arr).size != arr.size:
            raise CommandError("where: an index appears more than once")
        return arr

    def _count(self, sel: np.ndarray | slice) -> int:
        return self.n if isinstance(sel, slice) else int(sel.size)

    def _depth(self, t, idx) -> tuple[np.ndarray, np.ndarray]:
        """The depth (lo, hi) at time ``t`` (a number, or one per breather of ``idx``)."""
        pick = (lambda a: a) if idx is None else operator.itemgetter(idx)
        lo, hi = pick(self._lo), pick(self._hi)
        glide = self._glide
        if glide is None or (np.ndim(t) == 0 and t >= self._glide_until):
            return lo, hi
        lo0, hi0, t0, dur = (pick(a) for a in glide)
        done = (dur <= 0.0) | (t >= t0 + dur)
        before = t <= t0
        with np.errstate(divide="ignore", invalid="ignore"):  # dur 0: those are ``done``
            a = (t - t0) / dur

            def value(start, end):
                mid = start + (end - start) * a * a * (3.0 - 2.0 * a)  # Ramp.value's smoothstep
                return np.where(done, end, np.where(before, start, mid))

            return value(lo0, lo), value(hi0, hi)

    def _tau(self, x: np.ndarray, period: np.ndarray) -> np.ndarray:
        """``Run.tau``: cycle time τ ∈ [0, 1] at local time ``x`` of runs of ``period`` s."""
        p1 = self._pause_in
        if p1 == 0.0:
            # inspiration and expiration are one straight map, then τ = 1 in the end pause
            tau = x / period
            return np.clip(tau, 0.0, 1.0, out=tau)
        # the time spent in the post-inspiratory pause, min(max(x − xp, 0), P1), does not advance τ
        paused = period * self._peak
        np.subtract(x, paused, out=paused)
        np.clip(paused, 0.0, p1, out=paused)
        tau = x - paused
        tau /= period
        return np.clip(tau, 0.0, 1.0, out=tau)

    def _shape(self, tau: np.ndarray) -> np.ndarray:
        """``Cycle.__call__`` for τ ∈ [0, 1]: one interval-seek, then the kind's interpolant."""
        inner = self._taus[1:-1]
        if inner.size <= _FEW_KNOTS:
            # k = #{inner knots τ_j ≤ τ}: bisect_right − 1, clamped; a few comparisons beat
            # np.searchsorted's per-element binary search on so small a table
            k = np.zeros(tau.shape, dtype=np.intp)
            for knot in inner:
                k += tau >= knot
        else:
            k = np.searchsorted(self._taus, tau, side="right")
            k -= 1
            np.clip(k, 0, self._last_segment, out=k)
        a = tau - self._taus[k]
        a /= self._h[k]
        kind = self._kind
        if kind == "spline":
            assert self._cubic is not None
            c0, c1, c2, c3 = self._cubic
            s = c3[k]
            s *= a
            s += c2[k]
            s *= a
            s += c1[k]
            s *= a
            s += c0[k]
            return s
        if kind == "sine":
            a *= math.pi
            np.cos(a, out=a)
            a *= -0.5
            a += 0.5  # 0.5 − 0.5·cos(πa)
        s = self._dy[k]
        s *= a
        s += self._y0[k]
        return s

    def _volume(self, t, idx) -> np.ndarray:
        """``Run.volume`` of every breather (``idx`` None) or of ``idx``, at ``t`` (a number or one
        time per breather)."""
        pick = (lambda a: a) if idx is None else operator.itemgetter(idx)
        period = pick(self._period)
        tau = self._tau(t - pick(self._start), period)
        s = self._shape(tau)
        lo, hi = self._depth(t, idx)
        v = hi - lo
        if self._amp is not None:
            v *= pick(self._amp)
        v *= s
        v += lo
        # the anchor, decaying over the inspiration: anchor · max(0, 1 − τ/τa)
        tau /= self._anchor_tau
        np.subtract(1.0, tau, out=tau)
        np.maximum(tau, 0.0, out=tau)
        tau *= pick(self._anchor)
        v += tau
        return np.clip(v, 0.0, 1.0, out=v)

    @staticmethod
    def _check_depths(value: object, n: int, default: bool) -> tuple[np.ndarray, np.ndarray]:
        arr = np.asarray(value)
        if arr.dtype == np.bool_ or not (
            np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
        ):
            raise CommandError(
                f"depths: expected a pair (lo, hi) or an array of shape ({n}, 2), "
                f"not {show(value) if arr.ndim == 0 else 'an array of ' + str(arr.dtype)}"
            )
        if arr.shape == (2,):
            pair = True
            arr = np.broadcast_to(arr, (n, 2))
        elif arr.shape == (n, 2):
            pair = False
        else:
            raise CommandError(
                f"depths: an array of shape {tuple(arr.shape)} is not a pair (lo, hi) or of shape ({n}, 2)"
            )
        arr = arr.astype(np.float64)
        lo, hi = arr[:, 0].copy(), arr[:, 1].copy()

        def where(i: int, j: int | None = None) -> str:
            base = "depths" if pair else f"depths[{i}]"
            return base if j is None else f"{base}[{j}]"

        for j, col in enumerate((lo, hi)):
            bad = np.flatnonzero(~np.isfinite(col))
            if bad.size:
                i = int(bad[0])
                raise CommandError(f"{where(i, j)}: {show(float(col[i]))} is not a finite number")
            bad = np.flatnonzero((col < 0.0) | (col > 1.0))
            if bad.size:
                i = int(bad[0])
                raise CommandError(f"{where(i, j)}: {show(float(col[i]))} is outside [0, 1]")
        if not default:  # a layer's own depth may be flat (a keyframe cycle of equal volumes)
            bad = np.flatnonzero(~(lo < hi))
            if bad.size:
                i = int(bad[0])
                raise CommandError(
                    f"{where(i)}: [{show(float(lo[i]))}, {show(float(hi[i]))}] must rise (low < high)"
                )
        return lo, hi
