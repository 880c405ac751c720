// The phone app end to end: Chromium's fake camera plays a rendered .y4m of moving markers, the built app detects them in
// its worker and sends detections to the real hub, whose coordinator is replaced by a recorder that can pause and resume.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import WebSocket from 'ws';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { PROTOCOL_VERSION, type Detections, type Pause, type Resume, type Status } from '@roundel/protocol';
import { facingCamera, makeCamera, renderScene, Y4MWriter, type CameraModel, type ScenePlanar, type Vec3 } from '@roundel/scene';
import {
  createCoordinator,
  createHub,
  createLogger,
  type CoordinatorInit,
  type CoordinatorPort,
  type CoordOutput,
  type Hub,
} from '@roundel/server';
import { getJson, sleep, until } from './browser-helpers.ts';

const root = fileURLToPath(new URL('..', import.meta.url));
const FPS = 30;
const FRAMES = 90;
const CHROMIUM = '/usr/bin/chromium';

// ---------------------------------------------------------------- scene: one marker crossing the view with a jump, four still ones

interface Truth {
  centres: [number, number][];
  positions: Vec3[];
}

function movingPosition(i: number): Vec3 {
  const jump = i >= FRAMES / 2 ? 1 : 0;
  return [-0.45 + 0.01 * i + 0.15 * jump, 0.1 * jump, 1.5];
}
const STILL: Vec3[] = [
  [-0.45, -0.3, 1.6],
  [0.45, -0.3, 1.6],
  [-0.45, 0.3, 1.6],
  [0.45, 0.3, 1.6],
];

async function renderVideo(path: string, camera: CameraModel): Promise<Truth> {
  const writer = new Y4MWriter(path, camera.width, camera.height, FPS);
  const truth: Truth = { centres: [], positions: [] };
  for (let i = 0; i < FRAMES; i++) {
    const p = movingPosition(i);
    const objects: ScenePlanar[] = [
      { kind: 'roundel', position: p, R: facingCamera(p, 0.35, 0.5) },
      ...STILL.map((q, k): ScenePlanar => ({ kind: 'roundel', position: q, R: facingCamera(q, 0.2, k) })),
    ];
    const f = renderScene({ camera, objects, supersample: 2, background: 110, noiseSigma: 0.8, seed: i + 1 });
    for (const t of f.truth) {
      truth.centres.push([t.centrePx[0], t.centrePx[1]]);
      truth.positions.push(t.position);
    }
    await writer.write(f.luma);
  }
  await writer.close();
  return truth;
}

/** Error of each detection against the nearest truth centre over all frames (positions differ by >= 3 px between frames). */
function errors(dets: Detections[], truth: Truth) {
  const px: number[] = [],
    rel: number[] = [];
  for (const d of dets) {
    for (const t of d.targets) {
      let best = Infinity,
        bi = -1;
      truth.centres.forEach((c, i) => {
        const e = Math.hypot(c[0] - t.u, c[1] - t.v);
        if (e < best) {
          best = e;
          bi = i;
        }
      });
      px.push(best);
      if (t.positionCam && bi >= 0) {
        const q = truth.positions[bi];
        const dist = Math.hypot(...q);
        rel.push(Math.hypot(t.positionCam[0] - q[0], t.positionCam[1] - q[1], t.positionCam[2] - q[2]) / dist);
      }
    }
  }
  return { px, rel };
}

const median = (xs: number[]) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.floor(s.length / 2)] : NaN;
};

// ---------------------------------------------------------------- hub with a recording coordinator

interface Recorder {
  detections: { slot: string; msg: Detections; atMs: number }[];
  statuses: Status[];
  commands: { cameraId: string; message: Pause | Resume }[];
}

const EMPTY: CoordOutput = { poses: [], commands: [], events: [] };
/** The real coordinator, except that it records what the hub hands it and sends only the test's queued commands. */
function recordingCoordinator(rec: Recorder): (init: CoordinatorInit) => CoordinatorPort {
  return (init) => ({
    ...createCoordinator(init),
    onDetections(slot, msg, receiveTimeMs) {
      rec.detections.push({ slot, msg, atMs: receiveTimeMs });
      return EMPTY;
    },
    onStatus(_slot, status) {
      rec.statuses.push(status);
      return EMPTY;
    },
    // the hub calls tick every 50 ms; queued pause/resume commands go out then
    tick: () => ({ poses: [], commands: rec.commands.splice(0), events: [] }),
  });
}

async function startHub(dataDir: string, rec: Recorder, port = 0): Promise<Hub> {
  return createHub({ port, host: '127.0.0.1', dataDir, logger: createLogger('error'), coordinator: recordingCoordinator(rec) });
}

async function launch(profile: string, y4m: string): Promise<BrowserContext> {
  return chromium.launchPersistentContext(profile, {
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
}

/** Registers the test only where it applies (no skipped entries in the report). */
const maybe = (applies: boolean): typeof test => (applies ? test : ((() => {}) as unknown as typeof test));

type Hooks = {
  processed: number;
  connection: string;
  paused: boolean;
  state: string;
  errors: string[];
  counters: {
    framesRead: number;
    processed: number;
    skippedPaused: number;
    skippedStale: number;
    sourceDropped: number;
    clock: string;
    clockLeadMs: number | null;
  };
  settings: { handoff: { edgeThreshold: number }; detector: { outerDiameterM: number } };
  uncalibrated: boolean;
  capture: { width: number; height: number; fps: number; path: string; pixelFormat: string } | null;
  timings: { grabMs: number; detectMs: number; locateMs: number; sendMs: number; totalMs: number }[];
  resumeAtMs: number | null;
  firstFrameAfterResumeMs: number | null;
  lastResult: { path: string; pixelFormat: string } | null;
};
const hooks = (page: Page) => page.evaluate(() => (globalThis as unknown as { __roundel: unknown }).__roundel) as Promise<Hooks>;

// ---------------------------------------------------------------- suite

const work = mkdtempSync(join(tmpdir(), 'roundel-camera-e2e-'));

beforeAll(() => {
  // a clean checkout has neither the wasm nor the app build
  execFileSync('npm', ['run', '--silent', 'build:wasm'], { cwd: root, stdio: 'ignore' });
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/camera'], { cwd: root, stdio: 'ignore' });
}, 120_000);

afterAll(() => rmSync(work, { recursive: true, force: true }));

describe.each([
  { width: 640, height: 480, controls: true },
  { width: 1280, height: 720, controls: false },
])('camera app at $width×$height', ({ width, height, controls }) => {
  const camera = makeCamera(width, height);
  const rec: Recorder = { detections: [], statuses: [], commands: [] };
  const dataDir = join(work, `hub-${width}`);
  let truth: Truth;
  let hub: Hub;
  let context: BrowserContext;
  let page: Page;

  beforeAll(async () => {
    const y4m = join(work, `moving-${width}x${height}.y4m`);
    truth = await renderVideo(y4m, camera);
    hub = await startHub(dataDir, rec);
    context = await launch(join(work, `profile-${width}`), y4m);
    page = context.pages()[0] ?? (await context.newPage());
    await page.goto(hub.joinUrl('r0c1', hub.url));
  }, 120_000);

  afterAll(async () => {
    await context?.close();
    await hub?.close();
  });

  test('joins slot r0c1 and the hub receives detections at the video frame rate', async () => {
    await until('the first detections', () => rec.detections.length > 0);
    const h = await hooks(page);
    expect(h.connection).toBe('open');
    expect(h.capture).toMatchObject({ width, height, path: 'processor' });
    expect(rec.detections[0].slot).toBe('r0c1');
    await sleep(500);
    const from = rec.detections.length;
    const t0 = Date.now();
    const c0 = (await hooks(page)).counters;
    await sleep(2000);
    const got = rec.detections.slice(from);
    const fps = got.length / ((Date.now() - t0) / 1000);
    const h1 = await hooks(page);
    const c1 = h1.counters;
    const latencyMs = median(got.map((d) => d.atMs - d.msg.captureTimeMs));
    console.log(
      `${width}x${height}: hub received ${fps.toFixed(1)} detections/s, pixel format ${h1.capture?.pixelFormat}; worker read ${c1.framesRead - c0.framesRead}, ` +
        `processed ${c1.processed - c0.processed}, skipped stale ${c1.skippedStale - c0.skippedStale}, dropped by the source ${c1.sourceDropped - c0.sourceDropped} in 2 s; capture fps setting ${h1.capture?.fps}; capture → hub ${latencyMs.toFixed(1)} ms`,
    );
    // capture times from the preview's presented frames paired with the stream's timestamps (worker/capture-clock.ts)
    console.log(`capture clock ${c1.clock}; the quickest delivery alone would stamp ${c1.clockLeadMs?.toFixed(2)} ms later`);
    expect(c1.clock).toBe('presented');
    expect(c1.clockLeadMs).toBeGreaterThanOrEqual(-0.6);
    expect(latencyMs).toBeGreaterThan(0); // captureTimeMs is on the epoch clock
    expect(latencyMs).toBeLessThan(500);
    expect(fps).toBeGreaterThanOrEqual(25);
    expect(got.every((d) => d.msg.frameWidth === width && d.msg.frameHeight === height)).toBe(true);
    // an I420/NV12 frame is copied by VideoFrame.copyTo straight into the detector's memory, never copied twice
    expect(h1.lastResult?.path, `path for ${h1.lastResult?.pixelFormat}`).toBe('in-place');
    // status once a second, with the battery where the browser exposes it (Chromium does, also headless)
    const status = rec.statuses.at(-1);
    console.log(
      `status ${JSON.stringify(status)}; wake lock ${await page.evaluate(() => (globalThis as unknown as { __roundel: { wakeLock: boolean } }).__roundel.wakeLock)}`,
    );
    expect(status).toMatchObject({ state: 'active', resolution: { width, height } });
    expect(status?.battery?.level).toBeGreaterThanOrEqual(0);
  });

  test('positions match the rendered truth (median <= 0.1 px, <= 0.2 % of distance)', async () => {
    const dets = rec.detections.slice(-60).map((d) => d.msg);
    const counts = dets.map((d) => d.targets.length);
    expect(median(counts)).toBe(5);
    const { px, rel } = errors(dets, truth);
    const h = await hooks(page);
    const t = h.timings.slice(-60);
    const m = (k: keyof Hooks['timings'][number]) => median(t.map((x) => x[k])).toFixed(2);
    console.log(
      `${width}x${height}: ${px.length} targets, median error ${median(px).toFixed(3)} px, ${(median(rel) * 100).toFixed(3)} % of distance; ` +
        `worker median ms grab ${m('grabMs')} detect ${m('detectMs')} locate ${m('locateMs')} total ${m('totalMs')}, page send ${m('sendMs')}`,
    );
    expect(median(px)).toBeLessThanOrEqual(0.1);
    expect(median(rel)).toBeLessThanOrEqual(0.002);
    if (width === 1280) await page.screenshot({ path: '/tmp/roundel-camera-tracking.png' });
  });

  maybe(!controls)('overlap check: every edge shows a marker seen whole near it', async () => {
    await page.click('#menu-button');
    await page.click('#overlap-button');
    const o = await until(
      'all four edges confirmed',
      async () => {
        const x = await page.evaluate(
          () => (globalThis as unknown as { __roundel: { overlap: Record<string, boolean> | null } }).__roundel.overlap,
        );
        return x && x.left && x.right && x.top && x.bottom ? x : null;
      },
      5000,
    );
    expect(o).toEqual({ left: true, right: true, top: true, bottom: true });
    expect(await page.textContent('#ov-left')).toContain('marker whole near left edge');
    await page.screenshot({ path: '/tmp/roundel-camera-overlap.png' });
    await page.click('#menu-button');
    await page.click('#overlap-button');
    expect(await page.evaluate(() => (globalThis as unknown as { __roundel: { overlap: unknown } }).__roundel.overlap)).toBeNull();
  });

  maybe(!controls)(
    '"Measure this phone" reports fps and ms per frame for each resolution the camera gives',
    async () => {
      await page.click('#menu-button');
      await page.click('#bench-button');
      const report = await until(
        'the device report',
        () =>
          page.evaluate(
            () =>
              (
                globalThis as unknown as {
                  __roundel: { deviceReport: { width: number; height: number; fps: number; msPerFrame: number }[] | null };
                }
              ).__roundel.deviceReport,
          ),
        40_000,
      );
      console.log(`device report: ${JSON.stringify(report)}`);
      // Chromium's fake camera scales the file down on request but never up: 640x480 and 1280x720, no 1080p
      const rows = report ?? [];
      expect(rows.map((r) => `${r.width}x${r.height}`)).toEqual(['640x480', '1280x720']);
      for (const r of rows) {
        expect(r.fps).toBeGreaterThan(20);
        expect(r.msPerFrame).toBeGreaterThan(0);
      }
      expect(
        await page.evaluate(() => (globalThis as unknown as { __roundel: { capture: { width: number } } }).__roundel.capture.width),
      ).toBe(width); // restored
      // recorded frames: the worker timed on synthetic 5-ring frames at every size, camera or not
      const frames = await until(
        'the recorded-frames report',
        () =>
          page.evaluate(
            () =>
              (
                globalThis as unknown as {
                  __roundel: { deviceReportFrames: { width: number; height: number; fps: number; msPerFrame: number }[] | null };
                }
              ).__roundel.deviceReportFrames,
          ),
        20_000,
      );
      console.log(`device report on recorded frames: ${JSON.stringify(frames)}`);
      expect((frames ?? []).map((r) => `${r.width}x${r.height}`)).toEqual(['640x480', '1280x720', '1920x1080']);
      for (const r of frames ?? []) {
        expect(r.msPerFrame).toBeGreaterThan(0);
        expect((r as { targets?: number }).targets).toBe(5);
      }
    },
    60_000,
  );

  maybe(controls)('pause stops processing (frames still read), resume restores it within one frame', async () => {
    rec.commands.push({ cameraId: 'r0c1', message: { type: 'pause', reason: 'test' } });
    await until('paused', async () => (await hooks(page)).paused);
    await sleep(300);
    const a = await hooks(page);
    const hubBefore = rec.detections.length;
    await sleep(1000);
    const b = await hooks(page);
    expect(b.processed).toBe(a.processed);
    const readPerS = b.counters.framesRead - a.counters.framesRead;
    console.log(`paused: ${readPerS} frames read and closed in 1 s, processed count stayed at ${b.processed}`);
    expect(readPerS).toBeGreaterThan(0); // frames are still read and closed...
    expect(readPerS).toBeLessThanOrEqual(10); // ...at the lowered rate (5 fps asked)
    expect(rec.detections.length).toBe(hubBefore);
    expect(rec.statuses.at(-1)).toMatchObject({ state: 'paused', resolution: { width, height } });
    expect((await page.textContent('#state'))?.trim()).toBe('PAUSED');

    rec.commands.push({ cameraId: 'r0c1', message: { type: 'resume', reason: 'test' } });
    const c: Hooks = await until('a frame after resume', async () => {
      const x = await hooks(page);
      return x.firstFrameAfterResumeMs !== null && x.resumeAtMs !== null ? x : null;
    }).then((x) => x as Hooks);
    const delayMs = (c.firstFrameAfterResumeMs as number) - (c.resumeAtMs as number);
    console.log(`resume → first processed frame ${delayMs.toFixed(0)} ms (paused camera rate 5 fps = 200 ms per frame)`);
    expect(delayMs).toBeLessThanOrEqual(200 + 60);
    await sleep(1500);
    const from = rec.detections.length;
    await sleep(1000);
    expect(rec.detections.length - from).toBeGreaterThanOrEqual(25);
    expect(rec.statuses.at(-1)).toMatchObject({ state: 'active', resolution: { width, height } });
  });

  maybe(controls)('settings from the hub apply without a reload (marker size, edge band)', async () => {
    const admin = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
    await new Promise((resolve, reject) => {
      admin.once('open', resolve);
      admin.once('error', reject);
    });
    const send = (m: unknown) => admin.send(JSON.stringify(m));
    send({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token: hub.adminToken });
    // the same printed pattern at twice the size: the detector still finds it, and every distance doubles
    send({ type: 'setSettings', handoff: { edgeThreshold: 0.25 }, detector: { outerDiameterM: 0.244, innerDiameterM: 0.1 } });
    await until('the camera applies the settings', async () => (await hooks(page)).settings.detector.outerDiameterM === 0.244);
    await sleep(300);
    const from = rec.detections.length;
    await sleep(500);
    const zs = rec.detections.slice(from).flatMap((d) => d.msg.targets.map((t) => t.positionCam?.[2] ?? NaN));
    expect(zs.length).toBeGreaterThan(20);
    expect(zs.every((z) => z > 2.9 && z < 3.3)).toBe(true); // truth 1.5-1.6 m at 0.122 m
    expect((await hooks(page)).settings.handoff.edgeThreshold).toBe(0.25);
    send({ type: 'setSettings', handoff: { edgeThreshold: 0.15 }, detector: { outerDiameterM: 0.122, innerDiameterM: 0.05 } });
    await until('settings restored', async () => (await hooks(page)).settings.detector.outerDiameterM === 0.122);
    admin.close();
  });

  maybe(controls)('an imported calibration is used for the pose and uploaded to the hub', async () => {
    const importCalibration = async (fx: number) => {
      const cal = { ...camera, fx, fy: fx, rms: 0.05, views: 15, createdAt: new Date().toISOString() };
      await page.setInputFiles('#cal-file', { name: 'cal.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(cal)) });
      await until('the calibration is in use', async () => !(await hooks(page)).uncalibrated);
      await sleep(300);
    };
    // a focal length 10 % longer puts every marker 10 % farther away
    await importCalibration(camera.fx * 1.1);
    const from = rec.detections.length;
    await sleep(500);
    const ratios = rec.detections.slice(from).flatMap((d) => d.msg.targets.map((t) => (t.positionCam?.[2] ?? NaN) / 1.55));
    expect(median(ratios)).toBeGreaterThan(1.05);
    expect(median(ratios)).toBeLessThan(1.15);
    await importCalibration(camera.fx);
    const deviceId = await page.evaluate(() => (globalThis as unknown as { __roundel: { deviceId: string } }).__roundel.deviceId);
    const stored = await until(
      'the hub stores the upload',
      async () => {
        const cfg = (await getJson(`${hub.url}/api/config?token=${hub.adminToken}`, hub.caCert)) as {
          calibrations?: Record<string, Record<string, { fx: number }>>;
        };
        return cfg.calibrations?.[deviceId]?.[`${width}x${height}`];
      },
      5000,
    );
    expect((stored as { fx: number }).fx).toBeCloseTo(camera.fx, 6);
  });

  maybe(controls)('survives a hub restart without reloading the page', async () => {
    await page.evaluate(() => ((globalThis as unknown as { __marker: number }).__marker = 42));
    const port = hub.port;
    await hub.close();
    await until('the page notices', async () => (await hooks(page)).connection !== 'open');
    rec.detections.length = 0;
    hub = await startHub(dataDir, rec, port);
    await until('detections at the restarted hub', () => rec.detections.length > 10, 20_000);
    expect(await page.evaluate(() => (globalThis as unknown as { __marker?: number }).__marker)).toBe(42);
    expect((await hooks(page)).connection).toBe('open');
    expect(rec.detections.at(-1)?.slot).toBe('r0c1');
  });

  maybe(controls)('fallback without MediaStreamTrackProcessor (ImageBitmap → RGBA) still detects precisely', async () => {
    await page.close();
    page = await context.newPage();
    await page.goto(hub.joinUrl('r0c1', hub.url) + '&path=bitmap');
    await until('fallback detections', async () => ((await hooks(page))?.processed ?? 0) > 30, 20_000);
    const h = await hooks(page);
    expect(h.capture?.path).toBe('bitmap');
    const dets = rec.detections.slice(-30).map((d) => d.msg);
    const { px } = errors(dets, truth);
    const t = h.timings.slice(-30);
    console.log(
      `fallback ${width}x${height}: median error ${median(px).toFixed(3)} px; worker median ms grab ${median(t.map((x) => x.grabMs)).toFixed(2)} detect ${median(t.map((x) => x.detectMs)).toFixed(2)}`,
    );
    expect(median(dets.map((d) => d.targets.length))).toBe(5);
    expect(median(px)).toBeLessThanOrEqual(0.1);
  });
});
