// TypeScript runtime benchmark: breather updates per second in Node for 10,000 breathers, each
// figure against a baseline loop timed in the same run (the bare triangle-wave arithmetic).
//
//   npm run build -w js && node bench/bench_js.mjs        (or: npm run bench)
//
// Rows (best and median of ROUNDS interleaved rounds of FRAMES frames at 60 fps, after warm-up):
//   baseline     10,000 triangle waves in a Float64Array loop: phase += dt·rate/60, wrap, value
//   update       breather.update(1/60) on each of 10,000 breathers (the 15 study patterns, some
//                with irregularity, staggered so that boundaries fall on different frames)
//   update+w     update, then weights(out) into one reused object (what a renderer does)
//   frame        update + weights(out) + drainEvents() (every frame, as a game loop would)
//   batch        one BreatherBatch of 10,000 (rates 10–30 breaths/min, random phases, seeds
//                0…9,999): update(1/60) + weights(out) into one Float32Array of 20,000, for a
//                linear (neutral), a sine and a spline (post-expiratory pause, irregularity 0.2)
//                layer, as in bench_engine.py; and update(1/60) alone for the linear layer; and
//                the linear one with 100 of them speaking (each on a Breather of its own)
// Targets: update ≥ 20 million updates/s on one core, i.e. 10,000 characters < 0.5 ms a frame;
// a batch's update + weights ≥ 50 million breather-updates/s (10,000 in < 0.2 ms a frame).
// Prints a Markdown table.

import os from "node:os";
import { performance } from "node:perf_hooks";

import { Breather, BreatherBatch, affect, affects, loadPattern, utteranceFromText } from "respira";

const N = 10_000;
const FRAMES = 600; // 10 s of animation per round
const ROUNDS = 9;
const DT = 1 / 60;
const TARGET = 20e6;
const BATCH_TARGET = 50e6;

function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  return s[s.length >> 1];
}

/**
 * Times every loop ROUNDS times, the loops interleaved round by round (so that a busy machine
 * slows them alike), after two warm-up rounds each; returns [best, median] seconds per loop.
 */
function timeAll(rounds) {
  for (const round of rounds) {
    round();
    round();
  }
  const times = rounds.map(() => []);
  for (let r = 0; r < ROUNDS; r++) {
    rounds.forEach((round, i) => {
      const t0 = performance.now();
      round();
      times[i].push((performance.now() - t0) / 1000);
    });
  }
  return times.map((ts) => [Math.min(...ts), median(ts)]);
}

// ----- baseline: the bare triangle wave -------------------------------------------------------
const phase = new Float64Array(N);
const rate = new Float64Array(N);
const lo = new Float64Array(N);
const hi = new Float64Array(N);
const out = new Float64Array(N);
for (let i = 0; i < N; i++) {
  phase[i] = (i * 0.618033988749895) % 1;
  rate[i] = 10 + (i % 50);
  lo[i] = 0.05;
  hi[i] = 0.25 + 0.15 * ((i % 7) / 7);
}
let sink = 0;
function baselineRound() {
  for (let f = 0; f < FRAMES; f++) {
    for (let i = 0; i < N; i++) {
      let p = phase[i] + (DT * rate[i]) / 60;
      if (p >= 1) p -= 1;
      phase[i] = p;
      out[i] = lo[i] + (hi[i] - lo[i]) * (1 - Math.abs(2 * p - 1));
    }
  }
  sink += out[N - 1];
}

// ----- breathers ------------------------------------------------------------------------------
const patterns = [
  affect("neutral"),
  ...[...affects().keys()].map((name) => affect(name)),
  loadPattern({ name: "irregular", layers: [{ cycle: { kind: "sine" }, rate: 14, irregularity: 0.3 }] }),
  loadPattern({
    name: "spline",
    layers: [
      {
        cycle: {
          kind: "spline",
          keyframes: [
            { time: 0, volume: 0.05 },
            { time: 0.35, volume: 0.3 },
            { time: 0.5, volume: 0.28 },
            { time: 1, volume: 0.05 },
          ],
        },
        rate: 16,
        irregularity: 0.1,
      },
    ],
  }),
];

const breathers = [];
for (let i = 0; i < N; i++) {
  const b = new Breather(patterns[i % patterns.length], { seed: i });
  b.update((i * 0.37) % 4); // stagger the cycles
  b.drainEvents();
  breathers.push(b);
}
const w = { breathChest: 0, breathBelly: 0 };

function updateRound() {
  for (let f = 0; f < FRAMES; f++) {
    for (let i = 0; i < N; i++) breathers[i].update(DT);
  }
  for (let i = 0; i < N; i++) breathers[i].drainEvents(); // keep the queues short between rounds
}
function weightsRound() {
  let s = 0;
  for (let f = 0; f < FRAMES; f++) {
    for (let i = 0; i < N; i++) {
      const b = breathers[i];
      b.update(DT);
      s += b.weights(w).breathChest;
    }
  }
  for (let i = 0; i < N; i++) breathers[i].drainEvents();
  sink += s;
}
function frameRound() {
  let s = 0;
  for (let f = 0; f < FRAMES; f++) {
    for (let i = 0; i < N; i++) {
      const b = breathers[i];
      b.update(DT);
      s += b.weights(w).breathBelly + b.drainEvents().length;
    }
  }
  sink += s;
}

// ----- a batch ------------------------------------------------------------------------------
let seed = 1; // a fixed generator (mulberry32), so that every run draws the same crowd
function random() {
  seed = (seed + 0x6d2b79f5) >>> 0;
  let t = seed;
  t = Math.imul(t ^ (t >>> 15), t | 1);
  t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
  return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
}
const crowdRates = Float64Array.from({ length: N }, () => 10 + 20 * random());
const crowdPhases = Float64Array.from({ length: N }, () => random());
const crowdSeeds = Uint32Array.from({ length: N }, (_, i) => i);
const batchPatterns = [
  ["linear (neutral)", affect("neutral")],
  ["sine", loadPattern({ layers: [{ cycle: { kind: "sine" } }] })],
  [
    "spline, pause, irregularity 0.2",
    loadPattern({
      name: "crowd",
      layers: [
        {
          irregularity: 0.2,
          cycle: {
            kind: "spline",
            post_expiratory_pause: 0.3,
            keyframes: [
              { time: 0, volume: 0.05 },
              { time: 0.35, volume: 0.3 },
              { time: 0.45, volume: 0.28 },
              { time: 0.8, volume: 0.1 },
              { time: 1, volume: 0.05 },
            ],
          },
        },
      ],
    }),
  ],
];
const crowdWeights = new Float32Array(2 * N);
function batchRound(batch) {
  return () => {
    for (let f = 0; f < FRAMES; f++) {
      batch.update(DT);
      batch.weights(crowdWeights);
    }
    sink += crowdWeights[2 * N - 1];
  };
}
const batchRounds = batchPatterns.map(([, pattern]) =>
  batchRound(
    new BreatherBatch(pattern, N, {
      rates: crowdRates,
      phases: crowdPhases,
      seeds: crowdSeeds,
    }),
  ),
);
const updateOnly = new BreatherBatch(batchPatterns[0][1], N, {
  rates: crowdRates,
  phases: crowdPhases,
  seeds: crowdSeeds,
});
function batchUpdateRound() {
  for (let f = 0; f < FRAMES; f++) updateOnly.update(DT);
  sink += updateOnly.time;
}
// 1 % of the crowd speaking: each round they speak a sentence again (longer than a round), so
// that they are on a Breather of their own throughout
const SPEAKERS = N / 100;
const speaking = new BreatherBatch(batchPatterns[0][1], N, {
  rates: crowdRates,
  phases: crowdPhases,
  seeds: crowdSeeds,
});
const sentence = utteranceFromText(
  "Good evening, everyone, and welcome to the square. The lights will come on in a minute, " +
    "so please stay where you are, keep the aisles clear, and enjoy the show.",
);
if (!(sentence.end > FRAMES * DT)) throw new Error("the sentence must last longer than a round");
const speakers = Int32Array.from({ length: SPEAKERS }, (_, i) => i);
function speakingRound() {
  speaking.speak(sentence, { where: speakers });
  for (let f = 0; f < FRAMES; f++) {
    speaking.update(DT);
    speaking.weights(crowdWeights);
  }
  sink += crowdWeights[2 * N - 1];
}

const perRound = N * FRAMES;
const names = [
  "baseline: bare triangle wave (Float64Array loop)",
  "Breather.update(1/60)",
  "update + weights(out)",
  "update + weights(out) + drainEvents()",
  ...batchPatterns.map(([name]) => `BreatherBatch, ${name}: update + weights(Float32Array)`),
  "BreatherBatch, linear (neutral): update alone",
  `BreatherBatch, linear (neutral), ${SPEAKERS} of them speaking: update + weights(Float32Array)`,
];
const results = timeAll([
  baselineRound,
  updateRound,
  weightsRound,
  frameRound,
  ...batchRounds,
  batchUpdateRound,
  speakingRound,
]);
const base = results[0][0];
const cpu = os.cpus()[0]?.model ?? "unknown CPU";
console.log(
  `Node ${process.version}, ${cpu}, load average ${os.loadavg()[0].toFixed(1)}, ` +
    `${N.toLocaleString("en")} breathers × ${FRAMES} frames, best and median of ${ROUNDS} interleaved rounds ` +
    `(checksum ${sink.toFixed(3)})\n`,
);
console.log(
  "| loop | updates/s (best) | updates/s (median) | ms per 60 fps frame (best) | × baseline (best) |",
);
console.log("|---|---:|---:|---:|---:|");
results.forEach(([best, med], i) => {
  console.log(
    `| ${names[i]} | ${(perRound / best / 1e6).toFixed(1)} M | ${(perRound / med / 1e6).toFixed(1)} M | ` +
      `${((best / FRAMES) * 1000).toFixed(3)} | ${(best / base).toFixed(2)} |`,
  );
});
const updateRate = perRound / results[1][0];
console.log(
  `\nupdate: ${(updateRate / 1e6).toFixed(1)} M updates/s (best round), target ≥ ${TARGET / 1e6} M: ` +
    (updateRate >= TARGET ? "met" : "NOT met"),
);
batchPatterns.forEach(([name], i) => {
  const [best, med] = results[4 + i];
  const rate = perRound / best;
  console.log(
    `BreatherBatch, ${name}: update + weights ${(rate / 1e6).toFixed(1)} M breather-updates/s (best round), ` +
      `${(perRound / med / 1e6).toFixed(1)} M (median), target ≥ ${BATCH_TARGET / 1e6} M: ` +
      (rate >= BATCH_TARGET ? "met" : "NOT met") +
      (perRound / med >= BATCH_TARGET ? "" : " (not at the median)"),
  );
});
