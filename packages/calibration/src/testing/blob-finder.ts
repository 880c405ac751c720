import { readFileSync } from 'node:fs';
import { createDetector, detectorWasmUrl } from '@roundel/detector';
import type { BlobFinder } from '../types.ts';
import { jsBlobFinder } from './js-blobs.ts';

/** The detector's wasm blob finder (the shipped path); falls back to the JS labeller only when the wasm is missing. */
export async function loadBlobFinder(): Promise<{ finder: BlobFinder; kind: 'wasm' | 'js' }> {
  try {
    const det = await createDetector(readFileSync(detectorWasmUrl));
    return { finder: det, kind: 'wasm' };
  } catch (e) {
    process.stderr.write(`calibration tests: detector wasm unavailable (${(e as Error).message}); using the JS blob labeller\n`);
    return { finder: jsBlobFinder, kind: 'js' };
  }
}
