// GET /sheets/<kind>-<paper>.<pdf|svg>: printable marker, coded (ID) marker and calibration sheets generated on demand by
// @roundel/sheets, at the marker diameters and ID code the hub is set to unless the query says otherwise.
import { calibrationSheet, idMarkerSheet, markerSheet, pagesToPDF, pageToSVG, type Page, type PaperName } from '@roundel/sheets';

export interface SheetResponse {
  status: number;
  type: string;
  body: string | Uint8Array;
  filename?: string;
}

/**
 * The sheets a user can download; query options: outer, inner (m), perPage, count (markers; ids also bits, hamming);
 * cols, rows, spacing (calibration); page (SVG of a multi-page sheet).
 */
// The default calibration grid (4 × 11, 20 mm) fits A4 only; on US Letter ask for spacing ≤ 0.0189.
export const sheetNames = [
  'markers-a4.pdf',
  'markers-letter.pdf',
  'markers-a4.svg',
  'markers-letter.svg',
  'ids-a4.pdf',
  'ids-letter.pdf',
  'calibration-a4.pdf',
  'calibration-a4.svg',
];

/** What the hub is set to: the defaults of the marker sheets (the detector settings' diameters and ID code). */
export interface SheetDefaults {
  outerDiameterM: number;
  innerDiameterM: number;
  idBits: number;
  idMinHamming: number;
}

const error = (message: string): SheetResponse => ({ status: 400, type: 'text/plain; charset=utf-8', body: message + '\n' });

/** Reads an optional numeric query parameter; returns undefined when absent and an error text when malformed. */
function numberParam(q: URLSearchParams, name: string): number | undefined | string {
  const v = q.get(name);
  if (v === null) return undefined;
  const x = Number(v);
  if (v.trim() === '' || !Number.isFinite(x)) return `${name} must be a number, got ${JSON.stringify(v)}`;
  return x;
}

/** Builds the response for a /sheets/ path, or null when the path is not a sheet. Never throws. */
export function sheetResponse(path: string, q: URLSearchParams, defaults?: SheetDefaults): SheetResponse | null {
  const m = /^\/sheets\/(markers|ids|calibration)-(a4|letter)\.(pdf|svg)$/.exec(path);
  if (!m) return null;
  const [, kind, paper, format] = m as unknown as [string, 'markers' | 'ids' | 'calibration', PaperName, 'pdf' | 'svg'];
  const opts: Record<string, number> = {};
  if (defaults && kind !== 'calibration')
    Object.assign(opts, { outerDiameterM: defaults.outerDiameterM, innerDiameterM: defaults.innerDiameterM });
  if (defaults && kind === 'ids') Object.assign(opts, { bits: defaults.idBits, minHamming: defaults.idMinHamming });
  const markers = { outer: 'outerDiameterM', inner: 'innerDiameterM', perPage: 'perPage', count: 'count' };
  const names: Record<string, string> =
    kind === 'markers'
      ? markers
      : kind === 'ids'
        ? { ...markers, bits: 'bits', hamming: 'minHamming' }
        : { cols: 'cols', rows: 'rows', spacing: 'spacingM' };
  for (const [param, option] of Object.entries(names)) {
    const v = numberParam(q, param);
    if (typeof v === 'string') return error(v);
    if (v !== undefined) opts[option] = v;
  }
  let pages: Page[];
  try {
    pages =
      kind === 'markers'
        ? markerSheet({ ...opts, paper })
        : kind === 'ids'
          ? idMarkerSheet({ ...opts, paper })
          : [calibrationSheet({ ...opts, paper })];
  } catch (e) {
    // The library names its option (e.g. "outerDiameterM: …"); say which query parameter that is.
    const back = Object.fromEntries(Object.entries(names).map(([p, o]) => [o, p]));
    const msg = (e as Error).message.replace(/^(\w+):/, (all, k: string) => (back[k] ? `${back[k]}:` : all));
    return error(msg);
  }
  const base = `${kind}-${paper}`;
  if (format === 'pdf') return { status: 200, type: 'application/pdf', body: pagesToPDF(pages, pages[0].title), filename: `${base}.pdf` };
  const pageParam = numberParam(q, 'page');
  if (typeof pageParam === 'string') return error(pageParam);
  const page = pageParam ?? 1;
  if (!Number.isInteger(page) || page < 1 || page > pages.length)
    return error(`page must be an integer in 1..${pages.length}, got ${page}`);
  return {
    status: 200,
    type: 'image/svg+xml',
    body: pageToSVG(pages[page - 1]),
    filename: pages.length > 1 ? `${base}-p${page}.svg` : `${base}.svg`,
  };
}
