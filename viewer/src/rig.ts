/**
 * The joints idle motion and the startle's head pull move, found by name (the default
 * character's Unreal-style names, Mixamo's) or through a VRM's humanoid map, and turned in
 * **model space**: a rotation about +X bends a joint forward, about +Y turns it to the
 * character's left, about +Z leans it to its right (the character stands at the origin facing
 * +Z, Y up). Each joint keeps its rest rotation; a pose is applied on top of it:
 *
 *     local = Qp⁻¹ · R · Qp · rest      (Qp: the parent's world rotation at rest)
 *
 * so the same angles suit any rig, whatever its bones' local axes or rest pose.
 */

import { Euler, Quaternion, type Object3D } from "three";
import type { VRM } from "@pixiv/three-vrm";

import type { Angles } from "./idle.js";

/** The roles a rig can fill. */
export const ROLES = [
  "spine",
  "chest",
  "neck",
  "head",
  "upperArmL",
  "upperArmR",
  "lowerArmL",
  "lowerArmR",
] as const;
export type Role = (typeof ROLES)[number];

const FINGER = /^(index|middle|ring|pinky|little)/i;

/** Bone names per role: the default character (Unreal mannequin names) and Mixamo's. */
const NAMES: Record<Role, string[]> = {
  spine: ["spine_01", "spine"],
  chest: ["spine_03", "spine2", "upperchest", "spine_02", "spine1", "chest"],
  neck: ["neck_01", "neck"],
  head: ["head"],
  upperArmL: ["upperarm_l", "leftarm"],
  upperArmR: ["upperarm_r", "rightarm"],
  lowerArmL: ["lowerarm_l", "leftforearm"],
  lowerArmR: ["lowerarm_r", "rightforearm"],
};

const VRM_ROLE: Record<Role, string[]> = {
  spine: ["spine"],
  chest: ["upperChest", "chest"],
  neck: ["neck"],
  head: ["head"],
  upperArmL: ["leftUpperArm"],
  upperArmR: ["rightUpperArm"],
  lowerArmL: ["leftLowerArm"],
  lowerArmR: ["rightLowerArm"],
};

const VRM_FINGERS = ["Index", "Middle", "Ring", "Little"].flatMap((f) =>
  ["Proximal", "Intermediate", "Distal"].map((p) => f + p),
);

function key(name: string): string {
  return name
    .replace(/^.*[:|]/, "")
    .replace(/^mixamorig/i, "")
    .toLowerCase();
}

class Joint {
  readonly rest: Quaternion;
  readonly parent: Quaternion;
  readonly parentInverse: Quaternion;
  constructor(readonly node: Object3D) {
    this.rest = node.quaternion.clone();
    this.parent = new Quaternion();
    node.parent?.getWorldQuaternion(this.parent);
    this.parentInverse = this.parent.clone().invert();
  }
}

const _e = new Euler();
const _q = new Quaternion();

/** The joints of one character that idle motion can move. */
export class Rig {
  readonly joints: Partial<Record<Role, Joint>> = {};
  readonly fingersL: Joint[] = [];
  readonly fingersR: Joint[] = [];

  /** Find the joints under `root` (call with the character at rest, world matrices updated). */
  constructor(root: Object3D, vrm: VRM | null) {
    root.updateWorldMatrix(true, true);
    if (vrm) {
      for (const role of ROLES) {
        for (const name of VRM_ROLE[role]) {
          const node = vrm.humanoid.getRawBoneNode(name as never);
          if (node) {
            this.joints[role] = new Joint(node);
            break;
          }
        }
      }
      for (const f of VRM_FINGERS) {
        const l = vrm.humanoid.getRawBoneNode(("left" + f) as never);
        const r = vrm.humanoid.getRawBoneNode(("right" + f) as never);
        if (l) this.fingersL.push(new Joint(l));
        if (r) this.fingersR.push(new Joint(r));
      }
      return;
    }
    const byName = new Map<string, Object3D>();
    root.traverse((o) => {
      if ((o as { isBone?: boolean }).isBone || o.type === "Object3D" || o.type === "Group") {
        const k = key(o.name);
        if (k && !byName.has(k)) byName.set(k, o);
      }
    });
    for (const role of ROLES) {
      for (const name of NAMES[role]) {
        const node = byName.get(name);
        if (node) {
          this.joints[role] = new Joint(node);
          break;
        }
      }
    }
    for (const [k, node] of byName) {
      // default character: index_01_l …; Mixamo: lefthandindex1 …
      const m = /^(?:(left|right)hand)?(index|middle|ring|pinky)(?:_0)?([123])(?:_([lr]))?$/.exec(k);
      if (!m || !FINGER.test(m[2])) continue;
      const side = m[1] ? (m[1] === "left" ? "l" : "r") : m[4];
      if (side === "l") this.fingersL.push(new Joint(node));
      else if (side === "r") this.fingersR.push(new Joint(node));
    }
  }

  /** Roles found (for messages and tests). */
  get found(): string[] {
    return [...Object.keys(this.joints), ...(this.fingersL.length ? ["fingers"] : [])];
  }

  /** Turn `role` by model-space angles from its rest rotation (zeros: the rest pose). */
  set(role: Role, a: Angles): void {
    const j = this.joints[role];
    if (j) turn(j, a[0], a[1], a[2]);
  }

  /** Curl the fingers (radians, + flexes): about the model's Z axis, towards the palm of a
   * hand hanging with the palm to the thigh (and down for a T-pose's palm-down hand). */
  curl(left: number, right: number): void {
    for (const j of this.fingersL) turn(j, 0, 0, -left);
    for (const j of this.fingersR) turn(j, 0, 0, right);
  }

  /** Back to the rest pose. */
  reset(): void {
    for (const role of ROLES) this.set(role, [0, 0, 0]);
    this.curl(0, 0);
  }
}

function turn(j: Joint, x: number, y: number, z: number): void {
  _q.setFromEuler(_e.set(x, y, z, "XYZ"));
  // local = Qp⁻¹ · R · Qp · rest
  j.node.quaternion.copy(j.parentInverse).multiply(_q).multiply(j.parent).multiply(j.rest);
}
