import { describe, expect, it } from 'vitest';
import { calibrationSheet, markerSheet, pagesToPDF, pageToSVG, ptPerMm } from './index.ts';

interface Circle {
  cx: number;
  cy: number;
  d: number;
  fill: string;
}

/** Circles and rectangles of an SVG (mm, the viewBox unit). */
function parseSVG(svg: string) {
  const attrs = (tag: string) => Object.fromEntries([...tag.matchAll(/([a-zA-Z-]+)="([^"]*)"/g)].map((m) => [m[1], m[2]]));
  const root = attrs(svg.match(/<svg [^>]*>/)![0]);
  const circles: Circle[] = [...svg.matchAll(/<circle [^>]*>/g)].map((m) => {
    const a = attrs(m[0]);
    return { cx: +a.cx, cy: +a.cy, d: 2 * +a.r, fill: a.fill };
  });
  const rects = [...svg.matchAll(/<rect [^>]*>/g)].map((m) => attrs(m[0]));
  return { root, circles, rects, texts: [...svg.matchAll(/<text [^>]*>([^<]*)<\/text>/g)].map((m) => m[1]) };
}

/** Pages of our own PDF: MediaBox and, from the content stream, circles (4-curve paths), filled rectangles and text, in mm. */
function parsePDF(bytes: Uint8Array) {
  const text = Array.from(bytes, (b) => String.fromCharCode(b)).join('');
  expect(text.startsWith('%PDF-1.4\n')).toBe(true);
  expect(text.trimEnd().endsWith('%%EOF')).toBe(true);
  // xref offsets must point at their objects
  const xref = +text.match(/startxref\n(\d+)\n/)![1];
  expect(text.slice(xref, xref + 4)).toBe('xref');
  const count = +text.slice(xref).match(/^xref\n0 (\d+)\n/)![1];
  const entries = text
    .slice(xref)
    .split('\n')
    .slice(3, 3 + count - 1);
  entries.forEach((e, i) => expect(text.slice(+e.slice(0, 10)).startsWith(`${i + 1} 0 obj`)).toBe(true));
  const pages: {
    widthMm: number;
    heightMm: number;
    circles: Circle[];
    rects: { x: number; y: number; w: number; h: number; op: string }[];
    texts: string[];
  }[] = [];
  for (const m of text.matchAll(/\/MediaBox \[0 0 ([\d.]+) ([\d.]+)\][^]*?\/Contents (\d+) 0 R/g)) {
    const W = +m[1],
      H = +m[2];
    const obj = text.indexOf(`\n${m[3]} 0 obj\n`);
    const len = +text.slice(obj).match(/\/Length (\d+)/)![1];
    const start = text.indexOf('stream\n', obj) + 7;
    const stream = text.slice(start, start + len);
    expect(text.slice(start + len, start + len + 9)).toBe('endstream');
    const toks = stream.match(/\((?:\\.|[^\\)])*\)|\[[^\]]*\]|[^\s]+/g)!;
    const stack: string[] = [];
    const circles: Circle[] = [],
      rects: { x: number; y: number; w: number; h: number; op: string }[] = [],
      texts: string[] = [];
    let path: number[][] = [],
      pending: { xs: number[]; ys: number[] }[] = [],
      pendingRect: number[] | null = null;
    for (const t of toks) {
      if (/^-?[\d.]+$/.test(t) || t.startsWith('(') || t.startsWith('[') || t.startsWith('/')) {
        stack.push(t);
        continue;
      }
      const a = stack.splice(0).map(Number);
      if (t === 'm') path = [[a[0], a[1]]];
      else if (t === 'c') path.push([a[0], a[1]], [a[2], a[3]], [a[4], a[5]]);
      else if (t === 'h') {
        pending.push({ xs: path.map((p) => p[0]), ys: path.map((p) => p[1]) });
        path = [];
      } else if (t === 're') pendingRect = a;
      else if (t === 'f' || t === 'f*' || t === 'S') {
        for (const p of pending) {
          // anchors are points 0, 3, 6, 9 of a 4-curve circle
          const ax = [0, 3, 6, 9].map((i) => p.xs[i]),
            ay = [0, 3, 6, 9].map((i) => p.ys[i]);
          const d = (Math.max(...ax) - Math.min(...ax)) / ptPerMm;
          expect(Math.abs((Math.max(...ay) - Math.min(...ay)) / ptPerMm - d)).toBeLessThan(0.01);
          circles.push({
            cx: (Math.max(...ax) + Math.min(...ax)) / 2 / ptPerMm,
            cy: (H - (Math.max(...ay) + Math.min(...ay)) / 2) / ptPerMm,
            d,
            fill: t,
          });
        }
        if (pendingRect)
          rects.push({
            x: pendingRect[0] / ptPerMm,
            y: (H - pendingRect[1] - pendingRect[3]) / ptPerMm,
            w: pendingRect[2] / ptPerMm,
            h: pendingRect[3] / ptPerMm,
            op: t,
          });
        pending = [];
        pendingRect = null;
      }
    }
    for (const tm of stream.matchAll(/\(((?:\\.|[^\\)])*)\) Tj/g)) texts.push(tm[1].replace(/\\(.)/g, '$1'));
    pages.push({ widthMm: W / ptPerMm, heightMm: H / ptPerMm, circles, rects, texts });
  }
  return pages;
}

const near = (a: number, b: number, tol = 0.1) => Math.abs(a - b) < tol;

describe('marker sheet', () => {
  it('SVG: exact page size, 122/50 mm rings, a 100 mm scale bar, diameters printed', () => {
    const [page] = markerSheet({ outerDiameterM: 0.122, innerDiameterM: 0.05, paper: 'a4' });
    const svg = parseSVG(pageToSVG(page));
    expect(svg.root.width).toBe('210mm');
    expect(svg.root.height).toBe('297mm');
    expect(svg.root.viewBox).toBe('0 0 210 297');
    const black = svg.circles.filter((c) => c.fill === '#000'),
      white = svg.circles.filter((c) => c.fill === '#fff');
    expect(black).toHaveLength(1);
    expect(near(black[0].d, 122)).toBe(true);
    expect(near(white[0].d, 50)).toBe(true);
    expect(near(white[0].cx, black[0].cx, 1e-6) && near(white[0].cy, black[0].cy, 1e-6)).toBe(true);
    const bar = svg.rects.find((r) => r.fill === '#000')!;
    expect(near(+bar.width, 100)).toBe(true);
    const cut = svg.rects.find((r) => r['stroke-dasharray'])!;
    expect(+cut.width).toBeGreaterThan(122 * 1.3); // cut line outside the 158.6 mm white square
    expect(+cut.x + +cut.width / 2).toBeCloseTo(black[0].cx, 6);
    expect(svg.texts.some((t) => t.includes('outer 122 mm / inner 50 mm'))).toBe(true);
  });

  it('PDF: MediaBox in points, rings as Bézier circles, scale bar 100 mm, on A4 and Letter', () => {
    for (const [paper, w, h] of [
      ['a4', 210, 297],
      ['letter', 215.9, 279.4],
    ] as const) {
      const pages = parsePDF(pagesToPDF(markerSheet({ paper, outerDiameterM: 0.122, innerDiameterM: 0.05 })));
      expect(pages).toHaveLength(1);
      expect(near(pages[0].widthMm, w, 0.01) && near(pages[0].heightMm, h, 0.01)).toBe(true);
      const ring = pages[0].circles.filter((c) => c.fill === 'f*');
      expect(ring.map((c) => Math.round(c.d * 10) / 10).sort((a, b) => a - b)).toEqual([50, 122]);
      const bar = pages[0].rects.find((r) => r.op === 'f')!;
      expect(near(bar.w, 100)).toBe(true);
      expect(pages[0].texts.some((t) => t.includes('outer 122 mm / inner 50 mm'))).toBe(true);
    }
  });

  it('lays out several small markers per page and several pages', () => {
    const pages = markerSheet({ outerDiameterM: 0.04, innerDiameterM: 0.016, perPage: 12, count: 30 });
    expect(pages).toHaveLength(3);
    const pdf = parsePDF(pagesToPDF(pages));
    expect(pdf.map((p) => p.circles.length / 2)).toEqual([12, 12, 6]);
    for (const c of pdf[0].circles) expect(near(c.d, 40) || near(c.d, 16)).toBe(true);
    // markers do not overlap: centres at least 1.3 × 40 mm apart
    const centres = pdf[0].circles.filter((c) => near(c.d, 40));
    for (let i = 0; i < centres.length; i++)
      for (let j = i + 1; j < centres.length; j++) {
        expect(Math.hypot(centres[i].cx - centres[j].cx, centres[i].cy - centres[j].cy)).toBeGreaterThan(52);
      }
    expect(() => markerSheet({ outerDiameterM: 0.04, innerDiameterM: 0.016, perPage: 500 })).toThrow(
      /perPage: expected an integer in 1\.\.\d+/,
    );
    expect(() => markerSheet({ outerDiameterM: 0.3 })).toThrow(/does not fit on A4/);
    expect(() => markerSheet({ innerDiameterM: 0.2 })).toThrow(/innerDiameterM/);
  });
});

describe('calibration sheet', () => {
  it('draws the asymmetric grid at the given spacing with dots of half the spacing, in SVG and PDF', () => {
    const page = calibrationSheet({ cols: 4, rows: 11, spacingM: 0.02 });
    const check = (circles: Circle[]) => {
      expect(circles).toHaveLength(44);
      const o = circles[0];
      circles.forEach((c, k) => {
        const i = Math.floor(k / 4),
          j = k % 4;
        expect(near(c.cx - o.cx, (2 * j + (i % 2)) * 20)).toBe(true);
        expect(near(c.cy - o.cy, i * 20)).toBe(true);
        expect(near(c.d, 10)).toBe(true);
      });
    };
    const svg = parseSVG(pageToSVG(page));
    check(svg.circles);
    expect(near(+svg.rects.find((r) => r.fill === '#000')!.width, 100)).toBe(true);
    expect(svg.texts.some((t) => t.includes('spacing 20 mm'))).toBe(true);
    const [pdf] = parsePDF(pagesToPDF([page]));
    check(pdf.circles);
    expect(near(pdf.rects.find((r) => r.op === 'f')!.w, 100)).toBe(true);
    expect(pdf.texts.some((t) => t.includes('spacing 20 mm (--spacing 0.02)'))).toBe(true);
  });

  it('refuses a grid that does not fit the paper, suggesting a spacing', () => {
    expect(() => calibrationSheet({ spacingM: 0.03 })).toThrow(/spacingM: .* does not fit on A4; use a spacing of at most [\d.]+ mm/);
    expect(() => calibrationSheet({ paper: 'a3' as 'a4' })).toThrow(/paper: expected "a4" or "letter"/);
  });
});
