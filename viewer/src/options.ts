/**
 * The page's options, checked in one place: the live viewer's URL parameters (text) and the render
 * mode's `stage()`, `seek()` and `frame()` options (values). Pure functions: each returns the value
 * or a message naming the parameter and the bad value (`state: "calm" is not one of neutral, …`);
 * the caller says it (the live page on the page, with "; ignored"; the render mode by throwing,
 * prefixed with `respiraRender.stage: ` etc.).
 *
 * A URL parameter is text: it is turned into a value and then checked by the same rule as the
 * render mode's value, the message quoting the text as given. The ranges the runtime checks itself
 * (rate, depth, balance) are left to it: its own messages are the ones shown
 * (`rate: 500 is outside [1, 120] breaths/min`).
 *
 * Live URL parameters (all optional; a bad one is reported on the page and ignored):
 * `mode` (render | live), `state` (neutral or one of the 14), `condition` (expressive | control),
 * `model` (a URL), `idle` (1 | 0), `seed` (uint32), `rate` (breaths/min), `depth` (`low,high`),
 * `balance` (0–1), `plot` (1 | 0), `stats` (1: show frame timing), `connect` (a ws:// URL of
 * `respira serve`) with `id` (the character it drives; connect.ts), `presets` (paper2010 |
 * respira2026: the preset set).
 */

import { checkConnect, type ConnectTarget } from "./connect.js";
import {
  CHOICES,
  CONDITIONS,
  DEFAULT_PRESETS,
  PRESET_SETS,
  type Condition,
  type PresetSet,
} from "./presets.js";

/** A checked option: its value, or the message saying what is wrong with it. */
export type Checked<T> =
  { readonly ok: true; readonly value: T } | { readonly ok: false; readonly message: string };

const ok = <T>(value: T): Checked<T> => ({ ok: true, value });
const problem = (message: string): Checked<never> => ({ ok: false, message });
const refuse = (name: string, shown: string, why: string): Checked<never> =>
  problem(`${name}: ${shown} ${why}`);

/** The largest seed (uint32). */
export const SEED_MAX = 0xffffffff;
/** Pixels: the render mode's smallest and largest side. */
export const SIZE = Object.freeze([16, 4096] as const);
/** Frames per second: the render mode's range. */
export const FPS = Object.freeze([1, 240] as const);
/** Seconds: the latest time `seek` accepts. */
export const MAX_TIME = 3600;

/** A value as a message names it: JSON (`"calm"`, `-1`, `true`), `missing` when absent. */
export function show(value: unknown): string {
  return value === undefined ? "missing" : (JSON.stringify(value) ?? String(value));
}

/** A value as JSON, else as `String()` gives it (`undefined`). */
function json(value: unknown): string {
  return JSON.stringify(value) ?? String(value);
}

// ----- one rule per option (values) -------------------------------------------------------------

/** `neutral` or one of the 14 states. */
export function checkState(value: unknown, shown: string = show(value)): Checked<string> {
  if (typeof value === "string" && CHOICES.includes(value)) return ok(value);
  return refuse("state", shown, `is not one of ${CHOICES.join(", ")}`);
}

/** `expressive` or `control`. */
export function checkCondition(value: unknown, shown: string = show(value)): Checked<Condition> {
  if (typeof value === "string" && (CONDITIONS as readonly string[]).includes(value))
    return ok(value as Condition);
  return refuse("condition", shown, `is not one of ${CONDITIONS.join(", ")}`);
}

/** One of the preset sets (paper2010, respira2026). */
export function checkPresets(value: unknown, shown: string = show(value)): Checked<PresetSet> {
  if (typeof value === "string" && (PRESET_SETS as readonly string[]).includes(value))
    return ok(value as PresetSet);
  return refuse("presets", shown, `is not one of ${PRESET_SETS.join(", ")}`);
}

/** An integer in [0, 2³² − 1] (idle motion's seed). */
export function checkSeed(value: unknown, shown: string = show(value)): Checked<number> {
  if (typeof value === "number" && Number.isInteger(value) && value >= 0 && value <= SEED_MAX)
    return ok(value);
  return refuse("seed", shown, `is not an integer in [0, ${SEED_MAX}]`);
}

/** true or false. */
export function checkBoolean(name: string, value: unknown): Checked<boolean> {
  if (typeof value === "boolean") return ok(value);
  return refuse(name, show(value), "is not true or false");
}

/** A whole number of pixels in [16, 4096] (`width`, `height`). */
export function checkPixels(name: string, value: unknown): Checked<number> {
  if (typeof value === "number" && Number.isInteger(value) && value >= SIZE[0] && value <= SIZE[1])
    return ok(value);
  return refuse(name, show(value), `is not a whole number of pixels in [${SIZE[0]}, ${SIZE[1]}]`);
}

/** Frames per second in [1, 240] (need not be whole). */
export function checkFps(value: unknown): Checked<number> {
  if (typeof value === "number" && Number.isFinite(value) && value >= FPS[0] && value <= FPS[1])
    return ok(value);
  return refuse("fps", show(value), `is not a number of frames per second in [${FPS[0]}, ${FPS[1]}]`);
}

/** A model's URL (a non-empty string), or null/absent: the default avatar. */
export function checkModel(value: unknown): Checked<string | null> {
  if (value === undefined || value === null) return ok(null);
  if (typeof value === "string" && value !== "") return ok(value);
  return refuse("model", show(value), "is not a URL");
}

/** A time in [0, 3600] s (`seek`). */
export function checkTime(value: unknown): Checked<number> {
  if (typeof value === "number" && Number.isFinite(value) && value >= 0 && value <= MAX_TIME)
    return ok(value);
  return refuse("t", json(value), `is not a time in [0, ${MAX_TIME}] s`);
}

// ----- the render mode's options ----------------------------------------------------------------

/** `respiraRender.stage(options)`, checked: idle motion on and seed 0 unless given. */
export interface StageSettings {
  state: string;
  condition: Condition;
  width: number;
  height: number;
  fps: number;
  seed: number;
  idle: boolean;
  /** The model's URL, or null: the default avatar. */
  model: string | null;
  /** The preset set (default paper2010). */
  presets: PresetSet;
}

/** The options `stage()` knows. */
export const STAGE_OPTIONS = Object.freeze([
  "state",
  "condition",
  "width",
  "height",
  "fps",
  "seed",
  "idle",
  "model",
  "presets",
]);

/** `stage()`'s options: the first problem found (unknown options first, then in the order above). */
export function checkStageOptions(options: unknown): Checked<StageSettings> {
  if (typeof options !== "object" || options === null || Array.isArray(options)) {
    return problem(`options: ${JSON.stringify(options)} is not an object`);
  }
  const r = options as Record<string, unknown>;
  for (const k of Object.keys(r)) {
    if (!STAGE_OPTIONS.includes(k))
      return problem(`${k}: unknown option (expected ${STAGE_OPTIONS.join(", ")})`);
  }
  const state = checkState(r.state);
  if (!state.ok) return state;
  const condition = checkCondition(r.condition);
  if (!condition.ok) return condition;
  const width = checkPixels("width", r.width);
  if (!width.ok) return width;
  const height = checkPixels("height", r.height);
  if (!height.ok) return height;
  const fps = checkFps(r.fps);
  if (!fps.ok) return fps;
  const seed = checkSeed(r.seed ?? 0);
  if (!seed.ok) return seed;
  const idle = checkBoolean("idle", r.idle ?? true);
  if (!idle.ok) return idle;
  const model = checkModel(r.model);
  if (!model.ok) return model;
  const presets = checkPresets(r.presets ?? DEFAULT_PRESETS);
  if (!presets.ok) return presets;
  return ok({
    state: state.value,
    condition: condition.value,
    width: width.value,
    height: height.value,
    fps: fps.value,
    seed: seed.value,
    idle: idle.value,
    model: model.value,
    presets: presets.value,
  });
}

/** `frame(options)`, checked: `present` (shown and waited for) or `read` as yuv420p bytes. */
export interface FrameSettings {
  present: boolean;
  read: "yuv420p" | null;
}

/** `frame()`'s options (absent: present the frame). */
export function checkFrameOptions(options: unknown): Checked<FrameSettings> {
  if (options === undefined) return ok({ present: true, read: null });
  if (typeof options !== "object" || options === null || Array.isArray(options)) {
    return refuse("options", json(options), "is not an object");
  }
  const r = options as Record<string, unknown>;
  for (const k of Object.keys(r)) {
    if (k !== "present" && k !== "read") return problem(`${k}: unknown option (expected present, read)`);
  }
  if (r.present !== undefined) {
    const present = checkBoolean("present", r.present);
    if (!present.ok) return present;
  }
  if (r.read !== undefined && r.read !== "yuv420p")
    return refuse("read", JSON.stringify(r.read), 'is not "yuv420p"');
  if (r.read !== undefined && r.present === true) {
    return problem("read and present: true cannot be combined (a read frame is not shown)");
  }
  return ok({
    present: r.read === undefined && r.present !== false,
    read: r.read === undefined ? null : "yuv420p",
  });
}

// ----- URL parameters (text) --------------------------------------------------------------------

/** `mode`: `render` (the render mode) or `live` (the default). */
export function urlMode(text: string): Checked<"render" | "live"> {
  if (text === "render" || text === "live") return ok(text);
  return refuse("mode", show(text), "is not render (or live)");
}

/** `state`. */
export function urlState(text: string): Checked<string> {
  return checkState(text);
}

/** `condition`. */
export function urlCondition(text: string): Checked<Condition> {
  return checkCondition(text);
}

/** `presets`: the render mode's rule, on the text. */
export function urlPresets(text: string): Checked<PresetSet> {
  return checkPresets(text);
}

/** `seed`: the text as a number (`Number()`: `7`, `1e3`, `0x10`), then the render mode's rule. */
export function urlSeed(text: string): Checked<number> {
  return checkSeed(Number(text), show(text));
}

/** An on/off parameter (`idle`, `plot`, `stats`): `1` or `true`, `0` or `false`. */
export function urlFlag(name: string, text: string): Checked<boolean> {
  if (text === "1" || text === "true") return ok(true);
  if (text === "0" || text === "false") return ok(false);
  return refuse(name, show(text), "is not 1 or 0");
}

/** A number (`rate`, `balance`): finite, not blank; its range is the runtime's to check. */
export function urlNumber(name: string, text: string): Checked<number> {
  const n = Number(text);
  if (text.trim() === "" || !Number.isFinite(n)) return refuse(name, show(text), "is not a number");
  return ok(n);
}

/** `depth`: two numbers `low,high`; the runtime checks them (finite, in [0, 1], rising). */
export function urlDepth(text: string): Checked<[number, number]> {
  const parts = text.split(",");
  if (parts.length !== 2) return refuse("depth", show(text), 'is not "low,high"');
  const [low, high] = parts.map(Number);
  return ok([low, high]);
}

/** The live viewer's URL parameters, read: null where absent. */
export interface LiveUrl {
  mode: Checked<"render" | "live"> | null;
  state: Checked<string> | null;
  condition: Checked<Condition> | null;
  idle: Checked<boolean> | null;
  plot: Checked<boolean> | null;
  /** `stats`: the frame timing line. */
  stats: Checked<boolean> | null;
  seed: Checked<number> | null;
  rate: Checked<number> | null;
  depth: Checked<[number, number]> | null;
  balance: Checked<number> | null;
  /** `model`: a URL to load after the default avatar (an empty one is none). */
  model: string | null;
  /** `connect` and `id`: the breathing comes from `respira serve` (connect.ts). */
  connect: Checked<ConnectTarget> | null;
  /** `presets`: the preset set the stimuli come from. */
  presets: Checked<PresetSet> | null;
}

/** Read the live viewer's URL parameters (`location.search`). */
export function readLiveUrl(params: URLSearchParams): LiveUrl {
  const read = <T>(name: string, f: (text: string) => Checked<T>): Checked<T> | null => {
    const text = params.get(name);
    return text === null ? null : f(text);
  };
  return {
    mode: read("mode", urlMode),
    state: read("state", urlState),
    condition: read("condition", urlCondition),
    idle: read("idle", (t) => urlFlag("idle", t)),
    plot: read("plot", (t) => urlFlag("plot", t)),
    stats: read("stats", (t) => urlFlag("stats", t)),
    seed: read("seed", urlSeed),
    rate: read("rate", (t) => urlNumber("rate", t)),
    depth: read("depth", urlDepth),
    balance: read("balance", (t) => urlNumber("balance", t)),
    model: params.get("model") || null,
    connect: read("connect", (t) => checkConnect(t, params.get("id"))),
    presets: read("presets", urlPresets),
  };
}
