import { describe, expect, it } from 'vitest';
import { mkdtempSync, readFileSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { PNG } from 'pngjs';
import { decodeJPEG, encodeJPEG, encodePNG, writePNG, writeTruthJSON, writeY4M, y4mFileSize, y4mHeader, Y4MWriter } from './io.ts';
import { renderScene } from './render.ts';
import { makeCamera } from './camera.ts';

const dir = mkdtempSync(join(tmpdir(), 'roundel-scene-'));
const frame = renderScene({
  camera: makeCamera(320, 240),
  objects: [{ kind: 'roundel', position: [0, 0, 0.6], R: [1, 0, 0, 0, 1, 0, 0, 0, 1] }],
  noiseSigma: 3,
  seed: 2,
});

describe('PNG', () => {
  it('round-trips an 8-bit greyscale image through pngjs', () => {
    const path = join(dir, 'f.png');
    writePNG(path, frame);
    const buf = readFileSync(path);
    expect(buf[25]).toBe(0); // IHDR colour type 0 = greyscale
    expect(buf[24]).toBe(8); // bit depth
    const png = PNG.sync.read(buf);
    expect([png.width, png.height]).toEqual([320, 240]);
    for (let p = 0; p < 320 * 240; p++) if (png.data[p * 4] !== frame.luma[p]) throw new Error(`pixel ${p} differs`);
    expect(encodePNG(frame.luma, 320, 240).equals(buf)).toBe(true);
  });

  it('rejects a buffer of the wrong size', () => {
    expect(() => encodePNG(new Uint8Array(10), 320, 240)).toThrow(/luma/);
  });
});

describe('JPEG', () => {
  it('degrades the image but keeps its size', () => {
    const jpg = encodeJPEG(frame.luma, 320, 240, 30);
    expect(jpg[0]).toBe(0xff);
    expect(jpg[1]).toBe(0xd8);
    const back = decodeJPEG(jpg);
    expect([back.width, back.height, back.luma.length]).toEqual([320, 240, 320 * 240]);
    let diff = 0;
    for (let p = 0; p < back.luma.length; p++) diff += Math.abs(back.luma[p] - frame.luma[p]);
    const mad = diff / back.luma.length;
    expect(mad).toBeGreaterThan(0.5);
    expect(mad).toBeLessThan(8);
    const q95 = decodeJPEG(encodeJPEG(frame.luma, 320, 240, 95)).luma;
    let d95 = 0;
    for (let p = 0; p < q95.length; p++) d95 += Math.abs(q95[p] - frame.luma[p]);
    expect(d95 / q95.length).toBeLessThan(mad);
  });

  it('rejects a quality outside 1..100', () => {
    expect(() => encodeJPEG(frame.luma, 320, 240, 101)).toThrow(/quality/);
  });
});

describe('Y4M', () => {
  it('writes the Chromium fake-camera header', () => {
    expect(y4mHeader(640, 480, 30)).toBe('YUV4MPEG2 W640 H480 F30:1 Ip A1:1 C420jpeg\n');
    expect(() => y4mHeader(641, 480, 30)).toThrow(/even/);
  });

  it('file size = header + frames x (FRAME\\n + 1.5 w h), from an iterable', async () => {
    const path = join(dir, 'a.y4m');
    const frames = [frame.luma, frame.luma.map((v) => 255 - v), frame.luma];
    const res = await writeY4M(path, frames, 320, 240, 30);
    const header = 'YUV4MPEG2 W320 H240 F30:1 Ip A1:1 C420jpeg\n';
    expect(statSync(path).size).toBe(header.length + 3 * (6 + 320 * 240 * 1.5));
    expect(res).toEqual({ frames: 3, bytes: y4mFileSize(320, 240, 30, 3) });
    const buf = readFileSync(path);
    expect(buf.subarray(0, header.length).toString()).toBe(header);
    const f1 = header.length + (6 + 320 * 240 * 1.5);
    expect(buf.subarray(f1, f1 + 6).toString()).toBe('FRAME\n');
    expect(buf[f1 + 6]).toBe(255 - frame.luma[0]);
    expect(buf[f1 + 6 + 320 * 240]).toBe(128); // U plane
    expect(buf[f1 + 6 + 320 * 240 * 1.5 - 1]).toBe(128); // last V byte
  });

  it('streams frames from an async generator with a reused buffer', async () => {
    const path = join(dir, 'b.y4m');
    const buf = new Uint8Array(320 * 240);
    async function* gen(): AsyncGenerator<Uint8Array> {
      for (let k = 0; k < 40; k++) {
        buf.fill(k);
        yield buf;
      }
    }
    await writeY4M(path, gen(), 320, 240, 15);
    const data = readFileSync(path);
    const h = y4mHeader(320, 240, 15).length;
    expect(data.length).toBe(y4mFileSize(320, 240, 15, 40));
    expect(data[h + 6 + 7 * (6 + 320 * 240 * 1.5)]).toBe(7);
  });

  it('limitedRange maps grey 0..255 to Y 16..235', async () => {
    const path = join(dir, 'd.y4m');
    const f = new Uint8Array(320 * 240);
    f[0] = 0;
    f[1] = 255;
    f[2] = 128;
    await writeY4M(path, [f], 320, 240, 30, { limitedRange: true });
    const data = readFileSync(path),
      o = y4mHeader(320, 240, 30).length + 6;
    expect([data[o], data[o + 1], data[o + 2]]).toEqual([16, 235, 126]);
  });

  it('Y4MWriter rejects a frame of the wrong size', async () => {
    const w = new Y4MWriter(join(dir, 'c.y4m'), 320, 240, 30);
    await expect(w.write(new Uint8Array(5))).rejects.toThrow(/76800 bytes/);
    await w.close();
  });
});

describe('truth JSON', () => {
  it('writes parseable ground truth', () => {
    const path = join(dir, 't.json');
    writeTruthJSON(path, { truth: frame.truth });
    const back = JSON.parse(readFileSync(path, 'utf8'));
    expect(back.truth[0].centrePx).toEqual(frame.truth[0].centrePx);
  });
});
