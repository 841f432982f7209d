/**
 * The validator's and the commands' messages (spec/MODEL.md §7), through the public loaders:
 * a port of python/tests/test_validate.py, asserted character for character. A refused command
 * leaves the breather exactly as it was.
 */

import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";

import { describe, expect, it } from "vitest";

import {
  Breather,
  CommandError,
  Cycle,
  INFINITE,
  Layer,
  Library,
  Pattern,
  PatternError,
  RespiraError,
  STATES,
  UnknownNameError,
  affect,
  affects,
  gestures,
  loadLayer,
  loadLibrary,
  loadPattern,
  neutral,
  show,
  state,
  type Gestures,
} from "../src/node.js";

const GESTURES = gestures();
const KINDS = "linear, sine, keyframe, spline, hold";
const LAYER_FIELDS = "name, cycle, rate, depth, repeat, balance, irregularity";
const GESTURE_LIST = "laugh, sigh, startle, yawn";

type Raw = Record<string, unknown>;

function problems(raw: unknown, gestures: Gestures | null = GESTURES, path = ""): string[] {
  try {
    loadPattern(raw, gestures, path);
  } catch (error) {
    expect(error).toBeInstanceOf(PatternError);
    const e = error as PatternError;
    expect(e.message).toBe(e.problems.join("\n"));
    return [...e.problems];
  }
  throw new Error(`loadPattern accepted ${JSON.stringify(raw)}`);
}

function layerProblems(raw: unknown, gestures: Gestures = GESTURES, path = "layer"): string[] {
  try {
    loadLayer(raw, gestures, path);
  } catch (error) {
    expect(error).toBeInstanceOf(PatternError);
    return [...(error as PatternError).problems];
  }
  throw new Error(`loadLayer accepted ${JSON.stringify(raw)}`);
}

const linear = (fields: Raw = {}): Raw => ({ layers: [{ cycle: { kind: "linear" }, ...fields }] });
const cycle = (fields: Raw): Raw => ({ layers: [{ cycle: fields }] });
const frames = (...pairs: [unknown, unknown][]) => pairs.map(([time, volume]) => ({ time, volume }));
const keyframed = (
  times: number[],
  kind = "keyframe",
  domain: string | null = null,
  fields: Raw = {},
): Raw => {
  const c: Raw = {
    kind,
    keyframes: frames(...times.map((t, i): [number, number] => [t, 0.1 + 0.1 * (i % 2)])),
  };
  if (domain !== null) c["domain"] = domain;
  return { layers: [{ cycle: c, ...fields }] };
};

// ----- §7 numeric ranges ------------------------------------------------------------------------
const RANGE_CASES: [string, Raw, string][] = [
  ["rate below 1", linear({ rate: 0.5 }), "layers[0].rate: 0.5 is outside [1, 120] breaths/min"],
  ["rate above 120", linear({ rate: 200 }), "layers[0].rate: 200 is outside [1, 120] breaths/min"],
  ["rate negative", linear({ rate: -15 }), "layers[0].rate: -15 is outside [1, 120] breaths/min"],
  [
    "keyframe volume above 1",
    cycle({ kind: "keyframe", keyframes: frames([0, 0.1], [0.5, 1.5], [1, 0.1]) }),
    "layers[0].cycle.keyframes[1].volume: 1.5 is outside [0, 1]",
  ],
  [
    "keyframe volume below 0",
    cycle({ kind: "spline", keyframes: frames([0, -0.1], [1, 0.5]) }),
    "layers[0].cycle.keyframes[0].volume: -0.1 is outside [0, 1]",
  ],
  ["depth low below 0", linear({ depth: [-0.1, 0.2] }), "layers[0].depth[0]: -0.1 is outside [0, 1]"],
  ["depth high above 1", linear({ depth: [0.1, 1.2] }), "layers[0].depth[1]: 1.2 is outside [0, 1]"],
  [
    "post-inspiratory pause above 30 s",
    cycle({ kind: "linear", post_inspiratory_pause: 31 }),
    "layers[0].cycle.post_inspiratory_pause: 31 is outside [0, 30] s",
  ],
  [
    "post-expiratory pause negative",
    cycle({ kind: "sine", post_expiratory_pause: -1 }),
    "layers[0].cycle.post_expiratory_pause: -1 is outside [0, 30] s",
  ],
  [
    "absolute keyframe time beyond 60 s",
    cycle({ kind: "keyframe", domain: "absolute", keyframes: frames([0, 0.1], [61, 0.5]) }),
    "layers[0].cycle.keyframes[1].time: 61 is outside [0, 60] s",
  ],
  [
    "hold of 0 s",
    cycle({ kind: "hold", duration: 0 }),
    "layers[0].cycle.duration: 0 is outside [0.05, 60] s",
  ],
  [
    "hold shorter than 0.05 s",
    cycle({ kind: "hold", duration: 0.01 }),
    "layers[0].cycle.duration: 0.01 is outside [0.05, 60] s",
  ],
  [
    "hold beyond 60 s",
    cycle({ kind: "hold", duration: 60.5 }),
    "layers[0].cycle.duration: 60.5 is outside [0.05, 60] s",
  ],
  [
    "ie_ratio below 0.1",
    cycle({ kind: "linear", ie_ratio: 0.05 }),
    "layers[0].cycle.ie_ratio: 0.05 is outside [0.1, 10]",
  ],
  [
    "ie_ratio above 10",
    cycle({ kind: "sine", ie_ratio: 11 }),
    "layers[0].cycle.ie_ratio: 11 is outside [0.1, 10]",
  ],
  [
    "irregularity above 0.5",
    linear({ irregularity: 0.6 }),
    "layers[0].irregularity: 0.6 is outside [0, 0.5]",
  ],
  ["layer balance above 1", linear({ balance: 1.5 }), "layers[0].balance: 1.5 is outside [0, 1]"],
  ["pattern balance below 0", { balance: -0.5, ...linear() }, "balance: -0.5 is outside [0, 1]"],
  [
    "relative time beyond 1",
    keyframed([0, 0.5, 1.5]),
    "layers[0].cycle.keyframes[2].time: 1.5 is outside [0, 1]",
  ],
  ["negative time", keyframed([-0.5, 1]), "layers[0].cycle.keyframes[0].time: -0.5 is outside [0, 1]"],
];

describe("ranges", () => {
  it.each(RANGE_CASES)("%s", (_, raw, message) => {
    expect(problems(raw)).toEqual([message]);
  });

  const REPEATS: [string, unknown, string][] = [
    ["zero", 0, "layers[0].repeat: 0 is outside [1, 1000000]"],
    ["above a million", 1_000_001, "layers[0].repeat: 1000001 is outside [1, 1000000]"],
    ["fraction", 1.5, 'layers[0].repeat: 1.5 is not a whole number or "infinite"'],
    ["other word", "forever", 'layers[0].repeat: "forever" is not a whole number or "infinite"'],
    ["bool", true, 'layers[0].repeat: true is not a whole number or "infinite"'],
    ["null", null, 'layers[0].repeat: null is not a whole number or "infinite"'],
    ["list", [2], 'layers[0].repeat: [2] is not a whole number or "infinite"'],
    ["NaN", NaN, 'layers[0].repeat: NaN is not a whole number or "infinite"'],
    ["Infinity", Infinity, 'layers[0].repeat: Infinity is not a whole number or "infinite"'],
  ];
  it.each(REPEATS)("bad repeat of an inner layer: %s", (_, value, message) => {
    expect(
      problems({ layers: [{ cycle: { kind: "linear" }, repeat: value }, { cycle: { kind: "linear" } }] }),
    ).toEqual([message]);
  });

  it("accepts the boundaries of every range", () => {
    const pattern = loadPattern({
      layers: [
        {
          cycle: { kind: "linear", ie_ratio: 0.1, post_inspiratory_pause: 0, post_expiratory_pause: 30 },
          rate: 1,
          depth: [0, 1],
          repeat: 1,
          balance: 0,
          irregularity: 0,
        },
        {
          cycle: { kind: "sine", ie_ratio: 10, post_inspiratory_pause: 30 },
          rate: 120,
          depth: [0.999, 1],
          repeat: 1_000_000,
          balance: 1,
          irregularity: 0.5,
        },
        { cycle: { kind: "hold", duration: 60 }, repeat: 2.0 },
        { cycle: { kind: "hold", duration: 0.05 } },
        { cycle: { kind: "keyframe", domain: "absolute", keyframes: frames([0, 0], [60, 1]) } },
        { cycle: { kind: "spline", keyframes: frames([0, 1], [1, 0]) }, repeat: "infinite" },
      ],
      balance: 1,
    });
    expect(pattern.layers.map((l) => l.rate).slice(0, 2)).toEqual([1, 120]);
    expect(pattern.layers.map((l) => l.repeat)).toEqual([1, 1_000_000, 2, 1, 1, INFINITE]);
    expect(pattern.layers[4].cycle.length).toBe(60);
    expect(pattern.balance).toBe(1);
  });
});

// ----- §7 ordering, fields that do not apply, layer order ----------------------------------------
describe("keyframe ordering", () => {
  it("gives the example message of the model", () => {
    expect(
      problems({
        layers: [
          { cycle: { kind: "linear" }, repeat: 2 },
          {
            cycle: {
              kind: "keyframe",
              keyframes: frames([0, 0.1], [0.2, 0.3], [0.5, 0.2], [0.4, 0.25], [1, 0.1]),
            },
          },
        ],
      }),
    ).toEqual(["layers[1].cycle.keyframes[3].time: 0.4 is before 0.5"]);
  });
  it("reports duplicates, first and last times", () => {
    expect(problems(keyframed([0, 0.5, 0.5, 1]))).toEqual([
      "layers[0].cycle.keyframes[2].time: 0.5 repeats the time of keyframes[1]",
    ]);
    expect(problems(keyframed([0, 0], "keyframe", "absolute"))).toEqual([
      "layers[0].cycle.keyframes[1].time: 0 repeats the time of keyframes[0]",
    ]);
    expect(problems(keyframed([0.5, 2], "keyframe", "absolute"))).toEqual([
      "layers[0].cycle.keyframes[0].time: 0.5 must be 0 (a cycle starts at the onset of inspiration)",
    ]);
    expect(problems(keyframed([0, 0.4, 0.9], "spline"))).toEqual([
      "layers[0].cycle.keyframes[2].time: 0.9 must be 1 (the end of a relative cycle)",
    ]);
    expect(problems(keyframed([0, 7, 0.5, 1]))).toEqual([
      "layers[0].cycle.keyframes[1].time: 7 is outside [0, 1]",
    ]);
    expect(problems(keyframed([0.2, 0.1, 0.1, 0.8]))).toEqual([
      "layers[0].cycle.keyframes[0].time: 0.2 must be 0 (a cycle starts at the onset of inspiration)",
      "layers[0].cycle.keyframes[1].time: 0.1 is before 0.2",
      "layers[0].cycle.keyframes[2].time: 0.1 repeats the time of keyframes[1]",
      "layers[0].cycle.keyframes[3].time: 0.8 must be 1 (the end of a relative cycle)",
    ]);
  });
  it("refuses knots closer than 0.001 and absolute cycles shorter than 0.05 s", () => {
    expect(problems(keyframed([0, 0.5, 0.5005, 1]))).toEqual([
      "layers[0].cycle.keyframes[2].time: 0.5005 is less than 0.001 after 0.5",
    ]);
    expect(problems(keyframed([0, 0.01, 0.02], "keyframe", "absolute"))).toEqual([
      "layers[0].cycle.keyframes[2].time: 0.02 is shorter than the shortest cycle (0.05 s)",
    ]);
    expect(loadPattern(keyframed([0, 0.001, 0.05], "keyframe", "absolute")).layers[0].cycle.length).toBe(
      0.05,
    );
  });
  it("lets the absolute last time set the length", () => {
    expect(loadPattern(keyframed([0, 0.7, 2.5], "keyframe", "absolute")).layers[0].cycle.length).toBe(2.5);
  });
});

describe("fields that do not apply, layer order, gestures", () => {
  it("refuses a rate on an absolute cycle and unused fields of a hold", () => {
    expect(problems(keyframed([0, 1, 2], "keyframe", "absolute", { rate: 20 }))).toEqual([
      "layers[0].rate: not used by an absolute cycle (its keyframe times set the rate)",
    ]);
    expect(
      problems({
        layers: [
          {
            cycle: { kind: "hold", duration: 1 },
            rate: 10,
            depth: [0.1, 0.2],
            repeat: 1,
            balance: 0.5,
            irregularity: 0.1,
          },
          { cycle: { kind: "linear" } },
        ],
      }),
    ).toEqual([
      "layers[0].rate: not used by a hold",
      "layers[0].depth: not used by a hold (it keeps the volume it starts from)",
      "layers[0].irregularity: not used by a hold",
    ]);
  });
  it.each([
    [[0.1], "[0.1]"],
    [[0.1, 0.2, 0.3], "[0.1, 0.2, 0.3]"],
    [[], "[]"],
    ["0.05-0.25", '"0.05-0.25"'],
    [null, "null"],
    [{ low: 0.1, high: 0.2 }, "an object"],
    [0.2, "0.2"],
    [[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7], "a list of 7"],
    [[[0.1, 0.2]], "a list of 1"],
  ])("depth %j must be a pair", (depth, shown) => {
    expect(problems(linear({ depth }))).toEqual([`layers[0].depth: ${shown} is not a [low, high] pair`]);
  });
  it("wants a rising depth of numbers", () => {
    expect(problems(linear({ depth: [0.3, 0.2] }))).toEqual([
      "layers[0].depth: [0.3, 0.2] must rise (low < high)",
    ]);
    expect(problems(linear({ depth: ["0.1", null] }))).toEqual([
      'layers[0].depth[0]: "0.1" is not a number',
      "layers[0].depth[1]: null is not a number",
    ]);
  });
  it("refuses infinite inner layers and ending last layers", () => {
    expect(
      problems({
        layers: [
          { cycle: { kind: "linear" }, repeat: "infinite" },
          { cycle: { kind: "sine" } },
          { cycle: { kind: "linear" } },
        ],
      }),
    ).toEqual(['layers[0].repeat: "infinite" hides the layers after it (layers[1] would never play)']);
    expect(problems(linear({ repeat: 3 }))).toEqual([
      'layers[0].repeat: 3 ends the pattern: the last layer must repeat "infinite"',
    ]);
    expect(problems(linear({ repeat: 0 }))).toEqual(["layers[0].repeat: 0 is outside [1, 1000000]"]);
  });
  it("names unknown gestures and lists the known ones", () => {
    const raw = { layers: [{ gesture: "hiccup" }, { cycle: { kind: "linear" } }] };
    expect(problems(raw)).toEqual([`layers[0].gesture: "hiccup" is not a gesture (one of ${GESTURE_LIST})`]);
    expect(problems(raw, new Map([["cough", []]]))).toEqual([
      'layers[0].gesture: "hiccup" is not a gesture (one of cough)',
    ]);
    expect(problems(raw, null)).toEqual([
      'layers[0].gesture: "hiccup" is not a gesture (no gestures were given)',
    ]);
    for (const [name, shown] of [
      [3, "3"],
      [null, "null"],
      [true, "true"],
      [["sigh"], '["sigh"]'],
      [{ name: "sigh" }, "an object"],
      ["constructor", '"constructor"'],
      ["__proto__", '"__proto__"'],
    ] as [unknown, string][]) {
      expect(problems({ layers: [{ gesture: name }, { cycle: { kind: "linear" } }] })).toEqual([
        `layers[0].gesture: ${shown} is not a gesture (one of ${GESTURE_LIST})`,
      ]);
    }
    expect(problems({ layers: [{ cycle: { kind: "linear" }, repeat: 1 }, { gesture: "sigh" }] })).toEqual([
      "layers[1]: a gesture cannot be the last layer (it ends; the last layer repeats forever)",
    ]);
    expect(
      problems({ layers: [{ gesture: "sigh", repeat: "infinite", rate: 3 }, { cycle: { kind: "linear" } }] }),
    ).toEqual([
      "layers[0].repeat: unknown field (expected one of gesture)",
      "layers[0].rate: unknown field (expected one of gesture)",
    ]);
  });
  it("expands a gesture reference to the gesture's layers", () => {
    const pattern = loadPattern({ layers: [{ gesture: "sigh" }, { cycle: { kind: "linear" } }] }, GESTURES);
    expect(pattern.layers[0]).toBe(GESTURES.get("sigh")?.[0]);
    expect(loadLayer({ gesture: "yawn" }, GESTURES)).toBe(GESTURES.get("yawn"));
  });
});

// ----- unknown fields, kinds, domains, missing fields, types -------------------------------------
describe("unknown, missing and mistyped fields", () => {
  it("names unknown fields and what was expected", () => {
    expect(problems({ colour: "blue", ...linear() })).toEqual([
      "colour: unknown field (expected one of name, description, balance, layers)",
    ]);
    expect(problems(linear({ Rate: 3 }))).toEqual([
      `layers[0].Rate: unknown field (expected one of ${LAYER_FIELDS})`,
    ]);
    expect(problems(cycle({ kind: "hold", duration: 1, post_inspiratory_pause: 1 }))).toEqual([
      "layers[0].cycle.post_inspiratory_pause: unknown field (expected one of kind, duration)",
    ]);
    expect(problems(linear({ constructor: 1 }))).toEqual([
      `layers[0].constructor: unknown field (expected one of ${LAYER_FIELDS})`,
    ]);
  });
  it.each([
    ["square", '"square"'],
    ["Linear", '"Linear"'],
    [3, "3"],
    [null, "null"],
    [false, "false"],
    [["linear"], '["linear"]'],
    [{}, "an object"],
    ["", '""'],
    ["toString", '"toString"'],
  ])("kind %j", (kind, shown) => {
    expect(problems(cycle({ kind, rate: 2 }))).toEqual([
      `layers[0].cycle.kind: ${shown} is not one of ${KINDS}`,
    ]);
  });
  it("checks the rest of a layer whose kind is unknown", () => {
    expect(problems({ layers: [{ cycle: { kind: "square" }, rate: 500, depth: [0.5, 0.1] }] })).toEqual([
      `layers[0].cycle.kind: "square" is not one of ${KINDS}`,
      "layers[0].rate: 500 is outside [1, 120] breaths/min",
      "layers[0].depth: [0.5, 0.1] must rise (low < high)",
    ]);
  });
  it("checks times of an unknown domain against the absolute limit", () => {
    expect(problems(cycle({ kind: "keyframe", domain: "sec", keyframes: frames([0, 0], [70, 1]) }))).toEqual([
      'layers[0].cycle.domain: "sec" is not one of relative, absolute',
      "layers[0].cycle.keyframes[1].time: 70 is outside [0, 60] s",
    ]);
  });
  it("reports missing fields", () => {
    expect(problems({})).toEqual(["layers: missing (a pattern needs at least one layer)"]);
    expect(problems({ layers: [{}] })).toEqual(["layers[0].cycle: missing"]);
    expect(problems({ layers: [{ cycle: {} }] })).toEqual([
      `layers[0].cycle.kind: missing (one of ${KINDS})`,
    ]);
    expect(problems(cycle({ kind: "hold" }))).toEqual(["layers[0].cycle.duration: missing (seconds)"]);
    expect(problems(cycle({ kind: "keyframe" }))).toEqual([
      "layers[0].cycle.keyframes: missing (a list of {time, volume})",
    ]);
    expect(problems(cycle({ kind: "keyframe", keyframes: [{ time: 0 }, { volume: 0.2 }, {}] }))).toEqual([
      "layers[0].cycle.keyframes[0].volume: missing",
      "layers[0].cycle.keyframes[1].time: missing",
      "layers[0].cycle.keyframes[2].time: missing",
      "layers[0].cycle.keyframes[2].volume: missing",
    ]);
    expect(problems({ layers: [{ name: 7, rate: 0, repeat: 0 }, { cycle: { kind: "linear" } }] })).toEqual([
      "layers[0].name: 7 is not a string",
      "layers[0].cycle: missing",
      "layers[0].rate: 0 is outside [1, 120] breaths/min",
      "layers[0].repeat: 0 is outside [1, 1000000]",
    ]);
  });
  it.each([
    [[1, 2], "[1, 2]"],
    ["linear", '"linear"'],
    [null, "null"],
    [3, "3"],
    [true, "true"],
    [[{ layers: [] }], "a list of 1"],
    [undefined, "undefined"],
    [new Map(), "Map"],
  ])("a pattern must be an object: %j", (raw, shown) => {
    expect(problems(raw)).toEqual([`pattern: ${shown} is not an object`]);
  });
  it.each([
    [[], "[]"],
    [{}, "an object"],
    [null, "null"],
    ["neutral", '"neutral"'],
    [1, "1"],
  ])("layers must be a non-empty list: %j", (layers, shown) => {
    expect(problems({ layers })).toEqual([`layers: ${shown} is not a non-empty list of layers`]);
  });
  it.each([
    ["15", '"15"'],
    [true, "true"],
    [false, "false"],
    [null, "null"],
    [[15], "[15]"],
    [{ bpm: 15 }, "an object"],
    ["", '""'],
    [[], "[]"],
  ])("a number of the wrong type: %j", (value, shown) => {
    expect(problems(linear({ rate: value }))).toEqual([`layers[0].rate: ${shown} is not a number`]);
    expect(problems({ balance: value, ...linear() })).toEqual([`balance: ${shown} is not a number`]);
    expect(problems(cycle({ kind: "hold", duration: value }))).toEqual([
      `layers[0].cycle.duration: ${shown} is not a number`,
    ]);
    expect(
      problems(
        cycle({
          kind: "keyframe",
          keyframes: [
            { time: 0, volume: 0.1 },
            { time: value, volume: 0.2 },
          ],
        }),
      ),
    ).toEqual([`layers[0].cycle.keyframes[1].time: ${shown} is not a number`]);
  });
  it("wants a list of keyframe objects", () => {
    expect(
      problems(
        cycle({
          kind: "keyframe",
          keyframes: [[0, 0.1], { time: 0.5, volume: 0.3 }, 1, { time: 1, volume: 0 }],
        }),
      ),
    ).toEqual([
      "layers[0].cycle.keyframes[0]: [0, 0.1] is not a {time, volume} object",
      "layers[0].cycle.keyframes[2]: 1 is not a {time, volume} object",
    ]);
    expect(problems(cycle({ kind: "spline", keyframes: [{ time: 0, volume: 0 }] }))).toEqual([
      "layers[0].cycle.keyframes: a list of 1 is not a list of at least 2 keyframes",
    ]);
  });
});

// ----- NaN, infinities, formatting -----------------------------------------------------------------
describe("non-finite numbers and the formatting of values", () => {
  it.each([
    [NaN, "NaN"],
    [Infinity, "Infinity"],
    [-Infinity, "-Infinity"],
    [JSON.parse("1e400"), "Infinity"],
  ])("%s", (x, shown) => {
    expect(
      problems({
        balance: x,
        layers: [
          {
            cycle: { kind: "linear", ie_ratio: x, post_inspiratory_pause: x },
            rate: x,
            depth: [x, 0.3],
            repeat: x,
            balance: x,
            irregularity: x,
          },
        ],
      }),
    ).toEqual([
      `balance: ${shown} is not a finite number`,
      `layers[0].cycle.ie_ratio: ${shown} is not a finite number`,
      `layers[0].cycle.post_inspiratory_pause: ${shown} is not a finite number`,
      `layers[0].rate: ${shown} is not a finite number`,
      `layers[0].depth[0]: ${shown} is not a finite number`,
      `layers[0].repeat: ${shown} is not a whole number or "infinite"`,
      `layers[0].balance: ${shown} is not a finite number`,
      `layers[0].irregularity: ${shown} is not a finite number`,
    ]);
  });
  it("reads integers too large for a double as infinite, as JSON.parse does", () => {
    const huge = "1" + "0".repeat(400);
    expect(
      problems(
        JSON.parse(
          `{"layers": [{"cycle": {"kind": "hold", "duration": ${huge}}, "repeat": ${huge}},` +
            ` {"cycle": {"kind": "linear"}, "rate": -${huge}}]}`,
        ),
      ),
    ).toEqual([
      "layers[0].cycle.duration: Infinity is not a finite number",
      'layers[0].repeat: Infinity is not a whole number or "infinite"',
      "layers[1].rate: -Infinity is not a finite number",
    ]);
  });
  it.each([
    [200.0, "200"],
    [0.1 + 0.2, "0.30000000000000004"],
    [1e-7, "1e-7"],
    [0.000001, "0.000001"],
    [120.00000000000001, "120.00000000000001"],
    [-0.0, "0"],
    [1e21, "1e+21"],
    [123456789.125, "123456789.125"],
    [5e-324, "5e-324"],
    [1.7976931348623157e308, "1.7976931348623157e+308"],
    [2 ** 53 + 1, "9007199254740992"],
  ])("shows %s as ECMAScript does", (rate, shown) => {
    expect(problems(linear({ rate }))).toEqual([`layers[0].rate: ${shown} is outside [1, 120] breaths/min`]);
  });
  it("shows strings as JSON, lists and objects briefly", () => {
    expect(problems(cycle({ kind: 'Li"né\\ar' }))).toEqual([
      `layers[0].cycle.kind: "Li\\"né\\\\ar" is not one of ${KINDS}`,
    ]);
    expect(problems(cycle({ kind: "tab\there" }))).toEqual([
      `layers[0].cycle.kind: "tab\\there" is not one of ${KINDS}`,
    ]);
    expect(show([0.05, 0.25])).toBe("[0.05, 0.25]");
    expect(show([1, "a", null, true])).toBe('[1, "a", null, true]');
    expect(show([1, 2, 3, 4, 5, 6, 7])).toBe("a list of 7");
    expect(show([[1]])).toBe("a list of 1");
    expect(show({})).toBe("an object");
  });
});

// ----- order of problems, paths -------------------------------------------------------------------
describe("document order and paths", () => {
  it("reports every problem in document order", () => {
    expect(
      problems({
        name: 1,
        balance: 2,
        extra: true,
        layers: [
          {
            cycle: {
              kind: "keyframe",
              keyframes: [
                { time: 0.2, volume: 0.1 },
                { time: 0.1, volume: 1.2 },
                { time: 0.9, volume: 0.1 },
              ],
              post_expiratory_pause: 40,
            },
            rate: 0,
            repeat: "infinite",
            balance: 3,
            irregularity: 1,
          },
          { gesture: "nope" },
          "oops",
          { cycle: { kind: "linear", ie_ratio: 20 }, depth: [0.4, 0.2], repeat: 5 },
        ],
      }),
    ).toEqual([
      "extra: unknown field (expected one of name, description, balance, layers)",
      "name: 1 is not a string",
      "balance: 2 is outside [0, 1]",
      "layers[0].cycle.keyframes[0].time: 0.2 must be 0 (a cycle starts at the onset of inspiration)",
      "layers[0].cycle.keyframes[1].time: 0.1 is before 0.2",
      "layers[0].cycle.keyframes[1].volume: 1.2 is outside [0, 1]",
      "layers[0].cycle.keyframes[2].time: 0.9 must be 1 (the end of a relative cycle)",
      "layers[0].cycle.post_expiratory_pause: 40 is outside [0, 30] s",
      "layers[0].rate: 0 is outside [1, 120] breaths/min",
      'layers[0].repeat: "infinite" hides the layers after it (layers[1] would never play)',
      "layers[0].balance: 3 is outside [0, 1]",
      "layers[0].irregularity: 1 is outside [0, 0.5]",
      `layers[1].gesture: "nope" is not a gesture (one of ${GESTURE_LIST})`,
      'layers[2]: "oops" is not an object',
      "layers[3].cycle.ie_ratio: 20 is outside [0.1, 10]",
      "layers[3].depth: [0.4, 0.2] must rise (low < high)",
      'layers[3].repeat: 5 ends the pattern: the last layer must repeat "infinite"',
    ]);
  });
  it("checks layer fields in their documented order", () => {
    expect(
      layerProblems({
        irregularity: 9,
        balance: 9,
        repeat: 0,
        depth: 9,
        rate: 0,
        cycle: { kind: "x" },
        name: 9,
        zzz: 1,
      }),
    ).toEqual([
      `layer.zzz: unknown field (expected one of ${LAYER_FIELDS})`,
      "layer.name: 9 is not a string",
      `layer.cycle.kind: "x" is not one of ${KINDS}`,
      "layer.rate: 0 is outside [1, 120] breaths/min",
      "layer.depth: 9 is not a [low, high] pair",
      "layer.repeat: 0 is outside [1, 1000000]",
      "layer.balance: 9 is outside [0, 1]",
      "layer.irregularity: 9 is outside [0, 0.5]",
    ]);
  });
  it("prefixes paths", () => {
    expect(layerProblems({ cycle: { kind: "hold" } }, GESTURES, "push")).toEqual([
      "push.cycle.duration: missing (seconds)",
    ]);
    const where = "states.pain.pattern";
    expect(problems(3, GESTURES, where)).toEqual([`${where}: 3 is not an object`]);
    expect(
      problems(
        {
          balance: 7,
          foo: 1,
          layers: [
            { cycle: { kind: "keyframe", keyframes: frames([0, 0], [0.5, 0.3], [0.3, 0.2], [1, 0]) } },
            { gesture: "sigh" },
          ],
        },
        GESTURES,
        where,
      ),
    ).toEqual([
      `${where}.foo: unknown field (expected one of name, description, balance, layers)`,
      `${where}.balance: 7 is outside [0, 1]`,
      `${where}.layers[0].cycle.keyframes[2].time: 0.3 is before 0.5`,
      `${where}.layers[1]: a gesture cannot be the last layer (it ends; the last layer repeats forever)`,
    ]);
  });
});

// ----- the library -----------------------------------------------------------------------------------
const SPEC = fileURLToPath(new URL("../../spec/", import.meta.url));
const readSpec = (name: string) => JSON.parse(readFileSync(SPEC + name, "utf8")) as Raw;

describe("the preset library", () => {
  it("loads the shipped files", () => {
    expect([...affects().keys()]).toEqual([...STATES]);
    expect(affects().get("pain")?.pattern.layers[0].cycle.postInspiratoryPause).toBe(1);
    expect([...gestures().keys()].sort()).toEqual(GESTURE_LIST.split(", "));
    expect(neutral().layers[0].rate).toBe(15);
    const study = readSpec("study.json") as { states: Record<string, { event_time?: number }> };
    expect(state("startle").eventTime).toBe(study.states["startle"].event_time);
    expect(state("panic").eventTime).toBeNull();
    expect(affect("neutral")).toBe(neutral());
  });
  it("lists the valid names of an unknown state", () => {
    expect(() => affect("glee")).toThrow(UnknownNameError);
    expect(() => affect("glee")).toThrow(/^state: "glee" is not one of neutral, excitement, relaxation/);
    expect(() => state("neutral")).toThrow(/^state: "neutral" is not one of excitement, relaxation/);
  });
  it("tells where problems live", () => {
    const doc = readSpec("affects.json") as any; // eslint-disable-line @typescript-eslint/no-explicit-any
    doc.gestures.sigh.layers[0].cycle.keyframes[1].volume = 1.38;
    doc.gestures.yawn.layers[0].repeat = "infinite";
    doc.states.pain.pattern.layers[0].rate = 400;
    doc.states.disgust.event.layers[1].cycle.keyframes[1].time = 90;
    doc.states.joy.pattern.layers[0].gesture = "giggle";
    let error: unknown;
    try {
      loadLibrary(doc, readSpec("study.json"));
    } catch (e) {
      error = e;
    }
    expect(error).toBeInstanceOf(PatternError);
    expect((error as PatternError).problems).toEqual([
      "gestures.sigh.layers[0].cycle.keyframes[1].volume: 1.38 is outside [0, 1]",
      'gestures.yawn: a gesture must end (no layer may repeat "infinite")',
      "states.pain.pattern.layers[0].rate: 400 is outside [1, 120] breaths/min",
      "states.disgust.event.layers[1].cycle.keyframes[1].time: 90 is outside [0, 60] s",
      `states.joy.pattern.layers[0].gesture: "giggle" is not a gesture (one of ${GESTURE_LIST})`,
    ]);
    const bad = readSpec("affects.json") as any; // eslint-disable-line @typescript-eslint/no-explicit-any
    bad.neutral.layers[0].depth = [0.25, 0.05];
    expect(() => loadLibrary(bad, readSpec("study.json"))).toThrow(
      "neutral.layers[0].depth: [0.25, 0.05] must rise (low < high)",
    );
    expect(loadLibrary(readSpec("affects.json"), readSpec("study.json"))).toBeInstanceOf(Library);
  });
});

// ----- commands --------------------------------------------------------------------------------------
function quiet(): Breather {
  return new Breather(
    loadPattern({ layers: [{ name: "quiet", cycle: { kind: "linear" }, rate: 15, depth: [0.05, 0.25] }] }),
  );
}

function refused(fn: () => void): string {
  try {
    fn();
  } catch (error) {
    expect(error).toBeInstanceOf(RespiraError);
    return (error as Error).message;
  }
  throw new Error("the command was accepted");
}

describe("refused commands", () => {
  it("give the messages of the Python engine and change nothing", () => {
    const b = quiet();
    b.update(1.25);
    b.push(loadLayer({ name: "queued", cycle: { kind: "linear" }, rate: 30 }));
    const before = JSON.stringify(b.state());
    const volume = b.volume();
    const any = b as unknown as Record<string, (...args: unknown[]) => void>;
    const cases: [() => void, string][] = [
      [() => b.setRate(0), "rate: 0 is outside [1, 120] breaths/min"],
      [() => b.setRate(NaN), "rate: NaN is not a finite number"],
      [() => b.setRate(200), "rate: 200 is outside [1, 120] breaths/min"],
      [() => any["setRate"].call(b, "fast"), 'rate: "fast" is not a finite number'],
      [() => any["setRate"].call(b, true), "rate: true is not a finite number"],
      [
        () => any["setRate"].call(b, 30, "later"),
        'transition: "later" is not one of at_cycle_end, immediate',
      ],
      [() => b.setDepth(0.3, 0.2), "depth: [0.3, 0.2] must rise (low < high)"],
      [() => b.setDepth(-0.1, 0.2), "depth[0]: -0.1 is outside [0, 1]"],
      [() => b.setDepth(0.1, 1.5), "depth[1]: 1.5 is outside [0, 1]"],
      [() => b.setDepth(0.1, 0.3, "immediate", 100), "ramp: 100 is outside [0.05, 60] s"],
      [() => b.setDepth(0.1, 0.3, "immediate", 0), "ramp: 0 is outside [0.05, 60] s"],
      [() => b.setBalance(1.5), "balance: 1.5 is outside [0, 1]"],
      [() => b.setBalance(0.2, -1), "ramp: -1 is outside [0.05, 60] s"],
      [() => b.push([]), "push: expected a Layer or a non-empty sequence of Layers"],
      [
        () => any["push"].call(b, [{ cycle: {} }]),
        "push: expected a Layer or a non-empty sequence of Layers",
      ],
      [
        () => any["push"].call(b, loadLayer({ cycle: { kind: "hold", duration: 1 } }), "soon"),
        'transition: "soon" is not one of at_cycle_end, immediate',
      ],
      [() => b.gesture("sneeze"), 'gesture: "sneeze" is not one of laugh, sigh, startle, yawn'],
      [
        () => any["gesture"].call(b, "sigh", "now"),
        'transition: "now" is not one of at_cycle_end, immediate',
      ],
      [() => b.suspend(0), "seconds: 0 is outside [0.05, 60] s"],
      [() => b.suspend(61), "seconds: 61 is outside [0.05, 60] s"],
      [() => b.suspend(-1), "seconds: -1 is outside [0.05, 60] s"],
      [() => b.suspend(NaN), "seconds: NaN is not a finite number"],
      [() => b.update(-1), "dt: -1 is outside [0, 3600] s"],
      [() => b.update(Infinity), "dt: Infinity is outside [0, 3600] s"],
      [() => b.update(3600.5), "dt: 3600.5 is outside [0, 3600] s"],
      [() => any["update"].call(b, "0.1"), 'dt: "0.1" is outside [0, 3600] s'],
      [() => any["update"].call(b, null), "dt: null is outside [0, 3600] s"],
      [() => any["setPattern"].call(b, "panic"), "set_pattern: expected a Pattern"],
      [
        () => loadLayer({ cycle: { kind: "linear" }, rate: 500 }),
        "layer.rate: 500 is outside [1, 120] breaths/min",
      ],
    ];
    for (const [fn, message] of cases) expect(refused(fn)).toBe(message);
    expect(JSON.stringify(b.state())).toBe(before);
    expect(b.volume()).toBe(volume);
    b.update(3); // the queued push still applies at 4 s
    expect(b.layers).toEqual(["queued", "quiet"]);
  });
  it("limits the stack and the queue to 64", () => {
    const b = quiet();
    const one = loadLayer({ cycle: { kind: "linear" }, rate: 60 });
    b.push(one, "immediate");
    for (let i = 0; i < 62; i++) b.push(one); // queued pushes count: 2 + 62 = 64 layers
    expect(refused(() => b.push(one))).toBe("push: the stack holds at most 64 layers");
    b.setPattern(neutral(), "immediate"); // supersedes the queue
    for (let i = 0; i < 64; i++) b.setPattern(neutral());
    expect(refused(() => b.push(one))).toBe("push: 64 commands already wait for the cycle end");
    expect(refused(() => b.setPattern(neutral()))).toBe(
      "set_pattern: 64 commands already wait for the cycle end",
    );
    b.setPattern(neutral(), "immediate"); // supersedes the queue
    expect(JSON.stringify(b.state().queued)).toBe("[]");
    for (let i = 0; i < 63; i++) b.push(one, "immediate");
    expect(b.layers).toHaveLength(64);
    expect(refused(() => b.push(one, "immediate"))).toBe("push: the stack holds at most 64 layers");
    b.pop("immediate");
    expect(b.layers).toHaveLength(63);
  });
  it("refuses to pop the base and bad breathers", () => {
    const b = quiet();
    expect(refused(() => b.pop())).toBe("pop: the base layer cannot be popped (it is all that is left)");
    expect(() => new Breather("panic" as never)).toThrow(CommandError);
    expect(refused(() => new Breather(neutral(), { seed: -1 }))).toBe(
      "seed: -1 is not an integer in [0, 4294967295]",
    );
    expect(refused(() => new Breather(neutral(), { seed: 1.5 }))).toBe(
      "seed: 1.5 is not an integer in [0, 4294967295]",
    );
    expect(refused(() => new Breather(neutral(), { balance: 2 }))).toBe("balance: 2 is outside [0, 1]");
    const hold = new Breather(loadPattern({ layers: [{ cycle: { kind: "hold", duration: 1 } }] }));
    expect(refused(() => hold.setRate(20))).toBe("set_rate: no layer on the stack has a relative cycle");
    expect(refused(() => hold.setDepth(0.1, 0.2))).toBe("set_depth: no layer on the stack has a depth");
  });
  it("builds layers and patterns by hand too, checked like JSON ones", () => {
    const b = quiet();
    const sine = Cycle.periodic("sine");
    b.push(new Layer(sine, { name: "hand", rate: 60 }), "immediate");
    expect(b.layers).toEqual(["hand", "quiet"]);
    expect(new Layer(sine).depth).toEqual([0.05, 0.25]);
    const frames = Cycle.keyframes("keyframe", "relative", [0, 0.5, 1], [0.1, 0.4, 0.1]);
    expect(new Layer(frames).depth).toEqual([0.1, 0.4]);
    expect(new Layer(Cycle.hold(1)).depth).toEqual([0, 0]);
    const layerProblems = (fn: () => unknown) => {
      try {
        fn();
      } catch (error) {
        expect(error).toBeInstanceOf(PatternError);
        return (error as PatternError).problems;
      }
      return [];
    };
    expect(
      layerProblems(
        () =>
          new Layer("sine" as never, {
            name: 3 as never,
            rate: 200,
            depth: [0.3, 0.2],
            repeat: 1.5,
            balance: 2,
            irregularity: -1,
          }),
      ),
    ).toEqual([
      'cycle: "sine" is not a Cycle',
      "name: 3 is not a string",
      "rate: 200 is outside [1, 120] breaths/min",
      "repeat: 1.5 is not a whole number in [1, 1000000] or math.inf",
      "balance: 2 is outside [0, 1]",
      "irregularity: -1 is outside [0, 0.5]",
    ]);
    expect(layerProblems(() => new Layer(sine, { depth: [0.3, 0.2] }))).toEqual([
      "depth: [0.3, 0.2] must rise (low < high)",
    ]);
    expect(layerProblems(() => new Layer(sine, { depth: [0.3] as never }))).toEqual([
      "depth: [0.3] is not a (low, high) pair",
    ]);
    const forever = new Layer(sine, { repeat: INFINITE });
    expect(layerProblems(() => new Pattern([forever, new Layer(sine)], { balance: -1 }))).toEqual([
      "layers[0].repeat: infinite hides the layers after it (layers[1] would never play)",
      "layers[1].repeat: 1 ends the pattern: the last layer must repeat forever",
      "balance: -1 is outside [0, 1]",
    ]);
    expect(layerProblems(() => new Pattern([]))).toEqual(["layers: expected a non-empty tuple of Layers"]);
    expect(new Pattern([new Layer(sine), forever]).layers).toHaveLength(2);
  });
});
