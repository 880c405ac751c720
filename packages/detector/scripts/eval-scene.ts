// Recall, false positives and ellipse accuracy on @roundel/scene renders: `npx tsx packages/detector/scripts/eval-scene.ts` (N=frames per case, W/H size).
import { readFileSync } from 'node:fs';
import { createDetector, detectorWasmUrl } from '@roundel/detector';
import { renderScene, randomMarkerScene } from '@roundel/scene';
const det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
const W = Number(process.env.W ?? 1280),
  H = Number(process.env.H ?? 720);
const camera = { width: W, height: H, fx: 0.9 * W, fy: 0.9 * W, cx: W / 2 - 0.5, cy: H / 2 - 0.5, k1: -0.1, k2: 0.02, p1: 0, p2: 0, k3: 0 };
const degr: Record<string, object> = {
  clean: { blurSigmaPx: 0.7, noiseSigma: 1.5 },
  gradient: { blurSigmaPx: 0.8, noiseSigma: 2, gradient: { fromGain: 0.25, toGain: 1.2 } },
  blur: { blurSigmaPx: 1.8, noiseSigma: 2 },
  jpeg: { blurSigmaPx: 0.8, noiseSigma: 2, jpegQuality: 60 },
  lowcontrast: { blurSigmaPx: 0.8, noiseSigma: 2, contrast: 0.3 },
  under: { blurSigmaPx: 0.8, noiseSigma: 2, gain: 0.25 },
  over: { blurSigmaPx: 0.8, noiseSigma: 2, gain: 1.6, offset: 40 },
  motion: { blurSigmaPx: 0.6, noiseSigma: 2, motionBlur: { dxPx: 4, dyPx: 1 } },
};
for (const [name, d] of Object.entries(degr)) {
  let tp = 0,
    fp = 0,
    total = 0;
  const ce: number[] = [],
    ae: number[] = [];
  let ms = 0;
  for (let s = 0; s < Number(process.env.N ?? 4); s++) {
    const sc = randomMarkerScene({ camera, count: 20, distractors: 30, maxTiltDeg: 60, seed: 100 + s });
    const fr = renderScene({ camera, objects: sc.objects, floorTexture: s % 2 == 0, seed: s, ...d });
    const r = det.detect(fr.luma, W, H);
    ms += r.stats.timingsMs.total;
    const used = new Set<number>();
    for (const t of fr.truth) {
      if (!t.visible) continue;
      total++;
      let best = -1,
        bd = 1e9;
      r.targets.forEach((g, i) => {
        const dd = Math.hypot(g.outer.cx - t.outerEllipsePx.cx, g.outer.cy - t.outerEllipsePx.cy);
        if (dd < bd) {
          bd = dd;
          best = i;
        }
      });
      if (best >= 0 && bd < Math.max(2, 0.2 * t.outerRadiusPx)) {
        tp++;
        used.add(best);
        ce.push(bd);
        const g = r.targets[best];
        ae.push(Math.abs(Math.sqrt(g.outer.a * g.outer.b) / Math.sqrt(t.outerEllipsePx.a * t.outerEllipsePx.b) - 1));
      }
    }
    // unmatched detections near invisible (occluded / partially out) truth markers are not false
    r.targets.forEach((g, i) => {
      if (used.has(i)) return;
      const near = fr.truth.some((t) => Math.hypot(g.outer.cx - t.outerEllipsePx.cx, g.outer.cy - t.outerEllipsePx.cy) < t.outerRadiusPx);
      if (!near) fp++;
    });
  }
  ce.sort((a, b) => a - b);
  ae.sort((a, b) => a - b);
  const q = (a: number[], p: number) => a[Math.min(a.length - 1, Math.floor(p * a.length))];
  console.log(
    `${name.padEnd(12)} recall ${((tp / total) * 100).toFixed(1)}% (${tp}/${total}) FP ${fp}  centre med ${q(ce, 0.5)?.toFixed(3)} p95 ${q(ce, 0.95)?.toFixed(3)}  size rel med ${(q(ae, 0.5) * 100).toFixed(3)}% p95 ${(q(ae, 0.95) * 100).toFixed(3)}%  ${(ms / Number(process.env.N ?? 4)).toFixed(1)} ms`,
  );
}
