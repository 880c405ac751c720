// The PWA offline: headless Chromium trusts the hub's self-signed certificate only with --ignore-certificate-errors;
// then the service worker installs, precaches the app, the detector wasm and opencv.js, and the page reloads offline.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { afterAll, beforeAll, expect, test } from 'vitest';
import { createHub, createLogger, type Hub } from '@roundel/server';

const root = fileURLToPath(new URL('..', import.meta.url));
const work = mkdtempSync(join(tmpdir(), 'roundel-camera-offline-'));
let hub: Hub;
let context: BrowserContext;
let page: Page;

beforeAll(async () => {
  execFileSync('npm', ['run', '--silent', 'build:wasm'], { cwd: root, stdio: 'ignore' });
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/camera'], { cwd: root, stdio: 'ignore' });
  hub = await createHub({ port: 0, host: '127.0.0.1', dataDir: join(work, 'hub'), logger: createLogger('error') });
  context = await chromium.launchPersistentContext(join(work, 'profile'), {
    executablePath: '/usr/bin/chromium',
    headless: true,
    ignoreHTTPSErrors: true,
    viewport: { width: 800, height: 380 },
    // without --ignore-certificate-errors Chromium refuses the service worker on the self-signed certificate
    args: [
      '--ignore-certificate-errors',
      '--use-fake-ui-for-media-stream',
      '--use-fake-device-for-media-stream',
      '--no-sandbox',
      '--disable-gpu',
      '--no-first-run',
    ],
  });
  page = context.pages()[0] ?? (await context.newPage());
}, 180_000);

afterAll(async () => {
  await context?.close();
  await hub?.close();
  rmSync(work, { recursive: true, force: true });
});

test('the service worker precaches the app (wasm and opencv.js included) and the page reloads offline', async () => {
  await page.goto(hub.joinUrl('r0c0', hub.url));
  const state = await page.evaluate(() =>
    Promise.race([
      navigator.serviceWorker.ready.then((r) => r.active?.state ?? 'none'),
      new Promise<string>((r) => setTimeout(() => r('timeout'), 30_000)),
    ]),
  );
  expect(['activating', 'activated']).toContain(state);
  const cached = await page.evaluate(async () => {
    const urls: string[] = [];
    for (const k of await caches.keys()) for (const r of await (await caches.open(k)).keys()) urls.push(new URL(r.url).pathname);
    return urls;
  });
  console.log(`precached ${cached.length} files: ${cached.join(' ')}`);
  expect(cached.some((u) => /\/camera\/assets\/opencv-.*\.js/.test(u))).toBe(true);
  expect(cached.some((u) => /\/camera\/assets\/detector-.*\.wasm/.test(u))).toBe(true);
  await hub.close();
  await context.setOffline(true);
  await page.reload();
  expect(await page.isVisible('#track')).toBe(true);
  expect(await page.evaluate(() => (globalThis as unknown as { __roundel?: { connection: string } }).__roundel?.connection)).not.toBe(
    'open',
  );
  await context.setOffline(false);
});
