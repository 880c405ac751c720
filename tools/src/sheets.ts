// npm run sheets -- --out DIR [--outer 0.122 --inner 0.050] [--per-page N] [--count N] [--paper a4|letter]
//                   [--calib-cols 4 --calib-rows 11 --calib-spacing 0.02]
// Writes exact-size marker and calibration sheets as SVG and PDF into DIR.
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { calibrationSheet, markerSheet, pagesToPDF, pageToSVG, type PaperName } from '@roundel/sheets';
import { numberArg, paperArg } from './cli-args.ts';

export const usage = `usage: npm run sheets -- --out DIR [options]
  --outer M            outer ring diameter, m (default 0.122)
  --inner M            inner (white disc) diameter, m (default 0.050)
  --per-page N         markers per page (default: as many as fit)
  --count N            markers in total (default: one page); more pages when needed
  --paper a4|letter    paper size (default a4)
  --calib-cols N       calibration grid points per row (default 4)
  --calib-rows N       calibration grid rows (default 11)
  --calib-spacing M    calibration grid spacing s, m (default 0.02)
Writes markers-PAPER.pdf, markers-PAPER[-pN].svg, calibration-PAPER.pdf and calibration-PAPER.svg.`;

export interface SheetsArgs {
  out: string;
  outerM: number;
  innerM: number;
  perPage?: number;
  count?: number;
  paper: PaperName;
  calibCols: number;
  calibRows: number;
  calibSpacingM: number;
}

export function parseSheetsArgs(argv: string[]): SheetsArgs {
  const a: Partial<SheetsArgs> & Omit<SheetsArgs, 'out'> = {
    outerM: 0.122,
    innerM: 0.05,
    paper: 'a4',
    calibCols: 4,
    calibRows: 11,
    calibSpacingM: 0.02,
  };
  for (let i = 0; i < argv.length; i++) {
    const t = argv[i];
    switch (t) {
      case '--out': {
        const v = argv[++i];
        if (!v) throw new Error('--out: expected a directory');
        a.out = v;
        break;
      }
      case '--outer':
        a.outerM = numberArg('--outer', argv[++i]);
        break;
      case '--inner':
        a.innerM = numberArg('--inner', argv[++i]);
        break;
      case '--per-page':
        a.perPage = numberArg('--per-page', argv[++i]);
        break;
      case '--count':
        a.count = numberArg('--count', argv[++i]);
        break;
      case '--paper':
        a.paper = paperArg(argv[++i]);
        break;
      case '--calib-cols':
        a.calibCols = numberArg('--calib-cols', argv[++i]);
        break;
      case '--calib-rows':
        a.calibRows = numberArg('--calib-rows', argv[++i]);
        break;
      case '--calib-spacing':
        a.calibSpacingM = numberArg('--calib-spacing', argv[++i]);
        break;
      case '-h':
      case '--help':
        throw new Error(usage);
      default:
        throw new Error(`unknown argument ${t}\n${usage}`);
    }
  }
  if (!a.out) throw new Error(`--out: required\n${usage}`);
  return a as SheetsArgs;
}

const optionNames: Record<string, string> = {
  outerDiameterM: '--outer',
  innerDiameterM: '--inner',
  perPage: '--per-page',
  count: '--count',
  cols: '--calib-cols',
  rows: '--calib-rows',
  spacingM: '--calib-spacing',
  paper: '--paper',
};

/** Renames the library's option names in an error message to the command-line flags. */
function asFlag(e: unknown): Error {
  const m = (e as Error).message;
  const k = m.match(/^(\w+):/)?.[1];
  return new Error(k && optionNames[k] ? `${optionNames[k]}:${m.slice(k.length + 1)}` : m);
}

/** Builds and writes every file; returns the paths written. */
export function writeSheets(a: SheetsArgs): string[] {
  let markers, calib;
  try {
    markers = markerSheet({ outerDiameterM: a.outerM, innerDiameterM: a.innerM, perPage: a.perPage, count: a.count, paper: a.paper });
  } catch (e) {
    throw asFlag(e);
  }
  try {
    calib = calibrationSheet({ cols: a.calibCols, rows: a.calibRows, spacingM: a.calibSpacingM, paper: a.paper });
  } catch (e) {
    throw asFlag(e);
  }
  mkdirSync(a.out, { recursive: true });
  const written: string[] = [];
  const put = (name: string, data: string | Uint8Array) => {
    const p = join(a.out, name);
    writeFileSync(p, data);
    written.push(p);
  };
  put(`markers-${a.paper}.pdf`, pagesToPDF(markers, markers[0].title));
  markers.forEach((p, k) => put(markers.length === 1 ? `markers-${a.paper}.svg` : `markers-${a.paper}-p${k + 1}.svg`, pageToSVG(p)));
  put(`calibration-${a.paper}.pdf`, pagesToPDF([calib], calib.title));
  put(`calibration-${a.paper}.svg`, pageToSVG(calib));
  return written;
}

function main(): number {
  try {
    const files = writeSheets(parseSheetsArgs(process.argv.slice(2)));
    for (const f of files) process.stderr.write(`wrote ${f}\n`);
    return 0;
  } catch (e) {
    process.stderr.write(`${(e as Error).message}\n`);
    return 2;
  }
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) process.exitCode = main();
