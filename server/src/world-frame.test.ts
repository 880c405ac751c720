import { describe, expect, it } from 'vitest';
import { composePose2, fitRigid2D, resolveWorldFrame } from './world-frame.ts';

const grid = { rows: 2, cols: 2, spacingM: [1, 0.8] as [number, number] };

describe('world frame', () => {
  it('fitRigid2D recovers a known rotation and translation', () => {
    const a: [number, number][] = [
      [0, 0],
      [1, 0],
      [0, 2],
      [3, 1],
    ];
    const th = 0.3,
      c = Math.cos(th),
      s = Math.sin(th);
    const b = a.map(([x, y]) => [c * x - s * y + 0.5, s * x + c * y - 1] as [number, number]);
    const f = fitRigid2D(a, b);
    expect(f.theta).toBeCloseTo(0.3, 10);
    expect(f.tx).toBeCloseTo(0.5, 10);
    expect(f.ty).toBeCloseTo(-1, 10);
    expect(f.rms).toBeLessThan(1e-12);
  });

  it('originCamera puts the origin slot at (0, 0)', () => {
    const r = resolveWorldFrame({ source: 'originCamera', originSlot: 'r1c1' }, grid, { theta: 0, tx: 0, ty: 0 }, []);
    expect(r).toMatchObject({ ok: true, worldFrame: { transform: { theta: 0, tx: -1, ty: 0.8 } } });
  });

  it('fourMarkers maps the four tracked markers onto the measured rectangle', () => {
    const current = { theta: 0, tx: 0, ty: 0 };
    // Markers seen at a rectangle rotated by 90° and shifted.
    const tracks = [
      { targetId: 'a', position: [2, 1, 0] as [number, number, number] },
      { targetId: 'b', position: [2, 3, 0] as [number, number, number] },
      { targetId: 'c', position: [1, 1, 0] as [number, number, number] },
      { targetId: 'd', position: [1, 3, 0] as [number, number, number] },
    ];
    const r = resolveWorldFrame(
      { source: 'fourMarkers', originSlot: 'r0c0', targetIds: ['a', 'b', 'c', 'd'], sizeM: [2, 1] },
      grid,
      current,
      tracks,
    );
    if (!r.ok) throw new Error(r.message);
    const t = r.worldFrame.transform!;
    const apply = (p: number[]) => [
      Math.cos(t.theta) * p[0] - Math.sin(t.theta) * p[1] + t.tx,
      Math.sin(t.theta) * p[0] + Math.cos(t.theta) * p[1] + t.ty,
    ];
    expect(apply([2, 1])[0]).toBeCloseTo(0, 9);
    expect(apply([2, 1])[1]).toBeCloseTo(0, 9);
    expect(apply([1, 3])[0]).toBeCloseTo(2, 9);
    expect(apply([1, 3])[1]).toBeCloseTo(1, 9);
    const missing = resolveWorldFrame(
      { source: 'fourMarkers', originSlot: 'r0c0', targetIds: ['a', 'b', 'c', 'x'], sizeM: [2, 1] },
      grid,
      current,
      tracks,
    );
    expect(missing).toMatchObject({ ok: false, message: expect.stringMatching(/x are not tracked/) });
  });

  it('composePose2 applies the right transform last', () => {
    const p = composePose2({ theta: Math.PI / 2, tx: 1, ty: 0 }, { theta: 0, tx: 1, ty: 0 });
    expect(p.theta).toBeCloseTo(Math.PI / 2);
    expect(p.tx).toBeCloseTo(1);
    expect(p.ty).toBeCloseTo(1);
  });
});
