import { fmt, textWidthEm, type Page } from './page.ts';

function esc(t: string): string {
  return t.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');
}

/** One page as an exact-size SVG: width/height in mm and a viewBox in mm, so 1 user unit = 1 mm. */
export function pageToSVG(page: Page): string {
  const out: string[] = [];
  out.push(`<?xml version="1.0" encoding="UTF-8"?>`);
  out.push(
    `<svg xmlns="http://www.w3.org/2000/svg" width="${fmt(page.widthMm)}mm" height="${fmt(page.heightMm)}mm" viewBox="0 0 ${fmt(page.widthMm)} ${fmt(page.heightMm)}">`,
  );
  out.push(`<title>${esc(page.title)}</title>`);
  out.push(`<rect x="0" y="0" width="${fmt(page.widthMm)}" height="${fmt(page.heightMm)}" fill="#fff"/>`);
  for (const s of page.shapes) {
    switch (s.kind) {
      case 'disc':
        out.push(`<circle cx="${fmt(s.cx)}" cy="${fmt(s.cy)}" r="${fmt(s.r)}" fill="${s.white ? '#fff' : '#000'}"/>`);
        break;
      case 'annulus':
        out.push(`<circle cx="${fmt(s.cx)}" cy="${fmt(s.cy)}" r="${fmt(s.rOuter)}" fill="#000"/>`);
        out.push(`<circle cx="${fmt(s.cx)}" cy="${fmt(s.cy)}" r="${fmt(s.rInner)}" fill="#fff"/>`);
        break;
      case 'sector': {
        const pt = (r: number, a: number) => `${fmt(s.cx + r * Math.cos(a))} ${fmt(s.cy + r * Math.sin(a))}`;
        const large = s.a1 - s.a0 > Math.PI ? 1 : 0;
        out.push(
          `<path d="M ${pt(s.r1, s.a0)} A ${fmt(s.r1)} ${fmt(s.r1)} 0 ${large} 1 ${pt(s.r1, s.a1)} L ${pt(s.r0, s.a1)} A ${fmt(s.r0)} ${fmt(s.r0)} 0 ${large} 0 ${pt(s.r0, s.a0)} Z" fill="${s.black ? '#000' : '#fff'}"/>`,
        );
        break;
      }
      case 'bar':
        out.push(`<rect x="${fmt(s.x)}" y="${fmt(s.y)}" width="${fmt(s.w)}" height="${fmt(s.h)}" fill="#000"/>`);
        break;
      case 'frame': {
        const g = Math.round(s.grey * 255);
        out.push(
          `<rect x="${fmt(s.x)}" y="${fmt(s.y)}" width="${fmt(s.w)}" height="${fmt(s.h)}" fill="none" stroke="rgb(${g},${g},${g})" stroke-width="${fmt(s.strokeMm)}"${s.dashMm ? ` stroke-dasharray="${fmt(s.dashMm)} ${fmt(s.dashMm)}"` : ''}/>`,
        );
        break;
      }
      case 'line':
        out.push(
          `<line x1="${fmt(s.x1)}" y1="${fmt(s.y1)}" x2="${fmt(s.x2)}" y2="${fmt(s.y2)}" stroke="#000" stroke-width="${fmt(s.strokeMm)}"/>`,
        );
        break;
      case 'text': {
        const x = s.anchor === 'middle' ? s.x - (textWidthEm(s.text) * s.sizeMm) / 2 : s.x;
        out.push(
          `<text x="${fmt(x)}" y="${fmt(s.y)}" font-family="Helvetica, Arial, sans-serif" font-size="${fmt(s.sizeMm)}">${esc(s.text)}</text>`,
        );
        break;
      }
    }
  }
  out.push('</svg>');
  return out.join('\n') + '\n';
}
