import { beforeAll, describe, expect, it } from 'vitest';
import { rotationFromTiltYaw, renderScene } from '@roundel/scene';
import { findCircleGrid, type BlobFinder } from './index.ts';
import { loadBlobFinder } from './testing/blob-finder.ts';
import { renderGridView } from './testing/views.ts';

const cam = { width: 640, height: 480, fx: 600, fy: 600, cx: 319.5, cy: 239.5, k1: -0.1, k2: 0.05, p1: 0, p2: 0, k3: 0 };
let finder: BlobFinder;
beforeAll(async () => {
  finder = (await loadBlobFinder()).finder;
});

function maxError(a: [number, number][], b: [number, number][]): number {
  return Math.max(...a.map((p, i) => Math.hypot(p[0] - b[i][0], p[1] - b[i][1])));
}

describe('findCircleGrid', () => {
  it('finds all 44 dots of a frontal 4 x 11 grid in OpenCV order with sub-pixel centres', () => {
    const f = renderGridView(cam, { position: [0, 0, 0.55], R: rotationFromTiltYaw(0) }, { supersample: 8, noiseSigma: 1 });
    const r = findCircleGrid(finder, f.luma, 640, 480);
    expect(r.ok).toBe(true);
    if (!r.ok) return;
    expect(r.imagePoints).toHaveLength(44);
    expect(r.objectPoints[5]).toEqual([(2 * 1 + 1) * 0.02, 0.02, 0]); // row 1, col 1
    expect(maxError(r.imagePoints, f.grids[0].imagePointsPx)).toBeLessThan(0.06);
    expect(r.quality.blurPx).toBeLessThan(1.5);
  });

  it('keeps the printed orientation when the sheet is upside down, turned 90° or tilted 40°', () => {
    for (const [spin, tilt, axis] of [
      [Math.PI, 0, 0],
      [Math.PI / 2, 0.4, 1],
      [-2.2, 0.7, 2.5],
      [0.3, 0.7, 0.8],
    ]) {
      const f = renderGridView(
        cam,
        { position: [0.01, -0.01, 0.6], R: rotationFromTiltYaw(tilt, axis, spin) },
        { supersample: 4, noiseSigma: 1 },
      );
      const r = findCircleGrid(finder, f.luma, 640, 480);
      expect(r.ok, `spin ${spin}`).toBe(true);
      if (r.ok) expect(maxError(r.imagePoints, f.grids[0].imagePointsPx)).toBeLessThan(0.1);
    }
  });

  it('rejects a grid cut by the frame edge with an actionable reason', () => {
    const f = renderGridView(cam, { position: [0.25, 0, 0.55], R: rotationFromTiltYaw(0) });
    expect(f.grids[0].inFrame).toBe(false);
    const r = findCircleGrid(finder, f.luma, 640, 480);
    expect(r.ok).toBe(false);
    if (!r.ok) {
      expect(r.code).toBe('partial');
      expect(r.reason).toMatch(/move the sheet fully into view/);
    }
  });

  it('rejects a heavily blurred view (sigma 4 px) as blurred', () => {
    const f = renderGridView(cam, { position: [0, 0, 0.5], R: rotationFromTiltYaw(0.3, 1) }, { blurSigmaPx: 4 });
    const r = findCircleGrid(finder, f.luma, 640, 480);
    expect(r.ok).toBe(false);
    if (!r.ok) {
      expect(r.code).toBe('blurred');
      expect(r.reason).toMatch(/hold still/);
      expect(r.quality!.blurPx).toBeGreaterThan(3);
    }
  });

  it('accepts the same 4 px blur on big dots (high-resolution photo), where it costs little accuracy', () => {
    const hd = { width: 1280, height: 720, fx: 1400, fy: 1400, cx: 639.5, cy: 359.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0 };
    const f = renderGridView(
      hd,
      { position: [0, 0, 0.33], R: rotationFromTiltYaw(0.3, 1, Math.PI / 2) },
      { blurSigmaPx: 4, supersample: 2 },
    );
    const r = findCircleGrid(finder, f.luma, 1280, 720);
    expect(r.ok).toBe(true);
    if (r.ok) {
      expect(r.quality.dotRadiusPx).toBeGreaterThan(15);
      expect(maxError(r.imagePoints, f.grids[0].imagePointsPx)).toBeLessThan(0.15);
    }
  });

  it('says no grid on an empty sheet and reports a wrong pattern size', () => {
    const empty = renderScene({
      camera: cam,
      objects: [{ kind: 'paper', position: [0, 0, 0.5], R: rotationFromTiltYaw(0), widthM: 0.3, heightM: 0.3 }],
    });
    const r0 = findCircleGrid(finder, empty.luma, 640, 480);
    expect(r0.ok).toBe(false);
    if (!r0.ok) expect(r0.code).toBe('noGrid');
    const f = renderGridView(cam, { position: [0, 0, 0.55], R: rotationFromTiltYaw(0) });
    const r1 = findCircleGrid(finder, f.luma, 640, 480, { cols: 4, rows: 9 });
    expect(r1.ok).toBe(false);
    if (!r1.ok) {
      expect(r1.code).toBe('ambiguous');
      expect(r1.reason).toMatch(/found 44 dots.*expected 4 × 9 = 36/);
    }
  });

  it('names the bad option', () => {
    const luma = new Uint8Array(640 * 480);
    expect(() => findCircleGrid(finder, luma, 640, 480, { cols: 1 })).toThrow(/cols: expected an integer in 2\.\.50/);
    expect(() => findCircleGrid(finder, luma, 640, 480, { spacingM: -1 })).toThrow(/spacingM/);
    expect(() => findCircleGrid(finder, luma.subarray(0, 100), 640, 480)).toThrow(/luma: expected a Uint8Array/);
  });
});
