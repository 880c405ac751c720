// npm run calibrate -- [--cols 4 --rows 11 --spacing 0.02] [--out calib.json] IMAGE_OR_DIR...
// Finds the asymmetric circles grid in every image, calibrates one camera per resolution and writes the JSON
// that `npm run detect -- --calib` reads. Progress and warnings go to stderr; the JSON to --out or stdout.
import { readFileSync, writeFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { createDetector, detectorWasmUrl } from '@roundel/detector';
import {
  CALIBRATION_FORMATS,
  calibrateCamera,
  calibrationCoverage,
  calibrationFileFromResult,
  calibrationToJSON,
  findCircleGrid,
  resolveGridOptions,
  writeCalibrationFile,
  type BlobFinder,
  type CalibrationFile,
  type CalibrationFormat,
  type CalibrationView,
} from '@roundel/calibration';
import { expandImagePaths, readLumaImage } from './images.ts';
import { numberArg } from './cli-args.ts';

export const usage = `usage: npm run calibrate -- [options] IMAGE_OR_DIR...
  --cols N           points per row of the asymmetric circles grid (default 4)
  --rows N           rows of the grid (default 11)
  --spacing M        grid spacing s in metres: dot (i, j) at ((2j + i mod 2)·s, i·s) (default 0.02)
  --dot-diameter M   printed dot diameter in metres for the centroid bias correction, or "auto" (default), or 0 (off)
  --max-blur PX      reject views blurred more than this (Gaussian sigma, px; default 3)
  --min-views N      fewest good views per resolution (default 5)
  --out FILE         write the calibration here (default: stdout)
  --format F         json (default), opencv-yaml, opencv-xml or ros-yaml (camera_info); the last three hold one resolution
Directories are read in name order (.png, .jpg, .jpeg). Several resolutions give a JSON list, one entry each.`;

export interface CalibrateArgs {
  cols: number;
  rows: number;
  spacingM: number;
  dotDiameterM: number | 'auto';
  maxBlurPx: number;
  minViews: number;
  out?: string;
  format: CalibrationFormat;
  inputs: string[];
}

/** Parses the command line; throws an Error naming the bad option. */
export function parseCalibrateArgs(argv: string[]): CalibrateArgs {
  const a: CalibrateArgs = {
    cols: 4,
    rows: 11,
    spacingM: 0.02,
    dotDiameterM: 'auto',
    maxBlurPx: 3,
    minViews: 5,
    format: 'json',
    inputs: [],
  };
  for (let i = 0; i < argv.length; i++) {
    const t = argv[i];
    switch (t) {
      case '--cols':
        a.cols = numberArg('--cols', argv[++i]);
        break;
      case '--rows':
        a.rows = numberArg('--rows', argv[++i]);
        break;
      case '--spacing':
        a.spacingM = numberArg('--spacing', argv[++i]);
        break;
      case '--dot-diameter': {
        const v = argv[++i];
        a.dotDiameterM = v === 'auto' ? 'auto' : numberArg('--dot-diameter', v);
        break;
      }
      case '--max-blur':
        a.maxBlurPx = numberArg('--max-blur', argv[++i]);
        break;
      case '--min-views':
        a.minViews = numberArg('--min-views', argv[++i]);
        break;
      case '--format': {
        const v = argv[++i] as CalibrationFormat;
        if (!CALIBRATION_FORMATS.includes(v))
          throw new Error(
            `--format: expected one of ${CALIBRATION_FORMATS.join(', ')}, got ${v === undefined ? 'nothing' : JSON.stringify(v)}`,
          );
        a.format = v;
        break;
      }
      case '--out': {
        const v = argv[++i];
        if (!v) throw new Error('--out: expected a file name');
        a.out = v;
        break;
      }
      case '-h':
      case '--help':
        throw new Error(usage);
      default:
        if (t.startsWith('--')) throw new Error(`unknown option ${t}\n${usage}`);
        a.inputs.push(t);
    }
  }
  if (!a.inputs.length) throw new Error(`no images given\n${usage}`);
  const g = (name: string, f: () => unknown) => {
    try {
      f();
    } catch (e) {
      throw new Error(`${name}: ${(e as Error).message.replace(/^[a-zA-Z]+: /, '')}`);
    }
  };
  g('--cols', () => resolveGridOptions({ cols: a.cols }));
  g('--rows', () => resolveGridOptions({ rows: a.rows }));
  g('--spacing', () => resolveGridOptions({ spacingM: a.spacingM }));
  g('--max-blur', () => resolveGridOptions({ maxBlurPx: a.maxBlurPx }));
  if (!Number.isInteger(a.minViews) || a.minViews < 3) throw new Error(`--min-views: expected an integer >= 3, got ${a.minViews}`);
  if (a.dotDiameterM !== 'auto' && !(a.dotDiameterM >= 0 && a.dotDiameterM < 1.42 * a.spacingM)) {
    throw new Error(
      `--dot-diameter: expected "auto" or a diameter in metres in [0, ${(1.42 * a.spacingM).toFixed(4)}), got ${a.dotDiameterM}`,
    );
  }
  return a;
}

export interface CalibrateRun {
  files: CalibrationFile[];
  failures: string[];
  json: string;
}

/** Runs the whole pipeline; `log` receives progress lines. Throws only when no resolution could be calibrated. */
export async function runCalibrate(a: CalibrateArgs, finder: BlobFinder, log: (line: string) => void): Promise<CalibrateRun> {
  const { inputs, problems } = expandImagePaths(a.inputs);
  for (const p of problems) log(`warning: ${p}`);
  const groups = new Map<
    string,
    { width: number; height: number; views: CalibrationView[]; rejected: { image: string; reason: string }[] }
  >();
  const unreadable: { image: string; reason: string }[] = [];
  for (const inp of inputs) {
    let img;
    try {
      img = readLumaImage(inp.path);
    } catch (e) {
      const reason = `cannot read the image (${(e as Error).message})`;
      unreadable.push({ image: inp.name, reason });
      log(`${inp.name}: ${reason}`);
      continue;
    }
    const key = `${img.width}x${img.height}`;
    let g = groups.get(key);
    if (!g) {
      g = { width: img.width, height: img.height, views: [], rejected: [] };
      groups.set(key, g);
    }
    const r = findCircleGrid(finder, img.luma, img.width, img.height, {
      cols: a.cols,
      rows: a.rows,
      spacingM: a.spacingM,
      maxBlurPx: a.maxBlurPx,
    });
    if (r.ok) {
      g.views.push({ imagePoints: r.imagePoints, objectPoints: r.objectPoints, name: inp.name, dotAreasPx: r.dotAreasPx });
      log(`${inp.name}: grid found (${key}, blur ${r.quality.blurPx.toFixed(1)} px, ${r.timingsMs.total.toFixed(1)} ms)`);
    } else {
      g.rejected.push({ image: inp.name, reason: r.reason });
      log(`${inp.name}: rejected — ${r.reason}`);
    }
  }
  const files: CalibrationFile[] = [];
  const failures: string[] = [];
  for (const [key, g] of groups) {
    if (g.views.length < a.minViews) {
      failures.push(
        `${key}: too few good views (${g.views.length} of ${g.views.length + g.rejected.length} images, need ${a.minViews}) — take more pictures of the whole sheet from different angles`,
      );
      continue;
    }
    const res = await calibrateCamera(g.views, g.width, g.height, { minViews: a.minViews, dotDiameterM: a.dotDiameterM });
    const cov = calibrationCoverage(g.views, g.width, g.height, { camera: res.camera });
    log(
      `${key}: ${res.views.length} views, RMS ${res.rms.toFixed(3)} px, fx ${res.camera.fx.toFixed(2)} ± ${res.std.fx.toFixed(2)}, fy ${res.camera.fy.toFixed(2)}, cx ${res.camera.cx.toFixed(2)}, cy ${res.camera.cy.toFixed(2)} (${res.timingsMs.solve.toFixed(0)} ms)`,
    );
    for (const d of res.dropped) log(`${d.name}: dropped — ${d.reason}`);
    if (cov.missing.length) log(`${key}: coverage hints: ${cov.missing.join('; ')}`);
    files.push(calibrationFileFromResult(res, [...g.rejected, ...unreadable], { cols: a.cols, rows: a.rows, spacingM: a.spacingM }));
  }
  for (const f of failures) log(`error: ${f}`);
  if (!files.length) {
    throw new Error(failures.length ? failures.join('\n') : 'no readable images — nothing to calibrate');
  }
  if (a.format !== 'json' && files.length > 1) {
    throw new Error(
      `--format ${a.format} holds one camera, but the images have ${files.length} resolutions (${files.map((f) => `${f.width}x${f.height}`).join(', ')}); calibrate one resolution at a time or use --format json`,
    );
  }
  const json = a.format === 'json' ? calibrationToJSON(files.length === 1 ? files[0] : files) : writeCalibrationFile(files, a.format);
  return { files, failures, json };
}

async function main(): Promise<number> {
  let args: CalibrateArgs;
  try {
    args = parseCalibrateArgs(process.argv.slice(2));
  } catch (e) {
    process.stderr.write(`${(e as Error).message}\n`);
    return 2;
  }
  let finder: BlobFinder;
  try {
    finder = await createDetector(readFileSync(detectorWasmUrl));
  } catch (e) {
    process.stderr.write(`cannot load the detector wasm (${(e as Error).message}); run \`npm run build:wasm\` first\n`);
    return 2;
  }
  try {
    const run = await runCalibrate(args, finder, (l) => process.stderr.write(`${l}\n`));
    if (args.out) {
      writeFileSync(args.out, run.json);
      process.stderr.write(`wrote ${args.out}\n`);
    } else process.stdout.write(run.json);
    return 0;
  } catch (e) {
    process.stderr.write(`calibration failed: ${(e as Error).message}\n`);
    return 1;
  }
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) {
  main().then(
    (code) => {
      process.exitCode = code;
    },
    (e) => {
      process.stderr.write(`${String(e)}\n`);
      process.exitCode = 1;
    },
  );
}
