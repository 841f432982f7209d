"""The default virtual human and breathing morph targets for rigged humanoids.

    from respira import avatar
    path = avatar.default_avatar()            # cached .glb, built on first use
    c = avatar.Character.load(path)
    c.morphed(c.expression("fear") | {"breathChest": 0.4, "breathBelly": 0.4})

``respira avatar build`` / ``add-breathing`` are the command-line entry points
(:mod:`respira.cli.avatar`). The ``avatar`` extra (pygltflib, Pillow, moderngl, scipy) is
imported on first use, so ``default_path()`` works with the core alone.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "BELLY": "breathing",
    "CHEST": "breathing",
    "TARGET_NAMES": "breathing",
    "Character": "character",
    "AvatarError": "errors",
    "FetchError": "errors",
    "NoHumanoidError": "errors",
}

__all__ = sorted(_EXPORTS) + ["default_avatar", "default_path"]


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def default_path():
    """Where the cached default character lives (it may not be built yet)."""
    from .fetch import default_avatar_path

    return default_avatar_path()


def default_avatar():
    """The cached default character's path, building it first if missing or stale."""
    from .build import ensure_default

    return ensure_default()
