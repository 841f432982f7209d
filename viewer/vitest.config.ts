import { defineConfig } from "vitest/config";

// Unit tests of the viewer's pure modules (test/*.test.ts, under Node with real three.js
// objects); the page itself is tested in headless Chromium by python/tests/viewer.
export default defineConfig({
  test: {
    include: ["test/**/*.test.ts"],
    environment: "node",
    testTimeout: 60_000,
  },
});
