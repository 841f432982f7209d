/**
 * options.ts: every option's accepted values and its message for bad ones, for the render mode's
 * values (`stage`, `seek`, `frame`) and the live viewer's URL parameters (text); and that both
 * modes answer alike where they take the same option (state, condition, seed).
 */

import { Breather, IMMEDIATE, affect } from "respira";
import { describe, expect, it } from "vitest";

import {
  MAX_TIME,
  SEED_MAX,
  STAGE_OPTIONS,
  checkBoolean,
  checkCondition,
  checkFps,
  checkFrameOptions,
  checkModel,
  checkPixels,
  checkSeed,
  checkStageOptions,
  checkState,
  checkTime,
  readLiveUrl,
  show,
  urlDepth,
  urlFlag,
  urlMode,
  urlNumber,
  urlSeed,
  type Checked,
} from "../src/options.js";
import { CHOICES, PRESET_SETS } from "../src/presets.js";

const STATES =
  "neutral, excitement, relaxation, focus, pain, relief, boredom, anger, fear, panic, disgust, surprise, startle, sadness, joy";
const VALID = { state: "joy", condition: "control", width: 64, height: 64, fps: 30 } as const;

/** The value of an accepted option (fails the test with its message otherwise). */
function value<T>(c: Checked<T>): T {
  if (!c.ok) throw new Error(`refused: ${c.message}`);
  return c.value;
}

/** The message of a refused option (fails the test otherwise). */
function message<T>(c: Checked<T> | null): string {
  if (c === null) throw new Error("absent");
  if (c.ok) throw new Error(`accepted: ${JSON.stringify(c.value)}`);
  return c.message;
}

/** The live viewer's reading of one URL parameter. */
function url(name: string, text: string) {
  return readLiveUrl(new URLSearchParams([[name, text]]));
}

describe("show", () => {
  it("names values as JSON, absent ones as missing", () => {
    expect(show("calm")).toBe('"calm"');
    expect(show(-1)).toBe("-1");
    expect(show(64.5)).toBe("64.5");
    expect(show(true)).toBe("true");
    expect(show(null)).toBe("null");
    expect(show(undefined)).toBe("missing");
    expect(show([1, 2])).toBe("[1,2]");
  });
});

describe("state", () => {
  it("accepts neutral and the 14 states, in the paper's order", () => {
    expect(CHOICES.join(", ")).toBe(STATES);
    for (const s of CHOICES) expect(value(checkState(s))).toBe(s);
  });

  it.each([
    ["calm", '"calm"'],
    ["", '""'],
    ["Panic", '"Panic"'],
    [" panic", '" panic"'],
    ["NaN", '"NaN"'],
    [5, "5"],
    [null, "null"],
    [undefined, "missing"],
    [["panic"], '["panic"]'],
  ])("refuses %j, naming it", (v, shown) => {
    expect(message(checkState(v))).toBe(`state: ${shown} is not one of ${STATES}`);
  });
});

describe("condition", () => {
  it("accepts expressive and control", () => {
    expect(value(checkCondition("expressive"))).toBe("expressive");
    expect(value(checkCondition("control"))).toBe("control");
  });

  it.each([
    ["both", '"both"'],
    ["", '""'],
    ["Control", '"Control"'],
    [1, "1"],
    [undefined, "missing"],
  ])("refuses %j", (v, shown) => {
    expect(message(checkCondition(v))).toBe(`condition: ${shown} is not one of control, expressive`);
  });
});

describe("seed", () => {
  it("accepts the integers of [0, 2^32 - 1]", () => {
    for (const n of [0, 1, 12345, SEED_MAX]) expect(value(checkSeed(n))).toBe(n);
    expect(SEED_MAX).toBe(4294967295);
  });

  it.each([
    [-1, "-1"],
    [SEED_MAX + 1, "4294967296"],
    [1.5, "1.5"],
    [NaN, "null"],
    [Infinity, "null"],
    ["5", '"5"'],
    [null, "null"],
    [true, "true"],
  ])("refuses %j", (v, shown) => {
    // JSON has no NaN or Infinity: they are named null (as before the options moved here)
    expect(message(checkSeed(v))).toBe(`seed: ${shown} is not an integer in [0, 4294967295]`);
  });
});

describe("render mode: booleans, sizes, fps, model, time", () => {
  it("booleans are true or false", () => {
    expect(value(checkBoolean("idle", true))).toBe(true);
    expect(value(checkBoolean("idle", false))).toBe(false);
    expect(message(checkBoolean("idle", "yes"))).toBe('idle: "yes" is not true or false');
    expect(message(checkBoolean("present", 1))).toBe("present: 1 is not true or false");
    expect(message(checkBoolean("idle", undefined))).toBe("idle: missing is not true or false");
  });

  it("sizes are whole numbers of pixels in [16, 4096]", () => {
    for (const n of [16, 64, 4096]) expect(value(checkPixels("width", n))).toBe(n);
    const why = "is not a whole number of pixels in [16, 4096]";
    expect(message(checkPixels("width", 15))).toBe(`width: 15 ${why}`);
    expect(message(checkPixels("height", 4097))).toBe(`height: 4097 ${why}`);
    expect(message(checkPixels("width", 64.5))).toBe(`width: 64.5 ${why}`);
    expect(message(checkPixels("width", "64"))).toBe(`width: "64" ${why}`);
    expect(message(checkPixels("width", NaN))).toBe(`width: null ${why}`);
    expect(message(checkPixels("height", undefined))).toBe(`height: missing ${why}`);
  });

  it("fps is a number in [1, 240], not necessarily whole", () => {
    for (const n of [1, 29.97, 30, 240]) expect(value(checkFps(n))).toBe(n);
    const why = "is not a number of frames per second in [1, 240]";
    for (const [v, shown] of [
      [0.5, "0.5"],
      [0, "0"],
      [241, "241"],
      [500, "500"],
      [NaN, "null"],
      [Infinity, "null"],
      ["30", '"30"'],
      [undefined, "missing"],
    ] as const) {
      expect(message(checkFps(v))).toBe(`fps: ${shown} ${why}`);
    }
  });

  it("a model is a non-empty URL, or absent (the default avatar)", () => {
    expect(value(checkModel("/models/x.vrm"))).toBe("/models/x.vrm");
    expect(value(checkModel(undefined))).toBeNull();
    expect(value(checkModel(null))).toBeNull();
    expect(message(checkModel(""))).toBe('model: "" is not a URL');
    expect(message(checkModel(3))).toBe("model: 3 is not a URL");
  });

  it("seek's time is in [0, 3600] s", () => {
    for (const t of [0, 0.517, 6, MAX_TIME]) expect(value(checkTime(t))).toBe(t);
    const why = "is not a time in [0, 3600] s";
    expect(message(checkTime(-1))).toBe(`t: -1 ${why}`);
    expect(message(checkTime(1e9))).toBe(`t: 1000000000 ${why}`);
    expect(message(checkTime(MAX_TIME + 0.001))).toBe(`t: 3600.001 ${why}`);
    expect(message(checkTime("1"))).toBe(`t: "1" ${why}`);
    expect(message(checkTime(NaN))).toBe(`t: null ${why}`);
    expect(message(checkTime(undefined))).toBe(`t: undefined ${why}`);
  });
});

describe("stage options", () => {
  it("fills in the defaults: seed 0, idle motion on, the default avatar", () => {
    const defaults = { seed: 0, idle: true, model: null, presets: "paper2010" };
    expect(value(checkStageOptions(VALID))).toEqual({ ...VALID, ...defaults });
    expect(
      value(checkStageOptions({ ...VALID, seed: null, idle: null, model: null, presets: null })),
    ).toEqual({ ...VALID, ...defaults });
    expect(
      value(
        checkStageOptions({
          ...VALID,
          seed: 7,
          idle: false,
          model: "/models/a.glb",
          presets: "respira2026",
        }),
      ),
    ).toEqual({ ...VALID, seed: 7, idle: false, model: "/models/a.glb", presets: "respira2026" });
  });

  it("knows the preset sets", () => {
    for (const name of PRESET_SETS)
      expect(value(checkStageOptions({ ...VALID, presets: name })).presets).toBe(name);
    expect(PRESET_SETS).toEqual(["paper2010", "respira2026"]);
  });

  it.each([
    ["now", 'options: "now" is not an object'],
    [null, "options: null is not an object"],
    [[1], "options: [1] is not an object"],
    [undefined, "options: undefined is not an object"],
    [{ ...VALID, speed: 2 }, `speed: unknown option (expected ${STAGE_OPTIONS.join(", ")})`],
    [{ ...VALID, state: "calm" }, `state: "calm" is not one of ${STATES}`],
    [{ ...VALID, condition: "both" }, 'condition: "both" is not one of control, expressive'],
    [{ ...VALID, width: 8 }, "width: 8 is not a whole number of pixels in [16, 4096]"],
    [{ ...VALID, height: 5000 }, "height: 5000 is not a whole number of pixels in [16, 4096]"],
    [{ ...VALID, width: 64.5 }, "width: 64.5 is not a whole number of pixels in [16, 4096]"],
    [{ ...VALID, fps: 500 }, "fps: 500 is not a number of frames per second in [1, 240]"],
    [{ ...VALID, fps: 0.5 }, "fps: 0.5 is not a number of frames per second in [1, 240]"],
    [
      { state: "joy", condition: "control", width: 64, height: 64 },
      "fps: missing is not a number of frames per second in [1, 240]",
    ],
    [{ ...VALID, seed: -1 }, "seed: -1 is not an integer in [0, 4294967295]"],
    [{ ...VALID, idle: "yes" }, 'idle: "yes" is not true or false'],
    [{ ...VALID, model: "" }, 'model: "" is not a URL'],
    [{ ...VALID, presets: "respira2025" }, 'presets: "respira2025" is not one of paper2010, respira2026'],
    [{ ...VALID, presets: "Paper2010" }, 'presets: "Paper2010" is not one of paper2010, respira2026'],
    [{ ...VALID, presets: 2026 }, "presets: 2026 is not one of paper2010, respira2026"],
    [{ ...VALID, presets: "" }, 'presets: "" is not one of paper2010, respira2026'],
  ])("refuses %j by name", (options, expected) => {
    expect(message(checkStageOptions(options))).toBe(expected);
  });

  it("says the first problem: unknown options, then in the order of the API", () => {
    expect(message(checkStageOptions({ state: "calm", condition: "both", speed: 1 }))).toMatch(
      /^speed: unknown option/,
    );
    expect(message(checkStageOptions({ state: "calm", condition: "both" }))).toMatch(/^state: "calm"/);
    expect(message(checkStageOptions({ state: "joy", condition: "both", width: 1 }))).toMatch(
      /^condition: "both"/,
    );
    expect(message(checkStageOptions({ ...VALID, width: 1, height: 1, fps: 0 }))).toMatch(/^width: 1/);
    expect(message(checkStageOptions({ ...VALID, fps: 0, seed: -1, idle: 1, model: 2 }))).toMatch(/^fps: 0/);
    expect(message(checkStageOptions({ ...VALID, seed: -1, idle: 1, model: 2 }))).toMatch(/^seed: -1/);
    expect(message(checkStageOptions({ ...VALID, idle: 1, model: 2 }))).toMatch(/^idle: 1/);
  });
});

describe("frame options", () => {
  it("presents by default; present: false draws without waiting; read gives the bytes", () => {
    expect(value(checkFrameOptions(undefined))).toEqual({ present: true, read: null });
    expect(value(checkFrameOptions({}))).toEqual({ present: true, read: null });
    expect(value(checkFrameOptions({ present: true }))).toEqual({ present: true, read: null });
    expect(value(checkFrameOptions({ present: false }))).toEqual({ present: false, read: null });
    expect(value(checkFrameOptions({ read: "yuv420p" }))).toEqual({ present: false, read: "yuv420p" });
    expect(value(checkFrameOptions({ read: "yuv420p", present: false }))).toEqual({
      present: false,
      read: "yuv420p",
    });
  });

  it.each([
    [{ read: "rgb" }, 'read: "rgb" is not "yuv420p"'],
    [
      { read: "yuv420p", present: true },
      "read and present: true cannot be combined (a read frame is not shown)",
    ],
    [{ present: 1 }, "present: 1 is not true or false"],
    [{ speed: 1 }, "speed: unknown option (expected present, read)"],
    ["now", 'options: "now" is not an object'],
    [null, "options: null is not an object"],
    [[], "options: [] is not an object"],
  ])("refuses %j", (options, expected) => {
    expect(message(checkFrameOptions(options))).toBe(expected);
  });
});

describe("URL parameters", () => {
  it("absent parameters are null; the defaults are the page's", () => {
    const u = readLiveUrl(new URLSearchParams(""));
    expect(u).toEqual({
      mode: null,
      state: null,
      condition: null,
      idle: null,
      plot: null,
      stats: null,
      seed: null,
      rate: null,
      depth: null,
      balance: null,
      model: null,
      connect: null,
      presets: null,
    });
  });

  it("presets: the render mode's rule, on the text", () => {
    expect(value(url("presets", "respira2026").presets as Checked<string>)).toBe("respira2026");
    expect(value(url("presets", "paper2010").presets as Checked<string>)).toBe("paper2010");
    expect(message(url("presets", "2026").presets)).toBe(
      'presets: "2026" is not one of paper2010, respira2026',
    );
  });

  it("mode is render or live", () => {
    expect(value(urlMode("render"))).toBe("render");
    expect(value(urlMode("live"))).toBe("live");
    expect(message(url("mode", "Render").mode)).toBe('mode: "Render" is not render (or live)');
    expect(message(url("mode", "").mode)).toBe('mode: "" is not render (or live)');
  });

  it("state and condition: the render mode's rules, on the text", () => {
    expect(value(url("state", "panic").state as Checked<string>)).toBe("panic");
    expect(message(url("state", "calm").state)).toBe(`state: "calm" is not one of ${STATES}`);
    expect(message(url("state", "").state)).toBe(`state: "" is not one of ${STATES}`);
    expect(value(url("condition", "control").condition as Checked<string>)).toBe("control");
    expect(message(url("condition", "both").condition)).toBe(
      'condition: "both" is not one of control, expressive',
    );
  });

  it("idle, plot and stats are 1/true or 0/false", () => {
    for (const name of ["idle", "plot", "stats"] as const) {
      expect(value(url(name, "1")[name] as Checked<boolean>)).toBe(true);
      expect(value(url(name, "true")[name] as Checked<boolean>)).toBe(true);
      expect(value(url(name, "0")[name] as Checked<boolean>)).toBe(false);
      expect(value(url(name, "false")[name] as Checked<boolean>)).toBe(false);
      for (const bad of ["maybe", "", "yes", "TRUE", "2", " 1"]) {
        expect(message(url(name, bad)[name])).toBe(`${name}: ${JSON.stringify(bad)} is not 1 or 0`);
      }
    }
    expect(message(urlFlag("idle", "maybe"))).toBe('idle: "maybe" is not 1 or 0');
  });

  it("seed: a number as Number() reads it, then the render mode's rule; the message quotes the text", () => {
    for (const [text, n] of [
      ["0", 0],
      ["7", 7],
      ["4294967295", SEED_MAX],
      ["1e3", 1000],
      [" 7 ", 7],
      ["0x10", 16],
    ] as const) {
      expect(value(urlSeed(text))).toBe(n);
    }
    // an empty seed is Number("") = 0, the default (as before the options moved here)
    expect(value(urlSeed(""))).toBe(0);
    const why = "is not an integer in [0, 4294967295]";
    for (const bad of ["-1", "4294967296", "1.5", "NaN", "abc", "Infinity", "1,2"]) {
      expect(message(url("seed", bad).seed)).toBe(`seed: ${JSON.stringify(bad)} ${why}`);
    }
  });

  it("rate and balance: numbers (the runtime checks their ranges)", () => {
    expect(value(url("rate", "30").rate as Checked<number>)).toBe(30);
    expect(value(url("rate", "500").rate as Checked<number>)).toBe(500); // the runtime refuses it, below
    expect(value(url("balance", "0.7").balance as Checked<number>)).toBe(0.7);
    expect(value(urlNumber("balance", "-3"))).toBe(-3);
    for (const name of ["rate", "balance"] as const) {
      for (const bad of ["", " ", "NaN", "fast", "Infinity", "1,2"]) {
        expect(message(url(name, bad)[name])).toBe(`${name}: ${JSON.stringify(bad)} is not a number`);
      }
    }
  });

  it('depth: two numbers "low,high" (the runtime checks them)', () => {
    expect(value(url("depth", "0.1,0.3").depth as Checked<[number, number]>)).toEqual([0.1, 0.3]);
    expect(value(urlDepth("0.6,0.25"))).toEqual([0.6, 0.25]); // falls: the runtime refuses it, below
    expect(value(urlDepth("a,b"))).toEqual([NaN, NaN]); // not numbers: the runtime names them
    for (const bad of ["", "0.3", "0.1,0.2,0.3", "0.1;0.3"]) {
      expect(message(url("depth", bad).depth)).toBe(`depth: ${JSON.stringify(bad)} is not "low,high"`);
    }
  });

  it("model: a URL, an empty one being none", () => {
    expect(url("model", "/models/x.vrm").model).toBe("/models/x.vrm");
    expect(url("model", "").model).toBeNull();
  });

  it("the ranges are the runtime's, with its own messages (what the page shows)", () => {
    const b = new Breather(affect("panic"));
    const refusal = (f: () => void) => {
      try {
        f();
        return null;
      } catch (e) {
        return (e as Error).message;
      }
    };
    expect(refusal(() => b.setRate(value(urlNumber("rate", "500")), IMMEDIATE))).toBe(
      "rate: 500 is outside [1, 120] breaths/min",
    );
    const [lo, hi] = value(urlDepth("0.6,0.25"));
    expect(refusal(() => b.setDepth(lo, hi, IMMEDIATE))).toBe("depth: [0.6, 0.25] must rise (low < high)");
    const [a, c] = value(urlDepth("a,b"));
    expect(refusal(() => b.setDepth(a, c, IMMEDIATE))).toBe("depth[0]: NaN is not a finite number");
    expect(refusal(() => b.setBalance(value(urlNumber("balance", "2"))))).toBe(
      "balance: 2 is outside [0, 1]",
    );
    expect(refusal(() => b.setRate(value(urlNumber("rate", "30")), IMMEDIATE))).toBeNull();
  });

  it("reads every parameter of one URL", () => {
    const u = readLiveUrl(
      new URLSearchParams("?state=calm&rate=500&idle=maybe&model=/models/nowhere.glb&seed=3&stats=1"),
    );
    expect(message(u.state)).toBe(`state: "calm" is not one of ${STATES}`);
    expect(value(u.rate as Checked<number>)).toBe(500);
    expect(message(u.idle)).toBe('idle: "maybe" is not 1 or 0');
    expect(value(u.seed as Checked<number>)).toBe(3);
    expect(value(u.stats as Checked<boolean>)).toBe(true);
    expect(u.model).toBe("/models/nowhere.glb");
    expect([u.mode, u.condition, u.plot, u.depth, u.balance]).toEqual([null, null, null, null, null]);
  });
});

describe("the live viewer and the render mode answer alike", () => {
  /** The render mode's answer for one option, the others valid. */
  const stage = (name: string, v: unknown) => {
    const c = checkStageOptions({ ...VALID, [name]: v });
    return c.ok ? { ok: true as const, value: (c.value as unknown as Record<string, unknown>)[name] } : c;
  };

  it.each([...CHOICES, "calm", "", "Panic", "panic ", "NEUTRAL", "control"])("state %j", (s) => {
    expect(url("state", s).state).toEqual(stage("state", s));
  });

  it.each(["expressive", "control", "both", "", "Expressive"])("condition %j", (s) => {
    expect(url("condition", s).condition).toEqual(stage("condition", s));
  });

  it.each(["paper2010", "respira2026", "respira", "", "PAPER2010"])("presets %j", (s) => {
    expect(url("presets", s).presets).toEqual(stage("presets", s));
  });

  it.each([0, 1, 2 ** 31, SEED_MAX, SEED_MAX + 1, -1, 1.5, -0.5, 1e21, NaN, Infinity, -Infinity])(
    "seed %d",
    (n) => {
      const live = url("seed", String(n)).seed as Checked<number>;
      const render = stage("seed", n);
      expect(live.ok).toBe(render.ok);
      if (live.ok && render.ok) expect(live.value).toBe(render.value);
      else if (!live.ok && !render.ok) {
        // the same words; each names the value as it was given (text in the URL, a number in stage())
        expect(live.message).toBe(`seed: ${JSON.stringify(String(n))} is not an integer in [0, 4294967295]`);
        expect(render.message.replace(/^seed: \S+ /, "")).toBe(live.message.replace(/^seed: "[^"]*" /, ""));
      }
    },
  );

  it("idle: 1/0 in the URL, true/false in stage(), the same two values", () => {
    expect(value(url("idle", "1").idle as Checked<boolean>)).toBe(
      value(stage("idle", true) as Checked<unknown>),
    );
    expect(value(url("idle", "0").idle as Checked<boolean>)).toBe(
      value(stage("idle", false) as Checked<unknown>),
    );
  });
});
