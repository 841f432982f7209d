/**
 * The conformance vectors of spec/vectors/ (format: spec/vectors/README.md): one test per case.
 * The vectors' expectations come from the Python engine; this runtime must agree within each
 * file's tolerance, events exactly, and raise the same error messages.
 */

import { readdirSync, readFileSync, statSync } from "node:fs";
import { join, relative } from "node:path";
import { fileURLToPath } from "node:url";

import { describe, expect, it } from "vitest";

import { check, problemsOf, type Case, type ValidationCase } from "./runner.js";

const ROOT = fileURLToPath(new URL("../../spec/vectors/", import.meta.url));

function walk(dir: string): string[] {
  const out: string[] = [];
  for (const name of readdirSync(dir).sort()) {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) out.push(...walk(path));
    else if (name.endsWith(".json") && dir !== ROOT.replace(/\/$/, "")) out.push(path);
  }
  return out;
}

const files = walk(ROOT);

describe("spec/vectors", () => {
  it("has vector files", () => {
    expect(files.length).toBeGreaterThan(0);
  });
});

for (const file of files) {
  const rel = relative(ROOT, file);
  const doc = JSON.parse(readFileSync(file, "utf8")) as {
    description: string;
    tolerance?: number;
    cases: unknown[];
  };
  describe(rel, () => {
    it("has cases", () => {
      expect(doc.cases.length).toBeGreaterThan(0);
    });
    if (rel.startsWith("validation/")) {
      for (const c of doc.cases as ValidationCase[]) {
        it(c.description, () => {
          expect(problemsOf(c)).toEqual(c.problems);
        });
      }
    } else {
      const tolerance = doc.tolerance ?? 1e-9;
      for (const c of doc.cases as Case[]) {
        it(c.description, () => {
          expect(check(c, tolerance)).toEqual([]);
        });
      }
    }
  });
}
