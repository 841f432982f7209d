// Copies the presets both runtimes load (spec/affects.json, spec/study.json, spec/presets/) into dist/spec/, so
// the published package is self-contained (see README.md, "Where the presets come from").
import { copyFileSync, mkdirSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const spec = join(here, "..", "..", "spec");
const out = join(here, "..", "dist", "spec");
mkdirSync(out, { recursive: true });
mkdirSync(join(out, "presets"), { recursive: true });
const names = ["affects.json", "study.json", "presets/respira2026.json"];
for (const name of names) {
  copyFileSync(join(spec, name), join(out, name));
}
console.log(`copied ${names.join(", ")} from ${spec} to ${out}`);
