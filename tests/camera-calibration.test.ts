// The calibration flow end to end: Chromium's fake camera plays a rendered .y4m of the 4 × 11 circle sheet held still in
// 18 poses through a distorted 1280×720 lens; the app's calibration screen auto-captures, computes in its worker with
// opencv.js, saves in IndexedDB and uploads to the real hub. Focal lengths must come out within 0.5 %.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { createRng, projectPoint, renderScene, rotationFromTiltYaw, Y4MWriter, type CameraModel, type Vec3 } from '@roundel/scene';
import { createHub, createLogger, type Hub } from '@roundel/server';
import { getJson, sleep, until } from './browser-helpers.ts';

const root = fileURLToPath(new URL('..', import.meta.url));
const CHROMIUM = '/usr/bin/chromium';
const FPS = 30;
/** Frames each pose is held (a still, sharp view for auto-capture). */
const HOLD = 8;
const ROWS = 11,
  COLS = 4,
  SPACING_M = 0.02,
  DOT_M = 0.01;
const CAMERA: CameraModel = {
  width: 1280,
  height: 720,
  fx: 1010,
  fy: 1008,
  cx: 636.2,
  cy: 363.7,
  k1: 0.09,
  k2: -0.15,
  p1: -0.0006,
  p2: 0.0004,
  k3: 0.05,
};

/** Tilt (degrees) and tilt axis (0 = about the image x axis: top/bottom recede; 90 = about y: left/right recede) of each pose. */
const TILTS: [number, number][] = [
  [0, 0],
  [30, 90],
  [-30, 90],
  [30, 0],
  [-30, 0],
  [35, 90],
  [-35, 90],
  [35, 0],
  [-35, 0],
  [0, 0],
  [25, 90],
  [-25, 90],
  [25, 0],
  [-25, 0],
  [30, 45],
  [-30, 45],
  [30, 135],
  [15, 20],
];

function gridPointsCam(position: Vec3, R: number[]): Vec3[] {
  const ox = ((2 * (COLS - 1) + 1) * SPACING_M) / 2,
    oy = ((ROWS - 1) * SPACING_M) / 2;
  const out: Vec3[] = [];
  for (let i = 0; i < ROWS; i++)
    for (let j = 0; j < COLS; j++) {
      const x = (2 * j + (i % 2)) * SPACING_M - ox,
        y = i * SPACING_M - oy;
      out.push([position[0] + R[0] * x + R[1] * y, position[1] + R[3] * x + R[4] * y, position[2] + R[6] * x + R[7] * y]);
    }
  return out;
}

/** One pose per TILTS entry, sweeping the 3×3 cells of the image, every dot well inside the frame. */
function poses(cam: CameraModel): { position: Vec3; R: number[] }[] {
  const rng = createRng(11);
  const diag = Math.hypot((2 * COLS - 1) * SPACING_M, (ROWS - 1) * SPACING_M);
  const out: { position: Vec3; R: number[] }[] = [];
  for (let k = 0; k < TILTS.length; k++) {
    const cell = [((k % 3) + 0.5) / 3, ((Math.floor(k / 3) % 3) + 0.5) / 3];
    let placed = false;
    for (let attempt = 0; attempt < 400 && !placed; attempt++) {
      const shrink = 1 - attempt / 800; // pull toward the centre if the cell does not fit
      // the second sweep holds the sheet closer, so each of its poses differs in scale from the first sweep's
      const size = (k < 9 ? rng.uniform(0.45, 0.55) : rng.uniform(0.75, 0.85)) * cam.height * (attempt > 200 ? 0.85 : 1);
      const Z = (diag * cam.fx) / size;
      const u = cam.width * (0.5 + (cell[0] - 0.5) * shrink + rng.uniform(-0.05, 0.05));
      const v = cam.height * (0.5 + (cell[1] - 0.5) * shrink + rng.uniform(-0.05, 0.05));
      const position: Vec3 = [((u - cam.cx) / cam.fx) * Z, ((v - cam.cy) / cam.fy) * Z, Z];
      const [tiltDeg, axisDeg] = TILTS[k];
      const R = rotationFromTiltYaw((tiltDeg * Math.PI) / 180, (axisDeg * Math.PI) / 180, rng.uniform(-0.3, 0.3));
      const m = (DOT_M * cam.fx) / Z + 8;
      const ok = gridPointsCam(position, R).every((p) => {
        const [pu, pv] = projectPoint(cam, p);
        return Number.isFinite(pu) && pu > m && pv > m && pu < cam.width - 1 - m && pv < cam.height - 1 - m;
      });
      if (ok) {
        out.push({ position, R });
        placed = true;
      }
    }
    if (!placed) throw new Error(`pose ${k} does not fit the frame`);
  }
  return out;
}

async function renderVideo(path: string): Promise<number> {
  const writer = new Y4MWriter(path, CAMERA.width, CAMERA.height, FPS);
  const list = poses(CAMERA);
  for (const [k, p] of list.entries()) {
    const f = renderScene({
      camera: CAMERA,
      objects: [{ kind: 'circleGrid', position: p.position, R: p.R, rows: ROWS, cols: COLS, spacingM: SPACING_M, dotDiameterM: DOT_M }],
      background: 90,
      blurSigmaPx: 0.7,
      noiseSigma: 1,
      supersample: 3,
      seed: k + 1,
    });
    for (let i = 0; i < HOLD; i++) await writer.write(f.luma);
  }
  await writer.close();
  return list.length;
}

interface CalHooks {
  outcomes?: Record<string, number>;
  blurPx?: number;
  open: boolean;
  frames: number;
  found: boolean;
  reason: string;
  views: number;
  computing: boolean;
  saved: boolean;
  errors: string[];
  verdict: string | null;
  coverage: { complete: boolean; missing: string[]; tilts: Record<string, number> } | null;
  result: { camera: CameraModel; rms: number; viewsUsed: number; dropped: unknown[]; solveMs: number; loadMs: number } | null;
}
const calHooks = (page: Page) =>
  page.evaluate(() => (globalThis as unknown as { __roundel: { calibration: unknown } }).__roundel.calibration) as Promise<CalHooks>;

const work = mkdtempSync(join(tmpdir(), 'roundel-camera-cal-'));

beforeAll(() => {
  execFileSync('npm', ['run', '--silent', 'build:wasm'], { cwd: root, stdio: 'ignore' });
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/camera'], { cwd: root, stdio: 'ignore' });
}, 120_000);

afterAll(() => rmSync(work, { recursive: true, force: true }));

describe('calibration screen at 1280×720', () => {
  let hub: Hub;
  let context: BrowserContext;
  let page: Page;

  beforeAll(async () => {
    const y4m = join(work, 'sheet.y4m');
    const t0 = Date.now();
    const n = await renderVideo(y4m);
    console.log(`rendered ${n} poses × ${HOLD} frames in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
    hub = await createHub({ port: 0, host: '127.0.0.1', dataDir: join(work, 'hub'), logger: createLogger('error') });
    context = await chromium.launchPersistentContext(join(work, 'profile'), {
      executablePath: CHROMIUM,
      headless: true,
      ignoreHTTPSErrors: true,
      viewport: { width: 800, height: 380 },
      args: [
        '--use-fake-ui-for-media-stream',
        '--use-fake-device-for-media-stream',
        `--use-file-for-fake-video-capture=${y4m}`,
        '--no-sandbox',
        '--disable-gpu',
        '--disable-quic',
        '--no-first-run',
        '--disable-background-networking',
        '--disable-component-update',
        '--disable-sync',
      ],
    });
    page = context.pages()[0] ?? (await context.newPage());
    await page.goto(hub.joinUrl('r0c0', hub.url) + '&calibrate=1');
  }, 150_000);

  afterAll(async () => {
    await context?.close();
    await hub?.close();
  });

  test('auto-captures the sheet, computes focal lengths within 0.5 %, saves in IndexedDB and uploads to the hub', async () => {
    const first = await until(
      'the first grid result',
      async () => (((await calHooks(page))?.frames ?? 0) > 0 ? calHooks(page) : null),
      30_000,
    );
    console.log(`first frame: found ${first.found} ${first.reason}`);
    const t0 = Date.now();
    let logAt = Date.now() + 10_000;
    const h = await until(
      'a saved calibration',
      async () => {
        const x = await calHooks(page);
        if (Date.now() > logAt) {
          logAt += 10_000;
          console.log(
            `${x.frames} frames, ${x.views} views, outcomes ${JSON.stringify(x.outcomes)}, blur ${x.blurPx?.toFixed(2)} px, computing ${x.computing}, errors ${x.errors.join(' | ')}`,
          );
        }
        return x.result && x.verdict && (x.verdict !== 'good' || x.saved) ? x : null;
      },
      120_000,
    );
    const r = h.result!;
    const c = r.camera;
    const fxErr = (c.fx / CAMERA.fx - 1) * 100,
      fyErr = (c.fy / CAMERA.fy - 1) * 100;
    console.log(
      `calibrated after ${((Date.now() - t0) / 1000).toFixed(1)} s from ${r.viewsUsed} views (${r.dropped.length} dropped), RMS ${r.rms.toFixed(3)} px, ` +
        `fx ${c.fx.toFixed(2)} (${fxErr.toFixed(3)} %), fy ${c.fy.toFixed(2)} (${fyErr.toFixed(3)} %), cx ${c.cx.toFixed(2)} cy ${c.cy.toFixed(2)} (truth ${CAMERA.cx}, ${CAMERA.cy}), ` +
        `k1 ${c.k1.toFixed(4)} k2 ${c.k2.toFixed(4)}; solve ${r.solveMs.toFixed(0)} ms, opencv.js load ${r.loadMs.toFixed(0)} ms; verdict ${h.verdict}; tilts ${JSON.stringify(h.coverage?.tilts)}`,
    );
    await page.screenshot({ path: '/tmp/roundel-camera-calibration.png' });
    expect(c.width).toBe(1280);
    expect(Math.abs(fxErr)).toBeLessThan(0.5);
    expect(Math.abs(fyErr)).toBeLessThan(0.5);
    expect(r.rms).toBeLessThan(0.5);
    expect(h.verdict).toBe('good');
    expect(h.saved).toBe(true);

    const deviceId = await page.evaluate(() => (globalThis as unknown as { __roundel: { deviceId: string } }).__roundel.deviceId);
    const stored = await until(
      'the hub stores the upload',
      async () => {
        const cfg = (await getJson(`${hub.url}/api/config?token=${hub.adminToken}`, hub.caCert)) as {
          calibrations?: Record<string, Record<string, { fx: number; rms: number }>>;
        };
        return cfg.calibrations?.[deviceId]?.['1280x720'];
      },
      5000,
    );
    expect(stored.fx).toBeCloseTo(c.fx, 6);

    const idb = await page.evaluate(
      (id) =>
        new Promise<{ fx: number } | null>((resolve) => {
          const req = indexedDB.open('roundel-camera', 1);
          req.onsuccess = () => {
            const get = req.result.transaction('calibrations', 'readonly').objectStore('calibrations').get(`${id}/1280x720`);
            get.onsuccess = () => resolve(get.result ?? null);
            get.onerror = () => resolve(null);
          };
          req.onerror = () => resolve(null);
        }),
      deviceId,
    );
    expect(idb?.fx).toBeCloseTo(c.fx, 6);

    // closing the screen resumes tracking with the new calibration
    await page.click('#cal-close');
    await until(
      'tracking uses the calibration',
      async () =>
        !(await page.evaluate(
          () => (globalThis as unknown as { __roundel: { uncalibrated: boolean; processed: number } }).__roundel.uncalibrated,
        )),
      10_000,
    );
  });
});
