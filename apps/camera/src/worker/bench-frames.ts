// The device report's measurement on recorded (synthetic) frames: detect + locate per frame size, in the worker.
import { defaultCameraModel } from '@roundel/geometry';
import type { Detector } from '@roundel/detector';
import { locateTargets } from './locate.ts';
import type { LocateSettings } from './messages.ts';

export interface BenchResult {
  width: number;
  height: number;
  fps: number;
  msPerFrame: number;
  targets: number;
}

/** Five printed rings on paper over a grey floor, shifted by `shiftPx` so tracking has to follow them. */
function syntheticFrame(locate: LocateSettings, w: number, h: number, shiftPx: number): Uint8Array {
  const img = new Uint8Array(w * h).fill(110);
  const R = 0.06 * h,
    r = R * (locate.innerDiameterM / locate.outerDiameterM),
    half = 0.65 * R;
  const centres = [
    [0.5, 0.5],
    [0.2, 0.25],
    [0.8, 0.25],
    [0.2, 0.75],
    [0.8, 0.75],
  ].map(([x, y]) => [x * w + shiftPx, y * h + 0.37 * shiftPx]);
  for (const [cx, cy] of centres) {
    const x0 = Math.max(0, Math.floor(cx - 1.3 * R)),
      x1 = Math.min(w - 1, Math.ceil(cx + 1.3 * R));
    const y0 = Math.max(0, Math.floor(cy - 1.3 * R)),
      y1 = Math.min(h - 1, Math.ceil(cy + 1.3 * R));
    for (let y = y0; y <= y1; y++)
      for (let x = x0; x <= x1; x++) {
        if (Math.abs(x - cx) > 2 * half || Math.abs(y - cy) > 2 * half) continue;
        // 4×4 supersampling for sub-pixel edges
        let ink = 0;
        for (let sy = 0; sy < 4; sy++)
          for (let sx = 0; sx < 4; sx++) {
            const d = Math.hypot(x - 0.375 + sx * 0.25 - cx, y - 0.375 + sy * 0.25 - cy);
            if (d > r && d < R) ink++;
          }
        img[y * w + x] = Math.round(225 - (ink / 16) * 195);
      }
  }
  return img;
}

/** Detect + locate time per frame size, median over `frames` frames (the "Measure this phone" report). */
export function benchFrames(detector: Detector, locate: LocateSettings, sizes: [number, number][], frames: number): BenchResult[] {
  const results: BenchResult[] = [];
  for (const [w, h] of sizes) {
    let found = 0;
    const set = [0, 3, 6, 9].map((s) => syntheticFrame(locate, w, h, s));
    const cam = defaultCameraModel(w, h);
    const ms: number[] = [];
    detector.reset();
    for (let i = 0; i < frames + 3; i++) {
      const t0 = performance.now();
      const r = detector.detect(set[i % set.length], w, h, w);
      locateTargets(r.targets, cam, locate, w, h);
      found = r.targets.length;
      if (i >= 3) ms.push(performance.now() - t0); // the first frames warm up the JIT and the buffers
    }
    ms.sort((a, b) => a - b);
    const med = ms[ms.length >> 1];
    results.push({ width: w, height: h, fps: med > 0 ? Math.min(1000, 1000 / med) : 1000, msPerFrame: med, targets: found });
  }
  detector.reset();
  return results;
}
