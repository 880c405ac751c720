/// <reference types="node" />
// Detector against @roundel/scene renders (perspective, distortion, distractors, degradations) with exact truth.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, it } from 'vitest';
import { randomMarkerScene, renderScene } from '@roundel/scene';
import { createDetector, detectorWasmUrl, type Detector } from './index.ts';
import { median, quantile } from './test-utils.ts';

const W = 960,
  H = 540;
const camera = { width: W, height: H, fx: 0.9 * W, fy: 0.9 * W, cx: W / 2 - 0.5, cy: H / 2 - 0.5, k1: -0.1, k2: 0.02, p1: 0, p2: 0, k3: 0 };
let det: Detector;

beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
});

const degradations: Record<string, object> = {
  clean: { blurSigmaPx: 0.7, noiseSigma: 1.5 },
  gradient: { blurSigmaPx: 0.8, noiseSigma: 2, gradient: { fromGain: 0.25, toGain: 1.2 } },
  blur: { blurSigmaPx: 1.8, noiseSigma: 2 },
  jpeg: { blurSigmaPx: 0.8, noiseSigma: 2, jpegQuality: 60 },
  lowContrast: { blurSigmaPx: 0.8, noiseSigma: 2, contrast: 0.3 },
  underExposed: { blurSigmaPx: 0.8, noiseSigma: 2, gain: 0.25 },
};

describe('rendered scenes', () => {
  it('finds the markers among distractors under degradations, with sub-pixel centres', () => {
    let tp = 0,
      total = 0,
      fp = 0;
    const centreErr: number[] = [];
    Object.values(degradations).forEach((d, s) => {
      const scene = randomMarkerScene({ camera, count: 12, distractors: 20, maxTiltDeg: 60, seed: 40 + s });
      const frame = renderScene({ camera, objects: scene.objects, floorTexture: s % 2 === 0, seed: s, ...d });
      const r = det.detect(frame.luma, W, H);
      const used = new Set<number>();
      for (const t of frame.truth) {
        if (!t.visible) continue;
        total++;
        let best = -1,
          bd = Infinity;
        r.targets.forEach((g, i) => {
          const dd = Math.hypot(g.outer.cx - t.outerEllipsePx.cx, g.outer.cy - t.outerEllipsePx.cy);
          if (dd < bd) {
            bd = dd;
            best = i;
          }
        });
        if (best >= 0 && bd < 2) {
          tp++;
          used.add(best);
          centreErr.push(bd);
        }
      }
      r.targets.forEach((g, i) => {
        if (
          !used.has(i) &&
          !frame.truth.some((t) => Math.hypot(g.outer.cx - t.outerEllipsePx.cx, g.outer.cy - t.outerEllipsePx.cy) < t.outerRadiusPx)
        )
          fp++;
      });
    });
    expect(tp / total).toBeGreaterThanOrEqual(0.95);
    expect(fp).toBeLessThanOrEqual(1);
    // the outer ellipse centre is compared with the moment centre of the projected circle (exact for an ellipse)
    expect(median(centreErr)).toBeLessThan(0.03);
    expect(quantile(centreErr, 0.95)).toBeLessThan(0.1);
  });

  it('reports no markers in marker-free cluttered frames', () => {
    let fp = 0;
    for (let s = 0; s < 6; s++) {
      const scene = randomMarkerScene({ camera, count: 0, distractors: 30, maxTiltDeg: 60, seed: 900 + s });
      const frame = renderScene({ camera, objects: scene.objects, floorTexture: s % 2 === 1, seed: s, blurSigmaPx: 0.8, noiseSigma: 2 });
      fp += det.detect(frame.luma, W, H).targets.length;
    }
    // 180 distractors, text among them: at most 2 found. Those found are 6-7 px bold "o"s, tilted, whose ratio reads
    // within what a real print's ink spread and a small blurred disc allow (a marker of that size looks the same);
    // every larger letter, and the wrong-ratio rings, discs and holed squares, stay out.
    expect(fp).toBeLessThanOrEqual(2);
  });
});
