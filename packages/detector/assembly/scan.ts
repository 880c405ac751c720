// The full scan: seeds on every SEED_ROWS-th row of the blocks that hold structure, blocks in seed order
// (darkest threshold first, then the flat blocks lightest first; a counting sort), 16 pixels per v128 compare;
// 1-pixel specks rejected without a fill.

import { ST_FILLED, ST_SEEDS, ST_VISITED } from '../src/layout';
import { BN, BW, H, S_HIST, W, bp, lab, labelBase, labelP, lumaP, pix, resCap, resCount, scrP, seedListP, setLab, stAdd, takeLabel } from './memory';
import { structureContrast } from './threshold';
import { classifyByMap, fillUseMap, qual } from './fill';
import { setTrackMode } from './refine';
import { confX0, confX1, confY0, confY1, confine, reject, tryRing } from './candidate';
import { beginMergedHoles } from './discs';
import { tryMergedHoles } from './holes';

/** Row step of the full scan's seed rows (at most 4: see scanFull). */
const SEED_ROWS: i32 = 4;

/** Full-frame ring scan with the local threshold map (blockStats must have run). Returns records added. */
export function scanFull(): i32 {
  const start = resCount;
  classifyByMap(true);
  setTrackMode(false);
  confine(0, 0, W - 1, H - 1);
  beginMergedHoles();
  const minC = structureContrast;
  const fullBW = W >> 4;
  // Seeds on every SEED_ROWS-th row only: a ring spans at least 5 rows (tryRing's box test), so one of them
  // is a seed row, and whichever of its pixels seeds the fill, the segment is the same set (each pixel is
  // classified by its own block). Segments shorter than that (most texture specks) are then seeded
  // only when they touch a seed row. Seeds start only in blocks with structure (not noise), block by block, the
  // darkest threshold first (a counting sort): a ring printed on a grey sheet held against a white wall is filled at
  // the ring's own threshold before a fill from the sheet's edge, whose threshold takes the sheet for ink, can swallow
  // it. The blocks that take their seed's threshold ("flat": a weaker contrast beside a stronger one) come last, at
  // their own midpoint, and only where the block's own pixels hold an edge of structure contrast (one whose pixels
  // span less holds only the noise beside the stronger edge, not a ring's edge), the lightest first: the darkest-first
  // fills have already cut ink and rings out at their own thresholds, and a flat region taken whole at its lightest
  // midpoint is one fill of long runs where each lower threshold first would leave the next seed a perforated rest
  // (about a third of a textured frame's runs, the cost of the full scan). The order is the same in every orientation
  // of the frame but for ties.
  const n = sortSeedBlocks(minC);
  const list = seedListP;
  for (let k = 0; k < n; k++) {
    const b = <i32>load<u32>(list + (<usize>k << 2));
    const te = <i32>load<u8>(bp(2, b));
    const t = te != 0 ? te : <i32>load<u8>(bp(4, b));
    const by = b / BW, bx = b - by * BW;
    const x0 = bx << 4;
    const y1 = min(H, (by << 4) + 16);
    for (let y = by << 4; y < y1; y += SEED_ROWS) {
      const row = y * W;
      let m: i32;
      if (bx < fullBW) {
        m = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + x0)), i8x16.splat(<i8>t)));
        if (m != 0) m &= ~i8x16.bitmask(i8x16.ge_u(v128.load(labelP + <usize>(row + x0)), i8x16.splat(<i8>labelBase)));
      } else {
        m = 0;
        for (let x = x0; x < W; x++) if (pix(row + x) < t) m |= 1 << (x - x0);
      }
      if (!trySeeds(m, x0, y, t)) return resCount - start;
    }
  }
  tryMergedHoles();
  return resCount - start;
}

/**
 * Lists (u32 at seedListP) the seed blocks (seedBlock), ordered by their seed threshold: blocks with their own threshold
 * first, darkest first, then those that take their seed's, by their own midpoint, lightest first; ties in block order.
 * Returns how many.
 */
function sortSeedBlocks(minC: i32): i32 {
  const hist = scrP + S_HIST;
  memory.fill(hist, 0, 513 * 4);
  for (let b = 0; b < BN; b++) {
    if (!seedBlock(b, minC)) continue;
    const key = seedKey(b);
    store<i32>(hist + (<usize>(key + 1) << 2), load<i32>(hist + (<usize>(key + 1) << 2)) + 1);
  }
  for (let k = 1; k <= 512; k++) store<i32>(hist + (<usize>k << 2), load<i32>(hist + (<usize>k << 2)) + load<i32>(hist + (<usize>(k - 1) << 2)));
  const n = load<i32>(hist + (512 << 2));
  for (let b = 0; b < BN; b++) {
    if (!seedBlock(b, minC)) continue;
    const key = seedKey(b);
    const at = load<i32>(hist + (<usize>key << 2));
    store<u32>(seedListP + (<usize>at << 2), <u32>b);
    store<i32>(hist + (<usize>key << 2), at + 1);
  }
  return n;
}

/** Whether block b starts seeds: its contrast reaches minC and it keeps its own threshold or its own pixels' max - min reaches minC. */
@inline function seedBlock(b: i32, minC: i32): bool {
  return <i32>load<u8>(bp(5, b)) >= minC && (load<u8>(bp(2, b)) != 0 || <i32>load<u8>(bp(6, b)) >= minC);
}

/** Seed order key 0..511: the own threshold (1..255), or 256 + (255 - midpoint) for a flat block. */
@inline function seedKey(b: i32): i32 {
  const te = <i32>load<u8>(bp(2, b));
  return te != 0 ? te : 511 - <i32>load<u8>(bp(4, b));
}

/** Whether the dark seed (x, y) is a 1-pixel segment (no 4-neighbour qualifies as fill() would judge it): the common noise speck. */
@inline function isolatedSpeck(x: i32, y: i32, t: i32): bool {
  const useMap = fillUseMap;
  const row = y * W;
  if (x > confX0 && qual(x - 1, y, row + x - 1, t, true, useMap)) return false;
  if (x < confX1 && qual(x + 1, y, row + x + 1, t, true, useMap)) return false;
  if (y > confY0 && qual(x, y - 1, row - W + x, t, true, useMap)) return false;
  if (y < confY1 && qual(x, y + 1, row + W + x, t, true, useMap)) return false;
  return true;
}

/** Tries each unlabelled pixel of the seed mask m (bit i = column x0 + i of row y) as a ring at threshold t; false once the results are full. */
@inline export function trySeeds(m: i32, x0: i32, y: i32, t: i32): bool {
  const row = y * W;
  while (m != 0) {
    const i = ctz(m);
    m &= m - 1;
    const x = x0 + i;
    if (lab(row + x) >= labelBase) continue;
    if (isolatedSpeck(x, y, t)) {
      // what tryRing would do (fill one pixel, reject as too small), without the fill
      setLab(row + x, 0);
      takeLabel();
      stAdd(ST_SEEDS, 1);
      stAdd(ST_FILLED, 1);
      stAdd(ST_VISITED, 3 + (y > confY0 ? 1 : 0) + (y < confY1 ? 1 : 0));
      reject(0);
      continue;
    }
    tryRing(x, y, t);
    if (resCount >= resCap) return false;
  }
  return true;
}
