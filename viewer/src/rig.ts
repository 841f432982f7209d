/**
 * The joints idle motion and the startle's head pull move, found through a VRM's humanoid map,
 * the roles the file names, or by name — spec/bones.json, the table add-breathing reads too,
 * resolved as it resolves it ({@link resolveNames}) — and turned in
 * **model space**: a rotation about +X bends a joint forward, about +Y turns it to the
 * character's left, about +Z leans it to its right (the character stands at the origin facing
 * +Z, Y up). Each joint keeps its rest rotation; a pose is applied on top of it:
 *
 *     local = Qp⁻¹ · R · Qp · rest      (Qp: the parent's world rotation at rest)
 *
 * so the same angles suit any rig, whatever its bones' local axes or rest pose.
 *
 * A character bound in a T- or A-pose is stood as the study stands its character, arms hanging
 * at its sides: when an upper arm's bone (from its joint to the forearm's) points more than
 * {@link HANG_FROM} from straight down, a model-space turn H brings it to hang
 * {@link HANG_OUT} outwards from the vertical, under every pose (local = Qp⁻¹ · R · H · Qp ·
 * rest). Found from the skeleton, not per file; an arms-down bind (the default character) is
 * left as it is.
 */

import { Euler, Quaternion, Vector3, type Object3D } from "three";
import type { VRM } from "@pixiv/three-vrm";

import BONES from "../../spec/bones.json";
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

/** spec/bones.json's name rules, compiled (the table add-breathing's bones.py reads too). */
const NAMES = {
  namespace: new RegExp(BONES.names.namespace),
  prefix: new RegExp(BONES.names.prefix, "i"),
  centre: new RegExp(BONES.names.centre),
  duplicate: new RegExp(BONES.names.duplicate),
  drop: new RegExp(BONES.names.drop, "g"),
  sides: BONES.sides.map((s) => new RegExp(s.pattern, s.ignore_case ? "i" : "")),
  numbered: new RegExp(BONES.spine_chain.numbered, "i"),
  blender: new RegExp(BONES.spine_chain.blender, "i"),
  fingers: new RegExp(BONES.fingers),
};
const CENTRAL = BONES.central as Record<string, string[]>;
const SIDED = BONES.sided as Record<string, string[]>;
/** The viewer's joints → the roles (spec/bones.json's) that fill them, first found wins. */
const VRM_ROLE = BONES.viewer as Record<Role, string[]>;

const VRM_FINGERS = ["Index", "Middle", "Ring", "Little"].flatMap((f) =>
  ["Proximal", "Intermediate", "Distal"].map((p) => f + p),
);

/** The bone's own name: without its namespace (`mixamorig:`, `Armature|`) and scheme
 * prefixes (`DEF-`, `J_Bip_`, `CC_Base_`, `Bip01 ` …). */
export function stripPrefix(name: string): string {
  let base = name.replace(NAMES.namespace, "").trim();
  for (let k = 0; k < BONES.names.prefix_passes; k++) base = base.replace(NAMES.prefix, "");
  return base;
}

/** Lower case, alphanumerics only, prefixes and VRoid's centre mark removed. */
export function normalise(name: string): string {
  return stripPrefix(name).replace(NAMES.centre, "").toLowerCase().replace(NAMES.drop, "");
}

/** The side (`left`, `right` or null) and normalised base of a bone name. */
export function sideAndBase(name: string): [string | null, string] {
  const raw = stripPrefix(name).replace(NAMES.duplicate, "").replace(NAMES.centre, "");
  for (const pattern of NAMES.sides) {
    const m = pattern.exec(raw);
    if (!m) continue;
    const [a, b] = [m[1], m[2]];
    const [token, rest] = ["left", "right", "l", "r"].includes(a.toLowerCase()) ? [a, b] : [b, a];
    return [
      token.toLowerCase().startsWith("l") ? "left" : "right",
      rest.toLowerCase().replace(NAMES.drop, ""),
    ];
  }
  return [null, raw.toLowerCase().replace(NAMES.drop, "")];
}

/** A joint offered to {@link resolveNames}: its name and how many ancestors it has. */
export interface Named {
  name: string;
  depth: number;
}

/**
 * The humanoid roles (spec/bones.json's `roles`) → index into `joints`, from the joints' names,
 * as add-breathing resolves them (respira.avatar.bones.by_name): a Blender metarig's spine chain
 * when there is no neck; each central role the first of its bases any joint has (a joint has
 * one role); numbered spines for a spine and chest still missing; each side's parts likewise.
 * Among joints with the same base the one nearest the root (then the first) wins.
 */
export function resolveNames(joints: readonly Named[]): Record<string, number> {
  const bones: Record<string, number> = {};
  const taken = () => new Set(Object.values(bones));
  const pick = (m: number[]) =>
    m.reduce((best, i) => (joints[i].depth < joints[best].depth ? i : best), m[0]);
  const byDepth = (a: number, b: number) => joints[a].depth - joints[b].depth || a - b;
  const all = joints.map((_, i) => i).filter((i) => joints[i].name);
  const norm = all.map((i) => normalise(joints[i].name));
  const normOf = new Map(all.map((i, k) => [i, norm[k]]));
  const chain = all.filter((i) => NAMES.numbered.test(stripPrefix(joints[i].name)));
  const hasNeck = norm.some((n) => n.startsWith("neck"));
  const blender = all.filter((i) => NAMES.blender.test(stripPrefix(joints[i].name))).sort(byDepth);
  const roles = BONES.spine_chain.blender_roles;
  if (!hasNeck && blender.length >= BONES.spine_chain.blender_length) {
    roles.forEach((r, k) => (bones[r] = blender[k]));
    if (blender.length > roles.length) bones.head = blender[blender.length - 1];
  }
  for (const [role, bases] of Object.entries(CENTRAL)) {
    if (role in bones) continue;
    for (const base of bases) {
      const used = taken();
      const m = all.filter((i) => normOf.get(i) === base && !used.has(i));
      if (m.length) {
        bones[role] = pick(m);
        break;
      }
    }
  }
  const used = taken();
  const numbered = chain.filter((i) => !used.has(i) && normOf.get(i) !== "spine").sort(byDepth);
  if (numbered.length) {
    if (!("spine" in bones)) bones.spine = numbered[0];
    if (!("chest" in bones) && (numbered.length > 1 || "spine" in bones))
      bones.chest = numbered[numbered.length - 1];
  }
  const sided = new Map<string, number[]>();
  for (const i of all) {
    const [side, base] = sideAndBase(joints[i].name);
    if (side) sided.set(`${side} ${base}`, [...(sided.get(`${side} ${base}`) ?? []), i]);
  }
  for (const [part, bases] of Object.entries(SIDED)) {
    for (const side of ["left", "right"]) {
      const m = bases.map((b) => sided.get(`${side} ${b}`)).find((x) => x !== undefined);
      if (m) bones[side + part] = pick(m);
    }
  }
  return bones;
}

/** Radians: an upper arm further than this from straight down is turned to hang. */
export const HANG_FROM = (25 * Math.PI) / 180;
/** Radians: how far outwards from the vertical a turned arm hangs. */
export const HANG_OUT = (6 * Math.PI) / 180;

class Joint {
  readonly rest: Quaternion;
  readonly parent: Quaternion;
  readonly parentInverse: Quaternion;
  /** A model-space turn applied before the pose (arms of a T- or A-pose bind: Rig.hang). */
  readonly hang = new Quaternion();
  constructor(readonly node: Object3D) {
    this.rest = node.quaternion.clone();
    this.parent = new Quaternion();
    node.parent?.getWorldQuaternion(this.parent);
    this.parentInverse = this.parent.clone().invert();
  }
}

const _e = new Euler();
const _q = new Quaternion();
const DOWN = new Vector3(0, -1, 0);

/** The joints of one character that idle motion can move. */
export class Rig {
  readonly joints: Partial<Record<Role, Joint>> = {};
  readonly fingersL: Joint[] = [];
  readonly fingersR: Joint[] = [];

  /**
   * Find the joints under `root` (call with the character at rest, world matrices updated):
   * through a VRM's humanoid map; else through `humanoid`, the roles the file itself names (VRM
   * humanoid role → object: what `respira avatar add-breathing` found from the names or the
   * skeleton's shape, `asset.extras.respira.humanoid`); else by bone names. A forearm the file's
   * map does not name is the upper arm's first child joint.
   */
  constructor(root: Object3D, vrm: VRM | null, humanoid?: ReadonlyMap<string, Object3D>) {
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
      this.hangArms();
      return;
    }
    // the file's own names (GLTFLoader keeps them in userData.name; `name` is sanitised)
    const joints: (Named & { node: Object3D })[] = [];
    root.traverse((o) => {
      if ((o as { isBone?: boolean }).isBone || o.type === "Object3D" || o.type === "Group") {
        const own = o.userData?.name;
        const name = typeof own === "string" && own ? own : o.name;
        let depth = 0;
        for (let p = o.parent; p; p = p.parent) depth++;
        if (name) joints.push({ name, depth, node: o });
      }
    });
    const found = resolveNames(joints);
    for (const role of ROLES) {
      const named = VRM_ROLE[role].map((r) => humanoid?.get(r)).find((o) => o !== undefined);
      const index = VRM_ROLE[role].map((r) => found[r]).find((i) => i !== undefined);
      const node = named ?? (index === undefined ? undefined : joints[index].node);
      if (node) this.joints[role] = new Joint(node);
    }
    for (const [upper, lower] of [
      ["upperArmL", "lowerArmL"],
      ["upperArmR", "lowerArmR"],
    ] as const) {
      const u = this.joints[upper];
      if (!u || !humanoid?.size || (this.joints[lower] && !humanoid.has(VRM_ROLE[upper][0]))) continue;
      const child = u.node.children.find((c) => (c as { isBone?: boolean }).isBone || c.children.length > 0);
      if (child) this.joints[lower] = new Joint(child);
    }
    const seen = new Set<string>();
    for (const { name, node } of joints) {
      // default character: index_01_l …; Mixamo: lefthandindex1 …
      const k = stripPrefix(name).toLowerCase();
      if (seen.has(k)) continue;
      seen.add(k);
      const m = NAMES.fingers.exec(k);
      if (!m || !FINGER.test(m[2])) continue;
      const side = m[1] ? (m[1] === "left" ? "l" : "r") : m[4];
      if (side === "l") this.fingersL.push(new Joint(node));
      else if (side === "r") this.fingersR.push(new Joint(node));
    }
    this.hangArms();
  }

  /** Degrees each upper arm is turned to hang at the character's side (0: bound arms down). */
  get hung(): { upperArmL: number; upperArmR: number } {
    const deg = (j?: Joint) => (j ? (2 * Math.acos(Math.min(1, Math.abs(j.hang.w))) * 180) / Math.PI : 0);
    return { upperArmL: deg(this.joints.upperArmL), upperArmR: deg(this.joints.upperArmR) };
  }

  private hangArms(): void {
    for (const [upper, lower] of [
      ["upperArmL", "lowerArmL"],
      ["upperArmR", "lowerArmR"],
    ] as const) {
      const u = this.joints[upper],
        l = this.joints[lower];
      if (!u || !l) continue;
      const dir = l.node.getWorldPosition(new Vector3()).sub(u.node.getWorldPosition(new Vector3()));
      if (dir.lengthSq() === 0) continue;
      dir.normalize();
      if (dir.angleTo(DOWN) <= HANG_FROM) continue;
      const side = Math.sign(dir.x) || (upper === "upperArmL" ? 1 : -1); // the arm's outer side
      const to = new Vector3(side * Math.sin(HANG_OUT), -Math.cos(HANG_OUT), 0);
      u.hang.setFromUnitVectors(dir, to);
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
  _q.setFromEuler(_e.set(x, y, z, "XYZ")).multiply(j.hang);
  // local = Qp⁻¹ · R · H · Qp · rest
  j.node.quaternion.copy(j.parentInverse).multiply(_q).multiply(j.parent).multiply(j.rest);
}
