/**
 * The render mode (`/?mode=render`): time is driven from outside, in fixed steps, never by the
 * wall clock. The page exposes `window.respiraRender` (documented in docs/render-mode.md):
 *
 *     await respiraRender.ready;
 *     const {duration, eventTime, frames} = await respiraRender.stage({state: "panic",
 *         condition: "expressive", width: 640, height: 480, fps: 30, seed: 0});
 *     for (let i = 0; i < frames; i++) { await respiraRender.seek(i / 30); await respiraRender.frame(); … }
 *
 * `seek(t)` simulates from 0 in steps of 1/fps (each step ends on k/fps exactly; a target off
 * the grid adds one partial step), continuing from the current time when it is on the grid at
 * or before t, else restarting from 0 — so the scene at t is the same whatever was seeked before.
 */

import { FaceDriver, AVATAR_URL, loadUrl, type Character } from "./character.js";
import { CHOICES, CONDITIONS, FACE_UNITS, type Condition } from "./presets.js";
import { CpuDeform } from "./cpu-deform.js";
import { Stage3D } from "./scene.js";
import { Performance } from "./staging.js";

export interface StageOptions {
  state: string;
  condition: "control" | "expressive";
  width: number;
  height: number;
  fps: number;
  seed?: number;
  idle?: boolean;
  model?: string;
}

export interface Staged {
  duration: number;
  eventTime: number | null;
  frames: number;
}

/**
 * `frame()` draws the picture and waits until the page shows it (for screenshots).
 * `present: false` draws without waiting. `read: "yuv420p"` draws the picture into a render
 * target instead and resolves to its bytes as one yuv420p video frame (BT.709, limited range;
 * the Y plane then U and V, rows top to bottom: yuv.ts) — the offline renderer's frames.
 */
export interface FrameOptions {
  present?: boolean;
  read?: "yuv420p";
}

export interface RespiraRender {
  ready: Promise<void>;
  stage(options: StageOptions): Promise<Staged>;
  seek(t: number): Promise<void>;
  frame(options?: FrameOptions): Promise<Uint8Array | void>;
  state(): { time: number; volume: number; weights: Record<string, number> };
}

declare global {
  interface Window {
    respiraRender?: RespiraRender;
  }
}

const SIZE = [16, 4096] as const;
const FPS = [1, 240] as const;
/** Seconds: the latest time seek accepts. */
export const MAX_TIME = 3600;
const KNOWN = new Set(["state", "condition", "width", "height", "fps", "seed", "idle", "model"]);

function fail(message: string): never {
  throw new Error(`respiraRender.stage: ${message}`);
}

function checkOptions(o: unknown): Required<Omit<StageOptions, "model">> & { model: string | null } {
  if (typeof o !== "object" || o === null || Array.isArray(o)) fail(`options: ${JSON.stringify(o)} is not an object`);
  const r = o as Record<string, unknown>;
  for (const k of Object.keys(r)) if (!KNOWN.has(k)) fail(`${k}: unknown option (expected ${[...KNOWN].join(", ")})`);
  const show = (v: unknown) => (v === undefined ? "missing" : JSON.stringify(v) ?? String(v));
  if (typeof r.state !== "string" || !CHOICES.includes(r.state)) {
    fail(`state: ${show(r.state)} is not one of ${CHOICES.join(", ")}`);
  }
  if (typeof r.condition !== "string" || !(CONDITIONS as readonly string[]).includes(r.condition)) {
    fail(`condition: ${show(r.condition)} is not one of ${CONDITIONS.join(", ")}`);
  }
  for (const k of ["width", "height"] as const) {
    const v = r[k];
    if (typeof v !== "number" || !Number.isInteger(v) || v < SIZE[0] || v > SIZE[1]) {
      fail(`${k}: ${show(v)} is not a whole number of pixels in [${SIZE[0]}, ${SIZE[1]}]`);
    }
  }
  if (typeof r.fps !== "number" || !Number.isFinite(r.fps) || r.fps < FPS[0] || r.fps > FPS[1]) {
    fail(`fps: ${show(r.fps)} is not a number of frames per second in [${FPS[0]}, ${FPS[1]}]`);
  }
  const seed = r.seed ?? 0;
  if (typeof seed !== "number" || !Number.isInteger(seed) || seed < 0 || seed > 0xffffffff) {
    fail(`seed: ${show(seed)} is not an integer in [0, 4294967295]`);
  }
  const idle = r.idle ?? true;
  if (typeof idle !== "boolean") fail(`idle: ${show(idle)} is not true or false`);
  const model = r.model ?? null;
  if (model !== null && (typeof model !== "string" || model === "")) fail(`model: ${show(model)} is not a URL`);
  return {
    state: r.state as string, condition: r.condition as Condition, width: r.width as number,
    height: r.height as number, fps: r.fps as number, seed, idle, model: model as string | null,
  };
}

function checkFrame(how: unknown): { present: boolean; read: "yuv420p" | null } {
  if (how === undefined) return { present: true, read: null };
  const bad = (m: string): never => { throw new Error(`respiraRender.frame: ${m}`); };
  if (typeof how !== "object" || how === null || Array.isArray(how)) bad(`options: ${JSON.stringify(how) ?? String(how)} is not an object`);
  const r = how as Record<string, unknown>;
  for (const k of Object.keys(r)) if (k !== "present" && k !== "read") bad(`${k}: unknown option (expected present, read)`);
  if (r.present !== undefined && typeof r.present !== "boolean") bad(`present: ${JSON.stringify(r.present)} is not true or false`);
  if (r.read !== undefined && r.read !== "yuv420p") bad(`read: ${JSON.stringify(r.read)} is not "yuv420p"`);
  if (r.read !== undefined && r.present === true) bad("read and present: true cannot be combined (a read frame is not shown)");
  return { present: r.read === undefined && r.present !== false, read: r.read === undefined ? null : "yuv420p" };
}

function nextFrame(): Promise<void> {
  return new Promise((resolve) => {
    let done = false;
    const finish = () => { if (!done) { done = true; resolve(); } };
    requestAnimationFrame(() => finish());
    setTimeout(finish, 100); // a hidden page has no animation frames; the pixels are drawn anyway
  });
}

/** Start the render mode on `canvas`; installs `window.respiraRender`. */
export function startRenderMode(canvas: HTMLCanvasElement): RespiraRender {
  document.body.classList.add("render-mode");
  const stage3d = new Stage3D(canvas, true, "fxaa");
  const models = new Map<string, Promise<Character>>();
  const load = (url: string) => {
    let p = models.get(url);
    if (!p) {
      p = loadUrl(url);
      models.set(url, p);
      p.catch(() => models.delete(url)); // a failed load may be retried
    }
    return p;
  };
  let options: ReturnType<typeof checkOptions> | null = null;
  let perf: Performance | null = null;
  let driver: FaceDriver | null = null;
  let character: Character | null = null;
  /** Steps taken on the grid (time = step / fps), or −1 when the time is off the grid. */
  let step = 0;
  /** Per character: its meshes, deformed on the CPU (cpu-deform.ts). */
  const deforms = new Map<Character, CpuDeform[]>();
  let busy: Promise<unknown> = Promise.resolve();

  const ready = load(AVATAR_URL).then(
    (c) => { character = c; stage3d.setCharacter(c); },
    (error: Error) => {
      throw new Error(`respiraRender.ready: the default avatar could not be loaded (${error.message}); ` +
        "build it with `respira avatar build` and serve it with `respira view`");
    });

  // one call at a time, in the order made
  function serial<T>(f: () => Promise<T>): Promise<T> {
    const p = busy.then(f, f);
    busy = p.catch(() => undefined);
    return p;
  }

  function restart(): void {
    const o = options as NonNullable<typeof options>;
    perf = new Performance(o.state, o.condition, { seed: o.seed, idle: o.idle });
    step = 0;
  }

  function show(): void {
    if (perf && character && driver) {
      perf.applyTo(character, driver);
      character.root.updateMatrixWorld(true);
      for (const d of deforms.get(character) ?? []) d.update();
    }
  }

  const api: RespiraRender = {
    ready,
    stage: (raw) => serial(async () => {
      const o = checkOptions(raw);
      await ready;
      const c = o.model ? await load(o.model) : (await load(AVATAR_URL));
      if (c.noTargets) fail(`model: ${c.noTargets.replace(/`/g, "")}`); // a stimulus must breathe
      if (c !== character || stage3d.character !== c) {
        character = c;
        stage3d.setCharacter(c);
      }
      if (!deforms.has(c)) deforms.set(c, CpuDeform.bake(c.root));
      driver = new FaceDriver(c);
      options = o;
      c.rig.reset();
      stage3d.setSize(o.width, o.height, 1);
      canvas.style.width = `${o.width}px`;
      canvas.style.height = `${o.height}px`;
      restart();
      show();
      const p = perf as unknown as Performance;
      return {
        duration: p.stimulus.duration,
        eventTime: p.stimulus.eventTime,
        frames: Math.round(p.stimulus.duration * o.fps),
      };
    }),
    seek: (t) => serial(async () => {
      if (!options || !perf) throw new Error("respiraRender.seek: call stage() first");
      if (typeof t !== "number" || !Number.isFinite(t) || t < 0 || t > MAX_TIME) {
        throw new Error(`respiraRender.seek: t: ${JSON.stringify(t) ?? String(t)} is not a time in [0, ${MAX_TIME}] s`);
      }
      const fps = options.fps;
      let n = Math.floor(t * fps + 1e-9); // full steps to take
      if (n / fps > t) n -= 1;
      if (step < 0 || step > n || perf.time > t) restart();
      const p = perf as Performance;
      while (step < n) {
        step += 1;
        p.advanceTo(step / fps);
      }
      if (t > p.time) {
        p.advanceTo(t); // the last, partial step: off the grid from now on
        step = -1;
      }
      show();
    }),
    frame: (how) => serial(async (): Promise<Uint8Array | void> => {
      if (!options) throw new Error("respiraRender.frame: call stage() first");
      const { present, read } = checkFrame(how);
      if (read) return stage3d.capture();
      stage3d.render();
      if (present) {
        stage3d.renderer.getContext().finish();
        await nextFrame();
      }
      return undefined;
    }),
    state: () => {
      if (!perf) return { time: 0, volume: 0, weights: {} };
      const weights: Record<string, number> = { ...perf.breather.weights() };
      const f = perf.face(character?.presets ?? {});
      FACE_UNITS.forEach((u, i) => { if (f.units[i] > 0) weights[u] = f.units[i]; });
      return { time: perf.time, volume: perf.volume(), weights };
    },
  };
  window.respiraRender = api;
  return api;
}
