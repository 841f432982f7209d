"""Clips into an avatar: one glTF animation per clip, LINEAR morph-weight keys.

**glTF's rule.** A channel whose ``target.path`` is ``weights`` animates *all* the morph-target
weights of its node's mesh: each key of its output holds one float per target, in the mesh's
target order (glTF 2.0, §3.11 Animations: for ``weights`` the output has as many elements per
key as the mesh has morph targets). A clip that moves ``breathChest`` therefore also writes every
other target of that mesh — a user's lip-sync and face targets included — at every frame.

**What this writer does about it** (docs/engines.md, "Your own face targets"):

- the targets a clip does not move are keyed, constant, at their default weight (the node's
  ``weights``, else the mesh's, else 0), never at a value of their own;
- ``face=False`` (``respira bake --no-face``) bakes breathing-only clips: then only
  ``breathChest`` and ``breathBelly`` vary;
- each animation's ``extras.respira.targets`` lists the targets it really moves, so an import
  script can drop the constant curves and leave the other targets to lip-sync.

Splitting the breathing targets into a mesh of their own was rejected: the breathing and face
deltas move the same body vertices, and glTF cannot add two meshes' morphs onto one set of
vertices, so it would mean duplicating or cutting the user's body mesh.

Every mesh node whose mesh has ``breathChest`` or ``breathBelly`` (body and clothing after
``respira avatar add-breathing``) gets a channel; with a face, so does every mesh node with ARKit
face-unit targets (a separate head, teeth or eyes mesh). Target names are read from
``mesh.extras.targetNames`` (the convention three.js, Blender and glTFast share), else from the
first primitive's ``extras.targetNames``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..avatar.face import ARKIT_UNITS
from ..avatar.gltf import glb_bytes, load
from ..breather import TARGETS
from .clip import Clip
from .errors import BakeError

FLOAT = 5126
LINEAR = "LINEAR"


@dataclass(frozen=True)
class MeshTargets:
    """One mesh node that clips animate: its node and mesh index and target names."""

    node: int
    mesh: int
    names: tuple[str, ...]
    defaults: tuple[float, ...]


def target_names(mesh: dict) -> tuple[str, ...]:
    """A mesh's morph-target names (``extras.targetNames``), or () if it has none."""
    prims = mesh.get("primitives", [])
    count = len(prims[0].get("targets", [])) if prims else 0
    names = (mesh.get("extras") or {}).get("targetNames")
    if names is None and prims:
        names = (prims[0].get("extras") or {}).get("targetNames")
    if not count:
        return ()
    if not isinstance(names, list) or len(names) != count or not all(isinstance(n, str) for n in names):
        return tuple(f"target{i}" for i in range(count))  # unnamed: nothing of ours matches
    return tuple(names)


def animated_meshes(doc: dict, face: bool) -> list[MeshTargets]:
    """The mesh nodes clips write, in node order."""
    out = []
    meshes = doc.get("meshes", [])
    for i, node in enumerate(doc.get("nodes", [])):
        m = node.get("mesh")
        if not isinstance(m, int) or not 0 <= m < len(meshes):
            continue
        names = target_names(meshes[m])
        breathing = any(n in TARGETS for n in names)
        faces = face and any(n in ARKIT_UNITS for n in names)
        if breathing or faces:
            # the default weights: the node's, else the mesh's, else 0 (glTF 2.0, node.weights)
            w = node.get("weights") or meshes[m].get("weights") or [0.0] * len(names)
            out.append(MeshTargets(i, m, names, tuple(float(x) for x in w)))
    return out


@dataclass
class BakeReport:
    """What :func:`write_clips` wrote."""

    path: Path
    bytes: int
    clips: list[Clip]
    meshes: list[MeshTargets]
    animation_bytes: int
    face: bool

    def lines(self) -> list[str]:
        out = []
        for c in self.clips:
            face = f", face {'+'.join(c.face)}" if c.face else ""
            out.append(
                f"{c.name}: {c.length:.4g} s, {c.breaths} breath{'s' if c.breaths != 1 else ''}, "
                f"{len(c.times)} keys{face}"
            )
        names = ", ".join(f"node {m.node} ({len(m.names)} targets)" for m in self.meshes)
        out.append(
            f"{self.path}: {len(self.clips)} clip{'s' if len(self.clips) != 1 else ''} on {names}; "
            f"{self.bytes / 1e6:.2f} MB ({self.animation_bytes / 1e3:.0f} kB of animation)"
        )
        return out


def _check_input(doc, path: Path) -> None:
    for i, b in enumerate(doc.json.get("buffers", [])):
        if "uri" in b:
            raise BakeError(f"{path}: buffers[{i}] is an external file; give a self-contained .glb or .vrm")
    for i, im in enumerate(doc.json.get("images", [])):
        if "uri" in im and not str(im["uri"]).startswith("data:"):
            raise BakeError(
                f"{path}: images[{i}] refers to {im['uri']!r}; give a self-contained .glb or .vrm"
            )


def write_clips(avatar: str | Path, clips: list[Clip], out: str | Path, *, face: bool = True) -> BakeReport:
    """Write ``avatar`` (a .glb or .vrm) with one animation per clip to ``out`` (.glb or .vrm).

    The avatar's own animations are kept; a clip named like one of them is an error.
    """
    src, dst = Path(avatar), Path(out)
    if dst.suffix.lower() not in (".glb", ".vrm"):
        raise BakeError(f"-o: {str(dst)!r} is not a .glb or .vrm file name")
    if not dst.parent.is_dir():
        raise BakeError(f"-o: the folder {str(dst.parent)!r} does not exist")
    if src.suffix.lower() == ".gltf":
        raise BakeError(f"{src}: a .gltf; give a .glb or .vrm (a self-contained binary glTF)")
    doc = load(src)
    if doc.path is None or not doc.buffers:
        raise BakeError(f"{src}: the file has no binary buffer")
    _check_input(doc, src)
    j = doc.json
    meshes = animated_meshes(j, face)
    if not any(any(n in TARGETS for n in m.names) for m in meshes):
        raise BakeError(
            f"{src}: no mesh has a breathChest or breathBelly morph target "
            "(add them with `respira avatar add-breathing`)"
        )
    taken = {a.get("name") for a in j.get("animations", [])}
    names = [c.name for c in clips]
    for n in names:
        if n in taken:
            raise BakeError(f"{src}: it already has an animation named {n!r}")
    if len(set(names)) != len(names):
        raise BakeError(
            "two clips have the same name: " + ", ".join(sorted({n for n in names if names.count(n) > 1}))
        )
    blob = doc.buffers[0]
    start = len(blob)
    accessors = j.setdefault("accessors", [])
    views = j.setdefault("bufferViews", [])

    def add(values: np.ndarray, kind: str, minmax: bool) -> int:
        while len(blob) % 4:
            blob.append(0)
        data = np.ascontiguousarray(values, np.float32)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": data.nbytes})
        blob.extend(data.tobytes())
        acc = {"bufferView": len(views) - 1, "componentType": FLOAT, "count": len(data), "type": kind}
        if minmax:
            acc["min"], acc["max"] = [float(data.min())], [float(data.max())]
        accessors.append(acc)
        return len(accessors) - 1

    anims = j.setdefault("animations", [])
    for clip in clips:
        times = add(clip.times, "SCALAR", True)
        samplers: list[dict] = []
        channels: list[dict] = []
        outputs: dict[int, int] = {}
        for m in meshes:
            if m.mesh not in outputs:
                keys = np.empty((len(clip.times), len(m.names)), np.float32)
                for i, (n, d) in enumerate(zip(m.names, m.defaults, strict=True)):
                    keys[:, i] = clip.weights[n] if n in clip.weights else d
                outputs[m.mesh] = add(keys.reshape(-1), "SCALAR", False)
            samplers.append({"input": times, "output": outputs[m.mesh], "interpolation": LINEAR})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": m.node, "path": "weights"}})
        moved = [n for n in clip.weights if any(n in m.names for m in meshes)]
        anims.append(
            {
                "name": clip.name,
                "channels": channels,
                "samplers": samplers,
                "extras": {
                    "respira": {
                        "loop": True,
                        "seconds": float(np.float32(clip.length)),
                        "breaths": clip.breaths,
                        "fps": clip.fps,
                        "seed": clip.seed,
                        "face": list(clip.face),
                        "targets": moved,
                        "faceGivenBack": list(clip.give_back) if clip.give_back else None,
                        **({"presets": clip.presets} if clip.presets else {}),
                    }
                },
            }
        )
    while len(blob) % 4:
        blob.append(0)
    j["buffers"][0]["byteLength"] = len(blob)
    data = glb_bytes(j, bytes(blob))
    tmp = dst.with_name(f".{dst.name}.part")
    try:
        tmp.write_bytes(data)
        tmp.replace(dst)
    finally:
        tmp.unlink(missing_ok=True)
    return BakeReport(dst, len(data), clips, meshes, len(blob) - start, face)


def read_animations(path: str | Path) -> dict[str, dict]:
    """The animations of a .glb as {name: {"times": …, "nodes": {node: (names, keys)}}}, decoded
    with the avatar's own accessor reader (what the tests compare against the engine)."""
    doc = load(path)
    j = doc.json
    out = {}
    for a in j.get("animations", []):
        entry: dict = {"nodes": {}, "extras": a.get("extras", {})}
        for ch in a["channels"]:
            s = a["samplers"][ch["sampler"]]
            node = ch["target"]["node"]
            names = target_names(j["meshes"][j["nodes"][node]["mesh"]])
            entry["times"] = doc.accessor(s["input"])[:, 0]
            entry["interpolation"] = s.get("interpolation", LINEAR)
            keys = doc.accessor(s["output"])[:, 0].reshape(len(entry["times"]), len(names))
            entry["nodes"][node] = (names, keys)
        out[a["name"]] = entry
    return out
