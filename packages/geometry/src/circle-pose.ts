// Ellipse in a distorted image → 3D pose of the circle that made it (conic / eigen-decomposition method).
import type { CameraModel, Ellipse, Vec2, Vec3 } from './types.ts';
import { normalizedToPixel, undistortPixel, validateCamera } from './camera.ts';
import { ellipseToConic, fitConic, sampleEllipse } from './conic.ts';
import { adjugate3, type Mat3, column, dot3, eigenSymmetric, mulVec3, norm3 } from './linalg.ts';

export interface CirclePose {
  /** Circle centre in the camera optical frame (x right, y down, z forward), metres. */
  position: Vec3;
  /** Unit normal of the circle's plane, pointing from the marker toward the camera (normal·position < 0). */
  normal: Vec3;
  /** Distorted-pixel projection of the true 3D circle centre: the (u, v) Roundel reports. */
  centrePx: Vec2;
  /** Distance from the camera centre to the circle centre, metres. */
  distanceM: number;
  /** Predicted 1-σ error of position along camera x, y, z, metres (see README for the model). */
  stdM: Vec3;
  /** The other solution of the two-fold ambiguity. */
  alternative: { position: Vec3; normal: Vec3; centrePx: Vec2 };
  /** True when the two solutions could not be told apart (no inner ellipse, or too little perspective). */
  ambiguous: boolean;
  /** Disagreement of the outer/inner predicted centres for the chosen and the alternative normal, pixels (NaN without inner). */
  discriminationPx: [number, number];
}

export interface EllipseToPoseOptions {
  /** Ellipse of the inner (white disc) boundary, distorted pixels; resolves the two-fold ambiguity. */
  inner?: Ellipse;
  /** Inner diameter, metres; optional, only checked for consistency (must be < outerDiameterM). */
  innerDiameterM?: number;
  /** 1-σ noise of each edge pixel's position, pixels; default 0.1. Scales stdM and the ambiguity test (3σ). */
  pixelNoisePx?: number;
  /** Points sampled on each ellipse for undistortion; default 48 (ignored without distortion). */
  samples?: number;
}

function checkEllipse(e: Ellipse, name: string): void {
  if (e === null || typeof e !== 'object') throw new Error(`${name} must be an ellipse { cx, cy, a, b, angle }`);
  for (const f of ['cx', 'cy', 'a', 'b', 'angle'] as const) {
    if (typeof e[f] !== 'number' || !Number.isFinite(e[f])) throw new Error(`${name}.${f} must be a finite number (got ${String(e[f])})`);
  }
  if (!(e.a > 0) || !(e.b > 0)) throw new Error(`${name}.a and ${name}.b must be > 0 pixels (got a = ${e.a}, b = ${e.b})`);
}

function hasDistortion(cam: CameraModel): boolean {
  return cam.k1 !== 0 || cam.k2 !== 0 || cam.k3 !== 0 || cam.p1 !== 0 || cam.p2 !== 0;
}

/** Conic of an ellipse given in distorted pixels, expressed in normalized undistorted image coordinates, unit Frobenius norm. */
export function normalizedConic(cam: CameraModel, e: Ellipse, samples = 48): Mat3 {
  let Q: Mat3;
  if (!hasDistortion(cam)) {
    // Exact: pixel conic pulled back through K (p_px = K·p_norm).
    const Qp = ellipseToConic(e);
    const K = [cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1];
    Q = new Array<number>(9).fill(0);
    for (let i = 0; i < 3; i++) {
      for (let j = 0; j < 3; j++) {
        let acc = 0;
        for (let k = 0; k < 3; k++) for (let l = 0; l < 3; l++) acc += K[k * 3 + i] * Qp[k * 3 + l] * K[l * 3 + j];
        Q[i * 3 + j] = acc;
      }
    }
  } else {
    const pts = sampleEllipse(e, Math.max(8, Math.round(samples))).map(([u, v]) => undistortPixel(cam, u, v));
    if (pts.some((p) => Number.isNaN(p[0]))) {
      throw new Error('ellipseToPose: the ellipse reaches pixels where the camera distortion model cannot be inverted (check k1, k2, k3)');
    }
    return fitConic(pts);
  }
  let fro = 0;
  for (const v of Q) fro += v * v;
  fro = Math.sqrt(fro);
  return Q.map((v) => v / fro);
}

/** Image (normalized) of the centre of a circle with plane normal n whose image is Q: the pole of the vanishing line n. */
function poleOfPlane(Q: Mat3, n: Vec3): Vec2 {
  const p = mulVec3(adjugate3(Q), n);
  return [p[0] / p[2], p[1] / p[2]];
}

interface Candidate {
  position: Vec3;
  normal: Vec3; // toward the camera
}

/** The two (centre, normal) solutions for a circle of radius radiusM whose image in normalized coordinates is Q. */
export function circleCandidates(Q: Mat3, radiusM: number): [Candidate, Candidate] {
  const { values, vectors } = eigenSymmetric(Q, 3);
  let lam = values.slice();
  let vec = vectors;
  const neg = lam.filter((l) => l < 0).length;
  if (neg === 2) {
    // Flip the sign so there is exactly one negative eigenvalue, and keep descending order.
    lam = lam.map((l) => -l).reverse();
    const v2 = new Array<number>(9);
    for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) v2[r * 3 + c] = vectors[r * 3 + (2 - c)];
    vec = v2;
  } else if (neg !== 1) {
    throw new Error('ellipseToPose: the ellipse does not correspond to a real viewing cone (check the camera and the ellipse)');
  }
  const [l1, l2, l3] = lam;
  if (!(l2 > 0)) throw new Error('ellipseToPose: degenerate viewing cone');
  const e1 = column(vec, 3, 0) as Vec3;
  let e3 = column(vec, 3, 2) as Vec3;
  if (e3[2] < 0) e3 = [-e3[0], -e3[1], -e3[2]];
  const n1 = Math.sqrt(Math.max(0, (l1 - l2) / (l1 - l3)));
  const n3 = Math.sqrt(Math.max(0, (l2 - l3) / (l1 - l3)));
  const k = radiusM / Math.sqrt(-l1 * l3);
  const out: Candidate[] = [];
  for (const sgn of [1, -1]) {
    const a = sgn * n1;
    // Normal pointing away from the camera: a·e1 + n3·e3; centre: k·(l3·a·e1 + l1·n3·e3).
    const nAway: Vec3 = [a * e1[0] + n3 * e3[0], a * e1[1] + n3 * e3[1], a * e1[2] + n3 * e3[2]];
    const ca = k * l3 * a;
    const cb = k * l1 * n3;
    const position: Vec3 = [ca * e1[0] + cb * e3[0], ca * e1[1] + cb * e3[1], ca * e1[2] + cb * e3[2]];
    const nn = norm3(nAway);
    out.push({ position, normal: [-nAway[0] / nn, -nAway[1] / nn, -nAway[2] / nn] });
  }
  return [out[0], out[1]];
}

/** Edge length of an ellipse in pixels (Ramanujan), i.e. about how many independent edge samples it has. */
function perimeterPx(e: Ellipse): number {
  const h = ((e.a - e.b) / (e.a + e.b)) ** 2;
  return Math.PI * (e.a + e.b) * (1 + (3 * h) / (10 + Math.sqrt(4 - 3 * h)));
}

/** 1-σ error of a fitted ellipse's centre, pixels, for edge noise noisePx per edge pixel. */
function centreSigmaPx(e: Ellipse, noisePx: number): number {
  return noisePx * Math.sqrt(2 / Math.max(8, perimeterPx(e)));
}

/**
 * Predicted 1-σ position error along camera x, y, z. Range: σ_d = d·σ_r/a with σ_r = 2·σ/√N (a = major semi-axis
 * in px, N = edge length in px; the factor 2 matches a Monte-Carlo of noisy edge fits). Bearing: σ_lat = d·σ_c/f
 * with σ_c = σ·√(2/N). Covariance σ_d²·uuᵀ + σ_lat²·(I − uuᵀ) along the line of sight u; returns √diag.
 */
function predictedStd(cam: CameraModel, position: Vec3, outer: Ellipse, noisePx: number): Vec3 {
  const d = norm3(position);
  const radiusPx = Math.max(outer.a, outer.b); // the major semi-axis barely changes with tilt
  const edgePx = Math.max(8, perimeterPx(outer));
  const sigmaRange = (d * 2 * noisePx) / (radiusPx * Math.sqrt(edgePx));
  const sigmaLat = (d * centreSigmaPx(outer, noisePx)) / Math.sqrt(cam.fx * cam.fy);
  const u: Vec3 = [position[0] / d, position[1] / d, position[2] / d];
  const out: Vec3 = [0, 0, 0];
  for (let i = 0; i < 3; i++) out[i] = Math.sqrt(sigmaRange ** 2 * u[i] ** 2 + sigmaLat ** 2 * (1 - u[i] ** 2));
  return out;
}

/**
 * 3D pose of a circle of diameter outerDiameterM from its image ellipse in DISTORTED pixels.
 * The ellipse is undistorted (sampled, undistorted point by point and refitted as a conic), the viewing cone is
 * eigen-decomposed, and the two-fold ambiguity is resolved with the inner ellipse: for the true plane normal n the
 * poles of the vanishing line n with respect to the outer and the inner conic coincide (the common centre's image).
 */
export function ellipseToPose(cam: CameraModel, outer: Ellipse, outerDiameterM: number, opts: EllipseToPoseOptions = {}): CirclePose {
  validateCamera(cam);
  checkEllipse(outer, 'outer');
  if (typeof outerDiameterM !== 'number' || !(outerDiameterM > 0) || !Number.isFinite(outerDiameterM)) {
    throw new Error(`outerDiameterM must be a finite number > 0 metres (got ${String(outerDiameterM)})`);
  }
  const noisePx = opts.pixelNoisePx ?? 0.1;
  if (typeof noisePx !== 'number' || !(noisePx >= 0) || !Number.isFinite(noisePx)) {
    throw new Error(`opts.pixelNoisePx must be a finite number >= 0 pixels (got ${String(opts.pixelNoisePx)})`);
  }
  const samples = opts.samples ?? 48;
  if (!(samples >= 8 && samples <= 4096)) throw new Error(`opts.samples must be in [8, 4096] (got ${samples})`);
  if (opts.inner !== undefined) checkEllipse(opts.inner, 'opts.inner');
  if (opts.innerDiameterM !== undefined && !(opts.innerDiameterM > 0 && opts.innerDiameterM < outerDiameterM)) {
    throw new Error(`opts.innerDiameterM must be in (0, outerDiameterM = ${outerDiameterM}) metres (got ${opts.innerDiameterM})`);
  }

  const Qo = normalizedConic(cam, outer, samples);
  const cands = circleCandidates(Qo, outerDiameterM / 2);
  const f = Math.sqrt(cam.fx * cam.fy);
  const angleBetween = Math.acos(Math.min(1, Math.abs(dot3(cands[0].normal, cands[1].normal))));
  const distinct = angleBetween > 1e-7;

  // Default preference: the normal closest to the optical axis direction −z.
  let order: [number, number] = -cands[0].normal[2] >= -cands[1].normal[2] ? [0, 1] : [1, 0];
  let ambiguous = distinct;
  let disc: [number, number] = [NaN, NaN];
  if (opts.inner !== undefined) {
    const Qi = normalizedConic(cam, opts.inner, samples);
    const errPx = cands.map((c) => {
      const n: Vec3 = [-c.normal[0], -c.normal[1], -c.normal[2]];
      const po = poleOfPlane(Qo, n);
      const pi = poleOfPlane(Qi, n);
      return f * Math.hypot(po[0] - pi[0], po[1] - pi[1]);
    });
    // Noise of the pole disagreement (2D): both ellipses' centre errors (matches a Monte-Carlo of noisy edge fits).
    const sigmaDisc = Math.SQRT2 * Math.hypot(centreSigmaPx(outer, noisePx), centreSigmaPx(opts.inner, noisePx));
    const best = errPx[0] <= errPx[1] ? 0 : 1;
    const other = 1 - best;
    if (distinct && errPx[other] - errPx[best] > 3 * sigmaDisc) {
      order = [best, other];
      ambiguous = false;
    }
    disc = [errPx[order[0]], errPx[order[1]]];
  }
  const chosen = cands[order[0]];
  const alt = cands[order[1]];
  const centrePx = normalizedToPixel(cam, chosen.position[0] / chosen.position[2], chosen.position[1] / chosen.position[2]);
  const altPx = normalizedToPixel(cam, alt.position[0] / alt.position[2], alt.position[1] / alt.position[2]);
  return {
    position: chosen.position,
    normal: chosen.normal,
    centrePx,
    distanceM: norm3(chosen.position),
    stdM: predictedStd(cam, chosen.position, outer, noisePx),
    alternative: { position: alt.position, normal: alt.normal, centrePx: altPx },
    ambiguous,
    discriminationPx: disc,
  };
}
