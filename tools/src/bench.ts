// `npm run bench`: detector speed on rendered cluttered frames (Node + wasm, one core), as a table of medians and p95s.
import { existsSync, readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { performance } from 'node:perf_hooks';
import { pathToFileURL } from 'node:url';
import { createDetector, decodeIds, defaultIdOptions, detectorWasmUrl, makeIdSet, type Target } from '@roundel/detector';
import {
  createRng,
  facingCamera,
  makeCamera,
  randomMarkerScene,
  renderScene,
  type CameraModel,
  type ScenePlanar,
  type Vec3,
} from '@roundel/scene';
import { numberArg } from './cli-args.ts';
import { locateTargets } from './locate.ts';

const OUTER = 0.122,
  INNER = 0.05;
const resolutions: [number, number][] = [
  [640, 480],
  [1280, 720],
  [1920, 1080],
];
const counts = [0, 1, 20, 50];
const SEQUENCE = 5; // frames per scene (coprime with the periodic full scan); markers move a few pixels between them
let quick = false; // --quick: 5 rounds (passes over each sequence) instead of 25, fewer ID-decoding repetitions

const usage = `usage: npm run bench -- [options]

Detector speed on rendered cluttered frames (640x480 to 1920x1080, 0 to 50 markers among distractors), cold (every
frame a full scan) and tracking, then the cost of ID decoding per target.

options:
  --quick               5 rounds instead of 25
  --rounds N            passes over each 5-frame sequence (default 25)
  --mode M              cold, tracking or both (default both)
  --best-of K           cold rows: time each frame K times on each detector (interleaved) and keep its fastest
                        time, so a busy spell of a shared machine is not taken for the detector's cost; the medians
                        are then over frames of these (default 1; tracking rows time each frame once, as a
                        second pass over a frame would start from the tracks of the first)
  --baseline DIR        also time the detector of another checkout DIR (its packages/detector wrapper and
                        build/detector.wasm; build it there first) on the same frames, interleaved frame by frame,
                        and print per row the ratio of the median times (this / baseline) and the median ratio
                        per mode; e.g. git worktree add ../base 65fcf37 && (cd ../base && npm ci && npm run build:wasm)
  --baseline-wasm FILE  the same with this checkout's wrapper and another detector.wasm (same record layout)
  -h, --help            this text`;

function quantile(xs: number[], q: number): number {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}

/** A cluttered frame sequence with `count` markers spread over a grid of cells and distractors in the rest. */
export function sequence(cam: CameraModel, count: number, seed: number) {
  const rng = createRng(seed);
  const cols = Math.max(1, Math.ceil(Math.sqrt((count || 1) * (cam.width / cam.height))));
  const rows = Math.max(1, Math.ceil((count || 1) / cols));
  const cellW = cam.width / cols,
    cellH = cam.height / rows;
  // Apparent outer radius ≈ 28 % of the smaller cell side, so markers never overlap.
  const radiusPx = Math.min(0.28 * Math.min(cellW, cellH), 120);
  const z = ((OUTER / 2) * cam.fx) / radiusPx;
  const place = (u: number, v: number, depth: number): Vec3 => [((u - cam.cx) / cam.fx) * depth, ((v - cam.cy) / cam.fy) * depth, depth];
  const markers: { u: number; v: number; tilt: number; axis: number; du: number; dv: number }[] = [];
  for (let i = 0; i < count; i++) {
    const r = Math.floor(i / cols),
      c = i % cols;
    markers.push({
      u: (c + 0.5) * cellW + (rng() - 0.5) * 0.2 * cellW,
      v: (r + 0.5) * cellH + (rng() - 0.5) * 0.2 * cellH,
      tilt: rng() * 0.7,
      axis: rng() * Math.PI,
      du: (rng() - 0.5) * 6,
      dv: (rng() - 0.5) * 6,
    });
  }
  // Distractors: round letters, wrong-ratio rings and discs scattered at the same scale.
  const distractors: ScenePlanar[] = [];
  const nd = 12;
  for (let i = 0; i < nd; i++) {
    const p = place(rng() * cam.width, rng() * cam.height, z * 1.3);
    const kind = i % 3;
    if (kind === 0)
      distractors.push({ kind: 'strokes', position: p, R: facingCamera(p, 0.2, i, 0), text: 'OCe8', letterHeightM: 0.05, paperM: 0 });
    else if (kind === 1)
      distractors.push({
        kind: 'ring',
        position: p,
        R: facingCamera(p, 0.3, i, 0),
        outerDiameterM: 0.09,
        innerDiameterM: 0.055,
        paperM: 0,
      });
    else distractors.push({ kind: 'disc', position: p, R: facingCamera(p, 0.3, i, 0), outerDiameterM: 0.06, paperM: 0 });
  }
  const frames = [];
  for (let f = 0; f < SEQUENCE; f++) {
    const objects: ScenePlanar[] = [...distractors];
    for (const m of markers) {
      const p = place(m.u + m.du * f, m.v + m.dv * f, z);
      objects.push({ kind: 'roundel', position: p, R: facingCamera(p, m.tilt, m.axis, 0), outerDiameterM: OUTER, innerDiameterM: INNER });
    }
    frames.push(renderScene({ camera: cam, objects, floorTexture: true, noiseSigma: 2, supersample: 2, seed: seed * 10 + f }));
  }
  return frames;
}

/** What the bench needs of a detector: this checkout's, or another checkout's wrapper with its own wasm. */
interface BenchDetector {
  detect(luma: Uint8Array, width: number, height: number): { targets: unknown[]; stats: { pixelsVisited: number } };
  reset(): void;
}
type DetectorFactory = (o: { outerDiameterM: number; innerDiameterM: number; track: boolean }) => Promise<BenchDetector>;

/**
 * The baseline of `--baseline DIR` (DIR's own packages/detector wrapper and build/detector.wasm, so a checkout from
 * before a wrapper change still loads) or `--baseline-wasm FILE` (this checkout's wrapper with FILE).
 */
async function loadBaseline(dir: string, wasmFile: string): Promise<{ name: string; create: DetectorFactory }> {
  if (wasmFile) {
    if (!existsSync(wasmFile)) throw new Error(`--baseline-wasm: no file ${wasmFile}`);
    const bytes = readFileSync(wasmFile);
    return { name: wasmFile, create: (o) => createDetector(bytes, o) };
  }
  const entry = join(resolve(dir), 'packages', 'detector', 'src', 'index.ts');
  const wasmPath = join(resolve(dir), 'packages', 'detector', 'build', 'detector.wasm');
  if (!existsSync(entry)) throw new Error(`--baseline: ${dir} is not a Roundel checkout (no ${entry})`);
  if (!existsSync(wasmPath)) throw new Error(`--baseline: no ${wasmPath}; build it in that checkout first (npm ci && npm run build:wasm)`);
  const mod = (await import(pathToFileURL(entry).href)) as {
    createDetector?: (wasm: Uint8Array, o: object) => Promise<BenchDetector>;
  };
  if (typeof mod.createDetector !== 'function') throw new Error(`--baseline: ${entry} exports no createDetector`);
  const bytes = readFileSync(wasmPath);
  const create = mod.createDetector;
  return { name: dir, create: (o) => create(bytes, o) };
}

function parseArgs(argv: string[]) {
  let baselineDir = '',
    baselineWasm = '',
    rounds = 0,
    bestOf = 1,
    modes: ('cold' | 'tracking')[] = ['cold', 'tracking'],
    quick = false,
    help = false;
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '-h' || a === '--help') help = true;
    else if (a === '--quick') quick = true;
    else if (a === '--baseline') baselineDir = value();
    else if (a === '--baseline-wasm') baselineWasm = value();
    else if (a === '--rounds') {
      rounds = numberArg(a, value());
      if (!Number.isInteger(rounds) || rounds < 1 || rounds > 1000) throw new Error(`--rounds: expected an integer 1..1000, got ${rounds}`);
    } else if (a === '--best-of') {
      bestOf = numberArg(a, value());
      if (!Number.isInteger(bestOf) || bestOf < 1 || bestOf > 100) throw new Error(`--best-of: expected an integer 1..100, got ${bestOf}`);
    } else if (a === '--mode') {
      const v = value();
      if (v !== 'cold' && v !== 'tracking' && v !== 'both')
        throw new Error(`--mode: expected cold, tracking or both, got ${JSON.stringify(v)}`);
      modes = v === 'both' ? ['cold', 'tracking'] : [v];
    } else if (a === '--') continue;
    else throw new Error(`unknown option ${a} (see --help)`);
  }
  if (baselineDir && baselineWasm) throw new Error('--baseline and --baseline-wasm: give one of them');
  return { baselineDir, baselineWasm, rounds: rounds || (quick ? 5 : 25), bestOf, modes, quick, help };
}

async function main(argv: string[]): Promise<number> {
  const opt = parseArgs(argv);
  if (opt.help) return (process.stdout.write(usage + '\n'), 0);
  quick = opt.quick;
  const ROUNDS = opt.rounds;
  const wasm = readFileSync(detectorWasmUrl);
  const base = opt.baselineDir || opt.baselineWasm ? await loadBaseline(opt.baselineDir, opt.baselineWasm) : undefined;
  const rows: string[][] = [];
  const header = base
    ? [
        'resolution',
        'markers',
        'mode',
        'found',
        'base found',
        'median ms',
        'base median ms',
        'ratio',
        'cpu ratio',
        'Mpx visited',
        'base Mpx',
      ]
    : ['resolution', 'markers', 'mode', 'found', 'median ms', 'p95 ms', 'fps', 'cpu median ms', '+locate ms', 'Mpx visited'];
  const ratios: Record<string, number[]> = { cold: [], tracking: [] };
  process.stderr.write('rendering frames and timing; this takes a minute or two\n');
  for (const [w, h] of resolutions) {
    const cam = makeCamera(w, h, { hfovDeg: 62 });
    for (const count of counts) {
      const frames = sequence(cam, count, w + count);
      for (const mode of opt.modes) {
        const o = { outerDiameterM: OUTER, innerDiameterM: INNER, track: mode === 'tracking' };
        const subjects: BenchDetector[] = [await createDetector(wasm, o)];
        if (base) subjects.push(await base.create(o));
        const times = subjects.map((): number[] => []);
        const cpuTimes = subjects.map((): number[] => []);
        const found = subjects.map(() => 0);
        const locateTimes: number[] = [];
        const visited = subjects.map(() => 0);
        let n = 0;
        // Warm up: the first pass of each mode is not timed (it also establishes the tracking state).
        for (const det of subjects) for (const f of frames) det.detect(f.luma, f.width, f.height);
        for (let round = 0; round < ROUNDS; round++) {
          for (const f of frames) {
            // Interleaved: each frame is timed on every detector in turn, the order alternating by round, so a
            // busy spell of the machine falls on both.
            // (cold: best of opt.bestOf, each repetition over every detector in turn)
            const best = subjects.map(() => Infinity),
              bestCpu = subjects.map(() => Infinity);
            const reps = mode === 'cold' ? opt.bestOf : 1;
            for (let rep = 0; rep < reps; rep++)
              for (let k = 0; k < subjects.length; k++) {
                const s = (k + round + rep) % subjects.length;
                const det = subjects[s];
                if (mode === 'cold') det.reset();
                const c0 = process.cpuUsage();
                const t0 = performance.now();
                const r = det.detect(f.luma, f.width, f.height);
                const t1 = performance.now();
                const c1 = process.cpuUsage(c0);
                best[s] = Math.min(best[s], t1 - t0);
                bestCpu[s] = Math.min(bestCpu[s], (c1.user + c1.system) / 1000);
                if (rep > 0) continue;
                found[s] += r.targets.length;
                visited[s] += r.stats.pixelsVisited;
                if (s === 0) {
                  locateTargets(cam, r.targets as Target[], OUTER, INNER);
                  locateTimes.push(performance.now() - t1);
                }
              }
            for (let s = 0; s < subjects.length; s++) {
              times[s].push(best[s]);
              cpuTimes[s].push(bestCpu[s]);
            }
            n++;
          }
        }
        const med = quantile(times[0], 0.5);
        const cells = [`${w}x${h}`, String(count), mode, `${(found[0] / n).toFixed(1)}/${count}`];
        if (base) {
          const baseMed = quantile(times[1], 0.5);
          ratios[mode].push(med / baseMed);
          cells.push(
            `${(found[1] / n).toFixed(1)}/${count}`,
            med.toFixed(3),
            baseMed.toFixed(3),
            (med / baseMed).toFixed(3),
            (quantile(cpuTimes[0], 0.5) / quantile(cpuTimes[1], 0.5)).toFixed(3),
          );
        } else
          cells.push(
            med.toFixed(3),
            quantile(times[0], 0.95).toFixed(3),
            (1000 / med).toFixed(0),
            quantile(cpuTimes[0], 0.5).toFixed(3),
            quantile(locateTimes, 0.5).toFixed(3),
          );
        cells.push((visited[0] / n / 1e6).toFixed(3));
        if (base) cells.push((visited[1] / n / 1e6).toFixed(3));
        rows.push(cells);
        process.stderr.write('.');
      }
    }
  }
  process.stderr.write('\n');
  const widths = header.map((hd, i) => Math.max(hd.length, ...rows.map((r) => r[i].length)));
  const line = (cells: string[]) => '| ' + cells.map((c, i) => c.padStart(widths[i])).join(' | ') + ' |';
  console.log(line(header));
  console.log('|' + widths.map((wd) => '-'.repeat(wd + 2)).join('|') + '|');
  for (const r of rows) console.log(line(r));
  if (base) {
    console.log(
      `\nratio = this checkout's median ms / the baseline's (${base.name}), same frames, interleaved; < 1 is faster.` +
        (opt.bestOf > 1 ? ` Cold rows: the fastest of ${opt.bestOf} timings of each frame.` : ''),
    );
    for (const mode of opt.modes)
      console.log(
        `median ratio, ${mode}: ${quantile(ratios[mode], 0.5).toFixed(3)} (rows ${Math.min(...ratios[mode]).toFixed(3)}..${Math.max(...ratios[mode]).toFixed(3)})`,
      );
    return 0;
  }
  console.log(
    `\nNode ${process.version}, one thread; ${ROUNDS} rounds × ${SEQUENCE} frames per row; times are detect() only (wall clock; "cpu" is this process's CPU time, steadier on a busy machine; ID decoding is on by default and included — these markers are plain, so it stops at its contrast check), "+locate" is ellipse → pose for all targets.`,
  );
  console.log('\n' + (await benchIdDecoding(wasm)));
  return 0;
}

/**
 * Marker-ID decoding cost per target (README-ids.md), in the JS wrapper: coded markers at 20–60 px radius
 * (tilts ≤ 50°, blur, noise), and plain roundels (which stop at the band-contrast check).
 */
export async function benchIdDecoding(wasm: Uint8Array): Promise<string> {
  const W = 960,
    H = 540;
  const cam = makeCamera(W, H, { hfovDeg: 58 });
  const set = makeIdSet(8, 1);
  const det = await createDetector(wasm, { track: false, ids: { enabled: false } });
  const rows: string[][] = [];
  for (const coded of [true, false]) {
    const targets: { luma: Uint8Array; t: Target[] }[] = [];
    let n = 0;
    for (let f = 0; f < 6; f++) {
      const scene = randomMarkerScene({ camera: cam, count: 14, maxTiltDeg: 50, seed: 40 + f, distanceRangeM: [0.9, 2.2] });
      let q = 0;
      if (coded)
        for (const o of scene.objects)
          if (o.kind === 'roundel') {
            const id = (f * 5 + q++) % set.codes.length;
            o.code = { bits: 8, value: set.codes[id], id, phaseRad: q };
          }
      const frame = renderScene({ camera: cam, objects: scene.objects, supersample: 2, blurSigmaPx: 0.8, noiseSigma: 2, seed: f });
      const t = det.detect(frame.luma, W, H).targets;
      targets.push({ luma: frame.luma, t });
      n += t.length;
    }
    const reps = quick ? 20 : 100;
    const wall: number[] = [],
      cpu: number[] = [];
    let decoded = 0;
    for (let r = 0; r < 5; r++) {
      const c0 = process.cpuUsage(),
        t0 = performance.now();
      for (let k = 0; k < reps; k++)
        for (const { luma, t } of targets) decodeIds(luma, W, H, t, defaultIdOptions, { innerDiameterM: INNER, outerDiameterM: OUTER });
      const c = process.cpuUsage(c0);
      wall.push(((performance.now() - t0) * 1000) / (reps * n));
      cpu.push((c.user + c.system) / (reps * n));
    }
    for (const { t } of targets) decoded += t.filter((g) => typeof g.id === 'number').length;
    rows.push([
      coded ? 'coded (8 bits)' : 'plain roundel',
      String(n),
      `${decoded}/${n}`,
      quantile(wall, 0.5).toFixed(1),
      quantile(cpu, 0.5).toFixed(1),
    ]);
  }
  const header = ['ID decoding, 960x540', 'targets', 'decoded', 'µs/target wall', 'µs/target cpu'];
  const widths = header.map((hd, i) => Math.max(hd.length, ...rows.map((r) => r[i].length)));
  const line = (cells: string[]) => '| ' + cells.map((c, i) => c.padStart(widths[i])).join(' | ') + ' |';
  return [
    line(header),
    '|' + widths.map((wd) => '-'.repeat(wd + 2)).join('|') + '|',
    ...rows.map(line),
    '\nPer target, JS (src/decode.ts): ~630 bilinear samples on three ellipses through the code band, phase from the 2n-th harmonic, lookup; medians of 5 runs.',
  ].join('\n');
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) {
  main(process.argv.slice(2)).then(
    (code) => (process.exitCode = code),
    (e: unknown) => {
      console.error(e instanceof Error ? e.message : e);
      process.exitCode = 1;
    },
  );
}
