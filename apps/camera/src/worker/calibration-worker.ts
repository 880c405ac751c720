// The calibration worker: finds the circle-grid sheet in the newest camera frame, auto-captures sharp views in new
// poses, reports coverage, and solves with opencv.js (loaded here only, on first need, never on the tracking path).
import {
  calibrateCamera,
  calibrationCoverage,
  findCircleGrid,
  loadOpenCV,
  type CalibrationView,
  type GridResult,
} from '@roundel/calibration';
import { createDetector, type Detector } from '@roundel/detector';
import { homographyDLT } from '@roundel/geometry';
import { compileWasm } from './compile-wasm.ts';
import type { CalCoverage, CalResult, CalViewSummary, CalWorkerToPage, PageToCalWorker } from './messages.ts';

const scope = self as unknown as DedicatedWorkerGlobalScope;
const post = (m: CalWorkerToPage) => scope.postMessage(m);

/** A pose is new when, against every captured view, the centre moved this fraction of the image diagonal... */
const NEW_CENTRE_FRACTION = 0.08;
/** ...or the grid's size changed by this factor (log ratio)... */
const NEW_SCALE_LOG = 0.15;
/** ...or the sheet's normal turned this many degrees. */
const NEW_TILT_DEG = 10;
/** The grid must sit still between two processed frames (largest corner motion, px) to be captured. */
const STILL_PX = 1.5;

let detector: Detector | null = null;
let grid = { cols: 4, rows: 11, spacingM: 0.02 };
let maxBlurPx = 1.6;
let opencvUrl = '';
let autoCapture = true;
let captureNow = false;
const views: (CalibrationView & { summary: CalViewSummary; normal: [number, number, number] })[] = [];
let viewSize: { width: number; height: number } | null = null;
let previousCorners: [number, number][] | null = null;
const early: PageToCalWorker[] = [];

scope.onmessage = (ev: MessageEvent<PageToCalWorker>) => {
  const m = ev.data;
  if (m.type === 'init') return void init(m);
  if (!detector && (m.type === 'stream' || m.type === 'bitmap')) return void early.push(m);
  handle(m);
};

async function init(m: Extract<PageToCalWorker, { type: 'init' }>): Promise<void> {
  try {
    grid = m.grid;
    maxBlurPx = m.maxBlurPx;
    opencvUrl = m.opencvUrl;
    detector = await createDetector(await compileWasm(m.wasmUrl), { track: false });
    post({ type: 'ready' });
    for (const e of early.splice(0)) handle(e);
  } catch (err) {
    post({ type: 'error', message: `calibration worker failed to load the detector: ${errText(err)}`, fatal: true });
  }
}

const errText = (err: unknown) => String(err instanceof Error ? err.message : err);

function handle(m: PageToCalWorker): void {
  switch (m.type) {
    case 'init':
      return;
    case 'stream':
      return void readStream(m.readable);
    case 'bitmap':
      return void onBitmap(m.bitmap);
    case 'stopStream':
      return stopStream();
    case 'autoCapture':
      autoCapture = m.on;
      return;
    case 'captureNow':
      captureNow = true;
      return;
    case 'reset':
      views.length = 0;
      viewSize = null;
      previousCorners = null;
      return;
    case 'compute':
      return void compute();
  }
}

// ---------------------------------------------------------------- opencv.js, lazily

let opencvLoading: Promise<number> | null = null;
/** How long fetching + initialising opencv.js took, ms (0 until loaded). */
let opencvLoadMs = 0;
/** Loads opencv.js as a classic script (it is a UMD file that sets self.cv in a worker); resolves with the load time, ms. */
function ensureOpenCV(): Promise<number> {
  if (!opencvLoading) {
    opencvLoading = (async () => {
      const t0 = performance.now();
      const g = globalThis as unknown as { cv?: unknown };
      if (!g.cv) {
        const res = await fetch(opencvUrl);
        if (!res.ok) throw new Error(`opencv.js: HTTP ${res.status} for ${opencvUrl}`);
        const text = await res.text();
        // indirect eval = a classic global script; importScripts is not allowed in module workers
        (0, eval)(text);
      }
      if (!g.cv) throw new Error('opencv.js did not define cv');
      await loadOpenCV(g.cv);
      opencvLoadMs = performance.now() - t0;
      return opencvLoadMs;
    })();
    opencvLoading.catch(() => (opencvLoading = null));
  }
  return opencvLoading;
}

let computing = false;
async function compute(): Promise<void> {
  if (computing) return;
  const size = viewSize;
  if (!size || views.length < 5) {
    post({ type: 'error', message: `need at least 5 views to compute, have ${views.length}`, fatal: false });
    return;
  }
  computing = true;
  post({ type: 'computing' });
  try {
    await ensureOpenCV();
    const t0 = performance.now();
    const r = await calibrateCamera(
      views.map((v) => ({ imagePoints: v.imagePoints, objectPoints: v.objectPoints, dotAreasPx: v.dotAreasPx, name: v.name })),
      size.width,
      size.height,
    );
    const result: CalResult = {
      camera: r.camera,
      rms: r.rms,
      viewsUsed: r.views.length,
      dropped: r.dropped.map((d) => ({ index: d.index, reason: d.reason })),
      std: { fx: r.std.fx, fy: r.std.fy, cx: r.std.cx, cy: r.std.cy },
      solveMs: performance.now() - t0,
      loadMs: opencvLoadMs,
    };
    post({ type: 'result', result });
  } catch (err) {
    post({ type: 'error', message: `calibration failed: ${errText(err)}`, fatal: false });
  } finally {
    computing = false;
  }
}

// ---------------------------------------------------------------- frames (newest only)

let reader: ReadableStreamDefaultReader<VideoFrame> | null = null;
let latest: VideoFrame | null = null;
let wake: (() => void) | null = null;

function stopStream(): void {
  const r = reader;
  reader = null;
  if (r) r.cancel().catch(() => {});
  latest?.close();
  latest = null;
  wake?.();
}

async function readStream(readable: ReadableStream<VideoFrame>): Promise<void> {
  stopStream();
  const r = readable.getReader();
  reader = r;
  void processLoop(r);
  try {
    for (;;) {
      const { value, done } = await r.read();
      if (done || reader !== r) {
        value?.close();
        break;
      }
      latest?.close();
      latest = value;
      wake?.();
    }
  } catch (err) {
    if (reader === r) post({ type: 'error', message: `camera stream ended: ${String(err)}`, fatal: false });
  }
  if (reader === r) reader = null;
  wake?.();
}

async function processLoop(r: ReadableStreamDefaultReader<VideoFrame>): Promise<void> {
  while (reader === r) {
    if (!latest) {
      await new Promise<void>((resolve) => (wake = resolve));
      wake = null;
      continue;
    }
    // let queued reads land so we take the newest frame
    await new Promise((res) => setTimeout(res, 0));
    const frame = latest;
    latest = null;
    if (!frame) continue;
    try {
      const { luma, width, height, stride } = await grabLuma(frame);
      frame.close();
      processLuma(luma, width, height, stride);
    } catch (err) {
      post({ type: 'error', message: `frame failed: ${errText(err)}`, fatal: false });
    } finally {
      frame.close();
    }
  }
}

const YUV = new Set<string>(['I420', 'I420A', 'I422', 'I444', 'NV12']);
let buf = new Uint8Array(0);
let grey = new Uint8Array(0);
let canvas: OffscreenCanvas | null = null;
let ctx: OffscreenCanvasRenderingContext2D | null = null;

async function grabLuma(frame: VideoFrame): Promise<{ luma: Uint8Array; width: number; height: number; stride: number }> {
  const rect = frame.visibleRect ?? { x: 0, y: 0, width: frame.codedWidth, height: frame.codedHeight };
  const r = { x: rect.x, y: rect.y, width: rect.width, height: rect.height };
  if (frame.format && YUV.has(frame.format)) {
    const n = frame.allocationSize({ rect: r });
    if (buf.length < n) buf = new Uint8Array(n);
    const layout = await frame.copyTo(buf, { rect: r });
    return { luma: buf.subarray(layout[0].offset), width: r.width, height: r.height, stride: layout[0].stride };
  }
  return { luma: rgbaToGrey(drawRGBA(frame, r.width, r.height), r.width, r.height), width: r.width, height: r.height, stride: r.width };
}

function drawRGBA(src: CanvasImageSource, w: number, h: number): Uint8ClampedArray {
  if (!canvas || canvas.width !== w || canvas.height !== h) {
    canvas = new OffscreenCanvas(w, h);
    ctx = canvas.getContext('2d', { willReadFrequently: true });
  }
  if (!ctx) throw new Error('OffscreenCanvas 2d context unavailable');
  ctx.drawImage(src, 0, 0, w, h);
  return ctx.getImageData(0, 0, w, h).data;
}

function rgbaToGrey(rgba: Uint8ClampedArray, w: number, h: number): Uint8Array {
  if (grey.length < w * h) grey = new Uint8Array(w * h);
  for (let i = 0, j = 0; i < w * h; i++, j += 4) grey[i] = (77 * rgba[j] + 150 * rgba[j + 1] + 29 * rgba[j + 2]) >> 8;
  return grey;
}

async function onBitmap(bitmap: ImageBitmap): Promise<void> {
  try {
    const w = bitmap.width,
      h = bitmap.height;
    processLuma(rgbaToGrey(drawRGBA(bitmap, w, h), w, h), w, h, w);
  } catch (err) {
    post({ type: 'error', message: `frame failed: ${errText(err)}`, fatal: false });
  } finally {
    bitmap.close();
    scope.postMessage({ type: 'bitmapDone' } satisfies CalWorkerToPage);
  }
}

// ---------------------------------------------------------------- grid, auto-capture, coverage

/** Outer corners of the grid in OpenCV order: first and last point of the first and the last row. */
function corners(points: [number, number][]): [number, number][] {
  const { cols, rows } = grid;
  return [points[0], points[cols - 1], points[(rows - 1) * cols + cols - 1], points[(rows - 1) * cols]];
}

/** Sheet normal in the camera frame from the plane-to-image homography, with an approximate lens (f = 0.8 × the larger side). */
function sheetNormal(v: CalibrationView, width: number, height: number): [number, number, number] {
  const f = 0.8 * Math.max(width, height),
    cx = (width - 1) / 2,
    cy = (height - 1) / 2;
  const img = v.imagePoints.map(([u, w]) => [(u - cx) / f, (w - cy) / f] as [number, number]);
  const H = homographyDLT(
    v.objectPoints.map((p) => [p[0], p[1]] as [number, number]),
    img,
  ) as number[];
  const r1 = [H[0], H[3], H[6]],
    r2 = [H[1], H[4], H[7]];
  let n: [number, number, number] = [r1[1] * r2[2] - r1[2] * r2[1], r1[2] * r2[0] - r1[0] * r2[2], r1[0] * r2[1] - r1[1] * r2[0]];
  const len = Math.hypot(...n);
  n = [n[0] / len, n[1] / len, n[2] / len];
  return n[2] < 0 ? [-n[0], -n[1], -n[2]] : n;
}

function summary(points: [number, number][], normal: [number, number, number], blurPx: number): CalViewSummary {
  const c = corners(points);
  let area = 0;
  for (let i = 0; i < 4; i++) {
    const [x0, y0] = c[i],
      [x1, y1] = c[(i + 1) % 4];
    area += x0 * y1 - x1 * y0;
  }
  const cx = points.reduce((s, p) => s + p[0], 0) / points.length,
    cy = points.reduce((s, p) => s + p[1], 0) / points.length;
  return {
    centrePx: [cx, cy],
    sizePx: Math.sqrt(Math.abs(area) / 2),
    tiltDeg: (Math.acos(Math.min(1, normal[2])) * 180) / Math.PI,
    blurPx,
  };
}

/** True when some captured view has nearly the same centre, scale and tilt (so this view would add little). */
function samePose(s: CalViewSummary, n: [number, number, number], width: number, height: number): boolean {
  const diag = Math.hypot(width, height);
  return views.some((v) => {
    const dc = Math.hypot(s.centrePx[0] - v.summary.centrePx[0], s.centrePx[1] - v.summary.centrePx[1]) / diag;
    const ds = Math.abs(Math.log(s.sizePx / v.summary.sizePx));
    const dot = n[0] * v.normal[0] + n[1] * v.normal[1] + n[2] * v.normal[2];
    const dt = (Math.acos(Math.min(1, dot)) * 180) / Math.PI;
    return dc < NEW_CENTRE_FRACTION && ds < NEW_SCALE_LOG && dt < NEW_TILT_DEG;
  });
}

function coverage(width: number, height: number): CalCoverage {
  const c = calibrationCoverage(views, width, height);
  return {
    cells: c.cells.map((x) => ({ x0: x.x0, y0: x.y0, x1: x.x1, y1: x.y1, views: x.views, covered: x.covered })),
    tilts: c.tilts,
    missing: c.missing,
    complete: c.complete,
  };
}

function processLuma(luma: Uint8Array, width: number, height: number, stride: number): void {
  if (!detector) return;
  if (viewSize && (viewSize.width !== width || viewSize.height !== height)) {
    // another resolution: views of different sizes cannot be solved together
    views.length = 0;
    previousCorners = null;
  }
  const t0 = performance.now();
  let r: GridResult;
  try {
    r = findCircleGrid(detector, luma, width, height, { ...grid, stride });
  } catch (err) {
    post({ type: 'error', message: `grid search failed: ${errText(err)}`, fatal: false });
    return;
  }
  const gridMs = performance.now() - t0;
  let skip = '';
  let captured = false;
  let points: [number, number][];
  if (r.ok) {
    points = r.imagePoints.map((p) => [p[0], p[1]]);
    const c = corners(points);
    const motion = previousCorners
      ? Math.max(...c.map((p, i) => Math.hypot(p[0] - previousCorners![i][0], p[1] - previousCorners![i][1])))
      : Infinity;
    previousCorners = c;
    const view: CalibrationView = {
      imagePoints: r.imagePoints,
      objectPoints: r.objectPoints,
      dotAreasPx: r.dotAreasPx,
      name: `view ${views.length + 1}`,
    };
    const n = sheetNormal(view, width, height);
    const s = summary(points, n, r.quality.blurPx);
    const forced = captureNow;
    captureNow = false;
    if (!autoCapture && !forced) skip = '';
    else if (r.quality.blurPx > maxBlurPx && !forced) skip = 'blurred';
    else if (motion > STILL_PX && !forced) skip = 'moving';
    else if (samePose(s, n, width, height) && !forced) skip = 'samePose';
    else {
      views.push({ ...view, summary: s, normal: n });
      viewSize = { width, height };
      captured = true;
      // warm opencv.js up in the background once there is something to solve
      if (views.length === 3)
        void ensureOpenCV().catch((err) => post({ type: 'error', message: `opencv.js failed to load: ${errText(err)}`, fatal: false }));
    }
  } else {
    previousCorners = null;
    points = r.found.map((p) => [p[0], p[1]]);
  }
  post({
    type: 'grid',
    width,
    height,
    ok: r.ok,
    reason: r.ok ? '' : r.reason,
    code: r.ok ? 'ok' : r.code,
    points,
    cols: grid.cols,
    blurPx: r.quality?.blurPx ?? null,
    skip,
    captured,
    views: views.map((v) => v.summary),
    coverage: coverage(width, height),
    gridMs,
  });
}
