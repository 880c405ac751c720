// The detect CLI as a user runs it: real files on disk, a real child process, JSON Lines on stdout, reasons on stderr.
import { spawnSync } from 'node:child_process';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { beforeAll, describe, expect, test } from 'vitest';
import { codeOfId, makeIdSet } from '@roundel/detector';
import {
  facingCamera,
  makeCamera,
  renderScene,
  writeJPEG,
  writePNG,
  type RenderedFrame,
  type ScenePlanar,
  type Vec3,
} from '@roundel/scene';

const root = fileURLToPath(new URL('../..', import.meta.url));
const tsx = join(root, 'node_modules', '.bin', 'tsx');
const cli = join(root, 'tools', 'src', 'detect.ts');

const cam = makeCamera(640, 480, { fx: 560, fy: 560, cx: 321.4, cy: 238.9, k1: -0.08, k2: 0.03, p1: 0.0003, p2: -0.0002, k3: 0 });
const at = (u: number, v: number, z: number): Vec3 => [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];

function run(args: string[]) {
  const r = spawnSync(tsx, [cli, ...args], { cwd: root, encoding: 'utf8', timeout: 60_000 });
  const lines = r.stdout.split('\n').filter((l) => l.trim() !== '');
  return { code: r.status, stderr: r.stderr, lines: lines.map((l) => JSON.parse(l)) };
}

let dir: string;
const frames: Record<string, RenderedFrame> = {};

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'roundel-detect-'));
  const scenes: Record<string, ScenePlanar[]> = {
    'b-two.png': [at(200, 200, 1.2), at(450, 300, 1.6)].map((p) => ({ kind: 'roundel', position: p, R: facingCamera(p, 0.5, 0.4, 0) })),
    'a-one.png': [at(330, 250, 0.9)].map((p) => ({ kind: 'roundel', position: p, R: facingCamera(p, 0.2, 1.0, 0) })),
    'c-jpeg.jpg': [at(300, 220, 1.4)].map((p) => ({ kind: 'roundel', position: p, R: facingCamera(p, 0.3, 2.0, 0) })),
  };
  for (const [name, objects] of Object.entries(scenes)) {
    const f = renderScene({ camera: cam, objects, noiseSigma: 1, seed: name.length });
    frames[name] = f;
    if (name.endsWith('.png')) writePNG(join(dir, name), f);
    else writeJPEG(join(dir, name), f, 92);
  }
  writeFileSync(join(dir, 'd-corrupt.png'), Buffer.from([0x89, 0x50, 0x4e, 0x47, 1, 2, 3, 4, 5]));
  writeFileSync(join(dir, 'calib.json'), JSON.stringify(cam));
  writeFileSync(join(dir, 'calib-other.json'), JSON.stringify([{ ...cam, width: 1280, height: 720 }]));
});

describe('npm run detect', () => {
  test('one line per image, directory sorted by name, true centres and 3D positions', () => {
    const r = run(['--calib', join(dir, 'calib.json'), dir]);
    expect(r.lines.map((l) => l.image)).toEqual(['a-one.png', 'b-two.png', 'c-jpeg.jpg', 'd-corrupt.png']);
    for (const line of r.lines.slice(0, 3)) {
      const truth = frames[line.image].truth;
      expect(line.detections).toHaveLength(truth.length);
      expect(typeof line.ms).toBe('number');
      for (const t of truth) {
        const d = line.detections.find((x: { u: number; v: number }) => Math.hypot(x.u - t.centrePx[0], x.v - t.centrePx[1]) < 1);
        expect(d, `${line.image}: marker at ${t.centrePx}`).toBeDefined();
        expect(Math.hypot(d.u - t.centrePx[0], d.v - t.centrePx[1])).toBeLessThan(line.image.endsWith('.jpg') ? 0.3 : 0.15);
        const err = Math.hypot(d.x - t.position[0], d.y - t.position[1], d.z - t.position[2]);
        expect(err / t.distanceM).toBeLessThan(0.006);
      }
    }
    // The corrupt file is named on stderr with its reason, the others still processed, exit code non-zero.
    expect(r.lines[3].detections).toEqual([]);
    expect(r.stderr).toMatch(/d-corrupt\.png: corrupt PNG/);
    expect(r.code).toBe(1);
  });

  test('files are processed in the order given; a clean run exits 0', () => {
    const r = run(['--calib', join(dir, 'calib.json'), join(dir, 'c-jpeg.jpg'), join(dir, 'a-one.png')]);
    expect(r.lines.map((l) => l.image)).toEqual(['c-jpeg.jpg', 'a-one.png']);
    expect(r.code).toBe(0);
  });

  test('a calibration that matches no image size is an error naming the file and both sizes', () => {
    const r = run(['--calib', join(dir, 'calib-other.json'), join(dir, 'a-one.png')]);
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/a-one\.png: no calibration matches the image size 640x480 \(calibrations: 1280x720\)/);
  });

  test('--track over consecutive frames gives the same markers (the tracked refinement, with fewer rays, within 0.05 px)', () => {
    const r = run(['--track', '--calib', join(dir, 'calib.json'), join(dir, 'a-one.png'), join(dir, 'a-one.png')]);
    expect(r.lines[1].detections).toHaveLength(r.lines[0].detections.length);
    r.lines[0].detections.forEach((d: Record<string, number>, i: number) => {
      const e = r.lines[1].detections[i];
      expect(Math.hypot(d.u - e.u, d.v - e.v)).toBeLessThan(0.05);
    });
  });

  test('--plane needs four markers and says so', () => {
    const r = run(['--plane', '1.2x0.8', '--calib', join(dir, 'calib.json'), join(dir, 'a-one.png')]);
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/a-one\.png: --plane needs at least 4 markers/);
  });

  test('bad options fail with a sentence naming the option', () => {
    expect(run(['--outer', 'abc', dir]).stderr).toMatch(/--outer must be a number/);
    expect(run(['--plane', '12', dir]).stderr).toMatch(/--plane must be WxH/);
    expect(run(['--bogus', dir]).stderr).toMatch(/unknown option --bogus/);
    expect(run(['--calib', join(dir, 'nope.json'), dir]).stderr).toMatch(/nope\.json: cannot read calibration/);
    const r = run([]);
    expect(r.code).toBe(2);
    expect(r.stderr).toMatch(/no image files/);
  });

  test('a missing path is reported and the rest processed', () => {
    const r = run(['--calib', join(dir, 'calib.json'), join(dir, 'missing.png'), join(dir, 'a-one.png')]);
    expect(r.stderr).toMatch(/missing\.png: no such file/);
    expect(r.lines.map((l) => l.image)).toEqual(['a-one.png']);
    expect(r.code).toBe(1);
  });
});

describe('npm run detect on coded markers', () => {
  test('each coded marker gets its id, the read confidence and a yaw; plain markers none', () => {
    const set = makeIdSet(8, 1);
    const d = mkdtempSync(join(tmpdir(), 'roundel-detect-ids-'));
    const objects: ScenePlanar[] = [
      [170, 240, 3],
      [470, 240, 17],
    ].map(([u, v, id]) => {
      const p = at(u, v, 0.6);
      return { kind: 'roundel', position: p, R: facingCamera(p, 0.3, id, 0), code: { bits: 8, value: codeOfId(set, id), id } };
    });
    const plain = at(320, 400, 1.2);
    objects.push({ kind: 'roundel', position: plain, R: facingCamera(plain, 0.2, 0, 0) });
    writePNG(join(d, 'coded.png'), renderScene({ camera: cam, objects, noiseSigma: 1, seed: 5 }));
    writeFileSync(join(d, 'calib.json'), JSON.stringify(cam));
    const r = run(['--calib', join(d, 'calib.json'), join(d, 'coded.png')]);
    expect(r.code).toBe(0);
    const dets = r.lines[0].detections as { u: number; id?: number; idConfidence?: number; yaw?: number }[];
    expect(dets).toHaveLength(3);
    const byU = [...dets].sort((a, b) => a.u - b.u);
    expect(byU.map((x) => x.id)).toEqual([3, undefined, 17]);
    for (const x of [byU[0], byU[2]]) {
      expect(x.idConfidence).toBeGreaterThan(0.5);
      expect(Number.isFinite(x.yaw)).toBe(true);
    }
  });
});
