/**
 * Idle motion (the study's: "blinking and very subtle movement of the neck, spine, arms and
 * fingers"), a pure function of (seed, t): nothing is stepped or stored, so the render mode can
 * seek anywhere and the same seed always gives the same motion.
 *
 * - Sway: each joint angle is a sum of three sines whose frequencies (0.06–0.33 Hz) and phases
 *   come from the seeded hash of the TypeScript runtime (`noise`, spec/MODEL.md §8), with
 *   amplitudes of a few hundredths of a degree (spine, chest, arms) to half a degree (neck, head)
 *   and 1.5° (fingers): {@link AMPLITUDE}.
 * - Blinks: time is cut into slots of {@link BLINK_SLOT} s; each slot has one blink at a seeded
 *   offset (so blinks come every 1.2–6 s, about 17 a minute), closing in 0.07 s, closed 0.05 s,
 *   opening in 0.16 s; one slot in five adds a second blink 0.35 s later.
 * - Pauses ({@link IdleClock}): the sway can be evaluated on a warped clock τ(t) instead of t, whose
 *   speed dτ/dt eases from 1 to 0 over {@link EASE} s before an interval, is 0 inside it and eases
 *   back to 1 over {@link EASE} s after it (smoothstep speeds; τ is their closed-form integral).
 *   So the body holds still during the interval with no jump at either end, and τ is still a pure
 *   function of t: seeking anywhere gives the same pose. Blinks always run on t. The staging
 *   pauses the sway while a state's `still` layers play (staging.ts).
 */

import { noise } from "respira";

const DEG = Math.PI / 180;
/** Seconds per blink slot. */
export const BLINK_SLOT = 3.6;
const CLOSE = 0.07;
const SHUT = 0.05;
const OPEN = 0.16;
const BLINK = CLOSE + SHUT + OPEN;

/** Model-space rotation angles (radians) about +X (forward bend), +Y (turn left), +Z (lean). */
export type Angles = [number, number, number];

/** The idle pose at one instant: joint rotations in model space and the eyelids' closure. */
export interface IdlePose {
  spine: Angles;
  chest: Angles;
  neck: Angles;
  head: Angles;
  upperArmL: Angles;
  upperArmR: Angles;
  lowerArmL: Angles;
  lowerArmR: Angles;
  /** Finger curl (radians, + = flexion). */
  fingersL: number;
  fingersR: number;
  /** Eyelid closure in [0, 1]. */
  blink: number;
}

/**
 * Amplitudes (degrees) per channel: [x, y, z]. Calibrated on the rendered frames
 * (docs/rendering.md, "Idle motion"): the torso and the arms sway by a fraction of what the
 * breathing moves their outlines, so that a video's main motion in the chest region is its
 * breathing; the neck and head (above the chest) a little more.
 */
const AMPLITUDE: Record<string, Angles> = {
  spine: [0.04, 0.035, 0.03],
  chest: [0.03, 0.03, 0.025],
  neck: [0.35, 0.55, 0.25],
  head: [0.3, 0.45, 0.2],
  upperArmL: [0.06, 0.025, 0.04],
  upperArmR: [0.06, 0.025, 0.04],
  lowerArmL: [0.08, 0.0, 0.0],
  lowerArmR: [0.08, 0.0, 0.0],
};
const FINGERS = 1.5; // degrees
const CHANNELS = Object.keys(AMPLITUDE);

function u01(seed: number, a: number, b: number, c: number): number {
  return (noise(seed, a, b, c) + 1) / 2; // [0, 1)
}

/** Σ of three seeded sines, normalised to peak ≈ 1. */
function sway(seed: number, channel: number, t: number): number {
  let s = 0;
  for (let k = 0; k < 3; k++) {
    const f = 0.06 + 0.27 * u01(seed, 100 + channel, k, 0); // Hz
    const phase = 2 * Math.PI * u01(seed, 100 + channel, k, 1);
    s += Math.sin(2 * Math.PI * f * t + phase) / (k + 1);
  }
  return s / 1.8333; // 1 + 1/2 + 1/3
}

function angles(seed: number, index: number, amplitude: Angles, t: number, out: Angles): Angles {
  out[0] = amplitude[0] ? amplitude[0] * DEG * sway(seed, index * 3, t) : 0;
  out[1] = amplitude[1] ? amplitude[1] * DEG * sway(seed, index * 3 + 1, t) : 0;
  out[2] = amplitude[2] ? amplitude[2] * DEG * sway(seed, index * 3 + 2, t) : 0;
  return out;
}

function lid(x: number): number {
  if (x < 0 || x >= BLINK) return 0;
  if (x < CLOSE) return x / CLOSE;
  if (x < CLOSE + SHUT) return 1;
  const a = (x - CLOSE - SHUT) / OPEN;
  return 1 - a * a * (3 - 2 * a);
}

/** Eyelid closure at t for this seed (0 open, 1 shut). */
export function blinkAt(seed: number, t: number): number {
  if (!(t >= 0)) return 0;
  const slot = Math.floor(t / BLINK_SLOT);
  let w = 0;
  for (let j = slot - 1; j <= slot; j++) {
    // a blink late in the previous slot may still be on
    if (j < 0) continue;
    const start = j * BLINK_SLOT + 0.3 + 2.9 * u01(seed, 1000, j, 0);
    w = Math.max(w, lid(t - start));
    if (u01(seed, 1000, j, 1) < 0.2) w = Math.max(w, lid(t - start - 0.35));
  }
  return w;
}

/** A fresh pose object (all zeros). */
export function restPose(): IdlePose {
  return {
    spine: [0, 0, 0],
    chest: [0, 0, 0],
    neck: [0, 0, 0],
    head: [0, 0, 0],
    upperArmL: [0, 0, 0],
    upperArmR: [0, 0, 0],
    lowerArmL: [0, 0, 0],
    lowerArmR: [0, 0, 0],
    fingersL: 0,
    fingersR: 0,
    blink: 0,
  };
}

/**
 * The idle pose of `seed` at time `t` (seconds), written into `out`: the sway (joints and fingers)
 * at `swayTime` (an {@link IdleClock}'s τ(t); default t), the blinks at `t`.
 */
export function idlePose(
  seed: number,
  t: number,
  out: IdlePose = restPose(),
  swayTime: number = t,
): IdlePose {
  const u = swayTime;
  for (let i = 0; i < CHANNELS.length; i++) {
    const name = CHANNELS[i] as keyof typeof AMPLITUDE;
    angles(seed, i, AMPLITUDE[name], u, (out as unknown as Record<string, Angles>)[name]);
  }
  // arms swing a little together with the spine's lean, fingers curl slowly
  out.fingersL = FINGERS * DEG * (0.6 + 0.4 * sway(seed, 90, u));
  out.fingersR = FINGERS * DEG * (0.6 + 0.4 * sway(seed, 91, u));
  out.blink = blinkAt(seed, t);
  return out;
}

/** Seconds the idle clock takes to stop before a pause and to start again after it. */
export const EASE = 0.2;

/** ∫₀ˣ smoothstep(u) du = x³ − x⁴/2, for x ∈ [0, 1]. */
function ramp(x: number): number {
  return x * x * x - (x * x * x * x) / 2;
}

/** A pause of the idle clock: its speed is 0 on [start, end] (`end` may be Infinity). */
export type Pause = readonly [start: number, end: number];

/**
 * The idle motion's clock with pauses: τ(t), a pure function of t. Its speed dτ/dt is 1 away from
 * the pauses; over the {@link EASE} s before a pause it falls as 1 − smoothstep to 0, stays 0 from
 * the pause's start to its end, and over the {@link EASE} s after it rises as smoothstep back to 1.
 * τ is the closed-form integral of that speed (each pause loses its length plus EASE seconds), so
 * it is continuous, monotone and smooth (its speed is C¹). Pauses closer than 2·EASE s (their ramps
 * would meet) are merged into one; empty ones (end ≤ start) are dropped.
 */
export class IdleClock {
  /** The pauses, sorted and merged. */
  readonly pauses: readonly Pause[];
  /** The time lost before each pause (the sum over the earlier ones). */
  private readonly lost: readonly number[];

  constructor(
    pauses: readonly Pause[] = [],
    readonly ease: number = EASE,
  ) {
    const sorted = pauses
      .filter(([a, b]) => Number.isFinite(a) && b > a)
      .map(([a, b]) => [a, b] as [number, number])
      .sort((x, y) => x[0] - y[0]);
    const merged: [number, number][] = [];
    for (const p of sorted) {
      const last = merged[merged.length - 1];
      if (last && p[0] - last[1] < 2 * ease - 1e-9) last[1] = Math.max(last[1], p[1]);
      else merged.push(p);
    }
    this.pauses = Object.freeze(merged.map((p) => Object.freeze(p) as Pause));
    const lost: number[] = [];
    let sum = 0;
    for (const [a, b] of merged) {
      lost.push(sum);
      sum += b - a + ease;
    }
    this.lost = Object.freeze(lost);
  }

  /** τ(t): the idle motion's time at stimulus time t. */
  at(t: number): number {
    const r = this.ease;
    let lost = 0;
    for (let i = 0; i < this.pauses.length; i++) {
      const [a, b] = this.pauses[i];
      lost = this.lost[i];
      if (t <= a - r) return t - lost;
      if (t < a) return t - lost - r * ramp((t - (a - r)) / r);
      if (t <= b) return a - r / 2 - lost; // still: exactly the same τ all through the pause
      if (t < b + r) return a - r / 2 - lost + r * ramp((t - b) / r);
      lost += b - a + r;
    }
    return t - lost;
  }

  /**
   * This clock up to `t`, then `pauses` (absolute times) instead of its pauses that had not begun
   * easing in by `t` — the live viewer's replayed event. τ is unchanged up to t (so the pose does
   * not jump). A new pause starts EASE s after `t` at the earliest (its easing starts at t); one
   * that would start while a pause of this clock is easing out waits until that has ended and
   * then eases in; one overlapping a pause under way extends it.
   */
  replan(t: number, pauses: readonly Pause[]): IdleClock {
    const r = this.ease;
    const kept: Pause[] = [];
    let earliest = t + r;
    for (const [a, b] of this.pauses) {
      if (a - r >= t) continue; // not begun by t: replaced
      kept.push([a, b]);
      if (t > b) earliest = Math.max(earliest, b + 2 * r);
    }
    const later = pauses.map(([a, b]) => [Math.max(a, earliest), b] as const);
    return new IdleClock([...kept, ...later], r);
  }

  /** dτ/dt at t, in [0, 1]. */
  speed(t: number): number {
    const r = this.ease;
    for (const [a, b] of this.pauses) {
      if (t <= a - r) return 1;
      if (t < a) {
        const x = (t - (a - r)) / r;
        return 1 - x * x * (3 - 2 * x);
      }
      if (t <= b) return 0;
      if (t < b + r) {
        const x = (t - b) / r;
        return x * x * (3 - 2 * x);
      }
    }
    return 1;
  }
}
