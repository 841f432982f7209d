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

/** The idle pose of `seed` at time `t` (seconds), written into `out`. */
export function idlePose(seed: number, t: number, out: IdlePose = restPose()): IdlePose {
  for (let i = 0; i < CHANNELS.length; i++) {
    const name = CHANNELS[i] as keyof typeof AMPLITUDE;
    angles(seed, i, AMPLITUDE[name], t, (out as unknown as Record<string, Angles>)[name]);
  }
  // arms swing a little together with the spine's lean, fingers curl slowly
  out.fingersL = FINGERS * DEG * (0.6 + 0.4 * sway(seed, 90, t));
  out.fingersR = FINGERS * DEG * (0.6 + 0.4 * sway(seed, 91, t));
  out.blink = blinkAt(seed, t);
  return out;
}
