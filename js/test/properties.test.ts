/**
 * Invariants of the engine over random valid patterns and command schedules (fast-check), the
 * same as python/tests/test_properties.py (Hypothesis):
 *
 * - volumes, weights and the balance stay finite and in [0, 1] (spec/MODEL.md §1);
 * - frame-rate independence: the state at T depends only on T and the commands (§10);
 * - nothing jumps at immediate commands or at cycle-end transitions (§3, §5);
 * - a pushed layer plays exactly its repetitions, then pops (§4);
 * - spline cycles never overshoot their knots, and their derivative is the curve's slope (§2);
 * - evaluation is pure.
 *
 * Strategy limits that bound the volume's slope (used by the continuity check): keyframe gaps
 * ≥ 0.05 of the cycle, absolute cycles ≥ 1 s, rates ≤ 120 bpm, irregularity ≤ 0.5, immediate
 * depth ramps ≥ 0.1 s: the volume moves by less than 1000 /s, ≤ 2e-6 over the 2e-9 s around a
 * boundary.
 */

import fc from "fast-check";
import { describe, expect, it } from "vitest";

import {
  Breather,
  Cycle,
  RespiraError,
  gestures,
  loadLayer,
  loadPattern,
  type Event,
  type Transition,
  type Weights,
} from "../src/node.js";

const EPS = 1e-9;
const JUMP = 2e-6; // slope bound (1000 /s) × 2 EPS
const SAME = 1e-9; // frame-rate independence
const RUNS = { numRuns: 150 };

const GESTURES = ["sigh", "yawn", "laugh", "startle"] as const;
const TRANSITIONS: readonly Transition[] = ["at_cycle_end", "immediate"];
const LIB = gestures();

type Raw = Record<string, unknown>;

// ----- arbitraries: raw JSON patterns that are valid ------------------------------------------

const unit = (min: number, max: number) => fc.double({ min, max, noNaN: true, noDefaultInfinity: true });

/** n strictly increasing fractions from 0 to 1 with gaps ≥ 0.05. */
const knotTimes = (n: number) =>
  fc.array(unit(1, 10), { minLength: n - 1, maxLength: n - 1 }).map((w) => {
    const free = 1 - 0.05 * (n - 1);
    const total = w.reduce((a, b) => a + b, 0);
    const times = [0];
    let t = 0;
    for (const x of w.slice(0, -1)) {
      t += 0.05 + (free * x) / total;
      times.push(t);
    }
    times.push(1);
    return times;
  });

const cycles = (allowHold = true): fc.Arbitrary<Raw> => {
  const kinds = ["linear", "sine", "keyframe", "spline", ...(allowHold ? ["hold"] : [])];
  return fc.constantFrom(...kinds).chain((kind): fc.Arbitrary<Raw> => {
    const pauses = fc.record(
      {
        post_inspiratory_pause: unit(0, 3),
        post_expiratory_pause: unit(0, 3),
      },
      { requiredKeys: [] },
    );
    if (kind === "hold") return unit(0.1, 5).map((duration) => ({ kind, duration }));
    if (kind === "linear" || kind === "sine") {
      return fc.tuple(fc.option(unit(0.1, 10), { nil: undefined }), pauses).map(([ie, p]) => ({
        kind,
        ...(ie === undefined ? {} : { ie_ratio: ie }),
        ...p,
      }));
    }
    return fc.integer({ min: 2, max: 7 }).chain((n) =>
      fc
        .tuple(
          knotTimes(n),
          fc.constantFrom("relative", "absolute", null),
          unit(1, 20),
          fc.array(unit(0, 1), { minLength: n, maxLength: n }),
          pauses,
        )
        .map(([times, domain, length, volumes, p]) => {
          const ts = domain === "absolute" ? [...times.slice(0, -1).map((t) => t * length), length] : times;
          return {
            kind,
            ...(domain === null ? {} : { domain }),
            keyframes: ts.map((time, i) => ({ time, volume: volumes[i] })),
            ...p,
          };
        }),
    );
  });
};

const layers = (repeat?: number | "infinite", allowHold = true, name?: string): fc.Arbitrary<Raw> =>
  fc
    .tuple(
      cycles(allowHold),
      fc.option(unit(1, 120)),
      fc.option(unit(0, 0.9)),
      unit(0, 1),
      fc.option(unit(0, 0.5)),
      fc.option(unit(0, 1), { freq: 4 }),
    )
    .map(([cycle, rate, lo, hiFrac, irregularity, balance]) => {
      const raw: Raw = { cycle };
      if (name !== undefined) raw["name"] = name;
      const hold = cycle["kind"] === "hold";
      const absolute = cycle["domain"] === "absolute";
      if (!hold && !absolute && rate !== null) raw["rate"] = rate;
      if (!hold && lo !== null) raw["depth"] = [lo, Math.min(1, lo + 0.01 + hiFrac * (1 - lo - 0.01))];
      if (!hold && irregularity !== null) raw["irregularity"] = irregularity;
      if (balance !== null) raw["balance"] = balance;
      if (repeat !== undefined) raw["repeat"] = repeat;
      return raw;
    });

const patterns: fc.Arbitrary<Raw> = fc
  .tuple(
    fc.array(
      fc.oneof(
        { arbitrary: fc.constantFrom(...GESTURES).map((g): Raw => ({ gesture: g })), weight: 1 },
        { arbitrary: fc.integer({ min: 1, max: 3 }).chain((r) => layers(r)), weight: 4 },
      ),
      { maxLength: 2 },
    ),
    fc.integer({ min: 0, max: 5 }).chain((h) => layers(undefined, h === 0)),
    fc.option(unit(0, 1), { freq: 4 }),
  )
  .map(([items, last, balance]) => ({
    layers: [...items, last],
    ...(balance === null ? {} : { balance }),
  }));

const transitions = fc.constantFrom(...TRANSITIONS);

const commands: fc.Arbitrary<Raw> = fc.oneof(
  fc
    .tuple(
      fc.oneof(
        { arbitrary: fc.constantFrom(...GESTURES).map((g): Raw => ({ gesture: g })), weight: 1 },
        {
          arbitrary: fc
            .oneof(fc.integer({ min: 1, max: 3 }), fc.constant("infinite" as const))
            .chain((r) => layers(r)),
          weight: 3,
        },
      ),
      transitions,
    )
    .map(([layer, transition]) => ({ command: "push", layer, transition })),
  transitions.map((transition) => ({ command: "pop", transition })),
  fc
    .tuple(patterns, transitions)
    .map(([pattern, transition]) => ({ command: "set_pattern", pattern, transition })),
  fc
    .tuple(fc.constantFrom(...GESTURES), transitions)
    .map(([name, transition]) => ({ command: "gesture", name, transition })),
  fc
    .tuple(unit(0.1, 3), transitions)
    .map(([seconds, transition]) => ({ command: "suspend", seconds, transition })),
  fc
    .tuple(unit(1, 120), transitions)
    .map(([rate, transition]) => ({ command: "set_rate", rate, transition })),
  fc.tuple(unit(0, 0.9), unit(0, 1), transitions, unit(0.1, 2)).map(([lo, f, transition, ramp]) => ({
    command: "set_depth",
    depth: [lo, Math.min(1, lo + 0.01 + f * (1 - lo - 0.01))],
    transition,
    ramp,
  })),
  fc.tuple(unit(0, 1), unit(0, 2)).map(([balance, ramp]) => ({ command: "set_balance", balance, ramp })),
);

/** [time, command] pairs, times non-decreasing from 0. */
const schedules = fc.array(fc.tuple(unit(0, 4), commands), { maxLength: 6 }).map((items) => {
  let t = 0;
  return items.map(([d, c]) => {
    t += d;
    return [t, c] as [number, Raw];
  });
});

const seeds = fc.integer({ min: 0, max: 0xffffffff });

// ----- driving a breather -------------------------------------------------------------------

function breather(raw: Raw, seed = 0): Breather {
  return new Breather(loadPattern(raw, LIB), { seed });
}

/** Issue a command; returns the error message if it was refused. */
function apply(b: Breather, cmd: Raw): string | null {
  const transition = cmd["transition"] as Transition;
  try {
    switch (cmd["command"]) {
      case "push":
        b.push(loadLayer(cmd["layer"], LIB), transition);
        break;
      case "pop":
        b.pop(transition);
        break;
      case "set_pattern":
        b.setPattern(loadPattern(cmd["pattern"], LIB), transition);
        break;
      case "gesture":
        b.gesture(cmd["name"] as string, transition);
        break;
      case "suspend":
        b.suspend(cmd["seconds"] as number, transition);
        break;
      case "set_rate":
        b.setRate(cmd["rate"] as number, transition);
        break;
      case "set_depth": {
        const [lo, hi] = cmd["depth"] as [number, number];
        b.setDepth(lo, hi, transition, cmd["ramp"] as number);
        break;
      }
      default:
        b.setBalance(cmd["balance"] as number, cmd["ramp"] as number);
    }
  } catch (error) {
    if (error instanceof RespiraError) return error.message;
    throw error;
  }
  return null;
}

/** A small seeded generator (mulberry32) for step sizes and sample times. */
function random(seed: number): () => number {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

type Steps = () => number;

/** Endless step sizes: random ones, or a fixed frame rate. */
function partition(kind: "random" | "60" | "144" | "big", rng: () => number): Steps {
  if (kind === "random") {
    return () => {
      const r = rng();
      const u = rng();
      return r < 1 / 3 ? 1e-4 + u * (0.02 - 1e-4) : r < 2 / 3 ? 0.01 + u * 0.19 : 0.2 + u * 1.3;
    };
  }
  const dt = { "60": 1 / 60, "144": 1 / 144, big: 2.5 }[kind];
  return () => dt;
}

/**
 * Reach `target` exactly: steps while they stay below it, then a last step from at least
 * target/2, which floating point adds exactly (Sterbenz).
 */
function advanceTo(b: Breather, target: number, steps: Steps): void {
  for (;;) {
    const dt = steps();
    if (b.time + dt >= target) break;
    b.update(dt);
  }
  if (b.time < 0.5 * target) b.update(0.75 * target - b.time);
  if (target > b.time) b.update(target - b.time);
  expect(b.time).toBe(target);
}

type Seen = [number, number, Weights, Event[]];

function run(
  raw: Raw,
  schedule: [number, Raw][],
  checkpoints: number[],
  steps: Steps,
  seed = 0,
  onCommand?: (b: Breather, before: number, cmd: Raw) => void,
  onPoint?: (b: Breather) => void,
): { seen: Seen[]; outcomes: (string | null)[]; b: Breather } {
  const b = breather(raw, seed);
  const timeline: [number, number, number][] = [
    ...schedule.map(([t], i): [number, number, number] => [t, 0, i]),
    ...checkpoints.map((t, i): [number, number, number] => [t, 1, i]),
  ].sort((x, y) => x[0] - y[0] || x[1] - y[1] || x[2] - y[2]);
  const seen: Seen[] = [];
  const outcomes: (string | null)[] = [];
  for (const [t, what, i] of timeline) {
    advanceTo(b, t, steps);
    if (what === 0) {
      const before = b.volume();
      outcomes.push(apply(b, schedule[i][1]));
      onCommand?.(b, before, schedule[i][1]);
    } else {
      seen.push([b.time, b.volume(), b.weights(), b.drainEvents()]);
      onPoint?.(b);
    }
  }
  return { seen, outcomes, b };
}

function inUnitRange(b: Breather): void {
  const v = b.volume();
  expect(Number.isFinite(v) && v >= 0 && v <= 1, `volume ${v}`).toBe(true);
  const w = b.weights();
  for (const k of ["breathChest", "breathBelly"] as const) {
    expect(Number.isFinite(w[k]) && w[k] >= 0 && w[k] <= 1, `${k} ${w[k]}`).toBe(true);
  }
  const bal = b.balance();
  expect(bal >= 0 && bal <= 1, `balance ${bal}`).toBe(true);
}

const key = (e: Event) => `${e.type}/${e.layer}/${e.completed}`;

// ----- properties ---------------------------------------------------------------------------

describe("properties", () => {
  it("volume and weights stay finite and in the unit interval", () => {
    fc.assert(
      fc.property(
        patterns,
        schedules,
        seeds,
        fc.integer({ min: 0, max: 65536 }),
        (raw, schedule, seed, r) => {
          const rng = random(r);
          const horizon = (schedule.length ? schedule[schedule.length - 1][0] : 0) + 20;
          const points = Array.from({ length: 40 }, () => rng() * horizon).sort((a, b) => a - b);
          run(raw, schedule, points, partition("random", rng), seed, (b) => inUnitRange(b), inUnitRange);
        },
      ),
      RUNS,
    );
  });

  it("frame-rate independence: the same commands at the same times give the same state", () => {
    fc.assert(
      fc.property(
        patterns,
        schedules,
        seeds,
        fc.integer({ min: 0, max: 65536 }),
        fc.constantFrom("60" as const, "144" as const, "big" as const),
        (raw, schedule, seed, r, other) => {
          const rng = random(r);
          const horizon = (schedule.length ? schedule[schedule.length - 1][0] : 0) + 15;
          const points = [
            ...Array.from({ length: 12 }, () => rng() * horizon).sort((a, b) => a - b),
            horizon,
          ];
          const a = run(raw, schedule, points, partition("random", rng), seed);
          const b = run(raw, schedule, points, partition(other, rng), seed);
          expect(a.outcomes).toEqual(b.outcomes);
          a.seen.forEach(([ta, va, wa, ea], i) => {
            const [tb, vb, wb, eb] = b.seen[i];
            expect(ta).toBe(tb);
            expect(Math.abs(va - vb), `volume at ${ta}`).toBeLessThanOrEqual(SAME);
            expect(Math.abs(wa.breathChest - wb.breathChest)).toBeLessThanOrEqual(SAME);
            expect(Math.abs(wa.breathBelly - wb.breathBelly)).toBeLessThanOrEqual(SAME);
            expect(ea.map(key)).toEqual(eb.map(key));
            ea.forEach((e, j) => expect(Math.abs(e.time - eb[j].time)).toBeLessThanOrEqual(SAME));
          });
        },
      ),
      RUNS,
    );
  });

  it("immediate commands and cycle-end transitions do not jump", () => {
    fc.assert(
      fc.property(patterns, schedules, seeds, (raw, schedule, seed) => {
        const noJump = (b: Breather, before: number, cmd: Raw) => {
          expect(Math.abs(b.volume() - before), JSON.stringify(cmd)).toBeLessThanOrEqual(1e-12);
        };
        const horizon = (schedule.length ? schedule[schedule.length - 1][0] : 0) + 12;
        const { seen } = run(raw, schedule, [horizon], partition("big", random(0)), seed, noJump);
        const ends = [
          ...new Set(
            seen[0][3]
              .filter((e) => e.type === "cycle_end" && e.time > EPS && e.time < horizon - EPS)
              .map((e) => e.time),
          ),
        ].sort((x, y) => x - y);
        for (const tb of ends.slice(0, 6)) {
          const probe = run(raw, schedule, [tb - EPS, tb + EPS], partition("big", random(0)), seed);
          const v1 = probe.seen[0][1];
          const v2 = probe.seen[1][1];
          expect(Math.abs(v2 - v1), `at ${tb}: ${v1} → ${v2}`).toBeLessThanOrEqual(JUMP);
        }
      }),
      RUNS,
    );
  });

  it("a pushed layer plays exactly its repetitions, then pops", () => {
    fc.assert(
      fc.property(
        patterns,
        fc.integer({ min: 1, max: 4 }).chain((n) => fc.tuple(fc.constant(n), layers(n, true, "probe"))),
        transitions,
        unit(0, 5),
        seeds,
        (raw, [n, layer], transition, at, seed) => {
          const b = breather(raw, seed);
          b.update(at);
          b.push(loadLayer(layer, LIB), transition);
          // a run lasts at most 60 s × 1.5 + 6 s of pauses; at_cycle_end waits for one run first
          // (drained after every update: a short infinite hold below fills the 4096-event queue)
          const count = Math.floor(((n + 1) * 100) / 7.25) + 1;
          const events: Event[] = [];
          for (let i = 0; i < count; i++) {
            b.update(7.25);
            events.push(...b.drainEvents());
          }
          const mine = events.filter((e) => e.layer === "probe");
          const kinds = mine
            .filter((e) => ["cycle_end", "layer_popped", "layer_pushed"].includes(e.type))
            .map((e) => [e.type, e.completed]);
          const expected = [
            ["layer_pushed", 0],
            ...Array.from({ length: n }, (_, k) => ["cycle_end", k + 1]),
            ["layer_popped", n],
          ];
          expect(kinds).toEqual(expected);
          expect(mine[mine.length - 1].type).toBe("layer_popped");
          expect(b.layers).not.toContain("probe");
        },
      ),
      {
        ...RUNS,
        // found by fast-check: a 0.1 s infinite hold as the base makes 5000 events in 500 s
        examples: [
          [
            { layers: [{ cycle: { kind: "hold", duration: 0.1 } }] },
            [4, { cycle: { kind: "linear" }, name: "probe", repeat: 4 }],
            "at_cycle_end",
            0,
            0,
          ],
        ],
      },
    );
  });

  it("spline cycles stay within their knots and their derivative is their slope", () => {
    fc.assert(
      fc.property(fc.array(unit(1e-3, 1), { minLength: 1, maxLength: 9 }), fc.context(), (gaps, ctx) => {
        let t = 0;
        const times = [0, ...gaps.map((g) => (t += g))].map((x) => x / t);
        times[times.length - 1] = 1;
        if (times.some((x, i) => i > 0 && x <= times[i - 1])) return;
        const volumes = times
          .map((_, i) => (Math.sin(i * 12.9898 + gaps[0] * 78.233) * 43758.5453) % 1)
          .map(Math.abs);
        ctx.log(JSON.stringify({ times, volumes }));
        const cycle = Cycle.keyframes("spline", "relative", times, volumes);
        for (let k = 0; k < cycle.taus.length - 1; k++) {
          const lo = Math.min(cycle.shape[k], cycle.shape[k + 1]);
          const hi = Math.max(cycle.shape[k], cycle.shape[k + 1]);
          for (let j = 0; j <= 16; j++) {
            const tau = cycle.taus[k] + ((cycle.taus[k + 1] - cycle.taus[k]) * j) / 16;
            const s = cycle.value(tau);
            expect(s).toBeGreaterThanOrEqual(lo - 1e-12);
            expect(s).toBeLessThanOrEqual(hi + 1e-12);
          }
          const h = cycle.taus[k + 1] - cycle.taus[k];
          const mid = cycle.taus[k] + h / 2;
          const e = h * 1e-4;
          const numeric = (cycle.value(mid + e) - cycle.value(mid - e)) / (2 * e);
          const d = cycle.derivative(mid);
          expect(Math.abs(d - numeric)).toBeLessThanOrEqual(1e-4 * Math.max(1, Math.abs(d), 1 / h));
        }
      }),
      { numRuns: 300 },
    );
  });

  it("evaluation is pure", () => {
    fc.assert(
      fc.property(
        patterns,
        schedules,
        seeds,
        fc.integer({ min: 0, max: 65536 }),
        (raw, schedule, seed, r) => {
          const pure = (b: Breather) => {
            const v = b.volume();
            const w = b.weights();
            const s = JSON.stringify(b.state());
            expect(b.volume()).toBe(v);
            expect(b.weights()).toEqual(w);
            expect(JSON.stringify(b.state())).toBe(s);
            b.drainEvents();
            expect(b.volume()).toBe(v);
            expect(b.weights()).toEqual(w);
          };
          const rng = random(r);
          const horizon = (schedule.length ? schedule[schedule.length - 1][0] : 0) + 10;
          run(
            raw,
            schedule,
            Array.from({ length: 10 }, () => rng() * horizon).sort((a, b) => a - b),
            partition("random", rng),
            seed,
            undefined,
            pure,
          );
        },
      ),
      RUNS,
    );
  });
});
