/**
 * Preset sets (spec/presets/*.json, spec/MODEL.md §11) in the TypeScript runtime: the overlay
 * loads into the same states as in Python. The breathing of each changed state is pinned by
 * spec/vectors/presets/respira2026.json (run by vectors.test.ts); here the loaded library's
 * patterns must be the patterns those vectors play.
 */

import { readFileSync } from "node:fs";
import { join } from "node:path";

import { describe, expect, it } from "vitest";

import {
  DEFAULT_PRESETS,
  PRESET_SETS,
  PatternError,
  STATES,
  UnknownNameError,
  applyPresets,
  checkPresets,
  gestures,
  affect,
  affects,
  library,
  loadLibrary,
  loadPattern,
  providePresets,
  state,
} from "../src/index.js";
import { readLibrary, specDir } from "../src/node.js";

const SPEC = specDir();
const read = (name: string): Record<string, unknown> =>
  JSON.parse(readFileSync(join(SPEC, name), "utf8")) as Record<string, unknown>;
const OVERLAY = read("presets/respira2026.json") as {
  changes: Record<string, { reason: string }>;
} & Record<string, unknown>;
const VECTORS = JSON.parse(readFileSync(join(SPEC, "vectors", "presets", "respira2026.json"), "utf8")) as {
  cases: { description: string; input: { pattern: unknown } }[];
};

describe("preset sets", () => {
  it("names the sets, paper2010 first and the default", () => {
    expect(PRESET_SETS).toEqual(["paper2010", "respira2026"]);
    expect(DEFAULT_PRESETS).toBe("paper2010");
    expect(() => checkPresets("paper2011")).toThrow(UnknownNameError);
    expect(() => readLibrary(SPEC, "Respira2026")).toThrow(
      'presets: "Respira2026" is not one of paper2010, respira2026',
    );
  });

  it("loads every state of the second set, with its changes and staging", () => {
    const paper = readLibrary(SPEC);
    const ours = readLibrary(SPEC, "respira2026");
    expect(paper.presets).toBe("paper2010");
    expect(ours.presets).toBe("respira2026");
    expect([...ours.affects().keys()]).toEqual([...STATES]);
    expect(ours.state("relaxation").duration).toBe(30);
    expect(ours.state("sadness").duration).toBe(24);
    expect(ours.state("surprise").still).toEqual(["suspension"]);
    expect(ours.state("disgust").still).toEqual(["suspension"]);
    expect(paper.state("surprise").still).toEqual([]);
    for (const name of STATES) {
      const change = OVERLAY.changes[name];
      expect(ours.state(name).change).toBe(change === undefined ? null : change.reason);
      expect(ours.state(name).presets).toBe("respira2026");
      if (change === undefined) {
        expect(ours.state(name).pattern).toEqual(paper.state(name).pattern);
        expect(ours.state(name).duration).toBe(paper.state(name).duration);
      }
    }
    expect(ours.gestures().get("laugh")).not.toEqual(paper.gestures().get("laugh"));
    expect(ours.gestures().get("sigh")).toEqual(paper.gestures().get("sigh"));
  });

  it("loads the patterns the set's vectors play (the same as Python's loader)", () => {
    const ours = readLibrary(SPEC, "respira2026");
    expect(VECTORS.cases.length).toBe(6);
    for (const c of VECTORS.cases) {
      const name = /^respira2026 (\w+):/.exec(c.description)?.[1] ?? "";
      const played = loadPattern(c.input.pattern, gestures(), name);
      expect(ours.state(name).pattern.layers, name).toEqual(played.layers);
    }
  });

  it("answers per call for a named set, as Python's state(name, presets)", () => {
    // the Node entry provides every set; the library in use stays paper2010
    expect(state("focus").pattern.layers[0]!.rate).toBe(35);
    expect(state("focus", "respira2026").pattern.layers[0]!.rate).toBe(20);
    expect(affect("focus", "respira2026").layers[0]!.rate).toBe(20);
    expect(affects("respira2026").get("relaxation")!.duration).toBe(30);
    expect(gestures("respira2026").get("laugh")).not.toEqual(gestures().get("laugh"));
    expect(library("respira2026")).toBe(library("respira2026")); // read once
    expect(() => state("focus", "paper2011")).toThrow(
      'presets: "paper2011" is not one of paper2010, respira2026',
    );
    providePresets("respira2026", null); // as in a browser that loaded only the paper's files
    try {
      expect(() => state("focus", "respira2026")).toThrow(
        'no respira2026 library loaded: call providePresets("respira2026", loadLibrary(',
      );
    } finally {
      providePresets("respira2026", readLibrary(SPEC, "respira2026"));
    }
    expect(state("focus", "respira2026").pattern.layers[0]!.rate).toBe(20);
  });

  it("names every problem of a broken overlay, and leaves the documents alone", () => {
    const affects = read("affects.json");
    const study = read("study.json");
    const before = JSON.stringify([affects, study]);
    const broken = JSON.parse(JSON.stringify(OVERLAY)) as Record<string, unknown> & {
      changes: Record<string, Record<string, unknown>>;
    };
    broken["base"] = "respira2026";
    delete broken.changes["focus"]!["reason"];
    broken.changes["joy"]!["stimulus"] = { length: 3 };
    broken.changes["glee"] = { reason: "r", sources: ["s"] };
    let problems: string[] = [];
    try {
      applyPresets(affects, study, broken);
    } catch (error) {
      expect(error).toBeInstanceOf(PatternError);
      problems = (error as PatternError).problems as string[];
    }
    expect(problems).toEqual([
      'presets.base: "respira2026" is not paper2010',
      "changes.focus.reason: a change needs its reason (text)",
      "changes.joy.stimulus.length: not a field of a stimulus",
      expect.stringMatching(/^changes\.glee: "glee" is not one of excitement, relaxation/),
    ]);
    expect(JSON.stringify([affects, study])).toBe(before);
    const still = JSON.parse(JSON.stringify(OVERLAY)) as {
      changes: Record<string, { stimulus?: Record<string, unknown> }>;
    };
    still.changes["surprise"]!.stimulus = { still: ["suspensoin"] };
    expect(() => loadLibrary(affects, study, still)).toThrow(
      'study.states.surprise.still: "suspensoin" names no layer of the pattern or event',
    );
  });

  // the same overlays, with the same problems, as python/tests/test_presets.py's SHAPES (twins)
  const SHAPES: [string, (d: Overlay) => void, string[]][] = [
    [
      "a gesture that is not an object",
      (d) => ((d["gestures"] as Record<string, unknown>)["laugh"] = 5),
      ["presets.gestures.laugh: expected an object with a list of layers, got 5"],
    ],
    [
      "a gesture without layers",
      (d) => ((d["gestures"] as Record<string, unknown>)["laugh"] = {}),
      ["presets.gestures.laugh: expected an object with a list of layers, got an object"],
    ],
    [
      "a pattern that is null",
      (d) => (d.changes["focus"]!["pattern"] = null),
      ["changes.focus.pattern: expected a pattern object, got null"],
    ],
    [
      "a duration that is text",
      (d) => ((d.changes["relaxation"]!["stimulus"] as Record<string, unknown>)["duration"] = "x"),
      ['changes.relaxation.stimulus.duration: "x" is not a length in (0, 3600] s'],
    ],
    [
      "a negative duration",
      (d) => ((d.changes["sadness"]!["stimulus"] as Record<string, unknown>)["duration"] = -1),
      ["changes.sadness.stimulus.duration: -1 is not a length in (0, 3600] s"],
    ],
    [
      "a face that is a number",
      (d) => (d.changes["focus"]!["stimulus"] = { face: 3 }),
      ["changes.focus.stimulus.face: expected an object (preset, weight, timing), got 3"],
    ],
    [
      "a face with bad fields",
      (d) =>
        (d.changes["focus"]!["stimulus"] = {
          face: { preset: "", weight: 2, timing: "later", size: 1 },
        }),
      [
        "changes.focus.stimulus.face.size: not a field of a face",
        'changes.focus.stimulus.face.preset: "" is not a preset name',
        "changes.focus.stimulus.face.weight: 2 is not a weight in [0, 1]",
        'changes.focus.stimulus.face.timing: "later" is not one of constant, event, gesture',
      ],
    ],
    [
      "an event time that is text",
      (d) => ((d.changes["surprise"]!["stimulus"] as Record<string, unknown>)["event_time"] = "2"),
      ['changes.surprise.stimulus.event_time: "2" is not a time ≥ 0 s'],
    ],
    [
      "no name, base or changes",
      (d) => {
        delete d["name"];
        delete d["base"];
        delete (d as Record<string, unknown>)["changes"];
      },
      [
        "presets.name: null is not a name",
        "presets.base: null is not paper2010",
        "presets.changes: expected an object, got null",
      ],
    ],
  ];
  for (const [what, change, problems] of SHAPES) {
    it(`names a misshapen overlay, not a crash: ${what}`, () => {
      const broken = JSON.parse(JSON.stringify(OVERLAY)) as Overlay;
      change(broken);
      let got: readonly string[] = [];
      try {
        applyPresets(read("affects.json"), read("study.json"), broken);
      } catch (error) {
        expect(error).toBeInstanceOf(PatternError);
        got = (error as PatternError).problems;
      }
      expect(got).toEqual(problems);
    });
  }

  it("names an event after the video's end", () => {
    const late = JSON.parse(JSON.stringify(OVERLAY)) as Overlay;
    (late.changes["surprise"]!["stimulus"] as Record<string, unknown>)["event_time"] = 12;
    expect(() => loadLibrary(read("affects.json"), read("study.json"), late)).toThrow(
      "study.states.surprise.event_time: 12 is not before the video's end (10 s)",
    );
  });
});

type Overlay = Record<string, unknown> & { changes: Record<string, Record<string, unknown>> };
