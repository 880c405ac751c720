import { defaultOptions, mergeOptions, type DetectorOptions, type DetectorOptionsPatch } from './options.ts';
import { decodeIds, type IdFields } from './ids.ts';

export { defaultOptions, type DetectorOptions, type DetectorOptionsPatch } from './options.ts';
// Marker IDs (README-ids.md): code sets, decoding, and the pose/yaw helpers that use a decoded code.
export * from './idcode.ts';
export * from './decode.ts';
export * from './ids.ts';

/** URL of the compiled detector (build with `npm run build:wasm`); Node reads it with readFileSync, the browser fetches it. */
export const detectorWasmUrl = new URL('../build/detector.wasm', import.meta.url);

/** Ellipse in pixels: semi-axes a >= b > 0, angle of the a axis from +u toward +v, radians in (-pi/2, pi/2]. */
export interface Ellipse { cx: number; cy: number; a: number; b: number; angle: number }

/** One detected marker; with options.ids (default on) also id (number | null = unknown), idConfidence, idReason, yaw, code. */
export interface Target extends IdFields {
  /** Sub-pixel ellipse of the black ring's outer edge (OpenCV pixel convention: pixel column i is centred at u = i). */
  outer: Ellipse;
  /** Sub-pixel ellipse of the white inner disc. */
  inner: Ellipse;
  /** Pixel count of the black ring segment. */
  outerPixels: number;
  /** Pixel count of the white disc segment. */
  innerPixels: number;
  /** Mean grey of the ring and of the disc segments, 0..255. */
  ringBrightness: number; discBrightness: number;
  /** Grey threshold the segmentation used, 0..255. */
  threshold: number;
  /** 0..1, higher = more marker-like (area ratio, edge fit, inliers, concentricity). */
  score: number;
  /** Bounding box of the ring segment, inclusive pixel indices. */
  bbox: { x0: number; y0: number; x1: number; y1: number };
  /** Edge blur estimate (Gaussian sigma equivalent of the 20-80% edge width), px. */
  blurSigmaPx: number;
  /** b/a of the inner ellipse seen in the frame where the outer one is a unit circle (1 = projected concentric circles). */
  innerRoundness: number;
}

export interface DetectionStats {
  width: number; height: number;
  /** Pixels whose class a flood fill evaluated (each at most four times, usually once). */
  pixelsVisited: number;
  /** Pixels labelled by fills. */
  pixelsFilled: number;
  /** Dark segments filled / reaching the inner-disc test / reaching refinement. */
  segments: number; candidates: number; refined: number;
  /** Per-stage wall time, ms: copy (frame into wasm), track (tracked targets), prescan (threshold map), scan (full scan incl. refinement), ids (ID decoding), total. */
  timingsMs: { total: number; copy: number; track: number; prescan: number; scan: number; ids: number };
  /** Whether the full-frame scan ran this frame. */
  fullScan: boolean;
  /** Tracks searched / found in their windows. */
  tracked: number; trackedFound: number;
  /** Tracks found by the fast path (refined from the predicted ellipses, no fills) / of those, refined a second time because the prediction was off by > 0.5 px. */
  trackedFast: number; trackedRefits: number;
  /** Candidate rejections by reason code (see README). */
  rejections: Record<number, number>;
}

export interface DetectionDebug {
  /** Local threshold per 16x16 block (row-major, blocksWide x blocksHigh); only after a full scan. */
  thresholdMap: Uint8Array; contrastMap: Uint8Array; blocksWide: number; blocksHigh: number;
  /** 1 where a pixel was labelled this frame by any fill, or (before a full scan after tracking) inside a target already found (packed width x height). */
  labelled: Uint8Array;
}

export interface DetectionResult { targets: Target[]; stats: DetectionStats; debug?: DetectionDebug }

export interface Blob {
  /** Centre (sub-pixel: edge-refined ellipse centre when `refined`, else the pixel centroid). */
  cx: number; cy: number;
  pixels: number;
  /** Semi-axes and angle (edge fit when refined, else 2*sqrt(covariance eigenvalues)). */
  a: number; b: number; angle: number;
  /** Mean grey of the blob's pixels. */
  mean: number;
  bbox: { x0: number; y0: number; x1: number; y1: number };
  refined: boolean;
  threshold: number;
}

export interface FindBlobsOptions {
  /** true (default): dark blobs on a bright background; false: bright blobs. */
  dark?: boolean;
  /** Pixel-count range of reported blobs; default 8 .. 1/4 of the frame. */
  minPixels?: number; maxPixels?: number;
  /** 'auto' (default) = local threshold map; a number = one global grey threshold (pixels below are dark). */
  threshold?: 'auto' | number;
  /** Stop after this many blobs; default 4096. */
  maxBlobs?: number;
}

/** What `explain()` answers for one point: which test ended the segment nearest to it. */
export interface Explanation {
  /** Rejection code (README; `rejectionReasons`), -1 = the segment was accepted as a target, null = no segment near the point. */
  code: number | null;
  /** The code in words. */
  reason: string;
  /** Centroid of that dark segment and its radius (half its mean box side), px; null with no segment. */
  segment: { cx: number; cy: number; radiusPx: number } | null;
}

/** What each rejection code (stats.rejections, explain()) means. */
export const rejectionReasons: Readonly<Record<number, string>> = Object.freeze({
  [-1]: 'accepted', 0: 'small', 1: 'large', 2: 'box', 3: 'centre not white', 4: 'disc not enclosed', 5: 'coarse ratio', 6: 'contrast',
  7: 'circularity', 8: 'disc circularity', 9: 'concentricity', 10: 'outer inliers', 11: 'inner inliers', 12: 'outer RMS', 13: 'inner RMS',
  14: 'ratio', 15: 'refined concentricity', 16: 'inner not similar', 17: 'score', 18: 'results full', 19: 'cut by tracking window',
  20: 'outer edge', 21: 'outer fit', 22: 'inner edge', 23: 'inner fit', 24: 'dirty margin', 25: 'duplicate', 26: 'blurred letter',
});

export interface Detector {
  /** Finds every roundel in a luma plane; stride (bytes per row) defaults to width. */
  detect(luma: Uint8Array, width: number, height: number, stride?: number): DetectionResult;
  /** Same on RGBA pixels (converted to luma inside wasm, BT.601); strideBytes defaults to width*4. */
  detectRGBA(rgba: Uint8Array | Uint8ClampedArray, width: number, height: number, strideBytes?: number): DetectionResult;
  /** Dark (or bright) connected segments, e.g. the dots of a calibration grid. Does not touch tracking state. */
  findBlobs(luma: Uint8Array, width: number, height: number, stride?: number, opts?: FindBlobsOptions): Blob[];
  /**
   * Debugging aid: runs a cold full scan of the frame (tracking state untouched) and answers, for each point
   * (u, v) with its expected outer radius rPx, which test ended the dark segment nearest to it (by centroid
   * distance and size). At most 256 points.
   */
  explain(luma: Uint8Array, width: number, height: number, points: { u: number; v: number; rPx: number }[], stride?: number): Explanation[];
  /** Validates and applies options without re-creating the detector. */
  setOptions(o: DetectorOptionsPatch): void;
  readonly options: DetectorOptions;
  /** Forgets tracking state (the next frame is a cold full scan). */
  reset(): void;
  /** Bytes of wasm memory in use (grows only when the resolution does). */
  readonly memoryBytes: number;
  /**
   * The detector's own frame plane for a width x height frame, inside wasm memory, with room for a whole I420
   * frame: its length is at least `width * height + 2 * ceil(width / 2) * ceil(height / 2)`, the luma first
   * (stride = width), then space for the U and V planes. Write a frame there (e.g. `VideoFrame.copyTo(plane)`
   * of an I420 frame, whose default layout is exactly this) and pass this view to detect() to skip its copy;
   * the detector reads only the luma part and leaves the rest alone. A later call with another size, the
   * first detectRGBA() call, or an option that resizes memory (maxTargets) may grow wasm memory, which
   * detaches this view: ask again then.
   */
  frameBuffer(width: number, height: number): Uint8Array;
}

/** Bytes of an I420 frame: the luma plane, then the two chroma planes at half resolution (rounded up). */
export function i420Bytes(width: number, height: number): number {
  return width * height + 2 * Math.ceil(width / 2) * Math.ceil(height / 2);
}

/** Hard cap on frame size (8192 x 8192 pixels). */
export const maxFramePixels = 8192 * 8192;

// must match assembly/index.ts
const RF = 32;
const BF = 16;
/** Rejection reason codes 0..REJECT_CODES-1 (stats counters 8 on; README lists them). */
const REJECT_CODES = 27;
const P = { ratio: 0, ratioTol: 1, minOuter: 2, maxOuter: 3, minContrast: 4, minRound: 5, circTol: 6, concTol: 7, rays: 8,
  maxRms: 9, minInliers: 10, blockRadius: 11, minScore: 12, blurCorr: 13, maxDirty: 14, trackRays: 15 } as const;
const BISECT = [128, 64, 192, 32, 96, 160, 224, 16, 48, 80, 112, 144, 176, 208, 240];
const MAX_BLOBS = 4096;
const PRF = 8;
const MAX_PROBES = 256;

interface Exports {
  memory: { buffer: ArrayBuffer; grow(pages: number): number };
  heapBase(): number; scratchBytes(): number; recordFields(): number; blobFields(): number;
  setLayout(w: number, h: number, luma: number, label: number, queue: number, blk: number, res: number, rescap: number,
    blob: number, blobcap: number, params: number, scratch: number): void;
  blockBytes(w: number, h: number): number; beginFrame(): void; resultCount(): number; blobResultCount(): number; labelEpoch(): number;
  lumaFromRGBA(rgba: number): void; invertLuma(): void; blockStats(): void;
  blockGridWidth(): number; blockGridHeight(): number;
  scanFull(): number; newLabelEpoch(): void; labelFound(growPx: number): number;
  trackFast(ocx: number, ocy: number, oa: number, ob: number, oang: number, icx: number, icy: number, ia: number, ib: number, iang: number, thr: number): number;
  trackRecentre(ocx: number, ocy: number, oa: number, ob: number, oang: number, icx: number, icy: number, ia: number, ib: number, iang: number, thr: number): number;
  searchTrack(cx: number, cy: number, reach: number, x0: number, y0: number, x1: number, y1: number, thr: number): number;
  searchRegion(x0: number, y0: number, x1: number, y1: number, thr: number): number;
  scanBlobs(thr: number, minPix: number, maxPix: number): number; statsPtr(): number;
  probeFields(): number; setProbes(p: number, n: number): void;
}

interface WasmApi {
  Module: new (bytes: ArrayBuffer | ArrayBufferView) => object;
  Instance: new (m: object, imports: object) => { exports: unknown };
  instantiate(m: object, imports: object): Promise<{ exports: unknown }>;
  compile(bytes: ArrayBuffer | ArrayBufferView): Promise<object>;
}

interface Track {
  cx: number; cy: number; a: number;
  x0: number; y0: number; x1: number; y1: number;
  threshold: number; misses: number;
  /** Last refined ellipses (found tracks only): the fast path refines straight from them. */
  outer?: Ellipse; inner?: Ellipse;
  /** Image motion of the centre per frame, px: the constant-velocity prediction the fast path tries first. */
  vx: number; vy: number;
  /** The motion hypothesis it tries when that prediction misses: zero (stopped) after a fast-path hit, else last frame's measured motion. */
  ax: number; ay: number;
  /** Set while searching: the fast path found it where one of the two motion hypotheses put it (viaAlt: the second one), or after re-centring (found). */
  viaFast: boolean; viaAlt: boolean; found: boolean;
}

const now: () => number = (() => {
  const perf = (globalThis as { performance?: { now(): number } }).performance;
  return perf ? () => perf.now() : () => Date.now();
})();

function checkSize(width: number, height: number): void {
  if (!Number.isInteger(width) || width <= 0) throw new Error(`width must be a positive integer, got ${String(width)}`);
  if (!Number.isInteger(height) || height <= 0) throw new Error(`height must be a positive integer, got ${String(height)}`);
  if (width < 3 || height < 3) throw new Error(`frame must be at least 3x3 pixels, got ${width}x${height}`);
  if (width > 65535 || height > 65535 || width * height > maxFramePixels) {
    throw new Error(`frame ${width}x${height} exceeds the limit of ${maxFramePixels} pixels (8192x8192)`);
  }
}

function checkBuffer(name: string, buf: unknown, width: number, height: number, stride: number, bpp: number, strideName: string): void {
  if (!(buf instanceof Uint8Array || buf instanceof Uint8ClampedArray)) throw new Error(`${name} must be a Uint8Array`);
  if (!Number.isInteger(stride) || stride < width * bpp) {
    throw new Error(`${strideName} must be an integer >= ${width * bpp} (width${bpp > 1 ? ' * 4' : ''}), got ${String(stride)}`);
  }
  const need = stride * (height - 1) + width * bpp;
  if (buf.length < need) {
    throw new Error(`${name} has ${buf.length} bytes, too short for ${width}x${height} with ${strideName} ${stride} (needs ${need})`);
  }
}

/** Instantiates the detector from wasm bytes or a compiled module. */
export async function createDetector(wasm: ArrayBuffer | ArrayBufferView | object, options?: DetectorOptionsPatch): Promise<Detector> {
  const WA = (globalThis as unknown as { WebAssembly: WasmApi }).WebAssembly;
  let module: object;
  if (wasm instanceof ArrayBuffer || ArrayBuffer.isView(wasm)) module = await WA.compile(wasm as ArrayBuffer);
  else if (wasm instanceof WA.Module) module = wasm;
  else throw new Error('createDetector: wasm must be the detector.wasm bytes (ArrayBuffer / Uint8Array) or a WebAssembly.Module');
  const instance = await WA.instantiate(module, { env: { abort: () => { throw new Error('detector.wasm aborted'); } } });
  const ex = instance.exports as Exports;
  if (ex.recordFields() !== RF || ex.blobFields() !== BF || ex.probeFields() !== PRF) {
    throw new Error(`createDetector: detector.wasm lays out ${ex.recordFields()}/${ex.blobFields()}/${ex.probeFields()} fields per target/blob/probe, this wrapper ${RF}/${BF}/${PRF}; rebuild it (npm run build:wasm)`);
  }
  return new RoundelDetector(ex, mergeOptions(defaultOptions, options));
}

class RoundelDetector implements Detector {
  private ex: Exports;
  private opts: DetectorOptions;
  private w = 0;
  private h = 0;
  private capRGBA = 0;
  private lumaP = 0;
  private labelP = 0;
  private blkP = 0;
  private resP = 0;
  private blobP = 0;
  private parP = 0;
  private probeP = 0;
  private rgbaP = 0;
  private u8 = new Uint8Array(0);
  private f64 = new Float64Array(0);
  private i32 = new Int32Array(0);
  private tracks: Track[] = [];
  private frame = 0;

  constructor(ex: Exports, opts: DetectorOptions) {
    this.ex = ex;
    this.opts = opts;
  }

  get options(): DetectorOptions { return { ...this.opts, ids: { ...this.opts.ids } }; }
  get memoryBytes(): number { return this.ex.memory.buffer.byteLength; }

  setOptions(o: DetectorOptionsPatch): void {
    const next = mergeOptions(this.opts, o);
    const capChanged = next.maxTargets !== this.opts.maxTargets;
    this.opts = next;
    if (capChanged && this.w > 0) this.layout(this.w, this.h, this.capRGBA > 0);
    else if (this.w > 0) this.writeParams();
  }

  reset(): void {
    this.tracks = [];
    this.frame = 0;
  }

  /** Reserves memory for a w x h frame (growing first, then re-creating views) and tells wasm the offsets. */
  private layout(w: number, h: number, rgba: boolean): void {
    const n = w * h;
    const align = (x: number) => (x + 15) & ~15;
    let p = align(this.ex.heapBase());
    const parP = p; p += 64 * 8;
    const scrP = p; p = align(p + this.ex.scratchBytes());
    const resP = p; p = align(p + this.opts.maxTargets * RF * 8);
    const blobP = p; p = align(p + MAX_BLOBS * BF * 8);
    const probeP = p; p = align(p + MAX_PROBES * PRF * 8);
    const bn = ((w + 15) >> 4) * ((h + 15) >> 4);
    const blkP = p; p = align(p + this.ex.blockBytes(w, h));
    const lumaP = p; p = align(p + i420Bytes(w, h) + 64); // luma plane, then room for I420 chroma (frameBuffer)
    const labelP = p; p = align(p + n + 32);
    const queueP = p; p = align(p + 4 * n + 16);
    const rgbaP = p; if (rgba) p = align(p + 4 * n + 16);
    const need = p;
    const mem = this.ex.memory;
    if (mem.buffer.byteLength < need) {
      const pages = Math.ceil((need - mem.buffer.byteLength) / 65536);
      try { mem.grow(pages); } catch { throw new Error(`detector: cannot grow wasm memory to ${need} bytes for a ${w}x${h} frame`); }
    }
    this.u8 = new Uint8Array(mem.buffer);
    this.f64 = new Float64Array(mem.buffer);
    this.i32 = new Int32Array(mem.buffer);
    this.w = w; this.h = h; this.capRGBA = rgba ? n : 0;
    this.lumaP = lumaP; this.labelP = labelP; this.blkP = blkP; this.resP = resP; this.blobP = blobP; this.parP = parP; this.probeP = probeP; this.rgbaP = rgbaP;
    this.writeParams();
    this.ex.setLayout(w, h, lumaP, labelP, queueP, blkP, resP, this.opts.maxTargets, blobP, MAX_BLOBS, parP, scrP);
    this.tracks = [];
  }

  private writeParams(): void {
    const o = this.opts;
    const f = this.f64;
    const b = this.parP >> 3;
    const r = o.innerDiameterM / o.outerDiameterM;
    f[b + P.ratio] = r * r;
    f[b + P.ratioTol] = o.ratioTolerance;
    f[b + P.minOuter] = o.minOuterPixels;
    f[b + P.maxOuter] = Math.max(o.minOuterPixels, o.maxOuterFraction * this.w * this.h);
    f[b + P.minContrast] = o.minContrast;
    f[b + P.minRound] = o.minRoundness;
    f[b + P.circTol] = o.circularityTolerance;
    f[b + P.concTol] = o.concentricityTolerance;
    f[b + P.rays] = o.edgeRays;
    f[b + P.maxRms] = o.maxEdgeRms;
    f[b + P.minInliers] = o.minEdgeInliers;
    f[b + P.blockRadius] = o.thresholdRadiusBlocks;
    f[b + P.minScore] = o.minScore;
    f[b + P.blurCorr] = o.blurCorrection ? 0.22 : -1;
    f[b + P.maxDirty] = o.maxDirtyMargin;
    f[b + P.trackRays] = o.trackEdgeRays;
  }

  private prepare(width: number, height: number, rgba: boolean): void {
    if (width !== this.w || height !== this.h || (rgba && this.capRGBA === 0)) this.layout(width, height, rgba || this.capRGBA > 0);
  }

  frameBuffer(width: number, height: number): Uint8Array {
    checkSize(width, height);
    this.prepare(width, height, false);
    return new Uint8Array(this.ex.memory.buffer, this.lumaP, i420Bytes(width, height));
  }

  private copyLuma(luma: Uint8Array, width: number, height: number, stride: number): void {
    if (luma.buffer === this.ex.memory.buffer && luma.byteOffset === this.lumaP && stride === width) return; // frameBuffer(): already in place
    if (stride === width) this.u8.set(luma.subarray(0, width * height), this.lumaP);
    else for (let y = 0; y < height; y++) this.u8.set(luma.subarray(y * stride, y * stride + width), this.lumaP + y * width);
  }

  detect(luma: Uint8Array, width: number, height: number, stride: number = width): DetectionResult {
    checkSize(width, height);
    checkBuffer('luma', luma, width, height, stride, 1, 'stride');
    const t0 = now();
    this.prepare(width, height, false);
    this.copyLuma(luma, width, height, stride);
    return this.run(t0);
  }

  detectRGBA(rgba: Uint8Array | Uint8ClampedArray, width: number, height: number, strideBytes: number = width * 4): DetectionResult {
    checkSize(width, height);
    checkBuffer('rgba', rgba, width, height, strideBytes, 4, 'strideBytes');
    const t0 = now();
    this.prepare(width, height, true);
    const src = rgba instanceof Uint8Array ? rgba : new Uint8Array(rgba.buffer, rgba.byteOffset, rgba.length);
    const rowBytes = width * 4;
    if (strideBytes === rowBytes) this.u8.set(src.subarray(0, rowBytes * height), this.rgbaP);
    else for (let y = 0; y < height; y++) this.u8.set(src.subarray(y * strideBytes, y * strideBytes + rowBytes), this.rgbaP + y * rowBytes);
    this.ex.lumaFromRGBA(this.rgbaP);
    return this.run(t0);
  }

  private run(t0: number): DetectionResult {
    const ex = this.ex;
    const o = this.opts;
    const t1 = now();
    ex.beginFrame();
    const W = this.w, H = this.h;
    // 1. tracked targets: the fill-free fast path from the predicted ellipses
    const tracks = o.track ? this.tracks : [];
    let missed = 0;
    for (const t of tracks) {
      t.viaFast = t.viaAlt = t.found = false;
      const te = t.misses === 0 ? t.outer : undefined, ti = t.inner;
      if (te && ti) {
        // predicted ellipses: last ones moved by the track's velocity (the fast path only looks a few pixels around them)
        const vx = t.vx, vy = t.vy;
        if (ex.trackFast(te.cx + vx, te.cy + vy, te.a, te.b, te.angle, ti.cx + vx, ti.cy + vy, ti.a, ti.b, ti.angle, t.threshold) > 0) { t.viaFast = true; continue; }
        // the motion changed: try the other hypothesis (a miss costs a fraction of a refinement)
        const ax = t.ax, ay = t.ay;
        if (Math.abs(ax - vx) + Math.abs(ay - vy) > 1 && ex.trackFast(te.cx + ax, te.cy + ay, te.a, te.b, te.angle, ti.cx + ax, ti.cy + ay, ti.a, ti.b, ti.angle, t.threshold) > 0) { t.viaFast = t.viaAlt = true; continue; }
        // further than either prediction: re-centre on two chords of the ring, then the fast path again (found,
        // but not as predicted: the next frame keeps the old velocity first)
        if (ex.trackRecentre(te.cx + vx, te.cy + vy, te.a, te.b, te.angle, ti.cx + vx, ti.cy + vy, ti.a, ti.b, ti.angle, t.threshold) > 0) { t.found = true; continue; }
      }
      missed++;
    }
    // 2. windows around the missed ones (fills, each with its track's threshold). When the first window searches
    // mostly fail the scene or the camera jumped: the full scan follows anyway, the rest would only add to it.
    let windowFills = false;
    if (missed > 0) {
      let hits = 0, fails = 0;
      for (const t of tracks) {
        if (t.viaFast || t.found) continue;
        if (fails >= 3 && fails > hits) break;
        const mw = Math.ceil((t.x1 - t.x0 + 1) * o.trackMargin) + 4;
        const mh = Math.ceil((t.y1 - t.y0 + 1) * o.trackMargin) + 4;
        const x0 = t.x0 - mw, y0 = t.y0 - mh, x1 = t.x1 + mw, y1 = t.y1 + mh;
        windowFills = true;
        let got = ex.searchTrack(t.cx, t.cy, Math.ceil(t.a * 1.5) + 4, x0, y0, x1, y1, t.threshold);
        if (got === 0 && t.misses > 0) got = ex.searchRegion(x0, y0, x1, y1, t.threshold); // lost: scan its whole window at the next bisection threshold
        if (got > 0) hits++;
        else fails++;
      }
    }
    let count = ex.resultCount();
    const found = this.matchTracks(tracks, count);
    const trackedFound = found.filter(Boolean).length;
    const t2 = now();
    // 3. full scan: cold start, periodic, or any tracked target missing (same frame)
    const fullScan = !o.track || tracks.length === 0 || this.frame % o.fullScanEvery === 0 || trackedFound < tracks.length;
    let t3 = t2;
    if (fullScan && count < o.maxTargets) {
      // the window fills labelled pixels with their tracks' thresholds (and cut segments at the window edges):
      // the full scan starts from fresh labels, so it finds everything a cold scan would
      if (windowFills) ex.newLabelEpoch();
      // and skips the targets already found (their ellipses are labelled), instead of filling them again
      if (count > 0) ex.labelFound(1);
      ex.blockStats();
      t3 = now();
      ex.scanFull();
      count = ex.resultCount();
    }
    const t4 = now();
    const targets = this.readTargets(count);
    if (o.track) this.updateTracks(tracks, found, targets);
    const tIds = now();
    if (o.ids.enabled) decodeIds(this.u8.subarray(this.lumaP, this.lumaP + W * H), W, H, targets, o.ids, o);
    const t5 = o.ids.enabled ? now() : tIds;
    this.frame++;
    const st = this.i32, sp = ex.statsPtr() >> 2;
    const rejections: Record<number, number> = {};
    for (let k = 0; k < REJECT_CODES; k++) if (st[sp + 8 + k] > 0) rejections[k] = st[sp + 8 + k];
    const stats: DetectionStats = {
      width: W, height: H, pixelsVisited: st[sp + 1], pixelsFilled: st[sp], segments: st[sp + 2], candidates: st[sp + 3], refined: st[sp + 4],
      timingsMs: { total: t5 - t0, copy: t1 - t0, track: t2 - t1, prescan: t3 - t2, scan: t4 - t3, ids: t5 - tIds },
      fullScan, tracked: tracks.length, trackedFound, trackedFast: st[sp + 7], trackedRefits: st[sp + 6], rejections,
    };
    const result: DetectionResult = { targets, stats };
    if (o.debug) result.debug = this.debugBuffers(fullScan);
    return result;
  }

  /** For each track, whether a record near its last position (and of similar size) was found in the windows. */
  private matchTracks(tracks: Track[], count: number): boolean[] {
    const f = this.f64, base = this.resP >> 3;
    const used = new Uint8Array(count);
    const found: boolean[] = new Array(tracks.length);
    for (let k = 0; k < tracks.length; k++) {
      const t = tracks[k], gate = 2 * t.a + 8;
      let best = -1, bestD = gate * gate;
      for (let i = 0; i < count; i++) {
        if (used[i]) continue;
        const r = base + i * RF;
        const dx = f[r] - t.cx, dy = f[r + 1] - t.cy, d = dx * dx + dy * dy;
        const sz = f[r + 2] / t.a;
        if (d < bestD && sz > 0.5 && sz < 2) { bestD = d; best = i; }
      }
      if (best >= 0) used[best] = 1;
      found[k] = best >= 0;
    }
    return found;
  }

  private updateTracks(old: Track[], found: boolean[], targets: Target[]): void {
    const next: Track[] = targets.map((t) => {
      // motion since last frame, from the nearest track that was seen then (none: a new or re-acquired target)
      let dx = 0, dy = 0, best = Infinity, from: Track | undefined;
      for (const o of old) {
        if (o.misses > 0) continue;
        const ddx = t.outer.cx - o.cx, ddy = t.outer.cy - o.cy, d = ddx * ddx + ddy * ddy, r = 2 * o.a + 8;
        if (d < r * r && d < best) (best = d), (dx = ddx), (dy = ddy), (from = o);
      }
      // After a hit where the first hypothesis put it, the measured motion is the prediction and "stopped" the
      // alternative; after a hit on the second one, the measured motion first and the old prediction second.
      // After a miss (found by re-centring, a fill or the full scan) the old velocity comes first (a dropped
      // frame or a glitch leaves it unchanged), the measured jump second.
      // A first-hypothesis hit more than 2 px from its prediction (still close enough for the fast path) keeps the
      // old velocity as the alternative instead of "stopped", as a second-hypothesis hit does.
      let vx = dx, vy = dy, ax = 0, ay = 0;
      if (from !== undefined && !from.viaFast) (vx = from.vx), (vy = from.vy), (ax = dx), (ay = dy);
      else if (from !== undefined && (from.viaAlt || (dx - from.vx) * (dx - from.vx) + (dy - from.vy) * (dy - from.vy) > 4)) (ax = from.vx), (ay = from.vy);
      return {
        cx: t.outer.cx, cy: t.outer.cy, a: t.outer.a, x0: t.bbox.x0, y0: t.bbox.y0, x1: t.bbox.x1, y1: t.bbox.y1,
        threshold: Math.round(0.5 * (t.ringBrightness + t.discBrightness)), misses: 0, outer: t.outer, inner: t.inner,
        vx, vy, ax, ay, viaFast: false, viaAlt: false, found: false,
      };
    });
    old.forEach((t, i) => {
      if (found[i]) return;
      // a full scan may have re-acquired it elsewhere; it is then among `next` already
      const again = targets.some((g) => Math.hypot(g.outer.cx - t.cx, g.outer.cy - t.cy) < 2 * t.a + 8);
      if (again || t.misses >= this.opts.keepLostFrames) return;
      next.push({ ...t, misses: t.misses + 1, threshold: BISECT[t.misses % BISECT.length], vx: 0, vy: 0, ax: 0, ay: 0, viaFast: false, viaAlt: false, found: false });
    });
    this.tracks = next;
  }

  private readTargets(count: number): Target[] {
    const f = this.f64, base = this.resP >> 3;
    const out: Target[] = [];
    for (let i = 0; i < count; i++) {
      const r = base + i * RF;
      out.push({
        outer: { cx: f[r], cy: f[r + 1], a: f[r + 2], b: f[r + 3], angle: f[r + 4] },
        inner: { cx: f[r + 5], cy: f[r + 6], a: f[r + 7], b: f[r + 8], angle: f[r + 9] },
        outerPixels: f[r + 10], innerPixels: f[r + 11], ringBrightness: f[r + 12], discBrightness: f[r + 13],
        threshold: f[r + 14], score: f[r + 15], bbox: { x0: f[r + 16], y0: f[r + 17], x1: f[r + 18], y1: f[r + 19] }, blurSigmaPx: f[r + 28], innerRoundness: f[r + 30],
      });
    }
    return out;
  }

  private debugBuffers(fullScan: boolean): DetectionDebug {
    const bw = this.ex.blockGridWidth(), bh = this.ex.blockGridHeight(), bn = bw * bh;
    const n = this.w * this.h;
    const labelled = new Uint8Array(n);
    const epoch = this.ex.labelEpoch();
    const lab = this.u8, lb = this.labelP;
    for (let i = 0; i < n; i++) labelled[i] = lab[lb + i] === epoch ? 1 : 0;
    return {
      thresholdMap: fullScan ? this.u8.slice(this.blkP + 4 * bn, this.blkP + 5 * bn) : new Uint8Array(bn),
      contrastMap: fullScan ? this.u8.slice(this.blkP + 5 * bn, this.blkP + 6 * bn) : new Uint8Array(bn),
      blocksWide: bw, blocksHigh: bh, labelled,
    };
  }

  explain(luma: Uint8Array, width: number, height: number, points: { u: number; v: number; rPx: number }[], stride: number = width): Explanation[] {
    checkSize(width, height);
    checkBuffer('luma', luma, width, height, stride, 1, 'stride');
    if (!Array.isArray(points) || points.length > MAX_PROBES) throw new Error(`explain: points must be an array of at most ${MAX_PROBES} { u, v, rPx }`);
    for (const [i, q] of points.entries()) {
      if (!q || ![q.u, q.v, q.rPx].every(Number.isFinite) || !(q.rPx > 0)) throw new Error(`explain: point ${i} needs finite u, v and rPx > 0`);
    }
    this.prepare(width, height, false);
    this.copyLuma(luma, width, height, stride);
    const ex = this.ex, f = this.f64, b = this.probeP >> 3;
    points.forEach((q, k) => { f[b + k * PRF] = q.u; f[b + k * PRF + 1] = q.v; f[b + k * PRF + 2] = q.rPx; });
    ex.beginFrame();
    ex.setProbes(this.probeP, points.length);
    ex.blockStats();
    ex.scanFull();
    ex.setProbes(0, 0);
    return points.map((_, k) => {
      const r = b + k * PRF, code = f[r + 4];
      if (code === -2) return { code: null, reason: 'no segment', segment: null };
      return { code, reason: rejectionReasons[code] ?? `code ${code}`, segment: { cx: f[r + 5], cy: f[r + 6], radiusPx: f[r + 7] } };
    });
  }

  findBlobs(luma: Uint8Array, width: number, height: number, stride: number = width, opts: FindBlobsOptions = {}): Blob[] {
    checkSize(width, height);
    checkBuffer('luma', luma, width, height, stride, 1, 'stride');
    const dark = opts.dark ?? true;
    const minPixels = opts.minPixels ?? 8;
    const maxPixels = opts.maxPixels ?? Math.floor(width * height / 4);
    const threshold = opts.threshold ?? 'auto';
    const maxBlobs = opts.maxBlobs ?? MAX_BLOBS;
    if (typeof dark !== 'boolean') throw new Error(`findBlobs option dark must be a boolean, got ${String(dark)}`);
    if (!Number.isInteger(minPixels) || minPixels < 1) throw new Error(`findBlobs option minPixels must be an integer >= 1, got ${String(minPixels)}`);
    if (!Number.isInteger(maxPixels) || maxPixels < minPixels) throw new Error(`findBlobs option maxPixels must be an integer >= minPixels (${minPixels}), got ${String(maxPixels)}`);
    if (threshold !== 'auto' && (typeof threshold !== 'number' || !Number.isInteger(threshold) || threshold < 1 || threshold > 255)) {
      throw new Error(`findBlobs option threshold must be 'auto' or an integer in [1, 255], got ${String(threshold)}`);
    }
    if (!Number.isInteger(maxBlobs) || maxBlobs < 1 || maxBlobs > MAX_BLOBS) throw new Error(`findBlobs option maxBlobs must be an integer in [1, ${MAX_BLOBS}], got ${String(maxBlobs)}`);
    this.prepare(width, height, false);
    this.copyLuma(luma, width, height, stride);
    const ex = this.ex;
    // blob scans share the label epoch machinery; tracking state is untouched
    ex.beginFrame();
    if (!dark) ex.invertLuma();
    let thr = -1;
    if (threshold === 'auto') ex.blockStats();
    else thr = dark ? threshold : 256 - threshold;
    const n = Math.min(ex.scanBlobs(thr, minPixels, maxPixels), maxBlobs);
    const f = this.f64, base = this.blobP >> 3;
    const out: Blob[] = [];
    for (let i = 0; i < n; i++) {
      const r = base + i * BF;
      out.push({
        cx: f[r], cy: f[r + 1], pixels: f[r + 2], a: f[r + 3], b: f[r + 4], angle: f[r + 5],
        mean: dark ? f[r + 6] : 255 - f[r + 6],
        bbox: { x0: f[r + 7], y0: f[r + 8], x1: f[r + 9], y1: f[r + 10] }, refined: f[r + 11] > 0,
        threshold: dark ? f[r + 12] : 256 - f[r + 12],
      });
    }
    return out;
  }
}
