"""Respira: real-time expression of affect through respiration in virtual humans.

One import, three calls::

    import respira
    breather = respira.Breather(respira.affect("panic"))
    breather.update(1 / 60)
    breather.weights()  # {"breathChest": …, "breathBelly": …}
"""

from .batch import BreatherBatch
from .breather import AT_CYCLE_END, IMMEDIATE, TARGETS, TRANSITIONS, Breather
from .circumplex import PLACEMENTS, affect_at
from .cycle import Cycle
from .errors import CommandError, PatternError, RespiraError, UnknownNameError
from .events import TYPES as EVENT_TYPES
from .events import Event
from .library import (
    CONDITIONS,
    DEFAULT_PRESETS,
    PRESET_SETS,
    STATES,
    Affect,
    affect,
    affects,
    gestures,
    neutral,
    state,
)
from .pattern import INFINITE, Layer, Pattern, load_layer, load_pattern
from .speech import Utterance, load_utterance, utterance_from_text

__version__ = "0.1.0"

__all__ = [
    "AT_CYCLE_END",
    "CONDITIONS",
    "DEFAULT_PRESETS",
    "PRESET_SETS",
    "EVENT_TYPES",
    "STATES",
    "IMMEDIATE",
    "INFINITE",
    "PLACEMENTS",
    "TARGETS",
    "TRANSITIONS",
    "Affect",
    "Breather",
    "BreatherBatch",
    "CommandError",
    "Cycle",
    "Event",
    "Layer",
    "Pattern",
    "PatternError",
    "RespiraError",
    "UnknownNameError",
    "Utterance",
    "affect",
    "affect_at",
    "affects",
    "gestures",
    "load_layer",
    "load_pattern",
    "load_utterance",
    "neutral",
    "state",
    "utterance_from_text",
]
