import { defineConfig } from 'vitest/config';

/**
 * Acceptance runs of open work, outside `npm test` (npm run test:acceptance): real-Chromium rigs whose targets the
 * code does not meet reliably yet. Issue 15's registration from three passes of a robot (1 × 3 line, 2 × 2 grid, a late
 * phone) lives here until it passes run after run; then it moves back into tests/ and into `npm test`.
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
