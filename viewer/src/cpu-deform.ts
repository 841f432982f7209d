/**
 * Morph targets and skinning evaluated on the CPU, for the render mode.
 *
 * three.js deforms meshes in the vertex shader: for every vertex it loops over all of the
 * mesh's morph targets (54 on the default avatar: 52 face units and the two breathing targets),
 * fetching a position and a normal delta for each target, then blends four bone matrices. On a
 * GPU that is nothing. In a CPU rasteriser — llvmpipe or SwiftShader, the offline renderer's
 * only choice on a machine without a GPU — it was most of the frame: the morph loop alone cost
 * more than the lighting, and llvmpipe shades vertices on a single thread. So the render mode
 * does the same arithmetic here, once per frame, in JavaScript (in the page's process, beside
 * the rasteriser's), over the targets' non-zero deltas only (a breathing target moves the
 * torso, a face unit part of the head), and draws each deformed mesh as a plain mesh whose
 * positions and normals are the result: its vertex shader has nothing left to do.
 *
 * The arithmetic is three.js's: position = base + Σₖ wₖ·Δposₖ (likewise the normal; tangents are
 * not morphed, as in three.js, only skinned), then skinning with the bone matrices of `Skeleton.update` as
 * `bindMatrixInverse · Σᵢ weightᵢ·boneMatrixᵢ · bindMatrix`, in float32 — the pictures agree with
 * three.js's own deformation to rounding. The original meshes are left as they are and hidden
 * (taken off every layer, so that whatever hangs below them still shows);
 * whatever drives them (respira/three's binding and the face driver writing
 * `morphTargetInfluences`, the rig turning bones) works unchanged: each frame {@link
 * CpuDeform.update} reads their weights and bones. Morphed vertex colours are not supported
 * (the mesh is drawn with its base colours).
 */

import {
  BufferAttribute,
  BufferGeometry,
  DynamicDrawUsage,
  Matrix4,
  Mesh,
  type InterleavedBufferAttribute,
  type Object3D,
  type SkinnedMesh,
} from "three";

type Attr = BufferAttribute | InterleavedBufferAttribute;

/** One morph target's non-zero deltas: vertex indices and, per index, 3 values per attribute. */
interface Target {
  index: Uint32Array;
  position: Float32Array;
  normal: Float32Array | null;
}

function read(attr: Attr, size = 3): Float32Array {
  const n = attr.count;
  const out = new Float32Array(n * size);
  for (let i = 0; i < n; i++) {
    out[size * i] = attr.getX(i);
    if (size > 1) out[size * i + 1] = attr.getY(i);
    if (size > 2) out[size * i + 2] = attr.getZ(i);
    if (size > 3) out[size * i + 3] = attr.getW(i);
  }
  return out;
}

function sparse(position: Float32Array, normal: Float32Array | null): Target {
  const keep: number[] = [];
  for (let i = 0; i < position.length / 3; i++) {
    const o = 3 * i;
    if (
      position[o] !== 0 ||
      position[o + 1] !== 0 ||
      position[o + 2] !== 0 ||
      (normal && (normal[o] !== 0 || normal[o + 1] !== 0 || normal[o + 2] !== 0))
    )
      keep.push(i);
  }
  const index = Uint32Array.from(keep);
  const p = new Float32Array(index.length * 3);
  const q = normal ? new Float32Array(index.length * 3) : null;
  for (let j = 0; j < index.length; j++) {
    for (let c = 0; c < 3; c++) {
      p[3 * j + c] = position[3 * index[j] + c];
      if (q && normal) q[3 * j + c] = normal[3 * index[j] + c];
    }
  }
  return { index, position: p, normal: q };
}

const _bone = new Matrix4();

/** One deformed mesh: the hidden original and the plain mesh drawn in its place. */
export class CpuDeform {
  /** The plain mesh drawn instead of {@link CpuDeform.source}. */
  readonly proxy: Mesh;
  private readonly basePosition: Float32Array;
  private readonly baseNormal: Float32Array | null;
  private readonly baseTangent: Float32Array | null;
  private readonly targets: Target[];
  /** Morphed (not yet skinned) positions and normals. */
  private readonly morphed: { position: Float32Array; normal: Float32Array | null };
  private readonly position: BufferAttribute;
  private readonly normal: BufferAttribute | null;
  private readonly tangent: BufferAttribute | null;
  private readonly skinIndex: Float32Array | null;
  private readonly skinWeight: Float32Array | null;
  /** Per bone, bindMatrixInverse · boneMatrix · bindMatrix (column-major 4×4). */
  private readonly skin: Float32Array | null;
  private lastWeights: Float64Array;

  private constructor(readonly source: Mesh) {
    const g = source.geometry as BufferGeometry;
    const relative = g.morphTargetsRelative;
    this.basePosition = read(g.getAttribute("position") as Attr);
    const n = g.getAttribute("normal") as Attr | undefined;
    this.baseNormal = n ? read(n) : null;
    const t = g.getAttribute("tangent") as Attr | undefined;
    this.baseTangent = t && t.itemSize === 4 ? read(t, 4) : null;
    const positions = (g.morphAttributes.position ?? []) as Attr[];
    const normals = (g.morphAttributes.normal ?? []) as Attr[];
    this.targets = source.morphTargetInfluences
      ? positions.map((p, k) => {
          const dp = read(p);
          const dn = this.baseNormal && normals[k] ? read(normals[k]) : null;
          if (!relative) {
            // absolute targets: their deltas from the base
            for (let i = 0; i < dp.length; i++) dp[i] -= this.basePosition[i];
            if (dn && this.baseNormal) for (let i = 0; i < dn.length; i++) dn[i] -= this.baseNormal[i];
          }
          return sparse(dp, dn);
        })
      : [];
    this.morphed = {
      position: this.basePosition.slice(),
      normal: this.baseNormal ? this.baseNormal.slice() : null,
    };
    const skinned =
      (source as SkinnedMesh).isSkinnedMesh && (source as SkinnedMesh).skeleton
        ? (source as SkinnedMesh)
        : null;
    this.skinIndex = skinned ? read(g.getAttribute("skinIndex") as Attr, 4) : null;
    this.skinWeight = skinned ? read(g.getAttribute("skinWeight") as Attr, 4) : null;
    this.skin = skinned ? new Float32Array(skinned.skeleton.bones.length * 16) : null;

    // the drawn mesh: the same index, groups, uvs and colours; deformed positions, normals, tangents
    const geometry = new BufferGeometry();
    geometry.setIndex(g.getIndex());
    for (const [name, attr] of Object.entries(g.attributes)) {
      if (!["position", "normal", "tangent", "skinIndex", "skinWeight"].includes(name))
        geometry.setAttribute(name, attr);
    }
    for (const group of g.groups) geometry.addGroup(group.start, group.count, group.materialIndex);
    geometry.setDrawRange(g.drawRange.start, g.drawRange.count);
    this.position = new BufferAttribute(this.basePosition.slice(), 3).setUsage(DynamicDrawUsage);
    geometry.setAttribute("position", this.position);
    this.normal = this.baseNormal
      ? new BufferAttribute(this.baseNormal.slice(), 3).setUsage(DynamicDrawUsage)
      : null;
    if (this.normal) geometry.setAttribute("normal", this.normal);
    this.tangent = this.baseTangent
      ? new BufferAttribute(this.baseTangent.slice(), 4).setUsage(DynamicDrawUsage)
      : null;
    if (this.tangent) geometry.setAttribute("tangent", this.tangent);
    this.proxy = new Mesh(geometry, source.material);
    this.proxy.name = `${source.name || "mesh"} (deformed on the CPU)`;
    this.proxy.frustumCulled = false; // its bounds move with the bones
    this.proxy.renderOrder = source.renderOrder;
    this.proxy.castShadow = source.castShadow;
    this.proxy.receiveShadow = source.receiveShadow;
    this.proxy.matrixAutoUpdate = false;
    this.proxy.visible = source.visible;
    this.proxy.layers.mask = source.layers.mask; // before the original leaves its layers
    this.lastWeights = new Float64Array(this.targets.length).fill(Number.NaN);
  }

  /**
   * Take over every skinned or morphing mesh under `root`: each is hidden and a plain mesh
   * added beside it (visible if the original was, on the same layers). Returns the
   * deformations to {@link CpuDeform.update} each frame, after the weights and bones are set.
   * A second call on the same root finds nothing left to do.
   */
  static bake(root: Object3D): CpuDeform[] {
    const meshes: Mesh[] = [];
    root.traverse((o) => {
      const m = o as Mesh;
      if (!m.isMesh || m.userData.respiraCpuDeform) return;
      const morphs = !!(m.geometry?.morphAttributes?.position?.length && m.morphTargetInfluences);
      if (morphs || ((m as SkinnedMesh).isSkinnedMesh && (m as SkinnedMesh).skeleton)) meshes.push(m);
    });
    return meshes.map((m) => {
      const d = new CpuDeform(m);
      m.userData.respiraCpuDeform = true;
      d.proxy.userData.respiraCpuDeform = true;
      // hidden by its layers, not by `visible` (which would hide its children too)
      m.layers.disableAll();
      // beside the original, in the same place; under it when it has no parent
      (m.parent ?? m).add(d.proxy);
      return d;
    });
  }

  /** Blend the current weights, pose the current bones; call after `root.updateMatrixWorld()`. */
  update(): void {
    this.morph();
    const src = this.source;
    if (this.proxy.parent === src) this.proxy.matrix.identity();
    else this.proxy.matrix.copy(src.matrix);
    this.proxy.matrixWorldNeedsUpdate = true;
    const pos = this.position.array as Float32Array;
    const nrm = this.normal ? (this.normal.array as Float32Array) : null;
    const tan = this.tangent ? (this.tangent.array as Float32Array) : null;
    const mp = this.morphed.position,
      mn = this.morphed.normal;
    if (!this.skin || !this.skinIndex || !this.skinWeight) {
      pos.set(mp);
      if (nrm && mn) nrm.set(mn);
    } else {
      const s = src as SkinnedMesh;
      s.skeleton.update();
      const bones = s.skeleton.boneMatrices as Float32Array;
      const M = this.skin;
      for (let b = 0; b < s.skeleton.bones.length; b++) {
        _bone
          .fromArray(bones, 16 * b)
          .premultiply(s.bindMatrixInverse)
          .multiply(s.bindMatrix);
        M.set(_bone.elements, 16 * b);
      }
      const si = this.skinIndex,
        sw = this.skinWeight,
        bt = this.baseTangent;
      const count = pos.length / 3;
      for (let i = 0; i < count; i++) {
        const x = mp[3 * i],
          y = mp[3 * i + 1],
          z = mp[3 * i + 2];
        let px = 0,
          py = 0,
          pz = 0,
          nx = 0,
          ny = 0,
          nz = 0,
          tx = 0,
          ty = 0,
          tz = 0;
        const ax = mn ? mn[3 * i] : 0,
          ay = mn ? mn[3 * i + 1] : 0,
          az = mn ? mn[3 * i + 2] : 0;
        const bx = bt ? bt[4 * i] : 0,
          by = bt ? bt[4 * i + 1] : 0,
          bz = bt ? bt[4 * i + 2] : 0;
        for (let k = 0; k < 4; k++) {
          const w = sw[4 * i + k];
          if (w === 0) continue;
          const o = 16 * si[4 * i + k];
          px += w * (M[o] * x + M[o + 4] * y + M[o + 8] * z + M[o + 12]);
          py += w * (M[o + 1] * x + M[o + 5] * y + M[o + 9] * z + M[o + 13]);
          pz += w * (M[o + 2] * x + M[o + 6] * y + M[o + 10] * z + M[o + 14]);
          if (mn) {
            nx += w * (M[o] * ax + M[o + 4] * ay + M[o + 8] * az);
            ny += w * (M[o + 1] * ax + M[o + 5] * ay + M[o + 9] * az);
            nz += w * (M[o + 2] * ax + M[o + 6] * ay + M[o + 10] * az);
          }
          if (bt) {
            tx += w * (M[o] * bx + M[o + 4] * by + M[o + 8] * bz);
            ty += w * (M[o + 1] * bx + M[o + 5] * by + M[o + 9] * bz);
            tz += w * (M[o + 2] * bx + M[o + 6] * by + M[o + 10] * bz);
          }
        }
        pos[3 * i] = px;
        pos[3 * i + 1] = py;
        pos[3 * i + 2] = pz;
        if (nrm) {
          nrm[3 * i] = nx;
          nrm[3 * i + 1] = ny;
          nrm[3 * i + 2] = nz;
        }
        if (tan && bt) {
          tan[4 * i] = tx;
          tan[4 * i + 1] = ty;
          tan[4 * i + 2] = tz;
          tan[4 * i + 3] = bt[4 * i + 3];
        }
      }
      if (this.tangent) this.tangent.needsUpdate = true;
    }
    this.position.needsUpdate = true;
    if (this.normal) this.normal.needsUpdate = true;
  }

  /** The morphed positions and normals from the current weights (kept when they are unchanged). */
  private morph(): void {
    const w = this.source.morphTargetInfluences ?? [];
    let changed = false;
    for (let k = 0; k < this.targets.length && !changed; k++) changed = (w[k] ?? 0) !== this.lastWeights[k];
    if (!changed) return;
    const pos = this.morphed.position,
      nrm = this.morphed.normal;
    pos.set(this.basePosition);
    if (nrm && this.baseNormal) nrm.set(this.baseNormal);
    for (let k = 0; k < this.targets.length; k++) {
      const weight = w[k] ?? 0;
      this.lastWeights[k] = weight;
      if (weight === 0) continue;
      const { index, position, normal } = this.targets[k];
      for (let j = 0; j < index.length; j++) {
        const o = 3 * index[j],
          d = 3 * j;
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
  }
}
