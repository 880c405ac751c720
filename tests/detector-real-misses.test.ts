// One rendered case per miss that the real photographs of ../shared/real-images showed (issue 12), each against exact
// truth: what ended the segment there in the real image is named in each case.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Detector, type Target } from '@roundel/detector';
import { ellipseToPose } from '@roundel/geometry';
import {
  COMBINED_CONDITIONS,
  facingCamera,
  makeCamera,
  photoScene,
  renderPhoto,
  type CameraModel,
  type PhotoOptions,
  type ScenePlanar,
  type TruthMarker,
  type Vec3,
} from '@roundel/scene';

const OUTER = 0.122,
  INNER = 0.05;
const deg = Math.PI / 180;

let det: Detector;
beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
});

const at = (cam: CameraModel, u: number, v: number, z: number): Vec3 => [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];
function marker(cam: CameraModel, u: number, v: number, radiusPx: number, tiltDeg: number, axis: number, paperM?: number): ScenePlanar {
  const p = at(cam, u, v, (cam.fx * OUTER) / 2 / radiusPx);
  return {
    kind: 'roundel',
    position: p,
    R: facingCamera(p, tiltDeg * deg, axis, 0.4),
    outerDiameterM: OUTER,
    innerDiameterM: INNER,
    paperM,
  };
}

interface Score {
  found: number;
  visible: number;
  falses: number;
  worstPx: number;
}

/** Every visible truth marker matched to the nearest unused detection (its projected centre, for a pattern outerM/innerM) within half its radius; the rest are false. */
function score(cam: CameraModel, truth: TruthMarker[], targets: Target[], outerM: number, innerM: number): Score {
  const centres = targets.map((t) => ellipseToPose(cam, t.outer, outerM, { inner: t.inner, innerDiameterM: innerM }).centrePx);
  const used = new Set<number>();
  let found = 0,
    worstPx = 0;
  const visible = truth.filter((t) => t.visible);
  for (const tr of visible) {
    let best = -1,
      bestD = Infinity;
    centres.forEach((c, i) => {
      const d = Math.hypot(c[0] - tr.centrePx[0], c[1] - tr.centrePx[1]);
      if (!used.has(i) && d < bestD) [best, bestD] = [i, d];
    });
    if (best >= 0 && bestD < 0.5 * tr.outerRadiusPx) {
      used.add(best);
      found++;
      worstPx = Math.max(worstPx, bestD);
    }
  }
  return { found, visible: visible.length, falses: targets.length - used.size, worstPx };
}

/** Renders a photo of the default pattern and scores a cold detection of it. */
function detectFrame(opts: PhotoOptions, seed: number): Score {
  const frame = renderPhoto({ supersample: 4, seed, ...opts });
  det.reset();
  return score(opts.camera, frame.truth, det.detect(frame.luma, frame.width, frame.height).targets, OUTER, INNER);
}

describe('real-image misses, rendered', () => {
  const cam = makeCamera(640, 480, { fx: 600, fy: 600, cx: 320, cy: 240 });

  // TiiJeiJ8/WhyConID-py img_test.jpg: a small robot's marker, tilted (outer axes 0.65), soft (edge sigma 2.8 px), whose
  // inner edge reads rounder (0.78) than concentric circles allow: 1 - roundness 0.18 where 0.03 passed (16, inner not
  // similar). A print bent over a robot's round top reads so: the bend squeezes the outer circle more than the inner.
  test.each([0.08, 0.1])('a tilted, soft print bent over a cylinder of radius %s m: found, centre within 1 px', (bendRadiusM) => {
    const m = marker(cam, 320, 240, 29, 50, 1.97);
    const r = detectFrame(
      {
        camera: cam,
        objects: [{ ...m, paperM: OUTER * 1.25, bendRadiusM }],
        background: 175,
        blurSigmaPx: 2.4,
        noiseSigma: 1.5,
        jpegQuality: 80,
      },
      5,
    );
    expect(r.found, 'the bent print').toBe(1);
    expect(r.falses).toBe(0);
    expect(r.worstPx).toBeLessThan(1);
  });

  // The same image, before that: the marker sits on the robot's white top, off its centre, so its white margin is narrow
  // on one side, and the blur runs it into the beige floor (half-way between ink and paper) there: 24, dirty margin.
  test.each([1.2, 2.4])(
    'a cut-out ring off the centre of a white robot top on a beige floor, blur %s px: found, centre within 0.5 px',
    (blurSigmaPx) => {
      const p = at(cam, 320, 240, (cam.fx * OUTER) / 2 / 29);
      const R = facingCamera(p, 35 * deg, 1.9, 0.4);
      const ex: Vec3 = [R[0], R[3], R[6]],
        n: Vec3 = [R[2], R[5], R[8]];
      const top: ScenePlanar = {
        kind: 'disc',
        position: [0, 1, 2].map((i) => p[i] + 0.1 * OUTER * ex[i] + 0.002 * n[i]) as Vec3,
        R,
        outerDiameterM: 1.3 * OUTER,
        ink: 235,
        paperM: 0,
      };
      const ring: ScenePlanar = { kind: 'roundel', position: p, R, outerDiameterM: OUTER, innerDiameterM: INNER, paperM: 0 };
      const r = detectFrame({ camera: cam, objects: [top, ring], background: 130, blurSigmaPx, noiseSigma: 1.5, jpegQuality: 85 }, 3);
      expect(r.found, 'the ring on the robot top').toBe(1);
      expect(r.falses).toBe(0);
      expect(r.worstPx).toBeLessThan(0.5);
    },
  );

  // jiseongyoo/Finding-Concentric-Contrasting-Circles fiveCCC frames: webcam targets of 5-6.5 px outer radius, soft and
  // smeared by a hand-held board, JPEG. Two died on the shape test (16: at r_in 3 px the blur moves the inner edge by a
  // part of sigma that differs around it, a few hundredths of roundness beyond the pixel grid's allowance).
  test('tiny webcam targets (r 5.5-7.2 px), lens blur 0.7 px, smeared 3 px, JPEG 70: at least 95 of 96 found, none false', () => {
    let found = 0,
      visible = 0,
      falses = 0;
    for (let f = 0; f < 8; f++) {
      const objects: ScenePlanar[] = [];
      for (let i = 0; i < 6; i++)
        for (let j = 0; j < 2; j++)
          objects.push(
            marker(cam, 60 + 100 * i, 100 + 200 * j + 13 * f, 5.5 + 0.25 * i + 0.4 * j, 10 + 5 * ((f + i) % 6), 0.5 * i + f, OUTER * 1.6),
          );
      const a = 0.7 * f + 0.3;
      const r = detectFrame(
        {
          camera: cam,
          objects,
          background: 120,
          floorTexture: true,
          blurSigmaPx: 0.7,
          noiseSigma: 2,
          jpegQuality: 70,
          lineBlur: { dxPx: 3 * Math.cos(a), dyPx: 3 * Math.sin(a) },
        },
        11 + f,
      );
      found += r.found;
      visible += r.visible;
      falses += r.falses;
    }
    console.log(`tiny smeared targets: ${found} of ${visible} found, ${falses} false`);
    expect(visible).toBe(96);
    expect(found).toBeGreaterThanOrEqual(95);
    expect(falses).toBe(0);
  });
});

// Real webcam and phone frames of other black-ring targets (ring boards, a landing pad: inner / outer 0.5-0.63, with the
// detector set to their pattern) were found half as often as the default roundel: the same frames, drawn with each
// pattern, under the hard set's combined degradations, must give the same recall.
describe('other patterns, set by outerDiameterM / innerDiameterM', () => {
  test('inner/outer 0.50 and 0.625 under combined degradations: recall >= 90 % and within 6 points of 50/122 on the same scenes, none false', async () => {
    const cam = makeCamera(960, 540, { fx: 800, fy: 800, cx: 481.2, cy: 268.9, k1: -0.05 });
    const recall: number[] = [];
    for (const [outer, inner] of [
      [0.122, 0.05],
      [0.2, 0.1],
      [0.16, 0.1],
    ]) {
      const d = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: outer, innerDiameterM: inner, track: false });
      let found = 0,
        visible = 0,
        falses = 0;
      for (let s = 0; s < 12; s++) {
        const ps = photoScene(7100 + s, {
          camera: cam,
          pool: [...COMBINED_CONDITIONS],
          maxConditions: 3,
          outerDiameterM: outer,
          innerDiameterM: inner,
        });
        const fr = renderPhoto(ps.options);
        const sc = score(cam, fr.truth, d.detect(fr.luma, fr.width, fr.height).targets, outer, inner);
        found += sc.found;
        visible += sc.visible;
        falses += sc.falses;
      }
      console.log(`pattern ${inner}/${outer} (ratio ${(inner / outer).toFixed(3)}): ${found} of ${visible} found, ${falses} false`);
      recall.push(found / visible);
      expect(falses).toBe(0);
    }
    for (const r of recall) {
      expect(r).toBeGreaterThanOrEqual(0.9);
      expect(Math.abs(r - recall[0])).toBeLessThanOrEqual(0.06);
    }
  });
});
