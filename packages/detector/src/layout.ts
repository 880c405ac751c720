// The one definition of the records the wasm core and the TypeScript wrapper exchange through wasm memory: target,
// blob and probe records (f64 fields), parameter slots (f64) and stats counters (i32). The AssemblyScript core
// imports this file (assembly/*.ts) and re-exports every constant as a wasm global (assembly/index.ts); the
// wrapper imports it too and, at load, checks each constant against the global of the same name in the module
// (src/wasm.ts), so a detector.wasm built from another version of this file is refused.
// Written for both compilers: only `export const NAME = <integer literal>;` (AssemblyScript reads them as i32).

// ---- target record: RF f64 per target at the results region ----
export const RF = 32;
/** Outer (ring's outer edge) ellipse: centre, semi-axes a >= b, angle (rad). */
export const R_OUTER_CX = 0;
export const R_OUTER_CY = 1;
export const R_OUTER_A = 2;
export const R_OUTER_B = 3;
export const R_OUTER_ANGLE = 4;
/** Inner (white disc) ellipse. */
export const R_INNER_CX = 5;
export const R_INNER_CY = 6;
export const R_INNER_A = 7;
export const R_INNER_B = 8;
export const R_INNER_ANGLE = 9;
/** Pixel counts of the ring and disc segments (tracked fast path: areas of the refined ellipses). */
export const R_OUTER_PIXELS = 10;
export const R_INNER_PIXELS = 11;
/** Mean grey of the ring and of the disc. */
export const R_RING_BRIGHTNESS = 12;
export const R_DISC_BRIGHTNESS = 13;
/** Grey threshold of the segmentation. */
export const R_THRESHOLD = 14;
export const R_SCORE = 15;
/** Bounding box of the ring segment, inclusive pixel indices. */
export const R_BBOX_X0 = 16;
export const R_BBOX_Y0 = 17;
export const R_BBOX_X1 = 18;
export const R_BBOX_Y1 = 19;
/** Fraction of the rays that fit each ellipse, and each fit's RMS residual (px). */
export const R_OUTER_INLIERS = 20;
export const R_INNER_INLIERS = 21;
export const R_OUTER_RMS = 22;
export const R_INNER_RMS = 23;
/** (r_inner / r_outer)^2 from the refined ellipses. */
export const R_AREA_RATIO = 24;
/** Centre from the segment's moments (or the tracked prediction), before refinement. */
export const R_COARSE_CX = 25;
export const R_COARSE_CY = 26;
/** Label of the ring's fill (0: tracked fast path, no fill). */
export const R_LABEL = 27;
/** Edge blur estimate (Gaussian sigma), px. */
export const R_BLUR_SIGMA = 28;
/** b/a of the inner ellipse in the outer one's unit-circle frame, after / before the blur correction (Target.innerRoundness: before). */
export const R_ROUNDNESS_CORRECTED = 29;
export const R_ROUNDNESS = 30;

// ---- blob record: BF f64 per blob at the blob region ----
export const BF = 16;
/** Centre, pixel count, semi-axes and angle. */
export const B_CX = 0;
export const B_CY = 1;
export const B_PIXELS = 2;
export const B_A = 3;
export const B_B = 4;
export const B_ANGLE = 5;
/** Mean grey of the blob's pixels. */
export const B_MEAN = 6;
export const B_BBOX_X0 = 7;
export const B_BBOX_Y0 = 8;
export const B_BBOX_X1 = 9;
export const B_BBOX_Y1 = 10;
/** 1 when the centre and axes come from the edge fit, 0 from the moments. */
export const B_REFINED = 11;
export const B_THRESHOLD = 12;

// ---- probe record (explain()): PRF f64 per probe ----
export const PRF = 8;
/** In: the point and its expected outer radius (px). */
export const PR_X = 0;
export const PR_Y = 1;
export const PR_R = 2;
/** Out: match score of the nearest segment, its code (rejection code, PROBE_ACCEPTED or PROBE_NONE), its centroid and radius. */
export const PR_SCORE = 3;
export const PR_CODE = 4;
export const PR_SEG_CX = 5;
export const PR_SEG_CY = 6;
export const PR_SEG_R = 7;
export const PROBE_ACCEPTED = -1;
export const PROBE_NONE = -2;

// ---- parameter slots: f64 at the parameter region, PARAM_SLOTS reserved ----
export const PARAM_SLOTS = 64;
/** Expected (inner / outer diameter)^2. */
export const P_RATIO = 0;
export const P_RATIO_TOL = 1;
export const P_MIN_OUTER = 2;
export const P_MAX_OUTER = 3;
export const P_MIN_CONTRAST = 4;
export const P_MIN_ROUND = 5;
export const P_CIRC_TOL = 6;
export const P_CONC_TOL = 7;
export const P_RAYS = 8;
export const P_MAX_RMS = 9;
export const P_MIN_INLIERS = 10;
export const P_BLOCK_RADIUS = 11;
export const P_MIN_SCORE = 12;
/** Blur correction constant (px^2), -1 = off. */
export const P_BLUR_CORR = 13;
export const P_MAX_DIRTY = 14;
export const P_TRACK_RAYS = 15;

// ---- stats counters: i32 at statsPtr(), STATS_SLOTS reserved ----
export const STATS_SLOTS = 64;
/** Pixels labelled by fills. */
export const ST_FILLED = 0;
/** Pixels classified by fills. */
export const ST_VISITED = 1;
/** Dark fills started. */
export const ST_SEEDS = 2;
/** Candidates reaching the inner fill. */
export const ST_CAND = 3;
/** Candidates reaching refinement. */
export const ST_REFINED = 4;
export const ST_ACCEPT = 5;
/** Tracked fast refinements that sampled a second time (prediction off by > 0.5 px). */
export const ST_FAST_REFIT = 6;
/** Targets found by the tracked fast path. */
export const ST_FAST_OK = 7;
/** Rejection code k counts at ST_REJ0 + k, k < REJECT_CODES (README: the codes). */
export const ST_REJ0 = 8;
export const REJECT_CODES = 27;
