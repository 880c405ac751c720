// The holes of the merged segments of a full scan tried as discs (method 4b): when the scan ends, in a frame whose
// refinements measured a directional blur, each hole discs.ts finds in a noted segment is refined as the disc of the
// ring it implies, which must show that blur and pass every refined test of a segment of its own (candidate.ts).

import { P_CIRC_TOL, P_MIN_CONTRAST, P_MIN_ROUND, P_RATIO, ST_CAND, ST_REFINED } from '../src/layout';
import { H, W, par, resCap, resCount, stAdd, takeLabel } from './memory';
import { MERGED, MAX_DISC_CHORD, clearMerged, dcA, dcAng, dcB, dcCx, dcCy, dcDisc, dcN, dcRing, discCandidate, discSeeds, holeDiscSeeds, mergedN } from './discs';
import { mLen } from './motion';
import { frameMotion, refineRing, rO_a, rO_b, setMinMotion } from './refine';
import { acceptRefined, isDuplicate } from './candidate';

/** Shortest directional blur (px) some refinement of the frame must have measured for its merged segments' holes to be tried. */
const MERGED_MOTION: f64 = 3;

/**
 * Ends a full scan: tries the holes of every merged segment noted as discs (tryHoleDiscs) when a refinement of the
 * frame measured a directional blur. A motion blur long enough to merge a ring through its margin shows on the other
 * rings, letters and distractors of the frame refined anyway (a camera's shake blurs them all); a frame whose
 * refinements show none (or that refined nothing) pays nothing for its merged segments. Returns how many targets it added.
 */
export function tryMergedHoles(): i32 {
  const start = resCount;
  if (frameMotion < MERGED_MOTION) {
    clearMerged();
    return 0;
  }
  for (let j = 0; j < mergedN && resCount < resCap; j++) {
    const q = MERGED + <usize>(j * 24);
    tryHoleDiscs(load<i32>(q), load<i32>(q, 4), load<i32>(q, 8), load<i32>(q, 12), load<i32>(q, 16), load<i32>(q, 20));
  }
  clearMerged();
  return resCount - start;
}

/**
 * The white discs enclosed by a merged segment of n pixels in the box [x0, x1] x [y0, y1] seeded at thr, each tried
 * as the disc of a ring (discs.ts: a motion-blurred small ring merged through its greyed margin with the floor around
 * its sheet): refined from the ring its disc implies, then every refined test as for a segment of its own.
 */
function tryHoleDiscs(x0: i32, y0: i32, x1: i32, y1: i32, thr: i32, n: i32): bool {
  const expect = par(P_RATIO);
  // (a disc holds at most expect / (1 - expect) of its ring's ink, twice that with blur's room; chords up to its width)
  const maxPixels = <i32>Math.min(<f64>n, (2 * expect * <f64>n) / (1 - expect)) + 16;
  const maxChord = min(MAX_DISC_CHORD, <i32>(2.5 * Math.sqrt(<f64>maxPixels / Math.PI)) + 2);
  let found = false;
  for (let y = (y0 + 3) & ~3; y <= y1 && resCount < resCap; y += 4) {
    const m = holeDiscSeeds(y, x0, y0, x1, y1, thr, maxChord, expect);
    for (let k = 0; k < m && resCount < resCap; k++) {
      const q = discSeeds + <usize>(k * 12);
      if (!discCandidate(load<i32>(q), load<i32>(q, 4), load<i32>(q, 8), thr, x0, y0, x1, y1, maxPixels, expect, par(P_CIRC_TOL), par(P_MIN_ROUND))) continue;
      stAdd(ST_CAND, 1);
      const discB = dcDisc, ringB = dcRing;
      if (discB - ringB < par(P_MIN_CONTRAST)) continue;
      const sc = 1 / Math.sqrt(expect);
      const oa = dcA * sc, ob = dcB * sc;
      if (isDuplicate(dcCx, dcCy, oa)) continue;
      stAdd(ST_REFINED, 1);
      // (only a ring the refinement finds motion-blurred: what merges a ring through its margin this way; the loops of an
      // "8", a floor's light patch, are holes too)
      // (its first pass must show that blur already, at 0.3 of the implied ring's radius, or it stops there)
      setMinMotion(0.3 * Math.sqrt(oa * ob));
      const code = refineRing(dcCx, dcCy, oa, ob, dcAng, dcCx, dcCy, dcA, dcB, dcAng);
      setMinMotion(0);
      if (code != 0 || mLen < 0.3 * Math.sqrt(rO_a * rO_b)) continue;
      const nD = <f64>dcN, nR = nD * (1 / expect - 1);
      const bx0 = <i32>Math.floor(dcCx - oa), by0 = <i32>Math.floor(dcCy - oa), bx1 = <i32>Math.ceil(dcCx + oa), by1 = <i32>Math.ceil(dcCy + oa);
      if (acceptRefined(nR, nD, ringB, discB, thr, max(0, bx0), max(0, by0), min(W - 1, bx1), min(H - 1, by1), dcCx, dcCy, takeLabel(), true)) found = true;
    }
  }
  return found;
}
