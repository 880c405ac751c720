// Tiny supersampled synthetic scene drawer for the detector's unit tests (no dependency on @roundel/scene).

/** Returns grey 0..255 at image point (x, y), or -1 where the object is transparent. */
export type Shader = (x: number, y: number) => number;

export interface Shape {
  shade: Shader;
  /** Pixel bounding box the shape can touch. */
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

/** Affine map from object plane (metres or px) to image: q = c + M p, M = [m00 m01; m10 m11]. */
export interface Affine {
  cx: number;
  cy: number;
  m00: number;
  m01: number;
  m10: number;
  m11: number;
}

/** Affine of a circle of radius 1 seen with in-plane rotation, tilt about an axis, and scale px per unit. */
export function affine(cx: number, cy: number, scale: number, tiltRad = 0, axisRad = 0): Affine {
  // compress along direction axisRad by cos(tilt)
  const c = Math.cos(axisRad),
    s = Math.sin(axisRad),
    k = Math.cos(tiltRad);
  // M = R diag(1, k) R^T * scale ... rotated so the short axis is along axisRad + 90deg
  const m00 = scale * (c * c + k * s * s);
  const m01 = scale * (c * s - k * c * s);
  const m11 = scale * (s * s + k * c * c);
  return { cx, cy, m00, m01, m10: m01, m11 };
}

function inverse(a: Affine): (x: number, y: number) => [number, number] {
  const det = a.m00 * a.m11 - a.m01 * a.m10;
  const i00 = a.m11 / det,
    i01 = -a.m01 / det,
    i10 = -a.m10 / det,
    i11 = a.m00 / det;
  return (x, y) => {
    const dx = x - a.cx,
      dy = y - a.cy;
    return [i00 * dx + i01 * dy, i10 * dx + i11 * dy];
  };
}

function boxOf(a: Affine, extent: number): { x0: number; y0: number; x1: number; y1: number } {
  const ex = extent * (Math.abs(a.m00) + Math.abs(a.m01)),
    ey = extent * (Math.abs(a.m10) + Math.abs(a.m11));
  return { x0: Math.floor(a.cx - ex - 2), y0: Math.floor(a.cy - ey - 2), x1: Math.ceil(a.cx + ex + 2), y1: Math.ceil(a.cy + ey + 2) };
}

/** Black annulus (outer radius 1, inner radius `ratio`) on a white paper square of half-side `paper` (0 = none). */
export function ring(a: Affine, ratio: number, opts: { ink?: number; white?: number; paper?: number } = {}): Shape {
  const ink = opts.ink ?? 30,
    white = opts.white ?? 230,
    paper = opts.paper ?? (0.65 / 0.5) * 1;
  const inv = inverse(a);
  return {
    ...boxOf(a, Math.max(1, paper) * 1.5),
    shade: (x, y) => {
      const [u, v] = inv(x, y);
      const r2 = u * u + v * v;
      if (r2 < ratio * ratio) return white;
      if (r2 < 1) return ink;
      if (paper > 0 && Math.abs(u) < paper && Math.abs(v) < paper) return white;
      return -1;
    },
  };
}

/** Filled black disc of radius 1. */
export function disc(a: Affine, ink = 30): Shape {
  const inv = inverse(a);
  return {
    ...boxOf(a, 1),
    shade: (x, y) => {
      const [u, v] = inv(x, y);
      return u * u + v * v < 1 ? ink : -1;
    },
  };
}

/** Black square of half-side 1 with a white hole (round or square) of half-size `hole`. */
export function holedSquare(a: Affine, hole: number, round: boolean, ink = 30, white = 230): Shape {
  const inv = inverse(a);
  return {
    ...boxOf(a, 1.5),
    shade: (x, y) => {
      const [u, v] = inv(x, y);
      if (Math.abs(u) > 1 || Math.abs(v) > 1) return -1;
      const inHole = round ? u * u + v * v < hole * hole : Math.abs(u) < hole && Math.abs(v) < hole;
      return inHole ? white : ink;
    },
  };
}

/** Filled rectangle in image pixels. */
export function rect(x0: number, y0: number, x1: number, y1: number, grey: number): Shape {
  return {
    x0: Math.floor(x0) - 1,
    y0: Math.floor(y0) - 1,
    x1: Math.ceil(x1) + 1,
    y1: Math.ceil(y1) + 1,
    shade: (x, y) => (x >= x0 && x < x1 && y >= y0 && y < y1 ? grey : -1),
  };
}

/** Thick stroke segment (capsule) in image pixels. */
export function stroke(xa: number, ya: number, xb: number, yb: number, halfWidth: number, grey = 30): Shape {
  const dx = xb - xa,
    dy = yb - ya,
    l2 = dx * dx + dy * dy;
  return {
    x0: Math.floor(Math.min(xa, xb) - halfWidth - 2),
    y0: Math.floor(Math.min(ya, yb) - halfWidth - 2),
    x1: Math.ceil(Math.max(xa, xb) + halfWidth + 2),
    y1: Math.ceil(Math.max(ya, yb) + halfWidth + 2),
    shade: (x, y) => {
      const t = Math.max(0, Math.min(1, ((x - xa) * dx + (y - ya) * dy) / l2));
      const ex = x - xa - t * dx,
        ey = y - ya - t * dy;
      return ex * ex + ey * ey < halfWidth * halfWidth ? grey : -1;
    },
  };
}

/** Letter-like "O" / "o": constant-width stroke (half-width hw) along the ellipse of radii (rx, ry). */
export function letterO(cx: number, cy: number, rx: number, ry: number, hw: number, grey = 30): Shape {
  return {
    x0: Math.floor(cx - rx - hw - 2),
    y0: Math.floor(cy - ry - hw - 2),
    x1: Math.ceil(cx + rx + hw + 2),
    y1: Math.ceil(cy + ry + hw + 2),
    shade: (x, y) => {
      const u = (x - cx) / rx,
        v = (y - cy) / ry;
      const r = Math.sqrt(u * u + v * v) + 1e-12;
      const g = Math.hypot(u / rx, v / ry) / r; // |grad r|
      return Math.abs(r - 1) / g < hw ? grey : -1;
    },
  };
}

import { mulberry32 } from '@roundel/geometry';
export { mulberry32 };

export interface RenderOpts {
  background?: number;
  supersample?: number;
  blurSigma?: number;
  noiseSigma?: number;
  seed?: number;
  /** Multiplicative light field (x, y) -> gain, applied before noise. */
  light?: (x: number, y: number) => number;
  /** Contrast scale about 128 and offset, applied before noise. */
  contrast?: number;
  offset?: number;
}

/** Renders shapes (later ones on top) into a Float32 image, then blur, light, noise, quantize. */
export function render(width: number, height: number, shapes: Shape[], o: RenderOpts = {}): Uint8Array {
  const ss = o.supersample ?? 4;
  const img = new Float32Array(width * height).fill(o.background ?? 128);
  for (const sh of shapes) {
    const x0 = Math.max(0, sh.x0),
      y0 = Math.max(0, sh.y0),
      x1 = Math.min(width - 1, sh.x1),
      y1 = Math.min(height - 1, sh.y1);
    for (let y = y0; y <= y1; y++) {
      for (let x = x0; x <= x1; x++) {
        const bg = img[y * width + x];
        let sum = 0;
        for (let j = 0; j < ss; j++) {
          const yy = y - 0.5 + (j + 0.5) / ss;
          for (let i = 0; i < ss; i++) {
            const v = sh.shade(x - 0.5 + (i + 0.5) / ss, yy);
            sum += v < 0 ? bg : v;
          }
        }
        img[y * width + x] = sum / (ss * ss);
      }
    }
  }
  let out: Float32Array = img;
  if (o.blurSigma && o.blurSigma > 0) out = gaussianBlur(out, width, height, o.blurSigma);
  const rnd = mulberry32(o.seed ?? 1);
  const res = new Uint8Array(width * height);
  const c = o.contrast ?? 1,
    off = o.offset ?? 0;
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      let v = out[y * width + x];
      if (o.light) v *= o.light(x, y);
      v = (v - 128) * c + 128 + off;
      if (o.noiseSigma) v += o.noiseSigma * Math.sqrt(-2 * Math.log(rnd() + 1e-12)) * Math.cos(2 * Math.PI * rnd());
      res[y * width + x] = Math.max(0, Math.min(255, Math.round(v)));
    }
  }
  return res;
}

export function gaussianBlur(src: Float32Array, w: number, h: number, sigma: number): Float32Array {
  const r = Math.ceil(sigma * 4);
  const k = new Float32Array(2 * r + 1);
  let s = 0;
  for (let i = -r; i <= r; i++) {
    k[i + r] = Math.exp(-(i * i) / (2 * sigma * sigma));
    s += k[i + r];
  }
  for (let i = 0; i < k.length; i++) k[i] /= s;
  const tmp = new Float32Array(w * h),
    out = new Float32Array(w * h);
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      let a = 0;
      for (let i = -r; i <= r; i++) a += k[i + r] * src[y * w + Math.min(w - 1, Math.max(0, x + i))];
      tmp[y * w + x] = a;
    }
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      let a = 0;
      for (let i = -r; i <= r; i++) a += k[i + r] * tmp[Math.min(h - 1, Math.max(0, y + i)) * w + x];
      out[y * w + x] = a;
    }
  return out;
}

/** Semi-axes and angle of the image ellipse of the unit circle under affine a (a >= b). */
export function affineEllipse(a: Affine): { cx: number; cy: number; a: number; b: number; angle: number } {
  // M M^T eigen
  const p = a.m00 * a.m00 + a.m01 * a.m01,
    q = a.m00 * a.m10 + a.m01 * a.m11,
    r = a.m10 * a.m10 + a.m11 * a.m11;
  const tr = p + r,
    df = Math.sqrt((p - r) * (p - r) + 4 * q * q);
  let ang = 0.5 * Math.atan2(2 * q, p - r);
  if (ang <= -Math.PI / 2) ang += Math.PI;
  if (ang > Math.PI / 2) ang -= Math.PI;
  return { cx: a.cx, cy: a.cy, a: Math.sqrt(0.5 * (tr + df)), b: Math.sqrt(Math.max(0, 0.5 * (tr - df))), angle: ang };
}

export function median(xs: number[]): number {
  const s = [...xs].sort((x, y) => x - y);
  const n = s.length;
  return n === 0 ? NaN : n % 2 ? s[(n - 1) >> 1] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

export function quantile(xs: number[], q: number): number {
  const s = [...xs].sort((x, y) => x - y);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}
