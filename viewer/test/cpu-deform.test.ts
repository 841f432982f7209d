/**
 * cpu-deform.ts against three.js's own CPU deformation: `SkinnedMesh.getVertexPosition` (morph
 * targets, then skinning) for positions, and the same blend written out with Matrix4 for normals.
 */

import {
  Bone,
  BufferGeometry,
  Float32BufferAttribute,
  Group,
  Matrix3,
  Matrix4,
  Mesh,
  MeshStandardMaterial,
  Skeleton,
  SkinnedMesh,
  Uint16BufferAttribute,
  Vector3,
} from "three";
import { noise } from "respira";
import { describe, expect, it } from "vitest";

import { CpuDeform } from "../src/cpu-deform.js";

/** Seeded uniform values in [0, 1), from the runtime's own hash noise: the same meshes every run. */
function random(seed: number): () => number {
  let serial = 0;
  return () => (noise(seed, serial++, 0, 0) + 1) / 2;
}

const N = 240,
  TARGETS = 5,
  BONES = 4;

function geometry(rand: () => number, relative: boolean): BufferGeometry {
  const g = new BufferGeometry();
  const pos = Array.from({ length: 3 * N }, () => rand() * 2 - 1);
  const nrm: number[] = [];
  for (let i = 0; i < N; i++) {
    const v = new Vector3(rand() - 0.5, rand() - 0.5, rand() - 0.5).normalize();
    nrm.push(v.x, v.y, v.z);
  }
  g.setAttribute("position", new Float32BufferAttribute(pos, 3));
  g.setAttribute("normal", new Float32BufferAttribute(nrm, 3));
  const index: number[] = [];
  for (let i = 0; i + 2 < N; i += 3) index.push(i, i + 1, i + 2);
  g.setIndex(index);
  g.morphTargetsRelative = relative;
  g.morphAttributes.position = [];
  g.morphAttributes.normal = [];
  for (let k = 0; k < TARGETS; k++) {
    // sparse: each target moves about a third of the vertices
    const dp = pos.map(() => (rand() < 0.33 ? (rand() - 0.5) * 0.2 : 0));
    const dn = nrm.map(() => (rand() < 0.2 ? (rand() - 0.5) * 0.3 : 0));
    g.morphAttributes.position.push(
      new Float32BufferAttribute(relative ? dp : dp.map((d, i) => pos[i] + d), 3),
    );
    g.morphAttributes.normal.push(
      new Float32BufferAttribute(relative ? dn : dn.map((d, i) => nrm[i] + d), 3),
    );
  }
  return g;
}

function skinned(seed: number, relative = true): { root: Group; mesh: SkinnedMesh; bones: Bone[] } {
  const rand = random(seed);
  const g = geometry(rand, relative);
  const si: number[] = [],
    sw: number[] = [];
  for (let i = 0; i < N; i++) {
    const w = [rand(), rand(), rand() * 0.5, rand() < 0.5 ? 0 : rand()];
    const sum = w.reduce((a, b) => a + b, 0);
    for (let k = 0; k < 4; k++) {
      si.push(Math.floor(rand() * BONES));
      sw.push(w[k] / sum);
    }
  }
  g.setAttribute("skinIndex", new Uint16BufferAttribute(si, 4));
  g.setAttribute("skinWeight", new Float32BufferAttribute(sw, 4));
  const bones = Array.from({ length: BONES }, (_, b) => {
    const bone = new Bone();
    bone.position.set(0, b === 0 ? 0.1 : 0.4, 0.05 * b);
    return bone;
  });
  for (let b = 1; b < BONES; b++) bones[b - 1].add(bones[b]);
  const mesh = new SkinnedMesh(g, new MeshStandardMaterial());
  mesh.morphTargetInfluences = new Array(TARGETS).fill(0);
  const root = new Group();
  root.position.set(0.3, -0.2, 0.1);
  root.add(bones[0], mesh);
  mesh.position.set(0.05, 0.1, -0.02);
  root.updateMatrixWorld(true);
  mesh.bind(new Skeleton(bones));
  return { root, mesh, bones };
}

function pose(mesh: Mesh, bones: Bone[], rand: () => number): void {
  const w = mesh.morphTargetInfluences as number[];
  for (let k = 0; k < w.length; k++) w[k] = rand() < 0.3 ? 0 : rand();
  for (const b of bones) b.rotation.set((rand() - 0.5) * 0.8, (rand() - 0.5) * 0.8, (rand() - 0.5) * 0.8);
}

/** three.js's normal: the morphed normal through Σ wᵢ·(bindMatrixInverse·boneᵢ·boneInverseᵢ·bindMatrix). */
function referenceNormal(mesh: SkinnedMesh, i: number): Vector3 {
  const g = mesh.geometry;
  const n = new Vector3().fromBufferAttribute(g.getAttribute("normal"), i);
  const base = n.clone();
  (g.morphAttributes.normal ?? []).forEach((attr, k) => {
    const d = new Vector3().fromBufferAttribute(attr, i);
    if (!g.morphTargetsRelative) d.sub(base);
    n.addScaledVector(d, mesh.morphTargetInfluences?.[k] ?? 0);
  });
  const sum = new Matrix4().set(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
  for (let k = 0; k < 4; k++) {
    const w = g.getAttribute("skinWeight").getComponent(i, k);
    const b = g.getAttribute("skinIndex").getComponent(i, k);
    const m = new Matrix4().multiplyMatrices(
      mesh.skeleton.bones[b].matrixWorld,
      mesh.skeleton.boneInverses[b],
    );
    m.premultiply(mesh.bindMatrixInverse).multiply(mesh.bindMatrix);
    for (let e = 0; e < 16; e++) sum.elements[e] += w * m.elements[e];
  }
  return n.applyMatrix3(new Matrix3().setFromMatrix4(sum));
}

function expectDeformed(d: CpuDeform, mesh: SkinnedMesh): void {
  const pos = d.proxy.geometry.getAttribute("position");
  const nrm = d.proxy.geometry.getAttribute("normal");
  const want = new Vector3(),
    got = new Vector3();
  let worst = 0,
    worstNormal = 0;
  for (let i = 0; i < N; i++) {
    mesh.getVertexPosition(i, want);
    worst = Math.max(worst, got.fromBufferAttribute(pos, i).distanceTo(want));
    worstNormal = Math.max(worstNormal, got.fromBufferAttribute(nrm, i).distanceTo(referenceNormal(mesh, i)));
  }
  expect(worst).toBeLessThan(1e-5);
  expect(worstNormal).toBeLessThan(1e-5);
}

describe("CpuDeform", () => {
  it("gives three.js's skinned and morphed positions and normals, pose after pose", () => {
    const { root, mesh, bones } = skinned(1);
    const [d] = CpuDeform.bake(root);
    expect(d.source).toBe(mesh);
    const rand = random(7);
    for (let frame = 0; frame < 5; frame++) {
      pose(mesh, bones, rand);
      root.updateMatrixWorld(true);
      d.update();
      expectDeformed(d, mesh);
    }
  });

  it("handles absolute morph targets the same way", () => {
    const { root, mesh, bones } = skinned(2, false);
    const [d] = CpuDeform.bake(root);
    pose(mesh, bones, random(3));
    root.updateMatrixWorld(true);
    d.update();
    expectDeformed(d, mesh);
  });

  it("blends a mesh without a skeleton, in the mesh's own place", () => {
    const g = geometry(random(4), true);
    const mesh = new Mesh(g, new MeshStandardMaterial());
    mesh.morphTargetInfluences = [0.5, 0, 1, 0.25, 0];
    mesh.position.set(1, 2, 3);
    const root = new Group().add(mesh);
    const [d] = CpuDeform.bake(root);
    root.updateMatrixWorld(true);
    d.update();
    const got = new Vector3(),
      want = new Vector3();
    for (let i = 0; i < N; i++) {
      mesh.getVertexPosition(i, want);
      expect(
        got.fromBufferAttribute(d.proxy.geometry.getAttribute("position"), i).distanceTo(want),
      ).toBeLessThan(1e-6);
    }
    root.updateMatrixWorld(); // as the renderer does before drawing
    expect(d.proxy.matrixWorld.equals(mesh.matrixWorld)).toBe(true);
  });

  it("hides the originals (not what hangs below them), keeps visibility, layers, index and materials, bakes once", () => {
    const { root, mesh } = skinned(5);
    mesh.layers.set(3);
    const attached = new Mesh(new BufferGeometry(), new MeshStandardMaterial()); // e.g. a glTF child node
    mesh.add(attached);
    const hidden = new Mesh(geometry(random(6), true), new MeshStandardMaterial());
    hidden.morphTargetInfluences = new Array(TARGETS).fill(0);
    hidden.visible = false;
    const still = new Mesh(new BufferGeometry(), new MeshStandardMaterial()); // neither skinned nor morphing
    root.add(hidden, still);
    const deforms = CpuDeform.bake(root);
    expect(deforms.map((d) => d.source)).toEqual([mesh, hidden]);
    expect(mesh.layers.mask).toBe(0); // drawn by no camera
    expect(mesh.visible && attached.visible && attached.layers.mask === 1).toBe(true); // its child still shows
    expect(deforms[0].proxy.visible).toBe(true);
    expect(deforms[1].proxy.visible).toBe(false);
    expect(hidden.visible).toBe(false);
    expect(deforms[0].proxy.layers.mask).toBe(1 << 3); // the layer the original was on
    expect(deforms[0].proxy.geometry.getIndex()).toBe(mesh.geometry.getIndex());
    expect(deforms[0].proxy.material).toBe(mesh.material);
    expect(deforms[0].proxy.parent).toBe(mesh.parent);
    expect(mesh.geometry.morphAttributes.position?.length).toBe(TARGETS); // the original is untouched
    expect(still.visible).toBe(true);
    expect(CpuDeform.bake(root)).toEqual([]);
  });

  it("deforms a mesh that is the root itself, under it, without moving it twice", () => {
    const g = geometry(random(8), true);
    const mesh = new Mesh(g, new MeshStandardMaterial());
    mesh.morphTargetInfluences = [1, 0, 0, 0.5, 0];
    mesh.position.set(0.5, 0, 0);
    const [d] = CpuDeform.bake(mesh);
    expect(d.proxy.parent).toBe(mesh);
    mesh.updateMatrixWorld(true);
    d.update();
    mesh.updateMatrixWorld(true);
    expect(d.proxy.matrixWorld.equals(mesh.matrixWorld)).toBe(true);
  });
});
