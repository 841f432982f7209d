"""Plots of respiratory volume over time (matplotlib, Agg backend; PNG files).

- :func:`plot_timelines`: one line per stimulus, events marked, legend, grid.
- :func:`plot_all`: one PNG per pattern (neutral + the 14 states) and ``all.png``, small
  multiples on a common time axis.
- :func:`plot_figure1`: the paper's Figure 1, (a) a linear cycle (neutral) and (b) a keyframe
  cycle with an inspiratory pause (the ``startle`` gesture), drawn by the engine itself.

Figures are built with :class:`matplotlib.figure.Figure` on a ``FigureCanvasAgg``, so plotting
never touches pyplot's global state or needs a display.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..breather import Breather
from ..errors import js_number
from ..events import INSPIRATION_ONSET, INSPIRATION_PEAK
from ..library import DEFAULT_PRESETS, STATES, gestures, neutral, state
from ..pattern import INFINITE, Layer, Pattern
from ..timeline import stimulus

DPI = 100
SINGLE_SIZE = (11.0, 4.8)  # inches: 1100 × 480 px
ALL_SIZE = (16.0, 15.0)  # 1600 × 1500 px
FIGURE1_SIZE = (12.0, 4.6)  # 1200 × 460 px
NAMES = ("neutral",) + STATES
CONTROL_STYLE = {"color": "0.55", "lw": 1.3, "ls": (0, (4, 2))}
EVENT_COLOR = "#c0392b"


def _figure(size: tuple[float, float]) -> Figure:
    fig = Figure(figsize=size, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=DPI, format="png")
    return path


def _ylim(timelines: Sequence[stimulus.Timeline]) -> float:
    top = max(float(tl.volume.max()) for tl in timelines) * 100.0
    return max(50.0, math.ceil((top + 8.0) / 10.0) * 10.0)


def _at(tl: stimulus.Timeline, times: Sequence[float]) -> np.ndarray:
    return np.interp(times, tl.t, tl.volume) * 100.0


def _draw(
    ax,
    tl: stimulus.Timeline,
    color: str,
    label: str,
    *,
    marks: bool = True,
    changes: bool = True,
    names: bool = False,
    lw: float = 2.0,
    marker_size: float = 7.5,
) -> None:
    """One stimulus: its curve, inspiration onsets (▲) and peaks (▼), layer changes (dotted)
    and the eliciting event (red dashed)."""
    ax.plot(tl.t, tl.volume * 100.0, color=color, lw=lw, label=label, zorder=3, solid_joinstyle="miter")
    if marks:
        for kind, marker in ((INSPIRATION_ONSET, "^"), (INSPIRATION_PEAK, "v")):
            times = [e.time for e in tl.events if e.type == kind]
            ax.plot(
                times,
                _at(tl, times),
                ls="none",
                marker=marker,
                ms=marker_size,
                color=color,
                mec="white",
                mew=0.8,
                zorder=4,
            )
    if changes:
        top = ax.get_ylim()[1]
        for time, text in change_labels(tl):
            ax.axvline(time, color=color, lw=0.9, ls=":", zorder=2)
            if names:
                ax.annotate(
                    text,
                    (time, top),
                    xytext=(3, -3),
                    textcoords="offset points",
                    ha="left",
                    va="top",
                    fontsize=8.5,
                    color=color,
                    rotation=90,
                )
    if tl.event_time is not None:
        ax.axvline(tl.event_time, color=EVENT_COLOR, lw=1.6, ls="--", zorder=2)


def _legend_proxies(has_event: bool, has_changes: bool, has_control: bool) -> list[Line2D]:
    k = "0.2"
    items = [
        Line2D([], [], ls="none", marker="^", color=k, mec="white", label="inspiration onset"),
        Line2D([], [], ls="none", marker="v", color=k, mec="white", label="inspiration peak"),
    ]
    if has_changes:
        items.append(Line2D([], [], color=k, lw=0.9, ls=":", label="layer change"))
    if has_event:
        items.append(Line2D([], [], color=EVENT_COLOR, lw=1.6, ls="--", label="eliciting event"))
    if has_control:
        items.append(Line2D([], [], label="control (neutral)", **CONTROL_STYLE))
    return items


def _style(ax, seconds: float, ylim: float) -> None:
    ax.set_xlim(0.0, seconds)
    ax.set_ylim(0.0, ylim)
    ax.grid(True, color="0.88", lw=0.8)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _pct(x: float) -> str:
    return js_number(round(x * 100.0, 1))


def describe(pattern: Pattern | None) -> str:
    """A short summary of a pattern's layers in play order, e.g. ``40 bpm 5–40 %``."""
    if pattern is None:
        return ""
    return " → ".join(describe_layer(layer) for layer in pattern.layers)


def describe_layer(layer: Layer) -> str:
    """``40 bpm 5–40 %`` (relative cycles), ``sigh 3 s`` (absolute), ``hold 1 s``; pauses and
    repeats appended."""
    cycle = layer.cycle
    if cycle.kind == "hold":
        return f"hold {js_number(cycle.length)} s"
    lo, hi = layer.depth
    if cycle.relative:
        text = f"{js_number(round(layer.rate, 2))} bpm {_pct(lo)}–{_pct(hi)} %"
    else:
        text = f"{layer.name} {js_number(cycle.length)} s"
    if cycle.post_inspiratory_pause:
        text += f" +{js_number(cycle.post_inspiratory_pause)} s pause"
    if cycle.post_expiratory_pause:
        text += f" +{js_number(cycle.post_expiratory_pause)} s end pause"
    if layer.repeat != float("inf") and layer.repeat > 1:
        text += f" ×{int(layer.repeat)}"
    return text


def change_labels(tl: stimulus.Timeline) -> list[tuple[float, str]]:
    """(time, label) of each change of the playing layer after t = 0. Layers play in order and
    a change is a push or a pop, so the k-th change after the start of a pattern is its layer k
    (the name confirms it); the label then says what that layer does."""
    out = []
    layers: tuple[Layer, ...] = tl.pattern.layers if tl.pattern else ()
    k = 0
    for change in tl.changes():
        if tl.event is not None and tl.event_time is not None and change.time == tl.event_time:
            layers, k = tl.event.layers, 0
        elif change.time > 0.0:
            k += 1
        if change.time <= 0.0:
            continue
        label = change.layer
        if k < len(layers) and layers[k].name == change.layer:
            desc = describe_layer(layers[k])
            label = desc if desc.startswith(change.layer) else f"{change.layer}: {desc}"
        out.append((change.time, label))
    return out


def _label(tl: stimulus.Timeline) -> str:
    name = tl.name if tl.condition == "expressive" else f"{tl.name} (control)"
    text = describe(tl.pattern)
    if tl.event is not None and tl.event_time is not None:
        text += f"; at {js_number(tl.event_time)} s: " + describe(tl.event)
    return f"{name}: {text}" if text else name


def _title(tl: stimulus.Timeline) -> str:
    if tl.name == "neutral" and tl.duration is None:
        return "neutral (quiet breathing: the control condition of every state)"
    video = f", {js_number(tl.duration)} s video" if tl.duration else ""
    event = f", event at {js_number(tl.event_time)} s" if tl.event_time is not None else ""
    presets = "" if tl.presets == DEFAULT_PRESETS or tl.duration is None else f", {tl.presets}"
    return f"{tl.name} ({tl.condition} condition{presets}{video}{event})"


def _paper(tl: stimulus.Timeline) -> str:
    if tl.name not in STATES or tl.duration is None:
        return ""
    if tl.condition == "control":
        return "control condition: neutral respiration, 15 breaths/min, 5–25 %."
    found = state(tl.name, tl.presets)
    if found.change is not None:
        return f"{tl.presets}: changed from the paper's (why: spec/presets/{tl.presets}.json)"
    return found.paper


def plot_timelines(
    timelines: Sequence[stimulus.Timeline],
    path: str | Path,
    *,
    control: bool = False,
    title: str | None = None,
) -> Path:
    """Respiratory volume (%) over time, one line per timeline; writes a PNG and returns its path.

    control: also draw each state's control (neutral) curve, grey dashed.
    """
    if not timelines:
        raise ValueError("plot_timelines: nothing to plot")
    fig = _figure(SINGLE_SIZE)
    ax = fig.add_subplot()
    seconds = max(tl.seconds for tl in timelines)
    _style(ax, seconds, _ylim(timelines))
    single = len(timelines) == 1
    drawn_control = False
    for i, tl in enumerate(timelines):
        color = f"C{i % 10}"
        if control and tl.condition == "expressive" and tl.name != "neutral" and tl.duration is not None:
            ctl = stimulus.timeline(tl.name, "control", tl.seconds, tl.fps, presets=tl.presets)
            ax.plot(ctl.t, ctl.volume * 100.0, zorder=2, **CONTROL_STYLE)
            drawn_control = True
        _draw(ax, tl, color, _label(tl), names=single)
    has_changes = any(c.time > 0 for tl in timelines for c in tl.changes())
    has_event = any(tl.event_time is not None for tl in timelines)
    fig.legend(
        handles=ax.get_legend_handles_labels()[0], loc="outside lower left", frameon=False, fontsize=9.5
    )
    proxies = _legend_proxies(has_event, has_changes, drawn_control)
    fig.legend(
        handles=proxies,
        loc="outside lower right",
        ncols=math.ceil(len(proxies) / 2),
        frameon=False,
        fontsize=9,
    )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("respiratory volume (% of maximum)")
    if title is None:
        title = (
            _title(timelines[0])
            if single
            else "Respiratory volume: " + ", ".join(tl.name for tl in timelines)
        )
    fig.suptitle(title, x=0.01, ha="left", fontsize=13)
    paper = _paper(timelines[0]) if single else ""
    if paper:
        ax.set_title("Paper: " + paper, loc="left", fontsize=9.5, color="0.35")
    return _save(fig, Path(path))


def plot_all(
    folder: str | Path,
    *,
    condition: str = "expressive",
    fps: float = stimulus.PLOT_FPS,
    seconds: float | None = None,
    presets: str = DEFAULT_PRESETS,
) -> list[Path]:
    """``<name>.png`` for neutral and each of the 14 states of a preset set (with the control
    curve for reference), then ``all.png``: small multiples on a common time axis, the part
    after each video's end shaded. Returns the 16 paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in NAMES:
        tl = stimulus.timeline(name, condition, seconds, fps, presets=presets)
        written.append(plot_timelines([tl], folder / f"{name}.png", control=condition == "expressive"))
    written.append(
        plot_grid(folder / "all.png", condition=condition, fps=fps, seconds=seconds, presets=presets)
    )
    return written


def plot_grid(
    path: str | Path,
    *,
    condition: str = "expressive",
    fps: float = stimulus.PLOT_FPS,
    seconds: float | None = None,
    presets: str = DEFAULT_PRESETS,
) -> Path:
    """The 15 patterns (of a preset set) as small multiples (5 rows × 3 columns), one time axis
    for all."""
    durations = [stimulus.timeline(n, condition, seconds, 1.0, presets=presets).seconds for n in NAMES]
    span = seconds if seconds is not None else max(durations)
    timelines = [stimulus.timeline(n, condition, span, fps, presets=presets) for n in NAMES]
    fig = _figure(ALL_SIZE)
    axes = fig.subplots(5, 3, sharex=True, sharey=True)
    ylim = _ylim(timelines)
    for ax, tl, video in zip(axes.flat, timelines, durations, strict=True):
        _style(ax, span, ylim)
        if condition == "expressive" and tl.name != "neutral":
            ctl = stimulus.timeline(tl.name, "control", span, fps, presets=tl.presets)
            ax.plot(ctl.t, ctl.volume * 100.0, zorder=2, **{**CONTROL_STYLE, "lw": 1.0})
        _draw(ax, tl, "C0", tl.name, lw=1.6, marker_size=4.0)
        if tl.duration is not None and video < span:
            ax.axvspan(video, span, color="0.93", zorder=0)
        if tl.duration is not None and span - video >= 2.5:
            ax.text(video + 0.15, ylim * 0.95, "after the video", fontsize=8, color="0.45", va="top")
        head = tl.name if tl.duration is None else f"{tl.name}  ({js_number(video)} s)"
        ax.set_title(head, loc="left", fontsize=11, fontweight="bold")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("RV %")
    handles = [Line2D([], [], color="C0", lw=1.6, label=f"{condition} condition")]
    handles += _legend_proxies(True, True, condition == "expressive")
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False, fontsize=10)
    fig.suptitle(
        "Respiratory volume of neutral and the 14 states of the study (de Melo et al. 2010)", fontsize=14
    )
    return _save(fig, Path(path))


# ----- Figure 1 ---------------------------------------------------------------------------
def knots(layer: Layer) -> tuple[np.ndarray, np.ndarray]:
    """The (time s, volume) knots of one run of ``layer``'s cycle, pauses included."""
    cycle = layer.cycle
    period = 60.0 / layer.rate if cycle.relative else float(cycle.length)
    lo, hi = layer.depth
    times, volumes = [], []
    for k, (tau, s) in enumerate(zip(cycle.taus, cycle.shape, strict=True)):
        shift = cycle.post_inspiratory_pause if k > cycle.peak_index else 0.0
        times.append(tau * period + shift)
        volumes.append(lo + (hi - lo) * s)
        if k == cycle.peak_index and cycle.post_inspiratory_pause > 0:
            times.append(tau * period + cycle.post_inspiratory_pause)
            volumes.append(lo + (hi - lo) * s)
    if cycle.post_expiratory_pause > 0:
        times.append(times[-1] + cycle.post_expiratory_pause)
        volumes.append(volumes[-1])
    return np.asarray(times), np.asarray(volumes)


def _one_cycle(layers: tuple[Layer, ...], fps: float = 1000.0) -> tuple[np.ndarray, np.ndarray, float]:
    """Sample the first run of ``layers`` (on a neutral base) from rest: (t, volume, length)."""
    rest = () if layers[-1].repeat == INFINITE else neutral().layers
    pattern = Pattern(tuple(layers) + rest, name="figure1")
    breather = Breather(pattern)
    first = breather.drain_events()
    assert first, "a breather starts with events"
    end = None
    t, v = [0.0], [breather.volume()]
    step = 1.0 / fps
    while end is None:
        breather.update(step)
        t.append(breather.time)
        v.append(breather.volume())
        ends = [e.time for e in breather.drain_events() if e.type == "cycle_end"]
        if ends:
            end = ends[0]
    t_arr, v_arr = np.asarray(t), np.asarray(v)
    keep = t_arr <= end + 1e-12
    t_arr, v_arr = np.append(t_arr[keep], end), np.append(v_arr[keep], np.interp(end, t, v))
    return t_arr, v_arr, end


def plot_figure1(path: str | Path) -> Path:
    """The paper's Figure 1: two respiration cycles, (a) linear (neutral: 15 breaths/min,
    5–25 %) and (b) keyframe with an inspiratory pause (the ``startle`` gesture); RV% on y."""
    base = neutral().layers[0]
    startle = gestures()["startle"]
    fig = _figure(FIGURE1_SIZE)
    axes = fig.subplots(1, 2, sharey=True, width_ratios=(4.0, 2.2))
    panels = (
        (axes[0], (base,), "(a) linear (e.g., neutral): 15 breaths/min, 5–25 %"),
        (axes[1], startle, "(b) keyframe with inspiratory pause (e.g., startle)"),
    )
    for ax, layers, title in panels:
        t, v, end = _one_cycle(layers)
        layer = layers[0]
        kt, kv = knots(layer)
        _style(ax, end, 60.0)
        ax.set_xlim(-0.04 * end, end * 1.04)
        ax.plot(t, v * 100.0, color="C0", lw=2.4, zorder=3, label="respiratory volume")
        given = _given(layer)
        ax.plot(
            kt[given],
            kv[given] * 100.0,
            ls="none",
            marker="o",
            ms=7.5,
            color="C0",
            mec="white",
            mew=1.2,
            zorder=4,
            label="keyframes" if layer.cycle.kind == "keyframe" else "cycle knots",
        )
        if not given.all():
            ax.plot(
                kt[~given],
                kv[~given] * 100.0,
                ls="none",
                marker="o",
                ms=7,
                color="white",
                mec="C0",
                mew=1.6,
                zorder=4,
                label="end of the pause",
            )
        ax.set_title(title, loc="left", fontsize=11.5)
        ax.set_xlabel("time (s)")
        peak_at = kt[layer.cycle.peak_index]
        hi = layer.depth[1]
        pause = layer.cycle.post_inspiratory_pause
        _bracket(ax, 0.0, peak_at, hi * 100 + 9.0, "inspiration")
        if pause > 0:
            _bracket(ax, peak_at, peak_at + pause, hi * 100 + 3.0, f"inspiratory pause ({pause:g} s)")
        _bracket(ax, peak_at + pause, end, hi * 100 + 9.0, "expiration")
        ax.legend(loc="lower center", frameon=False, fontsize=9)
    axes[0].set_ylabel("RV%")
    fig.suptitle(
        'Figure 1. Two respiration cycles, drawn by the engine. "RV%": respiratory volume percentage.',
        x=0.01,
        ha="left",
        fontsize=12,
    )
    return _save(fig, Path(path))


def _given(layer: Layer) -> np.ndarray:
    """Which of :func:`knots`' points are the cycle's own knots (not the end of a pause)."""
    cycle = layer.cycle
    flags = []
    for k in range(len(cycle.taus)):
        flags.append(True)
        if k == cycle.peak_index and cycle.post_inspiratory_pause > 0:
            flags.append(False)
    if cycle.post_expiratory_pause > 0:
        flags.append(False)
    return np.asarray(flags)


def _bracket(ax, x0: float, x1: float, y: float, text: str) -> None:
    ax.annotate(
        "",
        (x0, y),
        (x1, y),
        arrowprops={"arrowstyle": "<->", "color": "0.35", "lw": 1.0, "shrinkA": 0, "shrinkB": 0},
    )
    ax.text((x0 + x1) / 2.0, y + 0.8, text, ha="center", va="bottom", fontsize=9, color="0.25")
