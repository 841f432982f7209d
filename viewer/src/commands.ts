/**
 * The breathing commands the panel makes from its settings: a custom pattern (cycle kind, I:E
 * ratio, rate, depth, irregularity) and the layers to push (the custom one, a 1 s suspension, a
 * gesture or a state's pattern, with its repetitions). Built with the runtime's own loaders, so a
 * bad value is refused with the runtime's message.
 */

import { INFINITE, Layer, gestures, loadLayer, loadPattern, type Pattern } from "respira";

import { CHOICES } from "./presets.js";
import type { Settings } from "./settings.js";
import { Performance } from "./staging.js";

/** The layer choices that are not a gesture or a state. */
export const CUSTOM = "custom (the breathing above)";
export const SUSPEND = "suspend 1 s";

/** What can be pushed: the custom layer, a 1 s suspension, the gestures, the states. */
export function layerChoices(): string[] {
  return [CUSTOM, SUSPEND, ...gestures().keys(), ...CHOICES];
}

/** The custom layer's document (as in a pattern file). */
export function customLayer(s: Settings, repeat: number | "infinite"): unknown {
  const cycle: Record<string, unknown> = { kind: s.kind };
  if (s.kind === "linear" || s.kind === "sine") cycle.ie_ratio = s.ie;
  else {
    const f = s.ie / (1 + s.ie);
    cycle.keyframes = [
      { time: 0, volume: 0 },
      { time: f, volume: 1 },
      { time: 1, volume: 0 },
    ];
  }
  return {
    name: "custom",
    cycle,
    rate: s.rate,
    depth: [s.low, s.high],
    irregularity: s.irregularity,
    repeat,
  };
}

/** "apply as the pattern": the custom layer, for ever. */
export function customPattern(s: Settings): Pattern {
  return loadPattern({ name: "custom", layers: [customLayer(s, "infinite")] }, gestures());
}

/** "push": the chosen layer(s), the chosen repetitions applying to the last one pushed. */
export function layersToPush(s: Settings): readonly Layer[] {
  const repeat = s.forever ? INFINITE : s.repeat;
  const choice = s.layer;
  const count = s.forever ? "infinite" : s.repeat;
  if (choice.startsWith("custom")) {
    return loadLayer(customLayer(s, count), gestures(), "custom");
  }
  if (choice === SUSPEND) {
    return loadLayer(
      { name: "suspend", cycle: { kind: "hold", duration: 1 }, repeat: count },
      gestures(),
      "suspend",
    );
  }
  const g = gestures().get(choice);
  const source = g ?? new Performance(choice, "expressive").stimulus.pattern.layers;
  // the chosen repetitions apply to the last layer pushed (a pattern's base repeats for ever)
  return source.map((l, i) =>
    i === source.length - 1 || g
      ? new Layer(l.cycle, {
          name: l.name,
          rate: l.rate,
          depth: l.depth,
          repeat,
          balance: l.balance,
          irregularity: l.irregularity,
        })
      : l,
  );
}
