// The Detector: wasm memory laid out for a frame size, options written as parameters, and each frame's
// pipeline (tracked targets, full scan, records, tracks, IDs, stats); explain() and findBlobs() beside it.

import { defaultOptions, mergeOptions, type DetectorOptions, type DetectorOptionsPatch } from './options.ts';
import { decodeIds } from './ids.ts';
import {
  BF,
  P_BLOCK_RADIUS,
  P_BLUR_CORR,
  P_CIRC_TOL,
  P_CONC_TOL,
  P_MAX_DIRTY,
  P_MAX_OUTER,
  P_MAX_RMS,
  P_MIN_CONTRAST,
  P_MIN_INLIERS,
  P_MIN_OUTER,
  P_MIN_ROUND,
  P_MIN_SCORE,
  P_RATIO,
  P_RATIO_TOL,
  P_RAYS,
  P_TRACK_RAYS,
  PARAM_SLOTS,
  PRF,
  REJECT_CODES,
  RF,
  ST_CAND,
  ST_FAST_OK,
  ST_FAST_REFIT,
  ST_FILLED,
  ST_REFINED,
  ST_REJ0,
  ST_SEEDS,
  ST_VISITED,
} from './layout.ts';
import type { Blob, DetectionDebug, DetectionResult, DetectionStats, Detector, Explanation, FindBlobsOptions } from './types.ts';
import { instantiateCore, type CoreExports } from './wasm.ts';
import { readBlobs, readProbes, readTargets, writeProbes } from './records.ts';
import { matchTracks, nextTracks, searchTracks, type Track } from './tracks.ts';

/** Bytes of an I420 frame: the luma plane, then the two chroma planes at half resolution (rounded up). */
export function i420Bytes(width: number, height: number): number {
  return width * height + 2 * Math.ceil(width / 2) * Math.ceil(height / 2);
}

/** Hard cap on frame size (8192 x 8192 pixels). */
export const maxFramePixels = 8192 * 8192;

const MAX_BLOBS = 4096;
const MAX_PROBES = 256;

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
  return new RoundelDetector(await instantiateCore(wasm), mergeOptions(defaultOptions, options));
}

class RoundelDetector implements Detector {
  private ex: CoreExports;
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

  constructor(ex: CoreExports, opts: DetectorOptions) {
    this.ex = ex;
    this.opts = opts;
  }

  get options(): DetectorOptions {
    return { ...this.opts, ids: { ...this.opts.ids } };
  }
  get memoryBytes(): number {
    return this.ex.memory.buffer.byteLength;
  }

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
    const parP = p;
    p += PARAM_SLOTS * 8;
    const scrP = p;
    p = align(p + this.ex.scratchBytes());
    const resP = p;
    p = align(p + this.opts.maxTargets * RF * 8);
    const blobP = p;
    p = align(p + MAX_BLOBS * BF * 8);
    const probeP = p;
    p = align(p + MAX_PROBES * PRF * 8);
    const blkP = p;
    p = align(p + this.ex.blockBytes(w, h));
    const lumaP = p;
    p = align(p + i420Bytes(w, h) + 64); // luma plane, then room for I420 chroma (frameBuffer)
    const labelP = p;
    p = align(p + n + 32);
    const queueP = p;
    p = align(p + 4 * n + 16);
    const rgbaP = p;
    if (rgba) p = align(p + 4 * n + 16);
    const need = p;
    const mem = this.ex.memory;
    if (mem.buffer.byteLength < need) {
      const pages = Math.ceil((need - mem.buffer.byteLength) / 65536);
      try {
        mem.grow(pages);
      } catch {
        throw new Error(`detector: cannot grow wasm memory to ${need} bytes for a ${w}x${h} frame`);
      }
    }
    this.u8 = new Uint8Array(mem.buffer);
    this.f64 = new Float64Array(mem.buffer);
    this.i32 = new Int32Array(mem.buffer);
    this.w = w;
    this.h = h;
    this.capRGBA = rgba ? n : 0;
    this.lumaP = lumaP;
    this.labelP = labelP;
    this.blkP = blkP;
    this.resP = resP;
    this.blobP = blobP;
    this.parP = parP;
    this.probeP = probeP;
    this.rgbaP = rgbaP;
    this.writeParams();
    this.ex.setLayout(w, h, lumaP, labelP, queueP, blkP, resP, this.opts.maxTargets, blobP, MAX_BLOBS, parP, scrP);
    this.tracks = [];
  }

  private writeParams(): void {
    const o = this.opts;
    const f = this.f64;
    const b = this.parP >> 3;
    const r = o.innerDiameterM / o.outerDiameterM;
    f[b + P_RATIO] = r * r;
    f[b + P_RATIO_TOL] = o.ratioTolerance;
    f[b + P_MIN_OUTER] = o.minOuterPixels;
    f[b + P_MAX_OUTER] = Math.max(o.minOuterPixels, o.maxOuterFraction * this.w * this.h);
    f[b + P_MIN_CONTRAST] = o.minContrast;
    f[b + P_MIN_ROUND] = o.minRoundness;
    f[b + P_CIRC_TOL] = o.circularityTolerance;
    f[b + P_CONC_TOL] = o.concentricityTolerance;
    f[b + P_RAYS] = o.edgeRays;
    f[b + P_MAX_RMS] = o.maxEdgeRms;
    f[b + P_MIN_INLIERS] = o.minEdgeInliers;
    f[b + P_BLOCK_RADIUS] = o.thresholdRadiusBlocks;
    f[b + P_MIN_SCORE] = o.minScore;
    f[b + P_BLUR_CORR] = o.blurCorrection ? 0.22 : -1;
    f[b + P_MAX_DIRTY] = o.maxDirtyMargin;
    f[b + P_TRACK_RAYS] = o.trackEdgeRays;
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
    const W = this.w,
      H = this.h;
    // 1. tracked targets: the fill-free fast path from the predicted ellipses, 2. windows around the missed ones
    const tracks = o.track ? this.tracks : [];
    const windowFills = searchTracks(ex, tracks, o);
    let count = ex.resultCount();
    const found = matchTracks(tracks, this.f64, this.resP >> 3, count);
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
    const targets = readTargets(this.f64, this.resP >> 3, count);
    if (o.track) this.tracks = nextTracks(tracks, found, targets, o.keepLostFrames);
    const tIds = now();
    if (o.ids.enabled) decodeIds(this.u8.subarray(this.lumaP, this.lumaP + W * H), W, H, targets, o.ids, o);
    const t5 = o.ids.enabled ? now() : tIds;
    this.frame++;
    const st = this.i32,
      sp = ex.statsPtr() >> 2;
    const rejections: Record<number, number> = {};
    for (let k = 0; k < REJECT_CODES; k++) if (st[sp + ST_REJ0 + k] > 0) rejections[k] = st[sp + ST_REJ0 + k];
    const stats: DetectionStats = {
      width: W,
      height: H,
      pixelsVisited: st[sp + ST_VISITED],
      pixelsFilled: st[sp + ST_FILLED],
      segments: st[sp + ST_SEEDS],
      candidates: st[sp + ST_CAND],
      refined: st[sp + ST_REFINED],
      timingsMs: { total: t5 - t0, copy: t1 - t0, track: t2 - t1, prescan: t3 - t2, scan: t4 - t3, ids: t5 - tIds },
      fullScan,
      tracked: tracks.length,
      trackedFound,
      trackedFast: st[sp + ST_FAST_OK],
      trackedRefits: st[sp + ST_FAST_REFIT],
      rejections,
    };
    const result: DetectionResult = { targets, stats };
    if (o.debug) result.debug = this.debugBuffers(fullScan);
    return result;
  }

  private debugBuffers(fullScan: boolean): DetectionDebug {
    const bw = this.ex.blockGridWidth(),
      bh = this.ex.blockGridHeight(),
      bn = bw * bh;
    const n = this.w * this.h;
    const labelled = new Uint8Array(n);
    const epoch = this.ex.labelEpoch();
    const lab = this.u8,
      lb = this.labelP;
    for (let i = 0; i < n; i++) labelled[i] = lab[lb + i] >= epoch ? 1 : 0;
    return {
      thresholdMap: fullScan ? this.u8.slice(this.blkP + 4 * bn, this.blkP + 5 * bn) : new Uint8Array(bn),
      contrastMap: fullScan ? this.u8.slice(this.blkP + 5 * bn, this.blkP + 6 * bn) : new Uint8Array(bn),
      blocksWide: bw,
      blocksHigh: bh,
      labelled,
    };
  }

  explain(
    luma: Uint8Array,
    width: number,
    height: number,
    points: { u: number; v: number; rPx: number }[],
    stride: number = width,
  ): Explanation[] {
    checkSize(width, height);
    checkBuffer('luma', luma, width, height, stride, 1, 'stride');
    if (!Array.isArray(points) || points.length > MAX_PROBES)
      throw new Error(`explain: points must be an array of at most ${MAX_PROBES} { u, v, rPx }`);
    for (const [i, q] of points.entries()) {
      if (!q || ![q.u, q.v, q.rPx].every(Number.isFinite) || !(q.rPx > 0))
        throw new Error(`explain: point ${i} needs finite u, v and rPx > 0`);
    }
    this.prepare(width, height, false);
    this.copyLuma(luma, width, height, stride);
    const ex = this.ex,
      f = this.f64,
      b = this.probeP >> 3;
    writeProbes(f, b, points);
    ex.beginFrame();
    ex.setProbes(this.probeP, points.length);
    ex.blockStats();
    ex.scanFull();
    ex.setProbes(0, 0);
    return readProbes(f, b, points.length);
  }

  findBlobs(luma: Uint8Array, width: number, height: number, stride: number = width, opts: FindBlobsOptions = {}): Blob[] {
    checkSize(width, height);
    checkBuffer('luma', luma, width, height, stride, 1, 'stride');
    const dark = opts.dark ?? true;
    const minPixels = opts.minPixels ?? 8;
    const maxPixels = opts.maxPixels ?? Math.floor((width * height) / 4);
    const threshold = opts.threshold ?? 'auto';
    const maxBlobs = opts.maxBlobs ?? MAX_BLOBS;
    if (typeof dark !== 'boolean') throw new Error(`findBlobs option dark must be a boolean, got ${String(dark)}`);
    if (!Number.isInteger(minPixels) || minPixels < 1)
      throw new Error(`findBlobs option minPixels must be an integer >= 1, got ${String(minPixels)}`);
    if (!Number.isInteger(maxPixels) || maxPixels < minPixels)
      throw new Error(`findBlobs option maxPixels must be an integer >= minPixels (${minPixels}), got ${String(maxPixels)}`);
    if (threshold !== 'auto' && (typeof threshold !== 'number' || !Number.isInteger(threshold) || threshold < 1 || threshold > 255)) {
      throw new Error(`findBlobs option threshold must be 'auto' or an integer in [1, 255], got ${String(threshold)}`);
    }
    if (!Number.isInteger(maxBlobs) || maxBlobs < 1 || maxBlobs > MAX_BLOBS)
      throw new Error(`findBlobs option maxBlobs must be an integer in [1, ${MAX_BLOBS}], got ${String(maxBlobs)}`);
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
    return readBlobs(this.f64, this.blobP >> 3, n, dark);
  }
}
