/**
 * The live viewer's frame timings: rolling means over the last 120 frames (the timing line,
 * `respiraViewer.stats()`), a measurement over the next N frames (`respiraViewer.measure()`), and
 * the benchmark that times the breathing and the face + idle motion over many updates.
 */

import type { Character, FaceDriver } from "./character.js";
import type { Performance } from "./staging.js";

/** Rolling frame timings (milliseconds), for the timing overlay and tests. */
export interface Stats {
  frames: number;
  /** Breathing: the breather's update to this frame's time and its weights written to the mesh. */
  breathing: number;
  /** Face, idle motion, head pull (everything else of the animation). */
  display: number;
  /** renderer.render (CPU side; the GPU's work is in `interval`). */
  render: number;
  /** Plot and overlays. */
  overlay: number;
  /** Between animation frames (1000 / fps). */
  interval: number;
  /**
   * `measure()` only: the same two costs timed over many repetitions after the frames (the
   * browser's clock is coarse, 0.1 ms without cross-origin isolation): one breathing update (1/60 s
   * plus the weights written to the meshes), and one face + idle motion update.
   */
  breathingEach?: number;
  displayEach?: number;
}

/** One frame's parts (milliseconds). */
export interface FrameParts {
  breathing: number;
  display: number;
  render: number;
  overlay: number;
}

/** What `bench()` measures: milliseconds per update. */
export interface Bench {
  breathingEach: number;
  displayEach: number;
}

/** The mean of the last `size` values. */
export class Rolling {
  private sum = 0;
  private readonly buf: Float64Array;
  private i = 0;
  private n = 0;
  constructor(size: number) {
    this.buf = new Float64Array(size);
  }
  add(x: number): void {
    this.sum += x - this.buf[this.i];
    this.buf[this.i] = x;
    this.i = (this.i + 1) % this.buf.length;
    this.n = Math.min(this.buf.length, this.n + 1);
  }
  get mean(): number {
    return this.n ? this.sum / this.n : 0;
  }
}

const WINDOW = 120;

export class FrameStats {
  private readonly breathing = new Rolling(WINDOW);
  private readonly display = new Rolling(WINDOW);
  private readonly render = new Rolling(WINDOW);
  private readonly overlay = new Rolling(WINDOW);
  private readonly interval = new Rolling(WINDOW);
  private count = 0;
  private waiting: { until: number; acc: Stats; resolve: (s: Stats) => void } | null = null;

  /** `bench` runs when a measurement ends, its result added to it. */
  constructor(private readonly bench: () => Bench) {}

  /** Frames counted so far. */
  get frames(): number {
    return this.count;
  }

  /**
   * Count one frame: its parts, `since` the previous frame began (ms, null for the first frame:
   * the rolling interval) and the time step it took (`dt`, ms: a measurement's interval).
   */
  frame(parts: FrameParts, since: number | null, dt: number): void {
    if (since !== null) this.interval.add(since);
    this.breathing.add(parts.breathing);
    this.display.add(parts.display);
    this.render.add(parts.render);
    this.overlay.add(parts.overlay);
    this.count++;
    const w = this.waiting;
    if (!w) return;
    w.acc.breathing += parts.breathing;
    w.acc.display += parts.display;
    w.acc.render += parts.render;
    w.acc.overlay += parts.overlay;
    w.acc.frames++;
    if (w.acc.frames > 1) w.acc.interval += dt;
    if (w.acc.frames >= w.until) {
      this.waiting = null;
      const n = w.acc.frames;
      w.resolve({
        frames: n,
        breathing: w.acc.breathing / n,
        display: w.acc.display / n,
        render: w.acc.render / n,
        overlay: w.acc.overlay / n,
        interval: w.acc.interval / Math.max(1, n - 1),
        ...this.bench(),
      });
    }
  }

  /** The rolling means. */
  snapshot(): Stats {
    return {
      frames: this.count,
      breathing: this.breathing.mean,
      display: this.display.mean,
      render: this.render.mean,
      overlay: this.overlay.mean,
      interval: this.interval.mean,
    };
  }

  /** The means over the next `frames` frames, then the benchmark (a new call replaces a pending one). */
  measure(frames: number): Promise<Stats> {
    return new Promise((resolve) => {
      this.waiting = {
        until: frames,
        acc: { frames: 0, breathing: 0, display: 0, render: 0, overlay: 0, interval: 0 },
        resolve,
      };
    });
  }
}

/** The timing line: `frame 87.0 ms (11 fps) · breathing 1.0 µs · face+idle 40 µs · render 0.65 ms`. */
export function timingText(s: Stats): string {
  return (
    `frame ${s.interval.toFixed(1)} ms (${(1000 / Math.max(1e-3, s.interval)).toFixed(0)} fps) · ` +
    `breathing ${(s.breathing * 1000).toFixed(1)} µs · face+idle ${(s.display * 1000).toFixed(0)} µs · ` +
    `render ${s.render.toFixed(2)} ms`
  );
}

/**
 * Many updates of `scratch` (a new performance of the current stimulus) on the current character:
 * 20,000 breathing updates of 1/60 s, 2,000 face + idle motion updates; then `live` is put back on
 * the character.
 */
export function bench(
  scratch: Performance,
  live: Performance,
  character: Character | null,
  driver: FaceDriver | null,
): Bench {
  const p = scratch;
  const c = character;
  const N = 20_000,
    M = 2_000;
  let t = performance.now();
  for (let i = 0; i < N; i++) {
    p.advanceTo(p.time + 1 / 60);
    if (c) p.applyBreathing(c);
  }
  const breathingEach = (performance.now() - t) / N;
  t = performance.now();
  if (c && driver) for (let i = 0; i < M; i++) p.applyDisplay(c, driver);
  const displayEach = (performance.now() - t) / M;
  if (c && driver) live.applyTo(c, driver); // back to the live pose
  return { breathingEach, displayEach };
}
