import { defineConfig } from 'vitest/config';
import { browserSuites } from './vitest.config.ts';

/** Real-Chromium suites, one file at a time so measured frame rates are not starved by other test files. */
export default defineConfig({
  test: {
    include: browserSuites,
    testTimeout: 180_000,
    hookTimeout: 300_000,
    pool: 'forks',
    fileParallelism: false,
  },
});
