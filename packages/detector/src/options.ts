import { defaultIdOptions, mergeIdOptions, type IdOptions } from './ids.ts';

/** Detector tunables; each has a default, an effect and a cost (see README.md for the table). */
export interface DetectorOptions {
  /** Diameter of the white inner disc (inner edge of the black ring), m. Default 0.050. Only the ratio to outerDiameterM matters to the detector. */
  innerDiameterM: number;
  /** Outer diameter of the black ring, m. Default 0.122. */
  outerDiameterM: number;
  /** Upper bound on targets reported per frame; the scan stops when reached. Default 1000. */
  maxTargets: number;
  /** Search first where targets were last seen, with their own thresholds. Default true; false = full scan every frame (cold-start cost each frame). */
  track: boolean;
  /** Run a full-frame scan at least every N frames even when every tracked target was found, to pick up new markers. Default 8; 1 = every frame. Cost: one cold scan per N frames. */
  fullScanEvery: number;
  /** Frames a lost track keeps being searched at its last place (with a bisection threshold walk) before it is dropped. Default 4. Every frame with a lost track also runs a full scan. */
  keepLostFrames: number;
  /** Tracked search window: the last bounding box grown by this fraction of its size on each side (plus 4 px). Default 0.5. Larger follows faster motion without a full scan, costs more pixels. */
  trackMargin: number;
  /** Minimum pixel count of the black ring segment. Default 40 (outer radius about 5 px). Lower finds smaller/farther markers, costs more candidates in clutter. */
  minOuterPixels: number;
  /** Maximum ring segment size as a fraction of the frame's pixels. Default 0.25. */
  maxOuterFraction: number;
  /** Minimum local contrast (max - min grey over the block neighbourhood) for a region to be searched, and minimum ring/disc brightness difference, grey levels. Default 20. Lower finds markers in poorer light, scans more texture. */
  minContrast: number;
  /** Radius, in 16x16 blocks, of the neighbourhood that sets the local threshold (min+max)/2. Default 1 (48x48 px). Larger is steadier in texture, worse in strong light gradients. */
  thresholdRadiusBlocks: number;
  /** Minimum bounding-box side ratio (short/long) of a ring. Default 0.3 (allows about 72 deg tilt). */
  minRoundness: number;
  /**
   * How much thinner than expected a ring's inner/outer diameter ratio, measured from its sub-pixel edges, may read, as
   * |ln(measured / expected)| (plus the fit's own noise). Default 0.17: ink spread and tone curves make real prints read
   * up to ~15 % thinner. Above the expected ratio the test allows a quarter of this plus half the edge blur over the
   * inner radius (a small blurred disc is only known to about its blur), so wrong-ratio rings (0.30, 0.50 and more for
   * the 50/122 pattern) stay out; the coarse pixel-count test allows twice this. Lower it when prints are exact.
   */
  ratioTolerance: number;
  /** Allowed relative difference between the segment's pixel count and pi*a*b from its moments. Default 0.15. */
  circularityTolerance: number;
  /** Allowed distance between the inner and outer ellipse centres, as a fraction of the outer semi-major axis (+0.5 px). Default 0.1. */
  concentricityTolerance: number;
  /** Rays cast from the centre for sub-pixel edge points (8..256). Default 48 (3D error ~0.05 % of the range, median; 64 gives ~0.04 % for a third more refinement time). More rays = lower noise in the ellipse, linear cost per target. */
  edgeRays: number;
  /**
   * Rays cast when refining a tracked target from last frame's ellipses (16..256; the inner edge uses every
   * other one). Default 24: about 0.7 µs per ray per target here; tracked distances are then ~0.05 % of the
   * range off (median) where the cold pass is ~0.03–0.05 %; 48 matches the cold pass at twice the cost.
   */
  trackEdgeRays: number;
  /** Maximum RMS distance of edge inliers from the fitted ellipse, as a fraction of its radius (+0.15 px). Default 0.02 (real rings stay under 0.01). Rejects squares, letters, damaged rings. */
  maxEdgeRms: number;
  /** Minimum fraction of rays whose edge point fits the ellipse (outer and inner). Default 0.8. Lower accepts partly occluded markers, and more false positives. */
  minEdgeInliers: number;
  /**
   * Largest fraction of rays allowed to see ink as dark as the ring in the margin just outside it (within ~0.2 outer
   * radii), unless nearly all of them (3/4 or more) do: a thin guide circle or a ring cut out to its edge on a dark body.
   * Default 0.25: neighbouring letters cover more of an "o" in text than clutter touching one side of a marker does.
   */
  maxDirtyMargin: number;
  /** Correct the inward shift of blurred curved edges (sigma^2 * curvature / 2, sigma measured from the edge profile). Default true; free. */
  blurCorrection: boolean;
  /** Minimum score (0..1) to report a target. Default 0. */
  minScore: number;
  /** Return intermediate buffers (threshold map, contrast map, labels) in the result. Default false; costs copies of the buffers. */
  debug: boolean;
  /** Marker ID decoding (README-ids.md): on by default (8 bits, Hamming 1 = 30 IDs, radius ≥ 20 px); a patch may give any subset, e.g. { bits: 8, minHamming: 2 }. */
  ids: IdOptions;
}

export const defaultOptions: Readonly<DetectorOptions> = Object.freeze({
  innerDiameterM: 0.05,
  outerDiameterM: 0.122,
  maxTargets: 1000,
  track: true,
  fullScanEvery: 8,
  keepLostFrames: 4,
  trackMargin: 0.5,
  minOuterPixels: 24,
  maxOuterFraction: 0.25,
  minContrast: 20,
  thresholdRadiusBlocks: 1,
  minRoundness: 0.3,
  ratioTolerance: 0.17,
  circularityTolerance: 0.15,
  concentricityTolerance: 0.1,
  edgeRays: 48,
  trackEdgeRays: 24,
  maxEdgeRms: 0.02,
  minEdgeInliers: 0.8,
  maxDirtyMargin: 0.25,
  blurCorrection: true,
  minScore: 0,
  debug: false,
  ids: defaultIdOptions,
});

/** What createDetector / setOptions accept: any subset of the options, and any subset of `ids`. */
export type DetectorOptionsPatch = Partial<Omit<DetectorOptions, 'ids'>> & { ids?: Partial<IdOptions> };

type Rule = { min: number; max: number; integer?: boolean } | 'boolean';

const rules: Record<Exclude<keyof DetectorOptions, 'ids'>, Rule> = {
  innerDiameterM: { min: 1e-6, max: 100 },
  outerDiameterM: { min: 1e-6, max: 100 },
  maxTargets: { min: 1, max: 100000, integer: true },
  track: 'boolean',
  fullScanEvery: { min: 1, max: 1e9, integer: true },
  keepLostFrames: { min: 0, max: 1000, integer: true },
  trackMargin: { min: 0, max: 10 },
  minOuterPixels: { min: 8, max: 1e8, integer: true },
  maxOuterFraction: { min: 0.0001, max: 1 },
  minContrast: { min: 1, max: 255 },
  thresholdRadiusBlocks: { min: 0, max: 8, integer: true },
  minRoundness: { min: 0, max: 1 },
  ratioTolerance: { min: 0.01, max: 0.7 },
  circularityTolerance: { min: 0.01, max: 1 },
  concentricityTolerance: { min: 0, max: 1 },
  edgeRays: { min: 8, max: 256, integer: true },
  trackEdgeRays: { min: 16, max: 256, integer: true },
  maxEdgeRms: { min: 0.001, max: 1 },
  minEdgeInliers: { min: 0.1, max: 1 },
  maxDirtyMargin: { min: 0, max: 1 },
  blurCorrection: 'boolean',
  minScore: { min: 0, max: 1 },
  debug: 'boolean',
};

/** Merges `patch` into `base`, throwing an Error naming the option and its allowed range on bad input. */
export function mergeOptions(base: DetectorOptions, patch: DetectorOptionsPatch | undefined): DetectorOptions {
  const out: DetectorOptions = { ...base, ids: { ...base.ids } };
  if (patch === undefined || patch === null) return out;
  if (typeof patch !== 'object') throw new Error('detector options must be an object');
  for (const key of Object.keys(patch) as (keyof DetectorOptions)[]) {
    const value = patch[key];
    if (value === undefined) continue;
    if (key === 'ids') {
      out.ids = mergeIdOptions(out.ids, value);
      continue;
    }
    const rule = rules[key];
    if (rule === undefined) throw new Error(`unknown detector option "${String(key)}"; known: ${Object.keys(rules).join(', ')}, ids`);
    if (rule === 'boolean') {
      if (typeof value !== 'boolean') throw new Error(`detector option ${key} must be a boolean, got ${String(value)}`);
    } else {
      const range = `${rule.integer ? 'an integer' : 'a number'} in [${rule.min}, ${rule.max}]`;
      if (
        typeof value !== 'number' ||
        !Number.isFinite(value) ||
        value < rule.min ||
        value > rule.max ||
        (rule.integer && !Number.isInteger(value))
      ) {
        throw new Error(`detector option ${key} must be ${range}, got ${String(value)}`);
      }
    }
    (out as unknown as Record<string, unknown>)[key] = value;
  }
  if (out.innerDiameterM >= out.outerDiameterM) {
    throw new Error(`detector option innerDiameterM (${out.innerDiameterM}) must be smaller than outerDiameterM (${out.outerDiameterM})`);
  }
  return out;
}
