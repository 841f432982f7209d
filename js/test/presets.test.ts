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
  loadLibrary,
  loadPattern,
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
});
