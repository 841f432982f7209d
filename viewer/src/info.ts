/**
 * The information box (top left): the state and condition, what the paper says of it, the volume,
 * the time, the model, the layer stack (top first), the frame timing line.
 */

import type { Performance } from "./staging.js";

/** What the box says of a stimulus: the paper's words, or the control condition's. */
export function describe(perf: Performance): string {
  const s = perf.stimulus;
  if (perf.condition === "control") {
    return `Control: neutral breathing (15 breaths/min, 5–25 %) with the ${s.face.preset} face.`;
  }
  return s.paper;
}

export class InfoBox {
  private readonly el: Record<
    "state" | "condition" | "paper" | "volume" | "time" | "model" | "stack" | "timing",
    HTMLElement
  >;
  private lastStack = "";

  constructor(parent: HTMLElement) {
    const info = document.createElement("div");
    info.id = "info";
    info.innerHTML = `<div class="title"><span id="state-name"></span> <span id="condition-name"></span></div>
    <div id="paper"></div>
    <div class="readout"><span>volume <b id="volume">–</b></span><span>t <b id="time">–</b></span>
    <span id="model-name"></span></div>
    <div id="stack" title="the layer stack, top (playing) first"></div>
    <div id="timing" hidden></div>`;
    parent.appendChild(info);
    const $ = (id: string) => info.querySelector(`#${id}`) as HTMLElement;
    this.el = {
      state: $("state-name"),
      condition: $("condition-name"),
      paper: $("paper"),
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
