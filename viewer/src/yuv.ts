/**
 * The finished picture as the bytes of one yuv420p video frame, converted in a shader.
 *
 * The offline renderer encodes H.264 in yuv420p. Converting in the page, before the pixels
 * leave it, sends 1.5 bytes per pixel instead of RGBA's 4 (the frames cross three processes
 * on their way to ffmpeg), and ffmpeg has no conversion left to do.
 *
 * The layout is ffmpeg's `yuv420p`: the Y plane (width × height bytes, rows top to bottom), then
 * U and V (width/2 × height/2 each). BT.709 matrix on the sRGB-encoded values, limited range
 * (Y 16–235, U and V 16–240), each chroma sample the mean of its 2×2 pixels (one bilinear fetch
 * at their common corner); every value rounded to the nearest integer. Two passes: the Y plane,
 * then the chroma planes (a shader with both would pay for both on every pixel). One RGBA texel of the output target holds four consecutive bytes, so
 * the target is read back in exactly that order.
 */

import {
  GLSL3,
  Mesh,
  NearestFilter,
  OrthographicCamera,
  PlaneGeometry,
  RawShaderMaterial,
  Scene,
  UnsignedByteType,
  WebGLRenderTarget,
  type Texture,
  type WebGLRenderer,
} from "three";

/** Kr and Kb of BT.709. */
const KR = 0.2126,
  KB = 0.0722;
/** A GLSL float literal (GLSL ES 3.00 has no implicit int → float). */
const f = (x: number): string => (Number.isInteger(x) ? x.toFixed(1) : String(x));

const vertexShader = /* glsl */ `
in vec3 position;
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }`;

const common = /* glsl */ `
precision highp float;
precision highp int;
precision highp sampler2D;
uniform sampler2D picture;
uniform int width;
uniform int height;
uniform int stride; // texels per row of the output
out vec4 bytes;
const vec3 LUMA = vec3(${f(KR)}, ${f(1 - KR - KB)}, ${f(KB)});
`;

// The Y plane: the first height/2 rows of the output (stride = width/2 texels, so a row holds
// 2·width bytes, exactly two of the picture's rows). Pixels are fetched unfiltered.
const lumaShader =
  common +
  /* glsl */ `
float luma(int b) {
  vec3 c = texelFetch(picture, ivec2(b % width, height - 1 - b / width), 0).rgb;
  return floor(16.0 + 219.0 * dot(c, LUMA) + 0.5);
}
void main() {
  int b = 4 * (int(gl_FragCoord.y) * stride + int(gl_FragCoord.x));
  bytes = vec4(luma(b), luma(b + 1), luma(b + 2), luma(b + 3)) / 255.0;
}`;

// U then V, after the Y plane. A chroma sample is the mean of its 2×2 pixels: one bilinear
// fetch at their common corner.
const chromaShader =
  common +
  /* glsl */ `
float chroma(int b) {
  b -= width * height;
  int cw = width / 2, ch = height / 2;
  bool v = b >= cw * ch;
  if (v) b -= cw * ch;
  if (b >= cw * ch) return 0.0; // padding after the V plane
  int x = b % cw, y = b / cw;
  vec2 uv = vec2(float(2 * x + 1) / float(width), float(height - 1 - 2 * y) / float(height));
  vec3 c = texture(picture, uv).rgb;
  float l = dot(c, LUMA);
  float d = v ? (c.r - l) / ${f(2 * (1 - KR))} : (c.b - l) / ${f(2 * (1 - KB))};
  return floor(128.0 + 224.0 * d + 0.5);
}
void main() {
  int b = 4 * (int(gl_FragCoord.y) * stride + int(gl_FragCoord.x));
  bytes = vec4(chroma(b), chroma(b + 1), chroma(b + 2), chroma(b + 3)) / 255.0;
}`;

/** Bytes of a yuv420p frame of `width` × `height` (both even). */
export function yuv420pBytes(width: number, height: number): number {
  return (width * height * 3) / 2;
}

/** A quad over the output rows [from, to) of `rows`, in clip space. */
function band(from: number, to: number, rows: number): PlaneGeometry {
  const g = new PlaneGeometry(2, (2 * (to - from)) / rows);
  g.translate(0, -1 + (from + to) / rows, 0);
  return g;
}

/** Converts a picture (sRGB-encoded RGBA8, linearly filtered) into yuv420p bytes. */
export class Yuv420p {
  private target: WebGLRenderTarget | null = null;
  private buffer = new Uint8Array(0);
  private readonly uniforms = {
    picture: { value: null as Texture | null },
    width: { value: 0 },
    height: { value: 0 },
    stride: { value: 0 },
  };
  private readonly luma: Mesh;
  private readonly chroma: Mesh;
  private readonly scene = new Scene();
  private readonly camera = new OrthographicCamera(-1, 1, 1, -1, 0, 1);

  constructor() {
    const material = (name: string, fragmentShader: string) =>
      new RawShaderMaterial({
        name,
        uniforms: this.uniforms,
        vertexShader,
        fragmentShader,
        glslVersion: GLSL3,
        depthTest: false,
        depthWrite: false,
      });
    this.luma = new Mesh(new PlaneGeometry(2, 2), material("respira-yuv420p-y", lumaShader));
    this.chroma = new Mesh(new PlaneGeometry(2, 2), material("respira-yuv420p-uv", chromaShader));
    for (const m of [this.luma, this.chroma]) {
      m.frustumCulled = false;
      this.scene.add(m);
    }
  }

  /** Convert `picture` (`width` × `height`) and read the frame's bytes (valid until the next call). */
  read(renderer: WebGLRenderer, picture: Texture, width: number, height: number): Uint8Array {
    if (width % 2 || height % 2) throw new Error(`yuv420p needs even sides, not ${width}x${height}`);
    const bytes = yuv420pBytes(width, height);
    const stride = width / 2;
    const rows = Math.ceil(bytes / (4 * stride));
    if (!this.target || this.target.width !== stride || this.target.height !== rows) {
      this.target?.dispose();
      this.target = new WebGLRenderTarget(stride, rows, {
        type: UnsignedByteType,
        minFilter: NearestFilter,
        magFilter: NearestFilter,
        depthBuffer: false,
        generateMipmaps: false,
      });
      this.buffer = new Uint8Array(stride * rows * 4);
      this.luma.geometry.dispose();
      this.chroma.geometry.dispose();
      this.luma.geometry = band(0, height / 2, rows);
      this.chroma.geometry = band(height / 2, rows, rows);
    }
    const u = this.uniforms;
    u.picture.value = picture;
    u.width.value = width;
    u.height.value = height;
    u.stride.value = stride;
    const previous = renderer.getRenderTarget();
    renderer.setRenderTarget(this.target);
    renderer.render(this.scene, this.camera);
    renderer.readRenderTargetPixels(this.target, 0, 0, stride, rows, this.buffer);
    renderer.setRenderTarget(previous);
    return this.buffer.subarray(0, bytes);
  }

  dispose(): void {
    this.target?.dispose();
    for (const m of [this.luma, this.chroma]) {
      m.geometry.dispose();
      (m.material as RawShaderMaterial).dispose();
    }
  }
}
