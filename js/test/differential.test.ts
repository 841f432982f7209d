/**
 * The differential test: random scenarios generated with the Python engine
 * (tools/differential/make_scenarios.py) replayed here; volumes, weights and event logs
 * must agree within the file's tolerance (1e-9), error messages and validation problems exactly.
 *
 * The file is read from $RESPIRA_SCENARIOS, default ../out/differential/scenarios.json (from the
 * repository root). It is required: a missing file fails the suite, it is never skipped.
 */

import { existsSync, readFileSync } from "node:fs";
import { resolve } from "node:path";
import { fileURLToPath } from "node:url";

import { describe, expect, it } from "vitest";

import { check, problemsOf, type Case, type ValidationCase } from "./runner.js";

const REPO = fileURLToPath(new URL("../../", import.meta.url));
const FILE = process.env["RESPIRA_SCENARIOS"]
  ? resolve(process.env["RESPIRA_SCENARIOS"])
  : resolve(REPO, "out/differential/scenarios.json");
const MIN_CASES = 1000;

interface Scenarios {
  generator: string;
  seed: number;
  count: number;
  tolerance: number;
  coverage: Record<string, number>;
  cases: Case[];
  validation: ValidationCase[];
}

const doc: Scenarios | null = existsSync(FILE) ? (JSON.parse(readFileSync(FILE, "utf8")) as Scenarios) : null;

describe("differential scenarios file", () => {
  it(`exists (${FILE}; make it with python tools/differential/make_scenarios.py)`, () => {
    expect(doc, `missing ${FILE}`).not.toBeNull();
  });
  it(`holds at least ${MIN_CASES} scenarios and validation cases`, () => {
    expect(doc?.cases.length ?? 0).toBeGreaterThanOrEqual(MIN_CASES);
    expect(doc?.validation.length ?? 0).toBeGreaterThanOrEqual(MIN_CASES);
  });
});

if (doc !== null) {
  const tolerance = doc.tolerance;
  describe("differential: breather scenarios", () => {
    for (const c of doc.cases) {
      it(c.description, () => {
        expect(check(c, tolerance)).toEqual([]);
      });
    }
  });
  describe("differential: validation", () => {
    for (const v of doc.validation) {
      it(v.description, () => {
        expect(problemsOf(v)).toEqual(v.problems);
      });
    }
  });
}
