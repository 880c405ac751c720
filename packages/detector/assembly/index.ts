// Roundel detector core (AssemblyScript, compiled to build/detector.wasm): queue flood fill with on-demand
// thresholding, ring candidate tests and sub-pixel ellipse refinement. This file holds only the module's exported
// entry points; each stage is a file of its own (README: the map). The TS wrapper (src/) owns every offset: this
// module never allocates. The record layouts are src/layout.ts, exported here as wasm globals of the same names
// so that the wrapper can check, at load, that this module was built from the layout it reads with.

import { setRegions } from './memory';
import { forgetRays } from './rays';

export * from '../src/layout';

/** Sets the frame geometry and the regions the wrapper reserved; clears the label buffer. */
export function setLayout(w: i32, h: i32, luma: usize, label: usize, queue: usize, blk: usize, res: usize, rescap: i32,
  blob: usize, blobcap: i32, params: usize, scratch: usize): void {
  setRegions(w, h, luma, label, queue, blk, res, rescap, blob, blobcap, params, scratch);
  forgetRays();
}

// memory layout, frames and counters
export {
  beginFrame, blobResultCount, blockBytes, blockGridHeight, blockGridWidth, heapBase, invertLuma, labelEpoch,
  lumaFromRGBA, newLabelEpoch, resultCount, scratchBytes, statsPtr,
} from './memory';
// the local threshold map
export { blockStats } from './threshold';
// the full scan
export { scanFull } from './scan';
// tracked targets
export { labelFound, searchRegion, searchTrack, trackFast, trackRecentre } from './track';
// calibration dots
export { scanBlobs } from './blobs';
// explain()
export { setProbes } from './probes';
