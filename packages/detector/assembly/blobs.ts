// Blobs (calibration-grid dots): dark segments from the threshold map or one global threshold, each refined
// by rays and an ellipse fit when it is large enough, as blob records.

import {
  B_A, B_ANGLE, B_B, B_BBOX_X0, B_BBOX_X1, B_BBOX_Y0, B_BBOX_Y1, B_CX, B_CY, B_MEAN, B_PIXELS, B_REFINED, B_THRESHOLD,
  P_MIN_CONTRAST,
} from '../src/layout';
import { BW, H, S_COS, S_EV, S_EX, S_EY, S_SIN, W, blobAdded, blobAt, blobCap, blobCount, bp, lab, labelBase, lumaP, par, pix, sf, ssf, takeLabel } from './memory';
import { classifyByMap, fSI, fSx, fSxx, fSxy, fSy, fSyy, fX0, fX1, fY0, fY1, fill } from './fill';
import { eA, eAng, eB, eCx, eCy, eInl, eRms, fitEllipse, mA, mAng, mB, mCx, mCy, momentsEllipse } from './ellipse';
import { ensureRays, rayEllipseCS, sample } from './rays';
import { crossR, findCrossing } from './profiles';

/** Refines a dark blob's boundary by rays + ellipse fit; returns true and sets eCx.. on success. */
function refineBlob(cx: f64, cy: f64, a: f64, b: f64, ang: f64): bool {
  const n = 48;
  ensureRays(n);
  const minC = par(P_MIN_CONTRAST) * 0.5;
  const ac = Math.cos(ang), as = Math.sin(ang);
  let cnt = 0;
  for (let k = 0; k < n; k++) {
    const dx = sf(S_COS, k);
    const dy = sf(S_SIN, k);
    ssf(S_EV, k, 0);
    const re = rayEllipseCS(cx, cy, dx, dy, cx, cy, a, b, ac, as);
    if (re <= 0) continue;
    const inside = 0.5 * (sample(cx + dx * re * 0.2, cy + dy * re * 0.2) + sample(cx + dx * re * 0.4, cy + dy * re * 0.4));
    const po = Math.max(2.0, 0.5 * re);
    const o1 = sample(cx + dx * (re + po), cy + dy * (re + po));
    const o2 = sample(cx + dx * (re + po + 0.5), cy + dy * (re + po + 0.5));
    if (o1 < 0 || o2 < 0 || inside < 0) continue;
    const outside = 0.5 * (o1 + o2);
    if (outside - inside < minC) continue;
    if (!findCrossing(cx, cy, dx, dy, re * 0.5, re + po, 0.5 * (inside + outside), true, re)) continue;
    ssf(S_EX, k, cx + dx * crossR);
    ssf(S_EY, k, cy + dy * crossR);
    ssf(S_EV, k, 1);
    cnt++;
  }
  if (cnt < 24) return false;
  if (!fitEllipse(n, 0.3)) return false;
  if (eInl < 30) return false;
  const r = Math.sqrt(eA * eB);
  if (eRms > 0.1 * r + 0.3) return false;
  return true;
}

/** Fills the dark segment at (sx, sy) with threshold thr and, if its size is in [minPix, maxPix], appends a blob record. */
function tryBlob(sx: i32, sy: i32, thr: i32, minPix: i32, maxPix: i32): void {
  const label = takeLabel();
  const n = fill(sx, sy, thr, true, label, sx, sy, 0, 0, W - 1, H - 1, false, 0x7fffffff);
  if (n < minPix || n > maxPix) return;
  if (blobCount >= blobCap) return;
  momentsEllipse(<f64>n, <f64>fSx, <f64>fSy, <f64>fSxx, <f64>fSyy, <f64>fSxy, <f64>sx, <f64>sy);
  const x0 = fX0, y0 = fY0, x1 = fX1, y1 = fY1;
  const mean = <f64>fSI / <f64>n;
  if (<f64>thr - mean < 0.5 * par(P_MIN_CONTRAST)) return; // noise cluster in a flat region
  let cx = mCx, cy = mCy, a = mA, b = mB, ang = mAng;
  let refined: f64 = 0;
  if (n >= 12 && mB > 1.5 && refineBlob(mCx, mCy, mA, mB, mAng)) {
    cx = eCx;
    cy = eCy;
    a = eA;
    b = eB;
    ang = eAng;
    refined = 1;
  }
  const p = blobAt(blobCount);
  store<f64>(p, cx, B_CX << 3);
  store<f64>(p, cy, B_CY << 3);
  store<f64>(p, <f64>n, B_PIXELS << 3);
  store<f64>(p, a, B_A << 3);
  store<f64>(p, b, B_B << 3);
  store<f64>(p, ang, B_ANGLE << 3);
  store<f64>(p, mean, B_MEAN << 3);
  store<f64>(p, <f64>x0, B_BBOX_X0 << 3);
  store<f64>(p, <f64>y0, B_BBOX_Y0 << 3);
  store<f64>(p, <f64>x1, B_BBOX_X1 << 3);
  store<f64>(p, <f64>y1, B_BBOX_Y1 << 3);
  store<f64>(p, refined, B_REFINED << 3);
  store<f64>(p, <f64>thr, B_THRESHOLD << 3);
  blobAdded();
}

/** Finds dark blobs: local threshold map when thr < 0 (blockStats must have run), else the global threshold. */
export function scanBlobs(thr: i32, minPix: i32, maxPix: i32): i32 {
  classifyByMap(thr < 0);
  const minC = <i32>par(P_MIN_CONTRAST);
  const fullBW = W >> 4;
  for (let y = 0; y < H; y++) {
    const by = y >> 4;
    const row = y * W;
    for (let bx = 0; bx < BW; bx++) {
      let t = thr;
      if (thr < 0) {
        const b = by * BW + bx;
        if (<i32>load<u8>(bp(5, b)) < minC) continue;
        t = <i32>load<u8>(bp(4, b));
      }
      const x0 = bx << 4;
      let m: i32;
      if (bx < fullBW) {
        m = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + x0)), i8x16.splat(<i8>t)));
      } else {
        m = 0;
        for (let x = x0; x < W; x++) if (pix(row + x) < t) m |= 1 << (x - x0);
      }
      while (m != 0) {
        const i = ctz(m);
        m &= m - 1;
        const x = x0 + i;
        if (lab(row + x) >= labelBase) continue;
        tryBlob(x, y, t, minPix, maxPix);
        if (blobCount >= blobCap) return blobCount;
      }
    }
  }
  return blobCount;
}
