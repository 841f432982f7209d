"""``respira avatar add-breathing IN -o OUT``: add ``breathChest`` and ``breathBelly`` to any
rigged humanoid glTF / GLB / VRM.

The humanoid bones are found from the VRM humanoid map when the file has one (VRM 0.x
``VRM`` or 1.0 ``VRMC_vrm``), else by name: MakeHuman/Unreal (``pelvis``, ``spine_03``,
``upperarm_l``…), Mixamo (``mixamorig:Spine2``, ``LeftArm``…, any ``prefix:``), Ready Player
Me (Mixamo names without prefix) and plain VRM-style names (``chest``, ``leftUpperArm``…).
Joint positions come from the inverse bind matrices (the mesh's bind space), so units, axes
and the rest pose (T, A or arms down) do not matter. The targets are the same anatomical
fields as the default character's (``breathing.py``), fitted to the body by its
hip-to-neck length.

Everything already in the file is kept: the new data is appended (accessors, buffer views,
one more region of the buffer), every primitive of an affected mesh gets the two targets
(glTF needs equal target counts), ``weights`` and ``targetNames`` are extended.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import breathing, gltf
from .body import vertex_normals
from .errors import AvatarError, NoHumanoidError

ROLES = (
    "hips",
    "spine",
    "chest",
    "upperChest",
    "neck",
    "head",
    "leftShoulder",
    "rightShoulder",
    "leftUpperArm",
    "rightUpperArm",
    "leftUpperLeg",
    "rightUpperLeg",
)

# normalised name (lower case, alphanumerics only, "prefix:" removed) → role. Numbered spine
# chains (spine_01…spine_05, Mixamo's Spine1/Spine2, MakeHuman's spine05…spine01) are ordered
# by depth in the hierarchy instead: the shallowest is the spine, the deepest the chest.
_NAMES: dict[str, str] = {}
for _role, _names in {
    "hips": ["pelvis", "hips", "hip", "jbipchips"],
    "spine": ["spine", "jbipcspine"],
    "chest": ["chest", "jbipcchest"],
    "upperChest": ["upperchest", "jbipcupperchest"],
    "neck": ["neck01", "neck", "neck1", "jbipcneck"],
    "head": ["head", "jbipchead"],
    "leftShoulder": ["claviclel", "leftshoulder", "shoulderl", "lclavicle", "jbiplshoulder"],
    "rightShoulder": ["clavicler", "rightshoulder", "shoulderr", "rclavicle", "jbiprshoulder"],
    "leftUpperArm": ["upperarml", "leftarm", "leftupperarm", "upperarm01l", "lupperarm", "jbiplupperarm"],
    "rightUpperArm": ["upperarmr", "rightarm", "rightupperarm", "upperarm01r", "rupperarm", "jbiprupperarm"],
    "leftUpperLeg": ["thighl", "leftupleg", "leftupperleg", "upperleg01l", "lthigh", "jbiplupperleg"],
    "rightUpperLeg": ["thighr", "rightupleg", "rightupperleg", "upperleg01r", "rthigh", "jbiprupperleg"],
}.items():
    for _n in _names:
        _NAMES[_n] = _role

_SPINE_CHAIN = re.compile(r"^spine0?(\d)$")


def normalise(name: str) -> str:
    base = name.rsplit(":", 1)[-1]
    base = re.sub(r"^(mixamorig\d*_|bip0?1_?|def_)", "", base, flags=re.I)
    return re.sub(r"[^a-z0-9]", "", base.lower())


@dataclass(frozen=True)
class Humanoid:
    bones: dict[str, int]  # role → node index
    scheme: str

    def describe(self, doc: dict) -> str:
        nodes = doc.get("nodes", [])
        return ", ".join(f"{r}={nodes[i].get('name', i)!s}" for r, i in self.bones.items())


def _vrm_bones(doc: dict) -> dict[str, int] | None:
    ext = doc.get("extensions", {})
    if "VRMC_vrm" in ext:
        hb = ext["VRMC_vrm"].get("humanoid", {}).get("humanBones", {})
        return {k: v["node"] for k, v in hb.items() if isinstance(v, dict) and "node" in v}
    if "VRM" in ext:
        hb = ext["VRM"].get("humanoid", {}).get("humanBones", [])
        return {
            b["bone"]: b["node"] for b in hb if isinstance(b, dict) and "bone" in b and b.get("node", -1) >= 0
        }
    return None


def find_humanoid(doc: dict) -> Humanoid:
    """The humanoid roles of a glTF's nodes; raises NoHumanoidError with what is missing."""
    nodes = doc.get("nodes", [])
    vrm = _vrm_bones(doc)
    if vrm:
        bones = {r: n for r, n in vrm.items() if r in ROLES}
        scheme = "VRM humanoid"
    else:
        bones = {}
        chain: list[int] = []
        for i, node in enumerate(nodes):
            key = normalise(node.get("name", ""))
            if _SPINE_CHAIN.match(key):
                chain.append(i)
                continue
            role = _NAMES.get(key)
            if role and role not in bones:
                bones[role] = i
        if chain:
            parents = _parents(doc)

            def depth(i: int) -> int:
                k = 0
                while i in parents:
                    i, k = parents[i], k + 1
                return k

            chain.sort(key=depth)
            bones.setdefault("spine", chain[0])
            if "chest" not in bones and len(chain) > 1:
                bones["chest"] = chain[-1]
        raw = " ".join(n.get("name", "") for n in nodes)
        if "mixamorig" in raw.lower():
            scheme = "Mixamo names"
        elif re.search(r"\bspine_0\d\b", raw):
            scheme = "MakeHuman/Unreal names"
        elif re.search(r"\bSpine2\b", raw):
            scheme = "Ready Player Me / Mixamo names"
        else:
            scheme = "humanoid bone names"
    if "chest" not in bones and "upperChest" in bones:
        bones["chest"] = bones["upperChest"]
    if "chest" not in bones and "spine" in bones:
        bones["chest"] = bones["spine"]
    need = ("chest", "neck", "leftUpperArm", "rightUpperArm", "leftUpperLeg", "rightUpperLeg")
    missing = [r for r in need if r not in bones]
    if missing:
        raise NoHumanoidError(
            "no humanoid chest found: the file has no bones for "
            + ", ".join(missing)
            + " (looked for a VRM humanoid map and MakeHuman/Unreal, Mixamo, Ready Player Me and VRM bone "
            "names such as spine_03 / mixamorig:Spine2 / chest, neck, upper arms and upper legs)"
        )
    return Humanoid(bones, scheme)


# -- node transforms --------------------------------------------------------------------------


def _local(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.array(node["matrix"], float).reshape(4, 4).T
    t = np.array(node.get("translation", [0, 0, 0]), float)
    x, y, z, w = node.get("rotation", [0, 0, 0, 1])
    s = np.array(node.get("scale", [1, 1, 1]), float)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = r * s
    m[:3, 3] = t
    return m


def _parents(doc: dict) -> dict[int, int]:
    out = {}
    for i, n in enumerate(doc.get("nodes", [])):
        for c in n.get("children", []):
            out[c] = i
    return out


def _world(doc: dict, index: int, parents: dict[int, int]) -> np.ndarray:
    m = np.eye(4)
    i: int | None = index
    while i is not None:
        m = _local(doc["nodes"][i]) @ m
        i = parents.get(i)
    return m


def _descendants(doc: dict, roots: list[int]) -> set[int]:
    out, todo = set(), list(roots)
    while todo:
        i = todo.pop()
        if i in out:
            continue
        out.add(i)
        todo += doc["nodes"][i].get("children", [])
    return out


# -- the edit ---------------------------------------------------------------------------------


@dataclass
class AddReport:
    path: Path
    scheme: str
    bones: str
    primitives: int
    vertices_moved: dict[str, int]
    torso_length: float

    def lines(self) -> list[str]:
        moved = ", ".join(f"{k} {v}" for k, v in self.vertices_moved.items())
        return [
            f"wrote {self.path}: {self.scheme} ({self.bones})",
            f"  {self.primitives} primitive(s); vertices moved: {moved}; "
            f"hip→neck {self.torso_length:.4g} (file units)",
        ]


def _skin_joint_positions(d: gltf.Document, skin_index: int, parents) -> np.ndarray:
    skin = d.json["skins"][skin_index]
    joints = skin["joints"]
    if "inverseBindMatrices" in skin:
        ibm = d.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
        return np.array([np.linalg.inv(m)[:3, 3] for m in ibm])
    return np.array([_world(d.json, j, parents)[:3, 3] for j in joints])


def _vertex_weights(d: gltf.Document, prim: dict, n_joints: int) -> np.ndarray:
    attrs = prim["attributes"]
    n = d.json["accessors"][attrs["POSITION"]]["count"]
    w = np.zeros((n, n_joints))
    k = 0
    while f"JOINTS_{k}" in attrs and f"WEIGHTS_{k}" in attrs:
        jj = d.accessor(attrs[f"JOINTS_{k}"]).astype(np.int64)
        ww = d.accessor(attrs[f"WEIGHTS_{k}"])
        for c in range(jj.shape[1]):
            np.add.at(w, (np.arange(n), np.clip(jj[:, c], 0, n_joints - 1)), ww[:, c])
        k += 1
    s = w.sum(axis=1, keepdims=True)
    return w / np.where(s > 0, s, 1.0)


@dataclass(frozen=True)
class _Weld:
    index: np.ndarray  # vertex → welded vertex (vertices at the same position share one)
    first: np.ndarray  # welded vertex → one of its vertices


def _weld(pos: np.ndarray) -> _Weld:
    key = np.round(pos / max(float(np.abs(pos).max()), 1e-9) * 2**20).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return _Weld(inv.ravel(), first)


def _welded_normals(pos: np.ndarray, tris: np.ndarray) -> np.ndarray:
    w = _weld(pos)
    return vertex_normals(pos[w.first], w.index[tris])[w.index]


class _Appender:
    """Appends buffer views and accessors to buffer 0 of a document."""

    def __init__(self, d: gltf.Document):
        self.d = d
        if not d.buffers:
            d.json["buffers"] = [{"byteLength": 0}]
            d.buffers.append(bytearray())
        self.buf = d.buffers[0]
        d.json.setdefault("bufferViews", [])
        d.json.setdefault("accessors", [])

    def view(self, data: bytes) -> int:
        while len(self.buf) % 4:
            self.buf += b"\x00"
        self.d.json["bufferViews"].append({"buffer": 0, "byteOffset": len(self.buf), "byteLength": len(data)})
        self.buf += data
        self.d.json["buffers"][0]["byteLength"] = len(self.buf)
        return len(self.d.json["bufferViews"]) - 1

    def sparse_vec3(self, dense: np.ndarray, minmax: bool, tol: float) -> int:
        d = np.asarray(dense, np.float32)
        n = len(d)
        idx = np.flatnonzero(np.abs(d).max(axis=1) > tol)
        acc: dict = {"componentType": 5126, "count": n, "type": "VEC3"}
        shown = np.zeros_like(d)
        if len(idx):
            ct, dt = (5123, np.uint16) if n <= 65535 else (5125, np.uint32)
            iv = self.view(idx.astype(dt).tobytes())
            vv = self.view(np.ascontiguousarray(d[idx]).tobytes())
            acc["sparse"] = {
                "count": int(len(idx)),
                "indices": {"bufferView": iv, "componentType": ct},
                "values": {"bufferView": vv},
            }
            shown[idx] = d[idx]
        if minmax:
            acc["min"] = [float(x) for x in shown.min(axis=0)]
            acc["max"] = [float(x) for x in shown.max(axis=0)]
        self.d.json["accessors"].append(acc)
        return len(self.d.json["accessors"]) - 1


def add_breathing(src: str | Path, out: str | Path, *, replace: bool = False) -> AddReport:
    """Read ``src``, add the two breathing targets, write ``out`` (.glb/.vrm binary or .gltf)."""
    d = gltf.load(src)
    doc = d.json
    hum = find_humanoid(doc)
    parents = _parents(doc)
    limb_roots = [hum.bones[r] for r in ("leftUpperArm", "rightUpperArm", "leftUpperLeg", "rightUpperLeg")]
    if "head" in hum.bones:
        limb_roots.append(hum.bones["head"])
    limb_nodes = _descendants(doc, limb_roots)
    trunk_nodes = {hum.bones[r] for r in ("hips", "spine", "chest", "upperChest") if r in hum.bones}

    # meshes skinned to this skeleton
    jobs: dict[int, int] = {}  # mesh → skin
    for node in doc.get("nodes", []):
        if "mesh" in node and "skin" in node:
            joints = set(doc["skins"][node["skin"]]["joints"])
            if joints & trunk_nodes:
                jobs.setdefault(node["mesh"], node["skin"])
    if not jobs:
        raise NoHumanoidError(
            f"{src}: found the humanoid bones ({hum.describe(doc)}) but no mesh skinned to them"
        )

    app = _Appender(d)
    moved = {breathing.CHEST: 0, breathing.BELLY: 0}
    n_prims = 0
    length = 0.0
    for mesh_index, skin_index in sorted(jobs.items()):
        skin = doc["skins"][skin_index]
        joint_nodes = skin["joints"]
        jpos = _skin_joint_positions(d, skin_index, parents)
        where = {node: k for k, node in enumerate(joint_nodes)}

        def at(role: str, _where=where, _jpos=jpos, _skin=skin_index) -> np.ndarray:
            node = hum.bones[role]
            if node not in _where:
                raise NoHumanoidError(
                    f"{src}: bone {doc['nodes'][node].get('name', node)!r} ({role}) "
                    f"is not a joint of skin {_skin}"
                )
            return _jpos[_where[node]]

        shoulders = ("leftUpperArm", "rightUpperArm")
        frame = breathing.TorsoFrame.from_joints(
            hip_l=at("leftUpperLeg"),
            hip_r=at("rightUpperLeg"),
            neck=at("neck"),
            shoulder_l=at(shoulders[0]),
            shoulder_r=at(shoulders[1]),
        )
        length = frame.length
        limb_joint = np.array([j in limb_nodes for j in joint_nodes])
        mesh = doc["meshes"][mesh_index]
        prims = mesh["primitives"]
        data = []
        for p in prims:
            if "JOINTS_0" not in p["attributes"]:
                data.append(None)
                continue
            pos = d.accessor(p["attributes"]["POSITION"])
            w = _vertex_weights(d, p, len(joint_nodes))
            weld = _weld(pos)
            tris = _triangles(d, p, len(pos))
            limb = w[:, limb_joint].sum(axis=1)
            limb[w.sum(axis=1) == 0] = 1.0
            mask = breathing.torso_mask(limb[weld.first], weld.index[tris])[weld.index]
            data.append((pos, mask))
        used = [x for x in data if x is not None]
        if not used:
            continue
        all_pos = np.vstack([x[0] for x in used])
        all_mask = np.concatenate([x[1] for x in used])
        secs = breathing.sections(frame.local(all_pos), all_mask, frame.length)
        existing_names = _target_names(mesh)
        n_existing = len(prims[0].get("targets", []))
        slots = {}
        for name in breathing.TARGET_NAMES:
            if name in existing_names[:n_existing]:
                if not replace:
                    raise AvatarError(
                        f"{src}: mesh {mesh.get('name', mesh_index)!r} already has a "
                        f"{name!r} target "
                        "(use --replace to recompute it)"
                    )
                slots[name] = existing_names.index(name)
        for p, item in zip(prims, data, strict=True):
            n = doc["accessors"][p["attributes"]["POSITION"]]["count"]
            fields = {name: np.zeros((n, 3)) for name in breathing.TARGET_NAMES}
            if item is not None:
                pos, mask = item
                fields = breathing.breathing_fields(pos, frame, mask, secs)
                n_prims += 1
            tris = _triangles(d, p, n)
            has_normals = item is not None and "NORMAL" in p["attributes"]
            base_n = _welded_normals(item[0], tris) if has_normals else None
            p.setdefault("targets", [])
            for name in breathing.TARGET_NAMES:
                dpos = fields[name]
                moved[name] += int(np.sum(np.linalg.norm(dpos, axis=1) > 0))
                tgt = {"POSITION": app.sparse_vec3(dpos, True, 0.0)}
                if "NORMAL" in p["attributes"]:
                    if base_n is not None and np.any(dpos):
                        dn = _welded_normals(item[0] + dpos, tris) - base_n
                        dn[np.linalg.norm(dn, axis=1) < 1e-3] = 0.0
                    else:
                        dn = np.zeros((n, 3))
                    tgt["NORMAL"] = app.sparse_vec3(dn, False, 0.0)
                if name in slots:
                    p["targets"][slots[name]] = tgt
                else:
                    p["targets"].append(tgt)
            if isinstance(p.get("extras"), dict) and isinstance(p["extras"].get("targetNames"), list):
                tn = p["extras"]["targetNames"]
                for name in breathing.TARGET_NAMES:
                    if name not in slots:
                        tn.append(name)
        new = [nm for nm in breathing.TARGET_NAMES if nm not in slots]
        names = existing_names[:n_existing] + [f"morph{i}" for i in range(len(existing_names), n_existing)]
        mesh.setdefault("extras", {})
        if not isinstance(mesh["extras"], dict):
            raise AvatarError(f"{src}: mesh {mesh_index} extras is not an object")
        mesh["extras"]["targetNames"] = names + new
        if "weights" in mesh:
            mesh["weights"] = list(mesh["weights"]) + [0.0] * len(new)
    _save(d, Path(out))
    return AddReport(Path(out), hum.scheme, hum.describe(doc), n_prims, moved, length)


def _target_names(mesh: dict) -> list[str]:
    names = mesh.get("extras", {}).get("targetNames") if isinstance(mesh.get("extras"), dict) else None
    if isinstance(names, list):
        return [str(n) for n in names]
    p0 = mesh["primitives"][0]
    names = p0.get("extras", {}).get("targetNames") if isinstance(p0.get("extras"), dict) else None
    return [str(n) for n in names] if isinstance(names, list) else []


def _triangles(d: gltf.Document, p: dict, n: int) -> np.ndarray:
    mode = p.get("mode", 4)
    idx = d.accessor(p["indices"]).ravel() if "indices" in p else np.arange(n)
    if mode == 4:
        return idx.reshape(-1, 3)
    if mode == 5:  # strip
        t = np.stack([idx[:-2], idx[1:-1], idx[2:]], axis=1)
        t[1::2] = t[1::2][:, [1, 0, 2]]
        return t
    if mode == 6:  # fan
        return np.stack([np.full(len(idx) - 2, idx[0]), idx[1:-1], idx[2:]], axis=1)
    return np.zeros((0, 3), np.int64)


def _save(d: gltf.Document, out: Path) -> None:
    """Write as GLB (.glb/.vrm: all buffers merged into the BIN chunk) or glTF JSON + .bin."""
    doc = d.json
    merged = bytearray()
    offsets = []
    for b in d.buffers:
        while len(merged) % 8:
            merged += b"\x00"
        offsets.append(len(merged))
        merged += b
    for bv in doc.get("bufferViews", []):
        moved_to = bv.get("byteOffset", 0) + offsets[bv["buffer"]]
        if "byteOffset" in bv or moved_to:
            bv["byteOffset"] = moved_to
        bv["buffer"] = 0
    out.parent.mkdir(parents=True, exist_ok=True)
    src_dir = d.path.parent if d.path else out.parent
    for im in doc.get("images", []):  # keep external images reachable from the new location
        uri = im.get("uri")
        if uri and not uri.startswith("data:") and "://" not in uri:
            from urllib.parse import quote, unquote

            rel = os.path.relpath(src_dir / unquote(uri), out.parent)
            im["uri"] = quote(Path(rel).as_posix())
    if out.suffix.lower() in (".glb", ".vrm"):
        doc["buffers"] = [{"byteLength": len(merged)}] if merged else []
        data = gltf.glb_bytes(doc, bytes(merged) if merged else None)
        tmp = out.with_name(out.name + ".part")
        tmp.write_bytes(data)
        tmp.replace(out)
        return
    if out.suffix.lower() != ".gltf":
        raise AvatarError(f"{out}: output must end in .glb, .vrm or .gltf")
    bin_name = out.with_suffix(".bin").name
    doc["buffers"] = [{"byteLength": len(merged), "uri": bin_name}] if merged else []
    (out.parent / bin_name).write_bytes(bytes(merged))
    out.write_text(json.dumps(doc, indent=1, ensure_ascii=False), encoding="utf-8")
