/**
 * The idle pause (issue 17, respira2026's surprise and disgust): the idle clock τ(t) — continuous,
 * monotone, speed 0 inside a pause and 1 far from it, no step at 1/240 s — and the staging that
 * uses it: the Performance's pauses come from the stimulus itself (the suspension at
 * [event_time, event_time + 1 s] in the expressive condition of respira2026 only), the pose holds
 * still there while blinks go on, and a live replay of the event keeps the past. Also the laugh's
 * jaw pulses, read off the laugh of the stimulus's preset set.
 */

import { STATES } from "respira";
import { describe, expect, it } from "vitest";

import { EASE, IdleClock, blinkAt, idlePose, restPose } from "../src/idle.js";
import { FACES, FACE_UNITS, LIBRARIES, PRESET_SETS, activePresets, usePresets } from "../src/presets.js";
import { Performance, stillPauses, timing } from "../src/staging.js";

const H = 1 / 240;
const JAW = FACE_UNITS.indexOf("jawOpen");

function samples(from: number, to: number, h = H): number[] {
  const out: number[] = [];
  for (let k = 0; from + k * h <= to + 1e-12; k++) out.push(from + k * h);
  return out;
}

/** All idle channels of a performance's joints at its current time, flat. */
function flat(perf: Performance): number[] {
  const j = perf.joints();
  return [...Object.values(j.angles).flat(), j.fingersL, j.fingersR];
}

/** Per channel: the joints over `times` (the Performance advanced through them). */
function trace(perf: Performance, times: number[]): number[][] {
  const out: number[][] = [];
  for (const t of times) {
    perf.advanceTo(t);
    out.push(flat(perf));
  }
  return out;
}

/** The largest change of any channel between consecutive samples. */
function maxStep(rows: number[][]): number {
  let m = 0;
  for (let i = 1; i < rows.length; i++)
    for (let c = 0; c < rows[i].length; c++) m = Math.max(m, Math.abs(rows[i][c] - rows[i - 1][c]));
  return m;
}

/** The largest range (max − min) of any channel. */
function maxRange(rows: number[][]): number {
  let m = 0;
  for (let c = 0; c < rows[0].length; c++) {
    const col = rows.map((r) => r[c]);
    m = Math.max(m, Math.max(...col) - Math.min(...col));
  }
  return m;
}

describe("the idle clock", () => {
  const clock = new IdleClock([[2, 3]]);

  it("is t far from the pauses and loses the pause's length plus EASE after it", () => {
    for (const t of [0, 0.5, 1.79, 2 - EASE]) expect(clock.at(t)).toBeCloseTo(t, 14);
    for (const t of [3 + EASE, 4, 10, 100]) expect(clock.at(t)).toBeCloseTo(t - 1 - EASE, 12);
    for (const t of [0, 1, 1.8, 3.2, 5]) expect(clock.speed(t)).toBe(1);
  });

  it("stands still inside the pause (exactly the same τ)", () => {
    const inside = samples(2, 3).map((t) => clock.at(t));
    expect(new Set(inside).size).toBe(1);
    expect(inside[0]).toBeCloseTo(2 - EASE / 2, 14);
    for (const t of samples(2, 3, 0.01)) expect(clock.speed(t)).toBe(0);
  });

  it("is continuous and monotone, its slope the speed, with no step at 1/240 s", () => {
    const ts = samples(0, 6);
    for (let i = 1; i < ts.length; i++) {
      const d = clock.at(ts[i]) - clock.at(ts[i - 1]);
      expect(d).toBeGreaterThanOrEqual(0);
      expect(d).toBeLessThanOrEqual(H + 1e-12);
    }
    for (const t of samples(1.7, 3.3, 0.013)) {
      const h = 1e-6;
      const slope = (clock.at(t + h) - clock.at(t - h)) / (2 * h);
      expect(Math.abs(slope - clock.speed(t))).toBeLessThan(1e-6);
      expect(clock.speed(t)).toBeGreaterThanOrEqual(0);
      expect(clock.speed(t)).toBeLessThanOrEqual(1);
    }
    // the speed itself has no step either (smoothstep ramps)
    for (const t of samples(1.7, 3.3))
      expect(Math.abs(clock.speed(t + H) - clock.speed(t))).toBeLessThan(0.04);
  });

  it("merges pauses whose ramps would meet, keeps apart those that do not", () => {
    expect(
      new IdleClock([
        [2.3, 3],
        [1, 2],
      ]).pauses,
    ).toEqual([[1, 3]]);
    expect(
      new IdleClock([
        [1, 2],
        [2.5, 3],
      ]).pauses,
    ).toEqual([
      [1, 2],
      [2.5, 3],
    ]);
    expect(
      new IdleClock([
        [1, 1],
        [2, 1.5],
      ]).pauses,
    ).toEqual([]);
    const two = new IdleClock([
      [1, 2],
      [2.5, 3],
    ]);
    expect(two.at(10)).toBeCloseTo(10 - 1 - 0.5 - 2 * EASE, 12);
  });

  it("a pause without end holds still for ever", () => {
    const c = new IdleClock([[2, Infinity]]);
    expect(c.at(2)).toBe(c.at(1e6));
    expect(c.speed(500)).toBe(0);
  });

  it("replanned (a live replay), keeps τ up to the replay and has no step after it", () => {
    for (const t of [0.5, 1.85, 2.5, 3.05, 3.3, 5]) {
      const next = clock.replan(t, [[t, t + 1]]);
      for (const u of samples(0, t, 0.01)) expect(next.at(u)).toBe(clock.at(u));
      const ts = samples(t, t + 3);
      for (let i = 1; i < ts.length; i++) {
        const d = next.at(ts[i]) - next.at(ts[i - 1]);
        expect(d).toBeGreaterThanOrEqual(0);
        expect(d).toBeLessThanOrEqual(H + 1e-12);
      }
      // the new pause holds still until t + 1 (it starts EASE s after t at the earliest)
      expect(next.speed(t + 0.99)).toBe(0);
    }
  });
});

describe("the idle pose on the clock", () => {
  it("runs the sway on τ and the blinks on t", () => {
    const a = idlePose(3, 5.0, restPose(), 2.0);
    const b = idlePose(3, 2.0);
    expect(a.neck).toEqual(b.neck);
    expect(a.fingersL).toBe(b.fingersL);
    expect(a.blink).toBe(blinkAt(3, 5.0));
  });
});

describe("the staging's pauses", () => {
  it("surprise and disgust in respira2026 pause at [event_time, event_time + 1 s], expressive only", () => {
    for (const state of ["surprise", "disgust"]) {
      const perf = new Performance(state, "expressive", { presets: "respira2026" });
      const e = perf.stimulus.eventTime as number;
      expect(perf.stimulus.still).toEqual(["suspension"]);
      expect(perf.clock.pauses).toHaveLength(1);
      expect(perf.clock.pauses[0][0]).toBeCloseTo(e, 9);
      expect(perf.clock.pauses[0][1]).toBeCloseTo(e + 1, 9);
      expect(new Performance(state, "control", { presets: "respira2026" }).clock.pauses).toEqual([]);
    }
  });

  it("no other state pauses, and none in paper2010", () => {
    for (const presets of PRESET_SETS)
      for (const state of ["neutral", ...STATES])
        for (const condition of ["expressive", "control"] as const) {
          const perf = new Performance(state, condition, { presets });
          const expected =
            presets === "respira2026" &&
            condition === "expressive" &&
            ["surprise", "disgust"].includes(state);
          expect(perf.clock.pauses.length, `${presets} ${state} ${condition}`).toBe(expected ? 1 : 0);
        }
  });

  it("the pauses follow the layers by name, wherever they play", () => {
    const s = LIBRARIES.respira2026.state("disgust");
    // the base layer named: paused from the event's last layer on, for ever
    expect(stillPauses(["disgust"], s.pattern, s.event, 2, 10)).toEqual([[4.5, Infinity]]);
    expect(stillPauses(["expiration"], s.pattern, s.event, 2, 10)).toEqual([[3, 4.5]]);
    expect(stillPauses(["suspension"], s.pattern, s.event, 2, 2.5)).toEqual([[2, Infinity]]);
    expect(stillPauses([], s.pattern, s.event, 2, 10)).toEqual([]);
  });

  it("the pose is constant during the suspension, moves outside it, and keeps moving in paper2010", () => {
    for (const state of ["surprise", "disgust"]) {
      const still = new Performance(state, "expressive", { presets: "respira2026", seed: 5 });
      const rows = trace(still, samples(0, 6));
      const t = samples(0, 6);
      const inside = rows.filter((_, i) => t[i] >= 2 && t[i] <= 3);
      const before = rows.filter((_, i) => t[i] <= 1.8);
      const after = rows.filter((_, i) => t[i] >= 3.2);
      expect(maxRange(inside)).toBeLessThan(1e-12);
      expect(maxRange(before)).toBeGreaterThan(1e-3);
      expect(maxRange(after)).toBeGreaterThan(1e-3);
      const paper = new Performance(state, "expressive", { presets: "paper2010", seed: 5 });
      const prow = trace(paper, samples(0, 6)).filter((_, i) => t[i] >= 2 && t[i] <= 3);
      expect(maxRange(prow)).toBeGreaterThan(1e-3);
      // no step: a sample never moves more than the unpaused motion's largest step
      const free = trace(new Performance(state, "control", { presets: "respira2026", seed: 5 }), t);
      expect(maxStep(rows)).toBeLessThanOrEqual(maxStep(free) * 1.01);
    }
  });

  it("blinks go on during the pause", () => {
    // a seed with a blink inside [2, 3]
    let seed = 0;
    while (!samples(2.05, 2.95, 0.01).some((t) => blinkAt(seed, t) > 0.9)) seed++;
    const perf = new Performance("surprise", "expressive", { presets: "respira2026", seed });
    let shut = 0;
    const rows: number[][] = [];
    for (const t of samples(2, 3)) {
      perf.advanceTo(t);
      shut = Math.max(shut, perf.face(FACES).blink);
      rows.push(flat(perf));
    }
    expect(shut).toBeGreaterThan(0.9);
    expect(maxRange(rows)).toBeLessThan(1e-12);
  });

  it("a live replay of the event pauses again, without a jump", () => {
    const perf = new Performance("surprise", "expressive", { presets: "respira2026", seed: 2 });
    const rows = trace(perf, samples(0, 5));
    perf.triggerEvent();
    expect(perf.clock.pauses.map((p) => p.map((x) => Math.round(x * 1e6) / 1e6))).toEqual([
      [2, 3],
      [5 + EASE, 6],
    ]);
    const more = trace(perf, samples(5 + H, 8));
    expect(maxStep([...rows, ...more])).toBeLessThan(1e-3);
    const held = more.filter((_, i) => (i + 1) * H + 5 >= 5.2 && (i + 1) * H + 5 <= 6);
    expect(maxRange(held)).toBeLessThan(1e-12);
  });

  it("a Performance takes the set in use unless told", () => {
    expect(activePresets()).toBe("paper2010");
    expect(new Performance("relaxation", "expressive").stimulus.duration).toBe(14);
    usePresets("respira2026");
    try {
      const perf = new Performance("relaxation", "expressive");
      expect(perf.presets).toBe("respira2026");
      expect(perf.stimulus.duration).toBe(30);
      expect(new Performance("relaxation", "control").stimulus.duration).toBe(30);
    } finally {
      usePresets("paper2010");
    }
  });
});

describe("laughter's jaw pulses follow the set's laugh", () => {
  const count = (presets: "paper2010" | "respira2026"): number => {
    const perf = new Performance("joy", "expressive", { presets, idle: false });
    const jaw: number[] = [];
    for (const t of samples(0, 3, 1 / 120)) {
      perf.advanceTo(t);
      jaw.push(perf.face(FACES).units[JAW]);
    }
    let peaks = 0;
    for (let i = 1; i + 1 < jaw.length; i++) if (jaw[i] > jaw[i - 1] && jaw[i] >= jaw[i + 1]) peaks++;
    return peaks;
  };

  it("paper2010: seven 0.1 s drops, 0.25 s apart", () => {
    const g = timing("laugh", "paper2010") as NonNullable<ReturnType<typeof timing>>;
    expect(g.pulses).toHaveLength(7);
    for (const [a, b] of g.pulses) expect(b - a).toBeCloseTo(0.1, 9);
    for (let k = 1; k < 7; k++) expect(g.pulses[k][0] - g.pulses[k - 1][0]).toBeCloseTo(0.25, 9);
    expect(count("paper2010")).toBe(7);
  });

  it("respira2026: nine 0.08 s drops, 1/4.6 s apart", () => {
    const g = timing("laugh", "respira2026") as NonNullable<ReturnType<typeof timing>>;
    expect(g.pulses).toHaveLength(9);
    for (const [a, b] of g.pulses) expect(b - a).toBeCloseTo(0.08, 3);
    for (let k = 1; k < 9; k++) expect(g.pulses[k][0] - g.pulses[k - 1][0]).toBeCloseTo(1 / 4.6, 3);
    expect(count("respira2026")).toBe(9);
  });
});
