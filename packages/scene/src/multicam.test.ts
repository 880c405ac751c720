import { mkdtempSync, readFileSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import {
  cameraTruth,
  customScene,
  gridScene,
  lineScene,
  makeRig,
  phaseFrames,
  readFrameStamp,
  renderMultiCamScene,
  sceneTruth,
  toOriginFrame,
  Trajectory,
  trueFloorPoseInOriginFrame,
  worldToCamera,
  writeFrameStamp,
  type MultiCamScene,
} from './multicam.ts';
import { y4mHeader } from './io.ts';

const dir = mkdtempSync(join(tmpdir(), 'roundel-multicam-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

describe('rig', () => {
  it('spaces downward cameras so neighbours share a quarter of their footprint, with seeded placement errors within the bounds', () => {
    const rig = makeRig({ rows: 2, cols: 3, placementErrors: { maxYawDeg: 1, maxPositionM: 0.01, seed: 4 } });
    expect(rig.cameras.map((c) => c.slot)).toEqual(['r0c0', 'r0c1', 'r0c2', 'r1c0', 'r1c1', 'r1c2']);
    expect(rig.footprintM[0]).toBeCloseTo(2 * 1.5 * Math.tan(Math.PI / 6), 3); // 60° horizontal field of view at 1.5 m
    expect(rig.spacingM[0]).toBeCloseTo(rig.footprintM[0] * 0.75, 2);
    for (const c of rig.cameras) {
      expect(Math.abs(c.error.yawDeg)).toBeLessThanOrEqual(1);
      expect(Math.hypot(c.error.dxM, c.error.dyM)).toBeLessThanOrEqual(0.01);
      expect(c.nominalM).toEqual([c.col * rig.spacingM[0], -c.row * rig.spacingM[1], 1.5]);
    }
    expect(Math.max(...rig.cameras.map((c) => Math.abs(c.error.yawDeg)))).toBeGreaterThan(0.2);
    // same seed, same errors; another seed, others
    expect(makeRig({ rows: 2, cols: 3, placementErrors: { seed: 4 } }).cameras[1].error).toEqual(rig.cameras[1].error);
    expect(makeRig({ rows: 2, cols: 3, placementErrors: { seed: 5 } }).cameras[1].error).not.toEqual(rig.cameras[1].error);
  });

  it('maps the floor below a camera to its image centre, world +x to image right and world +y to image up', () => {
    const rig = makeRig({ rows: 1, cols: 2, placementErrors: false });
    const c = rig.cameras[1];
    expect(worldToCamera(c, [c.positionM[0], c.positionM[1], 0])).toEqual([0, 0, 1.5]);
    const right = worldToCamera(c, [c.positionM[0] + 0.1, c.positionM[1], 0]);
    const up = worldToCamera(c, [c.positionM[0], c.positionM[1] + 0.1, 0]);
    expect(right[0]).toBeCloseTo(0.1, 12);
    expect(up[1]).toBeCloseTo(-0.1, 12);
  });

  it('puts the truth in the hub frame: the origin camera’s floor frame at its nominal slot', () => {
    const rig = makeRig({ rows: 1, cols: 2, placementErrors: { seed: 9 } });
    const o = rig.cameras[0];
    // the point under the origin camera is the hub origin, whatever its placement error
    const p = toOriginFrame(rig, [o.positionM[0], o.positionM[1]]);
    expect(Math.hypot(p[0], p[1])).toBeLessThan(1e-12);
    const pose = trueFloorPoseInOriginFrame(rig, 'r0c1');
    expect(pose.theta).toBeCloseTo(rig.cameras[1].yawRad - o.yawRad, 12);
    expect(Math.hypot(pose.tx - rig.spacingM[0], pose.ty)).toBeLessThan(0.045); // 1° of origin yaw over 1.3 m + 2 × 1 cm
  });

  it('rejects bad options with the option’s name and range', () => {
    expect(() => makeRig({ rows: 0, cols: 2 })).toThrow(/rows must be an integer in \[1, 16\]/);
    expect(() => makeRig({ rows: 1, cols: 2, heightM: -1 })).toThrow(/heightM/);
    expect(() => makeRig({ rows: 1, cols: 2, placementErrors: { maxYawDeg: 30 } })).toThrow(/maxYawDeg must be in \[0, 10\]/);
    expect(() => lineScene({ cameras: 1 })).toThrow(/cameras must be an integer in \[2, 8\]/);
    expect(() => lineScene({ fps: 0 })).toThrow(/fps must be in \[1, 60\]/);
    expect(() => new Trajectory({ start: [0, 0], legs: [{ to: [1, 0], speedMps: -1 }] })).toThrow(/legs\[0\]\.speedMps/);
  });
});

describe('trajectory', () => {
  it('drives like a robot: turns in place, accelerates, cruises, brakes to a stop at each waypoint', () => {
    const t = new Trajectory({ start: [0, 0], legs: [{ to: [1, 0], holdS: 1 }, { to: [1, 1] }], speedMps: 0.2, accelMps2: 0.5 });
    // leg 1: 1 m at 0.2 m/s with 0.4 s ramps → 5.4 s; hold 1 s; turn 90° at 90°/s → 1 s; leg 2 5.4 s
    expect(t.durationS).toBeCloseTo(5.4 + 1 + 1 + 5.4, 9);
    expect(t.at(0)).toMatchObject({ x: 0, y: 0, speedMps: 0 });
    expect(t.at(2.7).x).toBeCloseTo(0.5, 9);
    expect(t.at(2.7).speedMps).toBeCloseTo(0.2, 9);
    expect(t.at(5.9)).toMatchObject({ x: 1, y: 0, speedMps: 0 });
    expect(t.at(6.9).headingRad).toBeCloseTo(Math.PI / 4, 9); // half way through the turn
    expect(t.at(100)).toMatchObject({ x: 1, y: 1 });
    // speed never exceeds the cruise speed and positions are continuous
    let last = t.at(0);
    for (let s = 0.01; s < t.durationS; s += 0.01) {
      const p = t.at(s);
      expect(p.speedMps).toBeLessThanOrEqual(0.2 + 1e-9);
      expect(Math.hypot(p.x - last.x, p.y - last.y)).toBeLessThanOrEqual(0.2 * 0.01 + 1e-9);
      last = p;
    }
  });
});

describe('scenes', () => {
  const seesWhole = (scene: MultiCamScene, f: number) =>
    scene.rig.cameras.map((c) =>
      cameraTruth(scene, c, sceneTruth(scene, f))
        .filter((t) => t.inFrame)
        .map((t) => t.target),
    );

  it('line of three: the wand holds still in both overlaps, the crossing visits every camera out and back', () => {
    const scene = lineScene({ cameras: 3, seed: 3 });
    const [w0, w1] = phaseFrames(scene, 'wand');
    const [c0, c1] = phaseFrames(scene, 'crossing');
    expect(w0).toBe(0);
    expect(c0).toBe(w1);
    // still frames seen whole by both cameras of each overlap during the wand
    for (const pair of [
      [0, 1],
      [1, 2],
    ]) {
      let still = 0;
      for (let f = w0; f < w1; f++) {
        const seen = seesWhole(scene, f);
        if (pair.every((k) => seen[k].includes(0)) && sceneTruth(scene, f)[0].speedMps === 0) still++;
      }
      expect(still / scene.fps, `overlap ${pair}`).toBeGreaterThan(8);
    }
    // the crossing: from the far end back to the first camera and forward again, the target always seen whole by someone
    const visits: number[] = [];
    for (let f = c0; f < c1; f++) {
      const seen = seesWhole(scene, f);
      expect(
        seen.some((s) => s.length > 0),
        `frame ${f} seen`,
      ).toBe(true);
      const only = seen.flatMap((s, k) => (s.length ? [k] : []));
      if (only.length === 1 && visits.at(-1) !== only[0]) visits.push(only[0]);
    }
    expect(visits).toEqual([2, 1, 0, 1]);
    expect(scene.frames / scene.fps).toBeLessThan(90);
  });

  it('2 × 2: two targets on opposite sides of the square never come near each other and both cross every overlap', () => {
    const scene = gridScene({ seed: 5 });
    const [c0, c1] = phaseFrames(scene, 'crossing');
    let minGap = Infinity;
    const cams: Set<number>[] = [new Set(), new Set()];
    for (let f = c0; f < c1; f++) {
      const m = sceneTruth(scene, f);
      expect(m.length).toBe(2);
      minGap = Math.min(minGap, Math.hypot(m[0].world[0] - m[1].world[0], m[0].world[1] - m[1].world[1]));
      seesWhole(scene, f).forEach((s, k) => s.forEach((t) => cams[t].add(k)));
    }
    expect(minGap).toBeGreaterThan(0.7); // far beyond the hub's 0.15 m association radius
    expect([...cams[0]].sort()).toEqual([0, 1, 2, 3]);
    expect([...cams[1]].sort()).toEqual([0, 1, 2, 3]);
    // only one marker during the wand (registration pairs cannot be confused)
    expect(sceneTruth(scene, phaseFrames(scene, 'wand')[1] - 1).length).toBe(1);
  });
});

describe('frame stamp', () => {
  it('round-trips every index through the chroma plane and rejects a plane without one', () => {
    const cw = 320,
      u = new Uint8Array(cw * 240).fill(128);
    expect(readFrameStamp(u, cw)).toBe(-1);
    for (const i of [0, 1, 2, 255, 256, 1234, 65535]) {
      writeFrameStamp(u, cw, i);
      expect(readFrameStamp(u, cw)).toBe(i);
    }
    expect(() => writeFrameStamp(u, cw, 70000)).toThrow(/index must be an integer in \[0, 65535\]/);
  });
});

describe('renderMultiCamScene', () => {
  const rig = makeRig({ rows: 1, cols: 2, width: 320, height: 240, placementErrors: { seed: 2 } });
  const tr = new Trajectory({ start: [-0.3, 0], legs: [{ to: [rig.spacingM[0] + 0.3, 0] }], speedMps: 0.6, accelMps2: 2 });
  const scene = customScene('unit', rig, [{ trajectory: tr }], [{ name: 'run', fromS: 0, toS: tr.durationS }], { fps: 10 });

  it('writes one .y4m per camera with the marker where the truth says and the frame index in the chroma plane, then reuses it', () => {
    const t0 = Date.now();
    const r = renderMultiCamScene(scene, dir);
    const ms = Date.now() - t0;
    expect(r.cached).toBe(false);
    const W = 320,
      H = 240,
      frameBytes = 6 + W * H * 1.5,
      header = y4mHeader(W, H, 10).length;
    for (const cam of rig.cameras) {
      const buf = readFileSync(r.videos[cam.slot].y4m);
      expect(buf.subarray(0, header).toString()).toBe(y4mHeader(W, H, 10));
      expect(statSync(r.videos[cam.slot].y4m).size).toBe(header + scene.frames * frameBytes);
      const meta = JSON.parse(readFileSync(r.videos[cam.slot].truth, 'utf8'));
      expect(meta.yawRad).toBe(cam.yawRad);
      for (let f = 0; f < scene.frames; f++) {
        const off = header + f * frameBytes + 6;
        expect(readFrameStamp(buf.subarray(off + W * H), W / 2)).toBe(f);
        const seen = meta.perFrame[f].markers.find((m: { inFrame: boolean }) => m.inFrame);
        if (!seen) continue;
        // the ring is dark at its radius, the disc bright at the centre
        const [u, v] = seen.centrePx as [number, number];
        const rPx = (0.043 * cam.model.fx) / 1.5;
        expect(buf[off + Math.round(v) * W + Math.round(u)], `frame ${f} centre`).toBeGreaterThan(180);
        expect(buf[off + Math.round(v) * W + Math.round(u + rPx)], `frame ${f} ring`).toBeLessThan(80);
      }
    }
    expect(r.truth.length).toBe(scene.frames);
    console.log(`multicam: ${rig.cameras.length} × ${scene.frames} frames at 320×240 in ${ms} ms (${r.framesRendered} ray-cast)`);
    expect(renderMultiCamScene(scene, dir).cached).toBe(true);
  });
});
