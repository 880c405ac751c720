// Reads a Roundel identity code from the luma plane, given a detected target's outer and inner ellipses
// (layout and method: README-ids.md). Pure TypeScript for now (no DOM, no Node); it will move into wasm later.
import { BAND_INNER_FRACTION, BAND_OUTER_FRACTION, DEFAULT_CODE_BITS, lookupCode, makeIdSet, type IdSet } from './idcode.ts';

type Vec3 = [number, number, number];
interface EllipseLike {
  cx: number;
  cy: number;
  a: number;
  b: number;
  angle: number;
}

/** What decodeTarget needs of a detector Target. */
export interface DecodeTarget {
  outer: EllipseLike;
  inner: EllipseLike;
  ringBrightness?: number;
  discBrightness?: number;
}

export interface DecodeOptions {
  /** ID set to look codes up in (default makeIdSet(8, 1): 30 IDs). */
  idSet: IdSet;
  innerDiameterM: number;
  outerDiameterM: number;
  /** Code band radii, m (default [0.44, 0.56] of the ring width from its inner edge). */
  bandInnerM?: number;
  bandOuterM?: number;
  /** Below this outer radius √(a·b), px, the result is unknown (default 20). */
  minOuterRadiusPx: number;
  /** Below this confidence the result is unknown (default 0.5). */
  minConfidence: number;
  /** Samples per Manchester segment for the phase estimate (default 8). */
  samplesPerSegment: number;
  /** Row stride of the luma plane (default width). */
  stride?: number;
  /** Marker pose (camera frame; normal toward the camera) for the yaw in the marker plane. */
  pose?: { position: Vec3 | number[]; normal: Vec3 | number[] };
  /** Pinhole intrinsics to back-project the zero-phase pixel (ignored when `unproject` is given). */
  camera?: { fx: number; fy: number; cx: number; cy: number };
  /** Pixel → normalized ray (x, y, 1), e.g. geometry's undistortPixel bound to a camera. */
  unproject?: (u: number, v: number) => [number, number];
  /** Camera-frame point → pixel (default: pinhole `camera`); used to score `poseCandidates`. */
  project?: (p: Vec3) => [number, number];
  /**
   * Pose solutions to choose from (e.g. [pose, pose.alternative] of geometry's ellipseToPose): each predicts where the
   * code's transitions fall under perspective; the one closer to the measured transitions wins (`poseIndex`), and
   * `yawRad` uses it. Needs `camera` or `unproject` + `project`.
   */
  poseCandidates?: { position: Vec3 | number[]; normal: Vec3 | number[] }[];
}

export type DecodeReason = 'ok' | 'small' | 'outside' | 'lowContrast' | 'lowConfidence' | 'notInSet';

export interface DecodeResult {
  /** ID in the set, or null = unknown. */
  id: number | null;
  /** Canonical code read (null if unknown). */
  code: number | null;
  /** The code as read (any rotation) even when unknown, for diagnostics; -1 if nothing was read. */
  rawCode: number;
  /** 0..1: smallest Manchester bit margin relative to the code's contrast, capped by contrast and alignment checks. */
  confidence: number;
  /** Yaw of the code's zero phase in the marker plane (needs `pose` + `camera`/`unproject`), rad; frame as TruthMarker.yawRad; null if unknown. */
  yawRad: number | null;
  /** Image direction of the zero phase from the band centre, atan2(dv, du), rad; null if unknown. */
  imageYawRad: number | null;
  /** Pixel of the zero phase at the band's mid radius. */
  zeroPhasePx: [number, number] | null;
  reason: DecodeReason;
  /** Index into `poseCandidates` of the solution the code's transitions agree with best (0 when tied or not asked). */
  poseIndex?: number;
  /** RMS misfit of each candidate's predicted transitions, px at the band radius. */
  poseResidualsPx?: number[];
  /** Where the code was read (decoded codes only): what choosePoseByCode and codeYawInPlane need, without the image. */
  geometry?: CodeGeometry;
}

/**
 * A decoded code's image geometry: the band's mid-radius ellipse (centre, semi-axes along the outer ellipse's axes,
 * axis angle), the zero phase, and the measured Manchester transitions. Plain numbers, so it can be kept on a
 * Target and posted between threads.
 */
export interface CodeGeometry {
  /** Band mid-radius ellipse: centre (px), semi-axes (px) along the outer ellipse's a and b axes, and the a axis angle (rad). */
  cx: number;
  cy: number;
  A: number;
  B: number;
  angle: number;
  /** Bits of the code (2·bits segments). */
  bits: number;
  /** Band mid radius on the marker, m. */
  midM: number;
  /** Zero phase (start of the canonical code's bit 0): pixel at the mid radius and ellipse parameter, rad. */
  zeroPhasePx: [number, number];
  /** Measured transitions: segment boundary k (0 = the zero phase, counting toward the plane's +y) and its ellipse parameter t, rad. */
  transitionK: number[];
  transitionT: number[];
}

/** Pose candidate for choosePoseByCode / codeYawInPlane: camera-frame centre (m) and unit normal toward the camera. */
export interface PlanePose {
  position: ArrayLike<number>;
  normal: ArrayLike<number>;
}

let defaultSet: IdSet | null = null;

const SEG_FRACTIONS = [0.3, 0.4, 0.5, 0.6, 0.7];
interface Tables {
  cosU: Float64Array;
  sinU: Float64Array;
  cosH: Float64Array;
  sinH: Float64Array;
  cosS: Float64Array;
  sinS: Float64Array;
}
const tableCache = new Map<number, Tables>();

/** cos/sin of the uniform sample angles, of the 2n-th harmonic at the half-sample points, and of the segment-centre offsets. */
function tables(n: number, S: number): Tables {
  const key = n * 1000 + S;
  let t = tableCache.get(key);
  if (t) return t;
  const N = 2 * n * S,
    nf = SEG_FRACTIONS.length;
  t = {
    cosU: new Float64Array(N),
    sinU: new Float64Array(N),
    cosH: new Float64Array(S),
    sinH: new Float64Array(S),
    cosS: new Float64Array(2 * n * nf),
    sinS: new Float64Array(2 * n * nf),
  };
  for (let j = 0; j < N; j++) {
    t.cosU[j] = Math.cos((2 * Math.PI * j) / N);
    t.sinU[j] = Math.sin((2 * Math.PI * j) / N);
  }
  for (let q = 0; q < S; q++) {
    t.cosH[q] = Math.cos((2 * Math.PI * (q + 0.5)) / S);
    t.sinH[q] = Math.sin((2 * Math.PI * (q + 0.5)) / S);
  }
  for (let m = 0; m < 2 * n; m++)
    for (let q = 0; q < nf; q++) {
      const a = ((m + SEG_FRACTIONS[q]) * Math.PI) / n;
      t.cosS[m * nf + q] = Math.cos(a);
      t.sinS[m * nf + q] = Math.sin(a);
    }
  tableCache.set(key, t);
  return t;
}

/** Per-call working buffers, reused (decoding is synchronous): no allocation per target but the result's own arrays. */
const scratchF = new Float64Array(12);
let scratchX = new Float64Array(0);
let scratchV = new Float64Array(0);

export const defaultDecodeOptions: Omit<DecodeOptions, 'idSet'> = {
  innerDiameterM: 0.05,
  outerDiameterM: 0.122,
  minOuterRadiusPx: 20,
  minConfidence: 0.5,
  samplesPerSegment: 8,
};

function checkOptions(o: DecodeOptions): void {
  if (!(o.innerDiameterM > 0 && o.innerDiameterM < o.outerDiameterM))
    throw new Error(`innerDiameterM: expected 0 < innerDiameterM < outerDiameterM (${o.outerDiameterM}), got ${o.innerDiameterM}`);
  if (!(o.minOuterRadiusPx >= 0)) throw new Error(`minOuterRadiusPx: expected a radius >= 0 px, got ${o.minOuterRadiusPx}`);
  if (!(o.minConfidence >= 0 && o.minConfidence <= 1)) throw new Error(`minConfidence: expected 0..1, got ${o.minConfidence}`);
  if (!Number.isInteger(o.samplesPerSegment) || o.samplesPerSegment < 2 || o.samplesPerSegment > 64)
    throw new Error(`samplesPerSegment: expected an integer in 2..64, got ${o.samplesPerSegment}`);
}

/** Yaw of direction d in the plane with normal n (toward the camera): x' = camera x projected on the plane, y' = x' × n. */
export function planeYaw(d: ArrayLike<number>, n: ArrayLike<number>): number {
  const xd = n[0];
  let x0 = 1 - xd * n[0],
    x1 = -xd * n[1],
    x2 = -xd * n[2];
  let l = Math.hypot(x0, x1, x2);
  if (l < 1e-9) {
    const yd = n[1];
    x0 = -yd * n[0];
    x1 = 1 - yd * n[1];
    x2 = -yd * n[2];
    l = Math.hypot(x0, x1, x2);
  }
  x0 /= l;
  x1 /= l;
  x2 /= l;
  const y0 = x1 * n[2] - x2 * n[1],
    y1 = x2 * n[0] - x0 * n[2],
    y2 = x0 * n[1] - x1 * n[0];
  return Math.atan2(d[0] * y0 + d[1] * y1 + d[2] * y2, d[0] * x0 + d[1] * x1 + d[2] * x2);
}

const unknown = (reason: DecodeReason, confidence = 0, rawCode = -1): DecodeResult => ({
  id: null,
  code: null,
  rawCode,
  confidence,
  yawRad: null,
  imageYawRad: null,
  zeroPhasePx: null,
  reason,
});

/**
 * Decodes the identity of one target. Samples the code band along ellipses (the outer ellipse's affine map of
 * the unit circle, scaled and re-centred between the inner and outer ellipses for the band radius), finds the
 * segment grid from the phase of the 2n-th harmonic of |Δluma|, averages each Manchester segment's centre,
 * picks the bit alignment with the most mid-bit transitions, reads the bits and looks the code up.
 */
export function decodeTarget(
  luma: Uint8Array,
  width: number,
  height: number,
  target: DecodeTarget,
  options: Partial<DecodeOptions> = {},
): DecodeResult {
  const o = completeDecodeOptions(options);
  checkFrame(luma, width, height, o.stride ?? width);
  return decodeChecked(luma, width, height, target, o);
}

/** Defaults filled in and validated (a clear Error names a bad option): reuse it for many decodeChecked calls. */
export function completeDecodeOptions(options: Partial<DecodeOptions> = {}): DecodeOptions {
  const o: DecodeOptions = {
    ...defaultDecodeOptions,
    idSet: options.idSet ?? (defaultSet ??= makeIdSet(DEFAULT_CODE_BITS, 1)),
    ...options,
  } as DecodeOptions;
  checkOptions(o);
  return o;
}

function checkFrame(luma: Uint8Array, width: number, height: number, stride: number): void {
  if (luma.length < stride * (height - 1) + width)
    throw new Error(
      `luma: expected at least ${stride * (height - 1) + width} bytes for ${width}x${height} (stride ${stride}), got ${luma.length}`,
    );
}

/** decodeTarget with options from completeDecodeOptions and a luma plane already checked for width x height (stride o.stride). */
export function decodeChecked(luma: Uint8Array, width: number, height: number, target: DecodeTarget, o: DecodeOptions): DecodeResult {
  const stride = o.stride ?? width;
  const { outer, inner } = target;
  const rOutPx = Math.sqrt(outer.a * outer.b);
  if (!(rOutPx >= o.minOuterRadiusPx)) return unknown('small');
  const n = o.idSet.bits,
    segs = 2 * n,
    S = o.samplesPerSegment,
    N = segs * S;
  const ri = o.innerDiameterM / 2,
    ro = o.outerDiameterM / 2,
    w = ro - ri;
  const b0 = o.bandInnerM ?? ri + BAND_INNER_FRACTION * w,
    b1 = o.bandOuterM ?? ri + BAND_OUTER_FRACTION * w;
  // px per m at the inner and outer edge, and the unit-circle frame of the outer ellipse
  const sIn = Math.sqrt(inner.a * inner.b) / ri,
    sOut = rOutPx / ro;
  const ca = Math.cos(outer.angle),
    sa = Math.sin(outer.angle);
  const ka = outer.a / rOutPx,
    kb = outer.b / rOutPx;
  const mid = (b0 + b1) / 2;
  const uMax = width - 1,
    vMax = height - 1;
  const tab = tables(n, S);
  // quick exit for plain roundels, before anything is allocated: 2 samples per segment on the mid ellipse see
  // no band (peak-to-peak < 6 % of the ring/disc contrast)
  const ringB0 = target.ringBrightness,
    discB0 = target.discBrightness;
  if (ringB0 !== undefined && discB0 !== undefined && discB0 > ringB0) {
    const fm = (mid - ri) / w,
      sm = (sIn + fm * (sOut - sIn)) * mid;
    const mcx = inner.cx + fm * (outer.cx - inner.cx),
      mcy = inner.cy + fm * (outer.cy - inner.cy),
      mA = ka * sm,
      mB = kb * sm;
    const step = Math.max(1, S >> 1);
    let lo = Infinity,
      hi = -Infinity;
    for (let j = 0; j < N; j += step) {
      const u = mcx + ca * mA * tab.cosU[j] - sa * mB * tab.sinU[j],
        vv = mcy + sa * mA * tab.cosU[j] + ca * mB * tab.sinU[j];
      if (!(u >= 0 && vv >= 0 && u < uMax && vv < vMax)) return unknown('outside');
      const iu = u | 0,
        iv = vv | 0,
        fu = u - iu,
        fv = vv - iv,
        p = iv * stride + iu;
      const top = luma[p] + (luma[p + 1] - luma[p]) * fu,
        bot = luma[p + stride] + (luma[p + stride + 1] - luma[p + stride]) * fu;
      const l = top + (bot - top) * fv;
      if (l < lo) lo = l;
      if (l > hi) hi = l;
    }
    if (hi - lo < 0.06 * (discB0 - ringB0)) return unknown('lowContrast');
  }
  // three ellipses through the band (mid and ±a quarter of its width): centre and the two scaled axes each, in F
  const F = scratchF;
  for (let q = 0; q < 3; q++) {
    const rho = mid + (q - 1) * 0.25 * (b1 - b0),
      f = (rho - ri) / w,
      sc = (sIn + f * (sOut - sIn)) * rho;
    F[4 * q] = inner.cx + f * (outer.cx - inner.cx);
    F[4 * q + 1] = inner.cy + f * (outer.cy - inner.cy);
    F[4 * q + 2] = ka * sc;
    F[4 * q + 3] = kb * sc;
  }
  let outside = false;
  const sampleCS = (c: number, s: number): number => {
    let sum = 0;
    for (let q = 0; q < 12; q += 4) {
      const ex = F[q + 2] * c,
        ey = F[q + 3] * s;
      const u = F[q] + ca * ex - sa * ey,
        v = F[q + 1] + sa * ex + ca * ey;
      if (!(u >= 0 && v >= 0 && u < uMax && v < vMax)) {
        outside = true;
        return 0;
      }
      const iu = u | 0,
        iv = v | 0,
        fu = u - iu,
        fv = v - iv,
        p = iv * stride + iu;
      const l0 = luma[p],
        l1 = luma[p + 1],
        l2 = luma[p + stride],
        l3 = luma[p + stride + 1];
      const top = l0 + (l1 - l0) * fu,
        bot = l2 + (l3 - l2) * fu;
      sum += top + (bot - top) * fv;
    }
    return sum * (1 / 3);
  };
  // segment grid phase from the 2n-th harmonic of |Δx|: every transition sits on the grid t_g + m·π/n
  if (scratchX.length < N) scratchX = new Float64Array(N);
  const x = scratchX;
  for (let j = 0; j < N; j++) x[j] = sampleCS(tab.cosU[j], tab.sinU[j]);
  if (outside) return unknown('outside');
  let zr = 0,
    zi = 0;
  for (let j = 0; j < N; j++) {
    const g = Math.abs(x[(j + 1) % N] - x[j]),
      q = j % S;
    zr += g * tab.cosH[q];
    zi -= g * tab.sinH[q];
  }
  const dSeg = Math.PI / n;
  const tg = -Math.atan2(zi, zr) / segs;
  const cg = Math.cos(tg),
    sg = Math.sin(tg);
  // segment values from their central 40 %: angles tg + (m + f)·dSeg by angle addition
  if (scratchV.length < segs) scratchV = new Float64Array(segs);
  const v = scratchV,
    nf = SEG_FRACTIONS.length;
  for (let m = 0; m < segs; m++) {
    let sum = 0;
    for (let q = 0; q < nf; q++) {
      const cs = tab.cosS[m * nf + q],
        sn = tab.sinS[m * nf + q];
      sum += sampleCS(cg * cs - sg * sn, sg * cs + cg * sn);
    }
    v[m] = sum / nf;
  }
  if (outside) return unknown('outside');
  // alignment: bit k = segments (al + 2k, al + 2k + 1); the right one has a transition inside every bit
  const energy = (al: number): number => {
    let e = 0;
    for (let k = 0; k < n; k++) e += Math.abs(v[(al + 2 * k) % segs] - v[(al + 2 * k + 1) % segs]);
    return e;
  };
  const e0 = energy(0),
    e1 = energy(1);
  const al = e0 >= e1 ? 0 : 1,
    eBest = Math.max(e0, e1),
    eAlt = Math.min(e0, e1);
  let read = 0,
    minDiff = Infinity;
  for (let k = 0; k < n; k++) {
    const d = v[(al + 2 * k + 1) % segs] - v[(al + 2 * k) % segs];
    if (d > 0) read |= 1 << k; // black first, then white = 1
    minDiff = Math.min(minDiff, Math.abs(d));
  }
  const amp = eBest / n;
  const ringB = target.ringBrightness,
    discB = target.discBrightness;
  const contrast = ringB !== undefined && discB !== undefined && discB > ringB ? discB - ringB : amp;
  const cContrast = Math.min(1, amp / (0.15 * contrast));
  const cMargin = amp > 0 ? Math.min(1, minDiff / amp / 0.6) : 0;
  const cAlign = eBest > 0 ? Math.min(1, (1 - eAlt / eBest) / 0.1) : 0;
  const confidence = Math.max(0, Math.min(cContrast, cMargin, cAlign));
  if (cContrast < 1 && confidence < o.minConfidence) return unknown('lowContrast', confidence, read);
  if (confidence < o.minConfidence) return unknown('lowConfidence', confidence, read);
  const hit = lookupCode(o.idSet, read);
  if (!hit) return unknown('notInSet', confidence, read);
  // zero phase: start of the canonical code's bit 0 = read bit `rotation`
  const t0 = tg + (al + 2 * hit.rotation) * dSeg;
  const fr = { cx: F[4], cy: F[5], A: F[6], B: F[7] },
    c = Math.cos(t0),
    s = Math.sin(t0);
  const zu = fr.cx + ca * fr.A * c - sa * fr.B * s,
    zv = fr.cy + sa * fr.A * c + ca * fr.B * s;
  const imageYawRad = Math.atan2(zv - fr.cy, zu - fr.cx);
  // measured transitions: sub-sample crossings of the mid level near each grid boundary with a real transition
  const m0 = al + 2 * hit.rotation;
  const transitionK: number[] = [],
    transitionT: number[] = [];
  for (let m = 0; m < segs; m++) {
    const va = v[(m + segs - 1) % segs],
      vb = v[m];
    if (Math.abs(vb - va) < 0.5 * amp) continue;
    const level = 0.5 * (va + vb),
      tb = tg + m * dSeg,
      jc = Math.round((tb * N) / (2 * Math.PI));
    let best = Infinity,
      tm = NaN;
    for (let j = jc - (S >> 1); j < jc + (S >> 1); j++) {
      const xa = x[((j % N) + N) % N] - level,
        xb = x[(((j + 1) % N) + N) % N] - level;
      if (xa < 0 === xb < 0 || xa === xb) continue;
      const tc = ((j + xa / (xa - xb)) * 2 * Math.PI) / N;
      if (Math.abs(tc - tb) < best) {
        best = Math.abs(tc - tb);
        tm = tc;
      }
    }
    if (Number.isFinite(tm)) {
      transitionK.push((((m - m0) % segs) + segs) % segs);
      transitionT.push(tm);
    }
  }
  const geometry: CodeGeometry = {
    cx: fr.cx,
    cy: fr.cy,
    A: fr.A,
    B: fr.B,
    angle: outer.angle,
    bits: n,
    midM: mid,
    zeroPhasePx: [zu, zv],
    transitionK,
    transitionT,
  };
  const cam = o.camera;
  const un =
    o.unproject ?? (cam ? (u: number, vv: number): [number, number] => [(u - cam.cx) / cam.fx, (vv - cam.cy) / cam.fy] : undefined);
  const pr =
    o.project ?? (cam ? (p: Vec3): [number, number] => [cam.cx + (cam.fx * p[0]) / p[2], cam.cy + (cam.fy * p[1]) / p[2]] : undefined);
  let poseIndex: number | undefined, poseResidualsPx: number[] | undefined;
  let pose = o.pose;
  if (o.poseCandidates && o.poseCandidates.length > 0 && un && pr) {
    const c = choosePoseByCode(geometry, o.poseCandidates, pr, un);
    poseIndex = c.index;
    poseResidualsPx = c.residualsPx;
    pose = o.poseCandidates[poseIndex];
  }
  const yawRad = pose && un ? codeYawInPlane(geometry, pose, un) : null;
  const out: DecodeResult = {
    id: hit.id,
    code: hit.canonical,
    rawCode: read,
    confidence,
    yawRad,
    imageYawRad,
    zeroPhasePx: [zu, zv],
    reason: 'ok',
    geometry,
  };
  if (poseIndex !== undefined) {
    out.poseIndex = poseIndex;
    out.poseResidualsPx = poseResidualsPx;
  }
  return out;
}

/** Unit direction (camera frame) from the centre of `pose` toward the code's zero phase: its pixel back-projected onto the plane. */
export function codeZeroDirection(g: CodeGeometry, pose: PlanePose, unproject: (u: number, v: number) => [number, number]): Vec3 | null {
  const P = pose.position,
    nn = pose.normal;
  const [rx, ry] = unproject(g.zeroPhasePx[0], g.zeroPhasePx[1]);
  const den = nn[0] * rx + nn[1] * ry + nn[2];
  if (!(Math.abs(den) >= 1e-12)) return null;
  const t = (nn[0] * P[0] + nn[1] * P[1] + nn[2] * P[2]) / den;
  const d: Vec3 = [t * rx - P[0], t * ry - P[1], t - P[2]],
    l = Math.hypot(d[0], d[1], d[2]);
  return l > 0 ? [d[0] / l, d[1] / l, d[2] / l] : null;
}

/** Yaw of the code's zero phase in the plane of `pose` (frame as planeYaw / TruthMarker.yawRad), rad; null when the ray misses the plane. */
export function codeYawInPlane(g: CodeGeometry, pose: PlanePose, unproject: (u: number, v: number) => [number, number]): number | null {
  const d = codeZeroDirection(g, pose, unproject);
  return d ? planeYaw(d, pose.normal) : null;
}

/**
 * RMS misfit, px at the band's mid radius, between the measured transitions and where each candidate pose puts the
 * band's segment boundaries (anchored at the zero phase, common rotation removed); Infinity with < 4 transitions.
 */
export function codePoseResiduals(
  g: CodeGeometry,
  candidates: PlanePose[],
  project: (p: Vec3) => [number, number],
  unproject: (u: number, v: number) => [number, number],
): number[] {
  const segs = 2 * g.bits,
    dSeg = Math.PI / g.bits,
    ca = Math.cos(g.angle),
    sa = Math.sin(g.angle),
    rMid = Math.sqrt(g.A * g.B);
  const nT = g.transitionK.length;
  return candidates.map((cand) => {
    const e0 = codeZeroDirection(g, cand, unproject);
    if (!e0 || nT < 4) return Infinity;
    const nn = cand.normal,
      P = cand.position;
    // e1 = n × e0: the plane's direction of increasing code angle (toward the plane's +y)
    const e1: Vec3 = [-(nn[1] * e0[2] - nn[2] * e0[1]), -(nn[2] * e0[0] - nn[0] * e0[2]), -(nn[0] * e0[1] - nn[1] * e0[0])];
    let sum = 0,
      sum2 = 0;
    for (let i = 0; i < nT; i++) {
      const th = (g.transitionK[i] % segs) * dSeg,
        c = Math.cos(th) * g.midM,
        sn = Math.sin(th) * g.midM;
      const [pu, pv] = project([P[0] + c * e0[0] + sn * e1[0], P[1] + c * e0[1] + sn * e1[1], P[2] + c * e0[2] + sn * e1[2]]);
      const du = pu - g.cx,
        dv = pv - g.cy;
      const tp = Math.atan2((-sa * du + ca * dv) / g.B, (ca * du + sa * dv) / g.A);
      const r = ((((tp - g.transitionT[i] + 3 * Math.PI) % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI)) - Math.PI;
      sum += r;
      sum2 += r * r;
    }
    const mean = sum / nT;
    return Math.sqrt(Math.max(0, sum2 / nT - mean * mean)) * rMid;
  });
}

/**
 * The pose solution the code's transitions agree with: candidate i replaces the current choice when its residual is
 * below `margin` × the current one's (so index 0 — e.g. ellipseToPose's own choice — wins ties). Needs ≥ 4 transitions.
 */
export function choosePoseByCode(
  g: CodeGeometry,
  candidates: PlanePose[],
  project: (p: Vec3) => [number, number],
  unproject: (u: number, v: number) => [number, number],
  margin = 0.95,
): { index: number; residualsPx: number[] } {
  if (!(margin > 0 && margin <= 1)) throw new Error(`margin: expected a number in (0, 1], got ${margin}`);
  const residualsPx = codePoseResiduals(g, candidates, project, unproject);
  let index = 0;
  for (let i = 1; i < residualsPx.length; i++) if (residualsPx[i] < margin * residualsPx[index]) index = i;
  return { index, residualsPx };
}
