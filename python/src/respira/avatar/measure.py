"""Measurements on a mesh: tape-measure circumference of a horizontal section, point moves.

The circumference is what a tape measure reads: the perimeter of the convex hull of the
section of the trunk (triangles with any vertex of an arm excluded, so the arms hanging at
the sides are not inside the tape) with the plane ``up · p = height``.
"""

from __future__ import annotations

import numpy as np

from .errors import AvatarError


def section_points(positions: np.ndarray, triangles: np.ndarray, up: np.ndarray, height: float) -> np.ndarray:
    """Points where the edges of ``triangles`` cross the plane up·p = height."""
    up = np.asarray(up, float) / np.linalg.norm(up)
    s = positions @ up - height
    pts = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        ia, ib = triangles[:, a], triangles[:, b]
        sa, sb = s[ia], s[ib]
        cross = (sa * sb) < 0
        t = sa[cross] / (sa[cross] - sb[cross])
        pts.append(positions[ia[cross]] + t[:, None] * (positions[ib[cross]] - positions[ia[cross]]))
    return np.vstack(pts) if pts else np.zeros((0, 3))


def hull_perimeter(points2d: np.ndarray) -> float:
    from scipy.spatial import ConvexHull

    if len(points2d) < 3:
        raise AvatarError("circumference: the plane misses the trunk")
    return float(ConvexHull(points2d).area)  # in 2-D, "area" is the perimeter


def circumference(
    positions: np.ndarray, triangles: np.ndarray, height: float, up=(0.0, 1.0, 0.0), forward=(0.0, 0.0, 1.0)
) -> float:
    """Tape-measure circumference of the section at ``height`` (mesh units)."""
    up = np.asarray(up, float) / np.linalg.norm(up)
    fw = np.asarray(forward, float)
    fw = fw - up * np.dot(fw, up)
    fw /= np.linalg.norm(fw)
    side = np.cross(up, fw)
    p = section_points(positions, triangles, up, height)
    return hull_perimeter(np.stack([p @ side, p @ fw], axis=1))


def trunk_triangles(triangles: np.ndarray, excluded_vertices: np.ndarray) -> np.ndarray:
    """Triangles none of whose vertices is in ``excluded_vertices`` (boolean per vertex)."""
    return triangles[~excluded_vertices[triangles].any(axis=1)]


def max_move(deltas: np.ndarray, which: np.ndarray) -> float:
    """Largest displacement length among the selected vertices (0 when none selected)."""
    if not np.any(which):
        return 0.0
    return float(np.linalg.norm(deltas[which], axis=1).max())
