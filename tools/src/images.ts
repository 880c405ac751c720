// Reads PNG and JPEG files into 8-bit luma planes, and expands command-line paths (files and directories) into image lists.
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { basename, extname, join } from 'node:path';
import jpeg from 'jpeg-js';
import { PNG } from 'pngjs';

export interface LumaImage {
  width: number;
  height: number;
  /** Row-major luma, stride = width. */
  luma: Uint8Array;
}

export const imageExtensions = new Set(['.png', '.jpg', '.jpeg']);

/** One input: its path and the name reported in output (the file name). */
export interface ImageInput {
  path: string;
  name: string;
}

/**
 * Expands files and directories (sorted by name, not recursive) in the order given. Returns the images and the
 * problems found (a path that does not exist, a directory with no images).
 */
export function expandImagePaths(paths: string[]): { inputs: ImageInput[]; problems: string[] } {
  const inputs: ImageInput[] = [];
  const problems: string[] = [];
  for (const p of paths) {
    let st;
    try {
      st = statSync(p);
    } catch {
      problems.push(`${p}: no such file or directory`);
      continue;
    }
    if (st.isDirectory()) {
      const names = readdirSync(p)
        .filter((n) => imageExtensions.has(extname(n).toLowerCase()))
        .sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
      if (names.length === 0) problems.push(`${p}: directory contains no .png, .jpg or .jpeg files`);
      for (const n of names) inputs.push({ path: join(p, n), name: n });
    } else {
      inputs.push({ path: p, name: basename(p) });
    }
  }
  return { inputs, problems };
}

/** RGBA (or grey expanded to RGBA) → luma with BT.601 weights; grey pixels keep their exact value. */
export function rgbaToLuma(rgba: Uint8Array, width: number, height: number): Uint8Array {
  const out = new Uint8Array(width * height);
  for (let i = 0, j = 0; i < out.length; i++, j += 4) {
    const r = rgba[j],
      g = rgba[j + 1],
      b = rgba[j + 2];
    out[i] = r === g && g === b ? r : (77 * r + 150 * g + 29 * b + 128) >> 8;
  }
  return out;
}

/** Decodes a PNG or JPEG file by its content (magic bytes), not its extension; throws an Error with a reason. */
export function readLumaImage(path: string): LumaImage {
  let bytes: Buffer;
  try {
    bytes = readFileSync(path);
  } catch (e) {
    throw new Error(`cannot read file (${(e as NodeJS.ErrnoException).code ?? String(e)})`);
  }
  return decodeLumaImage(bytes);
}

export function decodeLumaImage(bytes: Uint8Array): LumaImage {
  if (bytes.length >= 8 && bytes[0] === 0x89 && bytes[1] === 0x50 && bytes[2] === 0x4e && bytes[3] === 0x47) {
    let png;
    try {
      png = PNG.sync.read(Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength));
    } catch (e) {
      throw new Error(`corrupt PNG (${(e as Error).message})`);
    }
    return { width: png.width, height: png.height, luma: rgbaToLuma(png.data, png.width, png.height) };
  }
  if (bytes.length >= 3 && bytes[0] === 0xff && bytes[1] === 0xd8 && bytes[2] === 0xff) {
    let img;
    try {
      img = jpeg.decode(bytes, { useTArray: true, formatAsRGBA: true, maxMemoryUsageInMB: 1024 });
    } catch (e) {
      throw new Error(`corrupt JPEG (${(e as Error).message})`);
    }
    if (!img.width || !img.height) throw new Error('corrupt JPEG (no image data)');
    return { width: img.width, height: img.height, luma: rgbaToLuma(img.data, img.width, img.height) };
  }
  throw new Error('not a PNG or JPEG file');
}
