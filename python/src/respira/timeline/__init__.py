"""The stimulus timeline: a state's respiration sampled frame by frame, as its video shows it
(:mod:`respira.timeline.stimulus`). ``respira curve`` prints it, ``respira plot`` draws it, the
renderer and ``study verify`` take their expectations from it."""

from .stimulus import (
    DEFAULT_FPS,
    DEFAULT_SECONDS,
    MAX_FPS,
    MAX_SECONDS,
    PLOT_FPS,
    Change,
    Timeline,
    check_fps,
    check_seconds,
    resolve,
    timeline,
)

__all__ = [
    "DEFAULT_FPS",
    "DEFAULT_SECONDS",
    "MAX_FPS",
    "MAX_SECONDS",
    "PLOT_FPS",
    "Change",
    "Timeline",
    "check_fps",
    "check_seconds",
    "resolve",
    "timeline",
]
