// npm run id-set -- [--bits 8] [--hamming 1] [--ids 0,1,5] [--outer 0.122 --inner 0.050] [--paper a4|letter] [--out DIR]
// Prints the Roundel ID set (ID, canonical code, Manchester symbols) and, with --out, writes printable ID marker
// sheets ids-BITSbH-PAPER.pdf / .svg (layout: packages/detector/README-ids.md).
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { idCodes, idMarkerSheet, pagesToPDF, pageToSVG, type PaperName } from '@roundel/sheets';
import { numberArg, paperArg } from './cli-args.ts';

export const usage = `usage: npm run id-set -- [options]
  --bits N        code bits, 3..16 (default 8; the hub reads 3..12)
  --hamming D     minimum Hamming distance between all rotations of distinct codes (default 1)
  --ids LIST      IDs to print, e.g. 0,1,7 (default: all)
  --outer M       outer ring diameter, m (default 0.122)
  --inner M       inner diameter, m (default 0.050)
  --paper a4|letter (default a4)
  --out DIR       write ID marker sheets (PDF + one SVG per page) into DIR`;

export interface IdSetArgs {
  bits: number;
  hamming: number;
  ids?: number[];
  outerM: number;
  innerM: number;
  paper: PaperName;
  out?: string;
}

export function parseIdSetArgs(argv: string[]): IdSetArgs {
  const a: IdSetArgs = { bits: 8, hamming: 1, outerM: 0.122, innerM: 0.05, paper: 'a4' };
  for (let i = 0; i < argv.length; i++) {
    const t = argv[i];
    switch (t) {
      case '--bits':
        a.bits = numberArg('--bits', argv[++i]);
        break;
      case '--hamming':
        a.hamming = numberArg('--hamming', argv[++i]);
        break;
      case '--ids': {
        const v = argv[++i] ?? '';
        a.ids = v.split(',').map((s) => numberArg('--ids', s));
        break;
      }
      case '--outer':
        a.outerM = numberArg('--outer', argv[++i]);
        break;
      case '--inner':
        a.innerM = numberArg('--inner', argv[++i]);
        break;
      case '--paper':
        a.paper = paperArg(argv[++i]);
        break;
      case '--out': {
        const v = argv[++i];
        if (!v) throw new Error('--out: expected a directory');
        a.out = v;
        break;
      }
      case '-h':
      case '--help':
        throw new Error(usage);
      default:
        throw new Error(`unknown argument ${t}\n${usage}`);
    }
  }
  return a;
}

/** The ID table as text lines: ID, canonical code (binary, bit 0 last), Manchester symbols from segment 0 (B = black, w = white). */
export function idTable(bits: number, hamming: number): string[] {
  const codes = idCodes(bits, hamming);
  const lines = [`${codes.length} IDs at ${bits} bits, minimum Hamming distance ${hamming}`];
  codes.forEach((c, id) => {
    let sym = '';
    for (let k = 0; k < bits; k++) sym += (c >>> k) & 1 ? 'Bw' : 'wB';
    lines.push(`${String(id).padStart(4)}  ${c.toString(2).padStart(bits, '0')}  ${sym}`);
  });
  return lines;
}

export function writeIdSheets(a: IdSetArgs): string[] {
  if (!a.out) return [];
  const pages = idMarkerSheet({
    bits: a.bits,
    minHamming: a.hamming,
    ids: a.ids,
    outerDiameterM: a.outerM,
    innerDiameterM: a.innerM,
    paper: a.paper,
  });
  mkdirSync(a.out, { recursive: true });
  const base = `ids-${a.bits}b${a.hamming}h-${a.paper}`,
    written: string[] = [];
  const put = (name: string, data: string | Uint8Array) => {
    const p = join(a.out!, name);
    writeFileSync(p, data);
    written.push(p);
  };
  put(`${base}.pdf`, pagesToPDF(pages, pages[0].title));
  pages.forEach((p, k) => put(pages.length === 1 ? `${base}.svg` : `${base}-p${k + 1}.svg`, pageToSVG(p)));
  return written;
}

function main(): number {
  try {
    const a = parseIdSetArgs(process.argv.slice(2));
    process.stdout.write(idTable(a.bits, a.hamming).join('\n') + '\n');
    for (const f of writeIdSheets(a)) process.stderr.write(`wrote ${f}\n`);
    return 0;
  } catch (e) {
    process.stderr.write(`${(e as Error).message}\n`);
    return 2;
  }
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) process.exitCode = main();
