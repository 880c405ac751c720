// `npm run eval:real -- DIR [--outer M --inner M --calib F --only CATEGORY --json]`: the detector on real photographs.
// Reads DIR/annotations.json (the format of shared/real-images: images[] with file, category, markers[{u, v, r_outer}]),
// runs a cold detection on every image and prints found / missed / false per category, then each miss with the test
// that ended the dark segment nearest to the annotated centre (Detector.explain).
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { createDetector, detectorWasmUrl, type Detector, type Target } from '@roundel/detector';
import type { CameraModel } from '@roundel/geometry';
import { loadCalibrationFile } from './calib-file.ts';
import { readLumaImage } from './images.ts';
import { locateTargets } from './locate.ts';
import { markdownTable } from './table.ts';

const usage = `usage: npm run eval:real -- DIR [options]

DIR holds annotations.json and the images it names. Per category: markers, found, missed, false detections
(a detection matches an annotated marker within half its outer radius), and every miss with its reason.

options:
  --outer M        outer ring diameter in metres (default 0.122)
  --inner M        inner ring diameter in metres (default 0.050)
  --calib FILE     camera calibration JSON; with it every found marker is also located (median range printed)
  --only CATEGORY  evaluate one category
  --json           print one JSON object instead of tables
  -h, --help       this text`;

/** One annotated marker: outer-ring centre and radius, px. */
export interface AnnotatedMarker {
  u: number;
  v: number;
  r_outer: number;
  r_inner?: number;
  kind?: string;
  real?: boolean;
}
export interface AnnotatedImage {
  file: string;
  category: string;
  resolution?: [number, number];
  markers: AnnotatedMarker[];
}

/** Parses an annotations.json text, naming what is wrong with it. */
export function parseAnnotations(text: string, source: string): AnnotatedImage[] {
  let data: unknown;
  try {
    data = JSON.parse(text);
  } catch (e) {
    throw new Error(`${source}: not JSON (${(e as Error).message})`);
  }
  const images = (data as { images?: unknown }).images;
  if (!Array.isArray(images)) throw new Error(`${source}: expected an object with an "images" array`);
  return images.map((im, i) => {
    const o = im as Partial<AnnotatedImage>;
    if (typeof o.file !== 'string' || typeof o.category !== 'string' || !Array.isArray(o.markers)) {
      throw new Error(`${source}: images[${i}] needs "file", "category" and "markers"`);
    }
    o.markers.forEach((m, j) => {
      if (![m.u, m.v, m.r_outer].every((x) => typeof x === 'number' && Number.isFinite(x)) || !(m.r_outer > 0)) {
        throw new Error(`${source}: images[${i}].markers[${j}] needs finite u, v and r_outer > 0`);
      }
    });
    return o as AnnotatedImage;
  });
}

export interface ImageEval {
  file: string;
  category: string;
  markers: number;
  found: number;
  falses: { u: number; v: number; rPx: number }[];
  misses: { u: number; v: number; rPx: number; reason: string; code: number | null }[];
  ms: number;
  rangesM: number[];
}

/** Matches detections to annotated markers (nearest first, gate half the annotated outer radius). */
export function matchDetections(markers: AnnotatedMarker[], targets: Target[]): { matched: boolean[]; falseIdx: number[] } {
  const pairs: { m: number; t: number; d: number }[] = [];
  markers.forEach((m, i) =>
    targets.forEach((t, j) => {
      const d = Math.hypot(t.outer.cx - m.u, t.outer.cy - m.v);
      if (d <= 0.5 * m.r_outer) pairs.push({ m: i, t: j, d });
    }),
  );
  pairs.sort((a, b) => a.d - b.d);
  const matched = markers.map(() => false),
    used = targets.map(() => false);
  for (const p of pairs) if (!matched[p.m] && !used[p.t]) ((matched[p.m] = true), (used[p.t] = true));
  // a detection near an annotated marker that another detection already matched (e.g. its inner disc) is not false either
  const near = (t: Target) => markers.some((m) => Math.hypot(t.outer.cx - m.u, t.outer.cy - m.v) <= 0.5 * m.r_outer);
  return { matched, falseIdx: targets.map((t, j) => (!used[j] && !near(t) ? j : -1)).filter((j) => j >= 0) };
}

export function evaluateImage(
  det: Detector,
  dir: string,
  im: AnnotatedImage,
  calib: CameraModel[],
  outerM: number,
  innerM: number,
): ImageEval {
  const img = readLumaImage(join(dir, im.file));
  det.reset();
  const t0 = performance.now();
  const { targets } = det.detect(img.luma, img.width, img.height);
  const ms = performance.now() - t0;
  const { matched, falseIdx } = matchDetections(im.markers, targets);
  const missed = im.markers.filter((_, i) => !matched[i]);
  const why = missed.length
    ? det.explain(
        img.luma,
        img.width,
        img.height,
        missed.map((m) => ({ u: m.u, v: m.v, rPx: m.r_outer })),
      )
    : [];
  const cam = calib.find((c) => c.width === img.width && c.height === img.height);
  const rangesM = cam ? locateTargets(cam, targets, outerM, innerM).map((l) => Math.hypot(...l.position)) : [];
  return {
    file: im.file,
    category: im.category,
    markers: im.markers.length,
    found: matched.filter(Boolean).length,
    falses: falseIdx.map((j) => ({
      u: targets[j].outer.cx,
      v: targets[j].outer.cy,
      rPx: Math.sqrt(targets[j].outer.a * targets[j].outer.b),
    })),
    misses: missed.map((m, i) => ({
      u: m.u,
      v: m.v,
      rPx: m.r_outer,
      reason: why[i].code === null ? 'no segment' : `${why[i].code} ${why[i].reason}`,
      code: why[i].code,
    })),
    ms,
    rangesM,
  };
}

function median(xs: number[]): number {
  if (!xs.length) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  return s[s.length >> 1];
}

async function main(argv: string[]): Promise<number> {
  let dir = '',
    outer = 0.122,
    inner = 0.05,
    only = '',
    json = false;
  const calib: CameraModel[] = [];
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '-h' || a === '--help') return (process.stdout.write(usage + '\n'), 0);
    else if (a === '--outer') outer = Number(value());
    else if (a === '--inner') inner = Number(value());
    else if (a === '--calib') calib.push(...loadCalibrationFile(value()));
    else if (a === '--only') only = value();
    else if (a === '--json') json = true;
    else if (a === '--') continue;
    else if (a.startsWith('-')) throw new Error(`unknown option ${a} (see --help)`);
    else if (dir) throw new Error(`one DIR only (got ${dir} and ${a})`);
    else dir = a;
  }
  if (!dir) throw new Error('no DIR given (see --help)');
  if (!(outer > 0 && outer <= 10) || !(inner > 0 && inner < outer))
    throw new Error(`--outer and --inner must be metres with 0 < inner < outer <= 10 (got ${outer}, ${inner})`);
  const images = parseAnnotations(readFileSync(join(dir, 'annotations.json'), 'utf8'), join(dir, 'annotations.json')).filter(
    (im) => !only || im.category === only,
  );
  if (!images.length) throw new Error(only ? `no image of category "${only}"` : 'annotations.json lists no images');
  const det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: outer, innerDiameterM: inner, track: false });
  const evals = images.map((im) => evaluateImage(det, dir, im, calib, outer, inner));
  const cats = [...new Set(evals.map((e) => e.category))];
  const perCat = cats.map((c) => {
    const es = evals.filter((e) => e.category === c);
    const sum = (f: (e: ImageEval) => number) => es.reduce((s, e) => s + f(e), 0);
    return {
      category: c,
      images: es.length,
      markers: sum((e) => e.markers),
      found: sum((e) => e.found),
      missed: sum((e) => e.markers - e.found),
      falses: sum((e) => e.falses.length),
      msMedian: median(es.map((e) => e.ms)),
      rangeMedianM: median(es.flatMap((e) => e.rangesM)),
    };
  });
  if (json) {
    process.stdout.write(JSON.stringify({ outer, inner, categories: perCat, images: evals }, null, 1) + '\n');
    return 0;
  }
  const rows: (string | number)[][] = [
    ['category', 'images', 'markers', 'found', 'missed', 'false', 'ms (median)', ...(calib.length ? ['range m (median)'] : [])],
  ];
  for (const c of perCat)
    rows.push([
      c.category,
      c.images,
      c.markers,
      c.found,
      c.missed,
      c.falses,
      c.msMedian.toFixed(1),
      ...(calib.length ? [Number.isFinite(c.rangeMedianM) ? c.rangeMedianM.toFixed(3) : '-'] : []),
    ]);
  process.stdout.write(`eval:real ${dir} (outer ${outer} m, inner ${inner} m, cold detection per image)\n\n${markdownTable(rows)}\n`);
  const misses = evals.flatMap((e) =>
    e.misses.map((m) => [e.category, e.file, m.u.toFixed(1), m.v.toFixed(1), m.rPx.toFixed(1), m.reason]),
  );
  if (misses.length)
    process.stdout.write(
      `\nmisses (the test that ended the dark segment nearest to the annotated centre):\n\n${markdownTable([['category', 'image', 'u', 'v', 'r px', 'why'], ...misses])}\n`,
    );
  const falses = evals.flatMap((e) => e.falses.map((f) => [e.category, e.file, f.u.toFixed(1), f.v.toFixed(1), f.rPx.toFixed(1)]));
  if (falses.length)
    process.stdout.write(`\nfalse detections:\n\n${markdownTable([['category', 'image', 'u', 'v', 'r px'], ...falses])}\n`);
  return 0;
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) {
  main(process.argv.slice(2)).then(
    (code) => (process.exitCode = code),
    (e) => {
      process.stderr.write(`eval:real: ${(e as Error).message}\n`);
      process.exitCode = 2;
    },
  );
}
