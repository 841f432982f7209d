/**
 * Respira: real-time expression of affect through respiration in virtual humans.
 *
 * ```ts
 * import { Breather, affect } from "respira";
 * const breather = new Breather(affect("panic"));
 * breather.update(1 / 60);
 * breather.weights(); // {breathChest: …, breathBelly: …}
 * ```
 *
 * In a browser, install the presets once first (Node does it by itself):
 *
 * ```ts
 * import affects from "respira/spec/affects.json";
 * import study from "respira/spec/study.json";
 * useLibrary(loadLibrary(affects, study));
 * ```
 *
 * @module
 */

export {
  AT_CYCLE_END,
  BALANCE,
  BALANCE_RAMP,
  BLEND_RANGE,
  Breather,
  DEPTH_RAMP,
  IMMEDIATE,
  MAX_DT,
  MAX_EVENTS,
  MAX_QUEUED,
  MAX_STACK,
  RAMP_RANGE,
  SNAP,
  SUSPEND_RANGE,
  TARGETS,
  TRANSITIONS,
  type BreatherOptions,
  type BreatherState,
  type Transition,
  type Weights,
} from "./breather.js";
export {
  BreatherBatch,
  KINDS as BATCH_KINDS,
  type BatchKind,
  type BatchOptions,
  type BatchSpeakOptions,
  type DepthsArgument,
  type Floats,
  type PerBreather,
  type Where,
  type WhereOption,
} from "./batch.js";
export {
  AFFECT_RANGE,
  PLACEMENTS,
  RATE_KNOTS,
  affectAt,
  depthAt,
  rateAt,
  type Placement,
} from "./circumplex.js";
export { Cycle, DOMAINS, KINDS, QUIET_DEPTH, REST_VOLUME, type Domain, type Kind } from "./cycle.js";
export { CommandError, PatternError, RespiraError, UnknownNameError, jsNumber, show } from "./errors.js";
export { Event, TYPES as EVENT_TYPES, type EventType } from "./events.js";
export {
  Group,
  MAX_GROUP,
  PAUSE,
  Speech,
  Style,
  Utterance,
  Word,
  breathGroups,
  loadUtterance,
  syllables,
  utteranceFromText,
  type Plan,
  type SpeakOptions,
} from "./speech.js";
export {
  Affect,
  CONDITIONS,
  DEFAULT_PRESETS,
  Library,
  PRESET_SETS,
  STATES,
  affect,
  affects,
  applyPresets,
  checkPresets,
  gestures,
  library,
  loadLibrary,
  neutral,
  providePresets,
  state,
  useLibrary,
  type Condition,
  type Face,
  type PresetSet,
} from "./library.js";
export { noise } from "./noise.js";
export {
  DEFAULT_RATE,
  INFINITE,
  Layer,
  Pattern,
  loadLayer,
  loadPattern,
  type Gestures,
  type LayerOptions,
  type PatternOptions,
} from "./pattern.js";
export {
  COMMANDS,
  Player,
  perform,
  play,
  type CommandName,
  type EventRecord,
  type Input,
  type Played,
  type PlayerOptions,
  type Sample,
  type Script,
  type Step,
} from "./script.js";
export { checkLayer, checkPattern } from "./validate.js";

/** The package version (the Python package's too). */
export const VERSION = "0.1.0";
