import { defineConfig } from 'vitest/config';

/**
 * Acceptance runs of open work, outside `npm test` (npm run test:acceptance): real-Chromium rigs whose targets the
 * code does not meet reliably yet. Issue 15's 2 × 2 grid (registration from three laps of two robots, a late phone)
 * lives here until it passes run after run on a busy machine; then it moves into tests/ and into `npm test`, as the
 * 1 × 3 line rig did (tests/e2e-line-passes.test.ts).
 */
export default defineConfig({
  test: {
    include: ['tests/acceptance/*.test.ts'],
    testTimeout: 180_000,
    hookTimeout: 300_000,
    pool: 'forks',
    fileParallelism: false,
  },
});
