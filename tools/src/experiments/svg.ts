// Small dependency-free SVG charts for the experiments report: scatter/line series, bars with error bars, arrows.

export interface Series {
  name: string;
  colour: string;
  points: [number, number][];
  /** 'dots' (default), 'line' or 'both'. */
  style?: 'dots' | 'line' | 'both';
  radius?: number;
}

export interface Mark {
  x: number;
  label: string;
  colour?: string;
}

export interface ChartOptions {
  title: string;
  xLabel: string;
  yLabel: string;
  width?: number;
  height?: number;
  xRange?: [number, number];
  yRange?: [number, number];
  /** Vertical marks (e.g. hand-off events). */
  marks?: Mark[];
  /** Equal scale on both axes (floor maps). */
  equal?: boolean;
  /** Arrows [x, y, dx, dy] drawn in data units (error vectors). */
  arrows?: { from: [number, number]; to: [number, number]; colour: string }[];
}

const esc = (s: string) => s.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');

function niceTicks(lo: number, hi: number, n = 6): number[] {
  const span = hi - lo || 1;
  const step0 = span / n;
  const mag = 10 ** Math.floor(Math.log10(step0));
  const step = [1, 2, 2.5, 5, 10].map((k) => k * mag).find((s) => s >= step0) ?? step0;
  const out: number[] = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return out;
}

const fmt = (v: number) =>
  Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 10 ? v.toFixed(1).replace(/\.0$/, '') : String(Number(v.toPrecision(3)));

function frame(o: ChartOptions, xs: number[], ys: number[]) {
  const W = o.width ?? 720,
    H = o.height ?? 420,
    L = 70,
    R = 20,
    T = 40,
    B = 55;
  let [x0, x1] = o.xRange ?? [Math.min(...xs), Math.max(...xs)];
  let [y0, y1] = o.yRange ?? [Math.min(...ys), Math.max(...ys)];
  if (!(x1 > x0)) {
    x0 -= 1;
    x1 += 1;
  }
  if (!(y1 > y0)) {
    y0 -= 1;
    y1 += 1;
  }
  if (!o.yRange) {
    const pad = (y1 - y0) * 0.05;
    y0 -= pad;
    y1 += pad;
  }
  let pw = W - L - R,
    ph = H - T - B;
  if (o.equal) {
    const s = Math.min(pw / (x1 - x0), ph / (y1 - y0));
    pw = s * (x1 - x0);
    ph = s * (y1 - y0);
  }
  const sx = (x: number) => L + ((x - x0) / (x1 - x0)) * pw;
  const sy = (y: number) => T + ph - ((y - y0) / (y1 - y0)) * ph;
  const parts: string[] = [];
  parts.push(`<rect x="${L}" y="${T}" width="${pw}" height="${ph}" fill="#fff" stroke="#444"/>`);
  for (const t of niceTicks(x0, x1))
    parts.push(
      `<line x1="${sx(t)}" y1="${T}" x2="${sx(t)}" y2="${T + ph}" stroke="#eee"/><text x="${sx(t)}" y="${T + ph + 16}" font-size="11" text-anchor="middle">${fmt(t)}</text>`,
    );
  for (const t of niceTicks(y0, y1))
    parts.push(
      `<line x1="${L}" y1="${sy(t)}" x2="${L + pw}" y2="${sy(t)}" stroke="#eee"/><text x="${L - 6}" y="${sy(t) + 4}" font-size="11" text-anchor="end">${fmt(t)}</text>`,
    );
  parts.push(`<text x="${L + pw / 2}" y="${T + ph + 40}" font-size="13" text-anchor="middle">${esc(o.xLabel)}</text>`);
  parts.push(
    `<text x="16" y="${T + ph / 2}" font-size="13" text-anchor="middle" transform="rotate(-90 16 ${T + ph / 2})">${esc(o.yLabel)}</text>`,
  );
  parts.push(`<text x="${L}" y="22" font-size="15" font-weight="bold">${esc(o.title)}</text>`);
  return { W: o.equal ? L + pw + R : W, H: o.equal ? T + ph + B : H, L, T, pw, ph, sx, sy, parts, x0, x1, y0, y1 };
}

function legend(parts: string[], items: { name: string; colour: string }[], x: number, y: number): void {
  items.forEach((it, i) =>
    parts.push(
      `<rect x="${x}" y="${y + i * 16 - 9}" width="10" height="10" fill="${it.colour}"/><text x="${x + 14}" y="${y + i * 16}" font-size="11">${esc(it.name)}</text>`,
    ),
  );
}

/** Scatter / line chart. */
export function chart(series: Series[], o: ChartOptions): string {
  const xs = series.flatMap((s) => s.points.map((p) => p[0])).concat(o.arrows?.flatMap((a) => [a.from[0], a.to[0]]) ?? []);
  const ys = series.flatMap((s) => s.points.map((p) => p[1])).concat(o.arrows?.flatMap((a) => [a.from[1], a.to[1]]) ?? []);
  const f = frame(o, xs.length ? xs : [0, 1], ys.length ? ys : [0, 1]);
  const { parts, sx, sy } = f;
  const clip = `<clipPath id="plot"><rect x="${f.L}" y="${f.T}" width="${f.pw}" height="${f.ph}"/></clipPath>`;
  parts.push(clip, '<g clip-path="url(#plot)">');
  for (const m of o.marks ?? [])
    parts.push(
      `<line x1="${sx(m.x)}" y1="${f.T}" x2="${sx(m.x)}" y2="${f.T + f.ph}" stroke="${m.colour ?? '#999'}" stroke-dasharray="4 3"/><text x="${sx(m.x) + 3}" y="${f.T + 12}" font-size="10" fill="${m.colour ?? '#666'}">${esc(m.label)}</text>`,
    );
  for (const s of series) {
    const style = s.style ?? 'dots';
    if (style !== 'dots' && s.points.length > 1)
      parts.push(
        `<polyline fill="none" stroke="${s.colour}" stroke-width="1.5" points="${s.points.map((p) => `${sx(p[0]).toFixed(1)},${sy(p[1]).toFixed(1)}`).join(' ')}"/>`,
      );
    if (style !== 'line')
      for (const p of s.points)
        parts.push(`<circle cx="${sx(p[0]).toFixed(1)}" cy="${sy(p[1]).toFixed(1)}" r="${s.radius ?? 2}" fill="${s.colour}"/>`);
  }
  for (const a of o.arrows ?? [])
    parts.push(
      `<line x1="${sx(a.from[0]).toFixed(1)}" y1="${sy(a.from[1]).toFixed(1)}" x2="${sx(a.to[0]).toFixed(1)}" y2="${sy(a.to[1]).toFixed(1)}" stroke="${a.colour}" stroke-width="1.5"/><circle cx="${sx(a.to[0]).toFixed(1)}" cy="${sy(a.to[1]).toFixed(1)}" r="1.8" fill="${a.colour}"/>`,
    );
  parts.push('</g>');
  legend(parts, series, f.L + f.pw - 170, f.T + 16);
  return `<svg xmlns="http://www.w3.org/2000/svg" width="${f.W}" height="${f.H}" viewBox="0 0 ${f.W} ${f.H}" font-family="sans-serif">${parts.join('')}</svg>\n`;
}

export interface BarGroup {
  label: string;
  bars: { name: string; colour: string; mean: number; std: number }[];
}

/** Grouped bars with ±1σ error bars. */
export function bars(groups: BarGroup[], o: Omit<ChartOptions, 'xRange' | 'marks' | 'arrows' | 'equal'>): string {
  const top = Math.max(...groups.flatMap((g) => g.bars.map((b) => b.mean + b.std)), 1e-9);
  const f = frame({ ...o, xRange: [0, groups.length], yRange: [0, top * 1.1] }, [0, groups.length], [0, top]);
  const { parts, sx, sy } = f;
  // group labels replace the numeric x ticks
  const keep = parts.filter((p) => !p.includes('text-anchor="middle">') || p.includes(esc(o.xLabel)) || p.includes('font-size="13"'));
  parts.length = 0;
  parts.push(...keep);
  groups.forEach((g, gi) => {
    const n = g.bars.length,
      w = 0.8 / n;
    g.bars.forEach((b, bi) => {
      const xa = gi + 0.1 + bi * w;
      parts.push(
        `<rect x="${sx(xa).toFixed(1)}" y="${sy(b.mean).toFixed(1)}" width="${(sx(xa + w * 0.9) - sx(xa)).toFixed(1)}" height="${(sy(0) - sy(b.mean)).toFixed(1)}" fill="${b.colour}"/>`,
      );
      const cx = sx(xa + w * 0.45);
      parts.push(
        `<line x1="${cx}" y1="${sy(b.mean + b.std)}" x2="${cx}" y2="${sy(Math.max(0, b.mean - b.std))}" stroke="#000"/><line x1="${cx - 4}" y1="${sy(b.mean + b.std)}" x2="${cx + 4}" y2="${sy(b.mean + b.std)}" stroke="#000"/>`,
      );
      parts.push(`<text x="${cx}" y="${sy(b.mean + b.std) - 4}" font-size="10" text-anchor="middle">${fmt(b.mean)}</text>`);
    });
    parts.push(`<text x="${sx(gi + 0.5)}" y="${f.T + f.ph + 16}" font-size="11" text-anchor="middle">${esc(g.label)}</text>`);
  });
  const names = groups[0]?.bars.map((b) => ({ name: b.name, colour: b.colour })) ?? [];
  legend(parts, names, f.L + 10, f.T + 16);
  return `<svg xmlns="http://www.w3.org/2000/svg" width="${f.W}" height="${f.H}" viewBox="0 0 ${f.W} ${f.H}" font-family="sans-serif">${parts.join('')}</svg>\n`;
}
