// Text-like stroke glyphs in letter units (height 1, y down, origin at the letter-box centre).
export type Primitive =
  | { t: 'seg'; x0: number; y0: number; x1: number; y1: number }
  | { t: 'arc'; cx: number; cy: number; rx: number; ry: number; from: number; to: number }; // angles (rad) of the parametric angle, from < to

const FULL = [-Math.PI, Math.PI] as const;
const deg = Math.PI / 180;

export const GLYPHS: Record<string, Primitive[]> = {
  O: [{ t: 'arc', cx: 0, cy: 0, rx: 0.32, ry: 0.45, from: FULL[0], to: FULL[1] }],
  '0': [{ t: 'arc', cx: 0, cy: 0, rx: 0.24, ry: 0.45, from: FULL[0], to: FULL[1] }],
  o: [{ t: 'arc', cx: 0, cy: 0.18, rx: 0.25, ry: 0.27, from: FULL[0], to: FULL[1] }],
  C: [{ t: 'arc', cx: 0, cy: 0, rx: 0.32, ry: 0.45, from: 45 * deg, to: 315 * deg }],
  D: [
    { t: 'seg', x0: -0.28, y0: -0.45, x1: -0.28, y1: 0.45 },
    { t: 'arc', cx: -0.28, cy: 0, rx: 0.56, ry: 0.45, from: -90 * deg, to: 90 * deg },
  ],
  e: [
    { t: 'arc', cx: 0, cy: 0.18, rx: 0.25, ry: 0.27, from: 40 * deg, to: 360 * deg },
    { t: 'seg', x0: -0.25, y0: 0.18, x1: 0.25, y1: 0.18 },
  ],
  '8': [
    { t: 'arc', cx: 0, cy: -0.22, rx: 0.2, ry: 0.22, from: FULL[0], to: FULL[1] },
    { t: 'arc', cx: 0, cy: 0.22, rx: 0.25, ry: 0.23, from: FULL[0], to: FULL[1] },
  ],
  '|': [{ t: 'seg', x0: 0, y0: -0.45, x1: 0, y1: 0.45 }],
  '-': [{ t: 'seg', x0: -0.25, y0: 0, x1: 0.25, y1: 0 }],
  '/': [{ t: 'seg', x0: -0.25, y0: 0.45, x1: 0.25, y1: -0.45 }],
  ' ': [],
};

/** Horizontal advance per letter, in letter heights. */
export const GLYPH_ADVANCE = 0.8;

function segDist(px: number, py: number, x0: number, y0: number, x1: number, y1: number): number {
  const dx = x1 - x0,
    dy = y1 - y0;
  const l2 = dx * dx + dy * dy;
  let t = l2 > 0 ? ((px - x0) * dx + (py - y0) * dy) / l2 : 0;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  const ex = px - x0 - t * dx,
    ey = py - y0 - t * dy;
  return Math.sqrt(ex * ex + ey * ey);
}

function primitiveBox(p: Primitive): [number, number, number, number] {
  return p.t === 'seg'
    ? [Math.min(p.x0, p.x1), Math.min(p.y0, p.y1), Math.max(p.x0, p.x1), Math.max(p.y0, p.y1)]
    : [p.cx - p.rx, p.cy - p.ry, p.cx + p.rx, p.cy + p.ry];
}
const BOXES = new Map<Primitive, [number, number, number, number]>();
for (const prims of Object.values(GLYPHS)) for (const p of prims) BOXES.set(p, primitiveBox(p));

/** True if (x, y) (letter units) lies within `halfStroke` of a glyph's centre-lines (ellipse distance is first-order approximate). */
export function glyphInk(prims: Primitive[], x: number, y: number, halfStroke: number): boolean {
  for (const p of prims) {
    const bb = BOXES.get(p)!;
    if (x < bb[0] - halfStroke || x > bb[2] + halfStroke || y < bb[1] - halfStroke || y > bb[3] + halfStroke) continue;
    let d: number;
    if (p.t === 'seg') d = segDist(x, y, p.x0, p.y0, p.x1, p.y1);
    else {
      const qx = (x - p.cx) / p.rx,
        qy = (y - p.cy) / p.ry;
      const q = Math.sqrt(qx * qx + qy * qy);
      const gx = (x - p.cx) / (p.rx * p.rx),
        gy = (y - p.cy) / (p.ry * p.ry);
      const gl = q > 1e-9 ? Math.sqrt(gx * gx + gy * gy) / q : 1 / Math.min(p.rx, p.ry);
      d = Math.abs(q - 1) / gl;
      if (d > halfStroke * 1.5) continue; // far from the full ellipse, hence from the arc
      if (p.to - p.from < 2 * Math.PI - 1e-9) {
        let th = Math.atan2(qy, qx);
        if (th < p.from) th += 2 * Math.PI;
        if (!(th >= p.from && th <= p.to)) {
          const ax = x - p.cx - p.rx * Math.cos(p.from),
            ay = y - p.cy - p.ry * Math.sin(p.from);
          const bx = x - p.cx - p.rx * Math.cos(p.to),
            by = y - p.cy - p.ry * Math.sin(p.to);
          d = Math.sqrt(Math.min(ax * ax + ay * ay, bx * bx + by * by));
        }
      }
    }
    if (d <= halfStroke) return true;
  }
  return false;
}
