/**
 * The study's staging of one stimulus (spec/study.json, the paper's Study → Conditions): the
 * breather playing the condition's pattern, the eliciting event at `event_time`
 * (`setPattern(event, "immediate")` in the expressive condition), the facial display with its
 * timing, the startle's head pull, and idle motion — everything a function of the stimulus
 * time, advanced only by {@link Performance.advanceTo}.
 *
 * Face timing (`face.timing` in study.json):
 * - `constant`: the preset at its weight for the whole video;
 * - `event`: neutral until the event, then in over {@link ONSET} s (startle 0.15, surprise 0.25,
 *   disgust 0.5) and held;
 * - `gesture`: the gesture's own timing, read off its layer in affects.json (not off the
 *   breather, so the control video, which breathes neutrally, shows the same face at the same
 *   times): in with the gesture's inspiration, held through its pause (and, for laughter, through
 *   the chuckles), out over its expiration plus {@link RELEASE} s. The chuckles of laughter also
 *   pulse the jaw and nod the head, one pulse per short drop (≤ 0.16 s) of the laugh's keyframes:
 *   read off the laugh of the stimulus's preset set (paper2010: seven 0.1 s drops 0.25 s apart;
 *   respira2026: nine 0.08 s drops 1/4.6 s apart).
 *
 * The startle's head pull ("quickly pull the neck backwards", with the gasp) follows the startle
 * gesture's timing from the event, in both conditions (it is part of the display, not of the
 * respiration): neck 9° and head 6° backwards, in over the 0.25 s gasp, held through the 1 s
 * suspension, out over the expiration plus 1.2 s. The neck only, as the paper says: an earlier
 * 1.5° of the chest moved the shoulders and the chest's outline by ≈ 8 px at 960×720, more than
 * the breath itself, so the startle videos' own breathing was hidden (issue 16, docs/rendering.md).
 *
 * A gesture pushed from the panel (live mode) brings its face too: at each
 * `inspiration_onset` of a layer named after a gesture, a gesture face starts then.
 *
 * Idle pause (the state's `still`, respira2026's surprise and disgust): in the expressive
 * condition, while a layer named there plays (is the top of the breather's stack), the idle
 * sway — spine, chest, neck, head, arms, fingers — holds still; blinks go on. The paper's
 * discussion suspects that the idle motion of the spine and arms hid the breath suspension of
 * surprise (and boredom); so the pause is part of showing the suspension. The sway runs on an
 * {@link IdleClock} whose pauses are those layers' intervals in the expressive timeline, found
 * once at construction by playing the stimulus on a scratch breather ({@link stillPauses}): the
 * pose stays a pure function of (seed, t), with 0.2 s of easing before and after each pause.
 * The control condition keeps its idle motion: it breathes neutrally, so there is no suspension
 * for the idle motion to hide, and its sway is as in the paper's control videos (docs/render-mode.md).
 */

import { Breather, IMMEDIATE, type Event, type Layer, type Pattern, type Transition } from "respira";
import { BreathBinding } from "respira/three";

import type { Character } from "./character.js";
import { FaceDriver } from "./character.js";
import { IdleClock, blinkAt, idlePose, restPose, type Angles, type IdlePose, type Pause } from "./idle.js";
import {
  FACE_UNITS,
  GESTURE_FACE,
  activePresets,
  gestureLayer,
  stimulus,
  type Condition,
  type PresetSet,
  type Stimulus,
} from "./presets.js";
import type { Role } from "./rig.js";

const DEG = Math.PI / 180;
/** Seconds a face takes to come in at the event. */
export const ONSET: Readonly<Record<string, number>> = Object.freeze({
  startle: 0.15,
  surprise: 0.25,
  disgust: 0.5,
});
const DEFAULT_ONSET = 0.3;
/** Seconds a gesture's face takes to go after its expiration. */
export const RELEASE: Readonly<Record<string, number>> = Object.freeze({
  sigh: 0.4,
  yawn: 0.3,
  laugh: 0.5,
  startle: 1.2,
});
const PULL: Readonly<Partial<Record<Role, number>>> = Object.freeze({
  neck: -9 * DEG,
  head: -6 * DEG,
});
const NOD: Readonly<Partial<Record<Role, number>>> = Object.freeze({
  neck: 1.0 * DEG,
  head: 1.2 * DEG,
  chest: 0.4 * DEG,
});
const BLINK_L = FACE_UNITS.indexOf("eyeBlinkLeft");
const BLINK_R = FACE_UNITS.indexOf("eyeBlinkRight");
const JAW = FACE_UNITS.indexOf("jawOpen");

/** A gesture's timing, read off its first layer (an absolute keyframe or spline cycle). */
export class GestureTiming {
  /** Seconds: end of the rise (the inspiration peak), end of the hold, length of the fall. */
  readonly rise: number;
  readonly hold: number;
  readonly fall: number;
  /** Chuckles: [start, end] seconds of each short drop (laughter). */
  readonly pulses: readonly (readonly [number, number])[];
  private readonly T: number;
  private readonly p1: number;

  constructor(
    readonly layer: Layer,
    release: number,
  ) {
    const c = layer.cycle;
    const T = c.length ?? 60 / layer.rate;
    this.T = T;
    this.p1 = c.postInspiratoryPause;
    const pulses: [number, number][] = [];
    for (let k = c.peakIndex; k + 1 < c.taus.length; k++) {
      const a = c.taus[k] * T + this.p1,
        b = c.taus[k + 1] * T + this.p1;
      if (c.shape[k + 1] < c.shape[k] && b - a <= 0.16 && k + 2 < c.taus.length) pulses.push([a, b]);
    }
    this.pulses = pulses;
    this.rise = T * c.peak;
    this.hold = Math.max(this.rise + this.p1, pulses.length ? pulses[pulses.length - 1][1] : 0);
    this.fall = Math.max(0.05, T + this.p1 + c.postExpiratoryPause - this.hold + release);
  }

  /** The face's strength x seconds after the gesture started, in [0, 1]. */
  envelope(x: number): number {
    if (!(x > 0)) return 0;
    if (x < this.rise) return this.layer.cycle.value(x / this.T);
    if (x <= this.hold) return 1;
    const a = (x - this.hold) / this.fall;
    return a >= 1 ? 0 : 1 - a * a * (3 - 2 * a);
  }

  /** The chuckle pulse at x, in [0, 1] (0 outside the chuckles). */
  pulse(x: number): number {
    for (const [a, b] of this.pulses) if (x >= a && x < b) return Math.sin((Math.PI * (x - a)) / (b - a));
    return 0;
  }
}

/** Gesture timings, per layer (each preset set has its own gesture layers). */
const timings = new WeakMap<Layer, GestureTiming>();
/** The timing of `gesture` as preset set `presets` defines it, or null. */
export function timing(gesture: string, presets: PresetSet = activePresets()): GestureTiming | null {
  const layer = gestureLayer(gesture, presets);
  if (!layer) return null;
  let found = timings.get(layer);
  if (!found) timings.set(layer, (found = new GestureTiming(layer, RELEASE[gesture] ?? 0.4)));
  return found;
}

/** Seconds of a scan with no end in sight (a still layer that never ends is paused for ever). */
const SCAN_STEP = 3600;

/**
 * The intervals [start, end] during which a layer named in `still` plays (is the top of the
 * stack) when `pattern` plays from 0 and, if given, `event` replaces it (`set_pattern(event,
 * "immediate")`) at `eventTime`, up to `until` seconds — what a Performance of the expressive
 * condition plays. Found by playing a scratch breather (seeded as the Performance's) and following
 * its layer_pushed and layer_popped events: exact times, no sampling. A layer still playing at
 * `until` gives an interval ending at Infinity.
 */
export function stillPauses(
  still: readonly string[],
  pattern: Pattern,
  event: Pattern | null,
  eventTime: number | null,
  until: number,
  seed = 0,
): Pause[] {
  const names = new Set(still);
  if (names.size === 0) return [];
  const b = new Breather(pattern, { seed });
  const stack = [...b.layers].reverse(); // bottom first, as the breather's own
  b.drainEvents();
  const out: [number, number][] = [];
  let open: number | null = null;
  const at = (t: number) => {
    const on = names.has(stack[stack.length - 1]);
    if (on && open === null) open = t;
    else if (!on && open !== null) {
      out.push([open, t]);
      open = null;
    }
  };
  const follow = () => {
    const events = b.drainEvents();
    for (let i = 0; i < events.length; i++) {
      const ev = events[i];
      if (ev.type === "layer_pushed") stack.push(ev.layer);
      else if (ev.type === "layer_popped") {
        const k = stack.lastIndexOf(ev.layer);
        if (k >= 0) stack.splice(k, 1);
      }
      if (i + 1 === events.length || events[i + 1].time !== ev.time) at(ev.time); // after all at ev.time
    }
    const real = [...b.layers].reverse();
    if (real.join("\n") !== stack.join("\n")) {
      stack.splice(0, stack.length, ...real); // (only a pop of a same-named lower layer could do this)
      at(b.time);
    }
  };
  at(0);
  const run = (to: number) => {
    while (b.time < to) {
      b.update(Math.min(SCAN_STEP, to - b.time));
      follow();
    }
  };
  if (event !== null && eventTime !== null && eventTime <= until) {
    run(eventTime);
    b.setPattern(event, IMMEDIATE);
    follow();
  }
  run(until);
  if (open !== null) out.push([open, Infinity]);
  return out;
}

/** A preset as flat [unit index, weight, …] pairs (cached per preset table). */
const compiledPresets = new WeakMap<object, Map<string, Float32Array>>();
function compiled(presets: Record<string, Record<string, number>>, name: string): Float32Array {
  let table = compiledPresets.get(presets);
  if (!table) compiledPresets.set(presets, (table = new Map()));
  let p = table.get(name);
  if (!p) {
    const pairs: number[] = [];
    for (const [unit, w] of Object.entries(presets[name] ?? {})) {
      const i = FACE_UNITS.indexOf(unit);
      if (i >= 0 && typeof w === "number" && Number.isFinite(w)) pairs.push(i, Math.min(1, Math.max(0, w)));
    }
    table.set(name, (p = new Float32Array(pairs)));
  }
  return p;
}

/** One facial display on the timeline. */
interface Track {
  preset: string;
  weight: number;
  /** Seconds: when it starts (0 for constant faces). */
  start: number;
  kind: "constant" | "event" | "gesture";
  gesture: GestureTiming | null;
  /** The gesture name, for de-duplication of gesture faces. */
  name: string;
}

/** Options of {@link Performance}. */
export interface PerformanceOptions {
  /** 32-bit unsigned integer for idle motion (and the breather's irregularity); default 0. */
  seed?: number;
  /** Idle motion on (default true). */
  idle?: boolean;
  /** The preset set (default: the one in use, presets.ts's `activePresets()`). */
  presets?: PresetSet;
}

/** A breather event or the stimulus' eliciting event, for the plot. */
export interface Mark {
  time: number;
  type: string;
  layer: string;
}

/** One stimulus played on one character. */
export class Performance {
  readonly stimulus: Stimulus;
  readonly condition: Condition;
  readonly seed: number;
  /** The preset set the stimulus comes from. */
  readonly presets: PresetSet;
  idle: boolean;
  /**
   * The idle sway's clock: paused while the state's `still` layers play (expressive condition;
   * none in the control condition or in paper2010). Replaced (the past kept) when the event is
   * replayed live.
   */
  clock: IdleClock;
  readonly breather: Breather;
  private _time = 0;
  private _eventDone = false;
  private _eventAt: number | null;
  private readonly tracks: Track[] = [];
  private readonly pulls: number[] = [];
  /** Events since the last {@link Performance.takeMarks}, bounded. */
  private marks: Mark[] = [];
  private readonly units = new Float32Array(FACE_UNITS.length);
  private readonly mix: Record<string, number> = {};
  private readonly pose: IdlePose = restPose();
  private readonly angles: Record<Role, Angles> = {
    spine: [0, 0, 0],
    chest: [0, 0, 0],
    neck: [0, 0, 0],
    head: [0, 0, 0],
    upperArmL: [0, 0, 0],
    upperArmR: [0, 0, 0],
    lowerArmL: [0, 0, 0],
    lowerArmR: [0, 0, 0],
  };

  constructor(state: string, condition: Condition, options: PerformanceOptions = {}) {
    this.presets = options.presets ?? activePresets();
    this.stimulus = stimulus(state, this.presets);
    this.condition = condition;
    this.seed = options.seed ?? 0;
    this.idle = options.idle ?? true;
    const s = this.stimulus;
    const pattern: Pattern =
      condition === "expressive" ? s.pattern : stimulus("neutral", this.presets).pattern;
    this.breather = new Breather(pattern, { seed: this.seed });
    this.clock = new IdleClock(
      condition === "expressive"
        ? stillPauses(s.still, s.pattern, s.event, s.eventTime, s.duration, this.seed)
        : [],
    );
    this._eventAt = s.eventTime;
    const face = s.face;
    if (face.timing === "gesture" && s.gesture) {
      this.addTrack({
        preset: face.preset,
        weight: face.weight,
        start: 0,
        kind: "gesture",
        gesture: timing(s.gesture, this.presets),
        name: s.gesture,
      });
    } else if (face.timing === "event") {
      if (s.eventTime !== null)
        this.addTrack({
          preset: face.preset,
          weight: face.weight,
          start: s.eventTime,
          kind: "event",
          gesture: null,
          name: "",
        });
    } else {
      this.addTrack({
        preset: face.preset,
        weight: face.weight,
        start: 0,
        kind: "constant",
        gesture: null,
        name: "",
      });
    }
    if (s.name === "startle" && s.eventTime !== null) this.pulls.push(s.eventTime);
    this.drain();
  }

  /** Seconds since the start of the stimulus. */
  get time(): number {
    return this._time;
  }

  /** When the eliciting event happens (or happened last), or null. */
  get eventTime(): number | null {
    return this._eventAt;
  }

  private addTrack(t: Track): void {
    if (
      t.kind === "gesture" &&
      this.tracks.some((o) => o.kind === "gesture" && o.name === t.name && Math.abs(o.start - t.start) < 1e-6)
    )
      return;
    this.tracks.push(t);
  }

  /**
   * Advance to stimulus time `t` (≥ the current time) in one breather update, splitting it at
   * the eliciting event so that the event happens at exactly `event_time`.
   */
  advanceTo(t: number): void {
    if (!(t >= this._time)) throw new Error(`advanceTo: ${t} is before the current time ${this._time}`);
    const e = this._eventAt;
    if (!this._eventDone && e !== null && e <= t) {
      this.breather.update(Math.max(0, e - this.breather.time));
      this._eventDone = true;
      if (this.condition === "expressive" && this.stimulus.event)
        this.breather.setPattern(this.stimulus.event, IMMEDIATE);
      this.marks.push({ time: e, type: "event", layer: this.stimulus.name });
    }
    this.breather.update(Math.max(0, t - this.breather.time));
    this._time = t;
    this.drain();
  }

  /** The eliciting event now (live mode's "replay the event"): the face and the breathing react again. */
  triggerEvent(): void {
    const s = this.stimulus;
    const t = this._time;
    this._eventAt = t;
    this._eventDone = true;
    if (this.condition === "expressive" && s.event) {
      this.breather.setPattern(s.event, IMMEDIATE);
      // the event's still layers from now on (as a scratch breather plays the event from 0)
      const pauses = stillPauses(s.still, s.event, null, null, s.duration, this.seed);
      this.clock = this.clock.replan(
        t,
        pauses.map(([a, b]) => [t + a, t + b] as const),
      );
    }
    for (let i = this.tracks.length - 1; i >= 0; i--)
      if (this.tracks[i].kind === "event") this.tracks.splice(i, 1);
    if (s.face.timing === "event")
      this.addTrack({
        preset: s.face.preset,
        weight: s.face.weight,
        start: t,
        kind: "event",
        gesture: null,
        name: "",
      });
    if (s.name === "startle") this.pulls.push(t);
    this.marks.push({ time: t, type: "event", layer: s.name });
    this.drain();
  }

  /** Run a breather command (live mode), then collect its events. */
  command(f: (b: Breather) => void): void {
    f(this.breather);
    this.drain();
  }

  private drain(): void {
    for (const ev of this.breather.drainEvents() as Event[]) {
      if (ev.type === "inspiration_onset" && GESTURE_FACE[ev.layer] && ev.time > 0) {
        const g = timing(ev.layer, this.presets);
        const already = this.tracks.some(
          (o) =>
            o.kind === "event" && o.preset === GESTURE_FACE[ev.layer] && Math.abs(o.start - ev.time) < 1e-6,
        );
        if (g && !already)
          this.addTrack({
            preset: GESTURE_FACE[ev.layer],
            weight: 1,
            start: ev.time,
            kind: "gesture",
            gesture: g,
            name: ev.layer,
          });
        if (ev.layer === "startle" && !this.pulls.some((p) => Math.abs(p - ev.time) < 1e-6))
          this.pulls.push(ev.time);
      }
      this.marks.push({ time: ev.time, type: ev.type, layer: ev.layer });
    }
    if (this.marks.length > 2048) this.marks = this.marks.slice(-1024);
    // forget faces long over (live mode runs for hours)
    for (let i = this.tracks.length - 1; i >= 0; i--) {
      const tr = this.tracks[i];
      if (tr.kind === "gesture" && tr.gesture && this._time - tr.start > 120) this.tracks.splice(i, 1);
    }
  }

  /** Events (breather events and the eliciting event) since the last call. */
  takeMarks(): Mark[] {
    const m = this.marks;
    this.marks = [];
    return m;
  }

  /** Respiratory volume now. */
  volume(): number {
    return this.breather.volume();
  }

  /** The facial display now: weights per FACE_UNITS index (idle blinks included). */
  face(presets: Record<string, Record<string, number>>): {
    units: Float32Array;
    mix: Record<string, number>;
    blink: number;
  } {
    const t = this._time;
    const units = this.units;
    units.fill(0);
    for (const k of Object.keys(this.mix)) delete this.mix[k];
    for (const tr of this.tracks) {
      let s: number;
      let pulse = 0;
      if (tr.kind === "constant") s = 1;
      else if (tr.kind === "event") {
        const x = (t - tr.start) / (ONSET[tr.preset] ?? DEFAULT_ONSET);
        s = x <= 0 ? 0 : x >= 1 ? 1 : x * x * (3 - 2 * x);
      } else {
        s = tr.gesture ? tr.gesture.envelope(t - tr.start) : 0;
        pulse = tr.gesture ? tr.gesture.pulse(t - tr.start) : 0;
      }
      s *= tr.weight;
      if (s <= 0) continue;
      this.mix[tr.preset] = (this.mix[tr.preset] ?? 0) + s;
      const p = compiled(presets, tr.preset);
      const jaw = tr.gesture?.pulses.length ? 0.55 + 0.45 * pulse : 1;
      for (let k = 0; k < p.length; k += 2) units[p[k]] += p[k + 1] * s * (p[k] === JAW ? jaw : 1);
    }
    for (let i = 0; i < units.length; i++) units[i] = Math.min(1, Math.max(0, units[i]));
    const blink = this.idle ? blinkAt(this.seed, t) : 0;
    if (blink > 0) {
      units[BLINK_L] = Math.max(units[BLINK_L], blink);
      units[BLINK_R] = Math.max(units[BLINK_R], blink);
    }
    return { units, mix: this.mix, blink };
  }

  /** Joint angles now: idle motion, the startle's head pull, laughter's nods. */
  joints(): { angles: Record<Role, Angles>; fingersL: number; fingersR: number } {
    const t = this._time;
    const a = this.angles;
    let fingersL = 0,
      fingersR = 0;
    if (this.idle) {
      const p = idlePose(this.seed, t, this.pose, this.clock.at(t));
      for (const role of Object.keys(a) as Role[]) {
        const src = p[role];
        a[role][0] = src[0];
        a[role][1] = src[1];
        a[role][2] = src[2];
      }
      fingersL = p.fingersL;
      fingersR = p.fingersR;
    } else {
      for (const role of Object.keys(a) as Role[]) a[role][0] = a[role][1] = a[role][2] = 0;
    }
    const startle = timing("startle", this.presets);
    for (const at of this.pulls) {
      const e = startle ? startle.envelope(t - at) : 0;
      if (e > 0) for (const [role, deg] of Object.entries(PULL)) a[role as Role][0] += (deg as number) * e;
    }
    for (const tr of this.tracks) {
      if (!tr.gesture?.pulses.length) continue;
      const p = tr.gesture.pulse(t - tr.start) * tr.weight;
      if (p > 0) for (const [role, deg] of Object.entries(NOD)) a[role as Role][0] += (deg as number) * p;
    }
    return { angles: a, fingersL, fingersR };
  }

  private binding: BreathBinding | null = null;
  private bound: Character | null = null;

  /** The breathing only: the breather's weights into the character's breathing targets. */
  applyBreathing(character: Character): void {
    if (this.binding === null || this.bound !== character) {
      this.binding = new BreathBinding(this.breather, character.breathing);
      this.bound = character;
    }
    this.binding.apply();
  }

  /** Write the breathing, the face and the joints into a character's meshes and bones. */
  applyTo(character: Character, driver: FaceDriver): void {
    this.applyBreathing(character);
    this.applyDisplay(character, driver);
  }

  /** The face and the joints (everything but the breathing). */
  applyDisplay(character: Character, driver: FaceDriver): void {
    const f = this.face(character.presets);
    driver.apply(f.units, f.mix, f.blink);
    const j = this.joints();
    const rig = character.rig;
    for (const role of Object.keys(j.angles) as Role[]) rig.set(role, j.angles[role]);
    rig.curl(j.fingersL, j.fingersR);
  }
}

export type { Transition };
