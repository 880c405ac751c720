import { textWidthEm, type Page, type Shape } from './page.ts';

/** PDF points per millimetre. */
export const ptPerMm = 72 / 25.4;
/** Bézier handle length of a quarter circle, in radii. */
export const kappa = 0.5522847498307936;

function n(x: number): string {
  const s = (Math.round(x * 1000) / 1000).toFixed(3).replace(/\.?0+$/, '');
  return s === '-0' || s === '' ? '0' : s;
}

function escText(t: string): string {
  let o = '';
  for (const ch of t) {
    const c = ch.charCodeAt(0);
    if (ch === '(' || ch === ')' || ch === '\\') o += '\\' + ch;
    else if (c >= 32 && c < 127) o += ch;
    else o += '?';
  }
  return o;
}

/** Content stream of one page; coordinates converted from mm (y down) to points (y up). */
function contentStream(page: Page): string {
  const X = (x: number) => n(x * ptPerMm),
    Y = (y: number) => n((page.heightMm - y) * ptPerMm);
  const circle = (cx: number, cy: number, r: number): string => {
    const k = r * kappa;
    const p = (x: number, y: number) => `${X(x)} ${Y(y)}`;
    return [
      `${p(cx + r, cy)} m`,
      `${p(cx + r, cy + k)} ${p(cx + k, cy + r)} ${p(cx, cy + r)} c`,
      `${p(cx - k, cy + r)} ${p(cx - r, cy + k)} ${p(cx - r, cy)} c`,
      `${p(cx - r, cy - k)} ${p(cx - k, cy - r)} ${p(cx, cy - r)} c`,
      `${p(cx + k, cy - r)} ${p(cx + r, cy - k)} ${p(cx + r, cy)} c`,
      'h',
    ].join('\n');
  };
  const ops: string[] = ['0 g 0 G'];
  const draw = (s: Shape) => {
    switch (s.kind) {
      case 'disc':
        ops.push(s.white ? '1 g' : '0 g', circle(s.cx, s.cy, s.r), 'f', '0 g');
        break;
      case 'annulus':
        ops.push(circle(s.cx, s.cy, s.rOuter), circle(s.cx, s.cy, s.rInner), 'f*');
        break;
      case 'sector': {
        // arcs as Bézier pieces of at most 45°, handle length 4/3·tan(Δ/4) radii
        const pieces = Math.max(1, Math.ceil((s.a1 - s.a0) / (Math.PI / 4)));
        const P = (r: number, a: number) => `${X(s.cx + r * Math.cos(a))} ${Y(s.cy + r * Math.sin(a))}`;
        const arc = (r: number, from: number, to: number): string[] => {
          const out: string[] = [],
            d = (to - from) / pieces,
            k = (4 / 3) * Math.tan(d / 4) * r;
          for (let i = 0; i < pieces; i++) {
            const p = from + i * d,
              q = p + d;
            const c1 = `${X(s.cx + r * Math.cos(p) - k * Math.sin(p))} ${Y(s.cy + r * Math.sin(p) + k * Math.cos(p))}`;
            const c2 = `${X(s.cx + r * Math.cos(q) + k * Math.sin(q))} ${Y(s.cy + r * Math.sin(q) - k * Math.cos(q))}`;
            out.push(`${c1} ${c2} ${P(r, q)} c`);
          }
          return out;
        };
        ops.push(
          s.black ? '0 g' : '1 g',
          `${P(s.r1, s.a0)} m`,
          ...arc(s.r1, s.a0, s.a1),
          `${P(s.r0, s.a1)} l`,
          ...arc(s.r0, s.a1, s.a0),
          'h',
          'f',
          '0 g',
        );
        break;
      }
      case 'bar':
        ops.push(`${X(s.x)} ${Y(s.y + s.h)} ${n(s.w * ptPerMm)} ${n(s.h * ptPerMm)} re`, 'f');
        break;
      case 'frame':
        ops.push(
          'q',
          `${n(s.grey)} G`,
          `${n(s.strokeMm * ptPerMm)} w`,
          s.dashMm ? `[${n(s.dashMm * ptPerMm)} ${n(s.dashMm * ptPerMm)}] 0 d` : '[] 0 d',
          `${X(s.x)} ${Y(s.y + s.h)} ${n(s.w * ptPerMm)} ${n(s.h * ptPerMm)} re`,
          'S',
          'Q',
        );
        break;
      case 'line':
        ops.push(`${n(s.strokeMm * ptPerMm)} w`, `${X(s.x1)} ${Y(s.y1)} m`, `${X(s.x2)} ${Y(s.y2)} l`, 'S');
        break;
      case 'text': {
        const size = s.sizeMm * ptPerMm;
        const x = s.anchor === 'middle' ? s.x - (textWidthEm(s.text) * s.sizeMm) / 2 : s.x;
        ops.push('BT', `/F1 ${n(size)} Tf`, `${X(x)} ${Y(s.y)} Td`, `(${escText(s.text)}) Tj`, 'ET');
        break;
      }
    }
  };
  for (const s of page.shapes) draw(s);
  return ops.join('\n') + '\n';
}

/**
 * A minimal PDF 1.4 (no dependencies): one page per `Page`, MediaBox in points (1 mm = 72/25.4 pt), circles as four
 * Bézier curves, text in the built-in Helvetica, uncompressed content streams, and PrintScaling /None so viewers
 * print at actual size by default.
 */
export function pagesToPDF(pages: Page[], title = 'Roundel'): Uint8Array {
  if (!pages.length) throw new Error('pagesToPDF: expected at least one page');
  const objects: string[] = []; // objects[i] is object number i + 1
  const add = (body: string) => {
    objects.push(body);
    return objects.length;
  };
  const catalog = add(''),
    pagesObj = add(''),
    font = add('<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>');
  const info = add(`<< /Title (${escText(title)}) /Producer (Roundel sheets) >>`);
  const kids: number[] = [];
  for (const p of pages) {
    const stream = contentStream(p);
    const content = add(`<< /Length ${stream.length} >>\nstream\n${stream}endstream`);
    kids.push(
      add(
        `<< /Type /Page /Parent ${pagesObj} 0 R /MediaBox [0 0 ${n(p.widthMm * ptPerMm)} ${n(p.heightMm * ptPerMm)}] /Resources << /Font << /F1 ${font} 0 R >> >> /Contents ${content} 0 R >>`,
      ),
    );
  }
  objects[catalog - 1] = `<< /Type /Catalog /Pages ${pagesObj} 0 R /ViewerPreferences << /PrintScaling /None >> >>`;
  objects[pagesObj - 1] = `<< /Type /Pages /Kids [${kids.map((k) => `${k} 0 R`).join(' ')}] /Count ${kids.length} >>`;
  let out = '%PDF-1.4\n%\xe2\xe3\xcf\xd3\n';
  const offsets: number[] = [];
  objects.forEach((body, i) => {
    offsets.push(out.length);
    out += `${i + 1} 0 obj\n${body}\nendobj\n`;
  });
  const xref = out.length;
  out += `xref\n0 ${objects.length + 1}\n0000000000 65535 f \n`;
  for (const o of offsets) out += `${String(o).padStart(10, '0')} 00000 n \n`;
  out += `trailer\n<< /Size ${objects.length + 1} /Root ${catalog} 0 R /Info ${info} 0 R >>\nstartxref\n${xref}\n%%EOF\n`;
  const bytes = new Uint8Array(out.length);
  for (let i = 0; i < out.length; i++) bytes[i] = out.charCodeAt(i) & 0xff;
  return bytes;
}
