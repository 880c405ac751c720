import type { RoundelCode, ScenePlanar, Vec3 } from './types.ts';
import { GLYPHS, GLYPH_ADVANCE, glyphInk } from './glyphs.ts';

/** Returns the reflectance (grey level) at plane coordinates (x, y) in metres, or -1 where the object is transparent. */
export type PatternFn = (x: number, y: number) => number;

/** An object ready for ray casting: plane frame, extent and pattern. */
export interface PreparedObject {
  index: number;
  kind: ScenePlanar['kind'];
  c: Vec3;
  ex: Vec3;
  ey: Vec3;
  n: Vec3;
  /** n·c, ex·c, ey·c */
  nc: number;
  exc: number;
  eyc: number;
  /** Half extents of the object's rectangle in plane coordinates, m (the pattern is -1 outside). */
  halfW: number;
  halfH: number;
  /** Smallest pattern feature (stroke, gap, dot), m: decides whether pixels may skip supersampling. */
  featureM: number;
  /** Sharp pattern corners in plane coordinates (m): pixels around them are always supersampled. */
  vertices: [number, number][];
  pattern: PatternFn;
}

export const DEFAULT_INNER_DIAMETER_M = 0.05;
export const DEFAULT_OUTER_DIAMETER_M = 0.122;

const KINDS = new Set(['roundel', 'ring', 'disc', 'holedSquare', 'strokes', 'circleGrid', 'occluder', 'paper', 'checker']);

function positive(name: string, v: number | undefined, dflt: number, index: number, allowZero = false): number {
  const x = v ?? dflt;
  if (typeof x !== 'number' || !Number.isFinite(x) || x < 0 || (!allowZero && x === 0)) {
    throw new Error(`objects[${index}].${name}: expected a ${allowZero ? 'non-negative' : 'positive'} number (m), got ${String(v)}`);
  }
  return x;
}

function greyOf(name: string, v: number | undefined, dflt: number, index: number): number {
  const x = v ?? dflt;
  if (typeof x !== 'number' || !Number.isFinite(x) || x < 0 || x > 255)
    throw new Error(`objects[${index}].${name}: expected a grey level in 0..255, got ${String(v)}`);
  return x;
}

/** Checks R is a 9-element rotation matrix (orthonormal within 1e-5, det +1). */
function checkRotation(R: number[], index: number): void {
  if (!Array.isArray(R) || R.length !== 9 || !R.every(Number.isFinite))
    throw new Error(`objects[${index}].R: expected 9 finite numbers (3x3 row-major rotation)`);
  for (let a = 0; a < 3; a++)
    for (let b = 0; b < 3; b++) {
      const dot = R[a] * R[b] + R[3 + a] * R[3 + b] + R[6 + a] * R[6 + b];
      if (Math.abs(dot - (a === b ? 1 : 0)) > 1e-5)
        throw new Error(`objects[${index}].R: columns must be orthonormal (column ${a}·column ${b} = ${dot.toFixed(6)})`);
    }
  const det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (det < 0) throw new Error(`objects[${index}].R: must be a rotation (det +1), got det ${det.toFixed(3)}`);
}

/** Dot centres of an OpenCV asymmetric circles grid, in plane coordinates centred on the grid's bounding box. */
export function circleGridLayout(
  rows: number,
  cols: number,
  s: number,
): { local: [number, number][]; object: [number, number][]; ox: number; oy: number } {
  const ox = ((2 * (cols - 1) + (rows > 1 ? 1 : 0)) * s) / 2,
    oy = ((rows - 1) * s) / 2;
  const local: [number, number][] = [],
    object: [number, number][] = [];
  for (let i = 0; i < rows; i++)
    for (let j = 0; j < cols; j++) {
      const x = (2 * j + (i % 2)) * s,
        y = i * s;
      object.push([x, y]);
      local.push([x - ox, y - oy]);
    }
  return { local, object, ox, oy };
}

/** Canonical (minimal) rotation of an n-bit code and the rotation r giving it: result bit j = value bit (j + r) mod n. */
export function canonicalRotation(value: number, bits: number): { canonical: number; rotation: number } {
  const mask = (1 << bits) - 1;
  let best = Infinity,
    rotation = 0;
  for (let r = 0; r < bits; r++) {
    const v = r === 0 ? value : ((value >>> r) | (value << (bits - r))) & mask;
    if (v < best) {
      best = v;
      rotation = r;
    }
  }
  return { canonical: best, rotation };
}

/** Validated code of a coded roundel: band radii, the white-segment test and the segment corners. */
export function prepareCode(
  code: RoundelCode,
  ri: number,
  ro: number,
  index: number,
): {
  bits: number;
  value: number;
  phaseRad: number;
  bandInnerM: number;
  bandOuterM: number;
  featureM: number;
  vertices: [number, number][];
  white: (x: number, y: number, r2: number) => boolean;
} {
  if (code === null || typeof code !== 'object') throw new Error(`objects[${index}].code: expected { bits, value, ... }`);
  const bits = code.bits;
  if (!Number.isInteger(bits) || bits < 3 || bits > 16)
    throw new Error(`objects[${index}].code.bits: expected an integer in 3..16, got ${String(bits)}`);
  const value = code.value;
  if (!Number.isInteger(value) || value < 0 || value >= 1 << bits)
    throw new Error(`objects[${index}].code.value: expected an integer in 0..${(1 << bits) - 1}, got ${String(value)}`);
  const phaseRad = code.phaseRad ?? 0;
  if (!Number.isFinite(phaseRad))
    throw new Error(`objects[${index}].code.phaseRad: expected a finite angle (rad), got ${String(code.phaseRad)}`);
  const w = ro - ri;
  const b0 = code.bandInnerM ?? ri + 0.44 * w,
    b1 = code.bandOuterM ?? ri + 0.56 * w;
  if (!(b0 >= ri && b0 < b1 && b1 <= ro))
    throw new Error(
      `objects[${index}].code.bandInnerM/bandOuterM: expected ${ri} <= bandInnerM < bandOuterM <= ${ro} (m), got ${b0}, ${b1}`,
    );
  const segs = 2 * bits,
    segAngle = (2 * Math.PI) / segs;
  const white = new Uint8Array(segs);
  for (let k = 0; k < bits; k++) {
    const b = (value >>> k) & 1;
    white[2 * k] = 1 - b;
    white[2 * k + 1] = b;
  }
  const vertices: [number, number][] = [];
  for (let s = 0; s < segs; s++) {
    const a = phaseRad + s * segAngle;
    vertices.push([b0 * Math.cos(a), b0 * Math.sin(a)], [b1 * Math.cos(a), b1 * Math.sin(a)]);
  }
  const b02 = b0 * b0,
    b12 = b1 * b1,
    twoPi = 2 * Math.PI;
  return {
    bits,
    value,
    phaseRad,
    bandInnerM: b0,
    bandOuterM: b1,
    vertices,
    featureM: Math.min(b1 - b0, b0 * segAngle, Math.max(b0 - ri, 1e-9), Math.max(ro - b1, 1e-9)),
    white: (x, y, r2) => {
      if (r2 < b02 || r2 > b12) return false;
      let t = (Math.atan2(y, x) - phaseRad) % twoPi;
      if (t < 0) t += twoPi;
      const s = Math.min(segs - 1, Math.floor(t / segAngle));
      return white[s] === 1;
    },
  };
}

export function prepareObject(o: ScenePlanar, index: number, inkDefault: number, paperDefault: number): PreparedObject {
  if (o === null || typeof o !== 'object' || !KINDS.has(o.kind)) {
    throw new Error(`objects[${index}].kind: expected one of ${[...KINDS].join(', ')}, got ${String(o?.kind)}`);
  }
  if (!Array.isArray(o.position) || o.position.length !== 3 || !o.position.every(Number.isFinite)) {
    throw new Error(`objects[${index}].position: expected [x, y, z] in metres (camera frame)`);
  }
  checkRotation(o.R, index);
  const ink = greyOf('ink', o.ink, inkDefault, index);
  const paper = greyOf('paper', o.paper, paperDefault, index);
  const R = o.R;
  const c: Vec3 = [o.position[0], o.position[1], o.position[2]];
  const ex: Vec3 = [R[0], R[3], R[6]],
    ey: Vec3 = [R[1], R[4], R[7]],
    n: Vec3 = [R[2], R[5], R[8]];
  let halfW: number, halfH: number, pattern: PatternFn, featureM: number;
  const vertices: [number, number][] = [];
  const rect = (hx: number, hy: number): void => {
    if (hx > 0 && hy > 0) vertices.push([-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]);
  };

  switch (o.kind) {
    case 'roundel':
    case 'ring': {
      const isRoundel = o.kind === 'roundel';
      const outer = positive('outerDiameterM', o.outerDiameterM, isRoundel ? DEFAULT_OUTER_DIAMETER_M : 0.08, index);
      const inner = positive('innerDiameterM', o.innerDiameterM, isRoundel ? DEFAULT_INNER_DIAMETER_M : outer * 0.6, index, true);
      if (inner >= outer) throw new Error(`objects[${index}].innerDiameterM: must be < outerDiameterM (${outer}), got ${inner}`);
      const paperM = positive('paperM', o.paperM, isRoundel ? 1.3 * outer : 0, index, true);
      if (paperM > 0 && paperM < outer)
        throw new Error(`objects[${index}].paperM: must be 0 or >= outerDiameterM (${outer}), got ${paperM}`);
      const ro2 = (outer / 2) ** 2,
        ri2 = (inner / 2) ** 2,
        hp = paperM / 2;
      const bend = o.bendRadiusM === undefined ? 0 : positive('bendRadiusM', o.bendRadiusM, 0, index);
      if (bend > 0 && bend < (paperM > 0 ? hp : outer / 2)) {
        throw new Error(
          `objects[${index}].bendRadiusM: must be at least half the print's width (${paperM > 0 ? hp : outer / 2} m), got ${bend}`,
        );
      }
      halfW = halfH = paperM > 0 ? hp : outer / 2;
      featureM = Math.min((outer - inner) / 2, inner > 0 ? inner : Infinity, paperM > 0 ? Math.max((paperM - outer) / 2, 1e-9) : Infinity);
      rect(hp, hp);
      if (isRoundel && o.code !== undefined) {
        const cd = prepareCode(o.code, inner / 2, outer / 2, index);
        featureM = Math.min(featureM, cd.featureM);
        vertices.push(...cd.vertices);
        const inBand = cd.white;
        pattern = (x, y) => {
          if (paperM > 0 && (x > hp || x < -hp || y > hp || y < -hp)) return -1;
          const r2 = x * x + y * y;
          if (r2 > ro2) return paperM > 0 ? paper : -1;
          return r2 >= ri2 && !inBand(x, y, r2) ? ink : paper;
        };
      } else
        pattern =
          paperM > 0
            ? (x, y) => {
                if (x > hp || x < -hp || y > hp || y < -hp) return -1;
                const r2 = x * x + y * y;
                return r2 <= ro2 && r2 >= ri2 ? ink : paper;
              }
            : (x, y) => {
                const r2 = x * x + y * y;
                return r2 > ro2 ? -1 : r2 >= ri2 ? ink : paper;
              };
      if (bend > 0) {
        // the print's coordinate across the bend from the plane's: s = r asin(x / r); beyond the cylinder's side nothing
        const flat = pattern;
        pattern = (x, y) => (Math.abs(x) >= bend ? -1 : flat(bend * Math.asin(x / bend), y));
      }
      break;
    }
    case 'disc': {
      const d = positive('outerDiameterM', o.outerDiameterM, 0.05, index);
      const paperM = positive('paperM', o.paperM, 0, index, true);
      const r2max = (d / 2) ** 2,
        hp = paperM / 2;
      halfW = halfH = Math.max(d / 2, hp);
      featureM = Math.min(d, paperM > 0 ? Math.max((paperM - d) / 2, 1e-9) : Infinity);
      rect(hp, hp);
      pattern = (x, y) => {
        if (x * x + y * y <= r2max) return ink;
        return paperM > 0 && Math.abs(x) <= hp && Math.abs(y) <= hp ? paper : -1;
      };
      break;
    }
    case 'holedSquare': {
      const side = positive('sideM', o.sideM, 0.1, index);
      const hole = positive('holeSizeM', o.holeSizeM, side * 0.5, index);
      if (hole >= side) throw new Error(`objects[${index}].holeSizeM: must be < sideM (${side}), got ${hole}`);
      const paperM = positive('paperM', o.paperM, 0, index, true);
      const round = (o.holeShape ?? 'round') === 'round';
      if (o.holeShape !== undefined && o.holeShape !== 'round' && o.holeShape !== 'square')
        throw new Error(`objects[${index}].holeShape: expected 'round' or 'square'`);
      const hs = side / 2,
        hh = hole / 2,
        hh2 = hh * hh,
        hp = paperM / 2;
      halfW = halfH = Math.max(hs, hp);
      featureM = Math.min(hole, (side - hole) / 2, paperM > 0 ? Math.max((paperM - side) / 2, 1e-9) : Infinity);
      rect(hs, hs);
      rect(hp, hp);
      if (!round) rect(hh, hh);
      pattern = (x, y) => {
        const ax = Math.abs(x),
          ay = Math.abs(y);
        if (ax <= hs && ay <= hs) {
          const inHole = round ? x * x + y * y <= hh2 : ax <= hh && ay <= hh;
          return inHole ? paper : ink;
        }
        return paperM > 0 && ax <= hp && ay <= hp ? paper : -1;
      };
      break;
    }
    case 'strokes': {
      const text = o.text ?? 'OCDeo80';
      for (const ch of text)
        if (!(ch in GLYPHS))
          throw new Error(`objects[${index}].text: unsupported character '${ch}' (allowed: ${Object.keys(GLYPHS).join('')})`);
      if (text.length === 0) throw new Error(`objects[${index}].text: must not be empty`);
      const h = positive('letterHeightM', o.letterHeightM, 0.04, index);
      const sw = positive('strokeWidthM', o.strokeWidthM, 0.15 * h, index);
      const margin = positive('paperM', o.paperM, 0.5 * h, index, true);
      const glyphs = [...text].map((ch) => GLYPHS[ch]);
      const adv = GLYPH_ADVANCE * h;
      const textW = glyphs.length * adv;
      halfW = textW / 2 + sw + margin;
      halfH = h / 2 + sw + margin;
      featureM = Math.min(sw, 0.08 * h);
      if (margin > 0) rect(halfW, halfH);
      const hw = halfW,
        hh = halfH,
        halfStroke = sw / 2 / h,
        x0 = -textW / 2;
      pattern = (x, y) => {
        if (Math.abs(x) > hw || Math.abs(y) > hh) return -1;
        const k = Math.floor((x - x0) / adv);
        for (let q = k - 1; q <= k + 1; q++) {
          if (q < 0 || q >= glyphs.length) continue;
          const lx = (x - (x0 + (q + 0.5) * adv)) / h,
            ly = y / h;
          if (glyphInk(glyphs[q], lx, ly, halfStroke)) return ink;
        }
        return margin > 0 ? paper : -1;
      };
      break;
    }
    case 'circleGrid': {
      const rows = o.rows ?? 4,
        cols = o.cols ?? 11;
      if (!Number.isInteger(rows) || rows < 1 || rows > 100)
        throw new Error(`objects[${index}].rows: expected an integer in 1..100, got ${rows}`);
      if (!Number.isInteger(cols) || cols < 1 || cols > 100)
        throw new Error(`objects[${index}].cols: expected an integer in 1..100, got ${cols}`);
      const s = positive('spacingM', o.spacingM, 0.02, index);
      const dd = positive('dotDiameterM', o.dotDiameterM, 0.5 * s, index);
      if (dd >= Math.SQRT2 * s)
        throw new Error(`objects[${index}].dotDiameterM: must be < 1.41 x spacingM (${(Math.SQRT2 * s).toFixed(4)}), got ${dd}`);
      const margin = positive('marginM', o.marginM, s, index, true);
      const { ox, oy } = circleGridLayout(rows, cols, s);
      halfW = ox + dd / 2 + margin;
      halfH = oy + dd / 2 + margin;
      featureM = Math.min(dd, Math.SQRT2 * s - dd, margin > 0 ? margin : Infinity);
      rect(halfW, halfH);
      const hw = halfW,
        hh = halfH,
        rd2 = (dd / 2) ** 2;
      pattern = (x, y) => {
        if (Math.abs(x) > hw || Math.abs(y) > hh) return -1;
        const gx = x + ox,
          gy = y + oy;
        const i0 = Math.round(gy / s);
        for (let i = i0 - 1; i <= i0 + 1; i++) {
          if (i < 0 || i >= rows) continue;
          const j = Math.round((gx - (i % 2) * s) / (2 * s));
          if (j < 0 || j >= cols) continue;
          const dx = gx - (2 * j + (i % 2)) * s,
            dy = gy - i * s;
          if (dx * dx + dy * dy <= rd2) return ink;
        }
        return paper;
      };
      break;
    }
    case 'occluder':
    case 'paper':
    case 'checker': {
      const w = positive('widthM', o.widthM, 0.1, index),
        hgt = positive('heightM', o.heightM, 0.1, index);
      halfW = w / 2;
      halfH = hgt / 2;
      featureM = Math.min(w, hgt, o.kind === 'checker' ? (o.squareM ?? 0.02) : Infinity);
      rect(halfW, halfH);
      const hw = halfW,
        hh = halfH;
      if (o.kind === 'checker') {
        const sq = positive('squareM', o.squareM, 0.02, index);
        for (let gx = -hw; gx <= hw + 1e-12; gx += sq)
          for (let gy = -hh; gy <= hh + 1e-12; gy += sq) if (vertices.length < 4096) vertices.push([gx, gy]);
        pattern = (x, y) => {
          if (Math.abs(x) > hw || Math.abs(y) > hh) return -1;
          return (Math.floor((x + hw) / sq) + Math.floor((y + hh) / sq)) % 2 === 0 ? ink : paper;
        };
      } else {
        const g = greyOf('grey', o.grey, o.kind === 'occluder' ? 70 : paper, index);
        pattern = (x, y) => (Math.abs(x) > hw || Math.abs(y) > hh ? -1 : g);
      }
      break;
    }
    default:
      throw new Error(`objects[${index}].kind: unsupported`);
  }
  return {
    index,
    kind: o.kind,
    c,
    ex,
    ey,
    n,
    nc: n[0] * c[0] + n[1] * c[1] + n[2] * c[2],
    exc: ex[0] * c[0] + ex[1] * c[1] + ex[2] * c[2],
    eyc: ey[0] * c[0] + ey[1] * c[1] + ey[2] * c[2],
    halfW,
    halfH,
    pattern,
    featureM,
    vertices,
  };
}

/** Camera-frame point of plane coordinates (x, y) of an object. */
export function planeToCamera(o: PreparedObject, x: number, y: number): Vec3 {
  return [o.c[0] + x * o.ex[0] + y * o.ey[0], o.c[1] + x * o.ex[1] + y * o.ey[1], o.c[2] + x * o.ex[2] + y * o.ey[2]];
}

/** Casts the ray (x, y, 1) against the listed objects; returns the nearest hit's grey value, or NaN if none. */
export function castRay(objs: PreparedObject[], x: number, y: number, maxT = Infinity): { value: number; t: number; index: number } {
  let bestT = maxT,
    value = NaN,
    index = -1;
  for (const o of objs) {
    const nd = o.n[0] * x + o.n[1] * y + o.n[2];
    if (nd === 0) continue;
    const t = o.nc / nd;
    if (!(t > 0) || t >= bestT) continue;
    const px = t * (o.ex[0] * x + o.ex[1] * y + o.ex[2]) - o.exc;
    const py = t * (o.ey[0] * x + o.ey[1] * y + o.ey[2]) - o.eyc;
    const v = o.pattern(px, py);
    if (v >= 0) {
      bestT = t;
      value = v;
      index = o.index;
    }
  }
  return { value, t: bestT, index };
}
