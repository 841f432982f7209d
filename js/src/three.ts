/**
 * `respira/three`: drive three.js morph targets with a breather.
 *
 * The breathing targets (`breathChest`, `breathBelly`) are found by name through each object's
 * `morphTargetDictionary`, on every mesh under a root that carries them (the body, and the
 * clothing that follows it), so one breather moves them all together:
 *
 * ```ts
 * import { Breather, affect } from "respira";
 * import { bindBreather } from "respira/three";
 * const binding = bindBreather(new Breather(affect("relaxation")), gltf.scene);
 * renderer.setAnimationLoop(() => { binding.update(clock.getDelta()); renderer.render(scene, camera); });
 * ```
 *
 * A model with neither target is refused with a {@link MissingTargetsError} that lists the morph
 * targets it does have (or, with `onMissing: "warn"`, a warning and a binding whose `ok` is
 * false). Only types are imported from three, so any copy of three (≥ 0.150) works.
 *
 * @module
 */

import type { Object3D } from "three";

import { TARGETS, type Breather, type Weights } from "./breather.js";
import { RespiraError } from "./errors.js";

/** An object with morph targets: a `Mesh`, `SkinnedMesh`, `Points` or `Line`. */
export interface MorphObject extends Object3D {
  morphTargetDictionary?: { [name: string]: number };
  morphTargetInfluences?: number[];
  updateMorphTargets?: () => void;
  geometry?: { morphAttributes?: { [name: string]: unknown[] } };
}

/** One object driven by a binding, with the indices of its targets (−1: absent). */
export interface BreathingMesh {
  readonly mesh: MorphObject;
  /** Index of `breathChest` in `mesh.morphTargetInfluences`, or −1. */
  readonly chest: number;
  /** Index of `breathBelly` in `mesh.morphTargetInfluences`, or −1. */
  readonly belly: number;
}

/** A model (or object) without the breathing morph targets. */
export class MissingTargetsError extends RespiraError {}

/** What to do when a model has neither breathing target. */
export type OnMissing = "throw" | "warn" | "ignore";

/** Options of {@link bindBreather}. */
export interface BindOptions {
  /** `throw` (default): a {@link MissingTargetsError}; `warn`: tell `warn` and bind nothing; `ignore`. */
  onMissing?: OnMissing;
  /** Where warnings go (default `console.warn`); also told of a target no mesh has. */
  warn?: (message: string) => void;
}

function label(object: Object3D): string {
  return JSON.stringify(object.name || object.type || "object");
}

function morphObjects(root: Object3D): MorphObject[] {
  const found: MorphObject[] = [];
  root.traverse((object) => {
    const mesh = object as MorphObject;
    if (mesh.morphTargetDictionary === undefined && mesh.updateMorphTargets !== undefined) {
      const attrs = mesh.geometry?.morphAttributes;
      if (attrs && Object.keys(attrs).some((k) => (attrs[k]?.length ?? 0) > 0)) mesh.updateMorphTargets();
    }
    if (mesh.morphTargetDictionary !== undefined) found.push(mesh);
  });
  return found;
}

/** Every object under `root` (itself included) that has `breathChest` or `breathBelly`. */
export function findBreathingMeshes(root: Object3D): BreathingMesh[] {
  const out: BreathingMesh[] = [];
  for (const mesh of morphObjects(root)) {
    const dict = mesh.morphTargetDictionary ?? {};
    const chest = Object.prototype.hasOwnProperty.call(dict, TARGETS[0]) ? dict[TARGETS[0]] : -1;
    const belly = Object.prototype.hasOwnProperty.call(dict, TARGETS[1]) ? dict[TARGETS[1]] : -1;
    if (chest >= 0 || belly >= 0) {
      if (mesh.morphTargetInfluences === undefined) mesh.updateMorphTargets?.();
      out.push(Object.freeze({ mesh, chest, belly }));
    }
  }
  return out;
}

/** A one-line account of the morph targets under `root`, for messages. */
export function describeMorphTargets(root: Object3D): string {
  const objects = morphObjects(root);
  if (objects.length === 0) return "no object under it has morph targets";
  const parts = objects.map((m) => {
    const names = Object.keys(m.morphTargetDictionary ?? {});
    const shown = names.length > 8 ? [...names.slice(0, 8), `… ${names.length - 8} more`] : names;
    return `${label(m)} [${shown.join(", ") || "none"}]`;
  });
  return "morph targets found: " + parts.join("; ");
}

/**
 * A breather driving the breathing targets of every mesh under a root. {@link BreathBinding.apply}
 * writes the breather's weights at its current time; {@link BreathBinding.update} advances the
 * breather and applies. Neither allocates.
 */
export class BreathBinding {
  /** The breather that drives the meshes. */
  readonly breather: Breather;
  /** The meshes driven (body and clothing), in scene-graph order. */
  readonly meshes: readonly BreathingMesh[];
  /** Targets that no mesh has (`[]`, or the one the model lacks, or both when `ok` is false). */
  readonly missing: readonly string[];
  private readonly out: Weights = { breathChest: 0, breathBelly: 0 };

  constructor(breather: Breather, meshes: readonly BreathingMesh[]) {
    this.breather = breather;
    this.meshes = Object.freeze([...meshes]);
    this.missing = Object.freeze(
      TARGETS.filter((_, i) => !meshes.some((m) => (i === 0 ? m.chest : m.belly) >= 0)),
    );
  }

  /** True when at least one mesh is driven. */
  get ok(): boolean {
    return this.meshes.length > 0;
  }

  /** Write the breather's current weights into every mesh's `morphTargetInfluences`. */
  apply(): void {
    const w = this.breather.weights(this.out);
    const meshes = this.meshes;
    for (let i = 0; i < meshes.length; i++) {
      const m = meshes[i];
      const influences = m.mesh.morphTargetInfluences;
      if (influences === undefined) continue;
      if (m.chest >= 0) influences[m.chest] = w.breathChest;
      if (m.belly >= 0) influences[m.belly] = w.breathBelly;
    }
  }

  /** `breather.update(dt)`, then {@link BreathBinding.apply}. */
  update(dt: number): void {
    this.breather.update(dt);
    this.apply();
  }
}

/**
 * Bind `breather` to every mesh under `root` that has the breathing morph targets, and apply its
 * current weights. Throws {@link MissingTargetsError} when none has either target (see
 * {@link BindOptions.onMissing}).
 */
export function bindBreather(breather: Breather, root: Object3D, options: BindOptions = {}): BreathBinding {
  const onMissing = options.onMissing ?? "throw";
  if (onMissing !== "throw" && onMissing !== "warn" && onMissing !== "ignore") {
    throw new RespiraError(`onMissing: ${JSON.stringify(onMissing)} is not one of throw, warn, ignore`);
  }
  const warn = options.warn ?? ((message: string) => console.warn(message));
  const meshes = findBreathingMeshes(root);
  const binding = new BreathBinding(breather, meshes);
  if (!binding.ok) {
    const message =
      `respira/three: ${label(root)} has no breathing morph targets ` +
      `(${TARGETS.join(", ")}) on any mesh; ${describeMorphTargets(root)}`;
    if (onMissing === "throw") throw new MissingTargetsError(message);
    if (onMissing === "warn") warn(message);
  } else if (binding.missing.length && onMissing !== "ignore") {
    warn(
      `respira/three: no mesh under ${label(root)} has ${binding.missing.join(", ")}; ` +
        "that share of the breath is not shown",
    );
  }
  binding.apply();
  return binding;
}
