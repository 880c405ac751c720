// One end-to-end run: the real hub on port 0, the phones (e2e-phones.ts), a dashboard page, a robot client recording
// every pose, and an admin socket that drives automatic registration; the phones' videos restarted together.
//
// Time: each Chromium plays its file from frame 0 whenever the page opens the camera, and drops behind when its file
// player is late (it never catches up). The harness restarts every phone's video at once (a hub settings change) until
// their scene times agree within 35 ms, and maps every pose to the scene time of the frames it came from (the chroma
// stamp); what is left of the drift shows up as disagreement between cameras in the overlaps and is reported.
import { mkdirSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { chromium, type Browser, type Page } from 'playwright-core';
import WebSocket from 'ws';
import type { HandoffEvent, Pose, RegistrationMessage } from '@roundel/protocol';
import { fromWebSocketCtor, RoundelClient } from '@roundel/client';
import { renderMultiCamScene, type MultiCamScene, type RenderedScene } from '@roundel/scene';
import { CHROMIUM_ARGS, sleep, until } from './browser-helpers.ts';
import { connectDashboard, startHub, type Msg, type TestClient, type TestHub } from './hub-helpers.ts';
import { CHROMIUM, launchPhone, type Phone, type PhoneFrame } from './e2e-phones.ts';

// ---------------------------------------------------------------- the run

export interface RobotPose {
  pose: Pose;
  receivedEpochMs: number;
}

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
  const r = await admin.next(
    (x) => (x.type === 'ack' && x.requestId === requestId) || (x.type === 'error' && x.ref === m.type),
    timeoutMs,
    from,
  );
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
  log(
    `scene ${scene.name}: ${scene.rig.cameras.length} cameras × ${scene.frames} frames at ${scene.fps} fps, ${rendered.cached ? 'cached' : `rendered in ${((Date.now() - t0) / 1000).toFixed(1)} s (${rendered.framesRendered} frames ray-cast)`}`,
  );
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
    url: hub.wsUrl,
    token: hub.readToken,
    role: 'robot',
    name: 'e2e robot',
    targets: 'all',
    streams: ['poses'],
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
  for (const p of phones)
    await until(
      `${p.slot} capturing and connected`,
      async () => {
        const h = await p.hooks<{ connection: string; processed: number; slot: string | null }>();
        return h.connection === 'open' && h.processed > 5 && h.slot === p.slot;
      },
      60_000,
      250,
    );
  log(`hub, ${phones.length} phones, dashboard and robot up in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  const run: E2ERun = {
    scene,
    rendered,
    hub,
    admin,
    robot,
    poses,
    events,
    registrations,
    phones,
    dashboard,
    dashboardBrowser,
    gen: {},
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
      const why = await Promise.all(
        late.map(
          async (p) =>
            `${p.slot}: ${JSON.stringify(await p.page.evaluate(`({ connection: __roundel.connection, capture: __roundel.capture, errors: __roundel.errors.slice(-5), gum: __gum, stamps: __stamps.length, stampErrors: __stampErrors.slice(0, 3), settingsFps: __roundel.settings.detector.maxFps })`).catch((e: unknown) => String(e)))}`,
        ),
      );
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
export function sceneNowMs(run: E2ERun, t: number): Record<string, number> {
  return Object.fromEntries(
    run.phones.map((p) => {
      const f = p.frameAt(t, run.gen[p.slot]);
      return [p.slot, f ? (f.index / run.scene.fps) * 1000 + (t - f.captureEpochMs) : NaN];
    }),
  );
}

/** Polls every phone's stamps until each has shown scene frame `frame` (in its current generation). */
export async function waitForFrame(run: E2ERun, frame: number, timeoutMs: number): Promise<void> {
  await until(
    `every phone at scene frame ${frame}`,
    async () => {
      for (const p of run.phones) await p.pull();
      return run.phones.every((p) => p.frames.some((f) => f.gen === run.gen[p.slot] && f.index >= frame));
    },
    timeoutMs,
    200,
  );
}
