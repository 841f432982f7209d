/**
 * The information box (top left): the state, the condition and the preset set, what the paper
 * says of it (and, where the set changes the state, why), the volume, the time, the model, the
 * layer stack (top first), the frame timing line.
 */

import type { Performance } from "./staging.js";

/**
 * What the box says of a stimulus: the paper's words (marked as the paper's where the preset set
 * changes the state), or the control condition's.
 */
export function describe(perf: Performance): string {
  const s = perf.stimulus;
  if (perf.condition === "control") {
    return `Control: neutral breathing (15 breaths/min, 5–25 %) with the ${s.face.preset} face.`;
  }
  // a state the set changes: the paper's words are no longer what plays
  return s.change === null ? s.paper : `The paper (paper2010): ${s.paper}`;
}

/** What the box says of the preset set: its name, and why it changes this state (or nothing). */
export function describeSet(perf: Performance): { name: string; change: string } {
  const s = perf.stimulus;
  return {
    name: s.presets,
    change: s.change === null ? "" : `${s.presets} changes this state: ${s.change}`,
  };
}

export class InfoBox {
  private readonly el: Record<
    "state" | "condition" | "presets" | "paper" | "change" | "volume" | "time" | "model" | "stack" | "timing",
    HTMLElement
  >;
  private lastStack = "";

  constructor(parent: HTMLElement) {
    const info = document.createElement("div");
    info.id = "info";
    info.innerHTML = `<div class="title"><span id="state-name"></span> <span id="condition-name"></span>
    <span id="presets-name" title="the preset set"></span></div>
    <div id="paper"></div>
    <div id="change" hidden></div>
    <div class="readout"><span>volume <b id="volume">–</b></span><span>t <b id="time">–</b></span>
    <span id="model-name"></span></div>
    <div id="stack" title="the layer stack, top (playing) first"></div>
    <div id="timing" hidden></div>`;
    parent.appendChild(info);
    const $ = (id: string) => info.querySelector(`#${id}`) as HTMLElement;
    this.el = {
      state: $("state-name"),
      condition: $("condition-name"),
      presets: $("presets-name"),
      paper: $("paper"),
      change: $("change"),
      volume: $("volume"),
      time: $("time"),
      model: $("model-name"),
      stack: $("stack"),
      timing: $("timing"),
    };
  }

  /** A new stimulus: its name, condition and description. */
  stimulus(perf: Performance): void {
    this.el.state.textContent = perf.stimulus.name;
    this.el.condition.textContent = perf.condition;
    this.el.paper.textContent = describe(perf);
    const set = describeSet(perf);
    this.el.presets.textContent = set.name;
    this.el.change.textContent = set.change;
    this.el.change.hidden = set.change === "";
  }

  model(label: string): void {
    this.el.model.textContent = label;
  }

  /** Each frame: the volume, the time, the layer stack (rewritten only when it changes). */
  readout(perf: Performance): void {
    this.el.volume.textContent = `${(perf.volume() * 100).toFixed(1)} %`;
    this.el.time.textContent = `${perf.time.toFixed(1)} s`;
    const stack = perf.breather.layers.join(" ▸ ");
    if (stack !== this.lastStack) {
      this.el.stack.textContent = `layers (top first): ${stack}`;
      this.lastStack = stack;
    }
  }

  /** Show or hide the timing line. */
  showTiming(on: boolean): void {
    this.el.timing.hidden = !on;
  }

  timing(text: string): void {
    this.el.timing.textContent = text;
  }
}
