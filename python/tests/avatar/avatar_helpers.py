"""Helpers of the avatar suite (a module of its own: ``conftest`` is not importable by name
when several suites' conftests are collected together)."""

from __future__ import annotations

import numpy as np

from respira.avatar import build
from respira.avatar.character import Character


def region_of_vertices(c: Character, prim: int = 0) -> np.ndarray:
    """'arm', 'leg', 'head' or 'trunk' for each vertex, by its dominant joint."""
    regions = np.array([build.bone_region(n) for n in c.joint_names])
    p = c.primitives[prim]
    dominant = p.joints[np.arange(len(p.joints)), np.argmax(p.weights, axis=1)]
    return regions[dominant]
