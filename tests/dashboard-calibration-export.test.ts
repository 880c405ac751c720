// The dashboard's calibration export: a phone uploads its calibration to the real hub; the built dashboard's camera
// table links it in every format, and each download reads back (through @roundel/calibration) to that calibration.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type Browser, type Download } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { CAMERA_KEYS, readCalibrationFile } from '@roundel/calibration';
import { CHROMIUM_ARGS } from './browser-helpers.ts';
import { connectCamera, startHub, type TestClient, type TestHub } from './hub-helpers.ts';

const root = fileURLToPath(new URL('..', import.meta.url));
const work = mkdtempSync(join(tmpdir(), 'roundel-dash-cal-'));
const CAL = {
  width: 1280,
  height: 720,
  fx: 1012.5,
  fy: 1011.75,
  cx: 641.25,
  cy: 359.5,
  k1: 0.11,
  k2: -0.2,
  p1: 0.0005,
  p2: -0.00025,
  k3: 0.07,
  rms: 0.21,
  views: 17,
  createdAt: '2026-12-18T05:00:00.000Z',
};

let hub: TestHub;
let cam: TestClient;
let browser: Browser;

beforeAll(async () => {
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/dashboard'], { cwd: root, stdio: 'ignore' });
  hub = await startHub({ dataDir: join(work, 'hub') });
  cam = await connectCamera(hub, 'export-phone', 'r0c0');
  cam.send({ type: 'calibration', calibration: CAL });
  await cam.next((m) => m.type === 'ack' && m.ref === 'calibration');
  browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS });
}, 180_000);

afterAll(async () => {
  cam?.close();
  await browser?.close();
  await hub?.dispose();
  rmSync(work, { recursive: true, force: true });
});

describe('dashboard calibration export', () => {
  test('the camera table links the calibration as JSON, OpenCV YAML, OpenCV XML and ROS camera_info, each the same camera', async () => {
    const ctx = await browser.newContext({ ignoreHTTPSErrors: true, acceptDownloads: true, viewport: { width: 1500, height: 950 } });
    const page = await ctx.newPage();
    await page.goto(hub.adminUrl(hub.url));
    await page.waitForSelector('#cameras a.cal-export[data-format="ros-yaml"]', { state: 'attached', timeout: 20_000 });
    for (const [format, suffix] of [
      ['json', '.json'],
      ['opencv-yaml', '.opencv.yaml'],
      ['opencv-xml', '.opencv.xml'],
      ['ros-yaml', '.ros.yaml'],
    ] as const) {
      const link = page.locator(`#cameras a.cal-export[data-format="${format}"]`).first();
      // a click can land while the camera table is re-rendered (a status changed): the link then is a new element and
      // the click starts nothing; on a busy machine that happened once in a CI run, so a click without a download is
      // tried again (up to three times)
      let download: Download | undefined;
      for (let attempt = 0; attempt < 3 && !download; attempt++) {
        await link.scrollIntoViewIfNeeded();
        [download] = await Promise.all([page.waitForEvent('download', { timeout: 10_000 }).catch(() => undefined), link.click()]);
      }
      if (!download) throw new Error(`no download of the ${format} calibration after three clicks`);
      expect(download.suggestedFilename()).toBe(`export-phone-1280x720${suffix}`);
      const path = join(work, `dash${suffix}`);
      await download.saveAs(path);
      const back = readCalibrationFile(readFileSync(path, 'utf8'));
      expect(back.format).toBe(format);
      for (const k of CAMERA_KEYS) expect(back.entries[0][k], `${format} ${k}`).toBe(CAL[k]);
      if (format !== 'ros-yaml') expect(back.entries[0]).toMatchObject({ rms: CAL.rms, views: CAL.views, createdAt: CAL.createdAt });
    }
    await ctx.close();
  });
});
