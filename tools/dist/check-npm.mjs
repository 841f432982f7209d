#!/usr/bin/env node
// Proves the npm tarball of `respira` (js/) works for a user outside the repository.
//
//   node tools/dist/check-npm.mjs [--tarball PATH] [--build] [--keep] [--no-browser]
//
// 1. pack: `npm pack` js/ into a temp folder outside the repository (or take --tarball PATH).
//    By default with --ignore-scripts, i.e. the dist/ that `npm run build -w js` made; --build
//    lets the package's prepack script rebuild it first (what `npm publish` does).
// 2. contents: the tarball's file list (required files, no tests/node_modules/tsbuildinfo, every
//    export target present, relative imports and source-map sources resolve inside the package).
// 3. install: a fresh project in os.tmpdir() (`"type": "module"`) installs the tarball with three,
//    vite and typescript at the versions of the repository's package-lock.json, and playwright-core.
// 4. node: `import … from "respira"` / "respira/three" under Node: a panic breather (weights in
//    [0, 1], volume moves, ≈ 60 breaths/min from inspiration_onset events), a real THREE.Mesh bound.
// 5. types: tsc --noEmit over a consumer file (NodeNext and bundler resolution).
// 6. browser: a Vite build of a page that installs the presets the browser way, served on
//    127.0.0.1 and run in Debian's Chromium through playwright-core: no page errors, the morph
//    influences change over a second, a WebGL frame is drawn; a screenshot is taken.
// Exit 0 when everything passes; 1 with the failures listed; 2 for a bad command line.
// See tools/dist/README.md.

import { spawn } from "node:child_process";
import {
  copyFileSync, existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, realpathSync, rmSync,
  statSync, writeFileSync,
} from "node:fs";
import { tmpdir } from "node:os";
import { basename, dirname, join, posix, relative, resolve, sep } from "node:path";
import { fileURLToPath } from "node:url";
import { gunzipSync } from "node:zlib";

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");
const JS = join(REPO, "js");
const CHROMIUM = process.env.RESPIRA_CHROMIUM || "/usr/bin/chromium";
// Not in the root lock: the version of the Python side's Playwright (python/requirements.lock),
// whose driver is known to drive Debian's Chromium here.
const PLAYWRIGHT_FALLBACK = "1.65.2";
// The project's Chromium flags (python/tests/viewer/conftest.py): software WebGL (SwiftShader),
// nothing that calls out to the closed network.
const CHROMIUM_ARGS = [
  "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-quic",
  "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
];
const REQUIRED = [
  "package.json", "README.md",
  "dist/index.js", "dist/node.js", "dist/three.js",
  "dist/index.d.ts", "dist/node.d.ts", "dist/three.d.ts",
  "dist/spec/affects.json", "dist/spec/study.json", "dist/spec/presets/respira2026.json",
];
const FORBIDDEN = [
  [/(^|\/)node_modules\//, "node_modules"],
  [/(^|\/)(test|tests|__tests__)\//, "a test folder"],
  [/\.(test|spec)\.[cm]?[jt]sx?$/, "a test file"],
  [/\.tsbuildinfo$/, "a tsbuildinfo"],
  [/(^|\/)vitest\.config\./, "the vitest config"],
  [/(^|\/)\.(env|npmrc)$/, "a local config file"],
];

// ---------------------------------------------------------------- command line

function usage(message) {
  if (message) console.error(`check-npm: ${message}`);
  console.error("usage: node tools/dist/check-npm.mjs [--tarball PATH] [--build] [--keep] [--no-browser]");
  process.exit(2);
}

const opts = { tarball: null, build: false, keep: false, browser: true };
{
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--tarball") {
      if (!argv[i + 1]) usage("--tarball needs a path");
      opts.tarball = resolve(argv[++i]);
    } else if (a.startsWith("--tarball=")) opts.tarball = resolve(a.slice("--tarball=".length));
    else if (a === "--build") opts.build = true;
    else if (a === "--keep") opts.keep = true;
    else if (a === "--no-browser") opts.browser = false;
    else if (a === "-h" || a === "--help") usage();
    else usage(`unknown argument ${JSON.stringify(a)}`);
  }
  if (opts.tarball && opts.build) usage("--build packs js/ itself; it cannot go with --tarball");
}

// ---------------------------------------------------------------- helpers

const failures = []; // [step, message]
const timings = []; // [step, seconds]
const notes = [];
const fail = (step, message) => failures.push([step, message]);

class Fatal extends Error {}

async function step(name, fn) {
  const t0 = performance.now();
  process.stdout.write(`check-npm: ${name} …\n`);
  const before = failures.length;
  try {
    return await fn();
  } catch (e) {
    fail(name, e instanceof Fatal ? e.message : (e?.stack ?? String(e)));
    if (e instanceof Fatal) throw e;
    return undefined;
  } finally {
    const s = (performance.now() - t0) / 1000;
    timings.push([name, s]);
    const bad = failures.slice(before).filter(([n]) => n === name).length;
    process.stdout.write(`check-npm: ${name}: ${bad ? `FAILED (${bad})` : "ok"} in ${s.toFixed(1)} s\n`);
  }
}

/** The environment for child processes, without what an enclosing `npm run` would leak into them. */
function childEnv(extra = {}) {
  const env = { ...process.env, ...extra };
  for (const k of Object.keys(env)) {
    if (/^npm_(package_|lifecycle_|command$|execpath$)/i.test(k) ||
        /^npm_config_(local_prefix|prefix|global|workspaces?|include_workspace_root|dry_run|json)$/i.test(k)) {
      delete env[k];
    }
  }
  env.npm_config_update_notifier = "false";
  return env;
}

/** Run a command; resolves {code, stdout, stderr}; never rejects except for a spawn error. */
function run(cmd, args, { cwd, timeout = 120_000, env } = {}) {
  return new Promise((resolvePromise, reject) => {
    const child = spawn(cmd, args, { cwd, env: env ?? childEnv(), stdio: ["ignore", "pipe", "pipe"] });
    let stdout = "";
    let stderr = "";
    child.stdout.on("data", (d) => (stdout += d));
    child.stderr.on("data", (d) => (stderr += d));
    let timedOut = false;
    const timer = setTimeout(() => {
      timedOut = true;
      child.kill("SIGKILL");
    }, timeout);
    child.on("error", reject);
    child.on("close", (code, signal) => {
      clearTimeout(timer);
      if (timedOut) stderr += `\n(killed after ${timeout / 1000} s)`;
      resolvePromise({ code: code ?? (signal ? 128 : 1), stdout, stderr });
    });
  });
}

const tail = (text, lines = 25) => text.trim().split("\n").slice(-lines).join("\n");
const show = (r, lines = 25) => tail(`${r.stdout}\n${r.stderr}`, lines);

/** The last line of a child's stdout that parses as JSON (the consumer scripts print one). */
function lastJson(stdout) {
  const lines = stdout.trim().split("\n").reverse();
  for (const line of lines) {
    if (line.startsWith("{")) {
      try {
        return JSON.parse(line);
      } catch { /* not this line */ }
    }
  }
  return null;
}

/** The entries of a .tgz: [{path, type, size, data}] with the leading `package/` removed. */
function readTarball(file) {
  const buf = gunzipSync(readFileSync(file));
  const entries = [];
  let offset = 0;
  let paxPath = null;
  let longName = null;
  const str = (b, s, n) => {
    const raw = b.subarray(s, s + n);
    const z = raw.indexOf(0);
    return raw.subarray(0, z < 0 ? n : z).toString("utf8");
  };
  while (offset + 512 <= buf.length) {
    const h = buf.subarray(offset, offset + 512);
    if (h.every((x) => x === 0)) break;
    const size = parseInt(str(h, 124, 12).trim() || "0", 8);
    const type = str(h, 156, 1) || "0";
    const prefix = str(h, 345, 155);
    let name = str(h, 0, 100);
    if (prefix) name = `${prefix}/${name}`;
    const data = buf.subarray(offset + 512, offset + 512 + size);
    offset += 512 + Math.ceil(size / 512) * 512;
    if (type === "x") { // pax header: path=…
      for (const rec of data.toString("utf8").split("\n")) {
        const m = /^\d+ path=(.*)$/.exec(rec);
        if (m) paxPath = m[1];
      }
      continue;
    }
    if (type === "L") { // GNU long name
      longName = data.toString("utf8").replace(/\0.*$/s, "");
      continue;
    }
    if (type === "g") continue;
    const path = (paxPath ?? longName ?? name).replace(/^package\//, "");
    paxPath = null;
    longName = null;
    entries.push({ path, type, size, data });
  }
  return entries;
}

/** Every string target under an `exports` value, with the key path that leads to it. */
function exportTargets(value, where = "exports") {
  if (typeof value === "string") return [[where, value]];
  if (Array.isArray(value)) return value.flatMap((v, i) => exportTargets(v, `${where}[${i}]`));
  if (value && typeof value === "object") {
    return Object.entries(value).flatMap(([k, v]) => exportTargets(v, `${where}[${JSON.stringify(k)}]`));
  }
  return [];
}

const kib = (n) => `${(n / 1024).toFixed(1)} KiB`;

// ---------------------------------------------------------------- steps

async function pack(work) {
  const dest = join(work, "pack");
  mkdirSync(dest);
  if (opts.tarball) {
    if (!existsSync(opts.tarball)) throw new Fatal(`--tarball ${opts.tarball} does not exist`);
    const copy = join(dest, basename(opts.tarball));
    copyFileSync(opts.tarball, copy);
    return copy;
  }
  if (!opts.build) {
    const dist = join(JS, "dist");
    if (!existsSync(join(dist, "index.js"))) {
      throw new Fatal(`${relative(REPO, dist)}/index.js is missing: run \`npm run build -w js\` first (or pass --build)`);
    }
    // A dist older than its sources still packs: say so (the contents step catches missing files).
    const newest = (dir, ext) => Math.max(0, ...readdirSync(dir).filter((f) => f.endsWith(ext))
      .map((f) => statSync(join(dir, f)).mtimeMs));
    const src = newest(join(JS, "src"), ".ts");
    const built = statSync(join(dist, "index.js")).mtimeMs;
    if (src > built) notes.push("js/src has files newer than js/dist: the tarball holds the last build (`npm run build -w js` or --build to refresh)");
  }
  const args = ["pack", "--pack-destination", dest, "--no-update-notifier"];
  if (!opts.build) args.push("--ignore-scripts");
  const r = await run("npm", args, { cwd: JS, timeout: 300_000 });
  if (r.code !== 0) throw new Fatal(`npm pack failed (exit ${r.code}):\n${show(r)}`);
  const made = readdirSync(dest).filter((f) => f.endsWith(".tgz"));
  if (made.length !== 1) throw new Fatal(`npm pack made ${made.length} tarballs in ${dest}: ${made.join(", ")}`);
  return join(dest, made[0]);
}

function inspect(tarball) {
  const S = "contents";
  const entries = readTarball(tarball);
  const files = entries.filter((e) => e.type === "0" || e.type === "\0").map((e) => e.path);
  const set = new Set(files);
  const byPath = new Map(entries.map((e) => [e.path, e]));
  const weird = entries.filter((e) => !["0", "\0", "5"].includes(e.type));
  for (const e of weird) fail(S, `${e.path}: a tar entry of type ${JSON.stringify(e.type)} (links do not belong in a package)`);

  for (const f of REQUIRED) if (!set.has(f)) fail(S, `missing ${f}`);
  for (const f of files) {
    for (const [re, what] of FORBIDDEN) if (re.test(f)) fail(S, `${f}: ${what} does not belong in the package`);
    if (f.startsWith("/") || f.split("/").includes("..")) fail(S, `${f}: a path outside the package`);
  }

  let pkg = null;
  try {
    pkg = JSON.parse(byPath.get("package.json").data.toString("utf8"));
  } catch (e) {
    fail(S, `package.json does not parse: ${e.message}`);
    return { files, pkg };
  }
  if (pkg.name !== "respira") fail(S, `package.json name is ${JSON.stringify(pkg.name)}, not "respira"`);
  if (pkg.private) fail(S, "package.json is private: npm publish refuses it");
  if (pkg.type !== "module") fail(S, `package.json type is ${JSON.stringify(pkg.type)}: dist/ is ESM, it must be "module"`);
  for (const field of ["dependencies", "peerDependencies", "optionalDependencies"]) {
    for (const [name, spec] of Object.entries(pkg[field] ?? {})) {
      if (/^(file|link|workspace|portal):|^\.{0,2}\//.test(String(spec))) {
        fail(S, `package.json ${field}.${name} is ${JSON.stringify(spec)}: it resolves only inside the repository`);
      }
    }
  }
  const targets = exportTargets(pkg.exports);
  if (!targets.length) fail(S, "package.json has no exports");
  for (const field of ["main", "types", "module", "browser"]) {
    if (typeof pkg[field] === "string") targets.push([field, pkg[field]]);
  }
  for (const [where, target] of targets) {
    const p = posix.normalize(target).replace(/^\.\//, "");
    if (!target.startsWith("./") && !["main", "types", "module", "browser"].includes(where)) {
      fail(S, `package.json ${where}: ${JSON.stringify(target)} must start with "./"`);
    } else if (p.includes("*")) {
      const re = new RegExp(`^${p.split("*").map((s) => s.replace(/[.+?^${}()|[\]\\]/g, "\\$&")).join(".+")}$`);
      if (!files.some((f) => re.test(f))) fail(S, `package.json ${where}: nothing matches ${target}`);
    } else if (!set.has(p)) {
      fail(S, `package.json ${where}: ${target} is not in the tarball`);
    }
  }
  for (const sub of [".", "./three", "./node", "./spec/affects.json", "./spec/study.json", "./spec/presets/respira2026.json"]) {
    if (!pkg.exports || !(sub in pkg.exports)) fail(S, `package.json exports has no ${JSON.stringify(sub)}`);
  }

  // Relative imports of the emitted code and declarations must resolve inside the package.
  const specifier = /(?:\bfrom\s*|\bimport\s*\(\s*|\bimport\s+|\bexport\s*\*\s*from\s*)["'](\.{1,2}\/[^"']+)["']/g;
  for (const f of files) {
    if (!/\.(m?js|d\.ts)$/.test(f)) continue;
    const text = byPath.get(f).data.toString("utf8");
    for (const m of text.matchAll(specifier)) {
      const target = posix.normalize(posix.join(posix.dirname(f), m[1]));
      const candidates = f.endsWith(".d.ts") ? [target.replace(/\.js$/, ".d.ts"), target] : [target];
      if (target.startsWith("..")) fail(S, `${f} imports ${m[1]}: outside the package`);
      else if (!candidates.some((c) => set.has(c))) fail(S, `${f} imports ${m[1]}, which is not in the tarball`);
    }
  }
  // Every emitted module has its declarations; every source map's sources are shipped.
  for (const f of files) {
    if (f.startsWith("dist/") && f.endsWith(".js") && !set.has(f.replace(/\.js$/, ".d.ts"))) {
      fail(S, `${f} has no ${f.replace(/\.js$/, ".d.ts")}`);
    }
    if (!f.endsWith(".map")) continue;
    let map;
    try {
      map = JSON.parse(byPath.get(f).data.toString("utf8"));
    } catch (e) {
      fail(S, `${f} does not parse: ${e.message}`);
      continue;
    }
    for (const source of map.sources ?? []) {
      const target = posix.normalize(posix.join(posix.dirname(f), map.sourceRoot ?? "", source));
      if (!set.has(target)) fail(S, `${f} points at ${source} (${target}), which is not in the tarball`);
    }
  }
  // A shipped src/ must match dist/ (a source without its module means a stale build).
  for (const f of files) {
    const m = /^src\/(.+)\.ts$/.exec(f);
    if (m && !f.endsWith(".d.ts") && !set.has(`dist/${m[1]}.js`)) {
      fail(S, `${f} has no dist/${m[1]}.js: the build is older than the sources (\`npm run build -w js\`)`);
    }
  }
  return { files, pkg };
}

function lockVersion(name, fallback = null) {
  const lock = JSON.parse(readFileSync(join(REPO, "package-lock.json"), "utf8"));
  const v = lock.packages?.[`node_modules/${name}`]?.version ?? fallback;
  if (!v) throw new Fatal(`package-lock.json has no node_modules/${name}: cannot pin its version`);
  return v;
}

async function install(project, tarball, pins) {
  writeFileSync(join(project, "package.json"), `${JSON.stringify({
    name: "respira-npm-check", version: "0.0.0", private: true, type: "module",
  }, null, 2)}\n`);
  const local = join(project, basename(tarball));
  copyFileSync(tarball, local);
  const specs = [`./${basename(tarball)}`, ...Object.entries(pins).map(([n, v]) => `${n}@${v}`)];
  const r = await run("npm", ["install", ...specs, "--no-audit", "--no-fund", "--save-exact", "--prefer-offline",
    "--no-update-notifier", "--loglevel=error"], { cwd: project, timeout: 600_000 });
  if (r.code !== 0) throw new Fatal(`npm install ${specs.join(" ")} failed (exit ${r.code}):\n${show(r)}`);
  const installed = join(project, "node_modules", "respira");
  if (!existsSync(join(installed, "package.json"))) throw new Fatal("npm install left no node_modules/respira");
  const real = realpathSync(installed);
  if (real !== installed) throw new Fatal(`node_modules/respira is a link to ${real}, not an installed copy`);
}

// ---------------------------------------------------------------- the consumer project's files

const NODE_CHECK = String.raw`// Under Node, as a user of the package: the node entry, respira/three with a real three.js mesh.
import { realpathSync } from "node:fs";
import { join } from "node:path";
import { fileURLToPath } from "node:url";
import { Breather, RespiraError, UnknownNameError, VERSION, affect, affects, state } from "respira";
import { MissingTargetsError, bindBreather } from "respira/three";
import { readLibrary, specDir } from "respira/node";
import affectsDoc from "respira/spec/affects.json" with { type: "json" };
import studyDoc from "respira/spec/study.json" with { type: "json" };
import pkg from "respira/package.json" with { type: "json" };
import * as THREE from "three";

const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };
const here = realpathSync(process.cwd());
const pkgDir = join(here, "node_modules", "respira");
const where = (s) => fileURLToPath(import.meta.resolve(s));
const info = {};

check(where("respira") === join(pkgDir, "dist", "node.js"), "respira resolves to " + where("respira") + ", not the package's dist/node.js");
check(where("respira/three") === join(pkgDir, "dist", "three.js"), "respira/three resolves to " + where("respira/three"));
check(where("respira/spec/affects.json") === join(pkgDir, "dist", "spec", "affects.json"), "respira/spec/affects.json resolves to " + where("respira/spec/affects.json"));
check(realpathSync(specDir()) === join(pkgDir, "dist", "spec"), "specDir() is " + specDir() + ", not the package's dist/spec");
check(VERSION === pkg.version, "VERSION " + VERSION + " but package.json says " + pkg.version);
check(affects().has("panic") && affectsDoc.states?.panic !== undefined, "no panic preset");
check(studyDoc && typeof studyDoc === "object", "study.json is not an object");
check(readLibrary().affect("panic") !== undefined, "readLibrary() has no panic");
check(state("focus", "respira2026").pattern.layers[0].rate === 20 && state("focus").pattern.layers[0].rate === 35, "the second preset set is not the package's");
check(readLibrary(specDir(), "respira2026").state("relaxation").duration === 30, "readLibrary(dir, 'respira2026') is not the second set");
try {
  affect("no-such-state");
  check(false, "affect('no-such-state') did not throw");
} catch (e) {
  check(e instanceof UnknownNameError && e instanceof RespiraError, "affect('no-such-state') threw " + e);
}

// A panic breather at 60 fps for 30 s.
const b = new Breather(affect("panic"));
const dt = 1 / 60;
let vmin = Infinity, vmax = -Infinity, bad = 0;
const onsets = [];
for (let i = 0; i < 60 * 30; i++) {
  b.update(dt);
  const w = b.weights();
  for (const k of ["breathChest", "breathBelly"]) {
    if (!(Number.isFinite(w[k]) && w[k] >= 0 && w[k] <= 1)) bad++;
  }
  const v = b.volume();
  vmin = Math.min(vmin, v);
  vmax = Math.max(vmax, v);
  for (const e of b.drainEvents()) if (e.type === "inspiration_onset") onsets.push(e.time);
}
check(bad === 0, bad + " weights outside [0, 1] or not finite");
check(vmax - vmin > 0.02, "the volume barely moves: " + vmin + " … " + vmax);
const rate = onsets.length > 1 ? (onsets.length - 1) * 60 / (onsets.at(-1) - onsets[0]) : NaN;
check(Math.abs(rate - 60) <= 3, "panic breathes at " + rate + " breaths/min from " + onsets.length + " inspiration_onset events, not ≈ 60");
Object.assign(info, { rate: +rate.toFixed(2), onsets: onsets.length, volume: [+vmin.toFixed(4), +vmax.toFixed(4)], time: b.time });

// respira/three on a real THREE.Mesh whose geometry has the two targets.
const geometry = new THREE.BoxGeometry(1, 1, 1, 2, 2, 2);
const n = geometry.attributes.position.count;
const target = (name) => {
  const a = new THREE.Float32BufferAttribute(new Float32Array(n * 3).fill(0.1), 3);
  a.name = name;
  return a;
};
geometry.morphAttributes.position = [target("breathChest"), target("breathBelly")];
const mesh = new THREE.Mesh(geometry, new THREE.MeshBasicMaterial());
mesh.name = "Body";
check(mesh.morphTargetDictionary?.breathChest === 0 && mesh.morphTargetDictionary?.breathBelly === 1,
  "three built the dictionary " + JSON.stringify(mesh.morphTargetDictionary));
const group = new THREE.Group();
group.add(mesh);
const driven = new Breather(affect("panic"));
const warnings = [];
const binding = bindBreather(driven, group, { warn: (m) => warnings.push(m) });
check(binding.ok === true, "binding.ok is " + binding.ok);
check(binding.missing.length === 0, "binding.missing: " + binding.missing);
check(warnings.length === 0, "warnings: " + warnings.join("; "));
let cmin = Infinity, cmax = -Infinity, mismatch = 0, outside = 0;
for (let i = 0; i < 120; i++) {
  binding.update(dt);
  const [chest, belly] = mesh.morphTargetInfluences;
  const w = driven.weights();
  if (Math.abs(chest - w.breathChest) > 1e-9 || Math.abs(belly - w.breathBelly) > 1e-9) mismatch++;
  for (const x of [chest, belly]) if (!(x >= 0 && x <= 1)) outside++;
  cmin = Math.min(cmin, chest + belly);
  cmax = Math.max(cmax, chest + belly);
}
check(cmax - cmin > 0.01, "morphTargetInfluences do not change: " + cmin + " … " + cmax);
check(mismatch === 0, mismatch + " frames where morphTargetInfluences differ from the breather's weights");
check(outside === 0, outside + " influences outside [0, 1]");
info.influences = [+cmin.toFixed(4), +cmax.toFixed(4)];
try {
  bindBreather(new Breather(affect("panic")), new THREE.Mesh(new THREE.BoxGeometry()));
  check(false, "binding a mesh without targets did not throw");
} catch (e) {
  check(e instanceof MissingTargetsError && e instanceof RespiraError, "binding a mesh without targets threw " + e);
}

console.log(JSON.stringify({ ok: failures.length === 0, failures, ...info }));
process.exitCode = failures.length ? 1 : 0;
`;

const TYPES_NODE = `// NodeNext resolution: the package's declarations, as a Node user's tsc sees them.
import { Breather, affect, loadLibrary, useLibrary, type Weights, type Event } from "respira";
import { bindBreather, findBreathingMeshes, type BreathBinding, MissingTargetsError } from "respira/three";
import { readLibrary, specDir } from "respira/node";
import * as THREE from "three";

const breather: Breather = new Breather(affect("panic"), { seed: 7 });
breather.update(1 / 60);
const w: Weights = breather.weights();
const sum: number = w.breathChest + w.breathBelly;
const events: Event[] = breather.drainEvents();
const binding: BreathBinding = bindBreather(breather, new THREE.Mesh(), { onMissing: "ignore" });
binding.update(1 / 60);
const found = findBreathingMeshes(new THREE.Group()).length;
const dir: string = specDir();
useLibrary(readLibrary(dir));
useLibrary(null);
const e: Error = new MissingTargetsError("x");
void [sum, events, found, e, loadLibrary];
`;

const TYPES_WEB = `// Bundler resolution (Vite and friends): the browser entry and the JSON exports.
import { Breather, affect, loadLibrary, useLibrary } from "respira";
import { bindBreather } from "respira/three";
import affects from "respira/spec/affects.json";
import study from "respira/spec/study.json";
import * as THREE from "three";

useLibrary(loadLibrary(affects, study));
const binding = bindBreather(new Breather(affect("relaxation")), new THREE.Object3D(), { onMissing: "warn" });
binding.update(1 / 60);
`;

const tsconfig = (module, files, extra = {}) => `${JSON.stringify({
  compilerOptions: {
    target: "ES2022", lib: ["ES2022", "DOM"], module, moduleResolution: module === "NodeNext" ? "NodeNext" : "Bundler",
    strict: true, noEmit: true, skipLibCheck: true, types: [], verbatimModuleSyntax: true, ...extra,
  },
  files,
}, null, 2)}\n`;

const INDEX_HTML = `<!doctype html>
<html lang="en">
  <head>
    <meta charset="utf-8" />
    <title>respira from npm</title>
    <link rel="icon" href="data:," />
    <style>
      html, body { margin: 0; background: #1d2228; }
      canvas { display: block; width: 640px; height: 480px; }
      #status { position: absolute; left: 12px; top: 8px; margin: 0; color: #d8dee6; font: 13px/1.4 monospace; }
    </style>
  </head>
  <body>
    <canvas width="640" height="480"></canvas>
    <pre id="status">loading…</pre>
    <script type="module" src="./main.js"></script>
  </body>
</html>
`;

const MAIN_JS = String.raw`// The browser way: the default export condition, the presets installed from the JSON exports.
import * as THREE from "three";
import { Breather, RespiraError, VERSION, affect, loadLibrary, useLibrary } from "respira";
import { bindBreather } from "respira/three";
import affects from "respira/spec/affects.json";
import study from "respira/spec/study.json";

const BACKGROUND = 0x1d2228;
const result = { done: false, ok: false, errors: [], samples: [], version: VERSION };
window.result = result;
const fail = (m) => result.errors.push(m);
window.addEventListener("error", (e) => fail("error: " + e.message));
window.addEventListener("unhandledrejection", (e) => fail("unhandled rejection: " + e.reason));

function torso() {
  // A capsule with two breathing targets: the chest widens its upper half, the belly pushes forward.
  const g = new THREE.CapsuleGeometry(0.55, 1.1, 12, 32);
  const p = g.attributes.position;
  const chest = new Float32Array(p.count * 3);
  const belly = new Float32Array(p.count * 3);
  for (let i = 0; i < p.count; i++) {
    const x = p.getX(i), y = p.getY(i), z = p.getZ(i);
    const up = Math.max(0, Math.min(1, (y + 0.1) / 0.9));
    chest[3 * i] = x * 0.35 * up;
    chest[3 * i + 1] = 0.08 * up;
    chest[3 * i + 2] = z * 0.35 * up;
    const low = Math.exp(-(((y + 0.35) / 0.35) ** 2)) * Math.max(0, z / 0.55);
    belly[3 * i + 2] = 0.45 * low;
  }
  const a = new THREE.Float32BufferAttribute(chest, 3); a.name = "breathChest";
  const b = new THREE.Float32BufferAttribute(belly, 3); b.name = "breathBelly";
  g.morphAttributes.position = [a, b];
  g.morphTargetsRelative = true;
  return g;
}

function finish(renderer, mesh, camera) {
  const s = result.samples;
  const sums = s.map((x) => x.chest + x.belly);
  result.range = Math.max(...sums) - Math.min(...sums);
  result.span = s.length ? s.at(-1).t - s[0].t : 0;
  if (s.some((x) => !(x.chest >= 0 && x.chest <= 1 && x.belly >= 0 && x.belly <= 1))) fail("an influence outside [0, 1]");
  if (result.span < 1000) fail("only " + result.span + " ms of frames");
  if (!(result.range > 0.01)) fail("the morph influences do not change: range " + result.range);
  // The frame was drawn: the pixel at the torso's centre is not the background.
  const gl = renderer.getContext();
  const px = new Uint8Array(4);
  const c = mesh.position.clone().project(camera);
  const x = Math.round((c.x + 1) / 2 * gl.drawingBufferWidth), y = Math.round((c.y + 1) / 2 * gl.drawingBufferHeight);
  gl.readPixels(x, y, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  result.pixel = Array.from(px);
  const bg = [(BACKGROUND >> 16) & 255, (BACKGROUND >> 8) & 255, BACKGROUND & 255];
  if (Math.abs(px[0] - bg[0]) + Math.abs(px[1] - bg[1]) + Math.abs(px[2] - bg[2]) < 30) fail("the torso's centre pixel is the background: nothing drawn");
  const debug = gl.getExtension("WEBGL_debug_renderer_info");
  result.renderer = debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  result.dictionary = mesh.morphTargetDictionary;
  result.ok = result.errors.length === 0;
  result.done = true;
  const last = s.at(-1) ?? {};
  document.querySelector("#status").textContent =
    "respira " + VERSION + " from npm · panic · " + (result.ok ? "ok" : "FAILED") + "\n" +
    s.length + " frames over " + result.span + " ms, chest+belly range " + result.range.toFixed(3) + "\n" +
    "last frame: chest " + (last.chest ?? NaN).toFixed(3) + ", belly " + (last.belly ?? NaN).toFixed(3) + "\n" +
    "left: the rest shape; right: driven by bindBreather" + (result.errors.length ? "\n" + result.errors.join("\n") : "");
}

try {
  try {
    affect("panic");
    fail("affect() worked before useLibrary: the bundle has the node entry, not the browser one");
  } catch (e) {
    if (e instanceof RespiraError) result.beforeLibrary = e.message;
    else fail("affect() before useLibrary threw " + e);
  }
  useLibrary(loadLibrary(affects, study));

  const canvas = document.querySelector("canvas");
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(640, 480, false);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(BACKGROUND);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 2.2);
  sun.position.set(2, 3, 4);
  scene.add(sun);
  const mesh = new THREE.Mesh(torso(), new THREE.MeshStandardMaterial({ color: 0xd9a07a, roughness: 0.6 }));
  mesh.name = "Torso";
  scene.add(mesh);
  mesh.position.x = 0.75;
  // The rest shape beside it, for the eye (no morph targets: the binding leaves it alone).
  const rest = new THREE.Mesh(new THREE.CapsuleGeometry(0.55, 1.1, 12, 32),
    new THREE.MeshBasicMaterial({ color: 0x7fb2ff, wireframe: true }));
  rest.name = "Rest";
  rest.position.x = -0.75;
  scene.add(rest);
  const camera = new THREE.PerspectiveCamera(35, 640 / 480, 0.1, 50);
  camera.position.set(2.4, 0.8, 5.2);
  camera.lookAt(0, 0, 0);

  const breather = new Breather(affect("panic"));
  const binding = bindBreather(breather, scene, { warn: (m) => fail("warn: " + m) });
  result.bound = binding.ok;
  if (!binding.ok) fail("bindBreather found no breathing mesh");
  // Real time: at least 1.2 s and 10 frames from the first frame (whose shaders take a while to
  // compile in software), at most 20 s.
  renderer.render(scene, camera);
  const clock = new THREE.Clock();
  let start = null;
  const frame = () => {
    try {
      binding.update(Math.min(clock.getDelta(), 0.1));
      renderer.render(scene, camera);
      const now = performance.now();
      start ??= now;
      const [chest, belly] = mesh.morphTargetInfluences;
      result.samples.push({ t: Math.round(now - start), chest, belly, volume: breather.volume() });
      const elapsed = now - start;
      if ((elapsed < 1200 || result.samples.length < 10) && elapsed < 20_000) requestAnimationFrame(frame);
      else finish(renderer, mesh, camera);
    } catch (e) {
      fail(String(e?.stack ?? e));
      result.done = true;
    }
  };
  requestAnimationFrame(frame);
} catch (e) {
  fail(String(e?.stack ?? e));
  result.done = true;
}
`;

const VITE_CONFIG = `export default { logLevel: "warn", build: { chunkSizeWarningLimit: 4096 } };\n`;

const BROWSER_CHECK = String.raw`// Serves dist/ on 127.0.0.1 (a random port) and loads it in Debian's Chromium through playwright-core.
import { createReadStream, existsSync, statSync } from "node:fs";
import http from "node:http";
import { extname, join, normalize, sep } from "node:path";
import { chromium } from "playwright-core";

const [executablePath, argsJson, shot] = process.argv.slice(2);
const root = join(process.cwd(), "dist");
const TYPES = { ".html": "text/html; charset=utf-8", ".js": "text/javascript", ".css": "text/css",
  ".json": "application/json", ".map": "application/json", ".svg": "image/svg+xml", ".png": "image/png" };
const served = [];
const out = { url: null, pageErrors: [], consoleErrors: [], badRequests: [], notFound: [], served };
const server = http.createServer((req, res) => {
  const path = decodeURIComponent(new URL(req.url, "http://x").pathname);
  const file = normalize(join(root, path.endsWith("/") ? path + "index.html" : path));
  if (!file.startsWith(root + sep) || !existsSync(file) || !statSync(file).isFile()) {
    out.notFound.push(path);
    res.writeHead(404).end("not found");
    return;
  }
  served.push(path);
  res.writeHead(200, { "content-type": TYPES[extname(file)] ?? "application/octet-stream", "cache-control": "no-store" });
  createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const url = "http://127.0.0.1:" + server.address().port + "/";
out.url = url;
let browser;
try {
  browser = await chromium.launch({ executablePath, headless: true, args: JSON.parse(argsJson), timeout: 60_000 });
  out.browser = browser.version();
  const page = await browser.newPage({ viewport: { width: 640, height: 480 } });
  page.on("pageerror", (e) => out.pageErrors.push(String(e?.stack ?? e)));
  page.on("console", (m) => { if (m.type() === "error") out.consoleErrors.push(m.text()); });
  page.on("requestfailed", (r) => out.badRequests.push(r.url() + " " + (r.failure()?.errorText ?? "")));
  page.on("response", (r) => { if (r.status() >= 400) out.badRequests.push(r.status() + " " + r.url()); });
  await page.goto(url, { waitUntil: "load", timeout: 30_000 });
  await page.waitForFunction(() => window.result?.done === true, null, { timeout: 30_000 })
    .catch(() => out.pageErrors.push("window.result.done never became true within 30 s"));
  out.result = await page.evaluate(() => window.result ?? null);
  await page.screenshot({ path: shot });
  out.screenshot = shot;
} catch (e) {
  out.pageErrors.push("playwright: " + String(e?.message ?? e));
} finally {
  await browser?.close().catch(() => {});
  server.close();
}
console.log(JSON.stringify(out));
`;

async function nodeCheck(project) {
  const S = "node";
  writeFileSync(join(project, "node-check.mjs"), NODE_CHECK);
  const r = await run(process.execPath, ["node-check.mjs"], { cwd: project, timeout: 120_000 });
  const out = lastJson(r.stdout);
  if (!out) {
    fail(S, `node-check.mjs printed no result (exit ${r.code}):\n${show(r)}`);
    return null;
  }
  for (const f of out.failures) fail(S, f);
  if (r.code !== 0 && out.ok) fail(S, `node-check.mjs exited ${r.code}:\n${show(r)}`);
  return out;
}

async function typesCheck(project) {
  const S = "types";
  mkdirSync(join(project, "types"));
  writeFileSync(join(project, "types", "node.ts"), TYPES_NODE);
  writeFileSync(join(project, "types", "web.ts"), TYPES_WEB);
  writeFileSync(join(project, "tsconfig.node.json"), tsconfig("NodeNext", ["types/node.ts"]));
  writeFileSync(join(project, "tsconfig.web.json"), tsconfig("ESNext", ["types/web.ts"], { resolveJsonModule: true }));
  const tsc = join(project, "node_modules", "typescript", "bin", "tsc");
  const pkg = join(project, "node_modules", "respira", "dist");
  // Both at once (two cores); --listFiles proves the declarations came from the installed package.
  const want = { "tsconfig.node.json": ["index.d.ts", "three.d.ts", "node.d.ts"], "tsconfig.web.json": ["index.d.ts", "three.d.ts"] };
  await Promise.all(Object.entries(want).map(async ([config, decls]) => {
    const r = await run(process.execPath, [tsc, "-p", config, "--listFiles"], { cwd: project, timeout: 300_000 });
    if (r.code !== 0) {
      fail(S, `tsc -p ${config} (exit ${r.code}):\n${tail(r.stdout.split("\n").filter((l) => !l.startsWith("/")).join("\n") + r.stderr, 40)}`);
      return;
    }
    const listed = new Set(r.stdout.split("\n").map((l) => l.trim()));
    for (const d of decls) if (!listed.has(join(pkg, d))) fail(S, `tsc -p ${config} did not read ${join(pkg, d)}`);
  }));
}

async function browserCheck(project) {
  const S = "browser";
  if (!existsSync(CHROMIUM)) {
    fail(S, `no Chromium at ${CHROMIUM} (apt-get install chromium, or set RESPIRA_CHROMIUM; --no-browser skips this step)`);
    return null;
  }
  writeFileSync(join(project, "index.html"), INDEX_HTML);
  writeFileSync(join(project, "main.js"), MAIN_JS);
  writeFileSync(join(project, "vite.config.js"), VITE_CONFIG);
  writeFileSync(join(project, "browser-check.mjs"), BROWSER_CHECK);
  const t0 = performance.now();
  const vite = await run("npx", ["--no", "vite", "build"], { cwd: project, timeout: 300_000 });
  const viteSeconds = (performance.now() - t0) / 1000;
  if (vite.code !== 0) {
    fail(S, `npx vite build failed (exit ${vite.code}):\n${show(vite)}`);
    return null;
  }
  const warnings = `${vite.stdout}\n${vite.stderr}`.trim();
  if (/externaliz|browser.compat|could not be resolved|failed to resolve/i.test(warnings)) fail(S, `vite build warned:\n${tail(warnings)}`);
  const assets = join(project, "dist", "assets");
  const bundles = existsSync(assets) ? readdirSync(assets).filter((f) => f.endsWith(".js")) : [];
  if (!bundles.length) fail(S, "vite build made no JavaScript in dist/assets/");
  let bundleBytes = 0;
  for (const f of bundles) {
    const text = readFileSync(join(assets, f), "utf8");
    bundleBytes += text.length;
    for (const bad of ["node:fs", "node:url", "__vite-browser-external", "readFileSync"]) {
      if (text.includes(bad)) fail(S, `the browser bundle ${f} contains ${JSON.stringify(bad)}: it got respira's node entry`);
    }
    if (!text.includes("breathChest")) fail(S, `the browser bundle ${f} has no "breathChest": respira is not in it`);
  }
  const shot = join(project, "screenshot.png");
  const r = await run(process.execPath, ["browser-check.mjs", CHROMIUM, JSON.stringify(CHROMIUM_ARGS), shot],
    { cwd: project, timeout: 180_000 });
  const out = lastJson(r.stdout);
  if (!out) {
    fail(S, `browser-check.mjs printed no result (exit ${r.code}):\n${show(r)}`);
    return null;
  }
  for (const e of out.pageErrors) fail(S, `page error: ${e}`);
  for (const e of out.consoleErrors) fail(S, `console error: ${e}`);
  for (const e of out.badRequests) fail(S, `request: ${e}`);
  for (const e of out.notFound) fail(S, `the page asked for ${e}, which the build does not have (404)`);
  const res = out.result;
  if (!res) fail(S, "the page set no window.result");
  else {
    for (const e of res.errors ?? []) fail(S, `page: ${e}`);
    if (!res.ok) fail(S, "window.result.ok is false");
    // Judged here too, from the samples, not only by the page.
    const s = res.samples ?? [];
    const sums = s.map((x) => x.chest + x.belly);
    const span = s.length ? s.at(-1).t - s[0].t : 0;
    if (span < 1000) fail(S, `${s.length} frames over ${span} ms: less than a second`);
    if (!(Math.max(...sums) - Math.min(...sums) > 0.01)) fail(S, "the breathing weights do not change over a second");
    if (s.some((x) => !(x.chest >= 0 && x.chest <= 1 && x.belly >= 0 && x.belly <= 1))) fail(S, "a weight outside [0, 1]");
  }
  if (!existsSync(shot)) fail(S, "no screenshot");
  return { ...out, viteSeconds, bundles: bundles.length, bundleBytes };
}

// ---------------------------------------------------------------- main

const t0 = performance.now();
let work = null;
let summary = {};
try {
  const base = realpathSync(tmpdir());
  if (base === REPO || base.startsWith(REPO + sep)) throw new Fatal(`the temp folder ${base} is inside the repository: set TMPDIR elsewhere`);
  work = mkdtempSync(join(base, "respira-npm-check-"));
  const project = join(work, "consumer");
  mkdirSync(project);

  const tarball = await step("pack", () => pack(work));
  const size = statSync(tarball).size;
  const contents = await step("contents", () => inspect(tarball));
  const files = contents?.files ?? [];
  summary.tarball = { file: opts.tarball ?? basename(tarball), size, files: files.length,
    dist: files.filter((f) => f.startsWith("dist/")).length, src: files.filter((f) => f.startsWith("src/")).length,
    unpacked: readTarball(tarball).reduce((n, e) => n + e.size, 0) };

  const pins = {
    three: lockVersion("three"),
    vite: lockVersion("vite"),
    typescript: lockVersion("typescript"),
    "@types/three": lockVersion("@types/three"),
  };
  if (opts.browser) pins["playwright-core"] = lockVersion("playwright-core", PLAYWRIGHT_FALLBACK);
  summary.pins = pins;
  await step("install", () => install(project, tarball, pins));
  summary.node = await step("node", () => nodeCheck(project));
  await step("types", () => typesCheck(project));
  if (opts.browser) summary.browser = await step("browser", () => browserCheck(project));
} catch (e) {
  if (!(e instanceof Fatal)) fail("check", e?.stack ?? String(e));
} finally {
  const total = (performance.now() - t0) / 1000;
  const t = summary.tarball;
  console.log("\ncheck-npm: summary");
  if (t) {
    console.log(`  tarball   ${t.file}: ${kib(t.size)} packed, ${kib(t.unpacked)} unpacked, ${t.files} files (dist ${t.dist}, src ${t.src}, other ${t.files - t.dist - t.src})`);
  }
  if (summary.pins) console.log(`  installed with ${Object.entries(summary.pins).map(([n, v]) => `${n}@${v}`).join(" ")}`);
  const n = summary.node;
  if (n) console.log(`  node      panic ${n.rate} breaths/min (${n.onsets} onsets in ${n.time.toFixed(1)} s), volume ${n.volume.join(" … ")}, influences ${n.influences?.join(" … ")}`);
  const b = summary.browser;
  if (b?.result) {
    const r = b.result;
    console.log(`  browser   ${b.browser}, ${r.renderer}: ${r.samples?.length} frames over ${r.span} ms, weight range ${r.range?.toFixed(3)}, bundle ${kib(b.bundleBytes)} (vite build ${b.viteSeconds.toFixed(1)} s)`);
  }
  console.log(`  timings   ${timings.map(([s, x]) => `${s} ${x.toFixed(1)} s`).join(", ")}; total ${total.toFixed(1)} s`);
  for (const note of notes) console.log(`  note      ${note}`);
  if (work) {
    if (opts.keep || failures.length && process.env.RESPIRA_KEEP_ON_FAILURE) {
      console.log(`  kept      ${work}${b?.screenshot ? ` (screenshot ${b.screenshot})` : ""}`);
    } else rmSync(work, { recursive: true, force: true });
  }
  if (failures.length) {
    console.error(`\ncheck-npm: FAILED (${failures.length}):`);
    for (const [s, m] of failures) console.error(`  [${s}] ${m.replace(/\n/g, "\n    ")}`);
    process.exitCode = 1;
  } else {
    console.log("check-npm: ok");
  }
}
