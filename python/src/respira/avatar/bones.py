"""Which joints of a glTF skeleton are the humanoid's hips, spine, chest, neck, head, shoulders,
upper arms and upper legs.

Three ways, tried in this order:

1. an explicit mapping (``--bones chest=Spine2,neck=Neck,…``): joint names (or node indices)
   per role; it wins over everything else for the roles it names;
2. the VRM humanoid map (VRM 0.x ``VRM.humanoid.humanBones`` or 1.0
   ``VRMC_vrm.humanoid.humanBones``);
3. bone names, in every scheme in common use (the knowledge is data, spec/bones.json, which the
   viewer's rig reads too; the table of schemes is in docs/avatar.md): VRM-style
   names, VRoid ``J_Bip_*``, Mixamo (any ``prefix:`` or ``mixamorigN_``), Ready Player Me,
   Unreal / MakeHuman, Blender and Rigify (``upper_arm.L``, ``DEF-spine.003``), Unity-style
   (``UpperArmL``, ``UpperLegL``, ``Torso``, ``Abdomen``), Character Creator (``CC_Base_*``),
   DAZ (``lShldr``, ``lThighBend``, ``chestUpper``), 3ds Max Biped (``Bip01 L UpperArm``) and
   simple names (``arm-left``, ``leg-right``, ``torso``);
4. the skeleton's shape, for roles still missing (joints with no names at all): the hips are
   the first joint where two legs and a spine part, the chest the first joint up the spine
   where two arms and a neck part.

Only joints of the file's skins are considered (a mesh node called ``Head`` is no bone).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cache

import numpy as np

from .errors import AvatarError, NoHumanoidError


@cache
def table() -> dict:
    """spec/bones.json: the bone-name knowledge this module shares with the viewer's rig.ts."""
    from ..library import spec_dir

    return json.loads((spec_dir() / "bones.json").read_text(encoding="utf-8"))


_T = table()
ROLES: tuple[str, ...] = tuple(_T["add_breathing"]["roles"])
NEEDED: tuple[str, ...] = tuple(_T["add_breathing"]["needed"])
# Central bones: role → base names (lower case, alphanumerics only, scheme prefix removed), best
# first. The first base that any joint has decides the role.
CENTRAL: dict[str, tuple[str, ...]] = {r: tuple(b) for r, b in _T["central"].items()}
# Bones of a side: role suffix → base names, best first ("leg" alone is the whole leg of a simple
# rig, but Mixamo's LeftLeg is the shin: it is only used when no better name exists).
SIDED: dict[str, tuple[str, ...]] = {p: tuple(b) for p, b in _T["sided"].items()}

_N = _T["names"]
_NAMESPACE = re.compile(_N["namespace"])
_PREFIXES = re.compile(_N["prefix"], re.I)
_CENTRE = re.compile(_N["centre"])
_BLENDER_DUP = re.compile(_N["duplicate"])
_DROP = re.compile(_N["drop"])
_SIDES = tuple(re.compile(s["pattern"], re.I if s["ignore_case"] else 0) for s in _T["sides"])
_CHAIN = _T["spine_chain"]
_SPINE_NUMBERED = re.compile(_CHAIN["numbered"], re.I)
_SPINE_BLENDER = re.compile(_CHAIN["blender"], re.I)
_SCHEMES = tuple(
    (s["scheme"], tuple(re.compile(p, re.I if s["ignore_case"] else 0) for p in s["all"]))
    for s in _T["schemes"]
)


def strip_prefix(name: str) -> str:
    """The bone's own name: ``mixamorig:Spine2`` → ``Spine2``, ``DEF-upper_arm.L`` →
    ``upper_arm.L``, ``CC_Base_L_Thigh`` → ``L_Thigh``, ``J_Bip_C_Hips`` → ``C_Hips``."""
    base = _NAMESPACE.sub("", name).strip()
    for _ in range(_N["prefix_passes"]):
        base = _PREFIXES.sub("", base)
    return base


def normalise(name: str) -> str:
    """Lower case, alphanumerics only, scheme prefix (and VRoid's centre mark ``C_``) removed."""
    return _DROP.sub("", _CENTRE.sub("", strip_prefix(name)).lower())


def side_and_base(name: str) -> tuple[str | None, str]:
    """('left' | 'right' | None, normalised base) of a bone name: ``LeftArm``, ``L_UpperArm``,
    ``lShldr``, ``upper_arm.L``, ``UpperArmL``, ``arm-left``, ``Left arm`` …"""
    raw = _CENTRE.sub("", _BLENDER_DUP.sub("", strip_prefix(name)))  # VRoid's centre bones: C_Hips
    side, rest = None, raw
    for pat in _SIDES:
        m = pat.match(raw)
        if not m:
            continue
        a, b = m.group(1), m.group(2)
        token, rest = (a, b) if a.lower() in ("left", "right", "l", "r") else (b, a)
        side = "left" if token.lower().startswith("l") else "right"
        break
    return side, _DROP.sub("", rest.lower())


@dataclass(frozen=True)
class Humanoid:
    bones: dict[str, int]  # role → node index
    scheme: str

    def describe(self, doc: dict) -> str:
        nodes = doc.get("nodes", [])
        return ", ".join(f"{r}={nodes[i].get('name', i)!s}" for r, i in self.bones.items())


def parents_of(doc: dict) -> dict[int, int]:
    out = {}
    for i, n in enumerate(doc.get("nodes", [])):
        for c in n.get("children", []) or []:
            out[c] = i
    return out


def _depth(i: int, parents: dict[int, int]) -> int:
    k, seen = 0, set()
    while i in parents and i not in seen:
        seen.add(i)
        i, k = parents[i], k + 1
    return k


def skin_joints(doc: dict) -> list[int]:
    out: list[int] = []
    for s in doc.get("skins", []) or []:
        for j in s.get("joints", []):
            if j not in out:
                out.append(j)
    return out


def vrm_bones(doc: dict) -> dict[str, int] | None:
    ext = doc.get("extensions") or {}
    n = len(doc.get("nodes", []))
    if isinstance(ext.get("VRMC_vrm"), dict):
        hb = (ext["VRMC_vrm"].get("humanoid") or {}).get("humanBones") or {}
        if isinstance(hb, dict):
            return {
                k: v["node"]
                for k, v in hb.items()
                if isinstance(v, dict) and isinstance(v.get("node"), int) and 0 <= v["node"] < n
            }
    if isinstance(ext.get("VRM"), dict):
        hb = (ext["VRM"].get("humanoid") or {}).get("humanBones") or []
        if isinstance(hb, list):
            return {
                b["bone"]: b["node"]
                for b in hb
                if isinstance(b, dict) and isinstance(b.get("node"), int) and 0 <= b["node"] < n
            }
    return None


def by_name(doc: dict, candidates: list[int], parents: dict[int, int]) -> tuple[dict[str, int], str]:
    """Roles (of spec/bones.json's ``roles``) → node, from the names of the candidate nodes, and
    the scheme; the viewer's rig.ts resolves names the same way (``resolveNames``)."""
    nodes = doc.get("nodes", [])
    names = {i: str(nodes[i].get("name", "")) for i in candidates if nodes[i].get("name")}
    bones: dict[str, int] = {}

    def pick(matches: list[int]) -> int:
        return min(matches, key=lambda i: (_depth(i, parents), i))

    # numbered spine chains (spine_01…, Spine1/Spine2, spine05…spine01, Rigify spine.001…)
    chain = [i for i, n in names.items() if _SPINE_NUMBERED.match(strip_prefix(n))]
    plain_spine = [i for i, n in names.items() if normalise(n) == "spine"]
    has_neck = any(normalise(n).startswith("neck") for n in names.values())
    blender_chain = sorted(
        (i for i, n in names.items() if _SPINE_BLENDER.match(strip_prefix(n))),
        key=lambda i: (_depth(i, parents), i),
    )
    scheme = "humanoid bone names"
    roles = _CHAIN["blender_roles"]
    if not has_neck and len(blender_chain) >= _CHAIN["blender_length"]:
        # Rigify / Blender metarig: spine (pelvis), .001, .002 chest, .003 upper chest,
        # .004/.005 neck, .006 head
        c = blender_chain
        bones |= dict(zip(roles, c, strict=False))
        if len(c) > len(roles):
            bones["head"] = c[-1]
        scheme = "Blender/Rigify names"
    for role, bases in CENTRAL.items():
        if role in bones:
            continue
        for base in bases:
            m = [i for i, n in names.items() if normalise(n) == base and i not in bones.values()]
            if m:
                bones[role] = pick(m)
                break
    numbered = sorted(
        (i for i in chain if i not in bones.values() and i not in plain_spine),
        key=lambda i: (_depth(i, parents), i),
    )
    if numbered:
        if "spine" not in bones:
            bones["spine"] = numbered[0]
        if "chest" not in bones and (len(numbered) > 1 or "spine" in bones):
            bones["chest"] = numbered[-1]
    sided: dict[tuple[str, str], dict[str, list[int]]] = {}
    for i, n in names.items():
        side, base = side_and_base(n)
        if side:
            sided.setdefault((side, base), {}).setdefault("all", []).append(i)
    for part, bases in SIDED.items():
        for side in ("left", "right"):
            for base in bases:
                m = sided.get((side, base))
                if m:
                    bones[f"{side}{part}"] = pick(m["all"])
                    break
    raw = " ".join(names.values())
    if scheme == "humanoid bone names":
        scheme = next((label for label, pats in _SCHEMES if all(p.search(raw) for p in pats)), scheme)
    return bones, scheme


def _joint_positions(doc: dict, joints: list[int], world) -> dict[int, np.ndarray]:
    return {j: world(j)[:3, 3] for j in joints}


def from_shape(doc: dict, joints: list[int], positions: dict[int, np.ndarray]) -> dict[str, int]:
    """Roles from the skeleton's shape alone: hips = the first joint (from the root) with three
    or more child branches whose largest is the spine and whose two next largest (the legs)
    lie on either side; chest = the first joint up the spine with three or more branches (the
    neck is the one whose end is highest, the arms the two largest others). Left is +X of the
    glTF convention (the asset faces +Z) unless the toes say otherwise."""
    jset = set(joints)
    parents = parents_of(doc)
    kids: dict[int, list[int]] = {j: [] for j in joints}
    roots = []
    for j in joints:
        p = parents.get(j)
        while p is not None and p not in jset:
            p = parents.get(p)
        if p is None:
            roots.append(j)
        else:
            kids[p].append(j)

    def subtree(j: int) -> list[int]:
        out, todo = [], [j]
        while todo:
            k = todo.pop()
            out.append(k)
            todo += kids[k]
        return out

    def chain_end(j: int) -> int:
        while kids[j]:
            j = max(kids[j], key=lambda c: len(subtree(c)))
        return j

    order = list(roots)
    k = 0
    while k < len(order):
        order += kids[order[k]]
        k += 1
    for hips in order:
        ch = sorted(kids[hips], key=lambda c: -len(subtree(c)))
        if len(ch) < 3:
            continue
        spine = ch[0]
        # the chest: first joint up the spine with three or more branches
        chest, j = None, spine
        while True:
            if len(kids[j]) >= 3:
                chest = j
                break
            if not kids[j]:
                break
            j = max(kids[j], key=lambda c: len(subtree(c)))
        if chest is None:
            continue
        up = positions[chest] - positions[hips]
        if np.linalg.norm(up) <= 0:
            continue
        up = up / np.linalg.norm(up)
        branches = kids[chest]
        neck = max(branches, key=lambda c: float(positions[chain_end(c)] @ up))
        arms = sorted((c for c in branches if c != neck), key=lambda c: -len(subtree(c)))[:2]
        legs = ch[1:3]
        if len(arms) < 2:
            continue
        fwd = np.array([0.0, 0.0, 1.0])
        fwd = fwd - up * (fwd @ up)
        if np.linalg.norm(fwd) < 1e-6:
            fwd = np.array([0.0, 1.0, 0.0]) - up * up[1]
        fwd /= np.linalg.norm(fwd)
        toes = [chain_end(leg) for leg in legs]
        ankles = [parents.get(t) for t in toes]
        steps = [
            positions[t] - positions[a]
            for t, a in zip(toes, ankles, strict=True)
            if a in positions and a != t
        ]
        if steps:
            toe_dir = np.mean(steps, axis=0)
            toe_dir -= up * (toe_dir @ up)
            if np.linalg.norm(toe_dir) > 1e-6 and toe_dir @ fwd < 0:
                fwd = -fwd
        left_dir = np.cross(up, fwd)

        def side(pair: list[int], left_dir=left_dir) -> tuple[int, int]:
            a, b = pair
            return (a, b) if (positions[a] - positions[b]) @ left_dir > 0 else (b, a)

        la, ra = side(arms)
        ll, rl = side(legs)

        def upper(arm: int) -> int:  # clavicle, upper arm, forearm, hand…: skip the clavicle
            path = [arm]
            while kids[path[-1]]:
                path.append(max(kids[path[-1]], key=lambda k: len(subtree(k))))
            return path[1] if len(path) >= 4 else path[0]

        neck_chain = [neck]
        while kids[neck_chain[-1]]:
            neck_chain.append(max(kids[neck_chain[-1]], key=lambda c: len(subtree(c))))
        out = {
            "hips": hips,
            "spine": spine,
            "chest": chest,
            "neck": neck,
            "head": neck_chain[1] if len(neck_chain) > 1 else neck,
            "leftUpperArm": upper(la),
            "rightUpperArm": upper(ra),
            "leftUpperLeg": ll,
            "rightUpperLeg": rl,
        }
        if upper(la) != la:
            out["leftShoulder"], out["rightShoulder"] = la, ra
        return out
    return {}


def parse_mapping(text: str, doc: dict) -> dict[str, int]:
    """``chest=Spine2,neck=Neck,leftUpperArm=L_arm,…`` (names or node indices) → role → node."""
    nodes = doc.get("nodes", [])
    by_name: dict[str, int] = {}
    for i, n in enumerate(nodes):
        if isinstance(n, dict) and isinstance(n.get("name"), str):
            by_name.setdefault(n["name"], i)
    out: dict[str, int] = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        role, eq, value = item.partition("=")
        role, value = role.strip(), value.strip()
        if not eq or not value:
            raise AvatarError(f"--bones: {item!r} is not ROLE=NAME")
        if role not in ROLES:
            raise AvatarError(f"--bones: unknown role {role!r} (roles: {', '.join(ROLES)})")
        if value in by_name:
            out[role] = by_name[value]
        elif value.isdigit() and int(value) < len(nodes):
            out[role] = int(value)
        else:
            raise AvatarError(f"--bones: {role}={value}: no node is called {value!r}")
    return out


def find_humanoid(doc: dict, explicit: dict[str, int] | None = None, world=None) -> Humanoid:
    """The humanoid roles of a glTF's nodes; raises NoHumanoidError saying what is missing.

    ``world(node) → 4×4`` gives bind-pose joint placements for the shape fallback (without it
    only the hierarchy's node transforms are used)."""
    nodes = doc.get("nodes", [])
    parents = parents_of(doc)
    joints = skin_joints(doc) or list(range(len(nodes)))
    vrm = vrm_bones(doc)
    if vrm:
        bones = {r: n for r, n in vrm.items() if r in ROLES}
        scheme = "VRM humanoid"
    else:
        found, scheme = by_name(doc, joints, parents)
        bones = {r: n for r, n in found.items() if r in ROLES}  # not the lower arms (the viewer's)
    if "neck" not in bones and "head" in bones:
        bones["neck"] = bones["head"]
    if "chest" not in bones and "upperChest" in bones:
        bones["chest"] = bones["upperChest"]
    if "chest" not in bones and "spine" in bones:
        bones["chest"] = bones["spine"]
    if explicit:
        bones |= explicit
        scheme = "explicit --bones" if all(r in explicit for r in NEEDED) else scheme + " and --bones"
    if any(r not in bones for r in NEEDED):
        if world is None:
            from .addbreathing import node_world

            def world(i, _d=doc, _p=parents):
                return node_world(_d, i, _p)

        shape = from_shape(doc, joints, _joint_positions(doc, joints, world))
        if shape:
            for r, n in shape.items():
                bones.setdefault(r, n)
            if explicit:
                scheme = "skeleton shape and --bones"
            else:
                scheme = "skeleton shape" if not (set(bones) - set(shape)) else scheme + " and skeleton shape"
    missing = [r for r in NEEDED if r not in bones]
    if missing:
        raise NoHumanoidError(
            "no humanoid chest found: the file has no bones for "
            + ", ".join(missing)
            + " (looked for a VRM humanoid map, bone names of the common schemes — Mixamo, Ready "
            "Player Me, VRoid, Unreal/MakeHuman, Blender/Rigify, Unity, Character Creator, DAZ — and "
            "a skeleton shaped like a spine with two arms, two legs and a head; name them with "
            "--bones chest=NAME,neck=NAME,leftUpperArm=NAME,…)"
        )
    return Humanoid(bones, scheme)
