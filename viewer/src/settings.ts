/**
 * The live viewer's settings: what the panel edits and the URL parameters set (the stimulus, the
 * breathing commands' values, the layer to push, the view), with their defaults.
 */

import { AT_CYCLE_END, type Transition } from "respira";

import { DEFAULT_PRESETS, type Condition, type PresetSet } from "./presets.js";

/** The cycle kinds the panel offers for a custom pattern. */
export const KINDS = Object.freeze(["linear", "sine", "keyframe", "spline"] as const);
export type Kind = (typeof KINDS)[number];

export interface Settings {
  /** The preset set the stimuli come from (paper2010 | respira2026). */
  presets: PresetSet;
  /** The stimulus: `neutral` or one of the 14 states, its condition, idle motion and its seed. */
  state: string;
  condition: Condition;
  idle: boolean;
  seed: number;
  /** How the breathing commands take effect. */
  transition: Transition;
  /** The breathing: rate (breaths/min), depth (volume, low < high), balance (thoracic share). */
  rate: number;
  low: number;
  high: number;
  balance: number;
  /** A custom pattern: cycle kind, I:E ratio, irregularity. */
  kind: Kind;
  ie: number;
  irregularity: number;
  /** The layer to push (commands.ts's choices), its repetitions, or for ever. */
  layer: string;
  repeat: number;
  forever: boolean;
  /** The view: the live plot, the frame timing line. */
  plot: boolean;
  timing: boolean;
}

export function defaultSettings(): Settings {
  return {
    presets: DEFAULT_PRESETS,
    state: "neutral",
    condition: "expressive",
    idle: true,
    seed: 0,
    transition: AT_CYCLE_END,
    rate: 15,
    low: 0.05,
    high: 0.25,
    balance: 0.5,
    kind: "linear",
    ie: 1,
    irregularity: 0,
    layer: "sigh",
    repeat: 1,
    forever: false,
    plot: true,
    timing: false,
  };
}
