/**
 * The live viewer (`/`): the default virtual human (or a model dropped on the page, chosen with
 * "open model…", or named with `?model=URL`) breathing one of the 15 patterns in real time, with
 * the study's staging, a control panel (lil-gui), and the live plot of the volume.
 *
 * This module wires the parts together and runs the frame loop: the URL parameters (options.ts),
 * the settings (settings.ts) and the panel (panel.ts) with its commands (commands.ts), the
 * information box (info.ts), the messages (messages.ts), drag and drop (drop.ts), the layout
 * (layout.ts), the frame timings (stats.ts) and `window.respiraViewer` (viewer-api.ts).
 */

import { IMMEDIATE, RespiraError, affectAt } from "respira";

import { AVATAR_URL, FaceDriver, loadFiles, loadUrl, type Character } from "./character.js";
import { customPattern, layersToPush } from "./commands.js";
import { ServerLink, serverCommand, type PanelCommand } from "./connect.js";
import { ModelDrop } from "./drop.js";
import { InfoBox } from "./info.js";
import { layout as viewLayout } from "./layout.js";
import { Messages } from "./messages.js";
import { checkPresets, readLiveUrl, type Checked } from "./options.js";
import { BLEND_SECONDS } from "./pad.js";
import { Panel } from "./panel.js";
import { Plot } from "./plot.js";
import { Stage3D } from "./scene.js";
import { defaultSettings, type Settings } from "./settings.js";
import { DEFAULT_PRESETS, usePresets } from "./presets.js";
import { Performance } from "./staging.js";
import { FrameStats, bench, timingText } from "./stats.js";
import { installViewerApi, type RespiraViewer } from "./viewer-api.js";
import { installSpeech } from "./speech-panel.js";

export type { RespiraViewer } from "./viewer-api.js";
export type { Stats } from "./stats.js";

export function startLive(canvas: HTMLCanvasElement): RespiraViewer {
  const app = document.getElementById("app") as HTMLElement;
  const left = document.createElement("div");
  left.id = "left";
  app.appendChild(left);
  const stage3d = new Stage3D(canvas, false);
  const plot = new Plot(app);
  const params = new URLSearchParams(location.search);
  const info = new InfoBox(left);
  const messages = new Messages(left);
  const drop = new ModelDrop(app, (files) => void loadModel(files), messages);

  const settings: Settings = defaultSettings();
  let character: Character | null = null;
  let driver: FaceDriver | null = null;
  let perf = new Performance("neutral", "expressive", { seed: 0, idle: true });

  /** Run a command; its refusal is said on the page (titled `what`). */
  function guard(what: string, f: () => void): boolean {
    try {
      f();
      return true;
    } catch (error) {
      const text = error instanceof Error ? error.message : String(error);
      messages.show("error", text, { title: what, seconds: 12 });
      return false;
    }
  }

  /** `?connect=`: the panel's breathing commands go to `respira serve` (connect.ts). */
  let link: ServerLink | null = null;
  const remote = (what: PanelCommand): boolean =>
    guard(`${what} (sent to the server)`, () => link?.send(serverCommand(what, settings)));

  const panel = new Panel(settings, {
    restage: () => restage(),
    replayEvent: () => guard("replay the event", () => perf.triggerEvent()),
    idle: (on) => {
      perf.idle = on;
    },
    rate: (v) =>
      link ? remote("rate") : guard("rate", () => perf.command((b) => b.setRate(v, settings.transition))),
    depth: () =>
      link
        ? remote("depth")
        : guard("depth", () =>
            perf.command((b) => b.setDepth(settings.low, settings.high, settings.transition)),
          ),
    balance: (v) => (link ? remote("balance") : guard("balance", () => perf.command((b) => b.setBalance(v)))),
    applyPattern: () =>
      link
        ? remote("pattern")
        : guard("pattern", () => {
            const pattern = customPattern(settings);
            perf.command((b) => b.setPattern(pattern, settings.transition));
          }),
    push: () =>
      link
        ? remote("push")
        : guard("push", () => {
            const layers = layersToPush(settings);
            perf.command((b) => b.push(layers, settings.transition));
          }),
    pop: () => (link ? remote("pop") : guard("pop", () => perf.command((b) => b.pop(settings.transition)))),
    plot: () => layout(),
    timing: (on) => info.showTiming(on),
    openModel: () => drop.choose(),
    defaultAvatar: () => void loadModel(AVATAR_URL),
    blend: (v, a) => guard("blend", () => perf.command((b) => b.blendTo(affectAt(v, a), BLEND_SECONDS))),
  });

  /** Stage the chosen stimulus from t = 0 in the chosen preset set (and name it in the URL once one was chosen). */
  function restage(): void {
    usePresets(settings.presets); // the runtime's library too: the panel's gestures and states
    perf = new Performance(settings.state, settings.condition, {
      seed: settings.seed,
      idle: settings.idle,
      presets: settings.presets,
    });
    plot.reset();
    panel.event(perf.stimulus.eventTime !== null ? perf.stimulus.name : null);
    info.stimulus(perf);
    panel.follow(perf);
    if (params.has("state") || settings.state !== "neutral") {
      const url = new URL(location.href);
      url.searchParams.set("state", settings.state);
      url.searchParams.set("condition", settings.condition);
      history.replaceState(null, "", url);
    }
    if (params.has("presets") || settings.presets !== DEFAULT_PRESETS) {
      const url = new URL(location.href);
      url.searchParams.set("presets", settings.presets);
      history.replaceState(null, "", url);
    }
  }

  function showCharacter(c: Character): void {
    character = c;
    driver = new FaceDriver(c);
    stage3d.setCharacter(c);
    layout();
    info.model(c.label);
    messages.clear("model");
    if (c.noTargets) {
      messages.show("warning", c.noTargets, {
        key: "model",
        title: "This model cannot breathe",
        details: c.morphTargets,
      });
    }
  }

  async function loadModel(source: string | readonly File[]): Promise<void> {
    const what = typeof source === "string" ? source : source.map((f) => f.name).join(", ");
    messages.show("info", `loading ${what} …`, { key: "loading" });
    try {
      const c = typeof source === "string" ? await loadUrl(source) : await loadFiles(source);
      showCharacter(c);
    } catch (error) {
      messages.show(
        "error",
        (error as Error).message + (character ? ` — still showing ${character.label}.` : ""),
        { key: "model", title: "The model could not be loaded" },
      );
    } finally {
      messages.clear("loading");
    }
  }

  // ----- the URL parameters -------------------------------------------------------------------
  const url = readLiveUrl(params);
  /** A URL parameter's value, or null when absent or bad (then said on the page). */
  function accept<T>(checked: Checked<T> | null): T | null {
    if (checked === null) return null;
    if (checked.ok) return checked.value;
    messages.show("error", `${checked.message}; ignored`, { title: "URL parameter", seconds: 20 });
    return null;
  }

  /** The stimulus' parameters: read before it is staged. */
  function settingsFromUrl(): void {
    accept(url.mode);
    settings.presets = accept(url.presets) ?? settings.presets;
    settings.state = accept(url.state) ?? settings.state;
    settings.condition = accept(url.condition) ?? settings.condition;
    settings.idle = accept(url.idle) ?? settings.idle;
    settings.plot = accept(url.plot) ?? settings.plot;
    settings.timing = accept(url.stats) ?? settings.timing;
    settings.seed = accept(url.seed) ?? settings.seed;
  }

  /** The breathing's parameters: commands to the staged stimulus, refused by the runtime if out of range. */
  function commandsFromUrl(): void {
    const rate = accept(url.rate);
    if (rate !== null) guard("URL parameter rate", () => perf.command((b) => b.setRate(rate, IMMEDIATE)));
    const depth = url.depth;
    if (depth !== null) {
      guard("URL parameter depth", () => {
        if (!depth.ok) throw new RespiraError(depth.message);
        perf.command((b) => b.setDepth(depth.value[0], depth.value[1], IMMEDIATE));
      });
    }
    const balance = accept(url.balance);
    if (balance !== null) guard("URL parameter balance", () => perf.command((b) => b.setBalance(balance)));
    panel.follow(perf);
  }

  /** `?connect=ws://…&id=NAME`: the breathing comes from `respira serve` (connect.ts). */
  const target = accept(url.connect);
  link =
    target &&
    new ServerLink(target, {
      status: (text, kind) => messages.show(kind, text, { key: "connect", title: "respira serve" }),
    });

  // ----- layout and the loop ------------------------------------------------------------------
  function layout(): void {
    const W = window.innerWidth,
      H = window.innerHeight;
    const l = viewLayout({
      width: W,
      height: H,
      panelClosed: panel.closed,
      plot: settings.plot,
      column: left.getBoundingClientRect().right,
    });
    plot.canvas.hidden = l.plot === null;
    if (l.plot) plot.resize(l.plot.width, l.plot.height);
    stage3d.setSize(W, H, Math.min(2, window.devicePixelRatio || 1), {
      left: l.left,
      right: l.right,
      bottom: l.bottom,
    });
  }
  window.addEventListener("resize", layout);
  panel.onOpenClose(() => layout());
  const speech = installSpeech(
    panel.gui,
    () => perf,
    (error) =>
      guard("speak", () => {
        throw error;
      }),
  ); // issue 14: the speech panel and the breath sounds

  const stats = new FrameStats(() =>
    bench(
      new Performance(settings.state, settings.condition, { seed: settings.seed, idle: true }),
      perf,
      character,
      driver,
    ),
  );
  let last = -1;

  function tick(now: number): void {
    const dt = last < 0 ? 0 : Math.min(0.1, Math.max(0, (now - last) / 1000));
    const since = last < 0 ? null : now - last;
    last = now;
    const a = performance.now();
    perf.advanceTo(perf.time + dt);
    speech.frame(perf);
    if (character) {
      if (link) link.apply(character);
      else perf.applyBreathing(character);
    }
    const b = performance.now();
    if (character && driver) perf.applyDisplay(character, driver);
    const c = performance.now();
    stage3d.render();
    const d = performance.now();
    const marks = perf.takeMarks();
    plot.push(perf.time, link?.volume ?? perf.volume(), marks);
    if (settings.plot) plot.draw(perf.time);
    info.readout(perf);
    const e = performance.now();
    stats.frame({ breathing: b - a, display: c - b, render: d - c, overlay: e - d }, since, dt * 1000);
    if (settings.timing && stats.frames % 15 === 0) info.timing(timingText(stats.snapshot()));
  }

  // ----- start ----------------------------------------------------------------------------------
  settingsFromUrl();
  info.showTiming(settings.timing);
  restage();
  commandsFromUrl();
  layout();
  stage3d.renderer.setAnimationLoop(tick);

  const ready = (async () => {
    await loadModel(AVATAR_URL);
    if (!character) {
      messages.show(
        "error",
        "The default avatar could not be loaded: build it with `respira avatar build` " +
          "(or `make demo`) and serve the page with `respira view`.",
        { key: "avatar", title: "No avatar" },
      );
    }
    if (url.model) await loadModel(url.model);
  })();

  return installViewerApi({
    ready,
    stats,
    messages,
    stage: stage3d,
    character: () => character,
    performance: () => perf,
    setState: (state, condition, presets) => {
      const checked = presets === undefined ? null : checkPresets(presets);
      if (checked && !checked.ok) throw new Error(`setState: ${checked.message}`);
      settings.state = state;
      if (condition) settings.condition = condition;
      if (checked) settings.presets = checked.value;
      panel.refresh();
      restage();
    },
    loadModel: (u) => loadModel(u),
  });
}
