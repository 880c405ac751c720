// `npm run experiments`: the thesis's experiments (Table 6.2, Figures 6.1–6.4) re-run on rendered scenes through the
// real pipeline — the wasm detector and geometry, Node phones on the real hub's sockets, and the camera app in Chromium
// for frame rates — written as report/index.md with SVG plots, each next to what the thesis's own figure shows.
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { bars, chart, type Series } from './svg.ts';
import { browserFps, detectorTiming, RESOLUTIONS, type BrowserRow, type TimingRow } from './timing.ts';
import { handoffExperiment, precisionExperiment, type HandoffRun, type PrecisionRun } from './hub-runs.ts';

const USAGE = `usage: npm run experiments -- [--out DIR] [--quick] [--no-browser] [--seed N] [--replot]
  --out DIR      report folder (default ./report)
  --replot       only rewrite index.md and the plots from DIR/data.json of an earlier run
  --quick        fewer resolutions and frames, a coarser floor grid (about 2.5 min instead of 6)
  --no-browser   skip the camera app in Chromium (Table 6.2's camera row)
  --seed N       placement-error seed of the precision scene (default 2)`;

export interface Options {
  out: string;
  quick: boolean;
  browser: boolean;
  seed: number;
  replot?: boolean;
}

export function parseArgs(argv: string[]): Options {
  const o: Options = { out: 'report', quick: false, browser: true, seed: 2 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--quick') o.quick = true;
    else if (a === '--no-browser') o.browser = false;
    else if (a === '--replot') o.replot = true;
    else if (a === '--out' || a === '--seed') {
      const v = argv[++i];
      if (v === undefined || v.startsWith('--')) throw new Error(`${a} needs a value\n${USAGE}`);
      if (a === '--out') o.out = v;
      else {
        const n = Number(v);
        if (!Number.isInteger(n) || n < 1 || n > 1_000_000) throw new Error(`--seed must be an integer in [1, 1000000], got ${v}`);
        o.seed = n;
      }
    } else if (a === '--help' || a === '-h') throw Object.assign(new Error(USAGE), { usage: true });
    else throw new Error(`unknown option ${a}\n${USAGE}`);
  }
  return o;
}

const COLOURS: Record<string, string> = { r0c0: '#1f77b4', r0c1: '#d62728', both: '#2ca02c' };
const f1 = (x: number) => x.toFixed(1),
  f2 = (x: number) => x.toFixed(2);
const pct = (xs: number[], p: number) => {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.max(0, Math.ceil((p / 100) * s.length) - 1))] ?? NaN;
};

function table62(rows: TimingRow[], browser: BrowserRow[]): string {
  const head = `| | ${rows.map((r) => `${r.width} × ${r.height}`).join(' | ')} |\n|---|${rows.map(() => '---').join('|')}|\n`;
  const cam = `| Camera app in Chromium (fake camera at 30 fps), fps processed | ${rows
    .map((r) => {
      const b = browser.find((x) => x.width === r.width && x.height === r.height);
      return b ? `${f1(b.fps)} (${f2(b.msPerFrame.median)} ms/frame)` : '–';
    })
    .join(' | ')} |\n`;
  const files = `| Rendered frames, Node + wasm (detect + locate), tracking: fps mean ± σ (median ms) | ${rows.map((r) => `${r.fps.mean.toFixed(0)} ± ${r.fps.std.toFixed(0)} (${f2(r.msPerFrame.median)} ms)`).join(' | ')} |\n`;
  const search = `| Same frames, tracking off (every frame searched): fps mean ± σ (median ms) | ${rows.map((r) => `${r.searchFps.mean.toFixed(0)} ± ${r.searchFps.std.toFixed(0)} (${f2(r.searchMs.median)} ms)`).join(' | ')} |\n`;
  return head + cam + files + search;
}

function fig61(rows: TimingRow[]): string {
  return bars(
    rows.map((r) => ({
      label: `${r.width}×${r.height}`,
      bars: [
        { name: 'smooth motion (tracked)', colour: '#1f77b4', mean: r.msPerFrame.mean, std: r.msPerFrame.std },
        { name: 'jumpy: frame of the jump (every 4th)', colour: '#d62728', mean: r.jumpMs.mean, std: r.jumpMs.std },
        { name: 'jumpy: the frame after it', colour: '#ff9896', mean: r.afterJumpMs.mean, std: r.afterJumpMs.std },
        { name: 'jumpy: the other two', colour: '#9467bd', mean: r.trackedMs.mean, std: r.trackedMs.std },
        { name: 'every frame searched (tracking off)', colour: '#7f7f7f', mean: r.searchMs.mean, std: r.searchMs.std },
      ],
    })),
    { title: 'Fig 6.1 — processing time with interrupted tracking', xLabel: 'resolution', yLabel: 'ms per frame (mean ± σ)' },
  );
}

function fig62(h: HandoffRun): string {
  const series: Series[] = ['r0c0', 'r0c1'].map((slot) => ({
    name: `camera ${slot}`,
    colour: COLOURS[slot],
    style: 'dots',
    radius: 2.2,
    points: h.frames.filter((f) => f.slot === slot).map((f) => [f.order, f.ms] as [number, number]),
  }));
  const orderAt = (t: number) => h.frames.findIndex((f) => f.atMs >= t);
  const marks = h.events
    .filter((e) => e.kind === 'pause' || e.kind === 'resume')
    .map((e) => ({ x: Math.max(0, orderAt(e.timeMs)), label: `${e.kind} ${e.camera}`, colour: e.kind === 'resume' ? '#2ca02c' : '#999' }));
  return chart(series, {
    title: 'Fig 6.2 — processing time per frame, in order of arrival at the hub',
    xLabel: 'frame (arrival order at the hub)',
    yLabel: 'detect + locate, ms',
    marks,
    width: 900,
  });
}

function fig63(p: PrecisionRun, which: 'nominal' | 'registered'): string {
  const nodes = p.registered.nodes.length && which === 'registered' ? p.registered.nodes : p.nominal.nodes;
  const scale = 20;
  const series: Series[] = ['r0c0', 'r0c1'].map((slot) => ({
    name: `camera ${slot} (errors ×${scale})`,
    colour: COLOURS[slot],
    radius: 1.8,
    points: nodes.filter((n) => n.slot === slot).map((n) => n.truth),
  }));
  const arrows = nodes.map((n) => ({
    from: n.truth,
    to: [n.truth[0] + scale * (n.measured[0] - n.truth[0]), n.truth[1] + scale * (n.measured[1] - n.truth[1])] as [number, number],
    colour: COLOURS[n.slot],
  }));
  return chart(series, {
    title: `Fig 6.3 — error at each floor-grid node (${which === 'nominal' ? 'nominal camera placement' : 'after automatic registration'})`,
    xLabel: 'x, m (hub frame)',
    yLabel: 'y, m',
    equal: true,
    arrows,
    width: 900,
    height: 480,
  });
}

function fig64(p: PrecisionRun): string {
  const pts = (line: PrecisionRun['nominal']['line'], key: string) => {
    const out: Series[] = [];
    const light: Record<string, string> = { [COLOURS.r0c0]: '#9ecae1', [COLOURS.r0c1]: '#fc9272', [COLOURS.both]: '#a1d99b' };
    for (const [name, pred, colour] of [
      ['r0c0 only', (s: string[]) => s.join() === 'r0c0', COLOURS.r0c0],
      ['r0c1 only', (s: string[]) => s.join() === 'r0c1', COLOURS.r0c1],
      ['both (fused)', (s: string[]) => s.length > 1, COLOURS.both],
    ] as const)
      out.push({
        name: `${key}: ${name}`,
        colour: key === 'nominal grid' ? light[colour] : colour,
        radius: key === 'nominal grid' ? 1.5 : 2.2,
        points: line.filter((x) => pred(x.slots)).map((x) => [x.x, x.acrossM * 1000] as [number, number]),
      });
    return out;
  };
  return chart([...pts(p.nominal.line, 'nominal grid'), ...pts(p.registered.line, 'registered')], {
    title: 'Fig 6.4 — marker dragged along a straight line through two cameras: distance from the line',
    xLabel: 'x, m (hub frame)',
    yLabel: 'distance from the true line, mm',
    width: 900,
  });
}

/** Median error of the nearer and the farther half of the nodes (distance from the origin camera). */
function growth(nodes: PrecisionRun['nominal']['nodes']): string {
  const d = (n: (typeof nodes)[number]) => Math.hypot(n.truth[0], n.truth[1]);
  const s = [...nodes].sort((a, b) => d(a) - d(b));
  const half = Math.floor(s.length / 2);
  const med = (xs: typeof nodes) =>
    pct(
      xs.map((x) => x.errorM * 1000),
      50,
    );
  return `median ${f2(med(s.slice(0, half)))} mm on the nodes nearer the origin, ${f2(med(s.slice(half)))} mm on the farther half`;
}

function grows(nodes: PrecisionRun['nominal']['nodes']): boolean {
  const d = (n: (typeof nodes)[number]) => Math.hypot(n.truth[0], n.truth[1]);
  const s = [...nodes].sort((a, b) => d(a) - d(b));
  const half = Math.floor(s.length / 2);
  return (
    pct(
      s.slice(half).map((x) => x.errorM),
      50,
    ) >
    pct(
      s.slice(0, half).map((x) => x.errorM),
      50,
    )
  );
}

function stats(xs: number[]): string {
  return `median ${f2(pct(xs, 50))} mm, p95 ${f2(pct(xs, 95))} mm, max ${f2(Math.max(...xs))} mm (${xs.length})`;
}

function writeReport(
  dir: string,
  o: Options,
  timing: TimingRow[],
  browser: BrowserRow[],
  h: HandoffRun,
  p: PrecisionRun,
  elapsedS: number,
): void {
  mkdirSync(dir, { recursive: true });
  writeFileSync(join(dir, 'fig6-1-interrupted.svg'), fig61(timing));
  writeFileSync(join(dir, 'fig6-2-handoff.svg'), fig62(h));
  writeFileSync(join(dir, 'fig6-3-grid-nominal.svg'), fig63(p, 'nominal'));
  writeFileSync(join(dir, 'fig6-3-grid-registered.svg'), fig63(p, 'registered'));
  writeFileSync(join(dir, 'fig6-4-line.svg'), fig64(p));
  const jumpRatio = timing.map((r) => r.jumpMs.mean / r.msPerFrame.mean);
  const peaks = h.frames.filter((f) => f.fullScan);
  const resumes = h.events.filter((e) => e.kind === 'resume');
  const afterResume = peaks.filter((f) =>
    resumes.some((e) => e.camera === f.slot && f.atMs >= e.timeMs && f.atMs - e.timeMs < 1500),
  ).length;
  const err = (n: PrecisionRun['nominal']['nodes'], slot?: string) => n.filter((x) => !slot || x.slot === slot).map((x) => x.errorM * 1000);
  const centre = (n: PrecisionRun['nominal']['nodes'], inner: boolean) =>
    n.filter((x) => x.centreDistFrac < 0.5 === inner).map((x) => x.errorM * 1000);
  const lineOffset = (line: PrecisionRun['nominal']['line'], slot: string) => {
    const ys = line.filter((x) => x.slots.join() === slot).map((x) => x.acrossM * 1000);
    return ys.length ? ys.reduce((a, b) => a + b, 0) / ys.length : NaN;
  };
  const lineSpread = (line: PrecisionRun['nominal']['line']) => line.map((x) => Math.abs(x.acrossM * 1000));
  const md = `# Roundel — the thesis's experiments, re-run

Generated by \`npm run experiments${o.quick ? ' -- --quick' : ''}\` in ${elapsedS.toFixed(0)} s on this machine (shared, 2 cores: timings are noisy). Scenes are rendered by
\`@roundel/scene\` (multicam.ts): downward cameras 1.5 m above the floor, 640 × 480 unless stated, 60° horizontal field of
view (the camera app's uncalibrated model), 122 mm markers. The thesis (RobotTracker, 2014) ran on a Samsung Galaxy S4
Mini and an HTC Desire; our numbers come from a desktop CPU, so compare shapes and ratios, not absolute values.

## Table 6.2 — frames per second by resolution

${table62(timing, browser)}
*The thesis:* camera mode 11.22 ± 3.59 fps at 800 × 600 and 13.09 ± 4.41 at 640 × 480; file mode (JPEGs from disk)
30.99 ± 8.40, 43.92 ± 12.48 and 92.59 ± 26.77 fps at 800 × 600, 640 × 480 and 400 × 300: frame retrieval took most of
the time, the camera capped the rate near 30 fps, and the rate fluctuated by a third or more.
*Here:* the camera row is the camera app in Chromium fed by its fake camera at 30 fps${browser.length ? `: ${browser.map((b) => `${f1(b.fps)} fps at ${b.width} × ${b.height}`).join(', ')} — the camera's rate, as in the thesis, not the detector's (${browser.map((b) => f2(b.msPerFrame.median)).join(' / ')} ms per frame in the worker)` : ' (not run: --no-browser)'}.
The other rows are the detector alone on rendered frames of one moving marker (the thesis's file mode without JPEG
decoding): while tracking, the cost hardly depends on the resolution (${timing.map((r) => f2(r.msPerFrame.median)).join(' / ')} ms), because
the search starts where the marker was; searched from scratch it grows with the pixel count
(${timing.map((r) => f2(r.searchMs.median)).join(' / ')} ms). σ is the frame-to-frame fluctuation (periodic full scans, the shared machine).

## Figure 6.1 — processing time with interrupted tracking

![Fig 6.1](fig6-1-interrupted.svg)

*The thesis:* on series where the target jumped unexpectedly every fourth frame, processing times grew rapidly on the
frames after a jump, with a large standard deviation: re-finding the target costs much more than tracking it, and
more at higher resolution.
*Here:* the same experiment on rendered sequences (the marker jumps to a random spot every fourth frame and drifts on
from there), next to the same marker moving smoothly. The frame of a jump costs ${jumpRatio.map((x, i) => `${x.toFixed(1)}× (${timing[i].width}×${timing[i].height})`).join(', ')}
the time of a smoothly tracked frame (${timing.map((r) => `${f2(r.jumpMs.mean)} ± ${f2(r.jumpMs.std)} vs ${f2(r.msPerFrame.mean)} ms`).join('; ')}): the search
starts where the marker was, misses, and falls back to scanning the image — the thesis's effect, growing with the
resolution and with a large σ. The frame after a jump is slow too (${timing.map((r) => f2(r.afterJumpMs.mean)).join(' / ')} ms): the detector's
constant-velocity prediction extrapolates the jump and misses once more. The other two frames of each group of four take
${timing.map((r) => f2(r.trackedMs.mean)).join(' / ')} ms, ${timing.every((r) => r.trackedMs.mean > 1.5 * r.msPerFrame.mean) ? 'more than smooth tracking' : 'about as long as smooth tracking'}${
    timing.filter((r) => r.trackedMs.mean > r.searchMs.mean).length
      ? `; at ${timing
          .filter((r) => r.trackedMs.mean > r.searchMs.mean)
          .map((r) => `${r.width}×${r.height}`)
          .join(
            ', ',
          )} even more than searching every frame with tracking off (grey) — a finding for the detector's tracking fallback, not a property of the experiment`
      : ''
  }.

## Figure 6.2 — processing time around hand-offs

![Fig 6.2](fig6-2-handoff.svg)

*The thesis:* frames in the order they reached the server while the target went from the first camera to the second,
back, and to the second again; peaks around frames 20, 55 and 110 were the slow initial searches when the target
entered (or re-entered) a camera's view; between them most frames came from one device, with a few from the previous
camera just after each transfer (the overlap).
*Here:* two Node phones (real detector on rendered video) on the real hub, which pauses the idle camera and resumes it
when the target nears the shared edge (green dashed lines: resume, grey: pause). ${h.frames.length} frames processed,
${peaks.length} of them full-frame scans (a camera searching: after a resume until the target is in its view, and while
it runs with nothing to track before the hub pauses it; plus the detector's periodic full scan); ${afterResume} of those came
from a camera within 1.5 s after the hub resumed it — the thesis's peaks — while the other camera kept tracking through
the overlap, so the search cost no pose.

## Figure 6.3 — precision on a floor grid

![Fig 6.3 nominal](fig6-3-grid-nominal.svg)
![Fig 6.3 registered](fig6-3-grid-registered.svg)

Marker put down on every junction of a ${Math.round(p.tileM * 1000)} mm tile grid that a camera sees whole; each camera
measured on its own (five frames per node) through the hub; arrows are the errors ×20. Two cameras with unknown
placement errors (${p.registration.map((r) => `${r.slot}: ${f2(r.placedYawDeg)}°, ${f1(r.placedMm)} mm`).join('; ')}).

| | all nodes | camera r0c0 | camera r0c1 | centre half of the image | outer part |
|---|---|---|---|---|---|
| nominal grid placement | ${stats(err(p.nominal.nodes))} | ${stats(err(p.nominal.nodes, 'r0c0'))} | ${stats(err(p.nominal.nodes, 'r0c1'))} | ${stats(centre(p.nominal.nodes, true))} | ${stats(centre(p.nominal.nodes, false))} |
| after automatic registration | ${stats(err(p.registered.nodes))} | ${stats(err(p.registered.nodes, 'r0c0'))} | ${stats(err(p.registered.nodes, 'r0c1'))} | ${stats(centre(p.registered.nodes, true))} | ${stats(centre(p.registered.nodes, false))} |

Registration recovered the placement to ${p.registration.map((r) => `${r.slot} yaw ${r.yawErrDeg.toFixed(3)}°, ${f2(r.posErrMm)} mm`).join('; ')}.

*The thesis:* junctions of a 20.1 cm tile floor, two cameras ~2 m up 66 cm apart, in a custom coordinate system from
four markers: errors within about a centimetre, growing with the distance from that system's origin (the four-marker
transform's error accumulates) and towards the frame edges (an imperfect lens model), and systematically large in the
worse-calibrated camera.
*Here:* the origin camera (r0c0) defines the frame, so its errors are only the detector's; the second camera's nominal
errors come from the yaw and offset the grid does not know (${growth(p.nominal.nodes.filter((n) => n.slot === 'r0c1'))}${grows(p.nominal.nodes.filter((n) => n.slot === 'r0c1')) ? ": they grow with the distance from the origin, like the thesis's accumulating transform error" : ": the yaw turns the view about that camera's own centre, so the error field rotates across its view (see the arrows) instead of growing steadily from the origin as the thesis's four-marker transform error did"}).
Automatic registration removes it (${growth(p.registered.nodes.filter((n) => n.slot === 'r0c1'))}). With an exact lens model the edge
effect is small: compare the centre and outer columns.

## Figure 6.4 — a straight line across two cameras

![Fig 6.4](fig6-4-line.svg)

Marker dragged at 0.2 m/s along a straight line through both views, both phones on the hub with hand-off; the plot is
each pose's distance from the true line (the thesis magnified its y axis the same way). Mean offset from the line,
nominal placement: r0c0 ${f2(lineOffset(p.nominal.line, 'r0c0'))} mm, r0c1 ${f2(lineOffset(p.nominal.line, 'r0c1'))} mm; after registration:
r0c0 ${f2(lineOffset(p.registered.line, 'r0c0'))} mm, r0c1 ${f2(lineOffset(p.registered.line, 'r0c1'))} mm. |distance| over all poses: nominal ${stats(lineSpread(p.nominal.line))}; registered ${stats(lineSpread(p.registered.line))}.

*The thesis:* the precision along the line stayed constant, but the second camera's results were offset from the
first's, most likely from imprecise alignment of the cameras with the coordinate system; the two cameras' segments
overlapped in x because the second camera's first results arrived before the first camera's last.
*Here:* with the nominal grid the second camera's segment is offset and tilted the same way (its unknown yaw and
offset); after automatic registration both cameras lie on the line within a fraction of a millimetre, and the fused
poses in the overlap lie between them.
`;
  writeFileSync(join(dir, 'index.md'), md);
  writeFileSync(
    join(dir, 'data.json'),
    JSON.stringify({ options: o, elapsedS, timing, browser, handoff: h, precision: { ...p, scene: undefined } }, null, 1),
  );
}

async function main(): Promise<void> {
  let o: Options;
  try {
    o = parseArgs(process.argv.slice(2));
  } catch (e) {
    console.error((e as Error).message);
    process.exit((e as { usage?: boolean }).usage ? 0 : 2);
  }
  const t0 = Date.now();
  const log = (l: string) => console.error(`[experiments ${((Date.now() - t0) / 1000).toFixed(0)} s] ${l}`);
  if (o.replot) {
    const file = join(resolve(o.out), 'data.json');
    if (!existsSync(file)) throw new Error(`--replot: no ${file} (run the experiments first)`);
    const d = JSON.parse(readFileSync(file, 'utf8'));
    writeReport(resolve(o.out), d.options, d.timing, d.browser, d.handoff, d.precision, d.elapsedS ?? NaN);
    log(`report rewritten in ${resolve(o.out)}`);
    return;
  }
  const work = mkdtempSync(join(tmpdir(), 'roundel-experiments-'));
  try {
    const res = o.quick ? RESOLUTIONS.filter(([w]) => w <= 800) : RESOLUTIONS;
    const timing = await detectorTiming(res, o.quick ? 16 : 40, o.quick ? 3 : 6, log);
    const browser = o.browser ? await browserFps(o.quick ? [[640, 480]] : res.filter(([w]) => w <= 1280), work, o.quick ? 3 : 4, log) : [];
    const handoff = await handoffExperiment(work, log);
    const precision = await precisionExperiment(work, o.quick ? 0.402 : 0.201, o.seed, log);
    const out = resolve(o.out);
    writeReport(out, o, timing, browser, handoff, precision, (Date.now() - t0) / 1000);
    log(`report written to ${join(out, 'index.md')}`);
  } finally {
    rmSync(work, { recursive: true, force: true });
  }
}

if (process.argv[1] && import.meta.url.endsWith(process.argv[1].split('/').pop() ?? '')) await main();
