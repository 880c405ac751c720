// Detector timings on synthetic frames: `npx tsx packages/detector/scripts/bench.ts` (build the wasm first).
// Prints ms per frame for: cold 1080p with 50 markers, empty cluttered 1080p, tracking 20 markers at 720p (with a
// per-stage breakdown), and the frame right after 50 markers jump at 1080p against a cold scan of it.
import { readFileSync } from 'node:fs';
import { createDetector, detectorWasmUrl, type Detector } from '../src/index.ts';
import { affine, disc, holedSquare, letterO, mulberry32, rect, render, ring, stroke, type Shape } from '../src/test-utils.ts';

const RATIO = 0.05 / 0.122;

export function clutter(w: number, h: number, n: number, seed: number): Shape[] {
  const rnd = mulberry32(seed);
  const out: Shape[] = [];
  for (let k = 0; k < n; k++) {
    const x = rnd() * w,
      y = rnd() * h,
      s = 8 + rnd() * 50,
      g = Math.floor(rnd() * 200);
    switch (k % 7) {
      case 0:
        out.push(rect(x, y, x + s * 2, y + s, g));
        break;
      case 1:
        out.push(stroke(x, y, x + (rnd() - 0.5) * 150, y + (rnd() - 0.5) * 150, 2 + rnd() * 6, g));
        break;
      case 2:
        out.push(letterO(x, y, s * 0.6, s * 0.8, 2 + rnd() * 5, 30));
        break;
      case 3:
        out.push(disc(affine(x, y, s * 0.6, rnd(), rnd() * 3), 30));
        break;
      case 4:
        out.push(holedSquare(affine(x, y, s * 0.6, rnd(), rnd()), 0.3 + rnd() * 0.4, rnd() < 0.5));
        break;
      case 5:
        out.push(ring(affine(x, y, s * 0.6, rnd(), rnd()), rnd() < 0.5 ? 0.25 : 0.65, { paper: 1.3 }));
        break;
      default:
        out.push(rect(x, y, x + s, y + s * 3, 255 - g));
        break;
    }
  }
  return out;
}

export function markers(w: number, h: number, n: number, seed: number, rMin: number, rMax: number): Shape[] {
  const rnd = mulberry32(seed);
  const cols = Math.ceil(Math.sqrt((n * w) / h)),
    rows = Math.ceil(n / cols);
  const cw = w / cols,
    ch = h / rows;
  const out: Shape[] = [];
  for (let k = 0; k < n; k++) {
    const r = Math.min(rMin + rnd() * (rMax - rMin), 0.3 * Math.min(cw, ch));
    const cx = ((k % cols) + 0.5) * cw + (rnd() - 0.5) * 0.3 * cw,
      cy = (Math.floor(k / cols) + 0.5) * ch + (rnd() - 0.5) * 0.3 * ch;
    out.push(ring(affine(cx, cy, r, rnd() * 1.0, rnd() * 3), RATIO, { paper: 1.3 }));
  }
  return out;
}

/** Wall ms and process CPU ms per detect() call (CPU time is steadier on a shared machine). */
function time(det: Detector, img: Uint8Array, w: number, h: number, reps: number): { ms: number; cpuMs: number; n: number; full: number } {
  let n = 0,
    full = 0;
  const c0 = process.cpuUsage();
  const t0 = performance.now();
  for (let k = 0; k < reps; k++) {
    const r = det.detect(img, w, h);
    n = r.targets.length;
    if (r.stats.fullScan) full++;
  }
  const c = process.cpuUsage(c0);
  return { ms: (performance.now() - t0) / reps, cpuMs: (c.user + c.system) / 1000 / reps, n, full };
}

/** A plain JS pass over a 1080p frame, to judge how fast this machine is right now. */
function referenceLoopMs(): number {
  const n = 1920 * 1080,
    a = new Uint8Array(n).fill(100),
    l = new Int32Array(n);
  let best = Infinity;
  for (let rep = 0; rep < 5; rep++) {
    const c0 = process.cpuUsage();
    for (let i = 0; i < n; i++) if (l[i] < 5 && a[i] < 128) l[i] = 7;
    l.fill(0);
    const c = process.cpuUsage(c0);
    best = Math.min(best, (c.user + c.system) / 1000);
  }
  return best;
}

/** Times the tracking path: one cold frame, then `reps` detect() calls on the same size with tracking on. */
export async function benchTracking(
  wasm: Uint8Array,
  img: Uint8Array,
  w: number,
  h: number,
  reps = 200,
  fullScanEvery = 8,
): Promise<{
  msPerFrame: number;
  msTrackedOnly: number;
  cpuMsTrackedOnly: number;
  msInPlace: number;
  cpuMsInPlace: number;
  found: number;
}> {
  const det = await createDetector(wasm, { fullScanEvery });
  det.detect(img, w, h);
  const all = time(det, img, w, h, reps);
  const det2 = await createDetector(wasm, { fullScanEvery: 1e9 });
  det2.detect(img, w, h);
  const tracked = time(det2, img, w, h, reps);
  if (tracked.full > 0) throw new Error(`tracking bench: ${tracked.full} of ${reps} frames fell back to a full scan`);
  // the frame already in the detector's own plane (frameBuffer, as the camera worker does): no copy
  const plane = det2.frameBuffer(w, h);
  plane.set(img.subarray(0, w * h));
  const inPlace = time(det2, plane, w, h, reps);
  return {
    msPerFrame: all.ms,
    msTrackedOnly: tracked.ms,
    cpuMsTrackedOnly: tracked.cpuMs,
    msInPlace: inPlace.ms,
    cpuMsInPlace: inPlace.cpuMs,
    found: tracked.n,
  };
}

/** Median per-stage times (stats.timingsMs) and fast-path counts of `reps` tracked frames (the copy path). */
async function stageBreakdown(wasm: Uint8Array, img: Uint8Array, w: number, h: number, reps: number): Promise<string> {
  const det = await createDetector(wasm, { fullScanEvery: 1e9 });
  det.detect(img, w, h);
  const st: Record<string, number[]> = { copy: [], track: [], ids: [], other: [] };
  let fast = 0,
    refits = 0;
  for (let k = 0; k < reps; k++) {
    const r = det.detect(img, w, h),
      t = r.stats.timingsMs;
    st.copy.push(t.copy);
    st.track.push(t.track);
    st.ids.push(t.ids);
    st.other.push(t.total - t.copy - t.track - t.prescan - t.scan - t.ids);
    fast += r.stats.trackedFast;
    refits += r.stats.trackedRefits;
  }
  const med = (xs: number[]) => [...xs].sort((a, b) => a - b)[xs.length >> 1];
  return (
    Object.entries(st)
      .map(([k, v]) => `${k} ${med(v).toFixed(3)}`)
      .join(', ') + ` ms; fast path ${(fast / reps).toFixed(1)} targets/frame, second samplings ${(refits / reps).toFixed(1)}`
  );
}

/** Frame right after every marker moved by (dx, dy) px (tracking from the old places, then whatever search it needs) against a cold scan of it. */
async function benchJump(wasm: Uint8Array, w: number, h: number, n: number, dx: number, dy: number, reps: number): Promise<string> {
  const opts = { background: 110, blurSigma: 0.8, noiseSigma: 2, supersample: 2 };
  const bg = clutter(w, h, 60, 2);
  const a = render(w, h, [...bg, ...markers(w, h, n, 1, 12, 45)], opts);
  const shifted = markers(w, h, n, 1, 12, 45).map((s): Shape => ({
    shade: (x, y) => s.shade(x - dx, y - dy),
    x0: Math.floor(s.x0 + dx),
    y0: Math.floor(s.y0 + dy),
    x1: Math.ceil(s.x1 + dx),
    y1: Math.ceil(s.y1 + dy),
  }));
  const b = render(w, h, [...bg, ...shifted], opts);
  const cold = await createDetector(wasm, { track: false });
  const det = await createDetector(wasm, { fullScanEvery: 1e9 });
  const tc: number[] = [],
    tj: number[] = [];
  let nc = 0,
    nj = 0;
  for (let k = 0; k < reps; k++) {
    let t0 = performance.now();
    nc = cold.detect(b, w, h).targets.length;
    tc.push(performance.now() - t0);
    det.reset();
    det.detect(a, w, h);
    det.detect(a, w, h);
    t0 = performance.now();
    nj = det.detect(b, w, h).targets.length;
    tj.push(performance.now() - t0);
  }
  const med = (xs: number[]) => [...xs].sort((p, q) => p - q)[xs.length >> 1];
  return `${med(tj).toFixed(2)} ms (found ${nj}) vs cold scan of the same frame ${med(tc).toFixed(2)} ms (found ${nc})`;
}

async function main(): Promise<void> {
  const wasm = readFileSync(detectorWasmUrl);
  const cold = await createDetector(wasm, { track: false });
  const rows: string[] = [
    `reference: plain JS loop over 1920x1080 = ${referenceLoopMs().toFixed(2)} ms cpu (about 2-3 ms on an idle laptop core)`,
  ];
  {
    const W = 1920,
      H = 1080;
    const img = render(W, H, [...clutter(W, H, 60, 2), ...markers(W, H, 50, 1, 12, 45)], {
      background: 110,
      blurSigma: 0.8,
      noiseSigma: 2,
      supersample: 2,
    });
    time(cold, img, W, H, 10);
    const r = time(cold, img, W, H, 40);
    rows.push(`cold 1920x1080, 50 markers + clutter : ${r.ms.toFixed(2)} ms wall, ${r.cpuMs.toFixed(2)} ms cpu (found ${r.n})`);
  }
  {
    const W = 1920,
      H = 1080;
    let fp = 0,
      ms = 0,
      cpu = 0;
    for (let s = 0; s < 10; s++) {
      const img = render(W, H, clutter(W, H, 150, 100 + s), {
        background: 110 + s * 5,
        blurSigma: 0.8,
        noiseSigma: 2,
        supersample: 2,
        seed: s,
      });
      time(cold, img, W, H, 3);
      const r = time(cold, img, W, H, 10);
      fp += r.n;
      ms += r.ms / 10;
      cpu += r.cpuMs / 10;
    }
    rows.push(
      `empty cluttered 1920x1080 (10 scenes)  : ${ms.toFixed(2)} ms wall, ${cpu.toFixed(2)} ms cpu (false markers ${fp} in 10 frames)`,
    );
  }
  {
    const W = 1280,
      H = 720;
    const img = render(W, H, [...clutter(W, H, 30, 5), ...markers(W, H, 20, 3, 12, 40)], {
      background: 110,
      blurSigma: 0.8,
      noiseSigma: 2,
      supersample: 2,
    });
    const t = await benchTracking(wasm, img, W, H, 400);
    rows.push(
      `tracking 20 markers 1280x720          : ${t.msTrackedOnly.toFixed(3)} ms wall, ${t.cpuMsTrackedOnly.toFixed(3)} ms cpu tracked-only (found ${t.found}); in place (frameBuffer, no copy) ${t.msInPlace.toFixed(3)} ms wall, ${t.cpuMsInPlace.toFixed(3)} ms cpu; ${t.msPerFrame.toFixed(3)} ms with a full scan every 8 frames`,
    );
    rows.push(`  per stage (tracked, copy path, medians): ${await stageBreakdown(wasm, img, W, H, 400)}`);
  }
  for (const [dx, dy] of [
    [6, 4],
    [25, 15],
    [120, 60],
  ]) {
    rows.push(`1920x1080, 50 markers jump (${dx}, ${dy}) px : ${await benchJump(wasm, 1920, 1080, 50, dx, dy, 7)}`);
  }
  console.log(rows.join('\n'));
}

if (import.meta.url === `file://${process.argv[1]}`) await main();
