// Multi-phone end-to-end harness: the real hub on port 0, one Chromium per simulated phone (own profile, own fake-camera
// .y4m, own slot's join URL), a dashboard page, a robot client recording every pose, and an admin socket that drives
// automatic registration. Each phone page gets a passive frame-stamp reader (a clone of the camera track) so every
// frame's capture time is known together with the scene frame it shows.
//
// World frame: the hub's world is the origin camera's (r0c0) floor frame — x along its image u, y along its image −v,
// origin below it — placed at r0c0's nominal slot position. Its real placement error therefore moves the whole world,
// so the truth is expressed in that frame (`toOriginFrame` in @roundel/scene: rotate by −yaw₀ about the real r0c0 nadir,
// shift to the nominal position), and registrations are compared with `trueFloorPoseInOriginFrame`.
//
// Time: each Chromium plays its file from frame 0 whenever the page opens the camera, and drops behind when its file
// player is late (it never catches up). The harness restarts every phone's video at once (a hub settings change) until
// their scene times agree within 35 ms, and maps every pose to the scene time of the frames it came from (the chroma
// stamp); what is left of the drift shows up as disagreement between cameras in the overlaps and is reported.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { setPriority } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type Browser, type BrowserContext, type Page } from 'playwright-core';
import { expect } from 'vitest';
import WebSocket from 'ws';
import type { CameraInfo, HandoffEvent, Pose, RegistrationMessage } from '@roundel/protocol';
import { fromWebSocketCtor, RoundelClient } from '@roundel/client';
import {
  cameraTruth, FRAME_STAMP, phaseFrames, renderMultiCamScene, stampCellWidth, trueFloorPoseInOriginFrame,
  type MarkerTruth, type MultiCamScene, type RenderedScene, type RigCamera, type Vec2,
} from '@roundel/scene';
import { CHROMIUM_ARGS, sleep, until } from './browser-helpers.ts';
import { connectDashboard, startHub, type Msg, type TestClient, type TestHub } from './hub-helpers.ts';

export const root = fileURLToPath(new URL('..', import.meta.url));
const CHROMIUM = '/usr/bin/chromium';

/** Newest modification time under `dir` (ms), skipping node_modules, dist and build output. */
function newestMtimeMs(dir: string): number {
  let t = 0;
  for (const e of readdirSync(dir, { withFileTypes: true })) {
    if (e.name === 'node_modules' || e.name === 'dist' || e.name === 'build' || e.name.startsWith('.')) continue;
    const p = join(dir, e.name);
    t = Math.max(t, e.isDirectory() ? newestMtimeMs(p) : statSync(p).mtimeMs);
  }
  return t;
}

/** The app's assets hold exactly the detector wasm just built. */
function bundlesWasm(assets: string): boolean {
  const wasm = readFileSync(join(root, 'packages', 'detector', 'build', 'detector.wasm'));
  return existsSync(assets) && readdirSync(assets).some((f) => f.endsWith('.wasm') && readFileSync(join(assets, f)).equals(wasm));
}

/**
 * Builds what the pages need (a clean checkout has neither the wasm nor the app builds): the wasm always (it is quick
 * and the detector changes), each app only when its dist is older than its sources or the packages it bundles.
 */
export function buildApps(): void {
  execFileSync('npm', ['run', '--silent', 'build:wasm'], { cwd: root, stdio: 'ignore' });
  const packages = ['protocol', 'geometry', 'detector', 'client'].map((p) => newestMtimeMs(join(root, 'packages', p)));
  for (const app of ['camera', 'dashboard']) {
    const index = join(root, 'apps', app, 'dist', 'index.html');
    const built = existsSync(index) ? statSync(index).mtimeMs : 0;
    const upToDate = built > Math.max(newestMtimeMs(join(root, 'apps', app)), ...packages) && (app !== 'camera' || bundlesWasm(join(root, 'apps', app, 'dist', 'assets')));
    if (upToDate) continue;
    execFileSync('npm', ['run', '--silent', 'build', '-w', `@roundel/${app}`], { cwd: root, stdio: 'ignore' });
  }
}

// ---------------------------------------------------------------- page-side frame-stamp reader

/**
 * Wraps getUserMedia: the returned camera track is cloned and the clone read on the page with a
 * MediaStreamTrackProcessor; each frame's chroma stamp (scene frame index), VideoFrame timestamp (µs, Chromium's
 * capture clock) and arrival time (performance.now()) are kept in `__stamps`. The clone stops with the app's track. The
 * clone has its own frame-rate constraints, so it sees every frame even while the app runs its track at 5 fps (paused).
 */
function stampReaderScript(): string {
  const cells = FRAME_STAMP.bits, row = FRAME_STAMP.sampleRow;
  return `(() => {
  const w = window; w.__stamps = []; w.__stampErrors = []; w.__gum = 0;
  const md = navigator.mediaDevices; if (!md || !md.getUserMedia) return;
  const orig = md.getUserMedia.bind(md);
  const check = (i) => ((i & 0xff) ^ ((i >> 8) & 0xff) ^ 0xa5) & 0xff;
  md.getUserMedia = async (c) => {
    const s = await orig(c);
    const gen = ++w.__gum;
    const track = s.getVideoTracks()[0];
    if (!track || !w.MediaStreamTrackProcessor) return s;
    const clone = track.clone();
    const stop = track.stop.bind(track);
    track.stop = () => { clone.stop(); stop(); };
    const reader = new w.MediaStreamTrackProcessor({ track: clone, maxBufferSize: 8 }).readable.getReader();
    (async () => {
      let buf = new Uint8Array(0);
      for (;;) {
        let f;
        try { const r = await reader.read(); if (r.done) break; f = r.value; } catch (e) { w.__stampErrors.push(String(e)); break; }
        const at = performance.now();
        try {
          const rect = { x: 0, y: 0, width: f.visibleRect.width, height: 8 };
          const n = f.allocationSize({ rect }); if (buf.length < n) buf = new Uint8Array(n);
          const layout = await f.copyTo(buf, { rect });
          const cw = Math.floor((f.visibleRect.width / 2) / ${cells});
          const u = layout[1]; let bits = 0;
          for (let b = 0; b < ${cells}; b++) if (buf[u.offset + u.stride * ${row} + b * cw + (cw >> 1)] > 128) bits |= 1 << b;
          const idx = bits & 0xffff;
          w.__stamps.push([f.timestamp, (bits >>> 16) === check(idx) ? idx : -1, at, gen]);
        } catch (e) { w.__stampErrors.push(String(e)); }
        f.close();
      }
    })();
    return s;
  };
})()`;
}

// ---------------------------------------------------------------- phones

export interface PhoneFrame { index: number; captureEpochMs: number; gen: number }

export class Phone {
  /** Frames seen by the stamp reader, oldest first, with their capture time on the epoch clock. */
  frames: PhoneFrame[] = [];
  private offsetMs = Infinity;
  private origin = 0;
  private pulled = 0;
  stampErrors: string[] = [];
  constructor(readonly slot: string, readonly context: BrowserContext, readonly page: Page, readonly profileDir: string) {}

  /** Pulls new stamps from the page; VideoFrame timestamps (capture clock) are mapped to the epoch by their smallest arrival delay. */
  async pull(): Promise<void> {
    const r = (await this.page.evaluate(`({ s: __stamps.slice(${this.pulled}), o: performance.timeOrigin, e: __stampErrors.slice(0, 5) })`)) as { s: [number, number, number, number][]; o: number; e: string[] };
    this.origin = r.o;
    this.stampErrors = r.e;
    this.pulled += r.s.length;
    let changed = false;
    for (const [ts, , at] of r.s) if (at - ts / 1000 < this.offsetMs) { this.offsetMs = at - ts / 1000; changed = true; }
    const conv = (ts: number) => this.origin + ts / 1000 + this.offsetMs;
    if (changed) for (const f of this.frames) f.captureEpochMs = conv((f as PhoneFrame & { ts: number }).ts);
    for (const [ts, index, , gen] of r.s) if (index >= 0) this.frames.push(Object.assign({ index, captureEpochMs: conv(ts), gen }, { ts }));
  }

  /** Frames of the current capture generation (since the last getUserMedia). */
  currentGen(): PhoneFrame[] {
    const g = this.frames.at(-1)?.gen;
    return this.frames.filter((f) => f.gen === g);
  }

  /** The frame this phone was processing at epoch time `t` (the newest captured up to 5 ms after it), or null. */
  frameAt(tEpochMs: number, gen?: number): PhoneFrame | null {
    let lo = 0, hi = this.frames.length - 1, best = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (this.frames[mid].captureEpochMs <= tEpochMs + 5) { best = mid; lo = mid + 1; } else hi = mid - 1;
    }
    if (best < 0) return null;
    const f = this.frames[best];
    return gen === undefined || f.gen === gen ? f : null;
  }

  /** Epoch capture time of scene frame `index` in generation `gen`. */
  captureOf(index: number, gen: number): number | null {
    return this.frames.find((f) => f.gen === gen && f.index === index)?.captureEpochMs ?? null;
  }

  hooks<T = Record<string, unknown>>(expr = '__roundel'): Promise<T> {
    return this.page.evaluate(expr) as Promise<T>;
  }
}

export async function launchPhone(profileDir: string, y4m: string, slot: string, joinUrl: string): Promise<Phone> {
  const context = await chromium.launchPersistentContext(profileDir, {
    executablePath: CHROMIUM, headless: true, ignoreHTTPSErrors: true, viewport: { width: 480, height: 360 },
    args: ['--use-fake-ui-for-media-stream', '--use-fake-device-for-media-stream', `--use-file-for-fake-video-capture=${y4m}`, ...CHROMIUM_ARGS],
  });
  await context.addInitScript(stampReaderScript());
  const page = context.pages()[0] ?? (await context.newPage());
  page.on('pageerror', (e) => console.error(`${slot} page error: ${e.message}`));
  await page.goto(joinUrl);
  return new Phone(slot, context, page, profileDir);
}

/** Threads of the video-capture utility process(es) of the Chromium that uses `profileDir` (Linux /proc). */
function captureThreads(profileDir: string): number[] {
  const procs: { pid: number; ppid: number; cmd: string }[] = [];
  for (const d of readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const stat = readFileSync(`/proc/${d}/stat`, 'utf8');
      procs.push({ pid: Number(d), ppid: Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]), cmd: readFileSync(`/proc/${d}/cmdline`, 'utf8') });
    } catch { /* gone */ }
  }
  const browser = procs.find((p) => p.cmd.includes(`--user-data-dir=${profileDir}\0`) && !p.cmd.includes('--type='));
  if (!browser) return [];
  const tids: number[] = [];
  for (const p of procs) {
    if (p.ppid !== browser.pid || !p.cmd.includes('video_capture')) continue;
    try { for (const t of readdirSync(`/proc/${p.pid}/task`)) tids.push(Number(t)); } catch { /* gone */ }
  }
  return tids;
}

/**
 * Chromium's fake camera reads the file on a timer and never catches up after a late tick, so on a busy machine a
 * phone's video slowly falls behind the others (its frames then show an older scene than their capture time says: its
 * lag changes while registration collects, which no constant-lag fit can explain). The file player barely uses the
 * CPU; a raised nice value for the capture process's threads and real-time scheduling (SCHED_FIFO, low priority) for
 * its file player's thread (CaptureThread) keep its frames on time, as a phone's camera hardware does. Returns the
 * threads changed and how many players run real-time (none where the OS does not allow it).
 */
export function prioritizeCapture(run: Pick<E2ERun, 'phones'>, nice = -8): { threads: number; realtime: number } {
  let threads = 0, realtime = 0;
  for (const p of run.phones)
    for (const tid of captureThreads(p.profileDir)) {
      try { setPriority(tid, nice); threads++; } catch { /* not permitted: timing stays best effort */ }
      let name = '';
      try { name = readFileSync(`/proc/${tid}/comm`, 'utf8').trim(); } catch { continue; /* gone */ }
      if (name !== 'CaptureThread') continue;
      try { execFileSync('chrt', ['-f', '-p', '2', String(tid)], { stdio: 'ignore' }); realtime++; } catch { /* no chrt or not permitted */ }
    }
  return { threads, realtime };
}

// ---------------------------------------------------------------- the run

export interface RobotPose { pose: Pose; receivedEpochMs: number }

export interface E2ERun {
  scene: MultiCamScene;
  rendered: RenderedScene;
  hub: TestHub;
  admin: TestClient;
  robot: RoundelClient;
  poses: RobotPose[];
  events: HandoffEvent[];
  registrations: RegistrationMessage[];
  phones: Phone[];
  dashboard: Page;
  dashboardBrowser: Browser;
  /** Capture generation of each phone that plays the scene from its first frame. */
  gen: Record<string, number>;
  dispose(): Promise<void>;
}

let requests = 0;
/** Sends an admin request and waits for its ack; throws with the hub's error message. */
export async function request(admin: TestClient, m: { type: string; [k: string]: unknown }, timeoutMs = 5000): Promise<void> {
  const requestId = `e2e-${++requests}`;
  const from = admin.messages.length;
  admin.send({ ...m, requestId });
  const r = await admin.next((x) => (x.type === 'ack' && x.requestId === requestId) || (x.type === 'error' && x.ref === m.type), timeoutMs, from);
  if (r.type === 'error') throw new Error(`${m.type} refused: ${String(r.code)} ${String(r.message)}`);
}

/** Sub-millisecond wall clock. */
export const nowEpochMs = () => performance.timeOrigin + performance.now();

export interface StartOptions {
  workDir: string;
  /** Scene video cache (default workDir/videos). */
  cacheDir?: string;
  log?: (line: string) => void;
}

/** Renders the scene, starts the hub, the phones, the dashboard and the robot; every phone has joined and is capturing. */
export async function startRun(scene: MultiCamScene, o: StartOptions): Promise<E2ERun> {
  const log = o.log ?? (() => {});
  const t0 = Date.now();
  const rendered = renderMultiCamScene(scene, o.cacheDir ?? join(o.workDir, 'videos'));
  log(`scene ${scene.name}: ${scene.rig.cameras.length} cameras × ${scene.frames} frames at ${scene.fps} fps, ${rendered.cached ? 'cached' : `rendered in ${((Date.now() - t0) / 1000).toFixed(1)} s (${rendered.framesRendered} frames ray-cast)`}`);
  const hub = await startHub({ dataDir: join(o.workDir, 'hub') });
  const admin = await connectDashboard(hub);
  const grid = { rows: scene.rig.rows, cols: scene.rig.cols, spacingM: scene.rig.spacingM, cameraHeightM: scene.rig.heightM };
  await request(admin, { type: 'setGrid', grid });
  // the rendered camera size and rate; the phones' uncalibrated model (60° horizontal field of view) is the rendered camera
  const m0 = scene.rig.cameras[0].model;
  await request(admin, { type: 'setSettings', detector: { idealWidth: m0.width, idealHeight: m0.height, maxFps: scene.fps } });
  const events: HandoffEvent[] = [];
  const registrations: RegistrationMessage[] = [];
  admin.ws.on('message', (d) => {
    const m = JSON.parse(String(d)) as Msg;
    if (m.type === 'event') events.push(m.event as HandoffEvent);
    if (m.type === 'registration') registrations.push(m as unknown as RegistrationMessage);
  });
  const poses: RobotPose[] = [];
  const robot = new RoundelClient({
    url: hub.wsUrl, token: hub.readToken, role: 'robot', name: 'e2e robot', targets: 'all', streams: ['poses'],
    createSocket: fromWebSocketCtor(WebSocket as never, { options: { rejectUnauthorized: false } }),
  });
  robot.on('pose', (p) => poses.push({ pose: p, receivedEpochMs: nowEpochMs() }));
  const phones: Phone[] = [];
  for (const cam of scene.rig.cameras) {
    const dir = join(o.workDir, `profile-${cam.slot}`);
    rmSync(dir, { recursive: true, force: true });
    mkdirSync(dir, { recursive: true });
    phones.push(await launchPhone(dir, rendered.videos[cam.slot].y4m, cam.slot, hub.joinUrl(cam.slot, hub.url)));
  }
  const dashboardBrowser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
  const dctx = await dashboardBrowser.newContext({ ignoreHTTPSErrors: true, viewport: { width: 1200, height: 800 } });
  const dashboard = await dctx.newPage();
  await dashboard.goto(hub.adminUrl(hub.url));
  for (const p of phones) await until(`${p.slot} capturing and connected`, async () => {
    const h = await p.hooks<{ connection: string; processed: number; slot: string | null }>();
    return h.connection === 'open' && h.processed > 5 && h.slot === p.slot;
  }, 60_000, 250);
  log(`hub, ${phones.length} phones, dashboard and robot up in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  const run: E2ERun = {
    scene, rendered, hub, admin, robot, poses, events, registrations, phones, dashboard, dashboardBrowser, gen: {},
    async dispose() {
      robot.close();
      admin.close();
      for (const p of phones) await p.context.close().catch(() => {});
      await dashboardBrowser.close().catch(() => {});
      await hub.dispose();
    },
  };
  return run;
}

/**
 * Restarts every phone's camera at once (a hub settings change makes each page reopen its camera, which restarts
 * Chromium's file playback at frame 0), so all videos run from their first frame at about the same time. Returns the
 * spread of the phones' start times, ms.
 */
export async function restartVideos(run: E2ERun, maxFps: number): Promise<number> {
  // A phone that has not reopened its camera in time is asked again with another frame rate (which restarts every
  // phone); the error after the last try says what each late page was doing.
  for (let attempt = 0; ; attempt++) {
    for (const p of run.phones) await p.pull();
    const before = Object.fromEntries(run.phones.map((p) => [p.slot, p.frames.at(-1)?.gen ?? 0]));
    run.admin.send({ type: 'setSettings', detector: { maxFps: maxFps + 2 * attempt } });
    const restarted: Record<string, PhoneFrame[]> = {};
    const end = Date.now() + 20_000;
    while (Date.now() < end && Object.keys(restarted).length < run.phones.length) {
      for (const p of run.phones) {
        if (restarted[p.slot]) continue;
        await p.pull();
        const g = p.frames.filter((f) => f.gen > before[p.slot]);
        if (g.length >= 5) restarted[p.slot] = g;
      }
      await sleep(200);
    }
    const late = run.phones.filter((p) => !restarted[p.slot]);
    if (late.length) {
      const why = await Promise.all(late.map(async (p) => `${p.slot}: ${JSON.stringify(await p.page.evaluate(`({ connection: __roundel.connection, capture: __roundel.capture, errors: __roundel.errors.slice(-5), gum: __gum, stamps: __stamps.length, stampErrors: __stampErrors.slice(0, 3), settingsFps: __roundel.settings.detector.maxFps })`).catch((e: unknown) => String(e)))}`));
      if (attempt < 2) {
        console.warn(`[e2e] phones did not restart their video (try ${attempt + 1}): ${why.join('; ')}`);
        continue;
      }
      throw new Error(`phones did not restart their video after ${attempt + 1} tries: ${why.join('; ')}`);
    }
    const starts: number[] = [];
    for (const p of run.phones) {
      const f0 = restarted[p.slot];
      run.gen[p.slot] = f0[0].gen;
      // start of the video = capture time of frame 0 extrapolated from the first frames (frame 0 is often not delivered)
      const period = 1000 / run.scene.fps;
      starts.push(Math.min(...f0.slice(0, 5).map((f) => f.captureEpochMs - f.index * period)));
    }
    return Math.max(...starts) - Math.min(...starts);
  }
}

/** How far apart the phones' scene times are at epoch t, ms (their file playback starts and stalls independently). */
export function sceneSpreadMs(run: E2ERun, t: number): number {
  const ss = Object.values(sceneNowMs(run, t));
  return Math.max(...ss) - Math.min(...ss);
}

/** Each phone's scene time at epoch t (its last frame's, advanced by the time since), ms; NaN without a frame. */
function sceneNowMs(run: E2ERun, t: number): Record<string, number> {
  return Object.fromEntries(run.phones.map((p) => {
    const f = p.frameAt(t, run.gen[p.slot]);
    return [p.slot, f ? (f.index / run.scene.fps) * 1000 + (t - f.captureEpochMs) : NaN];
  }));
}

/** Polls every phone's stamps until each has shown scene frame `frame` (in its current generation). */
export async function waitForFrame(run: E2ERun, frame: number, timeoutMs: number): Promise<void> {
  await until(`every phone at scene frame ${frame}`, async () => {
    for (const p of run.phones) await p.pull();
    return run.phones.every((p) => p.frames.some((f) => f.gen === run.gen[p.slot] && f.index >= frame));
  }, timeoutMs, 200);
}

// ---------------------------------------------------------------- evaluation

export function percentile(xs: number[], p: number): number {
  if (!xs.length) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.max(0, Math.ceil((p / 100) * s.length) - 1))];
}

/** Scene time (s) that phone `slot` showed at epoch time t: its frame's index, extrapolated to t when `extrapolate`. */
function sceneTimeAt(run: E2ERun, slot: string, t: number, extrapolate: boolean): number | null {
  const p = run.phones.find((x) => x.slot === slot);
  const f = p?.frameAt(t, run.gen[slot]);
  if (!f) return null;
  return f.index / run.scene.fps + (extrapolate ? Math.max(0, t - f.captureEpochMs) / 1000 : 0);
}

/** World truth (hub frame) of a target at scene time s, by interpolating the per-frame truth. */
export function truthAt(run: E2ERun, sceneS: number): MarkerTruth[] {
  const f = Math.max(0, Math.min(run.rendered.truth.length - 1, sceneS * run.scene.fps));
  const i = Math.floor(f), j = Math.min(i + 1, run.rendered.truth.length - 1), w = f - i;
  return run.rendered.truth[i].map((a) => {
    const b = run.rendered.truth[j].find((x) => x.target === a.target) ?? a;
    return { ...a, hub: [a.hub[0] + w * (b.hub[0] - a.hub[0]), a.hub[1] + w * (b.hub[1] - a.hub[1])] as Vec2 };
  });
}

export interface PoseError { pose: RobotPose; sceneS: number; target: number; errorM: number; trueCaptureEpochMs: number }

/** A phone's video lag against its stamps (the scene's videoLagS), s. */
const videoLagOf = (run: E2ERun, slot: string) => run.scene.videoLagS?.[slot] ?? 0;

/**
 * World time at epoch t as the least late phone shows it (scene s): the hub corrects every camera's lag behind the least
 * late one (its video's delay against its stamps, and a file player that fell behind), so a pose at hub time t is where
 * the robot was when the least late phone's frame of t was taken.
 */
export function worldSceneS(run: E2ERun, t: number): number | null {
  let best: number | null = null;
  for (const p of run.phones) {
    const s = sceneTimeAt(run, p.slot, t, true);
    if (s !== null) best = Math.max(best ?? -Infinity, s - videoLagOf(run, p.slot));
  }
  return best;
}

/**
 * Each pose against the truth. With lags applied (scenes with videoLagS): the world time of the least late phone at the
 * pose time. Otherwise: the scene time of the frame the pose came from (one camera), or the mean of the cameras' scene
 * times extrapolated to the pose time (a fused moment). The pose is matched to the nearest target.
 */
export function poseErrors(run: E2ERun, poses: RobotPose[]): PoseError[] {
  const out: PoseError[] = [];
  const lagsApplied = !!run.scene.videoLagS;
  for (const rp of poses) {
    const p = rp.pose, t = p.timeMs ?? NaN;
    const cams = p.cameras ?? [];
    const ss = lagsApplied ? [worldSceneS(run, t)].filter((x): x is number => x !== null) : cams.map((c) => sceneTimeAt(run, c, t, cams.length > 1)).filter((x): x is number => x !== null);
    if (!ss.length) continue;
    const sceneS = ss.reduce((a, b) => a + b, 0) / ss.length;
    let best = Infinity, target = -1;
    for (const m of truthAt(run, sceneS)) {
      const e = Math.hypot(p.position[0] - m.hub[0], p.position[1] - m.hub[1]);
      if (e < best) { best = e; target = m.target; }
    }
    if (target < 0) continue;
    const caps = cams.map((c) => run.phones.find((x) => x.slot === c)?.frameAt(t, run.gen[c])?.captureEpochMs).filter((x): x is number => x !== undefined);
    out.push({ pose: rp, sceneS, target, errorM: best, trueCaptureEpochMs: caps.length ? Math.min(...caps) : t });
  }
  return out;
}

/** Largest number of consecutive scene frames without a pose of a track, within [fromMs, toMs]. */
export function largestGapFrames(run: E2ERun, poses: RobotPose[], fromMs: number, toMs: number): { frames: number; atMs: number } {
  const ts = poses.map((p) => p.pose.timeMs ?? 0).filter((t) => t >= fromMs && t <= toMs).sort((a, b) => a - b);
  const period = 1000 / run.scene.fps;
  let worst = { frames: ts.length ? 0 : Infinity, atMs: fromMs };
  const edges = [fromMs, ...ts, toMs];
  for (let i = 1; i < edges.length; i++) {
    const missed = Math.round((edges[i] - edges[i - 1]) / period) - 1;
    if (missed > worst.frames) worst = { frames: missed, atMs: edges[i - 1] };
  }
  return worst;
}

/** Registration result vs the rendered placement: per slot yaw error (deg) and position error (m). */
export function registrationErrors(run: E2ERun, accepted: RegistrationMessage): { slot: string; yawErrDeg: number; posErrM: number; renderedYawDeg: number; renderedOffsetMm: number }[] {
  return accepted.cameras.map((c) => {
    const R = c.worldFromCamera.R, t = c.worldFromCamera.t;
    const theta = Math.atan2(R[3], R[0]);
    const truth = trueFloorPoseInOriginFrame(run.scene.rig, c.slot);
    const cam = run.scene.rig.cameras.find((x) => x.slot === c.slot) as RigCamera;
    const d = Math.atan2(Math.sin(theta - truth.theta), Math.cos(theta - truth.theta));
    return {
      slot: c.slot, yawErrDeg: (d * 180) / Math.PI, posErrM: Math.hypot(t[0] - truth.tx, t[1] - truth.ty),
      renderedYawDeg: cam.error.yawDeg, renderedOffsetMm: Math.hypot(cam.error.dxM, cam.error.dyM) * 1000,
    };
  });
}

/** Per scene frame and camera: the target is wholly in view; the hand-off policy wants the camera running. */
export interface PolicyNeed { inView: boolean[]; needed: boolean[]; /** Per target index: wholly in view. */ byTarget: Record<number, boolean[]> }

/**
 * Frames the hand-off policy needs a camera to process: whenever a target is wholly in its view, while a neighbour sees
 * a target within `edgeThreshold` of their shared edge (the hold rule; both edges for a diagonal neighbour), and for
 * `pauseAfterMisses` frames after either ends (a camera pauses only after that many frames without a target).
 */
export function policyNeeds(run: E2ERun, from: number, to: number, s: { edgeThreshold: number; pauseAfterMisses: number }): Record<string, PolicyNeed> {
  const { rig } = run.scene;
  const out: Record<string, PolicyNeed> = {};
  const seen = rig.cameras.map((c) => run.rendered.truth.map((m) => cameraTruth(run.scene, c, m)));
  rig.cameras.forEach((cam, ci) => {
    const inView: boolean[] = [], needed: boolean[] = [];
    const byTarget: Record<number, boolean[]> = {};
    for (const tg of run.scene.targets.keys()) byTarget[tg] = [];
    let last = -Infinity;
    for (let f = from; f < to; f++) {
      const mine = seen[ci][f].some((t) => t.inFrame);
      for (const tg of run.scene.targets.keys()) byTarget[tg].push(seen[ci][f].some((t) => t.inFrame && t.target === tg));
      let held = false;
      rig.cameras.forEach((nb, ni) => {
        const dr = cam.row - nb.row, dc = cam.col - nb.col;
        if (ni === ci || Math.abs(dr) > 1 || Math.abs(dc) > 1) return;
        const W = nb.model.width, H = nb.model.height;
        for (const t of seen[ni][f]) {
          if (!t.inFrame) continue;
          // the centre's distance to the edge(s) facing `cam`
          const u = t.centrePx[0], v = t.centrePx[1];
          const nearX = dc === 0 || (dc > 0 ? W - 1 - u : u) < s.edgeThreshold * W;
          const nearY = dr === 0 || (dr > 0 ? H - 1 - v : v) < s.edgeThreshold * H;
          if (nearX && nearY) held = true;
        }
      });
      if (mine || held) last = f;
      inView.push(mine);
      needed.push(mine || held || f - last <= s.pauseAfterMisses);
    }
    out[cam.slot] = { inView, needed, byTarget };
  });
  return out;
}

/** Frame range of a phase. */
export { phaseFrames, stampCellWidth };

export { sleep, until };

// ---------------------------------------------------------------- the scenario: restart, wand, accept, crossing

export interface ScenarioResult {
  restartSpreadMs: number;
  accepted: RegistrationMessage;
  acceptEpochMs: number;
  crossFromMs: number;
  crossToMs: number;
  /** Crossing-phase poses (after the settle time) with their errors. */
  errors: PoseError[];
  /** Processed-frame counter samples per phone: [epoch ms, processed]. */
  counters: Record<string, [number, number][]>;
  handoff: { edgeThreshold: number; pauseAfterMisses: number };
  /** Largest spread of the phones' scene times during the crossing, ms (the fake cameras' playback drifting apart). */
  maxSpreadMs: number;
  /** Per phone: how far its video played behind the least late phone's during the crossing (median, lowest, highest), ms. */
  playbackDelayMs: Record<string, number>;
  playbackDelayRangeMs: Record<string, [number, number]>;
  /** Per phone: the hub's estimate of the same (CameraInfo.lag at the crossing's end; null: none). */
  hubLag: Record<string, { ms: number; stdMs: number } | null>;
}

/**
 * Per phone, every 500 ms in [fromMs, toMs]: how late it shows the world behind the least late phone (its stamps behind
 * the others' — file playback — plus its video's own lag), ms; and the largest spread of the phones' scene times.
 */
export function playbackDelays(run: E2ERun, fromMs: number, toMs: number): { maxSpreadMs: number; delays: Record<string, number[]> } {
  let maxSpreadMs = 0;
  const delays: Record<string, number[]> = Object.fromEntries(run.phones.map((p) => [p.slot, []]));
  for (let t = fromMs; t < toMs; t += 500) {
    maxSpreadMs = Math.max(maxSpreadMs, sceneSpreadMs(run, t));
    const now = Object.fromEntries(Object.entries(sceneNowMs(run, t)).map(([slot, s]) => [slot, s - videoLagOf(run, slot) * 1000]));
    const lead = Math.max(...Object.values(now).filter(Number.isFinite));
    for (const [slot, s] of Object.entries(now)) if (Number.isFinite(s)) delays[slot].push(lead - s);
  }
  return { maxSpreadMs, delays };
}

/** What the hub and the phones' videos did while registration collected (logged at the wand phase's end). */
function collectionReport(run: E2ERun, fromMs: number, toMs: number): string {
  const { maxSpreadMs, delays } = playbackDelays(run, fromMs, toMs);
  const st = run.hub.stats;
  const late = Object.entries(delays).map(([slot, xs]) => `${slot} ${xs.length ? `${Math.min(...xs).toFixed(0)}/${percentile(xs, 50).toFixed(0)}/${Math.max(...xs).toFixed(0)}` : '-'}`).join(', ');
  return `while collecting: phones' playback behind the least late (min/median/max) ${late} ms, scene-time spread up to ${maxSpreadMs.toFixed(0)} ms; ` +
    `hub: ${st.messagesIn} messages in, ${st.overBudgetFrames} frames over budget, ${st.implausibleFrames} implausible, errors sent ${JSON.stringify(st.errorsSent)}`;
}

/** Plays the scene once from frame 0: registration while the wand phase runs, accept at its end, then the crossing phase. */
export async function runScenario(run: E2ERun, log: (l: string) => void, o: { settleS?: number; atCrossingEnd?: () => Promise<void>; restarts?: number; maxSpreadMs?: number } = {}): Promise<ScenarioResult> {
  const { scene } = run;
  const [, wandEnd] = phaseFrames(scene, 'wand');
  const [, crossEnd] = phaseFrames(scene, 'crossing');
  // Restart all videos at once; again while the phones' scene times are far apart a second later (each page takes its
  // own time to reopen the camera, and a busy machine stalls a file player now and then).
  let spread = Infinity;
  for (let k = 0; k < (o.restarts ?? 8) && spread > (o.maxSpreadMs ?? 35); k++) {
    const start = await restartVideos(run, scene.fps + 1 + (k % 2));
    const prio = prioritizeCapture(run);
    await sleep(1200);
    for (const p of run.phones) await p.pull();
    spread = sceneSpreadMs(run, Date.now() - 100);
    log(`videos restarted together: start spread ${start.toFixed(0)} ms, scene-time spread 1 s later ${spread.toFixed(0)} ms (${prio.threads} capture threads prioritised, ${prio.realtime} file players real-time)`);
  }
  await request(run.admin, { type: 'startRegistration' });
  const collectFromMs = Date.now();
  const counters: Record<string, [number, number][]> = Object.fromEntries(run.phones.map((p) => [p.slot, []]));
  let sampling = true;
  const sampler = (async () => {
    while (sampling) {
      for (const p of run.phones) {
        const c = await p.hooks<number>('__roundel.counters.processed').catch(() => NaN);
        counters[p.slot].push([Date.now(), c]);
      }
      await sleep(250);
    }
  })();
  try {
    await waitForFrame(run, wandEnd, (scene.phases.find((x) => x.name === 'wand')!.toS + 40) * 1000);
    const last = run.registrations.at(-1);
    log(`wand phase over: ${last ? `${last.overlaps.map((x) => `${x.a}|${x.b} ${x.pairs} pairs${x.ready ? '' : ` (${x.reason})`}`).join(', ')}` : 'no progress message'}`);
    for (const p of run.phones) await p.pull();
    log(collectionReport(run, collectFromMs, Date.now()));
    const from = run.admin.messages.length;
    await request(run.admin, { type: 'acceptRegistration' });
    const acceptEpochMs = Date.now();
    const accepted = (await run.admin.next((m) => m.type === 'registration' && m.state === 'accepted', 5000, from)) as unknown as RegistrationMessage;
    await waitForFrame(run, crossEnd - 1, (scene.phases.find((x) => x.name === 'crossing')!.toS - scene.phases.find((x) => x.name === 'crossing')!.fromS + 40) * 1000);
    await o.atCrossingEnd?.();
    await sleep(300);
    for (const p of run.phones) await p.pull();
    const settleMs = (o.settleS ?? 1) * 1000;
    const crossFromMs = acceptEpochMs + settleMs;
    // end of the crossing: when the last phone showed the phase's last frame
    const crossToMs = Math.max(...run.phones.map((p) => p.captureOf(crossEnd - 1, run.gen[p.slot]) ?? -Infinity));
    if (!Number.isFinite(crossToMs)) throw new Error('no phone showed the last crossing frame');
    const errors = poseErrors(run, run.poses.filter((p) => (p.pose.timeMs ?? 0) >= crossFromMs && (p.pose.timeMs ?? 0) <= crossToMs));
    const settings = (await run.phones[0].hooks<{ edgeThreshold: number; pauseAfterMisses: number }>('__roundel.settings.handoff'));
    const { maxSpreadMs, delays } = playbackDelays(run, crossFromMs, crossToMs);
    const playbackDelayMs = Object.fromEntries(Object.entries(delays).map(([slot, xs]) => [slot, percentile(xs, 50)]));
    const playbackDelayRangeMs = Object.fromEntries(Object.entries(delays).map(([slot, xs]) => [slot, [Math.min(...xs), Math.max(...xs)] as [number, number]]));
    const cams = [...run.admin.messages].reverse().find((m) => m.type === 'cameras') as { cameras: CameraInfo[] } | undefined;
    const hubLag = Object.fromEntries(run.phones.map((p) => [p.slot, cams?.cameras.find((c) => c.slot === p.slot)?.lag ?? null]));
    return { restartSpreadMs: spread, accepted, acceptEpochMs, crossFromMs, crossToMs, errors, counters, handoff: settings, maxSpreadMs, playbackDelayMs, playbackDelayRangeMs, hubLag };
  } finally {
    sampling = false;
    await sampler;
  }
}

/** Processed-counter value at epoch t (linear between samples). */
export function countAt(samples: [number, number][], t: number): number {
  const s = samples.filter((x) => Number.isFinite(x[1]));
  if (!s.length) return NaN;
  if (t <= s[0][0]) return s[0][1];
  for (let i = 1; i < s.length; i++) if (s[i][0] >= t) return s[i - 1][1] + ((t - s[i - 1][0]) / (s[i][0] - s[i - 1][0])) * (s[i][1] - s[i - 1][1]);
  return s[s.length - 1][1];
}

/** Whether `slot` was running (not paused) at hub time t, from the hub's pause/resume events. */
export function runningAt(events: HandoffEvent[], slot: string, t: number): boolean {
  let running = true;
  for (const e of events) {
    if (e.timeMs > t) break;
    if (e.camera !== slot) continue;
    if (e.kind === 'pause') running = false;
    if (e.kind === 'resume' || e.kind === 'join') running = true;
  }
  return running;
}

export interface HandoffCheck {
  slot: string;
  /** Frames in the evaluation window; processed by the phone; wholly in view (the absolute minimum); needed by the policy. */
  frames: number; processed: number; inView: number; needed: number;
  /** Frames the policy does not need during which the hub had the camera paused (fraction). */
  pausedWhenIdle: number;
  /** Hand-offs into this camera: when the hub resumed it and when the target left the camera it came from (hub ms). */
  entries: { target: number; fromSlot: string; resumedBeforeExit: boolean; exitMs: number; marginMs: number }[];
}

/** Per phone: frames processed against the policy's minimum, pause while idle, and resume before each hand-off. */
export function handoffChecks(run: E2ERun, r: ScenarioResult): HandoffCheck[] {
  const out: HandoffCheck[] = [];
  const events = [...run.events].sort((a, b) => a.timeMs - b.timeMs);
  const [, crossEnd] = phaseFrames(run.scene, 'crossing');
  const ranges = run.phones.map((p) => [p.frameAt(r.crossFromMs, run.gen[p.slot])?.index ?? 0, Math.min(crossEnd, (p.frameAt(r.crossToMs, run.gen[p.slot])?.index ?? 0) + 1)]);
  const lo = Math.min(...ranges.map((x) => x[0])), hi = Math.max(...ranges.map((x) => x[1]));
  const needs = policyNeeds(run, lo, hi, r.handoff);
  run.phones.forEach((p, i) => {
    const [a, b] = ranges[i];
    const need = needs[p.slot];
    const slice = (xs: boolean[]) => xs.slice(a - lo, b - lo);
    const inView = slice(need.inView), needed = slice(need.needed);
    const processed = countAt(r.counters[p.slot], r.crossToMs) - countAt(r.counters[p.slot], r.crossFromMs);
    let idle = 0, idlePaused = 0;
    for (let f = a; f < b; f++) {
      if (needed[f - a]) continue;
      idle++;
      const t = p.captureOf(f, run.gen[p.slot]);
      if (t !== null && !runningAt(events, p.slot, t)) idlePaused++;
    }
    const entries: HandoffCheck['entries'] = [];
    for (const [tg, mine] of Object.entries(need.byTarget)) {
      for (let f = a + 1; f < b; f++) {
        if (!mine[f - lo] || mine[f - lo - 1]) continue;
        // target tg enters this camera's view: which neighbour had it, and when did it leave that one?
        for (const q of run.phones) {
          if (q === p) continue;
          const qv = needs[q.slot].byTarget[Number(tg)];
          if (!qv[f - lo - 1]) continue;
          let x = f - lo;
          while (x < qv.length && qv[x]) x++;
          if (x >= qv.length) continue;
          const exitMs = q.captureOf(x + lo, run.gen[q.slot]);
          if (exitMs === null) continue;
          const resumed = events.filter((e) => e.camera === p.slot && e.kind === 'resume' && e.timeMs <= exitMs).at(-1);
          const ok = runningAt(events, p.slot, exitMs);
          entries.push({ target: Number(tg), fromSlot: q.slot, resumedBeforeExit: ok, exitMs, marginMs: resumed ? exitMs - resumed.timeMs : Infinity });
        }
      }
    }
    out.push({ slot: p.slot, frames: b - a, processed, inView: inView.filter(Boolean).length, needed: needed.filter(Boolean).length, pausedWhenIdle: idle ? idlePaused / idle : NaN, entries });
  });
  return out;
}

/** The crossing's numbers as one line per item, for the console. */
export function report(run: E2ERun, r: ScenarioResult, checks: HandoffCheck[]): string[] {
  const lines: string[] = [];
  const regs = registrationErrors(run, r.accepted);
  lines.push(`registration vs rendered placement: ${regs.map((x) => `${x.slot} yaw ${x.yawErrDeg.toFixed(3)}° (placed ${x.renderedYawDeg.toFixed(2)}°), position ${(x.posErrM * 1000).toFixed(2)} mm (placed ${x.renderedOffsetMm.toFixed(1)} mm off)`).join('; ')}`);
  const e = r.errors.map((x) => x.errorM * 1000);
  lines.push(`world error after registration, ${e.length} poses: median ${percentile(e, 50).toFixed(2)} mm, p95 ${percentile(e, 95).toFixed(2)} mm, p99 ${percentile(e, 99).toFixed(2)} mm, max ${Math.max(...e).toFixed(2)} mm`);
  lines.push(`world error under each camera (median / p99): ${Object.entries(worldErrorBySlot(r, run.phones.map((p) => p.slot))).map(([slot, x]) => `${slot} ${(x.median * 1000).toFixed(2)} / ${(x.p99 * 1000).toFixed(2)} mm (${x.n})`).join(', ')}`);
  lines.push(`registration accepted: ${r.accepted.cameras.map((c) => `${c.slot} Δyaw ${c.deltaYawDeg.toFixed(2)}° Δ ${(Math.hypot(c.deltaM[0], c.deltaM[1]) * 1000).toFixed(1)} mm`).join(', ')}; passes seen: ${r.accepted.overlaps.map((o) => `${o.a}|${o.b} ${o.pairs}`).join(', ')}`);
  const worst = [...r.errors].sort((a, b) => b.errorM - a.errorM).slice(0, 6);
  lines.push(`largest world errors: ${worst.map((x) => `${(x.errorM * 1000).toFixed(1)} mm at +${(((x.pose.pose.timeMs ?? 0) - r.crossFromMs) / 1000).toFixed(2)} s (${(x.pose.pose.cameras ?? []).join('+')}, ${Math.hypot(x.pose.pose.velocity?.[0] ?? 0, x.pose.pose.velocity?.[1] ?? 0).toFixed(2)} m/s)`).join('; ')}`);
  if (worst[0] && worst[0].errorM > 0.01) {
    const tw = worst[0].pose.pose.timeMs ?? 0;
    const near = r.errors.filter((x) => x.target === worst[0].target && Math.abs((x.pose.pose.timeMs ?? 0) - tw) <= 500).sort((a, b) => (a.pose.pose.timeMs ?? 0) - (b.pose.pose.timeMs ?? 0));
    lines.push(`  around it: ${near.map((x) => `${(((x.pose.pose.timeMs ?? 0) - tw)).toFixed(0)} ms ${(x.pose.pose.cameras ?? []).join('+')} ${(x.errorM * 1000).toFixed(1)} mm (latency ${(x.pose.receivedEpochMs - (x.pose.pose.timeMs ?? 0)).toFixed(0)} ms)`).join(', ')}`);
    const ev = run.events.filter((e) => Math.abs(e.timeMs - tw) < 1000).map((e) => `${(e.timeMs - tw).toFixed(0)} ms ${e.kind} ${e.camera}`);
    lines.push(`  events around it: ${ev.join(', ') || 'none'}`);
  }
  const targets = [...new Set(r.errors.map((x) => x.target))].sort();
  for (const t of targets) {
    const ps = r.errors.filter((x) => x.target === t);
    const g = largestGapFrames(run, ps.map((x) => x.pose), r.crossFromMs, r.crossToMs);
    lines.push(`target ${t}: ${ps.length} poses, track ids ${[...new Set(ps.map((x) => x.pose.pose.targetId))].join(',')}, largest gap ${g.frames} frames at +${((g.atMs - r.crossFromMs) / 1000).toFixed(2)} s`);
    if (g.frames > 2) {
      const near = run.events.filter((e) => Math.abs(e.timeMs - g.atMs) < 2000).map((e) => `${((e.timeMs - r.crossFromMs) / 1000).toFixed(2)} ${e.kind} ${e.camera} (${e.reason})`);
      const sc = sceneTimeAt(run, run.phones[0].slot, g.atMs, true) ?? 0;
      const where = run.scene.rig.cameras.filter((c) => cameraTruth(run.scene, c, truthAt(run, sc)).some((x) => x.target === t && x.inFrame)).map((c) => c.slot);
      lines.push(`  around that gap (target in view of ${where.join(', ') || 'none'} at scene ${sc.toFixed(2)} s): ${near.join('; ')}`);
    }
  }
  const ids = new Map<string, [number, number, number]>();
  for (const x of r.errors) {
    const t = x.pose.pose.timeMs ?? 0, id = x.pose.pose.targetId, v = ids.get(id);
    ids.set(id, v ? [Math.min(v[0], t), Math.max(v[1], t), v[2] + 1] : [t, t, 1]);
  }
  lines.push(`track ids: ${[...ids].map(([id, [a, b, n]]) => `${id} ${n} poses from +${((a - r.crossFromMs) / 1000).toFixed(2)} s to +${((b - r.crossFromMs) / 1000).toFixed(2)} s`).join('; ')}`);
  const desync = (t: number) => sceneSpreadMs(run, t);
  lines.push(`scene-time spread between the phones (their video playback drifts apart): ${[r.acceptEpochMs - 20_000, r.acceptEpochMs - 5000, r.crossFromMs, (r.crossFromMs + r.crossToMs) / 2, r.crossToMs - 500].map((t) => desync(t).toFixed(0)).join(', ')} ms (wand … crossing end)`);
  lines.push(`frames late behind the least late phone, hub's estimate (from the overlaps) vs measured (video playback, median over the crossing): ${run.phones.map((p) => {
    const h = r.hubLag[p.slot];
    const range = r.playbackDelayRangeMs[p.slot];
    return `${p.slot} ${h ? `${h.ms.toFixed(0)} ± ${h.stdMs.toFixed(1)}` : 'none'} vs ${(r.playbackDelayMs[p.slot] ?? NaN).toFixed(0)} (${range ? `${range[0].toFixed(0)}–${range[1].toFixed(0)}` : '-'}) ms`;
  }).join(', ')}`);
  const lat = r.errors.map((x) => x.pose.receivedEpochMs - (x.pose.pose.timeMs ?? NaN));
  const latTrue = r.errors.map((x) => x.pose.receivedEpochMs - x.trueCaptureEpochMs);
  lines.push(`capture → robot latency (loopback): p50 ${percentile(lat, 50).toFixed(1)} ms, p99 ${percentile(lat, 99).toFixed(1)} ms from the reported capture times; ` +
    `p50 ${percentile(latTrue, 50).toFixed(1)} ms, p99 ${percentile(latTrue, 99).toFixed(1)} ms from the frames' own capture timestamps`);
  for (const c of checks) lines.push(`${c.slot}: processed ${c.processed.toFixed(0)} of ${c.frames} frames; target wholly in view ${c.inView}, policy needs ${c.needed}; paused for ${(c.pausedWhenIdle * 100).toFixed(0)}% of the frames it was not needed; ` +
    `hand-offs in: ${c.entries.map((x) => `${run.scene.targets.length > 1 ? `target ${x.target} ` : ''}from ${x.fromSlot} ${x.resumedBeforeExit ? `resumed ${Number.isFinite(x.marginMs) ? `${x.marginMs.toFixed(0)} ms` : '(never paused)'} before the target left it` : 'NOT running when the target left it'}`).join(', ') || 'none'}`);
  return lines;
}

// ---------------------------------------------------------------- what both end-to-end suites do and check

/**
 * A suite's beforeAll: builds the apps, starts the run (handed to onRun at once, so afterAll can dispose of it even
 * when the scenario fails), plays the scenario and logs its report.
 */
export async function setUpScenario(scene: MultiCamScene, o: { workDir: string; log: (l: string) => void; onRun: (run: E2ERun) => void; atCrossingEnd?: (run: E2ERun) => Promise<void> }): Promise<{ result: ScenarioResult; checks: HandoffCheck[] }> {
  const t0 = Date.now();
  buildApps();
  o.log(`apps built in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  const run = await startRun(scene, { workDir: o.workDir, log: o.log });
  o.onRun(run);
  const result = await runScenario(run, o.log, { atCrossingEnd: o.atCrossingEnd && (() => o.atCrossingEnd!(run)) });
  const checks = handoffChecks(run, result);
  for (const l of report(run, result, checks)) o.log(l);
  o.log(`whole run ${((Date.now() - t0) / 1000).toFixed(0)} s`);
  return { result, checks };
}

/** Registration recovered every slot's rendered placement to ≤ 0.2° and ≤ 5 mm, and the placements really were off. */
export function expectPlacementsRecovered(run: E2ERun, result: ScenarioResult, slots: string[]): void {
  const regs = registrationErrors(run, result.accepted);
  expect(regs.map((r) => r.slot).sort()).toEqual([...slots].sort());
  for (const r of regs) {
    expect(Math.abs(r.yawErrDeg), `${r.slot} yaw`).toBeLessThanOrEqual(0.2);
    expect(r.posErrM, `${r.slot} position`).toBeLessThanOrEqual(0.005);
  }
  expect(Math.max(...run.scene.rig.cameras.map((c) => Math.abs(c.error.yawDeg)))).toBeGreaterThan(0.3);
}

/** World error of the crossing's poses: median ≤ 5 mm, p99 ≤ 15 mm, over all and (`slots`) under every camera. */
export function expectWorldError(result: ScenarioResult, slots: string[] = []): void {
  const e = result.errors.map((x) => x.errorM);
  const why = `phones' videos up to ${result.maxSpreadMs.toFixed(0)} ms apart during the crossing`;
  expect(percentile(e, 50), why).toBeLessThanOrEqual(0.005);
  expect(percentile(e, 99), why).toBeLessThanOrEqual(0.015);
  for (const slot of slots) {
    const mine = result.errors.filter((x) => x.pose.pose.cameras?.includes(slot)).map((x) => x.errorM);
    expect(mine.length, `${slot}: poses`).toBeGreaterThan(10);
    expect(percentile(mine, 50), `${slot}: median (${why})`).toBeLessThanOrEqual(0.005);
    expect(percentile(mine, 99), `${slot}: p99 (${why})`).toBeLessThanOrEqual(0.015);
  }
}

/** World error per camera (poses it took part in): median and p99, m. */
export function worldErrorBySlot(result: ScenarioResult, slots: string[]): Record<string, { n: number; median: number; p99: number }> {
  return Object.fromEntries(slots.map((slot) => {
    const mine = result.errors.filter((x) => x.pose.pose.cameras?.includes(slot)).map((x) => x.errorM);
    return [slot, { n: mine.length, median: percentile(mine, 50), p99: percentile(mine, 99) }];
  }));
}

/**
 * The hub's lag of each phone behind the least late one (CameraInfo.lag, from the overlaps) matches how far its video
 * played behind during the crossing: within 20 ms of the range it took (a file player can fall further behind midway).
 */
export function expectLagsMeasured(result: ScenarioResult, withinMs = 20): void {
  for (const [slot, [lo, hi]] of Object.entries(result.playbackDelayRangeMs)) {
    const hub = result.hubLag[slot];
    expect(hub, `${slot}: the hub has a lag estimate`).not.toBeNull();
    const off = hub!.ms < lo ? lo - hub!.ms : hub!.ms > hi ? hub!.ms - hi : 0;
    expect(off, `${slot}: hub ${hub!.ms.toFixed(1)} ms vs video ${lo.toFixed(0)}–${hi.toFixed(0)} ms behind`).toBeLessThanOrEqual(withinMs);
  }
}

/** Every hand-off resumed the next phone in time; each phone processed about what the policy needs and was paused while idle. */
export function expectHandoffFrames(checks: HandoffCheck[], minEntries: number): void {
  const entries = checks.flatMap((c) => c.entries);
  expect(entries.length).toBeGreaterThanOrEqual(minEntries);
  for (const e of entries) expect(e.resumedBeforeExit, `resumed before target ${e.target} left ${e.fromSlot}`).toBe(true);
  for (const c of checks) {
    // never fewer frames than the target spends wholly in view (a few may be lost to the busy machine)...
    expect(c.processed, `${c.slot} processed`).toBeGreaterThanOrEqual(0.85 * c.inView);
    // ...and not many more than the policy needs (a pause or resume takes a frame or two to arrive)
    expect(c.processed, `${c.slot} processed`).toBeLessThanOrEqual(1.1 * c.needed + 30);
    if (c.frames - c.needed >= 30) expect(c.pausedWhenIdle, `${c.slot} paused while idle`).toBeGreaterThanOrEqual(0.75);
  }
}
