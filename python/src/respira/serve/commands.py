"""The server's JSON commands: ``{"id": "<character>", "op": "<command>", …arguments}``.

The breathing commands are the engine's own: the public methods of :class:`respira.Breather`
named in :data:`ENGINE_OPS`, with their argument names and defaults read from the methods'
signatures (so the server can never drift from the engine; ``tests/serve/test_command_schema.py``
checks ``spec/schema/command.schema.json`` against both). Two arguments are turned into engine
values first: ``pattern`` (an affect name, ``"STATE.event"`` for a state's event pattern, or a
pattern object), ``layers`` (a layer object or a list of them, each possibly a gesture
reference ``{"gesture": "sigh"}``) and ``utterance`` (text, or an utterance object), checked by
the engine's own validators and readers. Every other argument
is handed to the method as it is, and the method checks it (it refuses a bad value with a message
naming it and leaves the breather exactly as it was).

The server's own ops: ``subscribe`` / ``unsubscribe`` (an id or ``"*"``), ``state`` (a
snapshot of a character), ``remove``.

:func:`parse` turns a decoded message into a :class:`Command` or raises :class:`BadMessage`
with the one line the client is answered; nothing is applied until a message has passed it.
"""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass, field

from ..breather import Breather
from ..errors import CommandError, PatternError, RespiraError, UnknownNameError, show
from ..library import DEFAULT_PRESETS, affect, affects, gestures
from ..pattern import Pattern, load_layer, load_pattern

#: The engine's commands a client may send, by their Python names (the order of the schema).
ENGINE_OPS = ("set_pattern", "push", "pop", "set_rate", "set_depth", "set_balance", "gesture", "suspend")
#: ``speak`` (speech breathing) and ``blend_to`` (affect coordinates) join them when the engine has them.
OPTIONAL_OPS = ("speak", "blend_to")
#: The server's own ops: they act on the connection or on the set of characters.
SERVER_OPS = ("subscribe", "unsubscribe", "state", "remove")
#: Fields every message may carry beside the arguments.
COMMON = ("id", "op", "ref")
#: A character's id: a name without spaces (SmartBody's ``char NAME`` is one token).
ID_PATTERN = re.compile(r"[A-Za-z0-9_.:\-]{1,64}")
ALL = "*"
#: ``ref``: echoed in the answer so that a client can match answers to requests.
REF_MAX = 64


class BadMessage(RespiraError):
    """A message that was refused before anything was applied; ``str()`` is the answer."""


def engine_ops() -> tuple[str, ...]:
    """The engine commands this server offers: :data:`ENGINE_OPS` and those of
    :data:`OPTIONAL_OPS` that :class:`Breather` has."""
    return ENGINE_OPS + tuple(op for op in OPTIONAL_OPS if callable(getattr(Breather, op, None)))


def signature(op: str) -> list[inspect.Parameter]:
    """The arguments of engine command ``op``, as :class:`Breather` declares them."""
    params = list(inspect.signature(getattr(Breather, op)).parameters.values())[1:]  # past self
    return [p for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def arguments() -> dict[str, tuple[tuple[str, ...], dict[str, object]]]:
    """``{op: (required, {optional: default})}`` for every op, engine and server."""
    table: dict[str, tuple[tuple[str, ...], dict[str, object]]] = {}
    for op in engine_ops():
        params = signature(op)
        required = tuple(p.name for p in params if p.default is inspect.Parameter.empty)
        optional = {p.name: p.default for p in params if p.default is not inspect.Parameter.empty}
        table[op] = (required, optional)
    for op in SERVER_OPS:
        table[op] = ((), {})
    return table


ARGUMENTS = arguments()
OPS = tuple(ARGUMENTS)


@dataclass
class Command:
    """A parsed message. ``args``: the engine method's keyword arguments (engine values)."""

    op: str
    id: str
    args: dict[str, object] = field(default_factory=dict)
    ref: object = None

    @property
    def engine(self) -> bool:
        return self.op not in SERVER_OPS


def check_id(value: object, *, wildcard: bool = False) -> str:
    """A character id (or ``"*"`` where ``wildcard``), else :class:`BadMessage`."""
    if wildcard and value == ALL:
        return ALL
    if not isinstance(value, str) or not ID_PATTERN.fullmatch(value):
        raise BadMessage(
            f"id: {'missing' if value is None else show(value)} is not a character id "
            "(1–64 letters, digits, _ . : -" + (', or "*"' if wildcard else "") + ")"
        )
    return value


def parse(message: object, presets: str = DEFAULT_PRESETS) -> Command:
    """Check a decoded message and build its engine arguments (names of states, events and
    gestures in the preset set ``presets``); :class:`BadMessage` otherwise."""
    if not isinstance(message, dict):
        raise BadMessage(f'message: {show(message)} is not an object {{"id": …, "op": …}}')
    ref = message.get("ref")
    if "ref" in message and not (
        (isinstance(ref, str) and len(ref) <= REF_MAX)
        or (isinstance(ref, int) and not isinstance(ref, bool) and abs(ref) < 2**53)
    ):
        raise BadMessage(f"ref: {show(ref)} is not a string of at most {REF_MAX} characters or an integer")
    op = message.get("op")
    if not isinstance(op, str) or op not in ARGUMENTS:
        what = "missing" if "op" not in message else show(op)
        raise BadMessage(f"op: {what} is not one of " + ", ".join(OPS))
    assert isinstance(op, str)
    ident = check_id(message.get("id"), wildcard=op in ("subscribe", "unsubscribe"))
    required, optional = ARGUMENTS[op]
    known = (*required, *optional)
    for key in message:
        if key not in COMMON and key not in known:
            expected = ", ".join(known) if known else "no arguments"
            raise BadMessage(f"{op}: unknown argument {show(key)} (expected {expected})")
    for key in required:
        if key not in message:
            raise BadMessage(f"{op}: {key}: missing")
    args = {key: message[key] for key in known if key in message}
    try:
        if "pattern" in args:
            args["pattern"] = pattern_argument(args["pattern"], presets)
        if "layers" in args:
            args["layers"] = layers_argument(args["layers"], presets)
        if "utterance" in args:
            args["utterance"] = utterance_argument(args["utterance"])
    except (PatternError, UnknownNameError, CommandError) as error:
        raise BadMessage(f"{op}: " + "; ".join(str(error).splitlines())) from None
    return Command(op, ident, args, ref)


def pattern_argument(value: object, presets: str = DEFAULT_PRESETS) -> Pattern:
    """An affect name (``"panic"``, ``"neutral"``), a state's event pattern (``"surprise.event"``),
    a point of the valence–arousal plane (``{"valence": 0.6, "arousal": -0.2}``, each in [-1, 1]:
    ``respira.affect_at``) or a pattern object, checked by the engine's validator
    (``pattern.layers[0].rate: …``)."""
    if isinstance(value, str):
        name, _, part = value.partition(".")
        if part == "event":
            table = affects(presets)
            if name in table and table[name].event is not None:
                return table[name].event  # type: ignore[return-value]
            with_events = [n for n, a in table.items() if a.event is not None]
            raise UnknownNameError(
                f"pattern: {show(value)} is not one of " + ", ".join(f"{n}.event" for n in with_events)
            )
        return affect(value, presets)
    if isinstance(value, dict) and set(value) == {"valence", "arousal"}:
        from .. import affect_at  # the valence–arousal plane (issue 17)

        return affect_at(value["valence"], value["arousal"])
    if isinstance(value, dict):
        return load_pattern(value, gestures(presets), "pattern")
    raise UnknownNameError(f"pattern: {show(value)} is not an affect name or a pattern object")


def layers_argument(value: object, presets: str = DEFAULT_PRESETS) -> tuple:
    """A layer object or a non-empty list of them (gesture references allowed), checked by the
    engine's validator (``layers[1].cycle.kind: …``)."""
    table = gestures(presets)
    if isinstance(value, dict):
        return tuple(load_layer(value, table, "layers"))
    if isinstance(value, list) and value:
        out: list = []
        problems: list[str] = []
        for i, raw in enumerate(value):
            try:
                out.extend(load_layer(raw, table, f"layers[{i}]"))
            except PatternError as error:
                problems.extend(error.problems)
        if problems:
            raise PatternError(problems)
        return tuple(out)
    raise UnknownNameError(f"layers: {show(value)} is not a layer object or a non-empty list of layers")


def utterance_argument(value: object):
    """Plain text (its timing estimated) or an utterance object (``{"words": […]}``, TalkingHead's
    ``{"words", "wtimes", "wdurations"}`` or ``{"text": …}``), read by the engine's
    ``load_utterance`` (its messages name the field: ``utterance.words[2].start: …``)."""
    from importlib import import_module

    speech = import_module("respira.speech")  # with the engine's speak (issue 14)
    return speech.load_utterance({"text": value} if isinstance(value, str) else value)


def apply(breather: Breather, command: Command) -> None:
    """Run an engine command on ``breather``; the engine's :class:`RespiraError` propagates (and
    the breather is then exactly as it was)."""
    getattr(breather, command.op)(**command.args)
