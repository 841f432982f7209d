/**
 * layout.ts: the view's insets and the plot's size, worked out by hand for windows with the panel
 * open or folded, the plot on or off, and the information column leaving room beside it or not.
 */

import { describe, expect, it } from "vitest";

import { NARROW, PANEL_WIDTH, PLOT_HEIGHT, layout } from "../src/layout.js";

/** The information column's right edge on a wide window: 12 px margin + 340 px. */
const COLUMN = 352;

describe("layout", () => {
  it("makes room for the open panel and the plot", () => {
    expect([PANEL_WIDTH, PLOT_HEIGHT, NARROW]).toEqual([300, 170, 700]);
    // free width 1280 − 316 = 964; beside the column (360) there is room for 0.75 × (800 − 170):
    // the character is centred between the column and the panel, at (360 + 964) / 2 = 662
    expect(layout({ width: 1280, height: 800, panelClosed: false, plot: true, column: COLUMN })).toEqual({
      left: 2 * 662 - 964,
      right: 316,
      bottom: 170,
      plot: { width: 940, height: 154 },
    });
  });

  it("without the plot the view reaches the bottom", () => {
    // room needed: 0.75 × 800 = 600 ≤ 964 − 360 = 604, still roomy
    expect(layout({ width: 1280, height: 800, panelClosed: false, plot: false, column: COLUMN })).toEqual({
      left: 360,
      right: 316,
      bottom: 0,
      plot: null,
    });
    // a little taller: not roomy; the centre 150 px right of the column, 510
    expect(layout({ width: 1280, height: 810, panelClosed: false, plot: false, column: COLUMN })).toEqual({
      left: 2 * 510 - 964,
      right: 316,
      bottom: 0,
      plot: null,
    });
  });

  it("a folded panel leaves the whole width", () => {
    // free width 1280; roomy: centre (360 + 1280) / 2 = 820
    expect(layout({ width: 1280, height: 800, panelClosed: true, plot: true, column: COLUMN })).toEqual({
      left: 2 * 820 - 1280,
      right: 0,
      bottom: 170,
      plot: { width: 1256, height: 154 },
    });
  });

  it("on a narrow window the open panel is not made room for", () => {
    // 700 px is narrow: free width 700, 700 − 360 = 340 < 472.5, not roomy: centre min(510, 550) = 510
    expect(layout({ width: 700, height: 800, panelClosed: false, plot: true, column: COLUMN })).toEqual({
      left: 2 * 510 - 700,
      right: 0,
      bottom: 170,
      plot: { width: 676, height: 154 },
    });
    // 701 px is not: the panel takes 316 px, the plot keeps at least 200 px
    const l = layout({ width: 701, height: 800, panelClosed: false, plot: true, column: COLUMN });
    expect(l.right).toBe(316);
    expect(l.plot).toEqual({ width: 361, height: 154 });
    // free width 385: centre max(192.5, min(510, 235)) = 235
    expect(l.left).toBe(2 * 235 - 385);
    expect(layout({ width: 400, height: 600, panelClosed: false, plot: true, column: 376 }).plot).toEqual({
      width: 376,
      height: 154,
    });
    expect(layout({ width: 300, height: 600, panelClosed: false, plot: true, column: 276 }).plot).toEqual({
      width: 276,
      height: 154,
    });
    expect(layout({ width: 200, height: 600, panelClosed: false, plot: true, column: 176 }).plot).toEqual({
      width: 200,
      height: 154,
    });
  });

  it("a column that leaves the middle free moves nothing", () => {
    // no column to speak of: the centre of the free width, 482, is already right of it
    expect(layout({ width: 1280, height: 800, panelClosed: false, plot: true, column: -8 }).left).toBe(0);
    // a tall narrow window: the centre of the free width wins over 150 px right of the column
    expect(layout({ width: 1280, height: 4000, panelClosed: false, plot: true, column: 0 }).left).toBe(0);
  });
});
