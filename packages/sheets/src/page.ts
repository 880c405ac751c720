/** A page drawn in millimetres, origin top-left, y down. */
export interface Page {
  widthMm: number;
  heightMm: number;
  title: string;
  shapes: Shape[];
}

export type Shape =
  /** Filled disc (black unless `white`). */
  | { kind: 'disc'; cx: number; cy: number; r: number; white?: boolean }
  /** Black annulus between rInner and rOuter (the paper shows through the hole). */
  | { kind: 'annulus'; cx: number; cy: number; rOuter: number; rInner: number }
  /** Annular sector between radii r0 < r1, angles a0 < a1 (rad, from +x toward +y, i.e. clockwise on the page); white unless `black`. */
  | { kind: 'sector'; cx: number; cy: number; r0: number; r1: number; a0: number; a1: number; black?: boolean }
  /** Filled black rectangle. */
  | { kind: 'bar'; x: number; y: number; w: number; h: number }
  /** Stroked rectangle (cut line), optionally dashed; grey 0..1. */
  | { kind: 'frame'; x: number; y: number; w: number; h: number; strokeMm: number; dashMm?: number; grey: number }
  | { kind: 'line'; x1: number; y1: number; x2: number; y2: number; strokeMm: number }
  /** Helvetica text, baseline at y, size = font size in mm; ASCII only. */
  | { kind: 'text'; x: number; y: number; sizeMm: number; text: string; anchor?: 'start' | 'middle' };

export type PaperName = 'a4' | 'letter';

/** Paper sizes, mm (portrait). */
export const papers: Record<PaperName, { widthMm: number; heightMm: number; label: string }> = {
  a4: { widthMm: 210, heightMm: 297, label: 'A4' },
  letter: { widthMm: 215.9, heightMm: 279.4, label: 'US Letter' },
};

/** Margin kept free on every side for printers that cannot print to the edge, mm. */
export const pageMarginMm = 10;

/** Width of ASCII text in Helvetica, in units of the font size (approximate: digits 0.556, most letters 0.5–0.6). */
export function textWidthEm(text: string): number {
  let w = 0;
  for (const ch of text) w += ' .,:;/|!il()-'.includes(ch) ? 0.278 : 'mMW'.includes(ch) ? 0.833 : ch >= 'A' && ch <= 'Z' ? 0.667 : 0.556;
  return w;
}

/**
 * The 100 mm scale bar with 10 mm ticks and its caption, bar's top-left at (x, y); returns the shapes and the height used, mm.
 * The bar itself is one 100 × 1.5 mm black rectangle.
 */
export function scaleBar(x: number, y: number): { shapes: Shape[]; heightMm: number } {
  const shapes: Shape[] = [{ kind: 'bar', x, y, w: 100, h: 1.5 }];
  for (let k = 0; k <= 10; k++)
    shapes.push({ kind: 'line', x1: x + 10 * k, y1: y + 1.5, x2: x + 10 * k, y2: y + (k % 5 === 0 ? 5 : 3.5), strokeMm: 0.25 });
  shapes.push({
    kind: 'text',
    x,
    y: y + 9,
    sizeMm: 2.8,
    text: '100 mm scale bar: if it does not measure 100 mm, print again at 100 % (actual size)',
  });
  return { shapes, heightMm: 10 };
}

/** Millimetres with at most 3 decimals, no trailing zeros. */
export function fmt(x: number): string {
  const s = (Math.round(x * 1000) / 1000).toFixed(3);
  return s.replace(/\.?0+$/, '') || '0';
}
