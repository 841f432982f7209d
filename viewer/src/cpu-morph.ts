/**
 * Morph targets evaluated on the CPU, for the render mode.
 *
 * three.js blends morph targets in the vertex shader: for every vertex it loops over all of the
 * mesh's targets (54 on the default avatar: 52 face units and the two breathing targets),
 * fetching a position and a normal delta from a texture for each target whose weight is not 0.
 * On a GPU that is nothing; in a software rasteriser (llvmpipe, SwiftShader: the offline
 * renderer's only choice on a machine without a GPU) it is most of the frame, because every
 * shader invocation pays for the loop. Here the blend is done once per frame in JavaScript
 * instead, over the targets' non-zero deltas only (a breathing target moves the torso's
 * vertices, a face unit some of the head's), and the result is uploaded as the mesh's ordinary
 * position and normal attributes: the shader has no morphing left, and skinning, lighting and
 * everything else stay as they were.
 *
 * It is the same arithmetic as three.js's (base + Σ weightₖ·deltaₖ for positions and normals,
 * the normal normalised later in the shader), in float32 — the pictures agree with GPU morphing
 * to rounding. The meshes keep `morphTargetInfluences` and `morphTargetDictionary`, so whatever
 * writes the weights (respira/three's binding, the face driver) works unchanged; only their
 * `geometry.morphAttributes` are taken away (a geometry shared by several morphing meshes is
 * copied first, since each mesh now needs its own blended attributes).
 */

import {
  BufferAttribute, DynamicDrawUsage, type BufferGeometry, type InterleavedBufferAttribute, type Mesh, type Object3D,
} from "three";

type Attr = BufferAttribute | InterleavedBufferAttribute;

/** One target's non-zero deltas: vertex indices and, per index, 3 position and 3 normal values. */
interface Target {
  index: Uint32Array;
  position: Float32Array;
  normal: Float32Array | null;
}

function read(attr: Attr): Float32Array {
  const n = attr.count;
  const out = new Float32Array(n * 3);
  for (let i = 0; i < n; i++) {
    out[3 * i] = attr.getX(i);
    out[3 * i + 1] = attr.getY(i);
    out[3 * i + 2] = attr.getZ(i);
  }
  return out;
}

function sparse(position: Float32Array, normal: Float32Array | null): Target {
  const n = position.length / 3;
  const keep: number[] = [];
  for (let i = 0; i < n; i++) {
    let any = position[3 * i] !== 0 || position[3 * i + 1] !== 0 || position[3 * i + 2] !== 0;
    if (!any && normal) any = normal[3 * i] !== 0 || normal[3 * i + 1] !== 0 || normal[3 * i + 2] !== 0;
    if (any) keep.push(i);
  }
  const index = Uint32Array.from(keep);
  const p = new Float32Array(index.length * 3);
  const q = normal ? new Float32Array(index.length * 3) : null;
  index.forEach((v, j) => {
    for (let c = 0; c < 3; c++) {
      p[3 * j + c] = position[3 * v + c];
      if (q && normal) q[3 * j + c] = normal[3 * v + c];
    }
  });
  return { index, position: p, normal: q };
}

/** The blended geometry of one mesh whose morph targets were taken over from the shader. */
export class CpuMorph {
  private readonly basePosition: Float32Array;
  private readonly baseNormal: Float32Array | null;
  private readonly targets: Target[];
  private readonly position: BufferAttribute;
  private readonly normal: BufferAttribute | null;
  private last: Float64Array;

  private constructor(readonly mesh: Mesh) {
    const geometry = mesh.geometry as BufferGeometry;
    const morph = geometry.morphAttributes;
    const relative = geometry.morphTargetsRelative;
    this.basePosition = read(geometry.getAttribute("position") as Attr);
    const normalAttr = geometry.getAttribute("normal") as Attr | undefined;
    this.baseNormal = normalAttr ? read(normalAttr) : null;
    const positions = (morph.position ?? []) as Attr[];
    const normals = (morph.normal ?? []) as Attr[];
    this.targets = positions.map((p, k) => {
      const dp = read(p);
      const dn = this.baseNormal && normals[k] ? read(normals[k]) : null;
      if (!relative) { // absolute targets: their deltas from the base
        for (let i = 0; i < dp.length; i++) dp[i] -= this.basePosition[i];
        if (dn && this.baseNormal) for (let i = 0; i < dn.length; i++) dn[i] -= this.baseNormal[i];
      }
      return sparse(dp, dn);
    });
    this.position = new BufferAttribute(this.basePosition.slice(), 3).setUsage(DynamicDrawUsage);
    this.normal = this.baseNormal ? new BufferAttribute(this.baseNormal.slice(), 3).setUsage(DynamicDrawUsage) : null;
    // the bounds with the targets (three.js includes them), kept: nothing is culled by a blend
    if (!geometry.boundingBox) geometry.computeBoundingBox();
    if (!geometry.boundingSphere) geometry.computeBoundingSphere();
    geometry.setAttribute("position", this.position);
    if (this.normal) geometry.setAttribute("normal", this.normal);
    geometry.morphAttributes = {};
    const materials = Array.isArray(mesh.material) ? mesh.material : [mesh.material];
    for (const m of materials) m.needsUpdate = true; // recompiled without morphing
    this.last = new Float64Array(this.targets.length).fill(Number.NaN);
  }

  /**
   * Take over the morph targets of every mesh under `root` (once: a second call finds none
   * left). Returns the blends to {@link CpuMorph.update} after the weights are written.
   */
  static bake(root: Object3D): CpuMorph[] {
    const meshes: Mesh[] = [];
    root.traverse((o) => {
      const m = o as Mesh;
      if (m.isMesh && m.geometry?.morphAttributes?.position?.length && m.morphTargetInfluences) meshes.push(m);
    });
    const seen = new Set<BufferGeometry>();
    for (const m of meshes) {
      if (seen.has(m.geometry)) m.geometry = m.geometry.clone();
      seen.add(m.geometry);
    }
    return meshes.map((m) => new CpuMorph(m));
  }

  /** Blend the current weights into the attributes; false when they have not changed. */
  update(): boolean {
    const w = this.mesh.morphTargetInfluences ?? [];
    let changed = false;
    for (let k = 0; k < this.targets.length; k++) {
      if ((w[k] ?? 0) !== this.last[k]) { changed = true; break; }
    }
    if (!changed) return false;
    const pos = this.position.array as Float32Array;
    const nrm = this.normal ? (this.normal.array as Float32Array) : null;
    pos.set(this.basePosition);
    if (nrm && this.baseNormal) nrm.set(this.baseNormal);
    for (let k = 0; k < this.targets.length; k++) {
      const weight = w[k] ?? 0;
      this.last[k] = weight;
      if (weight === 0) continue;
      const { index, position, normal } = this.targets[k];
      for (let j = 0; j < index.length; j++) {
        const o = 3 * index[j], d = 3 * j;
        pos[o] += weight * position[d];
        pos[o + 1] += weight * position[d + 1];
        pos[o + 2] += weight * position[d + 2];
        if (nrm && normal) {
          nrm[o] += weight * normal[d];
          nrm[o + 1] += weight * normal[d + 1];
          nrm[o + 2] += weight * normal[d + 2];
        }
      }
    }
    this.position.needsUpdate = true;
    if (this.normal) this.normal.needsUpdate = true;
    return true;
  }
}
