import { beforeAll, describe, expect, it } from 'vitest';
import { rotationFromTiltYaw } from '@roundel/scene';
import { calibrateCamera, findCircleGrid, type BlobFinder, type CalibrationView, type CameraModel } from './index.ts';
import { loadBlobFinder } from './testing/blob-finder.ts';
import { loadOpenCVForTests } from './testing/opencv-node.ts';
import { renderGridView, renderViewSet } from './testing/views.ts';

let finder: BlobFinder;
beforeAll(async () => {
  finder = (await loadBlobFinder()).finder;
  await loadOpenCVForTests();
});

const cameras: CameraModel[] = [
  { width: 640, height: 480, fx: 610, fy: 611.5, cx: 322.4, cy: 236.9, k1: -0.12, k2: 0.08, p1: 0.0008, p2: -0.0005, k3: -0.02 },
  { width: 1280, height: 720, fx: 1010, fy: 1008, cx: 636.2, cy: 363.7, k1: 0.09, k2: -0.15, p1: -0.0006, p2: 0.0004, k3: 0.05 },
];

describe.each(cameras)('calibrateCamera $width x $height', (cam) => {
  it('recovers focal lengths within 0.1 %, the principal point within 1 px, RMS < 0.1 px from 15 views, rejecting bad views', async () => {
    const views = renderViewSet(cam, 15, { supersample: 8, noiseSigma: 1, seed: cam.width });
    // Two bad views: the sheet half out of the frame, and heavy blur.
    const partial = renderGridView(
      cam,
      { position: [0.45 * (cam.width / cam.fx) * 0.6, 0, 0.6], R: rotationFromTiltYaw(0.2, 1) },
      { seed: 3 },
    );
    const blurred = renderGridView(cam, { position: [0, 0, 0.6], R: rotationFromTiltYaw(0.3, 2) }, { blurSigmaPx: 4.5, seed: 4 });
    const good: CalibrationView[] = [];
    const rejected: { name: string; code: string; reason: string }[] = [];
    const frames = [
      ...views.map((v, k) => ({ name: `view${k}`, luma: v.frame.luma })),
      { name: 'partial', luma: partial.luma },
      { name: 'blurred', luma: blurred.luma },
    ];
    for (const f of frames) {
      const r = findCircleGrid(finder, f.luma, cam.width, cam.height);
      if (r.ok) good.push({ imagePoints: r.imagePoints, objectPoints: r.objectPoints, name: f.name, dotAreasPx: r.dotAreasPx });
      else rejected.push({ name: f.name, code: r.code, reason: r.reason });
    }
    expect(rejected.map((r) => [r.name, r.code])).toEqual([
      ['partial', 'partial'],
      ['blurred', 'blurred'],
    ]);
    expect(rejected[0].reason).toMatch(/move the sheet fully into view/);
    expect(rejected[1].reason).toMatch(/hold still/);
    expect(good).toHaveLength(15);

    const res = await calibrateCamera(good, cam.width, cam.height);
    const c = res.camera;
    expect(Math.abs(c.fx / cam.fx - 1)).toBeLessThan(0.001);
    expect(Math.abs(c.fy / cam.fy - 1)).toBeLessThan(0.001);
    expect(Math.abs(c.cx - cam.cx)).toBeLessThan(1);
    expect(Math.abs(c.cy - cam.cy)).toBeLessThan(1);
    expect(res.rms).toBeLessThan(0.1);
    expect(Math.abs(c.k1 - cam.k1)).toBeLessThan(0.01);
    expect(res.views).toHaveLength(15);
    expect(res.views.every((v) => v.errorPx < 0.1)).toBe(true);
    expect(res.dropped).toEqual([]);
    expect(res.std.fx).toBeGreaterThan(0);
    expect(res.std.fx).toBeLessThan(1);
    expect(res.dotDiameterM).toBeCloseTo(0.01, 3);
  });
});

describe('calibrateCamera outliers and errors', () => {
  const cam = cameras[0];
  let views: CalibrationView[] = [];
  beforeAll(() => {
    views = renderViewSet(cam, 8, { supersample: 4, noiseSigma: 1, seed: 11 }).map((v, k) => {
      const r = findCircleGrid(finder, v.frame.luma, cam.width, cam.height);
      if (!r.ok) throw new Error(r.reason);
      return { imagePoints: r.imagePoints, objectPoints: r.objectPoints, name: `v${k}` };
    });
  });

  it('drops a view whose points are off by ~1.5 px and solves again', async () => {
    const bad = {
      ...views[3],
      imagePoints: views[3].imagePoints.map(([u, v], i) => [u + 1.5 * Math.sin(i * 1.7), v + 1.5 * Math.cos(i * 2.3)] as [number, number]),
    };
    const res = await calibrateCamera([...views.slice(0, 3), bad, ...views.slice(4)], cam.width, cam.height);
    expect(res.dropped.map((d) => d.name)).toEqual(['v3']);
    expect(res.dropped[0].reason).toMatch(/outlier/);
    expect(res.views).toHaveLength(7);
    expect(res.rms).toBeLessThan(0.1);
    expect(Math.abs(res.camera.fx / cam.fx - 1)).toBeLessThan(0.003);
  });

  it('refuses too few views with a message saying what to do', async () => {
    await expect(calibrateCamera(views.slice(0, 4), cam.width, cam.height)).rejects.toThrow(/too few good views: 4, need at least 5/);
    await expect(calibrateCamera(views, cam.width, cam.height, { outlierFactor: 0.5 })).rejects.toThrow(/outlierFactor/);
  });
});
