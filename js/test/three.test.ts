/**
 * respira/three on real three.js objects: a body mesh and a clothing mesh whose BufferGeometry
 * carries the breathing morph targets (found through morphTargetDictionary), a mesh with other
 * targets only, a skinned mesh, and models with no breathing targets at all.
 */

import * as THREE from "three";
import { describe, expect, it } from "vitest";

import { Breather, affect, loadPattern } from "../src/node.js";
import {
  MissingTargetsError,
  bindBreather,
  describeMorphTargets,
  findBreathingMeshes,
} from "../src/three.js";

/** A small box whose geometry has the named morph targets (each moves every vertex by +y). */
function meshWith(name: string, targets: string[], Kind: typeof THREE.Mesh = THREE.Mesh): THREE.Mesh {
  const geometry = new THREE.BoxGeometry(1, 1, 1);
  const base = geometry.getAttribute("position") as THREE.BufferAttribute;
  geometry.morphAttributes.position = targets.map((target, i) => {
    const moved = base.clone();
    for (let v = 0; v < moved.count; v++) moved.setY(v, moved.getY(v) + 0.01 * (i + 1));
    moved.name = target;
    return moved;
  });
  const mesh = new Kind(geometry, new THREE.MeshBasicMaterial());
  mesh.name = name;
  return mesh;
}

function messageOf(fn: () => unknown): string {
  try {
    fn();
  } catch (error) {
    return (error as Error).message;
  }
  return "(nothing thrown)";
}

function quiet(): Breather {
  return new Breather(
    loadPattern({ layers: [{ cycle: { kind: "linear" }, rate: 15, depth: [0.05, 0.25] }] }),
  );
}

describe("respira/three", () => {
  it("finds the targets by name on the body and the clothing, and drives both", () => {
    const scene = new THREE.Group();
    scene.name = "Avatar";
    const body = meshWith("Body", ["jawOpen", "breathChest", "smile", "breathBelly"]);
    const shirt = meshWith("Shirt", ["breathBelly", "breathChest"]);
    const hat = meshWith("Hat", []);
    const eyes = meshWith("Eyes", ["blink"]);
    body.add(shirt);
    scene.add(body, hat, eyes);
    expect(body.morphTargetDictionary).toEqual({ jawOpen: 0, breathChest: 1, smile: 2, breathBelly: 3 });

    const found = findBreathingMeshes(scene);
    expect(found.map((m) => [m.mesh.name, m.chest, m.belly])).toEqual([
      ["Body", 1, 3],
      ["Shirt", 1, 0],
    ]);

    const warnings: string[] = [];
    const binding = bindBreather(quiet(), scene, { warn: (m) => warnings.push(m) });
    expect(binding.ok).toBe(true);
    expect(binding.missing).toEqual([]);
    expect(warnings).toEqual([]);
    binding.update(1.0); // 15 bpm, [0.05, 0.25]: 0.15 at 1 s
    expect(body.morphTargetInfluences?.[1]).toBeCloseTo(0.15, 12);
    expect(body.morphTargetInfluences?.[3]).toBeCloseTo(0.15, 12);
    expect(body.morphTargetInfluences?.[0]).toBe(0);
    expect(body.morphTargetInfluences?.[2]).toBe(0);
    expect(shirt.morphTargetInfluences).toEqual([
      body.morphTargetInfluences?.[3],
      body.morphTargetInfluences?.[1],
    ]);
    expect(eyes.morphTargetInfluences).toEqual([0]);
    binding.update(1.0); // the peak, 0.25
    expect(shirt.morphTargetInfluences?.[1]).toBeCloseTo(0.25, 12);
  });

  it("applies the balance: chest and belly weights differ", () => {
    const body = meshWith("Body", ["breathChest", "breathBelly"]);
    const b = new Breather(affect("neutral"), { balance: 0.25 });
    const binding = bindBreather(b, body);
    binding.update(2.0);
    expect(body.morphTargetInfluences?.[0]).toBeCloseTo(0.25 * 0.5, 12);
    expect(body.morphTargetInfluences?.[1]).toBeCloseTo(0.25, 12);
    const w = b.weights();
    expect(body.morphTargetInfluences).toEqual([w.breathChest, w.breathBelly]);
  });

  it("drives skinned meshes and meshes whose morph targets were added later", () => {
    const skinned = meshWith(
      "Skin",
      ["breathChest", "breathBelly"],
      THREE.SkinnedMesh as unknown as typeof THREE.Mesh,
    );
    const late = new THREE.Mesh(new THREE.BoxGeometry(), new THREE.MeshBasicMaterial());
    late.name = "Late";
    const base = late.geometry.getAttribute("position") as THREE.BufferAttribute;
    const t = base.clone();
    t.name = "breathChest";
    late.geometry.morphAttributes.position = [t];
    const root = new THREE.Object3D();
    root.add(skinned, late);
    const warnings: string[] = [];
    const binding = bindBreather(quiet(), root, { warn: (m) => warnings.push(m) });
    expect(binding.meshes.map((m) => m.mesh.name)).toEqual(["Skin", "Late"]);
    expect(binding.missing).toEqual([]);
    binding.update(1.0);
    expect(late.morphTargetInfluences?.[0]).toBeCloseTo(0.15, 12);
    expect(warnings).toEqual([]);
  });

  it("tells when a model lacks one target", () => {
    const body = meshWith("Body", ["breathChest"]);
    const warnings: string[] = [];
    const binding = bindBreather(quiet(), body, { warn: (m) => warnings.push(m) });
    expect(binding.ok).toBe(true);
    expect(binding.missing).toEqual(["breathBelly"]);
    expect(warnings).toEqual([
      'respira/three: no mesh under "Body" has breathBelly; that share of the breath is not shown',
    ]);
  });

  it("refuses a model without breathing targets, saying what it has", () => {
    const scene = new THREE.Group();
    scene.name = "Robot";
    scene.add(meshWith("Head", ["blink", "smile"]), meshWith("Plain", []));
    const message =
      'respira/three: "Robot" has no breathing morph targets (breathChest, breathBelly) on any mesh; ' +
      'morph targets found: "Head" [blink, smile]; "Plain" [none]';
    expect(() => bindBreather(quiet(), scene)).toThrow(MissingTargetsError);
    expect(messageOf(() => bindBreather(quiet(), scene))).toBe(message);
    expect(describeMorphTargets(new THREE.Mesh())).toBe("no object under it has morph targets");
    expect(messageOf(() => bindBreather(quiet(), new THREE.Mesh(new THREE.BoxGeometry())))).toBe(
      'respira/three: "Mesh" has no breathing morph targets (breathChest, breathBelly) on any mesh; ' +
        "no object under it has morph targets",
    );
  });

  it("may only warn, or stay silent, and then binds nothing", () => {
    const scene = new THREE.Group();
    scene.add(meshWith("Head", ["blink"]));
    const warnings: string[] = [];
    const binding = bindBreather(quiet(), scene, { onMissing: "warn", warn: (m) => warnings.push(m) });
    expect(binding.ok).toBe(false);
    expect(binding.meshes).toEqual([]);
    expect(binding.missing).toEqual(["breathChest", "breathBelly"]);
    expect(warnings).toHaveLength(1);
    expect(warnings[0]).toMatch(/^respira\/three: "Group" has no breathing morph targets/);
    binding.update(1 / 60); // harmless
    const silent = bindBreather(quiet(), scene, { onMissing: "ignore", warn: (m) => warnings.push(m) });
    expect(silent.ok).toBe(false);
    expect(warnings).toHaveLength(1);
    expect(() => bindBreather(quiet(), scene, { onMissing: "loud" as never })).toThrow(
      'onMissing: "loud" is not one of throw, warn, ignore',
    );
  });
});
