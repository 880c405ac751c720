import { defineConfig } from 'vitest/config';

/** Browser end-to-end suites run afterwards on their own (vitest.browser.config.ts): frame rates need the CPU. */
export const browserSuites = ['tests/camera-*.test.ts', 'tests/dashboard*.test.ts', 'tests/e2e-*.test.ts'];

export default defineConfig({
  test: {
    include: [
      'packages/*/src/**/*.test.ts',
      'server/src/**/*.test.ts',
      'apps/*/src/**/*.test.ts',
      'tools/src/**/*.test.ts',
      'tests/**/*.test.ts',
    ],
    exclude: ['**/node_modules/**', ...browserSuites, 'tests/acceptance/**'],
    testTimeout: 120_000,
    hookTimeout: 180_000,
    pool: 'forks',
  },
});
