// Tracked (fast path) vs cold accuracy on rendered sequences with exact truth: `npx tsx packages/detector/scripts/track-accuracy.ts`.
import { readFileSync } from 'node:fs';
import { createDetector, detectorWasmUrl, type Target } from '../src/index.ts';
import { ellipseToPose, type CameraModel, type Vec3 } from '@roundel/geometry';
import { createRng, facingCamera, makeCamera, renderScene, type ScenePlanar, type TruthMarker } from '@roundel/scene';

const OUTER = 0.122,
  INNER = 0.05,
  deg = Math.PI / 180;
const cam: CameraModel = makeCamera(1280, 720, {
  fx: 1000,
  fy: 1000,
  cx: 641.3,
  cy: 358.2,
  k1: -0.12,
  k2: 0.06,
  p1: 0.0006,
  p2: -0.0004,
  k3: 0,
});
const wasm = readFileSync(detectorWasmUrl);
const q = (xs: number[], p: number) => {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(p * s.length))] ?? NaN;
};
const at = (u: number, v: number, z: number): Vec3 => [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];

function errors(truth: TruthMarker[], targets: Target[], ce: number[], re: number[]): number {
  let miss = 0;
  for (const tr of truth) {
    let best: { u: number; v: number; p: Vec3 } | null = null,
      bd = Infinity;
    for (const t of targets) {
      const p = ellipseToPose(cam, t.outer, OUTER, { inner: t.inner, innerDiameterM: INNER });
      const d = Math.hypot(p.centrePx[0] - tr.centrePx[0], p.centrePx[1] - tr.centrePx[1]);
      if (d < bd) ((bd = d), (best = { u: p.centrePx[0], v: p.centrePx[1], p: p.position }));
    }
    if (!best || bd > 0.5 * tr.outerRadiusPx) {
      miss++;
      continue;
    }
    ce.push(bd);
    re.push(Math.hypot(best.p[0] - tr.position[0], best.p[1] - tr.position[1], best.p[2] - tr.position[2]) / tr.distanceM);
  }
  return miss;
}

const rays = (process.env.RAYS ?? '16,24,32,64').split(',').map(Number);
const noise = Number(process.env.NOISE ?? 1),
  blur = Number(process.env.BLUR ?? 0);
const rng = createRng(11);
const scenes: { objects: (k: number) => ScenePlanar[] }[] = [];
const perFrame: Record<number, number> = { 0.5: 1, 0.9: 2, 1.5: 3, 2.2: 4, 3: 6, 4: 6 };
for (const [zText, count] of Object.entries(perFrame)) {
  const z = Number(zText);
  for (const tiltDeg of [0, 30, 60]) {
    const specs = Array.from({ length: count }, (_, k) => {
      const cols = Math.min(count, 3),
        rows = Math.ceil(count / cols),
        c = k % cols,
        r = Math.floor(k / cols);
      const u = count === 1 ? cam.cx + (rng() - 0.5) * 60 : 200 + ((c + 0.5) / cols) * 880 + (rng() - 0.5) * 40;
      const v = count === 1 ? cam.cy + (rng() - 0.5) * 40 : 90 + ((r + 0.5) / rows) * 540 + (rng() - 0.5) * 30;
      return { u, v, z, a: rng() * Math.PI, b: rng() * Math.PI, du: (rng() - 0.5) * 3, dv: (rng() - 0.5) * 3 };
    });
    scenes.push({
      objects: (k) =>
        specs.map((s) => {
          const p = at(s.u + s.du * k, s.v + s.dv * k, s.z);
          return {
            kind: 'roundel',
            position: p,
            R: facingCamera(p, tiltDeg * deg, s.a, s.b),
            outerDiameterM: OUTER,
            innerDiameterM: INNER,
          };
        }),
    });
  }
}
const FR = 5;
const frames = scenes.map((s, i) =>
  Array.from({ length: FR }, (_, k) =>
    renderScene({ camera: cam, objects: s.objects(k), supersample: 4, noiseSigma: noise, blurSigmaPx: blur, seed: i * 10 + k + 1 }),
  ),
);
const cold = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
const ce: number[] = [],
  re: number[] = [];
let miss = 0;
for (const fs of frames) for (const f of fs.slice(1)) miss += errors(f.truth, cold.detect(f.luma, f.width, f.height).targets, ce, re);
console.log(
  `cold        : centre med ${q(ce, 0.5).toFixed(4)} p95 ${q(ce, 0.95).toFixed(4)} px; 3D med ${(100 * q(re, 0.5)).toFixed(4)} % p95 ${(100 * q(re, 0.95)).toFixed(4)} %; miss ${miss} of ${ce.length + miss}`,
);
for (const n of rays) {
  const det = await createDetector(wasm, {
    outerDiameterM: OUTER,
    innerDiameterM: INNER,
    track: true,
    fullScanEvery: 1e9,
    trackEdgeRays: n,
  });
  const c2: number[] = [],
    r2: number[] = [];
  let m2 = 0,
    fast = 0,
    tot = 0;
  for (const fs of frames) {
    det.reset();
    fs.forEach((f, k) => {
      const r = det.detect(f.luma, f.width, f.height);
      if (k === 0) return;
      m2 += errors(f.truth, r.targets, c2, r2);
      fast += r.stats.fullScan ? 0 : 1;
      tot++;
    });
  }
  console.log(
    `track ${String(n).padStart(3)} : centre med ${q(c2, 0.5).toFixed(4)} p95 ${q(c2, 0.95).toFixed(4)} px; 3D med ${(100 * q(r2, 0.5)).toFixed(4)} % p95 ${(100 * q(r2, 0.95)).toFixed(4)} %; miss ${m2}; frames without full scan ${fast}/${tot}`,
  );
}
