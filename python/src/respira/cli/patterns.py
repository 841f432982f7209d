"""The patterns' commands: ``respira affects``, ``respira curve`` and ``respira plot``.

    respira affects [--format text|json]
    respira curve STATE [--seconds S] [--fps F] [--format csv|json] [--condition expressive|control]
                  [--speech FILE.json]
    respira curve --valence V --arousal A [--seconds S] [--fps F] [--format csv|json]
    respira plot STATE… -o FILE.png | --all -o DIR | --figure1 -o FILE.png

STATE is ``neutral``, one of the 14 states of the study, or the path of a pattern JSON file.
``affects`` and ``curve`` need the core alone; ``plot`` the ``plot`` extra (matplotlib).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .. import timeline as curve
from ..circumplex import affect_at
from ..errors import CommandError, PatternError, js_number
from ..library import (
    CONDITIONS,
    DEFAULT_PRESETS,
    PRESET_SETS,
    STATES,
    Affect,
    affects,
    gestures,
    neutral,
    state,
)
from ..pattern import INFINITE, Layer, Pattern, load_pattern
from .runner import CliError, command


# ----- subjects: state names or pattern files ---------------------------------------------
def looks_like_path(subject: str) -> bool:
    return subject.endswith(".json") or "/" in subject or "\\" in subject or Path(subject).is_file()


def read_pattern(path: str, presets: str = DEFAULT_PRESETS) -> Pattern:
    """Load and validate a pattern JSON file (it may refer to the gestures of the preset set
    ``presets``)."""
    text = Path(path).read_text(encoding="utf-8")  # OSError: missing, a folder, unreadable
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as error:
        raise CliError(
            f"{path}: line {error.lineno} column {error.colno}: not valid JSON ({error.msg})"
        ) from None
    try:
        pattern = load_pattern(raw, gestures(presets))
    except PatternError as error:
        n = len(error.problems)
        raise PatternError(
            [f"{path}: not a valid pattern ({n} problem{'s' if n != 1 else ''})"]
            + [f"  {p}" for p in error.problems]
        ) from None
    if pattern.name == "pattern" and not (isinstance(raw, dict) and "name" in raw):
        pattern = Pattern(pattern.layers, Path(path).stem, pattern.description, pattern.balance)
    return pattern


def subject(name: str, presets: str = DEFAULT_PRESETS) -> str | Pattern:
    """A state name as is (checked by :func:`curve.timeline`), or the pattern of a file (its
    gestures those of the preset set ``presets``)."""
    if name == "neutral" or name in affects() or not looks_like_path(name):
        return name
    return read_pattern(name, presets)


# ----- respira affects --------------------------------------------------------------------
def presets_option(parser: argparse.ArgumentParser) -> None:
    """``--presets NAME``: the preset set whose states are meant (default paper2010)."""
    parser.add_argument(
        "--presets",
        choices=PRESET_SETS,
        default=DEFAULT_PRESETS,
        help="the preset set: paper2010 (the paper's, default) or respira2026 (spec/presets/)",
    )


def presets_subject(name: str, presets: str) -> str | Pattern | Affect:
    """:func:`subject`, with a state name resolved in the preset set ``presets``."""
    found = subject(name, presets)
    return state(found, presets) if isinstance(found, str) and found in STATES else found


def _num(x: float, digits: int = 3) -> str:
    return js_number(round(x, digits))


def layer_row(layer: Layer) -> dict:
    """The parameters of one layer, derived from the loaded :class:`Layer`."""
    cycle = layer.cycle
    if cycle.kind == "hold":
        length, rate, depth = cycle.length, None, None
    elif cycle.relative:
        rate = layer.rate
        length = 60.0 / rate
        depth = layer.depth
    else:
        length = cycle.length
        rate = 60.0 / length  # type: ignore[operator]
        depth = layer.depth
    return {
        "layer": layer.name,
        "kind": cycle.kind,
        "domain": cycle.domain,
        "rate": rate,
        "breathing": length,
        "length": length + cycle.post_inspiratory_pause + cycle.post_expiratory_pause,
        "depth": list(depth) if depth else None,
        "post_inspiratory_pause": cycle.post_inspiratory_pause,
        "post_expiratory_pause": cycle.post_expiratory_pause,
        "repeat": "infinite" if layer.repeat == INFINITE else int(layer.repeat),
        "balance": layer.balance,
    }


def affect_rows(presets: str = DEFAULT_PRESETS) -> list[dict]:
    """neutral and the 14 states (paper order) of a preset set: layers, event, video length and
    face (and, for a set other than paper2010, per state what its staging holds still and why
    the set changes it)."""
    out = [
        {
            "state": "neutral",
            "layers": [layer_row(x) for x in neutral().layers],
            "event_time": None,
            "event_layers": [],
            "duration": None,
            "face": None,
        }
    ]
    for name, a in affects(presets).items():
        row = _affect_row(name, a)
        if presets != DEFAULT_PRESETS:
            row.update(still=list(a.still), change=a.change)
        out.append(row)
    return out


def _affect_row(name: str, a: Affect) -> dict:
    return {
        "state": name,
        "layers": [layer_row(x) for x in a.pattern.layers],
        "event_time": a.event_time,
        "event_layers": [layer_row(x) for x in a.event.layers] if a.event else [],
        "duration": a.duration,
        "face": {"preset": a.face.preset, "weight": a.face.weight, "timing": a.face.timing},
    }


HEADER = (
    "state",
    "layer",
    "kind",
    "rate/bpm",
    "length/s",
    "depth/%",
    "pauses/s",
    "repeat",
    "balance",
    "event/s",
    "video/s",
    "face",
)


def _cells(row: dict) -> list[str]:
    pauses = []
    if row["post_inspiratory_pause"]:
        pauses.append("in " + _num(row["post_inspiratory_pause"]))
    if row["post_expiratory_pause"]:
        pauses.append("ex " + _num(row["post_expiratory_pause"]))
    depth = row["depth"]
    kind = row["kind"] + (" (abs)" if row["domain"] == "absolute" and row["kind"] != "hold" else "")
    return [
        row["layer"],
        kind,
        "-"
        if row["rate"] is None
        else _num(row["rate"], 2)
        if row["domain"] == "relative"
        else f"({_num(row['rate'], 2)})",
        _num(row["length"]),
        "-" if depth is None else f"{_num(depth[0] * 100, 1)}-{_num(depth[1] * 100, 1)}",
        ", ".join(pauses) or "-",
        "inf" if row["repeat"] == "infinite" else str(row["repeat"]),
        "-" if row["balance"] is None else _num(row["balance"]),
    ]


def affects_table(rows: list[dict]) -> str:
    """A fixed-width text table: one line per layer; an event's layers follow, marked ``@``."""
    lines: list[list[str]] = [list(HEADER)]
    for row in rows:
        face = row["face"]
        face_text = (
            "-"
            if face is None
            else (
                face["preset"]
                + ("" if face["weight"] == 1 else f" {_num(face['weight'])}")
                + f" ({face['timing']})"
            )
        )
        extra = [
            "-" if row["event_time"] is None else _num(row["event_time"]),
            "-" if row["duration"] is None else _num(row["duration"]),
            face_text,
        ]
        first = True
        for layer in row["layers"]:
            lines.append([row["state"] if first else ""] + _cells(layer) + (extra if first else ["", "", ""]))
            first = False
        for i, layer in enumerate(row["event_layers"]):
            cells = _cells(layer)
            cells[0] = ("@ " if i == 0 else "  ") + cells[0]
            lines.append([""] + cells + ["", "", ""])
    widths = [max(len(line[c]) for line in lines) for c in range(len(HEADER))]
    right = {3, 4, 8, 9, 10}  # numeric columns

    def fmt(line: list[str]) -> str:
        return "  ".join(
            cell.rjust(w) if c in right else cell.ljust(w)
            for c, (cell, w) in enumerate(zip(line, widths, strict=True))
        ).rstrip()

    out = [fmt(lines[0]), fmt(["-" * w for w in widths])] + [fmt(line) for line in lines[1:]]
    note = (
        "length: one cycle with its pauses (in = post-inspiratory, ex = post-expiratory); "
        "(rate): of an absolute\ncycle (abs), 60 / its breathing time; @: the layers the "
        "state's event switches to (set_pattern\nimmediate at event/s); video: the stimulus "
        "length; the control condition plays neutral."
    )
    return "\n".join(out) + "\n\n" + note + "\n"


def cmd_affects(args: argparse.Namespace) -> int:
    rows = affect_rows(args.presets)
    if args.format == "json":
        sys.stdout.write(json.dumps(rows, indent=2) + "\n")
    else:
        sys.stdout.write(affects_table(rows))
        changed = [r for r in rows if r.get("change")]
        if changed:
            sys.stdout.write(
                f"\n{args.presets} changes from paper2010 (spec/presets/{args.presets}.json): "
                + ", ".join(
                    r["state"] + (" (still: " + ", ".join(r["still"]) + ")" if r["still"] else "")
                    for r in changed
                )
                + "\n"
            )
    return 0


# ----- respira curve ----------------------------------------------------------------------
def _check_sampling(args: argparse.Namespace) -> None:
    if args.seconds is not None:
        curve.check_seconds(args.seconds, "--seconds")
    curve.check_fps(args.fps, "--fps")


def affect_subject(args: argparse.Namespace) -> Pattern | None:
    """``--valence V --arousal A``: the pattern of that point (``affect_at``), else None."""
    if args.valence is None and args.arousal is None:
        return None
    if args.valence is None or args.arousal is None:
        raise CliError("--valence and --arousal go together (give both)")
    if args.state is not None:
        raise CliError(f"give STATE or --valence/--arousal, not both (STATE {args.state!r})")
    try:
        return affect_at(args.valence, args.arousal)
    except CommandError as error:
        raise CliError(f"--{error}") from None


def cmd_curve(args: argparse.Namespace) -> int:
    _check_sampling(args)
    point = affect_subject(args)
    if point is None and args.state is None:
        raise CliError("give STATE (neutral, a state, a pattern file) or --valence V --arousal A")
    if args.speech is not None:  # issue 14: the breathing of a speaker, spoken from t = 1 s
        from ..timeline.spoken import read_utterance, spoken_timeline

        tl = spoken_timeline(
            point or presets_subject(args.state, args.presets),
            read_utterance(args.speech),
            args.condition,
            args.seconds,
            args.fps,
        )
    else:
        tl = curve.timeline(
            point or subject(args.state, args.presets),
            args.condition,
            args.seconds,
            args.fps,
            presets=args.presets,
        )
    if args.format == "json":
        sys.stdout.write(json.dumps(tl.to_json()) + "\n")
    else:
        sys.stdout.write(tl.to_csv())
    return 0


# ----- respira plot -----------------------------------------------------------------------
def cmd_plot(args: argparse.Namespace) -> int:
    from .. import plot  # matplotlib only when plotting

    _check_sampling(args)
    modes = sum((bool(args.states), args.all, args.figure1))
    if modes != 1:
        raise CliError("give STATE… or --all or --figure1 (exactly one of them)")
    out = Path(args.output)
    if args.all:
        paths = plot.plot_all(
            out, condition=args.condition, fps=args.fps, seconds=args.seconds, presets=args.presets
        )
        for p in paths:
            print(p)
        return 0
    if out.suffix.lower() != ".png":
        raise CliError(f"-o: {str(out)!r} is not a .png file name")
    if not out.parent.is_dir():
        raise CliError(f"-o: the folder {str(out.parent)!r} does not exist")
    if args.figure1:
        plot.plot_figure1(out)
    else:
        timelines = [
            curve.timeline(
                subject(s, args.presets), args.condition, args.seconds, args.fps, presets=args.presets
            )
            for s in args.states
        ]
        plot.plot_timelines(timelines, out, control=args.with_control)
    print(out)
    return 0


# ----- registration -----------------------------------------------------------------------
def register(sub: argparse._SubParsersAction) -> None:
    """``respira affects``, ``respira curve``, ``respira plot``."""
    a = command(
        sub,
        "affects",
        cmd_affects,
        help="table of neutral and the 14 states' patterns",
        description="The 15 patterns (neutral + 14 states, paper order) with their "
        "parameters as loaded from spec/affects.json and spec/study.json.",
    )
    a.add_argument("--format", choices=("text", "json"), default="text")
    presets_option(a)

    def sampling(q: argparse.ArgumentParser, fps: float) -> None:
        presets_option(q)
        q.add_argument(
            "--seconds",
            type=float,
            default=None,
            help="length in s (default: the study's video length; 10 for neutral and files)",
        )
        q.add_argument("--fps", type=float, default=fps, help=f"samples per second ({js_number(fps)})")
        q.add_argument(
            "--condition",
            choices=CONDITIONS,
            default="expressive",
            help="expressive (the state's pattern) or control (neutral)",
        )

    c = command(
        sub,
        "curve",
        cmd_curve,
        help="a state's volume and target weights over time (CSV or JSON)",
        description="Sample a stimulus at t = i/fps: volume and morph-target weights.",
    )
    c.add_argument("state", metavar="STATE", nargs="?", help="neutral, a state, or a pattern JSON file")
    sampling(c, curve.DEFAULT_FPS)
    for axis in ("valence", "arousal"):  # issue 17: a point of the plane instead of a STATE
        c.add_argument(
            f"--{axis}", type=float, default=None, help=f"{axis} in [-1, 1]: the breathing of affect_at"
        )
    c.add_argument(
        "--speech",
        metavar="FILE.json",
        help="an utterance spoken from t = 1 s (words with times, TalkingHead's wtimes/wdurations, "
        "or text): adds the column speaking",
    )
    c.add_argument("--format", choices=("csv", "json"), default="csv")

    q = command(
        sub,
        "plot",
        cmd_plot,
        extra="plot",
        help="plot respiratory volume over time (PNG)",
        description="Plot respiratory volume (%%) over time, events marked.",
    )
    q.add_argument("states", metavar="STATE", nargs="*", help="neutral, states, or pattern JSON files")
    q.add_argument(
        "--all",
        action="store_true",
        help="one PNG per pattern (15) and all.png (small multiples) into the folder -o",
    )
    q.add_argument("--figure1", action="store_true", help="the paper's Figure 1 (linear and keyframe cycles)")
    q.add_argument("--with-control", action="store_true", help="also draw the control (neutral) curve")
    q.add_argument("-o", "--output", required=True, metavar="PATH", help="PNG file (a folder with --all)")
    sampling(q, curve.PLOT_FPS)
