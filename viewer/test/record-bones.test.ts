// One-off: what rig.ts finds on every fixture skeleton (RECORD_BONES=1), for bone_fixture.py to
// store in the fixture as `viewer`.
import { writeFileSync } from "node:fs";
import { it } from "vitest";
import { Rig } from "../src/rig.js";
import { SKELETONS, load } from "./bone-fixture.js";

it.runIf(process.env.RECORD_BONES)("records the viewer's roles", () => {
  const out: Record<string, Record<string, number>> = {};
  for (const s of SKELETONS) {
    const { root, index } = load(s);
    const rig = new Rig(root, null);
    const roles: Record<string, number> = {};
    for (const [role, j] of Object.entries(rig.joints).sort()) roles[role] = index.get(j!.node)!;
    out[s.id] = roles;
  }
  writeFileSync("/tmp/bone-viewer-roles.json", JSON.stringify(out));
});
