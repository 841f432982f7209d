/**
 * `window.respiraViewer`: the live page's API for tests and tools (docs/viewer.md, "For tests and
 * tools"; python/tests/viewer/test_viewer_page.py drives the page with it).
 */

import type { Character } from "./character.js";
import type { Messages } from "./messages.js";
import type { Condition, PresetSet } from "./presets.js";
import type { Stage3D } from "./scene.js";
import type { Performance } from "./staging.js";
import type { FrameStats, Stats } from "./stats.js";

export interface RespiraViewer {
  ready: Promise<void>;
  stats(): Stats;
  messages(): string[];
  character(): { label: string; breathing: number; noTargets: string | null } | null;
  performance(): {
    state: string;
    condition: string;
    presets: PresetSet;
    duration: number;
    time: number;
    volume: number;
    layers: string[];
  };
  /** Stage a stimulus (and, when given, a condition and a preset set) as the panel does. */
  setState(state: string, condition?: Condition, presets?: PresetSet): void;
  /** Load a model from a URL (as `?model=`); resolves when shown or the message is up. */
  loadModel(url: string): Promise<void>;
  /** The camera and the character's framing landmarks (model space, metres for the default avatar). */
  view(): {
    camera: number[];
    target: number[];
    azimuth: number;
    chest: number[];
    top: number;
    halfWidth: number;
    height: number;
  } | null;
  /** Measure the per-frame costs for `frames` frames from now. */
  measure(frames: number): Promise<Stats>;
}

declare global {
  interface Window {
    respiraViewer?: RespiraViewer;
  }
}

/** The live page, as the API sees it. */
export interface LivePage {
  ready: Promise<void>;
  stats: FrameStats;
  messages: Messages;
  stage: Stage3D;
  character(): Character | null;
  performance(): Performance;
  setState(state: string, condition?: Condition, presets?: PresetSet): void;
  loadModel(url: string): Promise<void>;
}

/** Install `window.respiraViewer` for `page`. */
export function installViewerApi(page: LivePage): RespiraViewer {
  const api: RespiraViewer = {
    ready: page.ready,
    stats: () => page.stats.snapshot(),
    messages: () => page.messages.texts(),
    character: () => {
      const c = page.character();
      return c && { label: c.label, breathing: c.breathing.length, noTargets: c.noTargets };
    },
    performance: () => {
      const perf = page.performance();
      return {
        state: perf.stimulus.name,
        condition: perf.condition,
        presets: perf.presets,
        duration: perf.stimulus.duration,
        time: perf.time,
        volume: perf.volume(),
        layers: perf.breather.layers,
      };
    },
    setState: (state, condition, presets) => page.setState(state, condition, presets),
    loadModel: (url) => page.loadModel(url),
    view: () => page.stage.describe(),
    measure: (frames) => page.stats.measure(frames),
  };
  window.respiraViewer = api;
  return api;
}
