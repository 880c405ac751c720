// The dashboard's Registration panel (automatic registration, "wanding") and marker IDs / headings on the map, end to
// end: the built app in Debian's Chromium against the real hub, fed by simulated phones (placed off the tape grid) over
// real sockets while a marker is wanded through the overlaps. Checks the panel's text, the buttons, canvas pixels, the
// hub's stored slot poses and the poses a robot socket receives.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import https from 'node:https';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type Browser, type Page } from 'playwright-core';
import type WebSocket from 'ws';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { defaultCameraModel } from '@roundel/geometry';
import type { Pose, RegistrationMessage } from '@roundel/protocol';
import { createHub, createLogger, type Hub } from '@roundel/server';
import { SimWorld, stillPath, waypointsPath, type SimOptions } from '@roundel/server/sim';
import { lineWandPoints, loopPath, trueFloorPose } from '../server/src/coord/registration-harness.ts';
import { CHROMIUM_ARGS, sleep, until } from './browser-helpers.ts';
import { connectClient, SimFleet } from './sim-fleet.ts';

/** Width of the strip two neighbouring uncalibrated sim cameras' outlines share on the map, m. */
const STRIP_M = 2 * ((2 * 320) / defaultCameraModel(640, 480).fx) - 2.2;
const root = fileURLToPath(new URL('..', import.meta.url));
const ADMIN = 'dashboard-registration-admin-token-0123456789';
const H = 'globalThis.__roundelDashboard';
const call = <T>(page: Page, expr: string): Promise<T> => page.evaluate(`(() => { const h = ${H}; return ${expr}; })()`) as Promise<T>;

type Rgb = [number, number, number];
type Pt = [number, number];
interface DrawnTarget {
  x: number;
  y: number;
  timeMs: number;
  markerId?: number;
  idBox?: { x: number; y: number; w: number; h: number; text: string };
  yaw?: number;
  headingTip?: Pt;
  velocityTip?: Pt;
}
interface Drawn {
  targets: Record<string, DrawnTarget>;
  cameras: Record<string, { state: string; corners: Pt[] }>;
  registration: null | {
    overlaps: Record<string, { colour: string; centre: Pt; polygon: Pt[] }>;
    proposed: Record<string, { corners: Pt[] }>;
  };
}
interface Palette {
  background: string;
  heading: string;
  velocity: string;
  idBadge: string;
  target: string;
  headingPx: number;
  overlaps: { empty: string; partial: string; ready: string };
}

const rgb = (hex: string): Rgb => {
  const n = parseInt(hex.slice(1), 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
};
const dist = (a: number[], b: number[]) => Math.hypot(...a.map((x, i) => x - b[i]));

function getJson(url: string): Promise<any> {
  // eslint-disable-line @typescript-eslint/no-explicit-any
  return new Promise((resolve, reject) => {
    https
      .get(url, { rejectUnauthorized: false, family: 4 }, (res) => {
        const chunks: Buffer[] = [];
        res.on('data', (c: Buffer) => chunks.push(c));
        res.on('end', () => {
          try {
            resolve(JSON.parse(Buffer.concat(chunks).toString('utf8')));
          } catch (e) {
            reject(e);
          }
        });
      })
      .on('error', reject);
  });
}

// 1 × 3 line of phones, 2.2 m apart, 2 m up. r0c1 and r0c2 are NOT where the tape grid says (the origin r0c0 is).
const PLACEMENT: NonNullable<SimOptions['placementErrors']> = {
  perSlot: {
    r0c0: { yawDeg: 0, dxM: 0, dyM: 0 },
    r0c1: { yawDeg: 1.2, dxM: 0.04, dyM: -0.03 },
    r0c2: { yawDeg: -0.6, dxM: -0.02, dyM: 0.04 },
  },
};
const REST: Pt = [0, 0]; // where the wand path starts
const wand = loopPath(lineWandPoints(3), 1.0);
/** Sim time (s) at which the wand starts moving and the wall clock then (the test sets both when it presses Start). */
let wandStartS = Infinity;
let wandStartMs = Infinity;

const dataDir = mkdtempSync(join(tmpdir(), 'roundel-dashboard-registration-'));
let hub: Hub;
let browser: Browser;
let page: Page;
let world: SimWorld;
let fleet: SimFleet;
let robot: WebSocket;
/** Every pose the robot socket received, with the truth (hub frame) at its time for the wanded world. */
const robotPoses: { pose: Pose; receivedMs: number }[] = [];

async function startWorld(w: SimWorld): Promise<void> {
  world = w;
  await fleet.play(w);
}

beforeAll(async () => {
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/dashboard'], { cwd: root, stdio: 'ignore' });
  hub = await createHub({ port: 0, host: '127.0.0.1', dataDir, adminToken: ADMIN, logger: createLogger('error') });
  fleet = new SimFleet(hub.wsUrl, ADMIN, 150_000);
  const w = new SimWorld({
    rows: 1,
    cols: 3,
    seed: 3,
    startTimeMs: Date.now() + 800,
    placementErrors: PLACEMENT,
    targets: [{ path: (tS) => (tS < wandStartS ? REST : wand.path(tS - wandStartS)) }],
  });
  let acked!: () => void;
  const gridSet = new Promise<void>((r) => (acked = r));
  const dash = await connectClient(hub.wsUrl, ADMIN, 'dashboard', (m) => {
    if (m.type === 'ack' && m.ref === 'setGrid') acked();
  });
  dash.send(JSON.stringify({ type: 'setGrid', requestId: 'g', grid: w.grid() }));
  await gridSet;
  dash.close();
  robot = await connectClient(hub.wsUrl, ADMIN, 'robot', (m) => {
    if (m.type === 'poses') for (const p of m.targets as Pose[]) robotPoses.push({ pose: p, receivedMs: Date.now() });
  });
  await startWorld(w);
  browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS });
  const ctx = await browser.newContext({ ignoreHTTPSErrors: true, viewport: { width: 1500, height: 950 } });
  page = await ctx.newPage();
  page.on('pageerror', (e) => console.error(`page error: ${e.message}`));
  await page.goto(hub.adminUrl(hub.url));
  await until('authenticated', () => call<boolean>(page, 'h.authenticated'));
  await until('three camera footprints', async () => Object.keys((await call<Drawn>(page, 'h.drawn()')).cameras).length === 3);
}, 120_000);

afterAll(async () => {
  await fleet?.stop();
  robot?.close();
  await browser?.close();
  await hub?.close();
  rmSync(dataDir, { recursive: true, force: true });
});

/** Median colour around `n` points inside a polygon (between its centroid and each vertex, away from the centre label). */
async function overlapPixels(polygon: Pt[]): Promise<Rgb[]> {
  const c: Pt = [polygon.reduce((s, p) => s + p[0], 0) / polygon.length, polygon.reduce((s, p) => s + p[1], 0) / polygon.length];
  const out: Rgb[] = [];
  for (const v of polygon) out.push(await call<Rgb>(page, `h.pixelAt(${c[0] + 0.6 * (v[0] - c[0])}, ${c[1] + 0.6 * (v[1] - c[1])}, 2)`));
  return out;
}
/** Most of the sampled pixels satisfy `ok` (the wanded marker or its trail may cover one). */
const mostly = (px: Rgb[], ok: (p: Rgb) => boolean) => px.filter(ok).length >= Math.ceil(px.length * 0.75);
const reddish = (p: Rgb) => p[0] - p[1] > 30;
const greenish = (p: Rgb) => p[1] - p[0] > 40 && p[1] > p[2];

/** Mean floor-plane error of robot poses seen by exactly `slot`, against the truth in the hub frame. */
function errorsOf(slot: string, fromMs: number, toMs: number): number[] {
  return robotPoses
    .filter((r) => r.receivedMs >= fromMs && r.receivedMs <= toMs && r.pose.cameras.length === 1 && r.pose.cameras[0] === slot)
    .flatMap((r) => {
      const truth = world.truthInOriginFrame(r.pose.timeMs ?? r.receivedMs)[0];
      return truth ? [Math.hypot(r.pose.position[0] - truth[0], r.pose.position[1] - truth[1])] : [];
    });
}
const median = (xs: number[]) => {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
};

describe('dashboard registration panel against the real hub', () => {
  test('Start → progress rises overlap by overlap (panel, guidance, map colours) → Accept moves the cameras to their registered poses', async () => {
    const palette = await call<Palette>(page, 'h.palette');
    const before = (await call<Drawn>(page, 'h.drawn()')).cameras;
    expect(await page.isDisabled('#reg-accept')).toBe(true);
    expect(await page.isDisabled('#reg-cancel')).toBe(true);
    expect(await page.textContent('#reg-state')).toBe('Not running.');
    const legend = await page.textContent('#legend');
    expect(legend).toContain('overlap progress');
    expect(legend).toContain('proposed pose');

    await page.click('#reg-start');
    await until('collecting', async () => (await page.getAttribute('#reg-state', 'data-state')) === 'collecting');
    expect(await page.textContent('#reg-start')).toBe('Start again');
    expect(await page.isDisabled('#reg-cancel')).toBe(false);
    expect(await page.isDisabled('#reg-accept')).toBe(true);
    expect(await page.textContent('#reg-guidance')).toContain(
      'Move the marker through the overlap between r0c0 and r0c1: 0 of 40 simultaneous views so far.',
    );
    expect(await page.locator('#reg-overlaps tbody tr').count()).toBe(2);
    expect(await page.textContent('#reg-overlaps tr[data-overlap="r0c0|r0c1"] td.views')).toContain('0 / 40');
    // the map: both overlaps drawn red (nothing collected yet), dashed proposed outlines for r0c1 and r0c2
    const d0 = await until('overlaps on the map', async () => {
      const d = await call<Drawn>(page, 'h.drawn()');
      return d.registration && Object.keys(d.registration.overlaps).length === 2 ? d : null;
    });
    expect(Object.keys(d0.registration!.proposed).sort()).toEqual(['r0c1', 'r0c2']);
    for (const key of ['r0c0|r0c1', 'r0c1|r0c2']) {
      const o = d0.registration!.overlaps[key];
      expect(o.colour).toBe(palette.overlaps.empty);
      // the strip both cameras' outlines share (the sim cameras send no calibration: the default lens, 2 m up, 2.2 m apart)
      const xs = o.polygon.map((p) => p[0]);
      const w = (await call<Pt>(page, `h.worldToScreen(${STRIP_M}, 0)`))[0] - (await call<Pt>(page, 'h.worldToScreen(0, 0)'))[0];
      expect(Math.max(...xs) - Math.min(...xs)).toBeGreaterThan(0.8 * w);
      expect(Math.max(...xs) - Math.min(...xs)).toBeLessThan(1.3 * w);
      const px = await overlapPixels(o.polygon);
      expect(mostly(px, reddish), `${key} red: ${JSON.stringify(px)}`).toBe(true);
    }
    await page.locator('#registration-panel').screenshot({ path: '/tmp/roundel-dashboard-reg-panel-start.png' });

    // the marker now wanders through r0c0|r0c1, then r0c1|r0c2
    wandStartMs = Date.now();
    wandStartS = (wandStartMs - world.startTimeMs) / 1000;
    const seen: { t: number; p01: number; p12: number; r01: boolean; r12: boolean; guided: string | null; text: string; ready: boolean }[] =
      [];
    let midShot = false,
      partialPixels: Rgb[] | null = null,
      partialDom = '';
    const sample = async () => {
      const r = await call<{ message: RegistrationMessage; guidance: { overlap: string | null } }>(page, 'h.registration()');
      const [o01, o12] = ['r0c0|r0c1', 'r0c1|r0c2'].map((k) => r.message.overlaps.find((o) => `${o.a}|${o.b}` === k)!);
      const s = {
        t: Date.now() - wandStartMs,
        p01: o01.pairs,
        p12: o12.pairs,
        r01: o01.ready,
        r12: o12.ready,
        guided: r.guidance.overlap,
        text: (await page.textContent('#reg-guidance')) ?? '',
        ready: r.message.ready,
      };
      seen.push(s);
      if (!midShot && s.r01 && !s.r12) {
        // r0c0|r0c1 is ready while r0c1|r0c2 still collects: green beside red/amber, guidance moved on
        midShot = true;
        // the map draws the message on its next frame: wait for that frame (a few ms), not for anything else
        const d = await until(
          'the map drawn with r0c0|r0c1 ready',
          async () => {
            const x = await call<Drawn>(page, 'h.drawn()');
            return x.registration?.overlaps['r0c0|r0c1'].colour === palette.overlaps.ready ? x : null;
          },
          2000,
          20,
        ).catch(() => call<Drawn>(page, 'h.drawn()'));
        partialPixels = [...(await overlapPixels(d.registration!.overlaps['r0c0|r0c1'].polygon))];
        const other = await overlapPixels(d.registration!.overlaps['r0c1|r0c2'].polygon);
        expect(mostly(partialPixels, greenish), `r0c0|r0c1 green: ${JSON.stringify(partialPixels)}`).toBe(true);
        expect(d.registration!.overlaps['r0c0|r0c1'].colour).toBe(palette.overlaps.ready);
        expect(
          mostly(other, (p) => !greenish(p)),
          `r0c1|r0c2 not green yet: ${JSON.stringify(other)}`,
        ).toBe(true);
        partialDom = (await page.textContent('#reg-overlaps tr[data-overlap="r0c0|r0c1"]')) ?? '';
        await page.locator('#registration-panel').screenshot({ path: '/tmp/roundel-dashboard-reg-panel-progress.png' });
        await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-reg-map-progress.png' });
      }
      return s;
    };
    await until(
      'Accept enabled',
      async () => {
        await sample();
        return !(await page.isDisabled('#reg-accept'));
      },
      40_000,
      150,
    ).catch(async (e) => {
      throw new Error(`${e.message}: progress ${JSON.stringify(seen.slice(-5))}; panel error "${await page.textContent('#reg-error')}"`);
    });
    const last = await sample();
    console.log(
      `registration progress (ms since the wand started: views r0c0|r0c1, r0c1|r0c2):\n  ${seen
        .filter((s, i) => i === 0 || s.p01 !== seen[i - 1].p01 || s.p12 !== seen[i - 1].p12)
        .map((s) => `${s.t}: ${s.p01}${s.r01 ? '✓' : ''}, ${s.p12}${s.r12 ? '✓' : ''}`)
        .join('\n  ')}`,
    );
    // progress rose overlap by overlap: r0c0|r0c1 part-way while r0c1|r0c2 had none, then r0c1|r0c2 part-way after r0c0|r0c1 was ready
    expect(seen.some((s) => s.p01 > 0 && s.p01 < 40 && s.p12 === 0)).toBe(true);
    expect(seen.some((s) => s.r01 && s.p12 > 0 && !s.r12)).toBe(true);
    for (let i = 1; i < seen.length; i++) expect(seen[i].p01).toBeGreaterThanOrEqual(seen[i - 1].p01);
    expect(seen.find((s) => s.r01 && !s.r12 && s.guided === 'r0c1|r0c2')?.text).toMatch(/the overlap between r0c1 and r0c2/);
    expect(midShot).toBe(true);
    expect(partialDom).toContain('ready');
    expect(last.ready).toBe(true);
    expect(await page.textContent('#reg-guidance')).toMatch(/^Every camera is registered .*press Accept/);

    // per-camera estimates in the panel: the change from the tape grid is the placement error the sim hid from the hub
    const reg = (await call<{ message: RegistrationMessage }>(page, 'h.registration()')).message;
    for (const slot of ['r0c1', 'r0c2']) {
      const truth = trueFloorPose(world, slot);
      const nominal = slot === 'r0c1' ? 2.2 : 4.4;
      const row = `#reg-cameras tr[data-slot="${slot}"]`;
      expect(await page.textContent(`${row} td:nth-child(2)`)).toBe('registered');
      const num = async (cls: string) =>
        Number(((await page.textContent(`${row} .${cls}`)) ?? '').replace('−', '-').replace(/[^\d.+-]/g, ''));
      expect(Math.abs((await num('dx')) - (truth.tx - nominal) * 1000), `${slot} Δx`).toBeLessThan(5);
      expect(Math.abs((await num('dy')) - truth.ty * 1000), `${slot} Δy`).toBeLessThan(5);
      expect(Math.abs((await num('dyaw')) - (truth.theta * 180) / Math.PI), `${slot} Δyaw`).toBeLessThan(0.2);
      expect(await page.textContent(`${row} td.residual`)).toMatch(/^\d+\.\d mm$/);
      expect(reg.cameras.find((c) => c.slot === slot)!.residualRmsM!).toBeLessThan(0.005);
    }
    expect(await page.textContent('#reg-cameras tr[data-slot="r0c0"] td:nth-child(2)')).toBe('origin (fixed)');
    await page.locator('#registration-panel').screenshot({ path: '/tmp/roundel-dashboard-reg-panel-ready.png' });
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-reg-map-ready.png' });

    // before Accept the hub still uses the tape grid: poses seen only by r0c1 / r0c2 are off by the placement error
    await until(
      'poses seen by r0c1 and r0c2 alone',
      () => errorsOf('r0c1', wandStartMs, Date.now()).length >= 10 && errorsOf('r0c2', wandStartMs, Date.now()).length >= 10,
      30_000,
    );
    const proposed = (await call<Drawn>(page, 'h.drawn()')).registration!.proposed;
    const acceptedAtMs = Date.now();
    const beforeErr = {
      r0c1: median(errorsOf('r0c1', wandStartMs, acceptedAtMs)),
      r0c2: median(errorsOf('r0c2', wandStartMs, acceptedAtMs)),
    };
    await page.click('#reg-accept');
    await until('accepted', async () => (await page.getAttribute('#reg-state', 'data-state')) === 'accepted');
    expect(await page.textContent('#reg-state')).toMatch(/^Accepted at .*: 2 of 2 overlaps ready, 3 of 3 cameras registered/);
    expect(await page.textContent('#reg-guidance')).toMatch(/^Accepted/);
    expect(await page.isDisabled('#reg-accept')).toBe(true);
    expect(await page.isDisabled('#reg-cancel')).toBe(true);
    expect(await page.textContent('#reg-start')).toBe('Start');
    await until('no registration overlay', async () => (await call<Drawn>(page, 'h.drawn()')).registration === null);

    // the hub stores the registered slot poses (the truth within 5 mm / 0.2°) and the map's footprints move onto the dashed outlines
    const cfg = await getJson(`${hub.url}/api/config?token=${ADMIN}`);
    for (const slot of ['r0c1', 'r0c2']) {
      const pose = cfg.slots.find((s: { slot: string }) => s.slot === slot).worldFromCamera as { R: number[]; t: number[] };
      const truth = trueFloorPose(world, slot);
      expect(Math.hypot(pose.t[0] - truth.tx, pose.t[1] - truth.ty), `${slot} stored position`).toBeLessThan(0.005);
      expect((Math.abs(Math.atan2(pose.R[3], pose.R[0]) - truth.theta) * 180) / Math.PI, `${slot} stored yaw`).toBeLessThan(0.2);
      const moved = await until(
        `${slot} footprint moved`,
        async () => {
          const c = (await call<Drawn>(page, 'h.drawn()')).cameras[slot];
          return c && c.corners.every((p, k) => dist(p, proposed[slot].corners[k]) < 1) ? c : null;
        },
        5000,
      );
      const shift = Math.max(...moved.corners.map((p, k) => dist(p, before[slot].corners[k])));
      console.log(`${slot}: footprint corners moved by up to ${shift.toFixed(1)} px on accept`);
      expect(shift).toBeGreaterThan(2);
    }
    // a robot now receives poses in the registered frame: single-camera poses agree with the truth
    await until(
      'poses seen by r0c1 and r0c2 alone after accept',
      () =>
        errorsOf('r0c1', acceptedAtMs + 1000, Date.now()).length >= 10 && errorsOf('r0c2', acceptedAtMs + 1000, Date.now()).length >= 10,
      40_000,
    );
    const afterErr = {
      r0c1: median(errorsOf('r0c1', acceptedAtMs + 1000, Date.now())),
      r0c2: median(errorsOf('r0c2', acceptedAtMs + 1000, Date.now())),
    };
    console.log(
      `robot pose error, median (mm): before accept r0c1 ${(beforeErr.r0c1 * 1000).toFixed(1)}, r0c2 ${(beforeErr.r0c2 * 1000).toFixed(1)}; after r0c1 ${(afterErr.r0c1 * 1000).toFixed(1)}, r0c2 ${(afterErr.r0c2 * 1000).toFixed(1)}`,
    );
    for (const slot of ['r0c1', 'r0c2'] as const) {
      expect(beforeErr[slot]).toBeGreaterThan(0.03);
      expect(afterErr[slot]).toBeLessThan(Math.min(0.02, beforeErr[slot] / 3));
    }
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-reg-map-accepted.png' });
  }, 120_000);

  test('Cancel ends a run without changing a pose; bad thresholds and refused requests are named in the panel', async () => {
    const posesOf = async () =>
      (await getJson(`${hub.url}/api/config?token=${ADMIN}`)).slots.map((s: { worldFromCamera: unknown }) => s.worldFromCamera);
    const stored = await posesOf();
    await page.click('#reg-start');
    await until('collecting', async () => (await page.getAttribute('#reg-state', 'data-state')) === 'collecting');
    await page.click('#reg-cancel');
    await until('cancelled', async () => (await page.getAttribute('#reg-state', 'data-state')) === 'cancelled');
    expect(await page.textContent('#reg-guidance')).toMatch(/without changing any camera pose/);
    expect(await page.isDisabled('#reg-accept')).toBe(true);
    expect(await posesOf()).toEqual(stored);
    expect(await page.isHidden('#reg-error')).toBe(true);
    // a threshold out of range is refused by the page, naming the field and its range; nothing is sent
    await page.fill('#reg-form input[name="minPairs"]', '2');
    await page.click('#reg-start');
    expect(await page.textContent('#reg-error')).toBe('Views per overlap must be a whole number between 3 and 1000000.');
    await sleep(700);
    expect(await page.getAttribute('#reg-state', 'data-state')).toBe('cancelled');
    await page.fill('#reg-form input[name="minPairs"]', '40');
    // a request the hub refuses (a stale tab accepting after the run ended) is shown with the hub's reason
    await call(page, `h.send({ type: 'acceptRegistration', requestId: 'stale1' })`);
    await until('hub error in the panel', async () => !(await page.isHidden('#reg-error')));
    expect(await page.textContent('#reg-error')).toBe(
      'The hub refused acceptRegistration: no registration is running (send startRegistration first) (badMessage).',
    );
    await page.locator('#registration-panel').screenshot({ path: '/tmp/roundel-dashboard-reg-panel-error.png' });
    // the next request the hub accepts clears it
    await page.click('#reg-start');
    await until('collecting again', async () => (await page.getAttribute('#reg-state', 'data-state')) === 'collecting');
    expect(await page.isHidden('#reg-error')).toBe(true);
    await page.click('#reg-cancel');
    await until('cancelled again', async () => (await page.getAttribute('#reg-state', 'data-state')) === 'cancelled');
  }, 30_000);
});

describe('marker IDs and headings on the map', () => {
  /** In-plane rotation the simulated phones report for id markers, rad. */
  const YAW_BY_ID: Record<number, number> = { 3: 0.6, 12: Math.PI / 2 };
  const MOVING_FROM: Pt = [1.6, -0.4],
    MOVING_TO: Pt = [2.8, -0.4],
    PLAIN: Pt = [-0.6, -0.4];

  beforeAll(async () => {
    const w = new SimWorld({
      rows: 1,
      cols: 3,
      seed: 5,
      startTimeMs: Date.now() + 800,
      placementErrors: PLACEMENT,
      targets: [
        { path: stillPath([0.5, 0.3]), id: 3 },
        { path: stillPath(PLAIN) },
        { path: waypointsPath([MOVING_FROM, MOVING_TO, MOVING_FROM, MOVING_TO, MOVING_FROM], 0.4), id: 12 },
      ],
    });
    // phones that decode IDs also report each marker's rotation and how sure they are of the ID
    const step = w.step.bind(w);
    w.step = () =>
      step().map((m) => {
        if (m.message.type !== 'detections') return m;
        return {
          ...m,
          message: {
            ...m.message,
            targets: m.message.targets.map((t) => (t.id === undefined ? t : { ...t, yaw: YAW_BY_ID[t.id], idConfidence: 0.9 })),
          },
        };
      });
    robotPoses.length = 0;
    await startWorld(w);
  });

  test('a decoded marker gets an ID badge distinct from its track name, in the target list and tooltip; a plain roundel gets none', async () => {
    const palette = await call<Palette>(page, 'h.palette');
    await until('m3 drawn', async () => (await call<Drawn>(page, 'h.drawn()')).targets.m3, 15_000);
    /** The plain roundel's track: a t<n> id drawn where the still unmarked target is. */
    const plainNow = async () => {
      const d = await call<Drawn>(page, 'h.drawn()');
      const at = await call<Pt>(page, `h.worldToScreen(${PLAIN[0]}, ${PLAIN[1]})`);
      return Object.keys(d.targets).find((id) => /^t\d+$/.test(id) && dist([d.targets[id].x, d.targets[id].y], at) < 5);
    };
    await until('the plain roundel drawn', plainNow, 15_000);
    await sleep(400);
    const d = await call<Drawn>(page, 'h.drawn()');
    const m3 = d.targets.m3;
    expect(m3.markerId).toBe(3);
    expect(m3.idBox!.text).toBe('#3');
    // the badge: light box (its padding, left of the text) below the track name, beside the target
    const badge = await call<Rgb>(page, `h.pixelAt(${m3.idBox!.x + 1.5}, ${m3.idBox!.y + m3.idBox!.h / 2}, 0)`);
    expect(dist(badge, rgb(palette.idBadge)), `badge pixel ${badge}`).toBeLessThan(12);
    // beside the target (right, or left when a heading arrow points right), just below its centre
    const gap = m3.idBox!.x > m3.x ? m3.idBox!.x - m3.x : m3.x - (m3.idBox!.x + m3.idBox!.w);
    expect(gap).toBeGreaterThan(6);
    expect(gap).toBeLessThan(12);
    expect(m3.idBox!.y - m3.y).toBeGreaterThan(0);
    expect(m3.idBox!.y - m3.y).toBeLessThan(4);
    const plainId = (await plainNow())!;
    const plain = d.targets[plainId];
    expect(plain.markerId).toBeUndefined();
    expect(plain.idBox).toBeUndefined();
    for (const side of [1, -1]) {
      const px = await call<Rgb>(
        page,
        `h.pixelAt(${plain.x + side * (gap + 1.5)}, ${plain.y + (m3.idBox!.y - m3.y) + m3.idBox!.h / 2}, 0)`,
      );
      expect(dist(px, rgb(palette.idBadge)), `no badge beside ${plainId}: ${px}`).toBeGreaterThan(60);
    }
    // the target list
    await until('m3 in the target list', async () => (await page.locator('#targets tr[data-target="m3"]').count()) === 1, 3000);
    expect(await page.textContent('#targets tr[data-target="m3"] td.marker-id')).toMatch(/^#3/);
    expect(await page.textContent(`#targets tr[data-target="${plainId}"] td.marker-id`)).toBe('—');
    // the tooltip over the target
    const box = (await page.locator('#map').boundingBox())!;
    await page.mouse.move(box.x + m3.x + 2, box.y + m3.y + 1);
    await until('tooltip', async () => page.isVisible('#map-tip'), 3000);
    // one marker, one track: every target under the pointer is listed, and m3 is the only one at its spot (no plain
    // t<n> beside it, live or stale — the hub never published one there)
    const tipLines = await page.locator('#map-tip div').allTextContents();
    expect(tipLines, `tooltip lines: ${tipLines.join(' | ')}`).toHaveLength(1);
    expect(tipLines[0]).toMatch(/^m3 · marker ID 3/);
    const drawnNow = (await call<Drawn>(page, 'h.drawn()')).targets;
    const atM3 = Object.keys(drawnNow).filter((id) => dist([drawnNow[id].x, drawnNow[id].y], [m3.x, m3.y]) < 20);
    expect(atM3, 'targets drawn within 20 px of m3').toEqual(['m3']);
    await page.mouse.move(box.x + 5, box.y + box.height - 5);
    await until('tooltip hidden', async () => page.isHidden('#map-tip'), 3000);
    const legend = await page.textContent('#legend');
    for (const w of ['velocity (1 s)', 'heading', 'marker ID']) expect(legend).toContain(w);
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-ids-map.png' });
    await page.locator('#targets-panel').screenshot({ path: '/tmp/roundel-dashboard-ids-targets.png' });
  });

  test('a heading arrow (fixed length, from Pose.yaw) is drawn apart from the velocity arrow', async () => {
    await until('m12 at the robot', () => robotPoses.some((r) => r.pose.targetId === 'm12'), 15_000);
    await sleep(500);
    const withYaw = robotPoses.filter((r) => r.pose.targetId === 'm12' && typeof r.pose.yaw === 'number');
    expect(withYaw.length, 'the hub publishes Pose.yaw for a coded marker').toBeGreaterThan(0);
    const palette = await call<Palette>(page, 'h.palette');
    // once the hub's filter has settled on the sideways motion (along x) the two arrows point different ways
    const moving = await until(
      'm12 drawn moving along x with a heading',
      async () => {
        const t = (await call<Drawn>(page, 'h.drawn()')).targets.m12;
        return t?.headingTip && t.velocityTip && Math.abs(t.velocityTip[1] - t.y) < 0.3 * Math.abs(t.velocityTip[0] - t.x) ? t : null;
      },
      15_000,
    );
    const yaw = moving.yaw!;
    expect(
      dist(moving.headingTip!, [moving.x + palette.headingPx * Math.cos(yaw), moving.y - palette.headingPx * Math.sin(yaw)]),
    ).toBeLessThan(0.5);
    const angle = (tip: Pt) => Math.atan2(-(tip[1] - moving.y), tip[0] - moving.x);
    const apart = Math.abs(
      Math.atan2(
        Math.sin(angle(moving.headingTip!) - angle(moving.velocityTip!)),
        Math.cos(angle(moving.headingTip!) - angle(moving.velocityTip!)),
      ),
    );
    expect((apart * 180) / Math.PI, 'heading and velocity point different ways here (the marker moves sideways)').toBeGreaterThan(45);
    // read what was drawn and its pixels in one turn of the page (no redraw in between): the pixel nearest each arrow's
    // colour within 1 px of a point along it (the lines are antialiased)
    // (polled for a few seconds: a label or the other target can pass over an arrow for a frame)
    const { h, v } = await until(
      'both arrows drawn in their own colours',
      async () => {
        const r = await call<{ h: Rgb; v: Rgb }>(
          page,
          `(() => {
      const t = h.drawn().targets.m12;
      const canvas = document.getElementById('map');
      const dpr = canvas.width / canvas.getBoundingClientRect().width;
      const closest = (tip, f, hex) => {
        const want = [1, 3, 5].map((k) => parseInt(hex.slice(k, k + 2), 16));
        const x = t.x + f * (tip[0] - t.x), y = t.y + f * (tip[1] - t.y);
        const n = Math.round(3 * dpr), data = canvas.getContext('2d').getImageData(Math.round((x - 1) * dpr), Math.round((y - 1) * dpr), n, n).data;
        let best = null, bestD = Infinity;
        for (let i = 0; i < data.length; i += 4) { const p = [data[i], data[i + 1], data[i + 2]]; const d = Math.hypot(p[0] - want[0], p[1] - want[1], p[2] - want[2]); if (d < bestD) { bestD = d; best = p; } }
        return best;
      };
      return { h: closest(t.headingTip, 0.6, h.palette.heading), v: closest(t.velocityTip, 0.7, h.palette.velocity) };
    })()`,
        );
        return dist(r.h, rgb(palette.heading)) < 30 && dist(r.v, rgb(palette.velocity)) < 30 ? r : null;
      },
      5000,
    );
    expect(dist(h, rgb(palette.heading)), `heading pixel ${h}`).toBeLessThan(30);
    expect(dist(v, rgb(palette.velocity)), `velocity pixel ${v}`).toBeLessThan(30);
    expect(await page.textContent('#targets tr[data-target="m12"] td.heading')).toMatch(/^-?\d+°$/);
    await page.locator('#map-view').screenshot({ path: '/tmp/roundel-dashboard-ids-heading.png' });
    await page.locator('#targets-panel').screenshot({ path: '/tmp/roundel-dashboard-ids-targets-heading.png' });
  });
});
