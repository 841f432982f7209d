/**
 * Checks conformance cases (spec/vectors/README.md) against what the TypeScript breather does:
 * each case is played by src/script.ts's `play` (the one scenario player), and `check` lists
 * every difference from the expected samples. Shared by vectors.test.ts and
 * differential.test.ts.
 */

import {
  PatternError,
  gestures,
  loadPattern,
  play,
  type Input,
  type Sample,
  type Step,
} from "../src/node.js";

export type { Sample, Step };

export interface Case {
  description: string;
  input: Input;
  steps: Step[];
  expect: Sample[];
}

export interface ValidationCase {
  description: string;
  pattern: unknown;
  path?: string;
  problems: string[];
}

function near(a: number, b: number, tolerance: number): boolean {
  return Math.abs(a - b) <= tolerance;
}

/** Every difference between the samples of playing `c` and `c.expect` (empty: it conforms). */
export function check(c: Case, tolerance: number, limit = 10): string[] {
  // the layer stacks are recorded when the case expects them (the differential scenarios do)
  const { samples, problems } = play(c, { layers: c.expect.some((s) => s.layers !== undefined) });
  const out = [...problems];
  const add = (text: string) => {
    if (out.length < limit) out.push(text);
  };
  if (samples.length !== c.expect.length) {
    add(`${samples.length} samples recorded, ${c.expect.length} expected`);
  }
  const n = Math.min(samples.length, c.expect.length);
  for (let i = 0; i < n; i++) {
    const got = samples[i];
    const want = c.expect[i];
    const at = `sample ${i} (${JSON.stringify(want.label)})`;
    if (got.label !== want.label) add(`${at}: label ${JSON.stringify(got.label)}`);
    if (!near(got.time, want.time, tolerance)) add(`${at}: time ${got.time}, expected ${want.time}`);
    if (!near(got.volume, want.volume, tolerance))
      add(`${at}: volume ${got.volume}, expected ${want.volume}`);
    for (const k of ["breathChest", "breathBelly"] as const) {
      if (!near(got.weights[k], want.weights[k], tolerance)) {
        add(`${at}: weights.${k} ${got.weights[k]}, expected ${want.weights[k]}`);
      }
    }
    if (want.layers !== undefined && JSON.stringify(got.layers) !== JSON.stringify(want.layers)) {
      add(`${at}: layers ${JSON.stringify(got.layers)}, expected ${JSON.stringify(want.layers)}`);
    }
    if (got.events.length !== want.events.length) {
      add(
        `${at}: ${got.events.length} events ${JSON.stringify(got.events.map((e) => e.type))}, ` +
          `expected ${want.events.length} ${JSON.stringify(want.events.map((e) => e.type))}`,
      );
    }
    const m = Math.min(got.events.length, want.events.length);
    for (let j = 0; j < m; j++) {
      const g = got.events[j];
      const w = want.events[j];
      if (
        g.type !== w.type ||
        g.layer !== w.layer ||
        g.completed !== w.completed ||
        !near(g.time, w.time, tolerance)
      ) {
        add(`${at}: event ${j} ${JSON.stringify(g)}, expected ${JSON.stringify(w)}`);
      }
    }
  }
  return out;
}

/** The problems of loading a validation case's pattern (`[]`: it loads). */
export function problemsOf(v: ValidationCase): string[] {
  try {
    loadPattern(v.pattern, gestures(), v.path ?? "");
    return [];
  } catch (error) {
    if (error instanceof PatternError) return [...error.problems];
    throw error;
  }
}
