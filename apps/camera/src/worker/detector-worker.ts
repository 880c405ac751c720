// The detector worker: reads VideoFrames (or fallback ImageBitmaps), always processes the newest one, and posts results.
import { DEFAULT_DETECTOR_SETTINGS } from '@roundel/protocol';
import { createDetector, i420Bytes, type Detector, type DetectionResult } from '@roundel/detector';
import { defaultCameraModel, type CameraModel } from '@roundel/geometry';
import { cameraForFrame, locateTargets } from './locate.ts';
import { benchFrames } from './bench-frames.ts';
import { compileWasm } from './compile-wasm.ts';
import { CaptureClock } from './capture-clock.ts';
import {
  emptyCounters,
  type DetectorPatch,
  type FrameResult,
  type LocateSettings,
  type PageToWorker,
  type WorkerCounters,
  type WorkerToPage,
} from './messages.ts';

const scope = self as unknown as DedicatedWorkerGlobalScope;
const post = (m: WorkerToPage, transfer: Transferable[] = []) => scope.postMessage(m, transfer);

let detector: Detector | null = null;
// Until init: the protocol's defaults (the page sends the hub's settings with init).
let locate: LocateSettings = {
  outerDiameterM: DEFAULT_DETECTOR_SETTINGS.outerDiameterM,
  innerDiameterM: DEFAULT_DETECTOR_SETTINGS.innerDiameterM,
  pixelNoisePx: DEFAULT_DETECTOR_SETTINGS.pixelNoisePx,
};
let calibration: CameraModel | null = null;
let paused = false;
/** The current stream's capture clock (capture-clock.ts): its frames' timestamps onto the epoch clock. */
let clock = new CaptureClock();

const counters: WorkerCounters = emptyCounters();
/** Messages that arrived before the detector was ready (streams, bitmaps) are replayed in order after init. */
const early: PageToWorker[] = [];

// Attached before any await, so nothing the page posts is lost.
scope.onmessage = (ev: MessageEvent<PageToWorker>) => {
  const m = ev.data;
  if (m.type === 'init') return void init(m);
  if (!detector && (m.type === 'stream' || m.type === 'bitmap')) return void early.push(m);
  handle(m);
};

async function init(m: Extract<PageToWorker, { type: 'init' }>): Promise<void> {
  try {
    locate = m.locate;
    detector = await createDetector(await compileWasm(m.wasmUrl), detectorOptions(m.detector));
    post({ type: 'ready' });
    for (const e of early.splice(0)) handle(e);
  } catch (err) {
    post({ type: 'error', message: `detector failed to load: ${String(err instanceof Error ? err.message : err)}`, fatal: true });
  }
}

function detectorOptions(p: DetectorPatch): DetectorPatch {
  const o: DetectorPatch = { ...p };
  if (o.minOuterPixels !== undefined) o.minOuterPixels = Math.max(8, Math.round(o.minOuterPixels));
  return o;
}

function handle(m: PageToWorker): void {
  switch (m.type) {
    case 'init':
      return;
    case 'stream':
      return void readStream(m.readable);
    case 'bitmap':
      return void onBitmap(m.bitmap, m.captureTimeMs);
    case 'presented':
      return void clock.notePresented(m.frames);
    case 'setPaused':
      paused = m.paused;
      counters.paused = paused;
      if (!paused) lastTimestampUs = -1;
      if (paused && latest) {
        latest.close();
        latest = null;
        counters.skippedPaused++;
      }
      return;
    case 'settings':
      locate = m.locate;
      try {
        detector?.setOptions(detectorOptions(m.detector));
      } catch (err) {
        post({ type: 'error', message: `settings rejected: ${String(err instanceof Error ? err.message : err)}`, fatal: false });
      }
      return;
    case 'camera':
      calibration = m.camera;
      return;
    case 'frameRate':
      if (m.fps > 0 && m.fps < 1000) periodUs = 1e6 / m.fps;
      return;
    case 'stopStream':
      stopStream();
      return;
    case 'benchFrames':
      if (!detector) return post({ type: 'error', message: 'benchFrames: detector not ready', fatal: false });
      return post({ type: 'benchResult', results: benchFrames(detector, locate, m.sizes, m.frames) });
  }
}

// ---------------------------------------------------------------- newest-frame queue (MediaStreamTrackProcessor path)

let reader: ReadableStreamDefaultReader<VideoFrame> | null = null;
/** The newest unprocessed frame; a newer arrival closes it. */
let latest: VideoFrame | null = null;
let wake: (() => void) | null = null;
let processing = false;

function stopStream(): void {
  const r = reader;
  reader = null;
  if (r) r.cancel().catch(() => {});
  if (latest) {
    latest.close();
    latest = null;
  }
}

async function readStream(readable: ReadableStream<VideoFrame>): Promise<void> {
  stopStream();
  clock = new CaptureClock(); // a new stream may run on another clock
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
      counters.framesRead++;
      countGap(value.timestamp);
      clock.noteArrival(value.timestamp, performance.timeOrigin + performance.now());
      if (paused) {
        value.close();
        counters.skippedPaused++;
        continue;
      }
      if (latest) {
        latest.close();
        counters.skippedStale++;
      }
      latest = value;
      wake?.();
    }
  } catch (err) {
    if (reader === r) post({ type: 'error', message: `camera stream ended: ${String(err)}`, fatal: false });
  }
  if (reader === r) reader = null;
  wake?.();
}

let lastTimestampUs = -1;
/** The camera's nominal frame interval, µs (from the page's getSettings().frameRate). */
let periodUs = 1e6 / 30;
function countGap(timestampUs: number): void {
  const gap = timestampUs - lastTimestampUs;
  lastTimestampUs = timestampUs;
  if (!paused && gap > 0 && gap < 2_000_000) counters.sourceDropped += Math.max(0, Math.round(gap / periodUs) - 1);
}

/** A macrotask yield: lets already-queued stream reads resolve (so `latest` is the newest) before processing. */
const channel = new MessageChannel();
let yielded: (() => void) | null = null;
channel.port1.onmessage = () => {
  const f = yielded;
  yielded = null;
  f?.();
};
const yieldTask = () =>
  new Promise<void>((resolve) => {
    yielded = resolve;
    channel.port2.postMessage(0);
  });

async function processLoop(r: ReadableStreamDefaultReader<VideoFrame>): Promise<void> {
  while (reader === r) {
    if (!latest) {
      await new Promise<void>((resolve) => (wake = resolve));
      wake = null;
      continue;
    }
    await yieldTask();
    const frame = latest;
    latest = null;
    if (!frame) continue;
    try {
      await processVideoFrame(frame);
    } catch (err) {
      post({ type: 'error', message: `frame failed: ${String(err instanceof Error ? err.message : err)}`, fatal: false });
    } finally {
      frame.close();
    }
  }
}

const YUV = new Set<string>(['I420', 'I420A', 'I422', 'I444', 'NV12']);
let frameBuf = new Uint8Array(0);
let canvas: OffscreenCanvas | null = null;
let ctx2d: OffscreenCanvasRenderingContext2D | null = null;
let rgbaCopyWorks = true;

function ensureBuf(n: number): Uint8Array {
  if (frameBuf.length < n) frameBuf = new Uint8Array(n);
  return frameBuf;
}

/** Capture time on the epoch clock, from the frame's own timestamp (on the performance clock, or mapped onto it). */
function captureTimeMs(timestampUs: number): number {
  const r = clock.epochOf(timestampUs, performance.timeOrigin + performance.now(), performance.timeOrigin);
  counters.clock = r.source;
  const o = clock.offset();
  counters.clockLeadMs = o?.source === 'presented' ? clock.arrivalOffsetMs()! - o.ms : null;
  return r.ms;
}

async function processVideoFrame(frame: VideoFrame): Promise<void> {
  if (!detector) return;
  const t0 = performance.now();
  const rect = frame.visibleRect ?? { x: 0, y: 0, width: frame.codedWidth, height: frame.codedHeight };
  const w = rect.width,
    h = rect.height;
  const format = frame.format ?? 'unknown';
  const capture = captureTimeMs(frame.timestamp);
  let result: DetectionResult;
  let path: FrameResult['path'];
  let t1: number;
  const inPlace = format === 'I420' || format === 'NV12' ? inPlaceLayout(detector, format, w, h) : null;
  if (inPlace) {
    // the luma lands straight in the detector's own plane (stride = width), the chroma after it, where it is ignored
    await frame.copyTo(inPlace.plane, { rect: { x: rect.x, y: rect.y, width: w, height: h }, layout: inPlace.layout });
    frame.close();
    t1 = performance.now();
    if (inPlace.plane.byteLength === 0) return; // wasm memory grew during the copy (another resolution): drop this frame
    result = detector.detect(inPlace.plane, w, h, w);
    path = 'in-place';
  } else if (YUV.has(format)) {
    // plane 0 of every 8-bit YUV format is the grey image; copy the visible rect and use its layout
    const r = { x: rect.x, y: rect.y, width: w, height: h };
    const buf = ensureBuf(frame.allocationSize({ rect: r }));
    const layout = await frame.copyTo(buf, { rect: r });
    // give the camera its buffer back at once: a held VideoFrame starves the capture pool and the camera drops frames
    frame.close();
    t1 = performance.now();
    const luma = layout[0].offset === 0 ? buf : buf.subarray(layout[0].offset);
    result = detector.detect(luma, w, h, layout[0].stride);
    path = 'luma';
  } else {
    const rgba = await frameToRGBA(frame, w, h);
    frame.close();
    t1 = performance.now();
    result = detector.detectRGBA(rgba, w, h);
    path = 'rgba';
  }
  finish(result, t0, t1, capture, w, h, format, path);
}

/** copyTo layout of the last in-place frame (rebuilt only when the size or format changes). */
let planeLayout: { key: string; layout: PlaneLayout[] } | null = null;

/**
 * The detector's frame plane with a copyTo layout that puts the luma at offset 0, stride = width, and the chroma after
 * it; null when the plane has no room for the chroma (the frame is then copied and the luma copied again).
 */
function inPlaceLayout(d: Detector, format: 'I420' | 'NV12', w: number, h: number): { plane: Uint8Array; layout: PlaneLayout[] } | null {
  const plane = d.frameBuffer(w, h);
  if (plane.length < i420Bytes(w, h)) return null;
  const key = `${format} ${w}x${h}`;
  if (planeLayout?.key !== key) {
    const cw = Math.ceil(w / 2),
      ch = Math.ceil(h / 2);
    const layout: PlaneLayout[] =
      format === 'I420'
        ? [
            { offset: 0, stride: w },
            { offset: w * h, stride: cw },
            { offset: w * h + cw * ch, stride: cw },
          ]
        : [
            { offset: 0, stride: w },
            { offset: w * h, stride: 2 * cw },
          ];
    planeLayout = { key, layout };
  }
  return { plane, layout: planeLayout.layout };
}

async function frameToRGBA(frame: VideoFrame, w: number, h: number): Promise<Uint8Array | Uint8ClampedArray> {
  if (rgbaCopyWorks) {
    try {
      const buf = ensureBuf(w * h * 4);
      await frame.copyTo(buf, { rect: frame.visibleRect ?? undefined, format: 'RGBA' } as VideoFrameCopyToOptions);
      return buf.subarray(0, w * h * 4);
    } catch {
      rgbaCopyWorks = false;
    }
  }
  return drawToRGBA(frame, w, h);
}

function drawToRGBA(src: CanvasImageSource, w: number, h: number): Uint8ClampedArray {
  if (!canvas || canvas.width !== w || canvas.height !== h) {
    canvas = new OffscreenCanvas(w, h);
    ctx2d = canvas.getContext('2d', { willReadFrequently: true });
  }
  if (!ctx2d) throw new Error('OffscreenCanvas 2d context unavailable');
  ctx2d.drawImage(src, 0, 0, w, h);
  return ctx2d.getImageData(0, 0, w, h).data;
}

// ---------------------------------------------------------------- fallback path (requestVideoFrameCallback + ImageBitmap)

async function onBitmap(bitmap: ImageBitmap, capture: number): Promise<void> {
  counters.framesRead++;
  try {
    if (paused || !detector || processing) {
      counters.skippedPaused += paused ? 1 : 0;
      return;
    }
    processing = true;
    const t0 = performance.now();
    const w = bitmap.width,
      h = bitmap.height;
    const rgba = drawToRGBA(bitmap, w, h);
    const t1 = performance.now();
    finish(detector.detectRGBA(rgba, w, h), t0, t1, capture, w, h, 'bitmap', 'rgba');
  } catch (err) {
    post({ type: 'error', message: `frame failed: ${String(err instanceof Error ? err.message : err)}`, fatal: false });
  } finally {
    processing = false;
    bitmap.close();
    post({ type: 'bitmapDone' });
  }
}

// ---------------------------------------------------------------- results

function finish(
  result: DetectionResult,
  t0: number,
  t1: number,
  capture: number,
  w: number,
  h: number,
  pixelFormat: string,
  path: FrameResult['path'],
): void {
  const t2 = performance.now();
  const cal = cameraForFrame(calibration, w, h);
  const targets = locateTargets(result.targets, cal ?? defaultCameraModel(w, h), locate, w, h);
  const t3 = performance.now();
  const frameResult: FrameResult = {
    frameId: counters.processed,
    captureTimeMs: capture,
    width: w,
    height: h,
    pixelFormat,
    path,
    uncalibrated: cal === null,
    targets,
    timings: { grabMs: t1 - t0, detectMs: t2 - t1, locateMs: t3 - t2, totalMs: t3 - t0 },
    detectorMs: result.stats.timingsMs,
    fullScan: result.stats.fullScan,
  };
  counters.processed++;
  post({ type: 'frame', result: frameResult, counters: { ...counters } });
}

setInterval(() => post({ type: 'counters', counters: { ...counters } }), 500);
