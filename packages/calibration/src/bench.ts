// Calibration benchmark: grid detection per 1280×720 view (detector wasm blobs + TS lattice + refinement) and the
// opencv.js solve for 15 views, with the accuracy reached. Run: npx tsx packages/calibration/src/bench.ts
import { calibrateCamera, findCircleGrid, loadOpenCV, type CalibrationView, type CameraModel } from './index.ts';
import { loadBlobFinder } from './testing/blob-finder.ts';
import { renderViewSet } from './testing/views.ts';

const { finder, kind } = await loadBlobFinder();
const cams: CameraModel[] = [
  { width: 640, height: 480, fx: 610, fy: 611.5, cx: 322.4, cy: 236.9, k1: -0.12, k2: 0.08, p1: 0.0008, p2: -0.0005, k3: -0.02 },
  { width: 1280, height: 720, fx: 1010, fy: 1008, cx: 636.2, cy: 363.7, k1: 0.09, k2: -0.15, p1: -0.0006, p2: 0.0004, k3: 0.05 },
];
const t0 = performance.now();
await loadOpenCV();
const initMs = performance.now() - t0;
const rows: string[][] = [];
for (const cam of cams) {
  const views = renderViewSet(cam, 15, { supersample: 8, noiseSigma: 1, seed: cam.width });
  const good: CalibrationView[] = [];
  for (const v of views) {
    const r = findCircleGrid(finder, v.frame.luma, cam.width, cam.height);
    if (r.ok) good.push({ imagePoints: r.imagePoints, objectPoints: r.objectPoints, dotAreasPx: r.dotAreasPx });
  }
  // timing: 5 passes over the 15 views after the first (JIT warm-up)
  // medians over 5 passes (robust to other processes on a shared machine)
  const t: Record<'blobs' | 'lattice' | 'refine' | 'total', number[]> = { blobs: [], lattice: [], refine: [], total: [] };
  const cpu0 = process.cpuUsage();
  for (let pass = 0; pass < 5; pass++)
    for (const v of views) {
      const r = findCircleGrid(finder, v.frame.luma, cam.width, cam.height);
      for (const k of Object.keys(t) as (keyof typeof t)[]) t[k].push(r.timingsMs[k]);
    }
  const cpu = process.cpuUsage(cpu0);
  const cpuMsPerView = (cpu.user + cpu.system) / 1000 / (5 * views.length);
  const med = (a: number[]) => [...a].sort((x, y) => x - y)[a.length >> 1];
  let errSum = 0,
    errN = 0;
  views.forEach((v, k) => {
    const r = findCircleGrid(finder, v.frame.luma, cam.width, cam.height);
    if (r.ok)
      r.imagePoints.forEach((p, i) => {
        errSum += (p[0] - v.truthPx[i][0]) ** 2 + (p[1] - v.truthPx[i][1]) ** 2;
        errN++;
      });
    void k;
  });
  const solves: number[] = [];
  let res = await calibrateCamera(good, cam.width, cam.height);
  for (let k = 0; k < 3; k++) {
    res = await calibrateCamera(good, cam.width, cam.height);
    solves.push(res.timingsMs.solve);
  }
  const c0 = process.cpuUsage();
  await calibrateCamera(good, cam.width, cam.height);
  const c1 = process.cpuUsage(c0);
  const solveCpuMs = (c1.user + c1.system) / 1000;
  let noBias = await calibrateCamera(good, cam.width, cam.height, { dotDiameterM: 0 });
  const noBiasMs = [noBias.timingsMs.solve];
  for (let k = 0; k < 2; k++) {
    noBias = await calibrateCamera(good, cam.width, cam.height, { dotDiameterM: 0 });
    noBiasMs.push(noBias.timingsMs.solve);
  }
  const c = res.camera;
  rows.push([
    `${cam.width}x${cam.height}`,
    `${good.length}/15`,
    med(t.total).toFixed(2),
    cpuMsPerView.toFixed(2),
    med(t.blobs).toFixed(2),
    med(t.lattice).toFixed(2),
    med(t.refine).toFixed(2),
    Math.sqrt(errSum / errN).toFixed(4),
    Math.min(...solves).toFixed(0),
    solveCpuMs.toFixed(0),
    Math.min(...noBiasMs).toFixed(0),
    res.rms.toFixed(4),
    ((c.fx / cam.fx - 1) * 100).toFixed(4),
    ((c.fy / cam.fy - 1) * 100).toFixed(4),
    (c.cx - cam.cx).toFixed(3),
    (c.cy - cam.cy).toFixed(3),
    ((noBias.camera.fx / cam.fx - 1) * 100).toFixed(4),
  ]);
}
const head = [
  'size',
  'found',
  'grid ms (median)',
  'grid CPU ms',
  'blobs',
  'lattice',
  'refine',
  'centre rms px',
  'solve ms (best of 3)',
  'solve CPU ms',
  'solve ms no bias corr.',
  'rms px',
  'fx err %',
  'fy err %',
  'cx err px',
  'cy err px',
  'fx err % no bias corr.',
];
console.log(
  `blob finder: ${kind}; opencv.js init ${initMs.toFixed(0)} ms; load average ${(await import('node:os')).loadavg()[0].toFixed(1)}`,
);
console.log(`| ${head.join(' | ')} |\n|${head.map(() => '---').join('|')}|`);
for (const r of rows) console.log(`| ${r.join(' | ')} |`);
