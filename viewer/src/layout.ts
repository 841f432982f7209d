/**
 * Where the live view goes: the area the panel (right) and the plot (bottom) leave free, with the
 * character centred so that its head stays clear of the information column (top left). A pure
 * function of the window's size and what is shown; live.ts applies it to the plot and the stage.
 */

/** The panel's width (px). */
export const PANEL_WIDTH = 300;
/** The plot's band at the bottom (px, its margins included). */
export const PLOT_HEIGHT = 170;
/** Below this window width the open panel covers the view and is not made room for. */
export const NARROW = 700;

export interface LayoutInput {
  /** The window (CSS px). */
  width: number;
  height: number;
  /** The panel is folded (its title clicked). */
  panelClosed: boolean;
  /** The live plot is shown. */
  plot: boolean;
  /** The information column's right edge (CSS px). */
  column: number;
}

export interface Layout {
  /** The view's insets (px) for Stage3D.setSize: the character is centred in what is left. */
  left: number;
  right: number;
  bottom: number;
  /** The plot's size (px), or null when it is hidden. */
  plot: { width: number; height: number } | null;
}

export function layout(input: LayoutInput): Layout {
  const { width: W, height: H } = input;
  const panelOpen = !input.panelClosed && W > NARROW;
  const right = panelOpen ? PANEL_WIDTH + 16 : 0;
  const bottom = input.plot ? PLOT_HEIGHT : 0;
  // keep the head clear of the information column when there is room beside it
  // (centred between the column and the panel when there is room, else at least 150 px right
  // of the column, where the head — right of the chest in the 45° view — is clear of it)
  const column = input.column + 8;
  const roomy = W - right - column >= 0.75 * (H - bottom);
  const cx = Math.max(
    (W - right) / 2,
    roomy ? (column + W - right) / 2 : Math.min(column + 150, W - right - 150),
  );
  const left = Math.max(0, 2 * cx - (W - right));
  return {
    left,
    right,
    bottom,
    plot: input.plot ? { width: Math.max(200, W - right - 24), height: PLOT_HEIGHT - 16 } : null,
  };
}
