import { createWriteStream, writeFileSync, type WriteStream } from 'node:fs';
import { PNG } from 'pngjs';
import jpeg from 'jpeg-js';
import type { RenderedFrame } from './types.ts';

function checkImage(fn: string, luma: Uint8Array, w: number, h: number): void {
  if (!Number.isInteger(w) || !Number.isInteger(h) || w < 1 || h < 1)
    throw new Error(`${fn}: width/height must be positive integers, got ${w}x${h}`);
  if (!(luma instanceof Uint8Array) || luma.length < w * h)
    throw new Error(`${fn}: luma must be a Uint8Array of at least width*height = ${w * h} bytes, got ${luma?.length}`);
}

/** 8-bit greyscale PNG (colour type 0). */
export function encodePNG(luma: Uint8Array, w: number, h: number): Buffer {
  checkImage('encodePNG', luma, w, h);
  const png = new PNG({ width: w, height: h, colorType: 0, inputColorType: 0, inputHasAlpha: false });
  png.data = Buffer.from(luma.buffer, luma.byteOffset, w * h);
  return PNG.sync.write(png, { colorType: 0, inputColorType: 0, inputHasAlpha: false });
}

/** Decodes any PNG to grey (the red channel of pngjs's RGBA output, which for a grey PNG equals the grey value). */
export function decodePNG(buf: Buffer): { width: number; height: number; luma: Uint8Array } {
  const png = PNG.sync.read(buf);
  const luma = new Uint8Array(png.width * png.height);
  for (let p = 0; p < luma.length; p++) luma[p] = png.data[p * 4];
  return { width: png.width, height: png.height, luma };
}

export function writePNG(path: string, frame: Pick<RenderedFrame, 'luma' | 'width' | 'height'>): void {
  writeFileSync(path, encodePNG(frame.luma, frame.width, frame.height));
}

/** Baseline JPEG of the grey image via jpeg-js (R = G = B, so chroma is flat); quality 1..100. */
export function encodeJPEG(luma: Uint8Array, w: number, h: number, quality = 85): Buffer {
  checkImage('encodeJPEG', luma, w, h);
  if (!(quality >= 1 && quality <= 100)) throw new Error(`encodeJPEG: quality must be in 1..100, got ${quality}`);
  const rgba = Buffer.alloc(w * h * 4);
  for (let p = 0; p < w * h; p++) {
    const v = luma[p];
    rgba[p * 4] = v;
    rgba[p * 4 + 1] = v;
    rgba[p * 4 + 2] = v;
    rgba[p * 4 + 3] = 255;
  }
  return jpeg.encode({ data: rgba, width: w, height: h }, quality).data;
}

/** Decodes a JPEG to grey (BT.601 luma of the decoded RGB). */
export function decodeJPEG(buf: Uint8Array): { width: number; height: number; luma: Uint8Array } {
  const img = jpeg.decode(buf, { useTArray: true, formatAsRGBA: true });
  const luma = new Uint8Array(img.width * img.height);
  for (let p = 0; p < luma.length; p++) {
    const r = img.data[p * 4],
      g = img.data[p * 4 + 1],
      b = img.data[p * 4 + 2];
    luma[p] = Math.round(0.299 * r + 0.587 * g + 0.114 * b);
  }
  return { width: img.width, height: img.height, luma };
}

/** Encode + decode at `quality`: the grey image a JPEG-compressing camera would deliver. */
export function jpegRoundTrip(luma: Uint8Array, w: number, h: number, quality: number): Uint8Array {
  return decodeJPEG(encodeJPEG(luma, w, h, quality)).luma;
}

export function writeJPEG(path: string, frame: Pick<RenderedFrame, 'luma' | 'width' | 'height'>, quality = 85): void {
  writeFileSync(path, encodeJPEG(frame.luma, frame.width, frame.height, quality));
}

function fpsRatio(fps: number): string {
  if (!(fps > 0 && fps <= 1000)) throw new Error(`y4m: fps must be in (0, 1000], got ${fps}`);
  if (Number.isInteger(fps)) return `${fps}:1`;
  return `${Math.round(fps * 1000)}:1000`;
}

/** YUV4MPEG2 stream header, e.g. "YUV4MPEG2 W640 H480 F30:1 Ip A1:1 C420jpeg\n". */
export function y4mHeader(w: number, h: number, fps = 30): string {
  if (!Number.isInteger(w) || !Number.isInteger(h) || w < 2 || h < 2 || w % 2 || h % 2)
    throw new Error(`y4m: width and height must be even integers >= 2, got ${w}x${h}`);
  return `YUV4MPEG2 W${w} H${h} F${fpsRatio(fps)} Ip A1:1 C420jpeg\n`;
}

/** Bytes of a .y4m file with `frames` frames: header + frames × ("FRAME\n" + 1.5·w·h). */
export function y4mFileSize(w: number, h: number, fps: number, frames: number): number {
  return Buffer.byteLength(y4mHeader(w, h, fps)) + frames * (6 + (w * h * 3) / 2);
}

export interface Y4MOptions {
  /** Store Y as 16 + 219·grey/255 (default false: Y = grey, pixel-exact in the Y plane a worker reads from a VideoFrame). */
  limitedRange?: boolean;
}

/** Streams grey frames to a .y4m file (chroma planes 128) without holding the video in memory. */
export class Y4MWriter {
  readonly width: number;
  readonly height: number;
  frames = 0;
  private readonly stream: WriteStream;
  private readonly chroma: Buffer;
  private error: Error | null = null;

  private readonly limitedRange: boolean;
  private readonly lut = new Uint8Array(256);

  /** `limitedRange` maps grey 0..255 to Y 16..235 so a page that sees Chromium's BT.601 limited-range RGB gets the original grey values back. */
  constructor(
    readonly path: string,
    width: number,
    height: number,
    fps = 30,
    opts: Y4MOptions = {},
  ) {
    const header = y4mHeader(width, height, fps);
    this.width = width;
    this.height = height;
    this.limitedRange = !!opts.limitedRange;
    for (let v = 0; v < 256; v++) this.lut[v] = Math.round(16 + (v * 219) / 255);
    this.chroma = Buffer.alloc((width * height) / 2, 128);
    this.stream = createWriteStream(path);
    this.stream.on('error', (e) => {
      this.error = e;
    });
    this.stream.write(header);
  }

  /** Appends one frame (width·height grey bytes); resolves when the stream can take more. */
  async write(luma: Uint8Array): Promise<void> {
    if (this.error) throw this.error;
    if (!(luma instanceof Uint8Array) || luma.length !== this.width * this.height) {
      throw new Error(`Y4MWriter.write: frame must be a Uint8Array of ${this.width * this.height} bytes, got ${luma?.length}`);
    }
    this.stream.write('FRAME\n');
    const y = Buffer.from(luma); // copy: callers may reuse their buffer
    if (this.limitedRange) for (let p = 0; p < y.length; p++) y[p] = this.lut[y[p]];
    this.stream.write(y);
    const ok = this.stream.write(this.chroma);
    this.frames++;
    if (!ok)
      await new Promise<void>((resolve, reject) => {
        const onErr = (e: Error): void => reject(e);
        this.stream.once('error', onErr);
        this.stream.once('drain', () => {
          this.stream.off('error', onErr);
          resolve();
        });
      });
  }

  async close(): Promise<void> {
    await new Promise<void>((resolve, reject) => {
      if (this.error) {
        reject(this.error);
        return;
      }
      this.stream.once('error', reject);
      this.stream.end(() => resolve());
    });
  }
}

/** Writes all frames (Iterable or AsyncIterable of grey Uint8Arrays) to a .y4m file; returns the frame count and bytes written. */
export async function writeY4M(
  path: string,
  frames: Iterable<Uint8Array> | AsyncIterable<Uint8Array>,
  w: number,
  h: number,
  fps = 30,
  opts: Y4MOptions = {},
): Promise<{ frames: number; bytes: number }> {
  const writer = new Y4MWriter(path, w, h, fps, opts);
  try {
    for await (const f of frames as AsyncIterable<Uint8Array>) await writer.write(f);
  } finally {
    await writer.close();
  }
  return { frames: writer.frames, bytes: y4mFileSize(w, h, fps, writer.frames) };
}

/** Writes ground truth (anything JSON-serializable, typically { camera, truth, grids }) as pretty JSON. */
export function writeTruthJSON(path: string, truth: unknown): void {
  writeFileSync(path, JSON.stringify(truth, null, 2) + '\n');
}
