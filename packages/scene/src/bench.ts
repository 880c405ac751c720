// Render-speed table: `npx tsx packages/scene/src/bench.ts` (not a test; timings vary with machine load).
import { makeCamera } from './camera.ts';
import { randomMarkerScene } from './random-scene.ts';
import { renderScene, type RenderOptions } from './render.ts';

const rows: string[] = [
  '| size | markers | distractors | options | first ms | warm wall ms (median of 5) | warm CPU ms (median) |',
  '|---|---|---|---|---|---|---|',
];
for (const [w, h] of [
  [640, 480],
  [1280, 720],
  [1920, 1080],
] as const) {
  const camera = { ...makeCamera(w, h, { hfovDeg: 65 }), k1: -0.08, k2: 0.01 };
  for (const [count, extra, label] of [
    [20, {}, 'plain'],
    [20, { noiseSigma: 3, blurSigmaPx: 0.8 }, 'noise+blur'],
    [50, { floorTexture: true, noiseSigma: 3 }, 'floor+noise'],
  ] as [number, Partial<RenderOptions>, string][]) {
    const scene = randomMarkerScene({ camera, count, distractors: 10, seed: 1 });
    const times: number[] = [],
      cpu: number[] = [];
    for (let r = 0; r < 6; r++) {
      const t0 = performance.now(),
        c0 = process.cpuUsage();
      renderScene({ ...scene, ...extra });
      const c = process.cpuUsage(c0);
      times.push(performance.now() - t0);
      cpu.push((c.user + c.system) / 1000);
    }
    const med = (a: number[]): number => a.slice(1).sort((x, y) => x - y)[2];
    rows.push(`| ${w}x${h} | ${count} | 10 | ${label} | ${times[0].toFixed(0)} | ${med(times).toFixed(0)} | ${med(cpu).toFixed(0)} |`);
  }
}
console.log(rows.join('\n'));
