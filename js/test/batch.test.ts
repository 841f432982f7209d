/**
 * BreatherBatch: many breathers in typed arrays, equal to as many Breathers (src/batch.ts). A
 * port of python/tests/test_batch.py (Hypothesis → fast-check, numpy's generator → a seeded
 * one), plus every conformance vector of spec/vectors/ that lies in the batch's scope played by
 * a batch of several copies and by as many Breathers.
 */

import { readdirSync, readFileSync, statSync } from "node:fs";
import { join, relative } from "node:path";
import { fileURLToPath } from "node:url";

import fc from "fast-check";
import { describe, expect, it } from "vitest";

import { cosPi, noiseOf } from "../src/batch.js";
import {
  AT_CYCLE_END,
  BATCH_KINDS,
  Breather,
  BreatherBatch,
  CommandError,
  Cycle,
  IMMEDIATE,
  INFINITE,
  Layer,
  Pattern,
  PatternError,
  TARGETS,
  Utterance,
  affect,
  affectAt,
  gestures,
  loadPattern,
  loadUtterance,
  noise,
  utteranceFromText,
  type Transition,
} from "../src/node.js";
import * as respira from "../src/node.js";
import { mix32 } from "../src/noise.js";

const TOL = 1e-9;
const LIB = gestures();

type Raw = Record<string, unknown>;
type Pair = [number, number];

// ----- helpers ------------------------------------------------------------------------------

function patternOf(
  cycle: Raw,
  options: {
    irregularity?: number;
    layerBalance?: number | null;
    balance?: number | null;
    rate?: number;
  } = {},
): Pattern {
  const layer: Raw = { name: "crowd", cycle, irregularity: options.irregularity ?? 0.0 };
  if (options.layerBalance !== undefined && options.layerBalance !== null)
    layer["balance"] = options.layerBalance;
  if (options.rate !== undefined) layer["rate"] = options.rate;
  const raw: Raw = { name: "crowd", layers: [layer] };
  if (options.balance !== undefined && options.balance !== null) raw["balance"] = options.balance;
  return loadPattern(raw);
}

const KEYFRAMES = [
  { time: 0, volume: 0.1 },
  { time: 0.3, volume: 0.45 },
  { time: 0.4, volume: 0.4 },
  { time: 0.7, volume: 0.2 },
  { time: 1, volume: 0.15 },
];

function cycleOf(kind: string, pauseIn = 0.0, pauseEx = 0.0): Raw {
  const raw: Raw = { kind };
  if (kind === "keyframe" || kind === "spline") raw["keyframes"] = KEYFRAMES;
  if (pauseIn) raw["post_inspiratory_pause"] = pauseIn;
  if (pauseEx) raw["post_expiratory_pause"] = pauseEx;
  return raw;
}

/** The Breather that breather `i` of a batch must equal: its own rate and depth, advanced by its phase. */
function twinOf(
  pattern: Pattern,
  rate: number,
  depth: Pair,
  seed: number,
  phase: number,
  balance: number,
): Breather {
  const layer = pattern.layers[0];
  const cycle = layer.cycle;
  const own = new Layer(cycle, {
    name: layer.name,
    rate,
    depth,
    repeat: layer.repeat,
    balance: layer.balance,
    irregularity: layer.irregularity,
  });
  const b = new Breather(new Pattern([own], { name: pattern.name, balance: pattern.balance }), {
    seed,
    balance,
  });
  if (phase > 0) {
    let period = 60.0 / rate;
    if (layer.irregularity > 0) period *= 1.0 + layer.irregularity * noise(seed, 0, 0, 0);
    b.update(phase * (period + cycle.postInspiratoryPause + cycle.postExpiratoryPause));
  }
  return b;
}

/** A batch and the n Breathers it must equal (Breather i advanced by its phase shift). */
function twins(
  pattern: Pattern,
  n: number,
  rates: number[],
  depths: Pair[],
  seeds: number[],
  phases: number[] | null = null,
  balance = 0.5,
): [BreatherBatch, Breather[]] {
  const batch = new BreatherBatch(pattern, n, { rates, depths, seeds, phases, balance });
  const breathers: Breather[] = [];
  for (let i = 0; i < n; i++) {
    breathers.push(twinOf(pattern, rates[i], depths[i], seeds[i], phases === null ? 0 : phases[i], balance));
  }
  return [batch, breathers];
}

/** Every element of `got` that differs from `want` by more than `tol` (empty: all close). */
function differences(what: string, got: ArrayLike<number>, want: ArrayLike<number>, tol = TOL): string[] {
  const out: string[] = [];
  if (got.length !== want.length) out.push(`${what}: length ${got.length}, expected ${want.length}`);
  for (let i = 0; i < Math.min(got.length, want.length); i++) {
    if (!(Math.abs(got[i] - want[i]) <= tol)) out.push(`${what}[${i}]: ${got[i]}, expected ${want[i]}`);
    if (out.length >= 5) break;
  }
  return out;
}

function weightsOf(breathers: Breather[]): number[] {
  return breathers.flatMap((b) => {
    const w = b.weights();
    return TARGETS.map((name) => w[name]);
  });
}

function assertSame(batch: BreatherBatch, breathers: Breather[], weights = true): void {
  const v = batch.volume();
  expect(v).toBeInstanceOf(Float64Array);
  expect(v.length).toBe(breathers.length);
  expect(
    differences(
      `volume at ${batch.time}`,
      v,
      breathers.map((b) => b.volume()),
    ),
  ).toEqual([]);
  if (weights) {
    const w = batch.weights();
    expect(w.length).toBe(2 * breathers.length);
    expect(differences(`weights at ${batch.time}`, w, weightsOf(breathers))).toEqual([]);
  }
}

type Command =
  | { kind: "rate"; sel: number[]; rates: number[]; transition: Transition }
  | { kind: "depth"; sel: number[]; lows: number[]; highs: number[]; transition: Transition; ramp: number };

function commandBoth(batch: BreatherBatch, breathers: Breather[], command: Command): void {
  const mask = breathers.map((_, i) => command.sel.includes(i));
  if (command.kind === "rate") {
    batch.setRate(command.rates, command.transition, { where: mask });
    command.sel.forEach((i, j) => breathers[i].setRate(command.rates[j], command.transition));
  } else {
    batch.setDepth(command.lows, command.highs, command.transition, command.ramp, { where: mask });
    command.sel.forEach((i, j) =>
      breathers[i].setDepth(command.lows[j], command.highs[j], command.transition, command.ramp),
    );
  }
}

function commandOne(batch: BreatherBatch, command: Command): void {
  if (command.kind === "rate") batch.setRate(command.rates, command.transition, { where: command.sel });
  else batch.setDepth(command.lows, command.highs, command.transition, command.ramp, { where: command.sel });
}

function stepBoth(batch: BreatherBatch, breathers: Breather[], dt: number): void {
  batch.update(dt);
  for (const b of breathers) b.update(dt);
}

/** A seeded generator of doubles in [0, 1) (mulberry32), for the deterministic scenarios. */
function rng(seed: number): (lo?: number, hi?: number) => number {
  let a = seed >>> 0;
  return (lo = 0, hi = 1) => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return lo + (hi - lo) * (((t ^ (t >>> 14)) >>> 0) / 4294967296);
  };
}

const range = (n: number, from = 0, step = 1): number[] =>
  Array.from({ length: Math.max(0, Math.ceil((n - from) / step)) }, (_, i) => from + i * step);
const linspace = (a: number, b: number, n: number): number[] =>
  Array.from({ length: n }, (_, i) => a + ((b - a) * i) / (n - 1));

// ----- arbitraries (python/tests/test_batch.py's strategies) --------------------------------

const real = (min: number, max: number) => fc.double({ min, max, noNaN: true, noDefaultInfinity: true });
const fraction = real(0.0, 1.0);

const cycles: fc.Arbitrary<Raw> = fc.constantFrom(...BATCH_KINDS).chain((kind) => {
  const pauses = fc.option(fc.tuple(real(0.0, 1.5), real(0.0, 1.5)), { nil: undefined });
  const shape: fc.Arbitrary<Raw> =
    kind === "linear" || kind === "sine"
      ? fc.option(real(0.25, 4.0), { nil: undefined }).map((ie) => (ie === undefined ? {} : { ie_ratio: ie }))
      : fc.uniqueArray(fc.integer({ min: 20, max: 980 }), { maxLength: 5 }).chain((inner) => {
          const times = [
            0,
            ...[...inner].sort((a, b) => a - b).filter((x, i, xs) => i === 0 || x - xs[i - 1] >= 5),
            1000,
          ].map((x) => x / 1000);
          return fc
            .array(fraction, { minLength: times.length, maxLength: times.length })
            .map((volumes) => ({ keyframes: times.map((time, i) => ({ time, volume: volumes[i] })) }));
        });
  return fc.tuple(shape, pauses).map(([s, p]) => ({
    kind,
    ...s,
    ...(p === undefined ? {} : { post_inspiratory_pause: p[0], post_expiratory_pause: p[1] }),
  }));
});

const depthPairs = (n: number): fc.Arbitrary<Pair[]> =>
  fc.array(
    real(0.0, 0.9).chain((lo) => real(lo + 0.01, 1.0).map((hi): Pair => [lo, hi])),
    { minLength: n, maxLength: n },
  );

const commands = (n: number): fc.Arbitrary<Command> =>
  fc
    .tuple(
      fc
        .uniqueArray(fc.integer({ min: 0, max: n - 1 }), { minLength: 1, maxLength: n })
        .map((s) => [...s].sort((a, b) => a - b)),
      fc.constantFrom<Transition>(AT_CYCLE_END, IMMEDIATE),
      fc.boolean(),
    )
    .chain(([sel, transition, rate]): fc.Arbitrary<Command> => {
      if (rate) {
        return fc
          .array(real(1.0, 120.0), { minLength: sel.length, maxLength: sel.length })
          .map((rates) => ({ kind: "rate", sel, rates, transition }));
      }
      return fc
        .tuple(depthPairs(sel.length), fc.oneof(fc.constantFrom(0.05, 0.5), real(0.05, 5.0)))
        .map(([pairs, ramp]) => ({
          kind: "depth",
          sel,
          lows: pairs.map((p) => p[0]),
          highs: pairs.map((p) => p[1]),
          transition,
          ramp,
        }));
    });

interface Scenario {
  pattern: Pattern;
  n: number;
  rates: number[];
  depths: Pair[];
  seeds: number[];
  phases: number[] | null;
  balance: number;
  steps: [number, Command | null][];
}

const scenarios = (phased: boolean): fc.Arbitrary<Scenario> =>
  fc.integer({ min: 1, max: 4 }).chain((n) =>
    fc
      .record({
        cycle: cycles,
        irregularity: fc.oneof(fc.constant(0.0), real(0.0, 0.5)),
        layerBalance: fc.option(fraction, { nil: null }),
        patternBalance: fc.option(fraction, { nil: null }),
        rates: fc.array(real(1.0, 120.0), { minLength: n, maxLength: n }),
        depths: depthPairs(n),
        seeds: fc.array(fc.nat({ max: 0xffffffff }), { minLength: n, maxLength: n }),
        phases: phased ? fc.array(real(0.0, 0.999), { minLength: n, maxLength: n }) : fc.constant(null),
        balance: fraction,
        steps: fc.array(
          fc.tuple(
            fc.oneof(real(0.0, 0.5), real(0.0, 30.0), fc.constant(0.0)),
            fc.option(commands(n), { nil: null }),
          ),
          { minLength: 1, maxLength: 40 },
        ),
      })
      .map((r): Scenario => ({
        pattern: patternOf(r.cycle, {
          irregularity: r.irregularity,
          layerBalance: r.layerBalance,
          balance: r.patternBalance,
        }),
        n,
        rates: r.rates,
        depths: r.depths,
        seeds: r.seeds,
        phases: r.phases,
        balance: r.balance,
        steps: r.steps,
      })),
  );

// ----- equality with Breathers --------------------------------------------------------------

describe("a batch equals as many Breathers", () => {
  it("over random layers, rates, depths, seeds, commands and step sizes", () => {
    fc.assert(
      fc.property(scenarios(false), (s) => {
        const [batch, breathers] = twins(s.pattern, s.n, s.rates, s.depths, s.seeds, null, s.balance);
        assertSame(batch, breathers);
        for (const [dt, command] of s.steps) {
          if (command !== null) {
            commandBoth(batch, breathers, command);
            assertSame(batch, breathers);
          }
          stepBoth(batch, breathers, dt);
          assertSame(batch, breathers);
          expect(
            differences(
              "rates",
              batch.rates,
              breathers.map((b) => b.state().layers[0].rate),
            ),
          ).toEqual([]);
          expect(
            differences(
              "depths",
              batch.depths(),
              breathers.flatMap((b) => b.state().layers[0].depth),
            ),
          ).toEqual([]);
        }
      }),
      { numRuns: 150 },
    );
  });

  it("started at their phases", () => {
    fc.assert(
      fc.property(scenarios(true), (s) => {
        const [batch, breathers] = twins(s.pattern, s.n, s.rates, s.depths, s.seeds, s.phases, s.balance);
        assertSame(batch, breathers);
        for (const [dt, command] of s.steps) {
          if (command !== null) commandBoth(batch, breathers, command);
          stepBoth(batch, breathers, dt);
          assertSame(batch, breathers);
        }
      }),
      { numRuns: 80 },
    );
  });

  for (const kind of BATCH_KINDS) {
    for (const irregularity of [0.0, 0.3]) {
      it(`${kind}, irregularity ${irregularity}, over a minute of frames with commands`, () => {
        const n = 24;
        const r = rng(7);
        const pattern = patternOf(cycleOf(kind, 0.4, 0.2), { irregularity });
        const rates = range(n).map(() => r(5, 90));
        const depths = range(n).map((): Pair => {
          const lo = r(0.0, 0.3);
          return [lo, lo + r(0.05, 0.6)];
        });
        const seeds = range(n).map(() => Math.floor(r(0, 2 ** 32)));
        const [batch, breathers] = twins(pattern, n, rates, depths, seeds);
        for (let step = 0; step < 1500; step++) {
          const dt = [1 / 60, 1 / 30, 0.0, r(0, 0.2), r(0, 3)][Math.floor(r(0, 5))];
          if (step % 150 === 75) {
            const sel = range(n, 0, 2);
            commandBoth(batch, breathers, {
              kind: "rate",
              sel,
              rates: sel.map(() => r(2, 100)),
              transition: IMMEDIATE,
            });
          }
          if (step % 150 === 100) {
            const sel = range(n, 1, 3);
            commandBoth(batch, breathers, {
              kind: "rate",
              sel,
              rates: sel.map(() => r(2, 100)),
              transition: AT_CYCLE_END,
            });
          }
          if (step % 200 === 30) {
            const sel = range(n);
            const lows = sel.map(() => r(0.0, 0.3));
            commandBoth(batch, breathers, {
              kind: "depth",
              sel,
              lows,
              highs: lows.map((x) => x + 0.3),
              transition: IMMEDIATE,
              ramp: 0.8,
            });
          }
          if (step % 200 === 130) {
            const sel = range(n, 0, 4);
            const lows = sel.map(() => r(0.0, 0.3));
            commandBoth(batch, breathers, {
              kind: "depth",
              sel,
              lows,
              highs: lows.map((x) => x + 0.1),
              transition: AT_CYCLE_END,
              ramp: 0.5,
            });
          }
          stepBoth(batch, breathers, dt);
          assertSame(batch, breathers);
        }
        expect(batch.time).toBeGreaterThan(60.0);
      });
    }
  }

  for (const kind of ["keyframe", "spline"]) {
    for (const knots of [2, 3, 4, 10, 11, 66, 90]) {
      // every interval seek: none, one compare, counting (≤ 8 inner knots), the cached walk
      it(`${kind} of ${knots} knots`, () => {
        const r = rng(knots);
        const inner = new Set<number>();
        while (inner.size < knots - 2) inner.add(2 * (1 + Math.floor(r(0, 499)))); // 0.002 apart at least
        const times = [0, ...[...inner].sort((a, b) => a - b).map((x) => x / 1000), 1];
        const frames = times.map((time) => ({ time, volume: r() }));
        const pattern = patternOf({ kind, keyframes: frames }, { irregularity: 0.2 });
        const n = 5;
        const [batch, breathers] = twins(
          pattern,
          n,
          range(n).map(() => r(20, 60)),
          range(n).map((): Pair => [0.1, 0.6]),
          range(n),
        );
        for (let i = 0; i < 400; i++) {
          stepBoth(batch, breathers, r(0, 0.1));
          assertSame(batch, breathers);
          if (i === 200) {
            // backwards in the cycle (a new run), then forwards again
            commandBoth(batch, breathers, {
              kind: "rate",
              sel: [0, 2],
              rates: [7, 110],
              transition: IMMEDIATE,
            });
          }
        }
      });
    }
  }

  it("a layer balance wins from the start, like a Breather's", () => {
    const pattern = patternOf(cycleOf("sine"), { layerBalance: 0.2, balance: 0.7 });
    const [batch, breathers] = twins(
      pattern,
      3,
      [15, 20, 30],
      [
        [0.05, 0.25],
        [0.05, 0.25],
        [0.05, 0.25],
      ],
      [0, 1, 2],
      null,
      0.9,
    );
    for (let i = 0; i < 90; i++) {
      expect([...batch.balance()]).toEqual(breathers.map((b) => b.balance()));
      assertSame(batch, breathers);
      stepBoth(batch, breathers, 1 / 60);
    }
    expect([...batch.balance()]).toEqual([0.2, 0.2, 0.2]);
  });

  it("a balance per breather, and the pattern's balance wins over the constructor's", () => {
    const batch = new BreatherBatch(patternOf(cycleOf("linear")), 3, { balance: [0.0, 0.5, 1.0] });
    batch.update(1.0);
    const v = batch.volume();
    expect([...batch.weights()]).toEqual([0, v[0], v[1], v[1], v[2], 0]);
    expect([...batch.balance()]).toEqual([0.0, 0.5, 1.0]);
    const other = new BreatherBatch(patternOf(cycleOf("linear"), { balance: 0.25 }), 2, {
      balance: [0.0, 1.0],
    });
    expect([...other.balance()]).toEqual([0.25, 0.25]);
  });

  it("an at_cycle_end depth given during a glide jumps there at the cycle end, as a Breather's", () => {
    const pattern = patternOf(cycleOf("sine"), { rate: 30 });
    const [batch, breathers] = twins(
      pattern,
      3,
      [30, 30, 20],
      [
        [0.05, 0.25],
        [0.05, 0.25],
        [0.1, 0.3],
      ],
      [0, 0, 0],
      [0, 0.5, 0.2],
    );
    stepBoth(batch, breathers, 0.5);
    commandBoth(batch, breathers, {
      kind: "depth",
      sel: [0, 1, 2],
      lows: [0.3, 0.3, 0.3],
      highs: [0.9, 0.9, 0.9],
      transition: IMMEDIATE,
      ramp: 5,
    });
    stepBoth(batch, breathers, 0.5);
    commandBoth(batch, breathers, {
      kind: "depth",
      sel: [0, 1],
      lows: [0.0, 0.0],
      highs: [0.2, 0.2],
      transition: AT_CYCLE_END,
      ramp: 0.5,
    });
    for (let i = 0; i < 400; i++) {
      stepBoth(batch, breathers, 1 / 60);
      assertSame(batch, breathers);
    }
    expect([...batch.depths()]).toEqual([0.0, 0.2, 0.0, 0.2, 0.3, 0.9]);
  });

  it("a boundary less than 1e-10 s ahead counts as reached (240 steps of 1/60 reach 3.9999999999999907)", () => {
    const pattern = affect("neutral");
    const [batch, breathers] = twins(
      pattern,
      2,
      [15, 15],
      [
        [0.05, 0.25],
        [0.05, 0.25],
      ],
      [0, 0],
    );
    for (let i = 0; i < 240; i++) stepBoth(batch, breathers, 1 / 60);
    expect(batch.time).toBe(3.9999999999999907);
    batch.setRate(60); // the run that started at 4 s is under way: this waits for its end, at 8 s
    for (const b of breathers) b.setRate(60);
    for (let i = 0; i < 30; i++) {
      stepBoth(batch, breathers, 1 / 60);
      assertSame(batch, breathers);
    }
    expect([...batch.rates]).toEqual([15, 15]);
  });
});

// ----- the conformance vectors in the batch's scope -----------------------------------------

interface VectorStep {
  update?: number | number[];
  count?: number;
  sample?: string;
  command?: string;
  error?: string;
  [key: string]: unknown;
}

interface VectorCase {
  description: string;
  input: { pattern: unknown; seed?: number; balance?: number };
  steps: VectorStep[];
  expect: {
    label: string;
    time: number;
    volume: number;
    weights: { breathChest: number; breathBelly: number };
  }[];
}

const VECTORS = fileURLToPath(new URL("../../spec/vectors/", import.meta.url));

function walk(dir: string): string[] {
  const out: string[] = [];
  for (const name of readdirSync(dir).sort()) {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) out.push(...walk(path));
    else if (name.endsWith(".json") && dir !== VECTORS.replace(/\/$/, "")) out.push(path);
  }
  return out;
}

/** The commands a batch takes (with `where`), as a vector's steps name them. */
const BATCH_COMMANDS = ["set_rate", "set_depth", "set_balance", "speak", "blend_to"];

/** The case's pattern when a batch can play the case (one looping relative breathing layer; only updates, samples and {@link BATCH_COMMANDS}; no refused step), else null. */
function inScope(c: VectorCase): Pattern | null {
  if (
    !c.steps.every(
      (s) =>
        s.error === undefined &&
        (s.update !== undefined ||
          s.sample !== undefined ||
          (s.command !== undefined && BATCH_COMMANDS.includes(s.command))),
    )
  ) {
    return null;
  }
  const pattern = loadPattern(c.input.pattern, LIB);
  if (pattern.layers.length !== 1) return null;
  const layer = pattern.layers[0];
  if (!(BATCH_KINDS as readonly string[]).includes(layer.cycle.kind) || !layer.cycle.relative) return null;
  return layer.repeat === INFINITE ? pattern : null;
}

/** Play `c` on a batch of copies (copy 0 is the case itself) and their Breathers; every difference. */
function playBoth(c: VectorCase, pattern: Pattern, tolerance: number): string[] {
  const layer = pattern.layers[0];
  const seed = c.input.seed ?? 0;
  const balance = c.input.balance ?? 0.5;
  const [lo, hi] = layer.depth;
  const flat = !(lo < hi); // a flat keyframe cycle: only its own depth (v, v) is allowed
  const copies = [
    { rate: layer.rate, depth: [lo, hi] as Pair, seed, phase: 0.0 },
    { rate: layer.rate, depth: [lo, hi] as Pair, seed: (seed + 1) >>> 0, phase: 0.37 },
    { rate: layer.rate, depth: [lo, hi] as Pair, seed: (seed + 2) >>> 0, phase: 0.81 },
    {
      rate: Math.min(120, layer.rate * 1.3),
      depth: (flat ? [lo, hi] : [lo / 2, (hi + 1) / 2]) as Pair,
      seed: (seed + 3) >>> 0,
      phase: 0.5,
    },
  ];
  const batch = new BreatherBatch(pattern, copies.length, {
    rates: copies.map((x) => x.rate),
    depths: flat ? null : copies.map((x) => x.depth),
    seeds: copies.map((x) => x.seed),
    phases: copies.map((x) => x.phase),
    balance,
  });
  const breathers = copies.map((x) => twinOf(pattern, x.rate, x.depth, x.seed, x.phase, balance));
  const out: string[] = [];
  let sample = 0;
  for (const step of c.steps) {
    if (step.update !== undefined) {
      const dts = Array.isArray(step.update) ? step.update : [step.update];
      for (let k = 0; k < (step.count ?? 1); k++) for (const dt of dts) stepBoth(batch, breathers, dt);
    } else if (step.sample !== undefined) {
      const at = `sample ${sample} (${JSON.stringify(step.sample)})`;
      out.push(
        ...differences(
          `${at} volume`,
          batch.volume(),
          breathers.map((b) => b.volume()),
        ),
      );
      const w = batch.weights();
      out.push(...differences(`${at} weights`, w, weightsOf(breathers)));
      const want = c.expect[sample];
      sample += 1;
      if (want === undefined) {
        out.push(`${at}: not expected`);
        continue;
      }
      const tol = Math.min(tolerance, TOL);
      out.push(
        ...differences(
          `${at} vs expected: time, volume, weights`,
          [batch.time, batch.volume()[0], w[0], w[1]],
          [want.time, want.volume, want.weights.breathChest, want.weights.breathBelly],
          tol,
        ),
      );
    } else {
      const transition = step["transition"] as Transition | undefined;
      if (step.command === "set_rate") {
        batch.setRate(step["rate"] as number, transition);
        for (const b of breathers) b.setRate(step["rate"] as number, transition);
      } else if (step.command === "set_balance") {
        const ramp = step["ramp"] as number | undefined;
        batch.setBalance(step["balance"] as number, ramp);
        for (const b of breathers) b.setBalance(step["balance"] as number, ramp);
      } else if (step.command === "speak") {
        const utterance = loadUtterance(step["utterance"]);
        const options: { pause?: number; maxGroup?: number | null } = {};
        if ("pause" in step) options.pause = step["pause"] as number;
        if ("max_group" in step) options.maxGroup = step["max_group"] as number | null;
        batch.speak(utterance, options);
        for (const b of breathers) b.speak(utterance, options);
      } else if (step.command === "blend_to") {
        const target =
          "pattern" in step
            ? loadPattern(step["pattern"], LIB)
            : affectAt(step["valence"] as number, step["arousal"] as number);
        batch.blendTo(target, step["seconds"] as number);
        for (const b of breathers) b.blendTo(target, step["seconds"] as number);
      } else {
        const [low, high] = step["depth"] as Pair;
        const ramp = step["ramp"] as number | undefined;
        batch.setDepth(low, high, transition, ramp);
        for (const b of breathers) b.setDepth(low, high, transition, ramp);
      }
    }
  }
  if (sample !== c.expect.length) out.push(`${sample} samples, ${c.expect.length} expected`);
  return out;
}

const inScopeCases: [string, VectorCase, Pattern, number][] = [];
for (const file of walk(VECTORS)) {
  const rel = relative(VECTORS, file);
  if (rel.startsWith("validation/")) continue;
  const doc = JSON.parse(readFileSync(file, "utf8")) as { tolerance?: number; cases: VectorCase[] };
  for (const c of doc.cases) {
    const pattern = inScope(c);
    if (pattern !== null) inScopeCases.push([rel, c, pattern, doc.tolerance ?? TOL]);
  }
}

describe("spec/vectors in the batch's scope, played by a batch of 4 copies and by 4 Breathers", () => {
  it("covers the in-scope cases (cycles, time, params, boundaries, irregularity, presets, speech, blend)", () => {
    expect(inScopeCases.length).toBeGreaterThanOrEqual(60);
    const areas = new Set(inScopeCases.map(([rel]) => rel.split("/")[0]));
    for (const area of [
      "cycles",
      "time",
      "params",
      "boundaries",
      "irregularity",
      "presets",
      "speech",
      "blend",
    ])
      expect(areas).toContain(area);
    for (const command of BATCH_COMMANDS)
      expect(inScopeCases.some(([, c]) => c.steps.some((s) => s.command === command))).toBe(true);
  });
  for (const [rel, c, pattern, tolerance] of inScopeCases) {
    it(`${rel}: ${c.description}`, () => {
      expect(playBoth(c, pattern, tolerance)).toEqual([]);
    });
  }
});

// ----- the batch on its own -----------------------------------------------------------------

describe("BreatherBatch on its own", () => {
  it("a phase is the start position in the cycle", () => {
    const phases = [0.0, 0.1, 0.25, 0.5, 0.75, 0.9];
    for (const kind of BATCH_KINDS) {
      const cycle = patternOf(cycleOf(kind)).layers[0].cycle;
      const batch = new BreatherBatch(patternOf(cycleOf(kind)), phases.length, {
        depths: [0.1, 0.5],
        phases,
      });
      expect(
        differences(
          kind,
          batch.volume(),
          phases.map((p) => 0.1 + 0.4 * cycle.value(p)),
          1e-12,
        ),
      ).toEqual([]);
    }
  });

  it("is frame-rate independent", () => {
    fc.assert(
      fc.property(
        scenarios(true),
        fc.array(real(0.0, 1.0), { minLength: 64, maxLength: 64 }),
        (s, fractions) => {
          const make = () =>
            new BreatherBatch(s.pattern, s.n, {
              rates: s.rates,
              depths: s.depths,
              seeds: s.seeds,
              phases: s.phases,
              balance: s.balance,
            });
          const coarse = make();
          const fine = make();
          let f = 0;
          for (const [dt, command] of s.steps) {
            if (command !== null) {
              commandOne(coarse, command);
              commandOne(fine, command);
            }
            coarse.update(dt);
            while (coarse.time - fine.time > 1e-3) {
              // many small random steps to the same time
              fine.update(fractions[f++ % fractions.length] * Math.min(0.25, coarse.time - fine.time));
            }
            fine.update(Math.max(0.0, coarse.time - fine.time));
            expect(Math.abs(fine.time - coarse.time)).toBeLessThanOrEqual(1e-12);
            expect(differences("volume", fine.volume(), coarse.volume())).toEqual([]);
            expect(differences("weights", fine.weights(), coarse.weights())).toEqual([]);
          }
        },
      ),
      { numRuns: 60 },
    );
  });

  it("one long step wraps many cycles exactly", () => {
    const pattern = patternOf(cycleOf("spline", 0.3, 0.1), { irregularity: 0.4 });
    const rates = [120.0, 60.0, 7.0, 1.0];
    const depths: Pair[] = [
      [0.05, 0.25],
      [0.05, 0.25],
      [0.05, 0.25],
      [0.05, 0.25],
    ];
    const [steps, breathers] = twins(pattern, 4, rates, depths, [0, 1, 2, 3]);
    for (let i = 0; i < 6000; i++) stepBoth(steps, breathers, 1 / 60);
    const jump = new BreatherBatch(pattern, 4, { rates, depths, seeds: [0, 1, 2, 3] });
    jump.update(steps.time); // about 200 cycle ends for the first breather in one update
    expect(jump.time).toBe(steps.time);
    expect(steps.time).toBe(breathers[0].time);
    expect(
      differences(
        "vs breathers",
        jump.volume(),
        breathers.map((b) => b.volume()),
      ),
    ).toEqual([]);
    expect(differences("vs steps", jump.volume(), steps.volume())).toEqual([]);
  });

  it("reads are pure", () => {
    const batch = new BreatherBatch(patternOf(cycleOf("spline")), 5, {
      rates: linspace(10, 50, 5),
      seeds: range(5),
    });
    batch.update(0.7);
    batch.setDepth(0.2, 0.6, IMMEDIATE);
    batch.update(0.1);
    const first = [batch.volume(), batch.weights(), batch.depths(), batch.balance()].map((x) => [...x]);
    const second = [batch.volume(), batch.weights(), batch.depths(), batch.balance()].map((x) => [...x]);
    expect(second).toEqual(first);
  });

  it("irregular breaths differ by seed and are reproducible", () => {
    const pattern = patternOf(cycleOf("linear"), { irregularity: 0.3 });
    const a = new BreatherBatch(pattern, 50, { seeds: range(50) });
    const b = new BreatherBatch(pattern, 50, { seeds: Uint32Array.from(range(50)) });
    for (let i = 0; i < 600; i++) {
      a.update(1 / 30);
      b.update(1 / 30);
    }
    expect([...a.volume()]).toEqual([...b.volume()]);
    expect(new Set([...a.volume()].map((v) => v.toFixed(9))).size).toBeGreaterThan(40);
  });

  it("its noise is noise.ts's noise(seed, 0, run, channel)", () => {
    const r = rng(3);
    const seeds = [0, 1, 0xffffffff, 0x9e3779b9, ...range(496).map(() => Math.floor(r(0, 2 ** 32)))];
    for (const seed of seeds) {
      const run = Math.floor(r(0, 2 ** 32));
      const hash = mix32(mix32(seed ^ 0x9e3779b9) ^ 0);
      for (const c of [0, 1]) expect(noiseOf(hash, run, c)).toBe(noise(seed, 0, run, c));
    }
  });

  it("its cosine is Math.cos within 5e-16", () => {
    let worst = 0;
    for (let i = 0; i <= 200_000; i++) {
      const a = i / 200_000;
      worst = Math.max(worst, Math.abs(cosPi(a) - Math.cos(Math.PI * a)));
    }
    expect(worst).toBeLessThanOrEqual(5e-16);
    expect(cosPi(0)).toBe(1);
    expect(cosPi(1)).toBe(-1);
  });

  it("per-breather balances and glides, in both buffers, equal the Breathers'", () => {
    const pattern = patternOf(cycleOf("spline", 0.2, 0.1), { irregularity: 0.25 });
    const n = 6;
    const rates = linspace(9, 70, n);
    const depths = range(n).map((i): Pair => [0.02 * i, 0.3 + 0.05 * i]);
    const seeds = range(n).map((i) => 1000 + i);
    const phases = linspace(0, 0.8, n);
    const balances = linspace(0, 1, n);
    const batch = new BreatherBatch(pattern, n, { rates, depths, seeds, phases, balance: balances });
    const breathers = range(n).map((i) =>
      twinOf(pattern, rates[i], depths[i], seeds[i], phases[i], balances[i]),
    );
    const w32 = new Float32Array(2 * n);
    for (let f = 0; f < 600; f++) {
      if (f % 100 === 10) {
        commandBoth(batch, breathers, {
          kind: "depth",
          sel: [0, 2, 5],
          lows: [0.1, 0.2, 0.0],
          highs: [0.5, 0.7, 0.9],
          transition: IMMEDIATE,
          ramp: 1.5 + f / 300,
        });
      }
      stepBoth(batch, breathers, 1 / 60);
      assertSame(batch, breathers);
      batch.weights(w32);
      expect(differences("weights into a Float32Array", w32, weightsOf(breathers), 1e-7)).toEqual([]);
    }
  });

  it("at_cycle_end waits for each breather's own cycle end", () => {
    const batch = new BreatherBatch(patternOf(cycleOf("linear")), 2, { rates: 15, phases: [0.0, 0.5] });
    batch.update(1.0);
    batch.setRate(60);
    expect([...batch.rates]).toEqual([15, 15]);
    batch.update(1.0 + 1e-9); // breather 1 ends its cycle at t = 2
    expect([...batch.rates]).toEqual([15, 60]);
    batch.update(2.0); // breather 0 at t = 4
    expect([...batch.rates]).toEqual([60, 60]);
  });

  it("an immediate rate keeps the volume, and where selects", () => {
    const batch = new BreatherBatch(patternOf(cycleOf("sine", 0.5, 0.5)), 6, {
      rates: linspace(8, 40, 6),
      phases: linspace(0, 0.9, 6),
    });
    batch.update(0.9);
    const before = batch.volume();
    batch.setRate([100.0, 2.0], IMMEDIATE, { where: [1, 4] });
    expect(differences("volume", batch.volume(), before, 1e-12)).toEqual([]);
    expect(differences("rates", batch.rates, [8, 100, 20.8, 27.2, 2, 40], 1e-12)).toEqual([]);
  });

  it("indices select in their order; a mask in the breathers' order", () => {
    const batch = new BreatherBatch(patternOf(cycleOf("linear")), 4);
    batch.setRate([30, 40], IMMEDIATE, { where: [3, 1] });
    expect([...batch.rates]).toEqual([15, 40, 15, 30]);
    batch.setRate([50, 60], IMMEDIATE, { where: [false, true, false, true] });
    expect([...batch.rates]).toEqual([15, 50, 15, 60]);
    batch.setRate(70, IMMEDIATE, { where: 2 });
    expect([...batch.rates]).toEqual([15, 50, 70, 60]);
    batch.setRate(20, IMMEDIATE, { where: Int32Array.of(0) });
    expect([...batch.rates]).toEqual([20, 50, 70, 60]);
  });

  it("weights go into a caller's Float32Array or Float64Array, breather after breather, without allocating", () => {
    const batch = new BreatherBatch(affect("neutral"), 3, {
      balance: [0.2, 0.5, 0.9],
      phases: [0, 0.3, 0.6],
    });
    batch.update(0.5);
    const v = batch.volume();
    const f32 = new Float32Array(6);
    expect(batch.weights(f32)).toBe(f32);
    const f64 = new Float64Array(7).fill(-1);
    expect(batch.weights(f64)).toBe(f64);
    const b = [0.2, 0.5, 0.9];
    for (let i = 0; i < 3; i++) {
      expect(f64[2 * i]).toBe(v[i] * Math.min(1, 2 * b[i]));
      expect(f64[2 * i + 1]).toBe(v[i] * Math.min(1, 2 * (1 - b[i])));
      expect(f32[2 * i]).toBe(Math.fround(f64[2 * i]));
      expect(f32[2 * i + 1]).toBe(Math.fround(f64[2 * i + 1]));
    }
    expect(f64[6]).toBe(-1); // past 2n: untouched
    const vol = new Float32Array(3);
    expect(batch.volume(vol)).toBe(vol);
    expect([...vol]).toEqual([...v].map(Math.fround));
    expect(() => batch.weights(new Float32Array(5))).toThrow(
      "weights: out must be a Float32Array or Float64Array of at least 6 elements (2 per breather), not one of 5",
    );
    expect(() => batch.volume([0, 0, 0] as unknown as Float64Array)).toThrow(
      "volume: out must be a Float32Array or Float64Array of at least 3 elements (1 per breather), not list",
    );
  });
});

// ----- bad input ----------------------------------------------------------------------------

const LINEAR = patternOf(cycleOf("linear"));

describe("bad input", () => {
  const constructorCases: [Raw, string][] = [
    [{ rates: [15, 20] }, "rates: an array of shape (2,) is not a number or an array of shape (3,)"],
    [
      { rates: [[15], [20], [30]] },
      "rates: an array of shape (3, 1) is not a number or an array of shape (3,)",
    ],
    [{ rates: [15, NaN, 20] }, "rates[1]: NaN is not a finite number"],
    [{ rates: Infinity }, "rates: Infinity is not a finite number"],
    [{ rates: [15, 20, 121] }, "rates[2]: 121 is outside [1, 120] breaths/min"],
    [{ rates: 0.5 }, "rates: 0.5 is outside [1, 120] breaths/min"],
    [{ rates: "fast" }, 'rates: "fast" is not a number or an array of 3 numbers'],
    [{ rates: true }, "rates: true is not a number or an array of 3 numbers"],
    [{ rates: ["a", "bc", "d"] }, "rates: an array of <U2 is not a number or an array of 3 numbers"],
    [{ rates: [1, "a", 2] }, "rates: an array of <U21 is not a number or an array of 3 numbers"],
    [{ rates: [1, null, 2] }, "rates: an array of object is not a number or an array of 3 numbers"],
    [{ rates: [] }, "rates: an array of shape (0,) is not a number or an array of shape (3,)"],
    [{ rates: [true, false, true] }, "rates: an array of bool is not a number or an array of 3 numbers"],
    [{ rates: [[15], [20, 25], 30] }, "rates: an array of object is not a number or an array of 3 numbers"], // ragged: numpy's own ValueError
    [{ depths: [0.3, 0.2] }, "depths: [0.3, 0.2] must rise (low < high)"],
    [
      {
        depths: [
          [0.1, 0.2],
          [0.2, 0.2],
          [0.1, 0.3],
        ],
      },
      "depths[1]: [0.2, 0.2] must rise (low < high)",
    ],
    [
      {
        depths: [
          [0.1, 0.2],
          [0.2, 1.2],
          [0.1, 0.3],
        ],
      },
      "depths[1][1]: 1.2 is outside [0, 1]",
    ],
    [
      {
        depths: [
          [0.1, 0.2],
          [0.2, 0.3],
          [NaN, 0.3],
        ],
      },
      "depths[2][0]: NaN is not a finite number",
    ],
    [{ depths: [0.1, 0.2, 0.3] }, "depths: an array of shape (3,) is not a pair (lo, hi) or of shape (3, 2)"],
    [
      {
        depths: [
          [0, 0, 0],
          [0, 0, 0],
          [0, 0, 0],
        ],
      },
      "depths: an array of shape (3, 3) is not a pair (lo, hi) or of shape (3, 2)",
    ],
    [{ depths: "deep" }, 'depths: expected a pair (lo, hi) or an array of shape (3, 2), not "deep"'],
    [{ depths: 0.5 }, "depths: an array of shape () is not a pair (lo, hi) or of shape (3, 2)"],
    [{ depths: [0.5, 1.5] }, "depths[1]: 1.5 is outside [0, 1]"],
    [
      { depths: ["a", "b"] },
      "depths: expected a pair (lo, hi) or an array of shape (3, 2), not an array of <U1",
    ],
    [{ seeds: -1 }, "seeds: -1 is not an integer in [0, 4294967295]"],
    [{ seeds: 2 ** 32 }, "seeds: 4294967296 is not an integer in [0, 4294967295]"],
    [{ seeds: [0, 1, 2 ** 40] }, "seeds[2]: 1099511627776 is not an integer in [0, 4294967295]"],
    [
      { seeds: [0, 1.5, 2] },
      "seeds: an array of float64 is not an integer in [0, 4294967295] or an array of 3 of them",
    ],
    [
      { seeds: Float64Array.of(0, 1, 2) },
      "seeds: an array of float64 is not an integer in [0, 4294967295] or an array of 3 of them",
    ],
    [{ seeds: [0, 1] }, "seeds: an array of shape (2,) is not an integer or an array of shape (3,)"],
    [{ seeds: 1.5 }, "seeds: 1.5 is not an integer in [0, 4294967295] or an array of 3 of them"],
    [{ seeds: true }, "seeds: true is not an integer in [0, 4294967295] or an array of 3 of them"],
    [{ seeds: "x" }, 'seeds: "x" is not an integer in [0, 4294967295] or an array of 3 of them'],
    [{ seeds: [0, -1, 2] }, "seeds[1]: -1 is not an integer in [0, 4294967295]"],
    [{ phases: 1.0 }, "phases: 1 is outside [0, 1)"],
    [{ phases: [0, -0.1, 0] }, "phases[1]: -0.1 is outside [0, 1)"],
    [{ phases: [0, 0, NaN] }, "phases[2]: NaN is not a finite number"],
    [{ balance: 1.5 }, "balance: 1.5 is outside [0, 1]"],
    [{ balance: [0, 0.5, 2] }, "balance[2]: 2 is outside [0, 1]"],
    [{ balance: null }, "balance: null is not a number or an array of 3 numbers"],
  ];
  for (const [options, message] of constructorCases) {
    it(`new BreatherBatch(LINEAR, 3, ${JSON.stringify(options)}) → ${message}`, () => {
      expect(() => new BreatherBatch(LINEAR, 3, options as never)).toThrow(new CommandError(message));
      try {
        new BreatherBatch(LINEAR, 3, options as never);
      } catch (error) {
        expect(error).toBeInstanceOf(CommandError);
        expect((error as Error).message).toBe(message);
      }
    });
  }

  const badN: [unknown, string][] = [
    [0, "0"],
    [-2, "-2"],
    [2.5, "2.5"],
    [true, "true"],
    ["3", "str"],
    [null, "NoneType"],
    [[3], "list"],
  ];
  for (const [n, what] of badN) {
    it(`n = ${JSON.stringify(n)} is refused`, () => {
      expect(() => new BreatherBatch(LINEAR, n as number)).toThrow(
        new CommandError(`n: ${what} is not a whole number ≥ 1`),
      );
    });
  }

  it("refuses the patterns a batch cannot play", () => {
    const refuse = (pattern: unknown, type: typeof PatternError | typeof CommandError, message: string) => {
      let caught: unknown = null;
      try {
        new BreatherBatch(pattern as Pattern, 3);
      } catch (error) {
        caught = error;
      }
      expect(caught).toBeInstanceOf(type);
      expect((caught as Error).message).toBe(message);
    };
    refuse(
      affect("pain"),
      PatternError,
      'layers: BreatherBatch plays one looping layer; "pain" has 2 layers (use Breather for layer stacks)',
    );
    refuse(
      affect("relief"),
      PatternError,
      'layers: BreatherBatch plays one looping layer; "relief" has 2 layers (use Breather for layer stacks)',
    );
    refuse(
      new Pattern([new Layer(Cycle.hold(2.0), { repeat: INFINITE })]),
      PatternError,
      'layers[0].cycle.kind: "hold" is not one of linear, sine, keyframe, spline (BreatherBatch plays breathing cycles; use Breather for holds)',
    );
    refuse(
      patternOf({
        kind: "keyframe",
        domain: "absolute",
        keyframes: [
          { time: 0, volume: 0.1 },
          { time: 2, volume: 0.3 },
          { time: 4, volume: 0.1 },
        ],
      }),
      PatternError,
      'layers[0].cycle.domain: "absolute" is not "relative" (a BreatherBatch sets each breather\'s period from its rate)',
    );
    expect(() => new Pattern([new Layer(Cycle.periodic("sine"), { repeat: 3 })])).toThrow(
      "layers[0].repeat: 3 ends the pattern: the last layer must repeat forever",
    ); // not even a Pattern
    refuse(
      new Layer(Cycle.periodic("sine"), { repeat: 3 }),
      CommandError,
      "pattern: expected a Pattern, not Layer",
    );
    refuse({}, CommandError, "pattern: expected a Pattern, not dict");
  });

  const refused: [string, (b: BreatherBatch) => void, string][] = [
    ["update(-1)", (b) => b.update(-1.0), "dt: -1 is not a finite number of seconds ≥ 0"],
    ["update(NaN)", (b) => b.update(NaN), "dt: NaN is not a finite number of seconds ≥ 0"],
    ["update(Infinity)", (b) => b.update(Infinity), "dt: Infinity is not a finite number of seconds ≥ 0"],
    [
      'update("1")',
      (b) => b.update("1" as unknown as number),
      "dt: str is not a finite number of seconds ≥ 0",
    ],
    [
      "update(true)",
      (b) => b.update(true as unknown as number),
      "dt: true is not a finite number of seconds ≥ 0",
    ],
    [
      "update(null)",
      (b) => b.update(null as unknown as number),
      "dt: NoneType is not a finite number of seconds ≥ 0",
    ],
    ["setRate(200)", (b) => b.setRate(200), "rates: 200 is outside [1, 120] breaths/min"],
    [
      "setRate([20, NaN, 20, 20], immediate)",
      (b) => b.setRate([20, NaN, 20, 20], IMMEDIATE),
      "rates[1]: NaN is not a finite number",
    ],
    [
      "setRate([20, 30])",
      (b) => b.setRate([20, 30]),
      "rates: an array of shape (2,) is not a number or an array of shape (4,)",
    ],
    [
      "setRate([20, 30, 40], where [0, 1])",
      (b) => b.setRate([20, 30, 40], undefined, { where: [0, 1] }),
      "rates: an array of shape (3,) is not a number or an array of shape (2,)",
    ],
    [
      'setRate(20, "later")',
      (b) => b.setRate(20, "later" as Transition),
      'transition: "later" is not one of at_cycle_end, immediate',
    ],
    [
      "setRate(20, null)",
      (b) => b.setRate(20, null as unknown as Transition),
      "transition: null is not one of at_cycle_end, immediate",
    ],
    ["where [0, 4]", (b) => b.setRate(20, undefined, { where: [0, 4] }), "where[1]: 4 is outside [0, 3]"],
    [
      "where [1, 1]",
      (b) => b.setRate(20, undefined, { where: [1, 1] }),
      "where: an index appears more than once",
    ],
    [
      "where [true, false]",
      (b) => b.setRate(20, undefined, { where: [true, false] }),
      "where: a mask of shape (2,) is not of shape (4,)",
    ],
    [
      "where [0.5]",
      (b) => b.setRate(20, undefined, { where: [0.5] }),
      "where: expected a boolean mask of shape (4,) or an array of indices",
    ],
    [
      "where []",
      (b) => b.setRate(20, undefined, { where: [] }),
      "where: expected a boolean mask of shape (4,) or an array of indices",
    ],
    [
      "where true",
      (b) => b.setRate(20, undefined, { where: true as unknown as number }),
      "where: a mask of shape () is not of shape (4,)",
    ],
    [
      "where [[0, 1]]",
      (b) => b.setRate(20, undefined, { where: [[0, 1]] as unknown as number[] }),
      "where: expected a boolean mask of shape (4,) or an array of indices",
    ],
    ["where -1", (b) => b.setRate(20, undefined, { where: -1 }), "where[0]: -1 is outside [0, 3]"],
    [
      "where Float64Array",
      (b) => b.setRate(20, undefined, { where: Float64Array.of(0, 1) }),
      "where: expected a boolean mask of shape (4,) or an array of indices",
    ],
    [
      "setDepth(0.3, 0.2, immediate)",
      (b) => b.setDepth(0.3, 0.2, IMMEDIATE),
      "depth: [0.3, 0.2] must rise (low < high)",
    ],
    [
      "setDepth([0.1, 0.3, 0.1, 0.1], 0.25)",
      (b) => b.setDepth([0.1, 0.3, 0.1, 0.1], 0.25),
      "depth[1]: [0.3, 0.25] must rise (low < high)",
    ],
    ["setDepth(-0.1, 0.2)", (b) => b.setDepth(-0.1, 0.2), "low: -0.1 is outside [0, 1]"],
    [
      "setDepth(0.1, [0.2, 0.2, 2.0, 0.2])",
      (b) => b.setDepth(0.1, [0.2, 0.2, 2.0, 0.2]),
      "high[2]: 2 is outside [0, 1]",
    ],
    ["ramp 61", (b) => b.setDepth(0.1, 0.3, IMMEDIATE, 61), "ramp: 61 is outside [0.05, 60] s"],
    ["ramp NaN", (b) => b.setDepth(0.1, 0.3, IMMEDIATE, NaN), "ramp: NaN is not a finite number"],
    [
      'ramp "x"',
      (b) => b.setDepth(0.1, 0.3, IMMEDIATE, "x" as unknown as number),
      'ramp: "x" is not a finite number',
    ],
    [
      "ramp true",
      (b) => b.setDepth(0.1, 0.3, IMMEDIATE, true as unknown as number),
      "ramp: true is not a finite number",
    ],
    [
      'setDepth(0.1, 0.3, "soon")',
      (b) => b.setDepth(0.1, 0.3, "soon" as Transition),
      'transition: "soon" is not one of at_cycle_end, immediate',
    ],
  ];
  for (const [name, call, message] of refused) {
    it(`${name} is refused and leaves the batch as it was`, () => {
      const make = () => new BreatherBatch(LINEAR, 4, { rates: linspace(10, 30, 4) });
      const batch = make();
      batch.update(1.3);
      batch.setDepth(0.1, 0.4, IMMEDIATE, 2.0); // something under way: a glide, and a pending rate
      batch.setRate(25, AT_CYCLE_END, { where: [2] });
      const twin = make();
      twin.update(1.3);
      twin.setDepth(0.1, 0.4, IMMEDIATE, 2.0);
      twin.setRate(25, AT_CYCLE_END, { where: [2] });
      expect([...batch.volume()]).toEqual([...twin.volume()]);
      let caught: unknown = null;
      try {
        call(batch);
      } catch (error) {
        caught = error;
      }
      expect(caught).toBeInstanceOf(CommandError);
      expect((caught as Error).message).toBe(message);
      for (let i = 0; i < 100; i++) {
        // nothing changed: it still breathes as its twin
        batch.update(0.1);
        twin.update(0.1);
        expect([...batch.volume()]).toEqual([...twin.volume()]);
        expect([...batch.depths()]).toEqual([...twin.depths()]);
      }
      expect([...batch.rates]).toEqual([...twin.rates]);
    });
  }

  it("whole JavaScript numbers are integers (seeds [0, 1.0, 2], where [1.0])", () => {
    const batch = new BreatherBatch(LINEAR, 3, { seeds: [0, 1.0, 2] });
    batch.setRate(30, IMMEDIATE, { where: [1.0] });
    expect([...batch.rates]).toEqual([15, 30, 15]);
  });

  it("the caller's arrays are not kept", () => {
    const rates = [20.0, 20.0, 20.0];
    const depths: Pair[] = [
      [0.1, 0.3],
      [0.1, 0.3],
      [0.1, 0.3],
    ];
    const batch = new BreatherBatch(LINEAR, 3, { rates, depths });
    rates.fill(100.0);
    for (const d of depths) d.fill(0.9);
    batch.update(1.0);
    expect([...batch.rates]).toEqual([20.0, 20.0, 20.0]);
    expect([...batch.depths()]).toEqual([0.1, 0.3, 0.1, 0.3, 0.1, 0.3]);
    const r = batch.rates;
    r[0] = 1; // a copy
    expect(batch.rates[0]).toBe(20.0);
  });

  it("is exported from the package", () => {
    expect(respira.BreatherBatch).toBe(BreatherBatch);
    expect([...respira.BATCH_KINDS]).toEqual(["linear", "sine", "keyframe", "spline"]);
  });
});

// ----- speak, blendTo, setBalance -----------------------------------------------------------

const WORDS = ["hello", "there,", "how", "are", "you", "doing", "today?", "fine.", "breathing", "slowly"];

/** What a Breather's setRate / setDepth address (what a batch's rates and depths read), through its private stack. */
function stackOf(b: Breather): { layer: Layer; rate: number; depth(t: number): [number, number] }[] {
  return (b as unknown as { _stack: { layer: Layer; rate: number; depth(t: number): [number, number] }[] })
    ._stack;
}
function ratesOf(breathers: Breather[]): number[] {
  return breathers.map((b) => [...stackOf(b)].reverse().find((e) => e.layer.cycle.relative)!.rate);
}
function depthsOf(breathers: Breather[]): number[] {
  return breathers.flatMap((b) =>
    [...stackOf(b)]
      .reverse()
      .find((e) => e.layer.cycle.kind !== "hold")!
      .depth(b.time),
  );
}

function assertAllSame(batch: BreatherBatch, breathers: Breather[]): void {
  assertSame(batch, breathers);
  expect(
    differences(
      "balance",
      batch.balance(),
      breathers.map((b) => b.balance()),
    ),
  ).toEqual([]);
  expect(differences("rates", batch.rates, ratesOf(breathers))).toEqual([]);
  expect(differences("depths", batch.depths(), depthsOf(breathers))).toEqual([]);
}

function solosOf(batch: BreatherBatch): number[] {
  const solos = (batch as unknown as { _solos: Map<number, Breather> | null })._solos;
  return solos === null ? [] : [...solos.keys()].sort((a, b) => a - b);
}

const utterances: fc.Arbitrary<Utterance> = fc.oneof(
  fc
    .tuple(fc.array(fc.constantFrom(...WORDS), { minLength: 1, maxLength: 8 }), real(2.0, 8.0))
    .map(([words, rate]) => utteranceFromText(words.join(" "), rate)),
  fc
    .array(fc.tuple(fc.constantFrom(...WORDS), real(0.0, 2.0), real(0.0, 1.0)), {
      minLength: 1,
      maxLength: 6,
    })
    .map((words) => {
      let start = 0;
      return loadUtterance({
        // in milliseconds: a Breather advanced by a phase shift counts the words from a later
        // time, and durations like 5e-324 would end at once there but not at the batch's time
        words: words.map(([text, gap, duration]) => {
          start += Math.round(gap * 1000) / 1000;
          return { text, start, duration: Math.round(duration * 1000) / 1000 };
        }),
      });
    }),
);

const blendTargets: fc.Arbitrary<Pattern> = fc.oneof(
  fc.tuple(real(-1, 1), real(-1, 1)).map(([v, a]) => affectAt(v, a)),
  fc
    .record({
      cycle: cycles.filter((c) => c["kind"] === "linear" || c["kind"] === "sine"),
      irregularity: fc.constantFrom(0.0, 0.2),
      layerBalance: fc.option(fraction, { nil: null }),
      balance: fc.option(fraction, { nil: null }),
      rate: real(4.0, 60.0),
    })
    .map((r) => patternOf(r.cycle, r)),
);

type StackCommand =
  | Command
  | { kind: "balance"; sel: number[]; values: number[]; ramp: number }
  | { kind: "speak"; sel: number[]; utterance: Utterance; pause: number; maxGroup: number | null }
  | { kind: "blend"; sel: number[]; pattern: Pattern; seconds: number };

const stackCommands = (n: number): fc.Arbitrary<StackCommand> =>
  fc
    .tuple(
      fc
        .uniqueArray(fc.integer({ min: 0, max: n - 1 }), { minLength: 1, maxLength: n })
        .map((s) => [...s].sort((a, b) => a - b)),
      fc.constantFrom("rate", "balance", "speak", "blend"),
    )
    .chain(([sel, kind]): fc.Arbitrary<StackCommand> => {
      if (kind === "rate") return commands(n);
      if (kind === "balance") {
        return fc
          .tuple(
            fc.array(fraction, { minLength: sel.length, maxLength: sel.length }),
            fc.oneof(fc.constantFrom(0.05, 1.0), real(0.05, 5.0)),
          )
          .map(([values, ramp]) => ({ kind: "balance", sel, values, ramp }));
      }
      if (kind === "speak") {
        return fc
          .tuple(
            utterances,
            fc.oneof(fc.constant(0.25), real(0.05, 1.0)),
            fc.option(real(0.5, 8.0), { nil: null }),
          )
          .map(([utterance, pause, maxGroup]) => ({ kind: "speak", sel, utterance, pause, maxGroup }));
      }
      return fc
        .tuple(blendTargets, real(0.05, 20.0))
        .map(([pattern, seconds]) => ({ kind: "blend", sel, pattern, seconds }));
    });

function commandAll(batch: BreatherBatch, breathers: Breather[], command: StackCommand): void {
  if (command.kind === "rate" || command.kind === "depth") {
    commandBoth(batch, breathers, command);
  } else if (command.kind === "balance") {
    batch.setBalance(command.values, command.ramp, { where: command.sel });
    command.sel.forEach((i, j) => breathers[i].setBalance(command.values[j], command.ramp));
  } else if (command.kind === "speak") {
    const { utterance, pause, maxGroup } = command;
    batch.speak(utterance, { pause, maxGroup, where: command.sel });
    for (const i of command.sel) breathers[i].speak(utterance, { pause, maxGroup });
  } else {
    batch.blendTo(command.pattern, command.seconds, { where: command.sel });
    for (const i of command.sel) breathers[i].blendTo(command.pattern, command.seconds);
  }
}

const stackScenarios = (phased: boolean) =>
  scenarios(phased).chain((s) =>
    fc
      .array(
        fc.tuple(
          fc.oneof(real(0.0, 0.5), real(0.0, 10.0), fc.constant(0.0), fc.constant(1 / 60)),
          fc.option(stackCommands(s.n), { nil: null }),
        ),
        { minLength: 1, maxLength: 30 },
      )
      .map((steps) => ({ ...s, stackSteps: steps })),
  );

describe("speak, blendTo and setBalance: a batch still equals as many Breathers", () => {
  it("over random commands (setRate, setDepth, setBalance, speak, blendTo) and step sizes", () => {
    fc.assert(
      fc.property(stackScenarios(false), (s) => {
        const [batch, breathers] = twins(s.pattern, s.n, s.rates, s.depths, s.seeds, null, s.balance);
        for (const [dt, command] of s.stackSteps) {
          if (command !== null) {
            commandAll(batch, breathers, command);
            assertAllSame(batch, breathers);
          }
          stepBoth(batch, breathers, dt);
          assertAllSame(batch, breathers);
        }
      }),
      { numRuns: 120 },
    );
  });

  it("started at their phases", () => {
    fc.assert(
      fc.property(stackScenarios(true), (s) => {
        const [batch, breathers] = twins(s.pattern, s.n, s.rates, s.depths, s.seeds, s.phases, s.balance);
        for (const [dt, command] of s.stackSteps) {
          if (command !== null) commandAll(batch, breathers, command);
          stepBoth(batch, breathers, dt);
          assertAllSame(batch, breathers);
        }
      }),
      { numRuns: 60 },
    );
  });

  it("a speaker returns to the arrays when its speech is over", () => {
    const pattern = patternOf(cycleOf("spline", 0.3, 0.2), { irregularity: 0.3 });
    const [batch, breathers] = twins(
      pattern,
      5,
      [12, 15, 20, 25, 30],
      range(5).map((): Pair => [0.1, 0.4]),
      range(5),
      null,
      0.3,
    );
    for (let i = 0; i < 100; i++) stepBoth(batch, breathers, 1 / 60);
    const utterance = utteranceFromText("One short phrase, and then another one.");
    commandBoth(batch, breathers, {
      kind: "depth",
      sel: [1],
      lows: [0.2],
      highs: [0.5],
      transition: IMMEDIATE,
      ramp: 3.0,
    });
    commandAll(batch, breathers, { kind: "speak", sel: [1, 3], utterance, pause: 0.25, maxGroup: null });
    commandAll(batch, breathers, { kind: "balance", sel: [3, 4], values: [0.8, 0.1], ramp: 2.0 });
    expect(solosOf(batch)).toEqual([1, 3]);
    const start = batch.time;
    for (let i = 0; i < 60 * 20; i++) {
      stepBoth(batch, breathers, 1 / 60);
      assertAllSame(batch, breathers);
      if (batch.time > start + utterance.end + 0.1) expect(solosOf(batch)).toEqual([]);
    }
    expect(solosOf(batch)).toEqual([]);
  });

  it("a blended breather stays on its own, the others in the arrays", () => {
    const [batch, breathers] = twins(
      affect("neutral"),
      4,
      [15, 15, 15, 15],
      range(4).map((): Pair => [0.05, 0.25]),
      range(4),
    );
    const target = affectAt(0.6, 0.9);
    commandAll(batch, breathers, { kind: "blend", sel: [2], pattern: target, seconds: 6.0 });
    for (let i = 0; i < 60 * 30; i++) {
      stepBoth(batch, breathers, 1 / 60);
      assertAllSame(batch, breathers);
    }
    expect(solosOf(batch)).toEqual([2]);
    expect(batch.rates[2]).toBe(target.layers[0].rate);
  });

  it("one balance for all glides like a Breather's and keeps the per-frame kernel's buffers", () => {
    const [batch, breathers] = twins(
      affect("neutral"),
      3,
      [15, 20, 30],
      range(3).map((): Pair => [0.05, 0.25]),
      range(3),
    );
    batch.setBalance(0.9, 2.0);
    for (const b of breathers) b.setBalance(0.9, 2.0);
    const out = new Float32Array(6);
    for (let i = 0; i < 200; i++) {
      stepBoth(batch, breathers, 1 / 60);
      assertAllSame(batch, breathers);
      batch.weights(out);
      expect(differences("weights (Float32Array)", out, weightsOf(breathers), 1e-7)).toEqual([]);
    }
    expect((batch as unknown as { _balances: unknown })._balances).toBeNull(); // still one Ramp
  });
});

describe("speak, blendTo and setBalance: bad input", () => {
  const utterance = utteranceFromText("One short phrase, and then another one.");
  const origin = affectAt(0, 0);
  type Both = (b: Breather | BreatherBatch) => void;
  const bad: [string, Both][] = [
    ["setBalance(1.5)", (b) => b.setBalance(1.5)],
    ["setBalance(NaN)", (b) => b.setBalance(NaN)],
    ['setBalance("left")', (b) => b.setBalance("left" as unknown as number)],
    ["setBalance(true)", (b) => b.setBalance(true as unknown as number)],
    ["setBalance(0.3, 0)", (b) => b.setBalance(0.3, 0.0)],
    ["setBalance(0.3, Infinity)", (b) => b.setBalance(0.3, Infinity)],
    ['speak("hello")', (b) => b.speak("hello" as unknown as Utterance)],
    ["speak(u, {pause: 0})", (b) => b.speak(utterance, { pause: 0.0 })],
    ['speak(u, {pause: "x"})', (b) => b.speak(utterance, { pause: "x" as unknown as number })],
    ["speak(u, {maxGroup: 61})", (b) => b.speak(utterance, { maxGroup: 61 })],
    ['blendTo("panic", 2)', (b) => b.blendTo("panic" as unknown as Pattern, 2.0)],
    ["blendTo(origin, 0)", (b) => b.blendTo(origin, 0.0)],
    ["blendTo(origin, 601)", (b) => b.blendTo(origin, 601)],
    ["blendTo(origin, null)", (b) => b.blendTo(origin, null as unknown as number)],
    ['blendTo(affect("pain"), 2)', (b) => b.blendTo(affect("pain"), 2.0)],
    ['blendTo(affect("joy"), 2)', (b) => b.blendTo(affect("joy"), 2.0)],
  ];
  for (const [name, call] of bad) {
    it(`${name}: the Breather's message, one line; the batch unchanged`, () => {
      let expected: unknown = null;
      try {
        call(new Breather(LINEAR));
      } catch (error) {
        expected = error;
      }
      expect(expected).toBeInstanceOf(CommandError);
      const message = (expected as Error).message;
      expect(message).not.toContain("\n");
      const make = () => new BreatherBatch(LINEAR, 4, { rates: linspace(10, 30, 4) });
      const batch = make();
      const twin = make();
      batch.update(1.3);
      twin.update(1.3);
      let caught: unknown = null;
      try {
        call(batch);
      } catch (error) {
        caught = error;
      }
      expect(caught).toBeInstanceOf(CommandError);
      expect((caught as Error).message).toBe(message);
      expect(solosOf(batch)).toEqual([]);
      for (let i = 0; i < 50; i++) {
        batch.update(0.1);
        twin.update(0.1);
        expect([...batch.weights()]).toEqual([...twin.weights()]);
      }
    });
  }

  const selections: [string, (b: BreatherBatch) => void, string][] = [
    [
      "setBalance([0.2, 0.3])",
      (b) => b.setBalance([0.2, 0.3]),
      "balance: an array of shape (2,) is not a number or an array of shape (4,)",
    ],
    [
      "setBalance([0.2, 1.3], {where: [0, 2]})",
      (b) => b.setBalance([0.2, 1.3], 1.0, { where: [0, 2] }),
      "balance[1]: 1.3 is outside [0, 1]",
    ],
    [
      "setBalance(0.2, {where: [5]})",
      (b) => b.setBalance(0.2, 1.0, { where: [5] }),
      "where[0]: 5 is outside [0, 3]",
    ],
    [
      "speak(u, {where: [0, 0]})",
      (b) => b.speak(utterance, { where: [0, 0] }),
      "where: an index appears more than once",
    ],
    [
      "blendTo(origin, 2, {where: [true]})",
      (b) => b.blendTo(origin, 2.0, { where: [true] }),
      "where: a mask of shape (1,) is not of shape (4,)",
    ],
  ];
  for (const [name, call, message] of selections) {
    it(`${name} → ${message}`, () => {
      const batch = new BreatherBatch(LINEAR, 4, { rates: linspace(10, 30, 4) });
      expect(() => call(batch)).toThrow(new CommandError(message));
      expect(solosOf(batch)).toEqual([]);
    });
  }
});
