/**
 * rig.ts on skeletons built here: the joints are found under every naming scheme in common use,
 * and a character bound in a T-pose is stood with its arms hanging at its sides (an arms-down
 * bind is left as it is). And the bone-name parity with add-breathing: on every skeleton of
 * fixtures/bone-skeletons.json (python/tests/avatar/bone_fixture.py) the names resolve to what
 * add-breathing's resolver finds there (`shared`), and the rig differs from what it found before
 * spec/bones.json (`viewer`) only where the two tables disagreed.
 */

import { Bone, Group, Vector3 } from "three";
import { describe, expect, it } from "vitest";

import BONES from "../../spec/bones.json";
import { HANG_FROM, HANG_OUT, ROLES, Rig, resolveNames, sideAndBase } from "../src/rig.js";
import { SKELETONS, type Skeleton, load } from "./bone-fixture.js";

type Names = Record<
  "hips" | "spine" | "chest" | "neck" | "head" | "armL" | "foreL" | "handL" | "armR" | "foreR" | "handR",
  string
>;

/** A humanoid skeleton facing +Z (its left is +X), arms out sideways (T-pose) or hanging. */
function skeleton(n: Names, pose: "t" | "down"): Group {
  const root = new Group();
  const bone = (name: string, parent: Bone | Group, x: number, y: number, z = 0) => {
    const b = new Bone();
    b.name = name;
    b.position.set(x, y, z);
    parent.add(b);
    return b;
  };
  const hips = bone(n.hips, root, 0, 1.0);
  const spine = bone(n.spine, hips, 0, 0.1);
  const chest = bone(n.chest, spine, 0, 0.25);
  const neck = bone(n.neck, chest, 0, 0.2);
  bone(n.head, neck, 0, 0.1);
  for (const side of [1, -1]) {
    const [arm, fore, hand] = side > 0 ? [n.armL, n.foreL, n.handL] : [n.armR, n.foreR, n.handR];
    const a = bone(arm, chest, side * 0.18, 0.15);
    const [dx, dy] = pose === "t" ? [side * 0.28, 0] : [side * 0.03, -0.28];
    const f = bone(fore, a, dx, dy);
    bone(hand, f, dx, dy);
  }
  root.updateMatrixWorld(true);
  return root;
}

const SCHEMES: Record<string, Names> = {
  "Unreal / MakeHuman": {
    hips: "pelvis",
    spine: "spine_01",
    chest: "spine_03",
    neck: "neck_01",
    head: "head",
    armL: "upperarm_l",
    foreL: "lowerarm_l",
    handL: "hand_l",
    armR: "upperarm_r",
    foreR: "lowerarm_r",
    handR: "hand_r",
  },
  "Mixamo / Ready Player Me": {
    hips: "mixamorig:Hips",
    spine: "mixamorig:Spine",
    chest: "mixamorig:Spine2",
    neck: "mixamorig:Neck",
    head: "mixamorig:Head",
    armL: "mixamorig:LeftArm",
    foreL: "mixamorig:LeftForeArm",
    handL: "mixamorig:LeftHand",
    armR: "mixamorig:RightArm",
    foreR: "mixamorig:RightForeArm",
    handR: "mixamorig:RightHand",
  },
  "Blender / Rigify": {
    hips: "DEF-pelvis",
    spine: "DEF-spine",
    chest: "DEF-spine.001",
    neck: "DEF-neck",
    head: "DEF-head",
    armL: "DEF-upper_arm.L",
    foreL: "DEF-forearm.L",
    handL: "DEF-hand.L",
    armR: "DEF-upper_arm.R",
    foreR: "DEF-forearm.R",
    handR: "DEF-hand.R",
  },
  "Unity-style": {
    hips: "Hips",
    spine: "Abdomen",
    chest: "Chest",
    neck: "Neck",
    head: "Head",
    armL: "UpperArmL",
    foreL: "LowerArmL",
    handL: "HandL",
    armR: "UpperArmR",
    foreR: "LowerArmR",
    handR: "HandR",
  },
  "VRoid export": {
    hips: "J_Bip_C_Hips",
    spine: "J_Bip_C_Spine",
    chest: "J_Bip_C_UpperChest",
    neck: "J_Bip_C_Neck",
    head: "J_Bip_C_Head",
    armL: "J_Bip_L_UpperArm",
    foreL: "J_Bip_L_LowerArm",
    handL: "J_Bip_L_Hand",
    armR: "J_Bip_R_UpperArm",
    foreR: "J_Bip_R_LowerArm",
    handR: "J_Bip_R_Hand",
  },
  "Character Creator": {
    hips: "CC_Base_Hip",
    spine: "CC_Base_Waist",
    chest: "CC_Base_Spine02",
    neck: "CC_Base_NeckTwist01",
    head: "CC_Base_Head",
    armL: "CC_Base_L_Upperarm",
    foreL: "CC_Base_L_Forearm",
    handL: "CC_Base_L_Hand",
    armR: "CC_Base_R_Upperarm",
    foreR: "CC_Base_R_Forearm",
    handR: "CC_Base_R_Hand",
  },
  DAZ: {
    hips: "hip",
    spine: "abdomenLower",
    chest: "chestUpper",
    neck: "neckLower",
    head: "head",
    armL: "lShldrBend",
    foreL: "lForearmBend",
    handL: "lHand",
    armR: "rShldrBend",
    foreR: "rForearmBend",
    handR: "rHand",
  },
};

const ALL = ["spine", "chest", "neck", "head", "upperArmL", "upperArmR", "lowerArmL", "lowerArmR"];

function armDirection(root: Group, names: Names, side: "L" | "R"): Vector3 {
  root.updateMatrixWorld(true);
  const get = (name: string) => root.getObjectByName(name)!.getWorldPosition(new Vector3());
  const [a, f] = side === "L" ? [names.armL, names.foreL] : [names.armR, names.foreR];
  return get(f).sub(get(a)).normalize();
}

describe("Rig", () => {
  for (const [scheme, names] of Object.entries(SCHEMES)) {
    it(`finds every joint of a ${scheme} skeleton`, () => {
      const root = skeleton(names, "down");
      const rig = new Rig(root, null);
      expect(rig.found.sort()).toEqual([...ALL].sort());
      expect(rig.joints.upperArmL?.node.name).toBe(names.armL);
      expect(rig.joints.lowerArmR?.node.name).toBe(names.foreR);
      expect(rig.joints.chest?.node.name).toBe(names.chest);
    });
  }

  it("stands a T-pose bind with its arms hanging at its sides, under every pose", () => {
    const names = SCHEMES["Mixamo / Ready Player Me"];
    const root = skeleton(names, "t");
    const rig = new Rig(root, null);
    expect(rig.hung.upperArmL).toBeCloseTo(84, 0);
    expect(rig.hung.upperArmR).toBeCloseTo(84, 0);
    rig.reset();
    for (const side of ["L", "R"] as const) {
      const d = armDirection(root, names, side);
      const out = side === "L" ? 1 : -1;
      expect(d.y).toBeCloseTo(-Math.cos(HANG_OUT), 6); // hanging, 6° out
      expect(d.x * out).toBeCloseTo(Math.sin(HANG_OUT), 6);
    }
    // a pose turns the hanging arm, not the T-pose's: 5° forward swings the hand forward
    rig.set("upperArmL", [(-5 * Math.PI) / 180, 0, 0]);
    const d = armDirection(root, names, "L");
    expect(d.y).toBeLessThan(-0.98);
    expect(Math.abs(d.z)).toBeCloseTo(Math.sin((5 * Math.PI) / 180) * Math.cos(HANG_OUT), 3);
  });

  it("takes the roles the file names (add-breathing's humanoid map) over unknown names", () => {
    const names: Names = {
      hips: "joint0",
      spine: "joint1",
      chest: "joint2",
      neck: "joint3",
      head: "joint4",
      armL: "joint5",
      foreL: "joint6",
      handL: "joint7",
      armR: "joint8",
      foreR: "joint9",
      handR: "joint10",
    };
    const root = skeleton(names, "t");
    expect(new Rig(root, null).found).toEqual([]); // nothing by name
    const by = (n: string) => root.getObjectByName(n)!;
    const map = new Map([
      ["spine", by("joint1")],
      ["chest", by("joint2")],
      ["neck", by("joint3")],
      ["head", by("joint4")],
      ["leftUpperArm", by("joint5")],
      ["rightUpperArm", by("joint8")],
    ]);
    const rig = new Rig(root, null, map);
    expect(rig.found.sort()).toEqual([...ALL].sort());
    expect(rig.joints.lowerArmL?.node.name).toBe("joint6"); // the upper arm's child joint
    expect(rig.hung.upperArmR).toBeCloseTo(84, 0); // and so it is stood with its arms down
  });

  it("leaves an arms-down bind as it is", () => {
    const names = SCHEMES["Unreal / MakeHuman"];
    const root = skeleton(names, "down");
    const before = armDirection(root, names, "L");
    const rig = new Rig(root, null);
    expect(rig.hung).toEqual({ upperArmL: 0, upperArmR: 0 });
    rig.reset();
    expect(armDirection(root, names, "L").angleTo(before)).toBeLessThan(1e-9);
    expect(before.angleTo(new Vector3(0, -1, 0))).toBeLessThan(HANG_FROM);
  });
});

/** The fixture skeleton's skin joints (all nodes when it has none), as add-breathing sees them. */
function joints(s: Skeleton): number[] {
  const all = s.nodes.map((_, i) => i);
  const skin = all.filter((i) => s.nodes[i][2] === "j");
  return skin.length ? skin : all;
}

function depth(s: Skeleton, i: number): number {
  let d = 0;
  for (let p = s.nodes[i][1]; p >= 0; p = s.nodes[p][1]) d++;
  return d;
}

/** The rig's joints on a fixture skeleton loaded as three.js loads it: joint → node index. */
function rigJoints(s: Skeleton): Record<string, number> {
  const { root, index } = load(s);
  const rig = new Rig(root, null);
  return Object.fromEntries(Object.entries(rig.joints).map(([role, j]) => [role, index.get(j.node)!]));
}

const named = (s: Skeleton, roles: Record<string, number>) =>
  Object.fromEntries(Object.entries(roles).map(([r, i]) => [r, s.nodes[i][0]]));

/**
 * Where the viewer's old table and add-breathing's disagreed, and the viewer now does what
 * test_bones.py and docs/avatar.md's table say (joint → the node it now takes).
 */
const CHANGED: Record<string, Record<string, string>> = {
  // no Biped names in the old table, and three.js's sanitised `Bip01_Spine`
  "test_bones: 3ds Max Biped": {
    spine: "Bip01 Spine",
    chest: "Bip01 Spine2",
    neck: "Bip01 Neck",
    head: "Bip01 Head",
    upperArmL: "Bip01 L UpperArm",
    upperArmR: "Bip01 R UpperArm",
    lowerArmL: "Bip01 L Forearm",
    lowerArmR: "Bip01 R Forearm",
  },
  // MakeHuman numbers its spine from the top: the old table took spine01 (the top) for the spine
  "test_bones: MakeHuman default": {
    spine: "spine05",
    chest: "spine01",
    upperArmL: "upperarm01.L",
    upperArmR: "upperarm01.R",
  },
  // three.js's sanitised names (`Character1Spine`, `mixamorig7Spine`) hid the prefix; the rig
  // now reads the file's own names (userData.name)
  "test_bones: Mixamo, any prefix": {
    spine: "Character1:Spine",
    chest: "Character1:Spine2",
    neck: "Character1:Neck",
    head: "Character1:Head",
    upperArmL: "Character1:LeftArm",
    upperArmR: "Character1:RightArm",
    lowerArmL: "Character1:LeftForeArm",
    lowerArmR: "Character1:RightForeArm",
  },
  "test_bones: Mixamo, numbered prefix": {
    spine: "mixamorig7:Spine",
    chest: "mixamorig7:Spine1",
    neck: "mixamorig7:Neck",
    head: "mixamorig7:Head",
    upperArmL: "mixamorig7:LeftArm",
    upperArmR: "mixamorig7:RightArm",
    lowerArmL: "mixamorig7:LeftForeArm",
    lowerArmR: "mixamorig7:RightForeArm",
  },
  // a Rigify chain without a neck: DEF-spine is the pelvis, .003 the upper chest, .004 the neck
  "test_bones: Rigify DEF-": {
    spine: "DEF-spine.001",
    chest: "DEF-spine.003",
    neck: "DEF-spine.004",
    head: "DEF-spine.006",
  },
  // Kenney's whole arms (`arm-left`) and RobotExpressive's Torso were not in the old table
  "test_bones: Simple (Kenney)": { upperArmL: "arm-left", upperArmR: "arm-right" },
  "real avatar: kenney_mini_character-male-a.glb": { upperArmL: "arm-left", upperArmR: "arm-right" },
  "test_bones: Unity-style (RobotExpressive)": { chest: "Torso" },
  // UE5's chest is the deepest numbered spine joint, spine_05 (the old table stopped at spine_03)
  "test_bones: Unreal (UE5) / MakeHuman game engine": { chest: "spine_05" },
};

describe("bone names: one table with add-breathing (spec/bones.json)", () => {
  it("the rig's joints are the table's viewer joints", () => {
    expect([...ROLES].sort()).toEqual(Object.keys(BONES.viewer).sort());
    for (const roles of Object.values(BONES.viewer)) for (const r of roles) expect(BONES.roles).toContain(r);
  });

  it(`resolves the names of ${SKELETONS.length} skeletons as add-breathing does`, () => {
    const wrong: string[] = [];
    for (const s of SKELETONS) {
      const cand = joints(s);
      const found = resolveNames(cand.map((i) => ({ name: s.nodes[i][0] ?? "", depth: depth(s, i) })));
      const got = Object.fromEntries(Object.entries(found).map(([r, k]) => [r, cand[k]]));
      try {
        expect(got).toEqual(s.shared);
      } catch {
        wrong.push(s.id);
      }
    }
    expect(wrong).toEqual([]);
  });

  it("the rig, on the skeletons as three.js loads them, takes add-breathing's roles", () => {
    const wrong: string[] = [];
    for (const s of SKELETONS) {
      const want: Record<string, number> = {};
      for (const [joint, roles] of Object.entries(BONES.viewer)) {
        const i = roles.map((r) => s.shared[r]).find((x) => x !== undefined);
        if (i !== undefined) want[joint] = i;
      }
      try {
        expect(rigJoints(s)).toEqual(want);
      } catch {
        wrong.push(s.id);
      }
    }
    expect(wrong).toEqual([]);
  });

  it("finds what it found before the table, except where the two tables disagreed", () => {
    let gained = 0;
    for (const s of SKELETONS) {
      const now = named(s, rigJoints(s));
      const before = named(s, s.viewer);
      if (s.id.startsWith("name: ")) {
        // one generated name: the old table's answers all kept, add-breathing's bases added
        for (const [joint, name] of Object.entries(before)) expect(now[joint], s.id).toBe(name);
        gained += Object.keys(now).length - Object.keys(before).length;
      } else {
        expect(now, s.id).toEqual({ ...before, ...(CHANGED[s.id] ?? {}) });
      }
    }
    expect(gained).toBeGreaterThan(0);
  });

  it("reads sides and bases as add-breathing does", () => {
    expect(sideAndBase("DEF-upper_arm.L.001")).toEqual(["left", "upperarm"]);
    expect(sideAndBase("lShldrBend")).toEqual(["left", "shldrbend"]);
    expect(sideAndBase("UpperArmR")).toEqual(["right", "upperarm"]);
    expect(sideAndBase("Bip01 R Thigh")).toEqual(["right", "thigh"]);
    expect(sideAndBase("mixamorig:Spine2")).toEqual([null, "spine2"]);
  });
});
