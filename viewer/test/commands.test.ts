/**
 * commands.ts: the panel's settings made into the runtime's pattern and layers — the custom layer
 * per cycle kind, the layers pushed (a gesture, a suspension, a state's pattern) with their
 * repetitions, and the runtime's refusal of bad values.
 */

import { INFINITE, gestures } from "respira";
import { describe, expect, it } from "vitest";

import { CUSTOM, SUSPEND, customLayer, customPattern, layerChoices, layersToPush } from "../src/commands.js";
import { CHOICES } from "../src/presets.js";
import { defaultSettings, type Settings } from "../src/settings.js";

const settings = (o: Partial<Settings> = {}): Settings => ({ ...defaultSettings(), ...o });

describe("layer choices", () => {
  it("are the custom layer, a suspension, the gestures and the states", () => {
    expect(layerChoices()).toEqual([CUSTOM, SUSPEND, "sigh", "yawn", "laugh", "startle", ...CHOICES]);
    expect(defaultSettings().layer).toBe("sigh");
  });
});

describe("the custom layer", () => {
  it("linear and sine take the I:E ratio", () => {
    for (const kind of ["linear", "sine"] as const) {
      expect(
        customLayer(settings({ kind, ie: 2, rate: 20, low: 0.1, high: 0.4, irregularity: 0.05 }), 3),
      ).toEqual({
        name: "custom",
        cycle: { kind, ie_ratio: 2 },
        rate: 20,
        depth: [0.1, 0.4],
        irregularity: 0.05,
        repeat: 3,
      });
    }
  });

  it("keyframe and spline peak at the I:E ratio's share of the cycle", () => {
    for (const kind of ["keyframe", "spline"] as const) {
      const layer = customLayer(settings({ kind, ie: 3 }), "infinite") as { cycle: unknown; repeat: unknown };
      expect(layer.cycle).toEqual({
        kind,
        keyframes: [
          { time: 0, volume: 0 },
          { time: 0.75, volume: 1 },
          { time: 1, volume: 0 },
        ],
      });
      expect(layer.repeat).toBe("infinite");
    }
  });

  it("becomes a one-layer pattern that repeats for ever", () => {
    const p = customPattern(settings({ kind: "sine", rate: 30 }));
    expect(p.layers.map((l) => [l.name, l.rate, [...l.depth], l.repeat, l.cycle.kind])).toEqual([
      ["custom", 30, [0.05, 0.25], INFINITE, "sine"],
    ]);
  });

  it("bad values are refused with the runtime's message", () => {
    expect(() => customPattern(settings({ low: 0.6, high: 0.25 }))).toThrow(
      /depth: \[0\.6, 0\.25\] must rise \(low < high\)/,
    );
    expect(() => customPattern(settings({ rate: 500 }))).toThrow(
      /rate: 500 is outside \[1, 120\] breaths\/min/,
    );
  });
});

describe("the layers to push", () => {
  it("the custom layer, with its repetitions or for ever", () => {
    expect(layersToPush(settings({ layer: CUSTOM, repeat: 4 })).map((l) => [l.name, l.repeat])).toEqual([
      ["custom", 4],
    ]);
    expect(layersToPush(settings({ layer: CUSTOM, repeat: 4, forever: true })).map((l) => l.repeat)).toEqual([
      INFINITE,
    ]);
  });

  it("a 1 s suspension", () => {
    const [hold] = layersToPush(settings({ layer: SUSPEND, repeat: 2 }));
    expect([hold.name, hold.cycle.kind, hold.repeat]).toEqual(["suspend", "hold", 2]);
  });

  it("a gesture, all of its layers repeated", () => {
    const sigh = gestures().get("sigh") ?? [];
    const pushed = layersToPush(settings({ layer: "sigh", repeat: 2 }));
    expect(pushed.map((l) => [l.name, l.repeat, l.rate, [...l.depth]])).toEqual(
      sigh.map((l) => [l.name, 2, l.rate, [...l.depth]]),
    );
    expect(pushed[0].cycle).toBe(sigh[0].cycle);
  });

  it("a state's pattern, the repetitions on its last layer (a pattern's base repeats for ever)", () => {
    expect(
      layersToPush(settings({ layer: "panic", repeat: 3 })).map((l) => [l.name, l.repeat, l.rate]),
    ).toEqual([["panic", 3, 60]]);
    const relief = layersToPush(settings({ layer: "relief", repeat: 3 }));
    expect(relief.map((l) => [l.name, l.repeat])).toEqual([
      ["sigh", 1],
      ["neutral", 3],
    ]);
    expect(layersToPush(settings({ layer: "relief", forever: true })).map((l) => l.repeat)).toEqual([
      1,
      INFINITE,
    ]);
  });
});
