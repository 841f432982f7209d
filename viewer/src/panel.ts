/**
 * The control panel (lil-gui, top right): Stimulus, Breathing, Layers and View, bound to the
 * settings (settings.ts); what its controls do is the caller's (`PanelActions`).
 */

import GUI, { type Controller } from "lil-gui";
import { AT_CYCLE_END, IMMEDIATE } from "respira";

import { layerChoices } from "./commands.js";
import { AffectPad } from "./pad.js";
import { PANEL_WIDTH } from "./layout.js";
import { CHOICES, CONDITIONS, PRESET_SETS } from "./presets.js";
import { KINDS, type Kind, type Settings } from "./settings.js";
import type { Performance } from "./staging.js";

/** What the panel's controls do (the values are in the settings by then). */
export interface PanelActions {
  /** The preset set, the state or the condition changed, or "restart": stage the stimulus again at t = 0. */
  restage(): void;
  replayEvent(): void;
  idle(on: boolean): void;
  rate(value: number): void;
  /** Low or high changed. */
  depth(): void;
  balance(value: number): void;
  /** The cycle kind, I:E ratio or irregularity changed, or "apply as the pattern". */
  applyPattern(): void;
  push(): void;
  pop(): void;
  /** The plot was switched on or off. */
  plot(): void;
  timing(on: boolean): void;
  openModel(): void;
  defaultAvatar(): void;
  /** The valence–arousal pad was pressed or dragged (pad.ts): blend the breathing there. */
  blend?(valence: number, arousal: number): void;
}

export class Panel {
  readonly gui: GUI;
  private readonly eventButton: Controller;

  constructor(
    private readonly settings: Settings,
    actions: PanelActions,
  ) {
    const gui = new GUI({ title: "Respira", width: PANEL_WIDTH });
    this.gui = gui;
    gui.domElement.id = "panel";
    const buttons = {
      restart: () => actions.restage(),
      event: () => actions.replayEvent(),
      apply: () => actions.applyPattern(),
      push: () => actions.push(),
      pop: () => actions.pop(),
      open: () => actions.openModel(),
      avatar: () => actions.defaultAvatar(),
    };

    const fStim = gui.addFolder("Stimulus (the study)");
    fStim
      .add(settings, "presets", [...PRESET_SETS])
      .name("preset set")
      .onChange(() => actions.restage());
    fStim
      .add(settings, "state", [...CHOICES])
      .name("state")
      .onChange(() => actions.restage());
    fStim
      .add(settings, "condition", [...CONDITIONS])
      .name("condition")
      .onChange(() => actions.restage());
    fStim.add(buttons, "restart").name("restart the stimulus (t = 0)");
    this.eventButton = fStim.add(buttons, "event").name("replay the event");
    fStim
      .add(settings, "idle")
      .name("idle motion")
      .onChange((v: boolean) => actions.idle(v));

    const fBreath = gui.addFolder("Breathing (commands to the breather)");
    fBreath.add(settings, "transition", [AT_CYCLE_END, IMMEDIATE]).name("transition");
    fBreath
      .add(settings, "rate", 1, 120, 1)
      .name("rate (breaths/min)")
      .onFinishChange((v: number) => actions.rate(v));
    fBreath
      .add(settings, "low", 0, 1, 0.01)
      .name("depth: low (volume)")
      .onFinishChange(() => actions.depth());
    fBreath
      .add(settings, "high", 0, 1, 0.01)
      .name("depth: high (volume)")
      .onFinishChange(() => actions.depth());
    fBreath
      .add(settings, "balance", 0, 1, 0.01)
      .name("balance (1 chest, 0 belly)")
      .onFinishChange((v: number) => actions.balance(v));
    fBreath
      .add(settings, "kind", [...KINDS])
      .name("cycle kind")
      .onChange(() => actions.applyPattern());
    fBreath
      .add(settings, "ie", 0.1, 10, 0.05)
      .name("I:E ratio")
      .onFinishChange(() => actions.applyPattern());
    fBreath
      .add(settings, "irregularity", 0, 0.5, 0.01)
      .name("irregularity")
      .onFinishChange(() => actions.applyPattern());
    fBreath.add(buttons, "apply").name("apply as the pattern");

    if (actions.blend) {
      const blend = actions.blend.bind(actions);
      gui.addFolder("Affect (valence–arousal pad)").$children.appendChild(new AffectPad(blend).element);
    }

    const fLayers = gui.addFolder("Layers (push and pop)");
    fLayers.add(settings, "layer", layerChoices()).name("layer");
    const repeat: Controller = fLayers.add(settings, "repeat", 1, 20, 1).name("repetitions");
    fLayers
      .add(settings, "forever")
      .name("repeat forever")
      .onChange((v: boolean) => repeat.enable(!v));
    fLayers.add(buttons, "push").name("push (uses the transition above)");
    fLayers.add(buttons, "pop").name("pop the top layer");

    const fView = gui.addFolder("View");
    fView
      .add(settings, "plot")
      .name("live plot")
      .onChange(() => actions.plot());
    fView
      .add(settings, "timing")
      .name("frame timing")
      .onChange((v: boolean) => actions.timing(v));
    fView.add(buttons, "open").name("open a model… (or drop one)");
    fView.add(buttons, "avatar").name("back to the default avatar");
  }

  /** The panel is folded (its title clicked). */
  get closed(): boolean {
    return this.gui._closed;
  }

  onOpenClose(f: () => void): void {
    this.gui.onOpenClose(() => f());
  }

  /** Show the settings' values (after they were changed from outside the panel). */
  refresh(): void {
    this.gui.controllersRecursive().forEach((c) => c.updateDisplay());
  }

  /** The stimulus' eliciting event (its name), or null: the event button says it or is disabled. */
  event(name: string | null): void {
    this.eventButton.enable(name !== null);
    this.eventButton.name(name !== null ? `replay the event (${name})` : "replay the event (none)");
  }

  /**
   * The breathing controls show what `perf`'s top layer plays (rate, depth, balance, cycle kind,
   * and the I:E ratio and irregularity of the stimulus's layer).
   */
  follow(perf: Performance): void {
    const s = this.settings;
    const top = perf.breather.state().layers[0];
    const layer = (perf.condition === "expressive" ? perf.stimulus.pattern : null)?.layers.find(
      (l) => l.name === top?.name,
    );
    if (top && top.rate) s.rate = top.rate;
    if (top) {
      s.low = top.depth[0];
      s.high = top.depth[1];
    }
    s.balance = perf.breather.balance();
    if (layer && (KINDS as readonly string[]).includes(layer.cycle.kind)) s.kind = layer.cycle.kind as Kind;
    if (layer && (layer.cycle.kind === "linear" || layer.cycle.kind === "sine")) {
      // the peak sits at τ = r / (1 + r), r the I:E ratio (spec/MODEL.md §2)
      const peak = layer.cycle.taus[layer.cycle.peakIndex];
      if (peak !== undefined && peak > 0 && peak < 1) s.ie = Math.round((peak / (1 - peak)) * 1e6) / 1e6;
    }
    if (layer) s.irregularity = layer.irregularity;
    this.refresh();
  }
}
