/**
 * stats.ts: the rolling means, a measurement over the next frames (the means of those frames, the
 * interval from their time steps, then the benchmark), and the timing line.
 */

import { describe, expect, it } from "vitest";

import { FrameStats, Rolling, timingText, type Bench } from "../src/stats.js";

const parts = (k: number) => ({ breathing: 0.001 * k, display: 0.01 * k, render: 0.5 * k, overlay: 0.2 * k });

describe("Rolling", () => {
  it("is the mean of the last values, 0 before any", () => {
    const r = new Rolling(3);
    expect(r.mean).toBe(0);
    r.add(3);
    expect(r.mean).toBe(3);
    r.add(6);
    expect(r.mean).toBe(4.5);
    for (const x of [1, 2, 3, 4, 5]) r.add(x);
    expect(r.mean).toBe(4); // 3, 4, 5
  });
});

describe("FrameStats", () => {
  it("counts frames and keeps the means of the last 120", () => {
    const s = new FrameStats(() => ({ breathingEach: 0, displayEach: 0 }));
    s.frame(parts(1), null, 0); // the first frame has no interval
    s.frame(parts(3), 20, 20);
    expect(s.frames).toBe(2);
    const snap = s.snapshot();
    expect(snap.frames).toBe(2);
    expect(snap.breathing).toBeCloseTo(0.002);
    expect(snap.display).toBeCloseTo(0.02);
    expect(snap.render).toBeCloseTo(1);
    expect(snap.overlay).toBeCloseTo(0.4);
    expect(snap.interval).toBe(20);
    expect(snap.breathingEach).toBeUndefined();
    for (let i = 0; i < 200; i++) s.frame(parts(5), 100, 100);
    expect(s.snapshot().render).toBeCloseTo(2.5);
    expect(s.snapshot().interval).toBe(100);
  });

  it("measures the next frames, then runs the benchmark once", async () => {
    let benches = 0;
    const bench: Bench = { breathingEach: 0.0012, displayEach: 0.04 };
    const s = new FrameStats(() => {
      benches++;
      return bench;
    });
    s.frame(parts(100), null, 0); // before the measurement: not in it
    const result = s.measure(3);
    let done = false;
    void result.then(() => {
      done = true;
    });
    s.frame(parts(1), 16, 16);
    s.frame(parts(2), 17, 17);
    await Promise.resolve();
    expect(done).toBe(false);
    expect(benches).toBe(0);
    // the time step, not the time between frames, makes a measurement's interval
    s.frame(parts(3), 250, 100);
    const m = await result;
    expect(benches).toBe(1);
    expect(m.frames).toBe(3);
    expect(m.breathing).toBeCloseTo(0.002);
    expect(m.render).toBeCloseTo(1);
    expect(m.overlay).toBeCloseTo(0.4);
    expect(m.interval).toBeCloseTo((17 + 100) / 2); // the first frame's step is before the measurement
    expect(m.breathingEach).toBe(0.0012);
    expect(m.displayEach).toBe(0.04);
    s.frame(parts(1), 16, 16);
    expect(benches).toBe(1);
  });

  it("a measurement of one frame has no interval to divide", async () => {
    const s = new FrameStats(() => ({ breathingEach: 1, displayEach: 2 }));
    const result = s.measure(1);
    s.frame(parts(2), 30, 30);
    expect((await result).interval).toBe(0);
  });
});

describe("timingText", () => {
  it("says the frame, fps, breathing (µs), face + idle (µs) and render (ms)", () => {
    expect(
      timingText({
        frames: 9,
        interval: 87.04,
        breathing: 0.00104,
        display: 0.0404,
        render: 0.654,
        overlay: 0.3,
      }),
    ).toBe("frame 87.0 ms (11 fps) · breathing 1.0 µs · face+idle 40 µs · render 0.65 ms");
    expect(timingText({ frames: 0, interval: 0, breathing: 0, display: 0, render: 0, overlay: 0 })).toBe(
      "frame 0.0 ms (1000000 fps) · breathing 0.0 µs · face+idle 0 µs · render 0.00 ms",
    );
  });
});
