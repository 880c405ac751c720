// Figures 6.2–6.4 through the real hub: Node phones (real wasm detector + geometry on rendered videos) on real sockets,
// an admin socket for the grid, registration and hand-off events, a robot socket recording every pose.
import { join } from 'node:path';
import { type HandoffEvent, type Pose, type RegistrationMessage } from '@roundel/protocol';
import { createHub, createLogger, type Hub } from '@roundel/server';
import { HubClient, type HubMessage as Msg } from '@roundel/server/sim';
import {
  cameraTruth,
  chain,
  customScene,
  lineWand,
  makeRig,
  phaseFrames,
  renderMultiCamScene,
  stepsMotion,
  toOriginFrame,
  trueFloorPoseInOriginFrame,
  Trajectory,
  type MultiCamScene,
  type RenderedScene,
  type Vec2,
} from '@roundel/scene';
import { NodePhone, Y4MReader } from './node-phone.ts';
import { loadDetector } from './timing.ts';

export interface HubSetup {
  hub: Hub;
  admin: HubClient;
  poses: { pose: Pose; atMs: number }[];
  events: HandoffEvent[];
  phones: NodePhone[];
  rendered: RenderedScene;
  close(): Promise<void>;
}

export async function setupHub(scene: MultiCamScene, workDir: string, name: string): Promise<HubSetup> {
  const rendered = renderMultiCamScene(scene, join(workDir, 'videos'));
  const hub = await createHub({ port: 0, host: '127.0.0.1', dataDir: join(workDir, `hub-${name}`), logger: createLogger('error') });
  const admin = await HubClient.open(hub.wsUrl, { role: 'dashboard', token: hub.adminToken });
  await admin.request({
    type: 'setGrid',
    grid: { rows: scene.rig.rows, cols: scene.rig.cols, spacingM: scene.rig.spacingM, cameraHeightM: scene.rig.heightM },
  });
  const robot = await HubClient.open(hub.wsUrl, { role: 'robot', token: hub.readToken });
  const poses: HubSetup['poses'] = [];
  const events: HandoffEvent[] = [];
  robot.ws.on('message', (d) => {
    const m = JSON.parse(String(d)) as Msg;
    if (m.type === 'poses')
      for (const p of m.targets as Pose[]) poses.push({ pose: { ...p, timeMs: p.timeMs ?? (m.timeMs as number) }, atMs: Date.now() });
  });
  admin.ws.on('message', (d) => {
    const m = JSON.parse(String(d)) as Msg;
    if (m.type === 'event') events.push(m.event as HandoffEvent);
  });
  const phones: NodePhone[] = [];
  for (const cam of scene.rig.cameras) {
    const p = new NodePhone(cam.slot, new Y4MReader(rendered.videos[cam.slot].y4m), await loadDetector(), cam.model, {
      wsUrl: hub.wsUrl,
      token: hub.joinToken(cam.slot),
      outerDiameterM: scene.outerDiameterM,
      innerDiameterM: scene.innerDiameterM,
    });
    await p.connect();
    phones.push(p);
  }
  return {
    hub,
    admin,
    poses,
    events,
    phones,
    rendered,
    async close() {
      for (const p of phones) p.close();
      robot.ws.close();
      admin.ws.close();
      await hub.close();
    },
  };
}

/**
 * Plays frames [from, to) in real time at the scene's rate; `who` picks the phones that capture each frame, `force`
 * makes them process even when the hub paused them. Returns the epoch capture time of each frame.
 */
export async function play(
  s: HubSetup,
  scene: MultiCamScene,
  from: number,
  to: number,
  who: (p: NodePhone) => boolean = () => true,
  force = false,
): Promise<Map<number, number>> {
  const period = 1000 / scene.fps;
  const t0 = Date.now() + 20;
  const times = new Map<number, number>();
  for (let f = from; f < to; f++) {
    const due = t0 + (f - from) * period;
    const wait = due - Date.now();
    if (wait > 0) await new Promise((r) => setTimeout(r, wait));
    const now = Date.now();
    times.set(f, now);
    for (const p of s.phones)
      if (!who(p)) p.keepAlive();
      else {
        const was = p.paused;
        if (force) p.paused = false;
        p.step(f, now);
        if (force) p.paused = was;
      }
  }
  await new Promise((r) => setTimeout(r, 200));
  return times;
}

// ---------------------------------------------------------------- Figure 6.2: processing time around hand-offs

export interface HandoffRun {
  frames: { order: number; slot: string; ms: number; fullScan: boolean; atMs: number }[];
  events: HandoffEvent[];
  t0: number;
}

/** Two cameras; the marker starts under the first, goes to the second, back to the first and to the second again. */
export function handoffScene(): MultiCamScene {
  const rig = makeRig({ rows: 1, cols: 2, placementErrors: false });
  const [sx] = rig.spacingM;
  const tr = new Trajectory({
    start: [-0.25, 0],
    startHoldS: 2,
    speedMps: 0.3,
    legs: [
      { to: [sx + 0.25, 0.05], holdS: 0.5 },
      { to: [-0.25, -0.05], holdS: 0.5 },
      { to: [sx + 0.25, 0], holdS: 1.5 },
    ],
  });
  return customScene('handoff2', rig, [{ trajectory: tr }], [{ name: 'run', fromS: 0, toS: tr.durationS }]);
}

export async function handoffExperiment(workDir: string, log: (l: string) => void): Promise<HandoffRun> {
  const scene = handoffScene();
  const s = await setupHub(scene, workDir, 'handoff');
  try {
    const t0 = Date.now();
    await play(s, scene, 0, scene.frames);
    const frames = s.phones
      .flatMap((p) => p.log.map((f) => ({ slot: p.slot, ms: f.processingMs, fullScan: f.fullScan, atMs: f.sentAtMs })))
      .sort((a, b) => a.atMs - b.atMs)
      .map((f, i) => ({ order: i, ...f }));
    log(
      `hand-off run: ${frames.length} frames processed by the two phones (of ${2 * scene.frames} captured), ${s.events.filter((e) => e.kind === 'pause' || e.kind === 'resume').length} pause/resume events`,
    );
    return { frames, events: s.events.filter((e) => e.timeMs >= t0), t0 };
  } finally {
    await s.close();
  }
}

// ---------------------------------------------------------------- Figures 6.3 and 6.4: precision on a floor grid and a straight line

export interface NodeResult {
  slot: string;
  truth: Vec2;
  measured: Vec2;
  errorM: number;
  centreDistFrac: number;
}
export interface LinePoint {
  x: number;
  y: number;
  slots: string[];
  /** Distance from the true line, m (signed). */ acrossM: number;
}
export interface PrecisionRun {
  scene: MultiCamScene;
  tileM: number;
  nominal: { nodes: NodeResult[]; line: LinePoint[] };
  registered: { nodes: NodeResult[]; line: LinePoint[] };
  registration: { slot: string; yawErrDeg: number; posErrMm: number; placedYawDeg: number; placedMm: number }[];
  /** The dragged line's end points in the hub frame. */
  lineHub: [Vec2, Vec2];
}

/** Two cameras with placement errors: a wand phase, the marker put down on every node of a tile grid, then dragged along a straight line. */
export function precisionScene(tileM: number, seed: number): { scene: MultiCamScene; nodes: Vec2[]; line: [Vec2, Vec2] } {
  if (!(tileM >= 0.05 && tileM <= 1)) throw new Error(`precision: tile size must be in [0.05, 1] m, got ${tileM}`);
  const rig = makeRig({ rows: 1, cols: 2, placementErrors: { seed } });
  const [sx] = rig.spacingM,
    [fw, fh] = rig.footprintM;
  const wand = lineWand(rig);
  // tile junctions over both footprints (serpentine order), kept where at least one camera sees the marker whole
  const probe = customScene('probe', rig, [], [{ name: 'x', fromS: 0, toS: 1 }]);
  const nodes: Vec2[] = [];
  for (let j = 0, y = fh / 2 - 0.09; y > -fh / 2 + 0.09; j++, y -= tileM) {
    const row: Vec2[] = [];
    for (let x = -fw / 2 + 0.09; x < sx + fw / 2 - 0.09; x += tileM) row.push([x, y]);
    nodes.push(...(j % 2 ? row.reverse() : row));
  }
  const visible = nodes.filter((n) =>
    rig.cameras.some((c) =>
      cameraTruth(probe, c, [{ target: 0, world: n, hub: n, headingRad: 0, speedMps: 0 }]).some(
        (t) => t.inFrame && Math.min(t.edgePx.left, t.edgePx.right, t.edgePx.top, t.edgePx.bottom) > 3,
      ),
    ),
  );
  const lineY = 0.1;
  const line: [Vec2, Vec2] = [
    [-fw / 2 + 0.12, lineY],
    [sx + fw / 2 - 0.12, lineY],
  ];
  const end = wand.at(wand.durationS);
  const toStart = new Trajectory({ start: [end.x, end.y], legs: [{ to: visible[0], speedMps: 0.6 }], accelMps2: 1.5, turnInPlace: false });
  const steps = stepsMotion(visible, 5 / 15);
  const drag = new Trajectory({ start: line[0], startHoldS: 1, legs: [{ to: line[1], holdS: 1 }], speedMps: 0.2, turnInPlace: false });
  const toLine = new Trajectory({
    start: visible[visible.length - 1],
    legs: [{ to: line[0], speedMps: 0.6 }],
    accelMps2: 1.5,
    turnInPlace: false,
  });
  const motion = chain(chain(chain(chain(wand, toStart), steps), toLine), drag);
  const tw = wand.durationS,
    tn = tw + toStart.durationS,
    tl = tn + steps.durationS + toLine.durationS;
  const scene = customScene(
    `precision-${Math.round(tileM * 1000)}-${seed}`,
    rig,
    [{ trajectory: motion }],
    [
      { name: 'wand', fromS: 0, toS: tw },
      { name: 'nodes', fromS: tn, toS: tn + steps.durationS },
      { name: 'line', fromS: tl, toS: tl + drag.durationS },
    ],
    { seed },
  );
  return { scene, nodes: visible, line };
}

export async function precisionExperiment(workDir: string, tileM: number, seed: number, log: (l: string) => void): Promise<PrecisionRun> {
  const { scene, nodes, line: lineWorld } = precisionScene(tileM, seed);
  const lineHub = lineWorld.map((p) => toOriginFrame(scene.rig, p)) as [Vec2, Vec2];
  /** Signed distance from the dragged line (hub frame), m: the cross-track error. */
  const across = (p: Vec2) => {
    const [a, b] = lineHub,
      dx = b[0] - a[0],
      dy = b[1] - a[1],
      L = Math.hypot(dx, dy);
    return ((p[0] - a[0]) * -dy + (p[1] - a[1]) * dx) / L;
  };
  const s = await setupHub(scene, workDir, 'precision');
  const [n0, n1] = phaseFrames(scene, 'nodes');
  const [l0, l1] = phaseFrames(scene, 'line');
  const [w0, w1] = phaseFrames(scene, 'wand');
  const dwell = 5;
  const truth = s.rendered.truth;
  const measure = async (): Promise<{ nodes: NodeResult[]; line: LinePoint[] }> => {
    const results: NodeResult[] = [];
    for (const phone of s.phones) {
      const cam = scene.rig.cameras.find((c) => c.slot === phone.slot)!;
      // this camera alone, on the nodes it sees whole
      const from = s.poses.length;
      const times = await play(s, scene, n0, n1, (p) => p === phone, true);
      const got = s.poses.slice(from).filter((p) => (p.pose.cameras ?? []).join() === phone.slot);
      for (let k = 0; k < nodes.length; k++) {
        const f = n0 + k * dwell;
        if (f + dwell > n1) break;
        const ct = cameraTruth(scene, cam, truth[f + 2]).find((t) => t.inFrame);
        if (!ct) continue;
        const ta = times.get(f + 2)!,
          tb = times.get(f + dwell - 1)! + 30;
        const ps = got.filter((p) => (p.pose.timeMs ?? 0) >= ta && (p.pose.timeMs ?? 0) <= tb);
        if (!ps.length) continue;
        const m: Vec2 = [
          ps.reduce((a, p) => a + p.pose.position[0], 0) / ps.length,
          ps.reduce((a, p) => a + p.pose.position[1], 0) / ps.length,
        ];
        const t = truth[f + 2][0].hub;
        const du = ct.centrePx[0] - cam.model.cx,
          dv = ct.centrePx[1] - cam.model.cy;
        results.push({
          slot: phone.slot,
          truth: t,
          measured: m,
          errorM: Math.hypot(m[0] - t[0], m[1] - t[1]),
          centreDistFrac: Math.hypot(du / cam.model.width, dv / cam.model.height) / Math.hypot(0.5, 0.5),
        });
      }
    }
    // both cameras with hand-off, the marker dragged along the line
    const from = s.poses.length;
    const times = await play(s, scene, l0, l1);
    void times;
    const line: LinePoint[] = s.poses.slice(from).map((p) => ({
      x: p.pose.position[0],
      y: p.pose.position[1],
      slots: p.pose.cameras ?? [],
      acrossM: across([p.pose.position[0], p.pose.position[1]]),
    }));
    return { nodes: results, line };
  };
  try {
    const nominal = await measure();
    log(`precision, nominal grid: ${nominal.nodes.length} node measurements, ${nominal.line.length} line poses`);
    await s.admin.request({ type: 'startRegistration' });
    await play(s, scene, w0, w1);
    await s.admin.request({ type: 'acceptRegistration' });
    const acc = s.admin.messages
      .filter((m) => m.type === 'registration' && m.state === 'accepted')
      .at(-1) as unknown as RegistrationMessage;
    const registration = acc.cameras.map((c) => {
      const tr = trueFloorPoseInOriginFrame(scene.rig, c.slot);
      const th = Math.atan2(c.worldFromCamera.R[3], c.worldFromCamera.R[0]);
      const cam = scene.rig.cameras.find((x) => x.slot === c.slot)!;
      return {
        slot: c.slot,
        yawErrDeg: (Math.atan2(Math.sin(th - tr.theta), Math.cos(th - tr.theta)) * 180) / Math.PI,
        posErrMm: Math.hypot(c.worldFromCamera.t[0] - tr.tx, c.worldFromCamera.t[1] - tr.ty) * 1000,
        placedYawDeg: cam.error.yawDeg,
        placedMm: Math.hypot(cam.error.dxM, cam.error.dyM) * 1000,
      };
    });
    log(
      `precision, registration: ${registration.map((r) => `${r.slot} yaw ${r.yawErrDeg.toFixed(3)}° pos ${r.posErrMm.toFixed(2)} mm`).join('; ')}`,
    );
    const registered = await measure();
    return { scene, tileM, nominal, registered, registration, lineHub };
  } finally {
    await s.close();
  }
}
