// Detector + geometry on rendered frames with exact ground truth (AprilTag-style: one case per frame, tolerances in px and % of distance).
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Detector, type Target } from '@roundel/detector';
import { ellipseToPose, type CameraModel, type Vec2, type Vec3 } from '@roundel/geometry';
import {
  createRng,
  facingCamera,
  makeCamera,
  renderScene,
  rotationFromTiltYaw,
  type RenderOptions,
  type ScenePlanar,
  type TruthMarker,
} from '@roundel/scene';

const OUTER = 0.122;
const INNER = 0.05;
const deg = Math.PI / 180;

/** A phone-like 1280×720 camera with moderate barrel distortion. */
const cam720: CameraModel = makeCamera(1280, 720, {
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

let wasm: Buffer;
beforeAll(() => {
  wasm = readFileSync(detectorWasmUrl);
});

const median = (xs: number[]) => quantile(xs, 0.5);
function quantile(xs: number[], q: number): number {
  const s = [...xs].sort((a, b) => a - b);
  const i = (s.length - 1) * q;
  const lo = Math.floor(i),
    hi = Math.ceil(i);
  return s[lo] + (s[hi] - s[lo]) * (i - lo);
}
const dist3 = (a: Vec3, b: Vec3) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

function roundel(position: Vec3, R: number[]): ScenePlanar {
  return { kind: 'roundel', position, R, outerDiameterM: OUTER, innerDiameterM: INNER };
}

/** A position in the camera frame that lands at pixel (u, v) of an undistorted view at depth z. */
function at(cam: CameraModel, u: number, v: number, z: number): Vec3 {
  return [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];
}

interface Match {
  truth: TruthMarker;
  target: Target;
  u: number;
  v: number;
  position: Vec3;
}

/** Pairs each visible truth marker with the nearest detection (within 0.5 outer radii); returns matches, misses and false detections. */
function match(cam: CameraModel, truth: TruthMarker[], targets: Target[]) {
  const located = targets.map((t) => {
    const p = ellipseToPose(cam, t.outer, OUTER, { inner: t.inner, innerDiameterM: INNER });
    return { target: t, u: p.centrePx[0], v: p.centrePx[1], position: p.position };
  });
  const used = new Set<number>();
  const matches: Match[] = [];
  let misses = 0;
  for (const tr of truth) {
    let best = -1,
      bestD = Infinity;
    located.forEach((l, i) => {
      const d = Math.hypot(l.u - tr.centrePx[0], l.v - tr.centrePx[1]);
      if (!used.has(i) && d < bestD) ((bestD = d), (best = i));
    });
    if (best >= 0 && bestD < 0.5 * tr.outerRadiusPx) {
      used.add(best);
      matches.push({ truth: tr, ...located[best] });
    } else if (tr.visible) misses++;
  }
  const falses = located.filter((_, i) => !used.has(i));
  return { matches, misses, falses };
}

function render(opts: Partial<RenderOptions> & { objects: ScenePlanar[] }) {
  return renderScene({ camera: cam720, supersample: 4, ...opts });
}

describe('precision on clean frames (0.5–4 m, tilt up to 60°)', () => {
  test('true-centre error ≤ 0.05 px median, ≤ 0.3 px p95; 3D error ≤ 0.15 % median, ≤ 0.6 % p95 of distance', async () => {
    const det = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
    const rng = createRng(7);
    const centreErr: number[] = [];
    const relErr: number[] = [];
    let misses = 0,
      falses = 0,
      n = 0;
    // Per distance, as many markers as fit side by side; tilts 0–60° about random axes.
    const perFrame: Record<number, number> = { 0.5: 1, 0.9: 2, 1.5: 3, 2.2: 4, 3: 6, 4: 6 };
    for (const [zText, count] of Object.entries(perFrame)) {
      const z = Number(zText);
      for (const tiltDeg of [0, 20, 40, 60]) {
        const objects: ScenePlanar[] = [];
        const cols = Math.min(count, 3),
          rows = Math.ceil(count / cols);
        for (let k = 0; k < count; k++) {
          const c = k % cols,
            r = Math.floor(k / cols);
          const u = count === 1 ? cam720.cx + (rng() - 0.5) * 60 : 200 + ((c + 0.5) / cols) * 880 + (rng() - 0.5) * 40;
          const v = count === 1 ? cam720.cy + (rng() - 0.5) * 40 : 90 + ((r + 0.5) / rows) * 540 + (rng() - 0.5) * 30;
          const position = at(cam720, u, v, z);
          objects.push(roundel(position, facingCamera(position, tiltDeg * deg, rng() * Math.PI, rng() * Math.PI)));
        }
        const frame = render({ objects, noiseSigma: 1, seed: n + 1 });
        const r = det.detect(frame.luma, frame.width, frame.height);
        const m = match(cam720, frame.truth, r.targets);
        misses += m.misses;
        falses += m.falses.length;
        for (const mm of m.matches) {
          centreErr.push(Math.hypot(mm.u - mm.truth.centrePx[0], mm.v - mm.truth.centrePx[1]));
          relErr.push(dist3(mm.position, mm.truth.position) / mm.truth.distanceM);
        }
        n++;
      }
    }
    const summary = {
      frames: n,
      markers: centreErr.length,
      misses,
      falses,
      centreMedianPx: median(centreErr),
      centreP95Px: quantile(centreErr, 0.95),
      errMedianPct: median(relErr) * 100,
      errP95Pct: quantile(relErr, 0.95) * 100,
    };
    console.log('clean-frame precision', summary);
    expect(misses).toBe(0);
    expect(falses).toBe(0);
    expect(summary.centreMedianPx).toBeLessThanOrEqual(0.05);
    expect(summary.centreP95Px).toBeLessThanOrEqual(0.3);
    expect(summary.errMedianPct).toBeLessThanOrEqual(0.15);
    expect(summary.errP95Pct).toBeLessThanOrEqual(0.6);
  });
});

describe('distractors are never detected', () => {
  const kinds: [string, (p: Vec3, R: number[]) => ScenePlanar][] = [
    [
      'ring of diameter ratio 0.30',
      (p, R) => ({ kind: 'ring', position: p, R, outerDiameterM: OUTER, innerDiameterM: 0.3 * OUTER, paperM: 1.3 * OUTER }),
    ],
    [
      'ring of diameter ratio 0.60',
      (p, R) => ({ kind: 'ring', position: p, R, outerDiameterM: OUTER, innerDiameterM: 0.6 * OUTER, paperM: 1.3 * OUTER }),
    ],
    ['black disc', (p, R) => ({ kind: 'disc', position: p, R, outerDiameterM: OUTER, paperM: 1.3 * OUTER })],
    [
      'square with a round hole',
      (p, R) => ({ kind: 'holedSquare', position: p, R, sideM: 0.11, holeShape: 'round', holeSizeM: 0.045, paperM: 0.15 }),
    ],
    [
      'square with a square hole',
      (p, R) => ({ kind: 'holedSquare', position: p, R, sideM: 0.11, holeShape: 'square', holeSizeM: 0.045, paperM: 0.15 }),
    ],
    ['round letters and strokes', (p, R) => ({ kind: 'strokes', position: p, R, text: 'OCDeo80', letterHeightM: 0.05, paperM: 0.4 })],
  ];
  test('rings of ratio 0.30 and 0.60, discs, holed squares and round letters: zero detections', async () => {
    const det = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
    const found: string[] = [];
    let frame = 0;
    for (const z of [0.8, 1.6, 2.6]) {
      for (const tiltDeg of [0, 45]) {
        // The six kinds on a 3 × 2 layout, rotated through the cells from frame to frame.
        const objects: ScenePlanar[] = [];
        const cells: Vec2[] = [
          [250, 200],
          [640, 200],
          [1030, 200],
          [250, 520],
          [640, 520],
          [1030, 520],
        ];
        kinds.forEach(([, make], k) => {
          const [u, v] = cells[(k + frame) % cells.length];
          const p = at(cam720, u, v, z);
          objects.push(make(p, facingCamera(p, tiltDeg * deg, (u + v) * 0.01, 0.3)));
        });
        const f = render({ objects, noiseSigma: 1.5, seed: frame + 11, floorTexture: frame % 2 === 1 });
        for (const t of det.detect(f.luma, f.width, f.height).targets) {
          const near = kinds.findIndex((_, k) => {
            const [u, v] = cells[(k + frame) % cells.length];
            return Math.hypot(t.outer.cx - u, t.outer.cy - v) < 150;
          });
          found.push(
            `z=${z} tilt=${tiltDeg}: ${near >= 0 ? kinds[near][0] : 'background'} at (${t.outer.cx.toFixed(0)}, ${t.outer.cy.toFixed(0)})`,
          );
        }
        frame++;
      }
    }
    expect(found).toEqual([]);
  });
});

describe('degraded frames', () => {
  const conditions: [string, Partial<RenderOptions>][] = [
    ['strong lighting gradient', { gradient: { fromGain: 0.25, toGain: 1.15, angleRad: 0.4 }, noiseSigma: 2 }],
    ['spotlight and vignetting', { radialLight: { centreGain: 1.2, edgeGain: 0.35 }, vignette: 0.5, noiseSigma: 2 }],
    ['blur σ = 1.5 px', { blurSigmaPx: 1.5, noiseSigma: 2 }],
    ['motion blur 6 px', { motionBlur: { dxPx: 6, dyPx: 2 }, noiseSigma: 2 }],
    ['JPEG quality 40', { jpegQuality: 40, noiseSigma: 2 }],
    ['low contrast (30 %)', { contrast: 0.3, noiseSigma: 2 }],
    ['under-exposed (gain 0.25)', { gain: 0.25, noiseSigma: 1.5 }],
    ['over-exposed (gain 1.8, clipped)', { gain: 1.8, offset: 20, noiseSigma: 2 }],
  ];
  for (const [name, degrade] of conditions) {
    test(`${name}: ≥ 95 % of markers found, no false detections`, async () => {
      const det = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
      const rng = createRng(name.length * 31);
      let visible = 0,
        found = 0,
        falses = 0;
      for (let f = 0; f < 2; f++) {
        const objects: ScenePlanar[] = [];
        // 3 × 4 markers at 1–3 m, tilted up to 50°, plus distractors between them.
        for (let i = 0; i < 3; i++) {
          for (let j = 0; j < 4; j++) {
            const z = 1 + rng() * 2;
            const p = at(cam720, 190 + j * 300 + (rng() - 0.5) * 40, 130 + i * 230 + (rng() - 0.5) * 30, z);
            objects.push(roundel(p, facingCamera(p, rng() * 50 * deg, rng() * Math.PI, rng() * Math.PI)));
          }
        }
        const d = at(cam720, 640, 245, 2.4);
        objects.push({
          kind: 'ring',
          position: d,
          R: rotationFromTiltYaw(0.3),
          outerDiameterM: OUTER,
          innerDiameterM: 0.6 * OUTER,
          paperM: 0.16,
        });
        const frame = render({ objects, floorTexture: true, seed: f + 3, ...degrade });
        const r = det.detect(frame.luma, frame.width, frame.height);
        const m = match(cam720, frame.truth, r.targets);
        visible += frame.truth.filter((t) => t.visible).length;
        found += m.matches.filter((x) => x.truth.visible).length;
        falses += m.falses.length;
      }
      console.log(`${name}: found ${found}/${visible}, false ${falses}`);
      expect(found / visible).toBeGreaterThanOrEqual(0.95);
      expect(falses).toBe(0);
    });
  }
});

describe('tracking', () => {
  test('a jumped target is re-acquired in the same frame and no distractor is ever tracked', async () => {
    const det = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: true });
    const distractors: ScenePlanar[] = [
      {
        kind: 'ring',
        position: at(cam720, 300, 250, 1.5),
        R: rotationFromTiltYaw(0.2),
        outerDiameterM: OUTER,
        innerDiameterM: 0.3 * OUTER,
        paperM: 0.16,
      },
      { kind: 'disc', position: at(cam720, 1000, 500, 1.5), R: rotationFromTiltYaw(0.3), outerDiameterM: 0.1, paperM: 0.14 },
      {
        kind: 'strokes',
        position: at(cam720, 640, 620, 1.5),
        R: rotationFromTiltYaw(0.1),
        text: 'O8e0',
        letterHeightM: 0.06,
        paperM: 0.35,
      },
      {
        kind: 'holedSquare',
        position: at(cam720, 1050, 150, 1.5),
        R: rotationFromTiltYaw(0.1),
        sideM: 0.1,
        holeShape: 'round',
        holeSizeM: 0.042,
        paperM: 0.14,
      },
    ];
    let missedFrames = 0;
    let falseFrames = 0;
    const frames = 24;
    for (let f = 0; f < frames; f++) {
      // Marker A moves smoothly, then jumps across the image at frame 12 and again at 21; marker B enters at frame 8.
      const ua = f < 12 ? 200 + f * 12 : f < 21 ? 900 - (f - 12) * 10 : 450 + (f - 21) * 8;
      const va = f < 12 ? 400 : f < 21 ? 300 : 550;
      const objects: ScenePlanar[] = [...distractors];
      const pa = at(cam720, ua, va, 1.6 + 0.02 * f);
      objects.push(roundel(pa, facingCamera(pa, 0.4, 0.3 * f, 0)));
      if (f >= 8) {
        const pb = at(cam720, 760, 120 + f * 4, 2.0);
        objects.push(roundel(pb, facingCamera(pb, 0.2, 1, 0)));
      }
      const frame = render({ objects, noiseSigma: 1.5, seed: f + 100, blurSigmaPx: 0.7, supersample: 2 });
      const r = det.detect(frame.luma, frame.width, frame.height);
      const m = match(cam720, frame.truth, r.targets);
      if (m.misses > 0) missedFrames++;
      if (m.falses.length > 0) falseFrames++;
    }
    expect(missedFrames).toBe(0);
    expect(falseFrames).toBe(0);
  });

  test('one pass finds 40 markers with no count given', async () => {
    const det = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
    const objects: ScenePlanar[] = [];
    for (let i = 0; i < 5; i++) {
      for (let j = 0; j < 8; j++) {
        const p = at(cam720, 100 + j * 154, 80 + i * 140, 3);
        objects.push(roundel(p, facingCamera(p, 0.3, i + j, 0)));
      }
    }
    const frame = render({ objects, noiseSigma: 1.5, floorTexture: true });
    const r = det.detect(frame.luma, frame.width, frame.height);
    const m = match(cam720, frame.truth, r.targets);
    expect(m.matches.length).toBe(40);
    expect(m.falses.length).toBe(0);
  });
});

// Keeps an unused-helper lint quiet while documenting the Detector type in use.
export type { Detector };
