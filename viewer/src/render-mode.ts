/**
 * The render mode (`/?mode=render`): time is driven from outside, in fixed steps, never by the
 * wall clock. The page exposes `window.respiraRender` (documented in docs/render-mode.md):
 *
 *     await respiraRender.ready;
 *     const {duration, eventTime, frames} = await respiraRender.stage({state: "panic",
 *         condition: "expressive", width: 640, height: 480, fps: 30, seed: 0, presets: "paper2010"});
 *     for (let i = 0; i < frames; i++) { await respiraRender.seek(i / 30); await respiraRender.frame(); … }
 *
 * `seek(t)` simulates from 0 in steps of 1/fps (each step ends on k/fps exactly; a target off
 * the grid adds one partial step), continuing from the current time when it is on the grid at
 * or before t, else restarting from 0 — so the scene at t is the same whatever was seeked before.
 * The options are checked by options.ts (the rules the live viewer's URL parameters share).
 */

import { FaceDriver, AVATAR_URL, loadUrl, type Character } from "./character.js";
import { CpuDeform } from "./cpu-deform.js";
import { checkFrameOptions, checkStageOptions, checkTime, type StageSettings } from "./options.js";
import { FACE_UNITS, usePresets, type PresetSet } from "./presets.js";
import type { Role } from "./rig.js";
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
  /** The preset set (paper2010, the default, or respira2026). */
  presets?: PresetSet;
}

export interface Staged {
  duration: number;
  eventTime: number | null;
  frames: number;
  /** The chest region at rest ([left, top, right, bottom], fractions of the canvas):
   * Stage3D.chestRegion; what `respira study verify` measures each video alone on. */
  chestRegion: [number, number, number, number] | null;
  /** The preset set staged. */
  presets: PresetSet;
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
  state(): RenderState;
}

/**
 * `state()`: for debugging and tests. `joints`: the rotations (radians, model space, [x, y, z])
 * written into each joint now — idle motion plus the startle's pull and laughter's nods — and the
 * finger curls; `{}` before a stage.
 */
export interface RenderState {
  time: number;
  volume: number;
  weights: Record<string, number>;
  joints: Partial<Record<Role | "fingersL" | "fingersR", number[] | number>>;
}

declare global {
  interface Window {
    respiraRender?: RespiraRender;
  }
}

function fail(message: string): never {
  throw new Error(`respiraRender.stage: ${message}`);
}

function nextFrame(): Promise<void> {
  return new Promise((resolve) => {
    let done = false;
    const finish = () => {
      if (!done) {
        done = true;
        resolve();
      }
    };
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
  let options: StageSettings | null = null;
  let perf: Performance | null = null;
  let driver: FaceDriver | null = null;
  let character: Character | null = null;
  /** Steps taken on the grid (time = step / fps), or −1 when the time is off the grid. */
  let step = 0;
  /** Per character: its meshes, deformed on the CPU (cpu-deform.ts). */
  const deforms = new Map<Character, CpuDeform[]>();
  let busy: Promise<unknown> = Promise.resolve();

  const ready = load(AVATAR_URL).then(
    (c) => {
      character = c;
      stage3d.setCharacter(c);
    },
    (error: Error) => {
      throw new Error(
        `respiraRender.ready: the default avatar could not be loaded (${error.message}); ` +
          "build it with `respira avatar build` and serve it with `respira view`",
      );
    },
  );

  // one call at a time, in the order made
  function serial<T>(f: () => Promise<T>): Promise<T> {
    const p = busy.then(f, f);
    busy = p.catch(() => undefined);
    return p;
  }

  function restart(): void {
    const o = options as NonNullable<typeof options>;
    perf = new Performance(o.state, o.condition, { seed: o.seed, idle: o.idle, presets: o.presets });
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
    stage: (raw) =>
      serial(async () => {
        const checked = checkStageOptions(raw);
        if (!checked.ok) fail(checked.message);
        const o = checked.value;
        await ready;
        const c = o.model ? await load(o.model) : await load(AVATAR_URL);
        if (c.noTargets) fail(`model: ${c.noTargets.replace(/`/g, "")}`); // a stimulus must breathe
        if (c !== character || stage3d.character !== c) {
          character = c;
          stage3d.setCharacter(c);
        }
        if (!deforms.has(c)) deforms.set(c, CpuDeform.bake(c.root));
        driver = new FaceDriver(c);
        options = o;
        usePresets(o.presets); // the runtime's library too (gestures by name)
        c.rig.reset();
        stage3d.setSize(o.width, o.height, 1);
        canvas.style.width = `${o.width}px`;
        canvas.style.height = `${o.height}px`;
        const chestRegion = stage3d.chestRegion(); // at rest: the character and the framing only
        restart();
        show();
        const p = perf as unknown as Performance;
        return {
          duration: p.stimulus.duration,
          eventTime: p.stimulus.eventTime,
          frames: Math.round(p.stimulus.duration * o.fps),
          chestRegion,
          presets: p.presets,
        };
      }),
    seek: (raw) =>
      serial(async () => {
        if (!options || !perf) throw new Error("respiraRender.seek: call stage() first");
        const checked = checkTime(raw);
        if (!checked.ok) throw new Error(`respiraRender.seek: ${checked.message}`);
        const t = checked.value;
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
    frame: (how) =>
      serial(async (): Promise<Uint8Array | void> => {
        if (!options) throw new Error("respiraRender.frame: call stage() first");
        const checked = checkFrameOptions(how);
        if (!checked.ok) throw new Error(`respiraRender.frame: ${checked.message}`);
        const { present, read } = checked.value;
        if (read) return stage3d.capture();
        stage3d.render();
        if (present) {
          stage3d.renderer.getContext().finish();
          await nextFrame();
        }
        return undefined;
      }),
    state: () => {
      if (!perf) return { time: 0, volume: 0, weights: {}, joints: {} };
      const weights: Record<string, number> = { ...perf.breather.weights() };
      const f = perf.face(character?.presets ?? {});
      FACE_UNITS.forEach((u, i) => {
        if (f.units[i] > 0) weights[u] = f.units[i];
      });
      const j = perf.joints();
      const joints: RenderState["joints"] = { fingersL: j.fingersL, fingersR: j.fingersR };
      for (const [role, a] of Object.entries(j.angles)) joints[role as Role] = [...a];
      return { time: perf.time, volume: perf.volume(), weights, joints };
    },
  };
  window.respiraRender = api;
  return api;
}
