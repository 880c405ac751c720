// The dashboard end to end: the built app in Debian's Chromium against the real hub, fed by simulated cameras over
// real sockets (server/src/sim). Checks what is drawn (hook positions and canvas pixels), not only the DOM.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import https from 'node:https';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { McapStreamReader } from '@mcap/core';
import jsQR from 'jsqr';
import { chromium, type Browser, type Page } from 'playwright-core';
import { PNG } from 'pngjs';
import WebSocket from 'ws';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { defaultCameraModel } from '@roundel/geometry';
import { PROTOCOL_VERSION, type Pose } from '@roundel/protocol';
import { createHub, createLogger, type Hub } from '@roundel/server';
import { randomWalkPath, SimWorld, stillPath, waypointsPath } from '@roundel/server/sim';
import { sleep, until, CHROMIUM_ARGS } from './browser-helpers.ts';
import { connectClient, SimFleet } from './sim-fleet.ts';

const root = fileURLToPath(new URL('..', import.meta.url));
const ADMIN = 'dashboard-e2e-admin-token-0123456789';
// The sim cameras (640 × 480) send no calibration, so the dashboard draws them with the default lens: their footprint
// at 2 m is 2 m · (w/2)/f by 2 m · (h/2)/f either side of the centre.
const DEFAULT_LENS = defaultCameraModel(640, 480);
const HALF_W_M = (2 * 320) / DEFAULT_LENS.fx,
  HALF_H_M = (2 * 240) / DEFAULT_LENS.fy;
const SPACING: [number, number] = [2.2, 1.6];

function get(
  url: string,
): Promise<{ status: number; body: string; bytes: Buffer; headers: Record<string, string | string[] | undefined> }> {
  return new Promise((resolve, reject) => {
    https
      .get(url, { rejectUnauthorized: false, family: 4 }, (res) => {
        const chunks: Buffer[] = [];
        res.on('data', (c: Buffer) => chunks.push(c));
        res.on('end', () => {
          const bytes = Buffer.concat(chunks);
          resolve({ status: res.statusCode ?? 0, body: bytes.toString('utf8'), bytes, headers: res.headers });
        });
      })
      .on('error', reject);
  });
}

/** Decodes the QR code drawn by an <svg> on the page. */
async function decodeQr(svg: ReturnType<Page['locator']>): Promise<string> {
  const png = PNG.sync.read(await svg.screenshot());
  const code = jsQR(new Uint8ClampedArray(png.data.buffer, png.data.byteOffset, png.data.length), png.width, png.height);
  expect(code, 'jsQR decodes the QR code').not.toBeNull();
  return code!.data;
}

type Rgb = [number, number, number];
type Drawn = {
  targets: Record<string, { x: number; y: number; timeMs: number }>;
  cameras: Record<string, { state: string; colour: string; centre: [number, number]; corners: [number, number][] }>;
};
interface Hooks {
  authenticated: boolean;
  gate: string | null;
  worldToScreen(x: number, y: number): [number, number];
  drawn(): Drawn;
  targets(): Record<string, { position: [number, number, number]; timeMs: number }>;
  config(): {
    slots: { slot: string; deviceId: string | null }[];
    recording: { active: boolean; path?: string };
    settings: { handoff: { edgeThreshold: number } };
  } | null;
  timeline(): { rows: string[]; events: number; spans: number };
  frameStats(): {
    frames: number;
    drawMs: { median: number; p95: number; max: number };
    intervalMs: { median: number; p95: number; max: number };
  };
  resetFrameStats(): void;
  setContinuous(on: boolean): void;
  fit(): void;
  pixelAt(x: number, y: number, r?: number): Rgb;
  palette: { states: Record<string, string>; target: string; background: string; fillAlpha: number };
  banners: { key: string; level: string; text: string }[];
  cameras(): {
    deviceId: string;
    slot: string | null;
    worldFromCamera: { t: number[] } | null;
    clock?: { offsetMs: number; rttMs: number | null; driftMsPerMin: number | null; samples: number };
  }[];
  noPrintDialog?: boolean;
  printSheetReady?: boolean;
}
const H = 'globalThis.__roundelDashboard';
const call = <T>(page: Page, expr: string): Promise<T> => page.evaluate(`(() => { const h = ${H}; return ${expr}; })()`) as Promise<T>;

const rgb = (hex: string): Rgb => {
  const n = parseInt(hex.slice(1), 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
};
const blend = (bg: Rgb, c: Rgb, a: number): Rgb => [0, 1, 2].map((k) => bg[k] * (1 - a) + c[k] * a) as Rgb;
const dist = (a: number[], b: number[]) => Math.hypot(...a.map((x, i) => x - b[i]));

// ---------------------------------------------------------------- hub, simulated cameras, robot socket, browser

const dataDir = mkdtempSync(join(tmpdir(), 'roundel-dashboard-e2e-'));
let hub: Hub;
let browser: Browser;
let page: Page;
let fleet: SimFleet;
/** The device secret the hub gave the phone "qr-check" at its first join (the QR-code test). */
let qrCheckSecret: string | undefined;
const lastPose = new Map<string, Pose>();
/** Recent poses per target by their hub time, to find exactly the estimate the page drew. */
const poseHistory = new Map<string, Map<number, Pose>>();
function remember(p: Pose, msgTimeMs: number): void {
  lastPose.set(p.targetId, p);
  let h = poseHistory.get(p.targetId);
  if (!h) poseHistory.set(p.targetId, (h = new Map()));
  h.set(p.timeMs ?? msgTimeMs, p);
  if (h.size > 300) h.delete(h.keys().next().value as number);
}
let robot: WebSocket;

// 2 × 2 grid, slot r1c1 left empty (its QR code is shown). Two still targets, one that walks from r0c0 into r1c0 after 6 s.
const STILL_A: [number, number] = [0.4, 0.3],
  STILL_B: [number, number] = [2.4, -0.2];
const WALK_FROM: [number, number] = [-0.5, -0.3],
  WALK_TO: [number, number] = [-0.5, -1.6];
/** Sim time (s) at which the walking target starts; the colour test sets it. */
let walkStartS = Infinity;
let simStartMs = 0;
const walk = waypointsPath([WALK_FROM, WALK_TO], 0.6);
const walkWhenTold = (tS: number): [number, number] | null => (tS < walkStartS ? WALK_FROM : walk(tS - walkStartS));

beforeAll(async () => {
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/dashboard'], { cwd: root, stdio: 'ignore' });
  hub = await createHub({ port: 0, host: '127.0.0.1', dataDir, adminToken: ADMIN, logger: createLogger('error') });
  fleet = new SimFleet(hub.wsUrl, ADMIN, 120_000);
  const world = new SimWorld({
    rows: 2,
    cols: 2,
    spacingM: SPACING,
    omitSlots: ['r1c1'],
    startTimeMs: Date.now() + 1000,
    targets: [{ path: stillPath(STILL_A) }, { path: stillPath(STILL_B) }, { path: walkWhenTold }],
  });
  let acked!: () => void;
  const gridSet = new Promise<void>((r) => (acked = r));
  const dash = await connectClient(hub.wsUrl, ADMIN, 'dashboard', (m) => {
    if (m.type === 'ack' && m.ref === 'setGrid') acked();
  });
  dash.send(JSON.stringify({ type: 'setGrid', requestId: 'g', grid: world.grid() }));
  await gridSet;
  dash.close();
  robot = await connectClient(hub.wsUrl, ADMIN, 'robot', (m) => {
    if (m.type === 'poses') for (const p of m.targets as Pose[]) remember(p, m.timeMs as number);
  });
  simStartMs = world.startTimeMs;
  await fleet.play(world);
  browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS });
}, 120_000);

afterAll(async () => {
  await fleet?.stop();
  robot?.close();
  await browser?.close();
  await hub?.close();
  rmSync(dataDir, { recursive: true, force: true });
});

async function openDashboard(url: string): Promise<Page> {
  const ctx = await browser.newContext({ ignoreHTTPSErrors: true, viewport: { width: 1500, height: 950 } });
  const p = await ctx.newPage();
  p.on('pageerror', (e) => console.error(`page error: ${e.message}`));
  await p.goto(url);
  return p;
}

describe('dashboard against the real hub and simulated cameras', () => {
  test('without a valid admin token the page shows only a message (no map, no config)', async () => {
    for (const [url, text] of [
      [`${hub.url}/dashboard/`, 'needs the hub'],
      [`${hub.url}/dashboard/?token=not-the-admin-token-123456`, 'did not accept'],
    ] as const) {
      const p = await openDashboard(url);
      // (not the interim "Connecting…" / "Waiting…" while the hub has not answered yet)
      await until('the gate message', async () => {
        const g = await call<string | null>(p, 'h.gate');
        return g && !/^(Connecting|Waiting)/.test(g);
      });
      expect(await p.textContent('#gate-message')).toContain(text);
      expect(await p.isVisible('#gate')).toBe(true);
      expect(await p.locator('canvas').count()).toBe(0);
      expect(await p.locator('#app, #setup, #qr-codes').count()).toBe(0);
      expect(await call<boolean>(p, 'h.authenticated')).toBe(false);
      expect(p.url()).not.toContain('token=');
      await p.context().close();
    }
  });

  test('the admin URL opens the dashboard, the token leaves the address bar and survives a reload', async () => {
    page = await openDashboard(hub.adminUrl(hub.url));
    await until('authenticated', () => call<boolean>(page, 'h.authenticated'));
    expect(page.url()).not.toContain(ADMIN);
    expect(await page.evaluate("sessionStorage.getItem('roundel.dashboard.adminToken')")).toBe(ADMIN);
    await page.reload();
    await until('authenticated after reload', () => call<boolean>(page, 'h.authenticated'));
    await until('three camera footprints', async () => Object.keys((await call<Drawn>(page, 'h.drawn()')).cameras).length === 3);
  });

  test('the map draws every camera footprint and every target where the hub puts them', async () => {
    await until('three targets drawn', async () => Object.keys((await call<Drawn>(page, 'h.drawn()')).targets).length >= 3);
    await sleep(500);
    const palette = await call<Hooks['palette']>(page, 'h.palette');
    const drawn = await call<Drawn>(page, 'h.drawn()');
    // footprints: image corners of a 640 × 480 camera with the default lens 2 m above its slot, looking down (image v = world −y)
    for (const [slot, cx, cy] of [
      ['r0c0', 0, 0],
      ['r0c1', SPACING[0], 0],
      ['r1c0', 0, -SPACING[1]],
    ] as const) {
      const want: [number, number][] = [
        [cx - HALF_W_M, cy + HALF_H_M],
        [cx + HALF_W_M, cy + HALF_H_M],
        [cx + HALF_W_M, cy - HALF_H_M],
        [cx - HALF_W_M, cy - HALF_H_M],
      ];
      const got = drawn.cameras[slot];
      expect(got, slot).toBeDefined();
      for (let k = 0; k < 4; k++) {
        const s = await call<[number, number]>(page, `h.worldToScreen(${want[k][0]}, ${want[k][1]})`);
        expect(dist(got.corners[k], s)).toBeLessThan(1);
      }
      // inside the footprint, away from labels, targets and neighbours: the state's colour over the floor
      const [ix, iy] = await call<[number, number]>(page, `h.worldToScreen(${cx - 0.7}, ${cy + (slot === 'r1c0' ? -0.6 : 0.6)})`);
      const px = await call<Rgb>(page, `h.pixelAt(${ix}, ${iy}, 3)`);
      const want2 = blend(rgb(palette.background), rgb(palette.states[got.state]), palette.fillAlpha);
      expect(dist(px, want2), `${slot} ${got.state} pixel ${px} vs ${want2}`).toBeLessThan(8);
    }
    expect(drawn.cameras.r1c1).toBeUndefined(); // empty slot: no footprint
    // targets: drawn at worldToScreen of the poses the hub published to a robot socket; the pixel there is the target colour
    const drawnNow = await call<Drawn>(page, 'h.drawn()');
    let checked = 0;
    for (const truth of [STILL_A, STILL_B]) {
      const [id] = [...lastPose].find(([, p]) => Math.hypot(p.position[0] - truth[0], p.position[1] - truth[1]) < 0.02) ?? [];
      expect(id, `a hub pose near ${truth}`).toBeDefined();
      const d = drawnNow.targets[id!];
      expect(d, `${id} drawn`).toBeDefined();
      const pose = poseHistory.get(id!)?.get(d.timeMs);
      expect(pose, `the hub published the estimate of ${id} the page drew`).toBeDefined();
      const s = await call<[number, number]>(page, `h.worldToScreen(${pose!.position[0]}, ${pose!.position[1]})`);
      expect(dist([d.x, d.y], s)).toBeLessThan(0.5);
      expect(dist(await call<Rgb>(page, `h.pixelAt(${d.x}, ${d.y}, 1)`), rgb(palette.target))).toBeLessThan(10);
      checked++;
    }
    expect(checked).toBe(2);
    // every track the hub published recently is drawn
    for (const [id, p] of lastPose) if (Date.now() - (p.timeMs ?? 0) < 500) expect(drawnNow.targets[id], id).toBeDefined();
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-map.png' });
  });

  test('a camera changes colour when the hub pauses it and again when it resumes', async () => {
    const palette = await call<Hooks['palette']>(page, 'h.palette');
    const pixel = async () => {
      const [x, y] = await call<[number, number]>(page, `h.worldToScreen(-0.7, ${-SPACING[1] - 0.6})`);
      return call<Rgb>(page, `h.pixelAt(${x}, ${y}, 3)`);
    };
    const colourOf = (state: string) => blend(rgb(palette.background), rgb(palette.states[state]), palette.fillAlpha);
    // r1c0 sees nothing at first: the hub pauses it (another camera is active)
    await until('r1c0 paused', async () => (await call<Drawn>(page, 'h.drawn()')).cameras.r1c0?.state === 'paused', 10_000);
    const paused = await pixel();
    expect(dist(paused, colourOf('paused'))).toBeLessThan(8);
    walkStartS = (Date.now() - simStartMs) / 1000;
    // the walking target approaches r0c0's bottom edge: the hub resumes r1c0
    await until('r1c0 active', async () => (await call<Drawn>(page, 'h.drawn()')).cameras.r1c0?.state === 'active', 20_000);
    await sleep(200);
    const active = await pixel();
    expect(dist(active, colourOf('active'))).toBeLessThan(8);
    expect(dist(active, paused)).toBeGreaterThan(20);
    console.log(`r1c0 footprint pixel: paused ${paused} → active ${active}`);
  }, 40_000);

  test('the wheel zooms about the pointer, a drag pans, and the drawing follows', async () => {
    const box = (await page.locator('#map').boundingBox())!;
    const at: [number, number] = [box.width * 0.3, box.height * 0.4];
    const w2s = (x: number, y: number) => call<[number, number]>(page, `h.worldToScreen(${x}, ${y})`);
    const scale = async () => (await w2s(1, 0))[0] - (await w2s(0, 0))[0];
    const s0 = await scale();
    const under = await call<[number, number]>(page, `h.screenToWorld(${at[0]}, ${at[1]})`);
    await page.mouse.move(box.x + at[0], box.y + at[1]);
    await page.mouse.wheel(0, -400);
    await until('zoomed', async () => (await scale()) > s0 * 1.3, 3000);
    expect(dist(await w2s(under[0], under[1]), at)).toBeLessThan(1); // the point under the pointer stays put
    const o0 = await w2s(0, 0);
    await page.mouse.down();
    await page.mouse.move(box.x + at[0] + 120, box.y + at[1] + 60, { steps: 4 });
    await page.mouse.up();
    const o1 = await w2s(0, 0);
    expect(dist([o1[0] - o0[0], o1[1] - o0[1]], [120, 60])).toBeLessThan(1);
    await sleep(100);
    const d = await call<Drawn>(page, 'h.drawn()');
    const c = await w2s(-HALF_W_M, HALF_H_M);
    expect(dist(d.cameras.r0c0.corners[0], c)).toBeLessThan(1);
    await call(page, 'h.fit()');
  });

  test('the QR code of the empty slot decodes to a working join URL; the printable page holds it', async () => {
    const svg = page.locator('#qr-codes figure[data-slot="r1c1"] svg');
    await svg.waitFor({ timeout: 10_000 });
    const png = PNG.sync.read(await svg.screenshot());
    const code = jsQR(new Uint8ClampedArray(png.data.buffer, png.data.byteOffset, png.data.length), png.width, png.height);
    expect(code, 'jsQR decodes the QR code').not.toBeNull();
    const url = new URL(code!.data);
    expect(url.pathname).toBe('/camera/');
    expect(url.searchParams.get('slot')).toBe('r1c1');
    expect(url.searchParams.get('token')).toBe(hub.joinToken('r1c1'));
    const res = await get(url.toString());
    expect(res.status).toBe(200);
    expect(res.body).toContain('<html');
    // the token in the QR code opens slot r1c1 for a phone
    const welcome = await new Promise<{ type: string; slot?: string }>((resolve, reject) => {
      const ws = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
      ws.on('open', () =>
        ws.send(
          JSON.stringify({
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: 'camera',
            token: url.searchParams.get('token'),
            slot: 'r1c1',
            deviceId: 'qr-check',
          }),
        ),
      );
      ws.on('message', (d) => {
        ws.close();
        resolve(JSON.parse(String(d)));
      });
      ws.on('error', reject);
    });
    expect(welcome).toMatchObject({ type: 'welcome', slot: 'r1c1' });
    // Like the camera app, the tests below keep this phone's device secret and show it in every later hello.
    qrCheckSecret = (welcome as { deviceSecret?: string }).deviceSecret;
    expect(qrCheckSecret).toBeTruthy();
    await page.evaluate(`${H}.noPrintDialog = true`);
    await page.click('#print-qr');
    await until('print sheet', () => call<boolean>(page, 'h.printSheetReady'));
    expect(await page.locator('#print-sheet figure svg').count()).toBeGreaterThanOrEqual(1);
    await page.locator('#setup').screenshot({ path: '/tmp/roundel-dashboard-setup.png' });
  });

  test('moving a camera to another slot takes effect at the hub', async () => {
    const slotsOf = async () =>
      JSON.parse((await get(`${hub.url}/api/config?token=${ADMIN}`)).body).slots as { slot: string; deviceId: string | null }[];
    // qr-check now owns r1c1 (offline); move sim-r0c1 there (the hub swaps the two), then back
    await page.selectOption('select[data-device="sim-r0c1"]', 'r1c1');
    await until('sim-r0c1 in r1c1', async () => (await slotsOf()).find((s) => s.slot === 'r1c1')?.deviceId === 'sim-r0c1');
    await until(
      'the page shows it',
      async () =>
        (await call<ReturnType<Hooks['config']>>(page, 'h.config()'))?.slots.find((s) => s.slot === 'r1c1')?.deviceId === 'sim-r0c1',
    );
    // drag its centre handle on the map back onto r0c1 (where qr-check now sits)
    await until(
      'sim-r0c1 drawn in r1c1',
      async () =>
        (await call<ReturnType<Hooks['cameras']>>(page, 'h.cameras()')).find((c) => c.deviceId === 'sim-r0c1')?.slot === 'r1c1' &&
        (await call<Drawn>(page, 'h.drawn()')).cameras.r1c1 !== undefined &&
        (await call<Drawn>(page, 'h.drawn()')).cameras.r0c1 !== undefined,
    );
    const box = (await page.locator('#map').boundingBox())!;
    const d = await call<Drawn>(page, 'h.drawn()');
    const [fx, fy] = d.cameras.r1c1.centre,
      [tx, ty] = d.cameras.r0c1.centre;
    await page.mouse.move(box.x + fx, box.y + fy);
    await page.mouse.down();
    await page.mouse.move(box.x + (fx + tx) / 2, box.y + (fy + ty) / 2, { steps: 3 });
    await page.mouse.move(box.x + tx + 5, box.y + ty + 5, { steps: 3 });
    await page.mouse.up();
    await until('map drag: sim-r0c1 back in r0c1', async () => (await slotsOf()).find((s) => s.slot === 'r0c1')?.deviceId === 'sim-r0c1');
    expect(dist((await call<Drawn>(page, 'h.drawn()')).cameras.r0c1.centre, d.cameras.r0c1.centre)).toBeLessThan(1); // the drag did not pan the map
    // HTML5 drag and drop in the slot table: r0c1's row onto r1c1's row, then back with the select
    await until(
      'table shows sim-r0c1 in r0c1',
      async () => (await page.getAttribute('#slots tr[data-slot="r0c1"]', 'data-device')) === 'sim-r0c1',
    );
    await page.dragAndDrop('#slots tr[data-slot="r0c1"] td:nth-child(2)', '#slots tr[data-slot="r1c1"] td:nth-child(1)');
    await until('table drag: sim-r0c1 in r1c1', async () => (await slotsOf()).find((s) => s.slot === 'r1c1')?.deviceId === 'sim-r0c1');
    await until(
      'select shown for the move back',
      async () => (await page.locator('select[data-device="sim-r0c1"] option[value="r0c1"]').count()) === 1,
    );
    await page.selectOption('select[data-device="sim-r0c1"]', 'r0c1');
    await until('sim-r0c1 back in r0c1', async () => (await slotsOf()).find((s) => s.slot === 'r0c1')?.deviceId === 'sim-r0c1');
  });

  test('the "trust this hub" QR code decodes to the hub\'s /trust page', async () => {
    const url = new URL(await decodeQr(page.locator('#trust-qr svg')));
    expect(url.pathname).toBe('/trust');
    const res = await get(`${hub.url}/trust`);
    expect(res.status).toBe(200);
    expect(res.body).toContain('Trust');
    expect(await page.getAttribute('#trust-qr a.trust-url', 'href')).toBe(url.toString());
  });

  test('a hand-off threshold change and the printed ID set reach a camera socket as settings; a set with no IDs is refused by name', async () => {
    const got: { edgeThreshold: number }[] = [];
    const gotDetector: { idBits: number; idMinHamming: number }[] = [];
    const cam = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
    await new Promise<void>((resolve, reject) => {
      cam.on('open', () =>
        cam.send(
          JSON.stringify({
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: 'camera',
            token: hub.joinToken('r1c1'),
            slot: 'r1c1',
            deviceId: 'qr-check',
            deviceSecret: qrCheckSecret,
          }),
        ),
      );
      cam.on('message', (d) => {
        const m = JSON.parse(String(d));
        if (m.type === 'welcome') resolve();
        if (m.type === 'settings') {
          got.push(m.settings.handoff);
          gotDetector.push(m.settings.detector);
        }
      });
      cam.on('error', reject);
    });
    await page.fill('#handoff-form input[name="edgeThreshold"]', '0.23');
    await page.press('#handoff-form input[name="edgeThreshold"]', 'Tab');
    await until('settings at the camera', () => got.some((h) => h.edgeThreshold === 0.23), 5000);
    await until(
      'config shows it',
      async () => (await call<ReturnType<Hooks['config']>>(page, 'h.config()'))?.settings.handoff.edgeThreshold === 0.23,
    );
    // Markers form: 10-bit codes at Hamming distance 2, then a distance that leaves no IDs
    await page.fill('#detector-form input[name="idBits"]', '10');
    await page.press('#detector-form input[name="idBits"]', 'Tab');
    await until('ID bits at the camera', () => gotDetector.some((d) => d.idBits === 10), 5000);
    await page.fill('#detector-form input[name="idMinHamming"]', '2');
    await page.press('#detector-form input[name="idMinHamming"]', 'Tab');
    await until('ID distance at the camera', () => gotDetector.some((d) => d.idBits === 10 && d.idMinHamming === 2), 5000);
    await page.fill('#detector-form input[name="idMinHamming"]', '9');
    await page.press('#detector-form input[name="idMinHamming"]', 'Tab');
    await until(
      'the refusal shown',
      async () =>
        (await call<string[] | undefined>(page, 'h.toasts'))?.some((t) =>
          /badSettings.*10-bit codes at Hamming distance 9 give no IDs/.test(t),
        ),
      5000,
    );
    expect(gotDetector.at(-1)).toMatchObject({ idBits: 10, idMinHamming: 2 });
    await until(
      'the form shows the kept value again',
      async () => (await page.inputValue('#detector-form input[name="idMinHamming"]')) === '2',
    );
    // back to the default set for the tests after this one
    await page.fill('#detector-form input[name="idBits"]', '8');
    await page.press('#detector-form input[name="idBits"]', 'Tab');
    await page.fill('#detector-form input[name="idMinHamming"]', '1');
    await page.press('#detector-form input[name="idMinHamming"]', 'Tab');
    await until('default ID set at the camera', () => gotDetector.some((d) => d.idBits === 8 && d.idMinHamming === 1), 5000);
    cam.close();
    await until(
      'offline banner',
      async () => (await call<Hooks['banners']>(page, 'h.banners')).some((b) => b.key === 'offline-qr-check'),
      5000,
    );
  });

  test('the cameras panel shows the device report and clock; banners name a second phone, a lost calibration and a clock that jumps', async () => {
    const OFFSET_MS = 3000;
    /** Wall clock with sub-millisecond resolution, so loopback round trips are not all 0 ms. */
    const nowUs = () => performance.timeOrigin + performance.now();
    const cam = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
    const pongs: { clientTimeMs: number; serverTimeMs: number; receivedMs: number }[] = [];
    await new Promise<void>((resolve, reject) => {
      cam.on('open', () =>
        cam.send(
          JSON.stringify({
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: 'camera',
            token: hub.joinToken('r1c1'),
            slot: 'r1c1',
            deviceId: 'qr-check',
            deviceSecret: qrCheckSecret,
            name: 'QR phone',
          }),
        ),
      );
      cam.on('message', (d) => {
        const m = JSON.parse(String(d));
        if (m.type === 'welcome') resolve();
        if (m.type === 'pong') pongs.push({ ...m, receivedMs: nowUs() });
      });
      cam.on('error', reject);
    });
    const send = (m: unknown) => cam.send(JSON.stringify(m));
    send({ type: 'status', state: 'searching', fps: 30, msPerFrame: 3.5, resolution: { width: 640, height: 480 } });
    send({
      type: 'deviceReport',
      results: [
        { width: 640, height: 480, fps: 30, msPerFrame: 2.1 },
        { width: 1280, height: 720, fps: 24.5, msPerFrame: 9.8 },
      ],
    });
    send({
      type: 'calibration',
      calibration: {
        width: 640,
        height: 480,
        fx: 500,
        fy: 500,
        cx: 319.5,
        cy: 239.5,
        k1: 0,
        k2: 0,
        p1: 0,
        p2: 0,
        k3: 0,
        rms: 0.31,
        views: 12,
        createdAt: new Date().toISOString(),
      },
    });
    // four-timestamp pings from a phone whose clock runs 3 s ahead of the hub's
    /** n exchanges with the phone's clock at hub + offsetMs; fakeRttMs claims a faster round trip than the real one. */
    const ping = async (offsetMs: number, n: number, fakeRttMs?: number) => {
      let last: { clientSendMs: number; serverTimeMs: number; clientReceiveMs: number } | undefined;
      for (let i = 0; i < n; i++) {
        const sent = nowUs() + offsetMs;
        const before = pongs.length;
        send(last ? { type: 'ping', clientTimeMs: sent, lastPong: last } : { type: 'ping', clientTimeMs: sent });
        await until('pong', () => pongs.length > before, 3000);
        last = {
          clientSendMs: sent,
          serverTimeMs: pongs[pongs.length - 1].serverTimeMs,
          clientReceiveMs: fakeRttMs === undefined ? pongs[pongs.length - 1].receivedMs + offsetMs : sent + fakeRttMs,
        };
      }
      send({ type: 'ping', clientTimeMs: Date.now() + offsetMs, lastPong: last });
    };
    await ping(OFFSET_MS, 6);
    const row = '#cameras tr[data-device="qr-check"]';
    await until('device report in the cameras panel', async () =>
      ((await page.textContent(`${row} .device-report`).catch(() => '')) ?? '').includes('1280×720: 25 fps'),
    );
    expect(await page.textContent(`${row} .device-report`)).toContain('640×480: 30 fps');
    await until('clock in the cameras panel', async () =>
      /^-(299\d|300\d) ms, RTT \d+\.\d ms/.test((await page.textContent(`${row} .clock`).catch(() => '')) ?? ''),
    ).catch(async (e) => {
      throw new Error(`${e.message}: the panel says "${await page.textContent(row)}"`);
    });
    const info = (await call<ReturnType<Hooks['cameras']>>(page, 'h.cameras()')).find((c) => c.deviceId === 'qr-check')!;
    // a ping exchange knows the offset to half its round trip: on a busy machine the best one can take 10 ms
    const bound = Math.max(5, (info.clock!.rttMs ?? 0) / 2 + 1);
    expect(Math.abs(info.clock!.offsetMs + OFFSET_MS), `offset ${info.clock!.offsetMs} ms, best RTT ${info.clock!.rttMs} ms`).toBeLessThan(
      bound,
    );
    console.log(`qr-check clock at the hub: ${JSON.stringify(info.clock)}; panel says "${await page.textContent(`${row} .clock`)}"`);
    // a second phone scans r1c1's code: the hub refuses it and the dashboard says which phone to move
    const intruder = new WebSocket(hub.wsUrl, { rejectUnauthorized: false });
    intruder.on('open', () =>
      intruder.send(
        JSON.stringify({
          type: 'hello',
          protocolVersion: PROTOCOL_VERSION,
          role: 'camera',
          token: hub.joinToken('r1c1'),
          slot: 'r1c1',
          deviceId: 'second-phone',
          name: 'Second phone',
        }),
      ),
    );
    intruder.on('error', () => {});
    const two = await until(
      'two-phones banner',
      async () => (await call<Hooks['banners']>(page, 'h.banners')).find((b) => b.key === 'rejected-second-phone-r1c1'),
      5000,
    );
    expect(two.text).toContain('Two phones for slot r1c1');
    expect(two.text).toContain('qr-check');
    // the phone switches to a resolution it has no calibration for
    send({ type: 'status', state: 'searching', fps: 30, msPerFrame: 3.5, resolution: { width: 1280, height: 720 } });
    const lost = await until(
      'calibration-lost banner',
      async () => (await call<Hooks['banners']>(page, 'h.banners')).find((b) => b.key === 'calibration-lost-qr-check'),
      5000,
    );
    expect(lost.text).toContain('lost its calibration');
    // its clock jumps by 120 ms (with faster round trips, so the hub's estimate follows)
    await ping(OFFSET_MS - 120, 6, 0.001);
    const jump = await until(
      'clock banner',
      async () => (await call<Hooks['banners']>(page, 'h.banners')).find((b) => b.key === 'clock-qr-check'),
      5000,
    ).catch(async (e) => {
      throw new Error(
        `${e.message}: clock ${JSON.stringify((await call<ReturnType<Hooks['cameras']>>(page, 'h.cameras()')).find((c) => c.deviceId === 'qr-check')?.clock)}`,
      );
    });
    expect(jump.text).toMatch(/clock (jumped|drifts)/);
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-banners.png' });
    await page.locator('#cameras-panel').screenshot({ path: '/tmp/roundel-dashboard-cameras.png' });
    intruder.close();
    cam.close();
    await until(
      'offline banner again',
      async () => (await call<Hooks['banners']>(page, 'h.banners')).some((b) => b.key === 'offline-qr-check'),
      5000,
    );
  });

  test('recording starts and stops from the dashboard; the hub writes CSV and MCAP', async () => {
    await page.click('#rec-button');
    await until('recording', async () => (await call<ReturnType<Hooks['config']>>(page, 'h.config()'))?.recording.active === true);
    expect(await page.textContent('#rec-state')).toContain('recording');
    await sleep(1500);
    await page.click('#rec-button');
    await until('stopped', async () => (await call<ReturnType<Hooks['config']>>(page, 'h.config()'))?.recording.active === false).catch(
      async (e) => {
        throw new Error(
          `${e.message}; the page said ${JSON.stringify(await call(page, 'h.toasts'))}; hub: ${(await get(`${hub.url}/api/config?token=${ADMIN}`)).body.match(/"recording":\{[^}]*\}/)?.[0]}`,
        );
      },
    );
    const dir = join(dataDir, 'recordings');
    const files = readdirSync(dir);
    const csv = files.find((f) => f.endsWith('.csv')),
      mcap = files.find((f) => f.endsWith('.mcap'));
    expect(csv && mcap).toBeTruthy();
    // the page lists it with duration and size, and its download links go through the hub's /api/recordings route
    const recRow = `#recordings-list tr[data-name="${csv!.replace(/\.csv$/, '')}"]`;
    await until('download links', async () => (await page.locator(`${recRow} a.download`).count()) === 2, 5000);
    const shownDuration = await page.textContent(`${recRow} .duration`);
    expect(shownDuration).toMatch(/^\d+(\.\d)? s$/);
    expect(Number(shownDuration!.split(' ')[0])).toBeGreaterThan(0.8);
    expect(await page.textContent(`${recRow} .size`)).toMatch(/\d+(\.\d)? (B|KB|MB)$/);
    const href = async (f: string) =>
      new URL((await page.getAttribute(`${recRow} a.download[data-format="${f}"]`, 'href'))!, hub.url).toString();
    const csvRes = await get(await href('csv'));
    const mcapRes = await get(await href('mcap'));
    expect(csvRes.status).toBe(200);
    expect(csvRes.headers['content-disposition']).toBe(`attachment; filename="${csv}"`);
    expect(mcapRes.headers['content-disposition']).toBe(`attachment; filename="${mcap}"`);
    expect(csvRes.bytes.equals(readFileSync(join(dir, csv!)))).toBe(true);
    const lines = csvRes.body.trim().split('\n');
    expect(lines.length).toBeGreaterThan(20);
    const bytes = mcapRes.bytes;
    expect(bytes.subarray(0, 8).toString('latin1')).toBe('\x89MCAP0\r\n');
    expect(bytes.subarray(bytes.length - 8).toString('latin1')).toBe('\x89MCAP0\r\n');
    const reader = new McapStreamReader();
    reader.append(bytes);
    let messages = 0;
    for (let r; (r = reader.nextRecord());) if (r.type === 'Message') messages++;
    const columns = lines[0].split(',').length;
    expect(lines.slice(1).every((l) => l.split(',').length === columns)).toBe(true);
    console.log(`recording: ${lines.length - 1} CSV rows (${lines[0]}), ${messages} MCAP messages`);
    expect(messages).toBeGreaterThan(20);
  });

  test('the hand-off timeline shows every slot with state spans and the pause/resume events', async () => {
    const tl = (await until(
      'timeline rows',
      async () => {
        const t = await call<ReturnType<Hooks['timeline']>>(page, 'h.timeline()');
        return t.rows.includes('r1c0') && t.events >= 2 ? t : null;
      },
      5000,
    )) as ReturnType<Hooks['timeline']>;
    expect(tl.rows[0]).toBe('targets');
    expect(tl.rows).toEqual(expect.arrayContaining(['r0c0', 'r0c1', 'r1c0']));
    expect(tl.spans).toBeGreaterThanOrEqual(4);
    await page.locator('#timeline-view').screenshot({ path: '/tmp/roundel-dashboard-timeline.png' });
    await page.screenshot({ path: '/tmp/roundel-dashboard-full.png' });
  });

  test('per-slot offsets from the grid form reach the hub and move the slot on the map', async () => {
    await page.fill('#grid-form textarea[name="offsets"]', 'r1c1 2.5 -1.9');
    await page.click('#grid-form button[type="submit"]');
    const cfg = await until(
      'offsets at the hub',
      async () => {
        const c = JSON.parse((await get(`${hub.url}/api/config?token=${ADMIN}`)).body);
        return c.grid.offsetsM?.r1c1 ? c : null;
      },
      5000,
    );
    expect(cfg.grid.offsetsM).toEqual({ r1c1: [2.5, -1.9] });
    expect(cfg.grid.spacingM).toEqual(SPACING);
    expect(cfg.slots.find((s: { slot: string }) => s.slot === 'r1c1').offsetM).toEqual([2.5, -1.9]);
    expect(cfg.slots.find((s: { slot: string }) => s.slot === 'r0c1').offsetM).toEqual([SPACING[0], 0]);
    const c = await until(
      'the map draws r1c1 there',
      async () => {
        const x = (await call<ReturnType<Hooks['cameras']>>(page, 'h.cameras()')).find((k) => k.slot === 'r1c1');
        return x?.worldFromCamera && Math.abs(x.worldFromCamera.t[0] - 2.5) < 1e-6 ? x : null;
      },
      5000,
    );
    expect(c.worldFromCamera!.t[1]).toBeCloseTo(-1.9, 6);
    await until('the form shows them', async () => (await page.inputValue('#grid-form textarea[name="offsets"]')) === 'r1c1 2.5 -1.9');
    await page.locator('#setup').screenshot({ path: '/tmp/roundel-dashboard-setup-offsets.png' });
  });

  test('50 targets at 30 Hz: median frame (draw) time <= 16 ms', async () => {
    const bounds = { minX: -1.0, maxX: SPACING[0] + 1.0, minY: -0.75, maxY: 0.75 };
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      spacingM: SPACING,
      startTimeMs: Date.now() + 500,
      targets: Array.from({ length: 50 }, (_, i) => ({ path: randomWalkPath(100 + i, bounds, 0.3) })),
    });
    await fleet.play(world);
    await until('about 50 targets drawn', async () => Object.keys((await call<Drawn>(page, 'h.drawn()')).targets).length >= 45, 15_000);
    await call(page, 'h.resetFrameStats()');
    await sleep(4000);
    const onChange = await call<ReturnType<Hooks['frameStats']>>(page, 'h.frameStats()');
    await call(page, 'h.resetFrameStats()');
    await call(page, 'h.setContinuous(true)');
    await sleep(3000);
    const continuous = await call<ReturnType<Hooks['frameStats']>>(page, 'h.frameStats()');
    await call(page, 'h.setContinuous(false)');
    const n = Object.keys((await call<Drawn>(page, 'h.drawn()')).targets).length;
    const f = (s: typeof onChange) =>
      `${s.frames} frames, draw median ${s.drawMs.median.toFixed(2)} ms p95 ${s.drawMs.p95.toFixed(2)} max ${s.drawMs.max.toFixed(2)}, ` +
      `frame interval median ${s.intervalMs.median.toFixed(1)} ms p95 ${s.intervalMs.p95.toFixed(1)} max ${s.intervalMs.max.toFixed(1)}`;
    console.log(
      `frame time, 50 simulated targets at 30 Hz (${n} tracks drawn), headless Chromium:\n  redraw on change: ${f(onChange)}\n  redraw every frame: ${f(continuous)}`,
    );
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-50-targets.png' });
    expect(n).toBeGreaterThanOrEqual(45);
    expect(onChange.frames).toBeGreaterThan(40); // it redraws for the streaming poses (the sim and hub share this CPU)
    expect(onChange.drawMs.median).toBeLessThanOrEqual(16);
    expect(continuous.drawMs.median).toBeLessThanOrEqual(16);
  }, 60_000);
});
