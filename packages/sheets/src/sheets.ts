import { fmt, pageMarginMm, papers, scaleBar, textWidthEm, type Page, type PaperName, type Shape } from './page.ts';

export interface MarkerSheetOptions {
  /** Outer diameter of the black ring, m (default 0.122). */
  outerDiameterM: number;
  /** Inner diameter (white disc), m (default 0.050). */
  innerDiameterM: number;
  /** Side of the white paper square around each marker as a multiple of the outer diameter (default 1.3). */
  paperFactor: number;
  paper: PaperName;
  /** Markers per page (default: as many as fit). */
  perPage?: number;
  /** Markers in total (default: one page full); more than fit on a page give several pages. */
  count?: number;
}

export const defaultMarkerSheet: MarkerSheetOptions = { outerDiameterM: 0.122, innerDiameterM: 0.05, paperFactor: 1.3, paper: 'a4' };

/** Gap between the white square and the dashed cut line around it, mm. */
export const cutGapMm = 0.5;
const HEADER_MM = 8,
  FOOTER_MM = 14,
  GAP_MM = 4;

function checkPaper(p: string): PaperName {
  if (p !== 'a4' && p !== 'letter') throw new Error(`paper: expected "a4" or "letter", got ${JSON.stringify(p)}`);
  return p;
}

/** Marker sheet pages: black annuli on white squares, each inside a dashed cut line, diameters printed, 100 mm scale bar. */
export function markerSheet(options: Partial<MarkerSheetOptions> = {}): Page[] {
  const o = { ...defaultMarkerSheet, ...options };
  const paper = papers[checkPaper(o.paper)];
  if (!(o.outerDiameterM > 0 && o.outerDiameterM <= 0.5))
    throw new Error(`outerDiameterM: expected a diameter in (0, 0.5] m, got ${o.outerDiameterM}`);
  if (!(o.innerDiameterM > 0 && o.innerDiameterM < o.outerDiameterM))
    throw new Error(`innerDiameterM: expected a diameter in (0, outerDiameterM = ${o.outerDiameterM}) m, got ${o.innerDiameterM}`);
  if (!(o.paperFactor >= 1.05 && o.paperFactor <= 3)) throw new Error(`paperFactor: expected a factor in [1.05, 3], got ${o.paperFactor}`);
  const outer = o.outerDiameterM * 1000,
    inner = o.innerDiameterM * 1000,
    side = outer * o.paperFactor;
  const cell = side + 2 * cutGapMm;
  const availW = paper.widthMm - 2 * pageMarginMm,
    availH = paper.heightMm - 2 * pageMarginMm - HEADER_MM - FOOTER_MM;
  const cols = Math.floor((availW + GAP_MM) / (cell + GAP_MM)),
    rows = Math.floor((availH + GAP_MM) / (cell + GAP_MM));
  const fit = cols * rows;
  if (fit < 1) {
    throw new Error(
      `outerDiameterM: a ${fmt(outer)} mm marker with its white square (${fmt(side)} mm) does not fit on ${paper.label} (${fmt(availW)} x ${fmt(availH)} mm usable); choose a smaller marker or paperFactor`,
    );
  }
  const perPage = o.perPage ?? fit;
  if (!Number.isInteger(perPage) || perPage < 1 || perPage > fit)
    throw new Error(`perPage: expected an integer in 1..${fit} for ${fmt(outer)} mm markers on ${paper.label}, got ${perPage}`);
  const count = o.count ?? perPage;
  if (!Number.isInteger(count) || count < 1 || count > 1000) throw new Error(`count: expected an integer in 1..1000, got ${count}`);
  const usedCols = Math.min(cols, perPage),
    usedRows = Math.ceil(perPage / usedCols);
  const blockW = usedCols * cell + (usedCols - 1) * GAP_MM,
    blockH = usedRows * cell + (usedRows - 1) * GAP_MM;
  const x0 = (paper.widthMm - blockW) / 2,
    y0 = pageMarginMm + HEADER_MM + (availH - blockH) / 2;
  const label = `outer ${fmt(outer)} mm / inner ${fmt(inner)} mm`;
  const pages: Page[] = [];
  for (let first = 0; first < count; first += perPage) {
    const shapes: Shape[] = [];
    const title = `Roundel markers, ${label} - print at 100 % (actual size), cut along the dashed lines`;
    shapes.push({ kind: 'text', x: pageMarginMm, y: pageMarginMm + 4, sizeMm: 3.2, text: title });
    for (let k = 0; k < Math.min(perPage, count - first); k++) {
      const c = k % usedCols,
        r = Math.floor(k / usedCols);
      const cx = x0 + c * (cell + GAP_MM) + cell / 2,
        cy = y0 + r * (cell + GAP_MM) + cell / 2;
      shapes.push({ kind: 'frame', x: cx - cell / 2, y: cy - cell / 2, w: cell, h: cell, strokeMm: 0.2, dashMm: 2, grey: 0.45 });
      shapes.push({ kind: 'annulus', cx, cy, rOuter: outer / 2, rInner: inner / 2 });
      const size = Math.min(2.5, side * 0.02);
      shapes.push({ kind: 'text', x: cx - side / 2 + size, y: cy + side / 2 - size, sizeMm: size, text: label });
    }
    shapes.push(...scaleBar(pageMarginMm, paper.heightMm - pageMarginMm - FOOTER_MM + 2).shapes);
    pages.push({ widthMm: paper.widthMm, heightMm: paper.heightMm, title, shapes });
  }
  return pages;
}

export interface CalibrationSheetOptions {
  /** Points per row (default 4). */
  cols: number;
  /** Rows (default 11). */
  rows: number;
  /** OpenCV spacing s, m (default 0.02): dot (i, j) at ((2j + i mod 2)·s, i·s). */
  spacingM: number;
  /** Dot diameter as a fraction of the spacing (default 0.5). */
  dotFraction: number;
  paper: PaperName;
}

export const defaultCalibrationSheet: CalibrationSheetOptions = { cols: 4, rows: 11, spacingM: 0.02, dotFraction: 0.5, paper: 'a4' };

/** The OpenCV asymmetric circles calibration sheet (one page), with its spacing printed and a 100 mm scale bar. */
export function calibrationSheet(options: Partial<CalibrationSheetOptions> = {}): Page {
  const o = { ...defaultCalibrationSheet, ...options };
  const paper = papers[checkPaper(o.paper)];
  if (!Number.isInteger(o.cols) || o.cols < 2 || o.cols > 50) throw new Error(`cols: expected an integer in 2..50, got ${o.cols}`);
  if (!Number.isInteger(o.rows) || o.rows < 3 || o.rows > 50) throw new Error(`rows: expected an integer in 3..50, got ${o.rows}`);
  if (!(o.spacingM > 0 && o.spacingM <= 0.2)) throw new Error(`spacingM: expected a spacing in (0, 0.2] m, got ${o.spacingM}`);
  if (!(o.dotFraction > 0.1 && o.dotFraction < 1.2))
    throw new Error(`dotFraction: expected a fraction of the spacing in (0.1, 1.2), got ${o.dotFraction}`);
  const s = o.spacingM * 1000,
    d = s * o.dotFraction;
  const w = (2 * o.cols - 1) * s + d,
    h = (o.rows - 1) * s + d;
  const availW = paper.widthMm - 2 * pageMarginMm - 2 * s,
    availH = paper.heightMm - 2 * pageMarginMm - HEADER_MM - FOOTER_MM - 2 * s;
  if (w > availW || h > availH) {
    const maxS = Math.min((availW + 2 * s - 0) / (2 * o.cols - 1 + o.dotFraction + 2), (availH + 2 * s) / (o.rows - 1 + o.dotFraction + 2));
    throw new Error(
      `spacingM: a ${o.cols} x ${o.rows} grid with ${fmt(s)} mm spacing (${fmt(w)} x ${fmt(h)} mm plus margin) does not fit on ${paper.label}; use a spacing of at most ${fmt(Math.floor(maxS * 10) / 10)} mm`,
    );
  }
  const x0 = (paper.widthMm - w) / 2 + d / 2,
    y0 = pageMarginMm + HEADER_MM + s + (availH - h) / 2 + d / 2;
  const title = `Roundel calibration sheet: OpenCV asymmetric circles ${o.cols} x ${o.rows}, spacing ${fmt(s)} mm (--spacing ${fmt(o.spacingM)}), dots ${fmt(d)} mm`;
  const shapes: Shape[] = [
    {
      kind: 'text',
      x: paper.widthMm / 2,
      y: pageMarginMm + 4,
      sizeMm: textWidthEm(title) * 3 > paper.widthMm - 2 * pageMarginMm ? 2.6 : 3,
      text: title,
      anchor: 'middle',
    },
  ];
  for (let i = 0; i < o.rows; i++)
    for (let j = 0; j < o.cols; j++) {
      shapes.push({ kind: 'disc', cx: x0 + (2 * j + (i % 2)) * s, cy: y0 + i * s, r: d / 2 });
    }
  shapes.push(...scaleBar(pageMarginMm, paper.heightMm - pageMarginMm - FOOTER_MM + 2).shapes);
  return { widthMm: paper.widthMm, heightMm: paper.heightMm, title, shapes };
}
