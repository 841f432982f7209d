/**
 * The breather against hand-computed expectations (spec/MODEL.md §3–§6): a port of
 * python/tests/test_breather.py, plus what is particular to the TypeScript API (the `out`
 * parameter of weights(), the bounded event queue, the library hook, noise bit patterns).
 */

import { describe, expect, it } from "vitest";

import {
  Breather,
  Event,
  MAX_EVENTS,
  affect,
  loadLayer,
  loadPattern,
  noise,
  type Weights,
} from "../src/node.js";
import { library, useLibrary } from "../src/library.js";
import { mix32 } from "../src/noise.js";

const NEUTRAL = { layers: [{ name: "quiet", cycle: { kind: "linear" }, rate: 15, depth: [0.05, 0.25] }] };
/** Gestures of the tests' own (the library's values may be tuned): a startle reflex and a laugh. */
const OWN = new Map([
  [
    "startle",
    loadLayer({
      name: "startle",
      cycle: {
        kind: "keyframe",
        domain: "absolute",
        keyframes: [
          { time: 0, volume: 0.05 },
          { time: 0.25, volume: 0.45 },
          { time: 0.75, volume: 0.05 },
        ],
        post_inspiratory_pause: 1.0,
      },
    }),
  ],
  [
    "laugh",
    loadLayer({
      name: "laugh",
      cycle: {
        kind: "keyframe",
        domain: "absolute",
        keyframes: [
          { time: 0, volume: 0.05 },
          { time: 0.6, volume: 0.55 },
          { time: 2.6, volume: 0.05 },
        ],
      },
      balance: 0.3,
    }),
  ],
]);
const quiet = () => new Breather(loadPattern(NEUTRAL));
const close = (a: number, b: number, eps = 1e-12) =>
  expect(Math.abs(a - b), `${a} vs ${b}`).toBeLessThanOrEqual(eps);

function advance(b: Breather, seconds: number, dt = 1 / 64): void {
  const n = Math.round(seconds / dt);
  for (let i = 0; i < n; i++) b.update(dt);
}

const tuples = (events: Event[]) => events.map((e) => [e.time, e.type, e.layer, e.completed]);

describe("Breather", () => {
  it("follows the triangle of the neutral linear cycle", () => {
    const b = quiet();
    for (const [t, v] of [
      [0.5, 0.1],
      [1.0, 0.15],
      [2.0, 0.25],
      [3.0, 0.15],
      [4.0, 0.05],
      [5.0, 0.15],
    ]) {
      advance(b, t - b.time);
      close(b.time, t);
      close(b.volume(), v);
      const w = b.weights();
      close(w.breathChest, v);
      close(w.breathBelly, v);
    }
  });

  it("queues the events of one cycle at their exact times", () => {
    const b = quiet();
    b.update(1.3);
    b.update(3.0);
    expect(tuples(b.drainEvents())).toEqual([
      [0, "layer_pushed", "quiet", 0],
      [0, "inspiration_onset", "quiet", 0],
      [2, "inspiration_peak", "quiet", 0],
      [4, "cycle_end", "quiet", 1],
      [4, "inspiration_onset", "quiet", 1],
    ]);
    expect(b.drainEvents()).toEqual([]);
    expect(JSON.parse(JSON.stringify(new Event(1, "cycle_end", "x", 2)))).toEqual({
      time: 1,
      type: "cycle_end",
      layer: "x",
      completed: 2,
    });
  });

  it("time-warps relative keyframes to the rate; absolute ones set it", () => {
    const frames = [
      { time: 0, volume: 0.1 },
      { time: 0.25, volume: 0.5 },
      { time: 1, volume: 0.1 },
    ];
    const rel = new Breather(
      loadPattern({ layers: [{ cycle: { kind: "keyframe", keyframes: frames }, rate: 30 }] }),
    );
    rel.update(0.5);
    close(rel.volume(), 0.5);
    const secs = [
      { time: 0, volume: 0.1 },
      { time: 0.5, volume: 0.5 },
      { time: 3, volume: 0.1 },
    ];
    const ab = new Breather(
      loadPattern({ layers: [{ cycle: { kind: "keyframe", domain: "absolute", keyframes: secs } }] }),
    );
    ab.update(3.0);
    expect(
      ab
        .drainEvents()
        .filter((e) => e.type === "cycle_end")
        .map((e) => e.time),
    ).toEqual([3]);
    ab.update(0.5);
    close(ab.volume(), 0.5);
  });

  it("holds the peak during a post-inspiratory pause, which lengthens the cycle", () => {
    const pain = new Breather(affect("pain")); // 40 bpm: T = 1.5 s, I = 0.75 s, pause 1 s
    const samples = new Map<number, number>();
    for (const t of [0.75, 1.0, 1.5, 1.75, 2.125, 2.5]) {
      pain.update(t - pain.time);
      samples.set(t, pain.volume());
    }
    for (const t of [0.75, 1.0, 1.5, 1.75]) close(samples.get(t) as number, 0.4);
    close(samples.get(2.125) as number, 0.225);
    close(samples.get(2.5) as number, 0.05);
    expect(
      pain
        .drainEvents()
        .filter((e) => e.type === "cycle_end")
        .map((e) => e.time),
    ).toEqual([2.5]);
    pain.update(1.5);
    expect(
      pain
        .drainEvents()
        .filter((e) => e.type === "cycle_end")
        .map((e) => e.time),
    ).toEqual([4.0]);
  });

  it("moves the peak with the I:E ratio", () => {
    const b = new Breather(loadPattern({ layers: [{ cycle: { kind: "linear", ie_ratio: 0.5 }, rate: 20 }] }));
    b.update(1.0);
    close(b.volume(), 0.25);
    expect(
      b
        .drainEvents()
        .filter((e) => e.type === "inspiration_peak")
        .map((e) => e.time),
    ).toEqual([1.0]);
  });

  it("counts repetitions; the layer below resumes at its cycle start", () => {
    const b = quiet();
    b.push(loadLayer({ name: "fast", cycle: { kind: "linear" }, rate: 60, depth: [0.05, 0.2], repeat: 3 }));
    b.update(3.0);
    expect(b.layers).toEqual(["quiet"]);
    b.update(1.0);
    expect(b.layers).toEqual(["fast", "quiet"]);
    b.update(3.0);
    const ev = b.drainEvents();
    const ends = ev.filter((e) => e.type === "cycle_end" && e.layer === "fast");
    expect(ends.map((e) => [e.time, e.completed])).toEqual([
      [5, 1],
      [6, 2],
      [7, 3],
    ]);
    expect(tuples(ev.filter((e) => e.type === "layer_popped"))).toEqual([[7, "layer_popped", "fast", 3]]);
    expect(b.layers).toEqual(["quiet"]);
    b.update(1.0);
    close(b.volume(), 0.15);
  });

  it("orders the events of one boundary", () => {
    const b = quiet();
    b.push(loadLayer({ name: "one", cycle: { kind: "linear" }, rate: 30, repeat: 1 }));
    b.update(4.0);
    b.drainEvents();
    b.push(loadLayer({ name: "two", cycle: { kind: "linear" }, rate: 30, repeat: 1 }));
    b.update(2.0);
    expect(
      b
        .drainEvents()
        .filter((e) => e.time === 6)
        .map((e) => [e.type, e.layer]),
    ).toEqual([
      ["cycle_end", "one"],
      ["layer_popped", "one"],
      ["layer_pushed", "two"],
      ["inspiration_onset", "two"],
    ]);
  });

  it("starts an immediate push from the current volume", () => {
    const b = quiet();
    b.update(1.0);
    b.push(
      loadLayer({ name: "deep", cycle: { kind: "linear" }, rate: 30, depth: [0.05, 0.45] }),
      "immediate",
    );
    close(b.volume(), 0.15);
    b.update(0.5);
    close(b.volume(), 0.3);
    b.update(0.5);
    close(b.volume(), 0.45);
    b.update(0.5);
    close(b.volume(), 0.25);
  });

  it("holds the volume during a suspension, then resumes from it", () => {
    const b = quiet();
    b.update(3.0);
    b.suspend(1.0);
    b.update(0.5);
    close(b.volume(), 0.15);
    b.update(0.5);
    expect(b.layers).toEqual(["quiet"]);
    close(b.volume(), 0.15);
    b.update(1.0);
    close(b.volume(), 0.2);
  });

  it.each([1.0, 3.0])("rises quickly into a startle from %s s", (at) => {
    const b = new Breather(loadPattern(NEUTRAL), { gestures: OWN });
    b.update(at);
    const v0 = b.volume();
    b.gesture("startle");
    b.update(0.125);
    close(b.volume(), (v0 + 0.45) / 2);
    b.update(0.125 + 0.5);
    close(b.volume(), 0.45);
  });

  it("keeps the phase and the volume on an immediate rate change", () => {
    const b = quiet();
    b.update(1.0);
    b.setRate(30, "immediate");
    close(b.volume(), 0.15);
    b.update(0.5);
    close(b.volume(), 0.25);
    b.update(1.0);
    const ends = b
      .drainEvents()
      .filter((e) => e.type === "cycle_end")
      .map((e) => e.time);
    expect(ends).toHaveLength(1);
    close(ends[0], 2.5);
  });

  it("waits for the next cycle on a rate change at cycle end", () => {
    const b = quiet();
    b.update(1.0);
    b.setRate(30);
    b.update(3.0);
    expect(
      b
        .drainEvents()
        .filter((e) => e.type === "cycle_end")
        .map((e) => e.time),
    ).toEqual([4]);
    b.update(2.0);
    expect(
      b
        .drainEvents()
        .filter((e) => e.type === "cycle_end")
        .map((e) => e.time),
    ).toEqual([6]);
  });

  it("glides the depth when it is changed immediately", () => {
    const b = quiet();
    b.update(2.0);
    b.setDepth(0.05, 0.45, "immediate", 1.0);
    close(b.volume(), 0.25);
    b.update(0.5);
    close(b.volume(), 0.05 + 0.3 * 0.75);
  });

  it("follows the balance of the layer and glides back", () => {
    const b = new Breather(loadPattern(NEUTRAL), { gestures: OWN });
    b.update(4.0);
    b.gesture("laugh");
    close(b.balance(), 0.5);
    b.update(1.0);
    close(b.balance(), 0.3);
    const w = b.weights();
    close(w.breathChest, 0.6 * b.volume());
    close(w.breathBelly, b.volume());
    b.update(3.0);
    expect(b.layers).toEqual(["quiet"]);
    close(b.balance(), 0.5);
  });

  it("replaces the stack immediately without a jump", () => {
    const b = quiet();
    b.update(1.0);
    b.setPattern(affect("panic"), "immediate");
    close(b.volume(), 0.15);
    expect(
      b
        .drainEvents()
        .slice(-3)
        .map((e) => e.type),
    ).toEqual(["layer_popped", "layer_pushed", "inspiration_onset"]);
    b.update(0.5);
    close(b.volume(), 0.2);
  });

  it("removes, on a queued pop, the layer that was on top", () => {
    const b = quiet();
    b.push(loadLayer({ name: "deep", cycle: { kind: "linear" }, rate: 30, repeat: "infinite" }), "immediate");
    b.pop();
    b.update(1.0);
    expect(b.layers).toEqual(["deep", "quiet"]);
    b.update(1.0);
    expect(b.layers).toEqual(["quiet"]);
    expect(() => b.pop("immediate")).toThrow("base layer cannot be popped");
  });

  it("seeds irregularity reproducibly", () => {
    const raw = { layers: [{ cycle: { kind: "sine" }, rate: 20, irregularity: 0.3 }] };
    const ends = (seed: number) => {
      const b = new Breather(loadPattern(raw), { seed });
      b.update(30.0);
      return b
        .drainEvents()
        .filter((e) => e.type === "cycle_end")
        .map((e) => e.time);
    };
    expect(ends(7)).toEqual(ends(7));
    expect(ends(7)).not.toEqual(ends(8));
    const e = ends(7);
    const periods = e.map((t, i) => t - (i ? e[i - 1] : 0));
    for (const p of periods) {
      expect(p).toBeGreaterThanOrEqual(3.0 * 0.7 - 1e-9);
      expect(p).toBeLessThanOrEqual(3.0 * 1.3 + 1e-9);
    }
    expect(Math.max(...periods) - Math.min(...periods)).toBeGreaterThan(0.3);
  });
});

describe("the TypeScript API", () => {
  it("fills an out parameter in weights() and returns it", () => {
    const b = quiet();
    b.update(1.0);
    const out: Weights = { breathChest: -1, breathBelly: -1 };
    expect(b.weights(out)).toBe(out);
    expect(out).toEqual(b.weights());
    expect(b.weights()).not.toBe(b.weights());
  });

  it("keeps at most MAX_EVENTS undelivered events, dropping the oldest", () => {
    const b = new Breather(loadPattern({ layers: [{ name: "fast", cycle: { kind: "linear" }, rate: 120 }] }));
    b.update(1500); // 3000 cycles: 1 push + 3 events per cycle
    const events = b.drainEvents();
    expect(events).toHaveLength(MAX_EVENTS);
    expect(events[events.length - 1].time).toBe(1500);
    expect(events[0].time).toBeGreaterThan(0);
    const times = events.map((e) => e.time);
    expect([...times].sort((x, y) => x - y)).toEqual(times);
    expect(b.drainEvents()).toEqual([]);
  });

  it("reads the same time as Python: no drift from repeated steps", () => {
    const b = quiet();
    for (let i = 0; i < 240; i++) b.update(1 / 60);
    let t = 0;
    for (let i = 0; i < 240; i++) t += 1 / 60;
    expect(b.time).toBe(t);
  });

  it("tells how to install a library when none is", () => {
    const installed = library();
    useLibrary(() => {
      throw new Error("unused");
    });
    useLibrary(null);
    try {
      expect(() => library()).toThrow(
        /no preset library loaded: call useLibrary\(loadLibrary\(affects, study\)\)/,
      );
    } finally {
      useLibrary(installed);
    }
    expect(library()).toBe(installed);
  });

  it("mixes 32-bit integers like MurmurHash3's finaliser", () => {
    // mix32 is a bijection on 32-bit integers; 0 is its fixed point, values stay unsigned
    expect(mix32(0)).toBe(0);
    for (const x of [1, 0x7fffffff, 0x80000000, 0xffffffff, 0x9e3779b9]) {
      const y = mix32(x);
      expect(Number.isInteger(y) && y >= 0 && y <= 0xffffffff).toBe(true);
    }
    const values = Array.from({ length: 1000 }, (_, i) => noise(7, 0, i, 0));
    for (const v of values) expect(v >= -1 && v < 1).toBe(true);
    const mean = values.reduce((a, b) => a + b, 0) / values.length;
    expect(Math.abs(mean)).toBeLessThan(0.1);
  });
});
