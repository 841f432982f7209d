/**
 * A light FXAA pass for the render mode: edges smoothed after the picture is drawn, instead of
 * multisampling while it is drawn.
 *
 * In a CPU rasteriser (llvmpipe, SwiftShader — the offline renderer's only choice without a
 * GPU) the canvas's 4× multisampling costs as much as drawing the whole scene, and three.js's
 * FXAAShader (the "quality" variant with its edge walks) nearly as much again. This is the
 * short form of Timothy Lottes's FXAA (NVIDIA, 2009–2011, the algorithm of its "console"
 * preset): the luma of the four diagonal neighbours gives the edge's direction; two and four
 * bilinear taps along it give the blend, the wider one kept unless it reaches outside the local
 * luma range. Flat pixels (the background, most of the skin) leave after five taps. Nine taps at
 * most, no loops: a few milliseconds a frame at 640×480 in llvmpipe.
 *
 * It reads the drawn picture (sRGB-encoded, as on the canvas) from a copy of the canvas and
 * writes the result back over the whole canvas, or into a render target of the same size.
 */

import {
  FramebufferTexture,
  GLSL3,
  LinearFilter,
  Mesh,
  OrthographicCamera,
  PlaneGeometry,
  RawShaderMaterial,
  Scene,
  Vector2,
  type WebGLRenderTarget,
  type WebGLRenderer,
} from "three";

/** Luma contrast below which a pixel is left alone: absolute, and relative to the brightest tap. */
export const EDGE_MIN = 1 / 32;
export const EDGE_RELATIVE = 1 / 8;
/** Longest blend span in pixels, and the reduction of the direction's magnitude on dark edges. */
export const SPAN_MAX = 8;
const REDUCE_MUL = 1 / 8;
const REDUCE_MIN = 1 / 128;

const vertexShader = /* glsl */ `
in vec3 position;
out vec2 vUv;
void main() {
  vUv = position.xy * 0.5 + 0.5;
  gl_Position = vec4(position.xy, 0.0, 1.0);
}`;

const fragmentShader = /* glsl */ `
precision highp float;
precision highp sampler2D;
uniform sampler2D picture;
uniform vec2 texel;
in vec2 vUv;
out vec4 color;

const vec3 LUMA = vec3(0.299, 0.587, 0.114);

void main() {
  // the centre and its diagonal neighbours at pixel centres: unfiltered fetches (cheap in a CPU
  // rasteriser), clamped to the picture
  ivec2 p = ivec2(gl_FragCoord.xy);
  ivec2 last = textureSize(picture, 0) - 1;
  vec4 m = texelFetch(picture, p, 0);
  float lm = dot(m.rgb, LUMA);
  float nw = dot(texelFetch(picture, clamp(p + ivec2(-1, 1), ivec2(0), last), 0).rgb, LUMA);
  float ne = dot(texelFetch(picture, clamp(p + ivec2(1, 1), ivec2(0), last), 0).rgb, LUMA);
  float sw = dot(texelFetch(picture, clamp(p + ivec2(-1, -1), ivec2(0), last), 0).rgb, LUMA);
  float se = dot(texelFetch(picture, clamp(p + ivec2(1, -1), ivec2(0), last), 0).rgb, LUMA);
  float lo = min(lm, min(min(nw, ne), min(sw, se)));
  float hi = max(lm, max(max(nw, ne), max(sw, se)));
  if (hi - lo < max(${EDGE_MIN.toFixed(6)}, hi * ${EDGE_RELATIVE.toFixed(6)})) {
    color = m;
    return;
  }
  // along the edge: perpendicular to the luma gradient g = ((ne + se) − (nw + sw), (nw + ne) − (sw + se)),
  // scaled so that its shorter side is about one pixel
  vec2 dir = vec2((nw + ne) - (sw + se), (nw + sw) - (ne + se));
  float reduce = max((nw + ne + sw + se) * ${(0.25 * REDUCE_MUL).toFixed(6)}, ${REDUCE_MIN.toFixed(6)});
  float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
  dir = clamp(dir * scale, vec2(-${SPAN_MAX.toFixed(1)}), vec2(${SPAN_MAX.toFixed(1)})) * texel;
  vec3 near = 0.5 * (texture(picture, vUv + dir * (1.0 / 3.0 - 0.5)).rgb +
                     texture(picture, vUv + dir * (2.0 / 3.0 - 0.5)).rgb);
  vec3 wide = 0.5 * near + 0.25 * (texture(picture, vUv - dir * 0.5).rgb +
                                   texture(picture, vUv + dir * 0.5).rgb);
  float lw = dot(wide, LUMA);
  color = vec4((lw < lo || lw > hi) ? near : wide, m.a);
}`;

/** The pass: call {@link Fxaa.apply} right after drawing the scene to the canvas. */
export class Fxaa {
  private texture: FramebufferTexture | null = null;
  private readonly material = new RawShaderMaterial({
    name: "respira-fxaa",
    uniforms: { picture: { value: null }, texel: { value: new Vector2() } },
    vertexShader,
    fragmentShader,
    glslVersion: GLSL3,
    depthTest: false,
    depthWrite: false,
  });
  private readonly scene = new Scene();
  private readonly camera = new OrthographicCamera(-1, 1, 1, -1, 0, 1);

  constructor() {
    const quad = new Mesh(new PlaneGeometry(2, 2), this.material);
    quad.frustumCulled = false;
    this.scene.add(quad);
  }

  /** Smooth the canvas's picture, into the canvas (`target` null) or into `target`. */
  apply(renderer: WebGLRenderer, target: WebGLRenderTarget | null = null): void {
    const w = renderer.domElement.width,
      h = renderer.domElement.height;
    if (!this.texture || this.texture.image.width !== w || this.texture.image.height !== h) {
      this.texture?.dispose();
      this.texture = new FramebufferTexture(w, h);
      this.texture.minFilter = this.texture.magFilter = LinearFilter; // the taps blend between pixels
      this.material.uniforms.picture.value = this.texture;
      (this.material.uniforms.texel.value as Vector2).set(1 / w, 1 / h);
    }
    const previous = renderer.getRenderTarget();
    renderer.setRenderTarget(null);
    renderer.copyFramebufferToTexture(this.texture);
    renderer.setRenderTarget(target);
    renderer.render(this.scene, this.camera);
    renderer.setRenderTarget(previous);
  }

  dispose(): void {
    this.texture?.dispose();
    this.material.dispose();
  }
}
