"""The skeletons the bone-name parity test runs through both resolvers (add-breathing's
``respira.avatar.bones`` and the viewer's ``rig.ts``), written to
``viewer/test/fixtures/bone-skeletons.json``:

* every scheme of test_bones.py and of viewer/test/rig.test.ts, built as those tests build them;
* the default character (Unreal names) and its Mixamo and VRoid renamings (humanoids.py), when
  the built character is in the cache;
* the real avatars of ``$RESPIRA_TEST_AVATARS`` (names and hierarchy only);
* one joint per name generated from spec/bones.json's bases in every scheme's spelling.

Per skeleton ``python`` and ``viewer`` are what the two resolvers found before spec/bones.json
(kept), ``shared`` what add-breathing's resolver finds now with every role of the table
(rewritten each time). Each node is ``[name or null, parent index or -1, kind]`` with kind
``j`` (a skin joint), ``m`` (a mesh node) or ``n`` (another node). Regenerate with
``.venv/bin/python python/tests/avatar/bone_fixture.py [--record] [--viewer FILE]``: ``--record``
stores what add-breathing's resolver finds now (as ``python``), ``--viewer`` what the viewer's
found (as ``viewer``, from the file ``RECORD_BONES=1 npx vitest run test/record-bones.test.ts``
writes, /tmp/bone-viewer-roles.json) — only when a behaviour is meant to change; otherwise the
recorded ones are kept.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
OUT = REPO / "viewer" / "test" / "fixtures" / "bone-skeletons.json"
sys.path.insert(0, str(HERE))

# viewer/test/rig.test.ts's schemes: hips, spine, chest, neck, head, then per side upper arm,
# forearm, hand
VIEWER_SCHEMES = {
    "Unreal / MakeHuman": "pelvis spine_01 spine_03 neck_01 head upperarm_l lowerarm_l hand_l",
    "Mixamo / Ready Player Me": "mixamorig:Hips mixamorig:Spine mixamorig:Spine2 mixamorig:Neck "
    "mixamorig:Head mixamorig:LeftArm mixamorig:LeftForeArm mixamorig:LeftHand",
    "Blender / Rigify": "DEF-pelvis DEF-spine DEF-spine.001 DEF-neck DEF-head DEF-upper_arm.L "
    "DEF-forearm.L DEF-hand.L",
    "Unity-style": "Hips Abdomen Chest Neck Head UpperArmL LowerArmL HandL",
    "VRoid export": "J_Bip_C_Hips J_Bip_C_Spine J_Bip_C_UpperChest J_Bip_C_Neck J_Bip_C_Head "
    "J_Bip_L_UpperArm J_Bip_L_LowerArm J_Bip_L_Hand",
    "Character Creator": "CC_Base_Hip CC_Base_Waist CC_Base_Spine02 CC_Base_NeckTwist01 CC_Base_Head "
    "CC_Base_L_Upperarm CC_Base_L_Forearm CC_Base_L_Hand",
    "DAZ": "hip abdomenLower chestUpper neckLower head lShldrBend lForearmBend lHand",
}
VIEWER_RIGHT = {
    "Unreal / MakeHuman": ("_l", "_r"),
    "Mixamo / Ready Player Me": ("Left", "Right"),
    "Blender / Rigify": (".L", ".R"),
    "Unity-style": ("L", "R"),
    "VRoid export": ("_L_", "_R_"),
    "Character Creator": ("_L_", "_R_"),
    "DAZ": ("l", "r"),
}


def _viewer_skeleton(scheme: str) -> list:
    hips, spine, chest, neck, head, *arm = VIEWER_SCHEMES[scheme].split()
    a, b = VIEWER_RIGHT[scheme]

    def right(n: str) -> str:
        if scheme == "Unity-style":
            return n[:-1] + "R"
        if scheme == "DAZ":
            return "r" + n[1:]
        return n.replace(a, b)

    nodes = [[hips, -1, "j"], [spine, 0, "j"], [chest, 1, "j"], [neck, 2, "j"], [head, 3, "j"]]
    for side in (arm, [right(n) for n in arm]):
        for k, n in enumerate(side):
            nodes.append([n, 2 if k == 0 else len(nodes) - 1, "j"])
    return nodes


def _from_doc(doc: dict) -> list:
    nodes = doc.get("nodes", [])
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", []) or []}
    joints = {j for s in doc.get("skins", []) or [] for j in s.get("joints", [])}
    return [
        [
            n.get("name") if isinstance(n.get("name"), str) else None,
            parent.get(i, -1),
            "j" if i in joints else "m" if "mesh" in n else "n",
        ]
        for i, n in enumerate(nodes)
    ]


def _renamed(nodes: list, names: dict[str, str]) -> list:
    return [[names.get(n, n) if n else n, p, k] for n, p, k in nodes]


# spellings of a base per scheme: central (base) and sided (base, side) → name
CENTRAL_FORMS = (
    "{B}",
    "{b}",
    "mixamorig:{B}",
    "mixamorig7:{B}",
    "mixamorig_{B}",
    "Character1:{B}",
    "J_Bip_C_{B}",
    "CC_Base_{B}",
    "DEF-{b}",
    "ORG-{b}",
    "Bip01 {B}",
    "Armature|{B}",
    "{b}.001",
)
SIDED_FORMS = (
    "{Side}{B}",
    "{Side} {b}",
    "{side}_{b}",
    "{b}-{side}",
    "{B}{Side}",
    "{b}_{s}",
    "{b}.{S}",
    "{b}.{S}.001",
    "{B}{S}",
    "{B}_{S}",
    "{S}_{B}",
    "{s}{B}",
    "mixamorig:{Side}{B}",
    "mixamorig_{Side}{B}",
    "J_Bip_{S}_{B}",
    "CC_Base_{S}_{B}",
    "DEF-{b}.{S}",
    "Bip01 {S} {B}",
)


def _cap(b: str) -> str:
    return b[:1].upper() + b[1:]


def generated_names(central: dict, sided: dict) -> list[str]:
    out: list[str] = []
    for bases in central.values():
        for b in bases:
            out += [f.format(B=_cap(b), b=b) for f in CENTRAL_FORMS]
    for bases in sided.values():
        for b in bases:
            for side in ("left", "right"):
                out += [
                    f.format(B=_cap(b), b=b, Side=_cap(side), side=side, S=side[0].upper(), s=side[0])
                    for f in SIDED_FORMS
                ]
    return list(dict.fromkeys(out))


def skeletons() -> list[dict]:
    from test_bones import SCHEMES, build

    out: list[dict] = []
    for name in sorted(SCHEMES):
        trunk, arm, leg, arm_at, leg_at, pairs, _ = SCHEMES[name]
        doc = build(trunk, arm, leg, arm_at, leg_at, pairs)
        out.append({"id": f"test_bones: {name}", "nodes": _from_doc(doc)})
    for name in VIEWER_SCHEMES:
        out.append({"id": f"rig.test.ts: {name}", "nodes": _viewer_skeleton(name)})
    cache = Path(os.environ.get("RESPIRA_CACHE", Path.home() / ".cache" / "respira")) / "avatar"
    from humanoids import MIXAMO, VROID

    from respira.avatar.gltf import load

    for file in ("respira-default.glb", "respira-default-rpm.glb"):
        if (cache / file).is_file():
            nodes = _from_doc(load(cache / file).json)
            out.append({"id": f"default character: {file}", "nodes": nodes})
            if file == "respira-default.glb":
                out.append({"id": "default character renamed: Mixamo", "nodes": _renamed(nodes, MIXAMO)})
                out.append({"id": "default character renamed: VRoid", "nodes": _renamed(nodes, VROID)})
    real = os.environ.get("RESPIRA_TEST_AVATARS")
    if real:
        for f in sorted(Path(real).iterdir()):
            if f.suffix in (".glb", ".gltf", ".vrm"):
                out.append({"id": f"real avatar: {f.name}", "nodes": _from_doc(load(f).json)})
    # one joint per generated name (central and sided bases in every scheme's spelling)
    table = json.loads((REPO / "spec" / "bones.json").read_text(encoding="utf-8"))
    for n in generated_names(table["central"], table["sided"]):
        out.append({"id": f"name: {n}", "nodes": [[n, -1, "j"]]})
    return out


def doc_of(nodes: list) -> dict:
    """The glTF document of a fixture skeleton (names, hierarchy, one skin of its joints)."""
    out = [{"name": n} if n is not None else {} for n, _, _ in nodes]
    for i, (_, p, k) in enumerate(nodes):
        if p >= 0:
            out[p].setdefault("children", []).append(i)
        if k == "m":
            out[i]["mesh"] = 0
    joints = [i for i, (_, _, k) in enumerate(nodes) if k == "j"]
    return {"asset": {"version": "2.0"}, "nodes": out, "skins": [{"joints": joints}] if joints else []}


def shared_roles(nodes: list) -> dict[str, int]:
    """Every role of spec/bones.json the names give (lower arms included): what the viewer's
    resolveNames must find on the same joints."""
    from respira.avatar import bones

    doc = doc_of(nodes)
    joints = bones.skin_joints(doc) or list(range(len(nodes)))
    return dict(sorted(bones.by_name(doc, joints, bones.parents_of(doc))[0].items()))


def python_roles(nodes: list) -> dict:
    """add-breathing's by-name stage on a fixture skeleton: role → node index, and the scheme."""
    from respira.avatar import bones

    doc = doc_of(nodes)
    joints = bones.skin_joints(doc) or list(range(len(nodes)))
    found, scheme = bones.by_name(doc, joints, bones.parents_of(doc))
    found = {r: i for r, i in found.items() if r in bones.ROLES}
    return {"roles": dict(sorted(found.items())), "scheme": scheme}


def main(argv: list[str]) -> None:
    old = {s["id"]: s for s in json.loads(OUT.read_text())["skeletons"]} if OUT.is_file() else {}
    skels = skeletons()
    made = {s["id"] for s in skels}
    # skeletons that cannot be made here (no $RESPIRA_TEST_AVATARS, no built character) are kept
    skels += [{"id": i, "nodes": s["nodes"]} for i, s in old.items() if i not in made]
    viewer = None
    if "--viewer" in argv:  # what viewer/test/record-bones.test.ts wrote (RECORD_BONES=1)
        viewer = json.loads(Path(argv[argv.index("--viewer") + 1]).read_text())
    for s in skels:
        prev = old.get(s["id"], {})
        if "--record" in argv or "python" not in prev:
            s["python"] = python_roles(s["nodes"])
        else:
            s["python"] = prev["python"]
        s["shared"] = shared_roles(s["nodes"])
        if viewer is not None:
            s["viewer"] = viewer[s["id"]]
        elif "viewer" in prev:
            s["viewer"] = prev["viewer"]
    doc = {
        "description": "Skeletons run through both bone-name resolvers (python/tests/avatar/bone_fixture.py "
        "writes them); `python`: what add-breathing's by-name stage found (role → node index), "
        "`viewer`: what viewer/src/rig.ts found (role → node index), both recorded from the code before "
        "spec/bones.json; `shared`: every role the table gives on the skin joints, as add-breathing "
        "resolves them now (test_bone_parity.py checks it is current, viewer/test/rig.test.ts that "
        "the viewer's resolveNames and rig agree).",
        "skeletons": skels,
    }
    OUT.write_text(json.dumps(doc, indent=None, separators=(",", ":")).replace('{"id"', '\n{"id"') + "\n")
    print(f"{OUT}: {len(skels)} skeletons")


if __name__ == "__main__":
    main(sys.argv[1:])
