"""Facial morph targets (the 52 ARKit-named Face Units) and the expression presets.

``spec/faces.json`` holds the presets (name → {ARKit unit: weight}); the build copies it into the
.glb (mesh ``extras.expressions``) so a file is self-contained. ``expression_weights`` turns a
preset name and strength into morph weights, the same rule the viewer uses.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import UnknownNameError
from .errors import AvatarError

# The 52 ARKit blendshape names, in Apple's documented order.
ARKIT_UNITS = (
    "browDownLeft",
    "browDownRight",
    "browInnerUp",
    "browOuterUpLeft",
    "browOuterUpRight",
    "cheekPuff",
    "cheekSquintLeft",
    "cheekSquintRight",
    "eyeBlinkLeft",
    "eyeBlinkRight",
    "eyeLookDownLeft",
    "eyeLookDownRight",
    "eyeLookInLeft",
    "eyeLookInRight",
    "eyeLookOutLeft",
    "eyeLookOutRight",
    "eyeLookUpLeft",
    "eyeLookUpRight",
    "eyeSquintLeft",
    "eyeSquintRight",
    "eyeWideLeft",
    "eyeWideRight",
    "jawForward",
    "jawLeft",
    "jawOpen",
    "jawRight",
    "mouthClose",
    "mouthDimpleLeft",
    "mouthDimpleRight",
    "mouthFrownLeft",
    "mouthFrownRight",
    "mouthFunnel",
    "mouthLeft",
    "mouthLowerDownLeft",
    "mouthLowerDownRight",
    "mouthPressLeft",
    "mouthPressRight",
    "mouthPucker",
    "mouthRight",
    "mouthRollLower",
    "mouthRollUpper",
    "mouthShrugLower",
    "mouthShrugUpper",
    "mouthSmileLeft",
    "mouthSmileRight",
    "mouthStretchLeft",
    "mouthStretchRight",
    "mouthUpperUpLeft",
    "mouthUpperUpRight",
    "noseSneerLeft",
    "noseSneerRight",
    "tongueOut",
)

# The faces the study needs (spec/study.json names them); faces.json must define these.
STUDY_PRESETS = (
    "neutral",
    "joy",
    "laughter",
    "anger",
    "fear",
    "disgust",
    "surprise",
    "sadness",
    "pain",
    "sigh",
    "yawn",
    "focusFrown",
    "startle",
)


def faces_path() -> Path:
    from ..library import spec_dir

    return spec_dir() / "faces.json"


def validate_presets(doc: object, where: str = "faces.json") -> dict[str, dict[str, float]]:
    """Check a faces document; returns its presets. Errors name the offending field. Accepts
    exactly what spec/schema/faces.schema.json accepts (python/tests/test_schema.py)."""
    if not isinstance(doc, dict):
        raise AvatarError(f"{where}: expected an object")
    unknown = [k for k in doc if k not in ("$schema", "description", "version", "presets")]
    if unknown:
        raise AvatarError(
            f"{where}: {unknown[0]}: unknown field (expected $schema, description, version, presets)"
        )
    for key in ("$schema", "description"):
        if key in doc and not isinstance(doc[key], str):
            raise AvatarError(f"{where}: {key}: expected a string")
    if doc.get("version") != 1:
        raise AvatarError(f"{where}: version: expected 1, got {doc.get('version')!r}")
    presets = doc.get("presets")
    if not isinstance(presets, dict) or not presets:
        raise AvatarError(f"{where}: presets: expected a non-empty object")
    out: dict[str, dict[str, float]] = {}
    for name, units in presets.items():
        if not isinstance(units, dict):
            raise AvatarError(f"{where}: presets.{name}: expected an object of unit weights")
        clean: dict[str, float] = {}
        for unit, w in units.items():
            if unit not in ARKIT_UNITS:
                raise AvatarError(f"{where}: presets.{name}.{unit}: not an ARKit face unit")
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not 0 <= w <= 1:
                raise AvatarError(f"{where}: presets.{name}.{unit}: weight {w!r} is not a number in [0, 1]")
            clean[unit] = float(w)
        out[name] = clean
    missing = [p for p in STUDY_PRESETS if p not in out]
    if missing:
        raise AvatarError(f"{where}: presets: missing the study's faces {missing}")
    return out


def load_presets(path: Path | None = None) -> dict[str, dict[str, float]]:
    p = path or faces_path()
    try:
        doc = json.loads(Path(p).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as err:
        raise AvatarError(f"{p}: {err}") from err
    return validate_presets(doc, str(p))


def expression_weights(
    presets: dict[str, dict[str, float]], mix: dict[str, float] | str, strength: float = 1.0
) -> dict[str, float]:
    """ARKit unit weights of a preset (or a {preset: strength} mix): strength × weight, summed
    over the mix and clamped to [0, 1]."""
    if isinstance(mix, str):
        mix = {mix: strength}
    out: dict[str, float] = {}
    for name, s in mix.items():
        if name not in presets:
            raise UnknownNameError(f"unknown expression {name!r}; known: {', '.join(sorted(presets))}")
        for unit, w in presets[name].items():
            out[unit] = out.get(unit, 0.0) + s * w
    return {u: float(np.clip(w, 0.0, 1.0)) for u, w in out.items()}


# -- eyes ------------------------------------------------------------------------------------


def rigid_fit(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimising |R a + t − b| (Kabsch)."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    u, _s, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, cb - r @ ca


def eyeball(center: np.ndarray, radius: float, forward=(0.0, 0.0, 1.0), rings: int = 24, segments: int = 32):
    """A UV sphere whose pole looks ``forward``; UVs are an azimuthal map around the pole
    (the iris is a disc in the middle of the eye texture). Returns positions, normals, uvs,
    triangles."""
    fw = np.asarray(forward, float)
    fw /= np.linalg.norm(fw)
    up0 = np.array([0.0, 1.0, 0.0])
    side = np.cross(up0, fw)
    side /= np.linalg.norm(side)
    up = np.cross(fw, side)
    # polar angle from the front pole; denser near the iris
    phis = np.pi * (np.linspace(0, 1, rings + 1) ** 1.35)
    alphas = np.linspace(0, 2 * np.pi, segments + 1)
    pos, nrm, uv = [], [], []
    for phi in phis:
        for al in alphas:
            d = np.cos(phi) * fw + np.sin(phi) * (np.cos(al) * side + np.sin(al) * up)
            pos.append(center + radius * d)
            nrm.append(d)
            r = phi / np.pi * 0.5
            uv.append((0.5 + r * np.cos(al), 0.5 - r * np.sin(al)))
    tris = []
    w = segments + 1
    for i in range(rings):
        for j in range(segments):
            a, b, c, e = i * w + j, i * w + j + 1, (i + 1) * w + j, (i + 1) * w + j + 1
            if i > 0:
                tris.append((a, c, b))
            if i < rings - 1:
                tris.append((b, c, e))
    return np.array(pos), np.array(nrm), np.array(uv), np.array(tris, dtype=np.int64)
