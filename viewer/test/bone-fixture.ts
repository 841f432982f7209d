/**
 * The skeletons of fixtures/bone-skeletons.json (python/tests/avatar/bone_fixture.py writes
 * them) as three.js loads them: skin joints become Bones, mesh nodes Meshes, other nodes
 * Object3Ds, and every name goes through GLTFLoader's createUniqueName (PropertyBinding's
 * sanitizeNodeName — spaces to `_`, `[ ] . : /` dropped — and `_1`, `_2` … for repeats, in node
 * order; the file's own name in `userData.name`), so the rig sees what it sees in the browser.
 */

import { Bone, Group, Mesh, Object3D, PropertyBinding } from "three";

import fixture from "./fixtures/bone-skeletons.json";

export type Kind = "j" | "m" | "n";
export interface Skeleton {
  id: string;
  nodes: [string | null, number, Kind][];
  python: { roles: Record<string, number>; scheme: string };
  viewer: Record<string, number>;
  shared: Record<string, number>;
}

export const SKELETONS = (fixture as { skeletons: Skeleton[] }).skeletons;

/** The loaded scene of a skeleton, and each object's node index. */
export function load(s: Skeleton): { root: Group; index: Map<Object3D, number> } {
  const root = new Group();
  const used = new Map<string, number>();
  const unique = (name: string) => {
    const clean = PropertyBinding.sanitizeNodeName(name);
    const n = used.get(clean);
    used.set(clean, n === undefined ? 0 : n + 1);
    return n === undefined ? clean : `${clean}_${n + 1}`;
  };
  const objects = s.nodes.map(([name, , kind]) => {
    const o = kind === "j" ? new Bone() : kind === "m" ? new Mesh() : new Object3D();
    o.name = name ? unique(name) : "";
    if (name) o.userData.name = name; // GLTFLoader keeps the file's own name here
    return o;
  });
  const index = new Map<Object3D, number>();
  s.nodes.forEach(([, parent], i) => {
    (parent >= 0 ? objects[parent] : root).add(objects[i]);
    index.set(objects[i], i);
  });
  root.updateMatrixWorld(true);
  return { root, index };
}
