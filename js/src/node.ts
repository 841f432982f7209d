/**
 * The Node entry: everything of `respira`, with the presets read from disk on first use.
 *
 * `import … from "respira"` resolves here under Node (the `node` export condition), so
 * `affect("panic")` works with no setup. The files are looked for, like Python's `spec_dir()`,
 * first in the package (`dist/spec/`, copied there by `npm run build`), then in the
 * repository's `spec/` beside `js/`.
 *
 * @module
 */

import { existsSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { fileURLToPath } from "node:url";

import { PatternError, show } from "./errors.js";
import {
  DEFAULT_PRESETS,
  PRESET_SETS,
  checkPresets,
  loadLibrary,
  providePresets,
  useLibrary,
  type Library,
} from "./library.js";

export * from "./index.js";

/**
 * The folder holding `affects.json` and `study.json`: bundled in the package (`dist/spec/`), or,
 * inside the repository only (this file is `js/src/node.ts` or `js/dist/node.js`), its `spec/`.
 */
export function specDir(): string {
  const inRepository = existsSync(new URL("../../js/src/node.ts", import.meta.url));
  for (const candidate of inRepository ? ["./spec/", "../../spec/"] : ["./spec/"]) {
    const url = new URL(candidate, import.meta.url);
    if (existsSync(new URL("affects.json", url)) && existsSync(new URL("study.json", url))) {
      return fileURLToPath(url);
    }
  }
  throw new Error("respira: spec/affects.json not found beside the package");
}

/**
 * Read and validate a preset set (default paper2010) from a spec folder (default
 * {@link specDir}): `affects.json`, `study.json` and, for another set, `presets/<name>.json`.
 */
export function readLibrary(dir: string = specDir(), presets: string = DEFAULT_PRESETS): Library {
  checkPresets(presets);
  const read = (name: string): unknown => JSON.parse(readFileSync(join(dir, name), "utf8"));
  const overlay = presets === DEFAULT_PRESETS ? undefined : read(join("presets", `${presets}.json`));
  if (overlay !== undefined) {
    if (typeof overlay !== "object" || overlay === null || Array.isArray(overlay)) {
      throw new PatternError([`presets: expected an object, got ${show(overlay)}`]);
    }
    const name = (overlay as { name?: unknown }).name ?? null;
    if (name !== presets) {
      throw new PatternError([`presets.name: ${show(name)} is not ${presets}, the file's name`]);
    }
  }
  return loadLibrary(read("affects.json"), read("study.json"), overlay);
}

useLibrary(() => readLibrary());
for (const presets of PRESET_SETS) providePresets(presets, () => readLibrary(specDir(), presets));
