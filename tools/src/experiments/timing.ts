// Table 6.2 and Figure 6.1: frame rate by resolution (Node + wasm on rendered frames, and the camera app in Chromium on
// its fake camera), and processing time when tracking is interrupted every fourth frame.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';
import { fileURLToPath } from 'node:url';
import { createDetector, detectorWasmUrl, type Detector } from '@roundel/detector';
import { createRng, makeCamera, renderScene, Y4MWriter, type CameraModel, type ScenePlanar } from '@roundel/scene';
import { toDetected } from './node-phone.ts';

export const RESOLUTIONS: [number, number][] = [
  [400, 300],
  [640, 480],
  [800, 600],
  [1280, 720],
  [1920, 1080],
];

export interface Stat {
  mean: number;
  std: number;
  median: number;
  n: number;
}
export function stat(xs: number[]): Stat {
  const n = xs.length;
  const mean = xs.reduce((a, b) => a + b, 0) / (n || 1);
  const std = Math.sqrt(xs.reduce((a, b) => a + (b - mean) ** 2, 0) / Math.max(1, n - 1));
  const s = [...xs].sort((a, b) => a - b);
  return { mean, std, median: s[Math.floor(n / 2)] ?? NaN, n };
}

/** A floor marker seen from 1.5 m by a downward camera of the given size (60° horizontal field of view). */
function marker(cam: CameraModel, u: number, v: number, spin: number): ScenePlanar {
  const z = 1.5;
  return {
    kind: 'roundel',
    position: [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z],
    R: [Math.cos(spin), -Math.sin(spin), 0, Math.sin(spin), Math.cos(spin), 0, 0, 0, 1],
  };
}

export async function loadDetector(): Promise<Detector> {
  return createDetector(readFileSync(detectorWasmUrl));
}

export interface TimingRow {
  width: number;
  height: number;
  /** Tracked marker: frame rate and time per frame (detect + locate). */
  fps: Stat;
  msPerFrame: Stat;
  /** Marker jumping every fourth frame: the frame of the jump, the one after it, and the other two. */
  jumpMs: Stat;
  afterJumpMs: Stat;
  trackedMs: Stat;
  /** Tracking off: every frame searched from scratch. */
  searchFps: Stat;
  searchMs: Stat;
}

/**
 * Per resolution: a marker moving smoothly (tracked) — detect + locate time per frame and the frame rate it allows —
 * and the same marker jumping to a random spot on every fourth frame (tracking interrupted, as in the thesis's Fig 6.1).
 */
export async function detectorTiming(
  resolutions: [number, number][],
  frames: number,
  rounds: number,
  log: (l: string) => void,
): Promise<TimingRow[]> {
  const rows: TimingRow[] = [];
  for (const [w, h] of resolutions) {
    const cam = makeCamera(w, h);
    const rng = createRng(w * 7 + h);
    const r = (0.061 * cam.fx) / 1.5;
    const smooth: Uint8Array[] = [],
      jumpy: Uint8Array[] = [];
    let u = w * 0.3,
      v = h * 0.4,
      ju = u,
      jv = v;
    for (let i = 0; i < frames; i++) {
      u += w * 0.004;
      v += h * 0.002;
      smooth.push(renderScene({ camera: cam, objects: [marker(cam, u, v, i * 0.02)], noiseSigma: 1.5, seed: i + 1 }).luma);
      // drifts like the smooth one, but every fourth frame it is somewhere else entirely
      if (i % 4 === 0) {
        ju = rng.uniform(r * 2, w * 0.8);
        jv = rng.uniform(r * 2, h * 0.8);
      } else {
        ju += w * 0.004;
        jv += h * 0.002;
      }
      jumpy.push(renderScene({ camera: cam, objects: [marker(cam, ju, jv, i * 0.02)], noiseSigma: 1.5, seed: 1000 + i }).luma);
    }
    const det = await loadDetector();
    const time = (seq: Uint8Array[], record: (i: number, ms: number) => void) => {
      det.reset();
      for (let k = 0; k < rounds; k++)
        for (let i = 0; i < seq.length; i++) {
          const t0 = performance.now();
          const res = det.detect(seq[i], w, h);
          toDetected(res.targets, cam, 0.122, 0.05);
          const ms = performance.now() - t0;
          if (k > 0 || i > 2) record(i, ms);
        }
    };
    const all: number[] = [],
      tracked: number[] = [],
      jump: number[] = [],
      after: number[] = [],
      search: number[] = [];
    time(smooth, (_i, ms) => all.push(ms));
    time(jumpy, (i, ms) => (i % 4 === 0 ? jump : i % 4 === 1 ? after : tracked).push(ms));
    det.setOptions({ track: false });
    time(smooth, (_i, ms) => search.push(ms));
    det.setOptions({ track: true });
    const row = {
      width: w,
      height: h,
      fps: stat(all.map((ms) => 1000 / ms)),
      msPerFrame: stat(all),
      trackedMs: stat(tracked),
      jumpMs: stat(jump),
      afterJumpMs: stat(after),
      searchFps: stat(search.map((ms) => 1000 / ms)),
      searchMs: stat(search),
    };
    rows.push(row);
    log(
      `detector ${w}×${h}: ${row.msPerFrame.median.toFixed(2)} ms/frame median (${row.fps.mean.toFixed(0)} ± ${row.fps.std.toFixed(0)} fps), searched ${row.searchMs.median.toFixed(2)} ms; interrupted: jump frame ${row.jumpMs.mean.toFixed(2)} ± ${row.jumpMs.std.toFixed(2)} ms, next ${row.afterJumpMs.mean.toFixed(2)} ms, others ${row.trackedMs.mean.toFixed(2)} ms`,
    );
  }
  return rows;
}

// ---------------------------------------------------------------- the camera app in Chromium

const root = fileURLToPath(new URL('../../..', import.meta.url));

function newest(dir: string): number {
  let t = 0;
  for (const e of readdirSync(dir, { withFileTypes: true })) {
    if (['node_modules', 'dist', 'build'].includes(e.name) || e.name.startsWith('.')) continue;
    const p = join(dir, e.name);
    t = Math.max(t, e.isDirectory() ? newest(p) : statSync(p).mtimeMs);
  }
  return t;
}

/** Builds the camera app when its dist is missing or older than its sources (the wasm is built by the npm script). */
export function ensureCameraApp(): void {
  const index = join(root, 'apps', 'camera', 'dist', 'index.html');
  const wasm = readFileSync(detectorWasmUrl);
  const assets = join(root, 'apps', 'camera', 'dist', 'assets');
  const fresh =
    existsSync(index) &&
    statSync(index).mtimeMs >
      Math.max(
        newest(join(root, 'apps', 'camera')),
        ...['protocol', 'geometry', 'detector'].map((p) => newest(join(root, 'packages', p))),
      ) &&
    readdirSync(assets).some((f) => f.endsWith('.wasm') && readFileSync(join(assets, f)).equals(wasm));
  if (!fresh) execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/camera'], { cwd: root, stdio: 'ignore' });
}

export interface BrowserRow {
  width: number;
  height: number;
  fps: number;
  msPerFrame: Stat;
  framesRead: number;
  processed: number;
}

/**
 * The camera app end to end at each resolution: Chromium's fake camera plays a 30 fps video of a moving marker, the app
 * detects in its worker and sends to the real hub. fps = frames processed per second; ms = the worker's time per frame.
 */
export async function browserFps(
  resolutions: [number, number][],
  workDir: string,
  measureS: number,
  log: (l: string) => void,
): Promise<BrowserRow[]> {
  const { chromium } = await import('playwright-core');
  const { createHub, createLogger } = await import('@roundel/server');
  const WebSocket = (await import('ws')).default;
  const { PROTOCOL_VERSION } = await import('@roundel/protocol');
  ensureCameraApp();
  const rows: BrowserRow[] = [];
  const hub = await createHub({ port: 0, host: '127.0.0.1', dataDir: join(workDir, 'hub-fps'), logger: createLogger('error') });
  const admin = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
  await new Promise((r, j) => {
    admin.once('open', r);
    admin.once('error', j);
  });
  admin.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token: hub.adminToken }));
  try {
    for (const [w, h] of resolutions) {
      admin.send(JSON.stringify({ type: 'setSettings', detector: { idealWidth: w, idealHeight: h, maxFps: 30 } }));
      const cam = makeCamera(w, h);
      const y4m = join(workDir, `fps-${w}x${h}.y4m`);
      if (!existsSync(y4m)) {
        const wr = new Y4MWriter(`${y4m}.part`, w, h, 30);
        for (let i = 0; i < 60; i++)
          await wr.write(
            renderScene({
              camera: cam,
              objects: [marker(cam, w * (0.3 + 0.006 * i), h * (0.4 + 0.002 * i), 0)],
              noiseSigma: 1.5,
              seed: i + 1,
            }).luma,
          );
        await wr.close();
        execFileSync('mv', [`${y4m}.part`, y4m]);
      }
      const profile = join(workDir, `profile-fps-${w}`);
      mkdirSync(profile, { recursive: true });
      const ctx = await chromium.launchPersistentContext(profile, {
        executablePath: '/usr/bin/chromium',
        headless: true,
        ignoreHTTPSErrors: true,
        viewport: { width: 480, height: 360 },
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
      try {
        const page = ctx.pages()[0] ?? (await ctx.newPage());
        await page.goto(hub.joinUrl('r0c0', hub.url));
        type H = {
          processed: number;
          counters: { framesRead: number };
          capture: { width: number; height: number } | null;
          timings: { totalMs: number }[];
        };
        const hooks = () => page.evaluate('__roundel') as Promise<H>;
        const end = Date.now() + 30_000;
        while (Date.now() < end && ((await hooks()).processed ?? 0) < 30) await new Promise((r) => setTimeout(r, 200));
        const a = await hooks();
        const t0 = Date.now();
        await new Promise((r) => setTimeout(r, measureS * 1000));
        const b = await hooks();
        const s = (Date.now() - t0) / 1000;
        const n = b.processed - a.processed;
        const row = {
          width: b.capture?.width ?? w,
          height: b.capture?.height ?? h,
          fps: n / s,
          msPerFrame: stat(b.timings.slice(-Math.max(1, n)).map((t) => t.totalMs)),
          framesRead: b.counters.framesRead - a.counters.framesRead,
          processed: n,
        };
        rows.push(row);
        log(
          `browser ${row.width}×${row.height}: ${row.fps.toFixed(1)} fps processed (${(row.framesRead / s).toFixed(1)} read), worker ${row.msPerFrame.median.toFixed(2)} ms/frame`,
        );
      } finally {
        await ctx.close();
      }
    }
  } finally {
    admin.close();
    await hub.close();
  }
  return rows;
}
