// Floor polygons: overlap of two cameras' footprints, areas, centroids.
// floorFootprint and the default lens live in @roundel/geometry (the hub's Foxglove scene draws the same footprints).

/** Mean of the polygon's vertices. */
export function centroid(poly: [number, number][]): [number, number] {
  let x = 0,
    y = 0;
  for (const p of poly) {
    x += p[0];
    y += p[1];
  }
  return [x / poly.length, y / poly.length];
}

/** Twice the signed area of a polygon (positive when counter-clockwise in x right, y up). */
function signedArea2(poly: [number, number][]): number {
  let s = 0;
  for (let i = 0; i < poly.length; i++) {
    const [x0, y0] = poly[i],
      [x1, y1] = poly[(i + 1) % poly.length];
    s += x0 * y1 - x1 * y0;
  }
  return s;
}

/** Area of a simple polygon, m² (either orientation). */
export function polygonArea(poly: [number, number][]): number {
  return Math.abs(signedArea2(poly)) / 2;
}

/**
 * Intersection of `subject` with the convex polygon `clip` (Sutherland–Hodgman), either orientation: the floor two cameras
 * both see. Empty when they do not overlap.
 */
export function clipConvex(subject: [number, number][], clip: [number, number][]): [number, number][] {
  if (subject.length < 3 || clip.length < 3) return [];
  const sign = signedArea2(clip) >= 0 ? 1 : -1;
  let out = subject;
  for (let i = 0; i < clip.length && out.length; i++) {
    const [ax, ay] = clip[i],
      [bx, by] = clip[(i + 1) % clip.length];
    const side = (p: [number, number]) => sign * ((bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax));
    const input = out;
    out = [];
    for (let k = 0; k < input.length; k++) {
      const p = input[k],
        q = input[(k + 1) % input.length];
      const sp = side(p),
        sq = side(q);
      if (sp >= 0) out.push(p);
      if (sp >= 0 !== sq >= 0) {
        const t = sp / (sp - sq);
        out.push([p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]);
      }
    }
  }
  return out.length >= 3 ? out : [];
}
