// bench:hub's load: N virtual cameras in a grid at 30 Hz, each reporting its own target circling in its view, and the
// coordinator-only mode that feeds them straight to the Coordinator.
import { computeEdgeDistances, type Detections, type GridConfig, slotId } from '@roundel/protocol';
import { Coordinator } from '../coord/index.ts';

export const FPS = 30;
/** Frames are sent this long before measuring starts (tracks confirmed, JIT warm). */
export const WARMUP_MS = 2000;
export const HEIGHT_M = 2;
export const SPACING: [number, number] = [2.2, 1.6];
export const CAM = { width: 640, height: 480, fx: 500, fy: 500, cx: 319.5, cy: 239.5 };

export interface Row {
  mode: string;
  cameras: number;
  cpuPct: number;
  usPerMsg: number;
  p50: number;
  p99: number;
  max: number;
  loopLagP99: number;
  e2eP50: number;
  e2eP99: number;
  rssMB: number;
  heapMB: number;
  poses: number;
  notes: string;
}

export function gridFor(n: number): GridConfig {
  const cols = Math.min(32, Math.ceil(Math.sqrt(n)));
  const rows = Math.ceil(n / cols);
  if (rows > 32) throw new Error(`--sizes: at most 1024 cameras (32 × 32 grid), got ${n}`);
  return { rows, cols, spacingM: SPACING, cameraHeightM: HEIGHT_M };
}

export const slotOf = (i: number, g: GridConfig) => slotId(Math.floor(i / g.cols), i % g.cols);

/** What camera i reports at time tMs: its own target circling 5 cm around the centre of its view. */
export function detections(i: number, frameId: number, tMs: number): Detections {
  const a = (2 * Math.PI * tMs) / 4000 + i;
  const x = 0.05 * Math.cos(a) + 0.3 * Math.sin(i),
    y = 0.05 * Math.sin(a);
  const u = (CAM.fx * x) / HEIGHT_M + CAM.cx,
    v = (CAM.fy * y) / HEIGHT_M + CAM.cy,
    r = (CAM.fx * 0.061) / HEIGHT_M;
  const ellipse = { cx: u, cy: v, a: r, b: r, angle: 0 };
  return {
    type: 'detections',
    frameId,
    captureTimeMs: tMs,
    frameWidth: CAM.width,
    frameHeight: CAM.height,
    processingMs: 0,
    targets: [
      {
        ellipse,
        u,
        v,
        positionCam: [x, y, HEIGHT_M],
        normalCam: [0, 0, -1],
        stdM: [0.0004, 0.0004, 0.013],
        edgeDistances: computeEdgeDistances(ellipse, CAM.width, CAM.height),
        score: 0.95,
      },
    ],
  };
}

export function percentile(sorted: number[], p: number): number {
  if (!sorted.length) return NaN;
  return sorted[Math.min(sorted.length - 1, Math.floor((p / 100) * sorted.length))];
}

// ------------------------------------------------------------------ coordinator only

export function runCoordinator(n: number, seconds: number): Row {
  const grid = gridFor(n);
  const coord = new Coordinator({ grid, now: () => 0 });
  for (let i = 0; i < n; i++) coord.addCamera(slotOf(i, grid));
  const phase = Array.from({ length: n }, (_, i) => (((i * 7919) % 1000) / 1000) * (1000 / FPS));
  const frames = Math.round((seconds + 1) * FPS);
  const warm = FPS;
  // Pass 1 builds the messages only; pass 2 also runs the coordinator and serialises the poses message. CPU = difference.
  const pass = (withCoordinator: boolean) => {
    const lat: number[] = [];
    let poses = 0;
    let cpu0 = process.cpuUsage();
    for (let f = 0; f < frames; f++) {
      if (f === warm) cpu0 = process.cpuUsage();
      const base = 1_000_000 + (f * 1000) / FPS;
      for (let i = 0; i < n; i++) {
        const t = base + phase[i];
        const msg = detections(i, f, t);
        if (!withCoordinator) continue;
        const t0 = performance.now();
        const r = coord.onDetections(slotOf(i, grid), msg, t + 1);
        if (r.poses.length) JSON.stringify({ type: 'poses', timeMs: t + 1, targets: r.poses });
        const dt = performance.now() - t0;
        if (f >= warm) {
          lat.push(dt);
          poses += r.poses.length;
        }
      }
      if (withCoordinator && f % 3 === 0) coord.tick(base);
    }
    const c = process.cpuUsage(cpu0);
    return { cpuMs: (c.user + c.system) / 1000, lat, poses };
  };
  const baseline = pass(false);
  const full = pass(true);
  const lat = full.lat.sort((a, b) => a - b);
  const mem = process.memoryUsage();
  return {
    mode: 'coordinator only',
    cameras: n,
    cpuPct: (100 * Math.max(0, full.cpuMs - baseline.cpuMs)) / (seconds * 1000),
    usPerMsg: (1000 * Math.max(0, full.cpuMs - baseline.cpuMs)) / Math.max(1, full.lat.length),
    p50: percentile(lat, 50),
    p99: percentile(lat, 99),
    max: lat[lat.length - 1],
    loopLagP99: NaN,
    e2eP50: NaN,
    e2eP99: NaN,
    rssMB: mem.rss / 2 ** 20,
    heapMB: mem.heapUsed / 2 ** 20,
    poses: full.poses,
    notes: `${coord.tracks().length} tracks; ${seconds} s of frames replayed as fast as possible; CPU = (run − message building) / ${seconds} s; latency = onDetections + JSON of the poses message; no sockets`,
  };
}

// ------------------------------------------------------------------ real hub over sockets
