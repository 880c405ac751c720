// `npm run detect -- [options] PATH...`: finds every roundel in PNG/JPEG files and prints one JSON line per image.
import { readFileSync } from 'node:fs';
import { performance } from 'node:perf_hooks';
import { pathToFileURL } from 'node:url';
import { createDetector, detectorWasmUrl, type Detector } from '@roundel/detector';
import { defaultCameraModel, type CameraModel } from '@roundel/geometry';
import { loadCalibrationFile } from './calib-file.ts';
import { expandImagePaths, readLumaImage } from './images.ts';
import { floorCoordinates, locateTargets, type Located } from './locate.ts';

const usage = `usage: npm run detect -- [options] PATH...

Finds every roundel (WhyCon ring marker) in PNG and JPEG files and directories (sorted by name), in the
order given, and prints one JSON line per image on stdout:
  {"image": NAME, "detections": [{"u","v","x","y","z"[,"wx","wy"]}], "ms": detect+locate time}

options:
  --calib FILE     camera calibration (repeatable): our JSON (object or list), OpenCV FileStorage YAML or XML, or
                   ROS camera_info YAML; the one whose width/height match the
                   image is used. Without it an ideal camera (fx = fy = image width, no distortion) is assumed.
  --outer M        outer ring diameter in metres (default 0.122)
  --inner M        inner ring diameter in metres (default 0.050)
  --track          treat the inputs as consecutive video frames and keep tracking state
  --plane WxH      the four outermost markers span a W x H metre rectangle: (0,0) maximises -u+v, (W,0) +u+v,
                   (0,H) -u-v, (W,H) +u-v; every marker also gets floor coordinates wx, wy
  --max-targets N  stop after N targets per image (default: no limit)
  -h, --help       this text`;

interface Options {
  calibs: CameraModel[];
  outerDiameterM: number;
  innerDiameterM: number;
  track: boolean;
  plane: { widthM: number; heightM: number } | null;
  maxTargets: number;
  paths: string[];
}

function positiveNumber(name: string, text: string | undefined, max: number): number {
  const v = Number(text);
  if (text === undefined || text.trim() === '' || !Number.isFinite(v) || v <= 0 || v > max) {
    throw new Error(`${name} must be a number in metres in (0, ${max}] (got ${text === undefined ? 'nothing' : JSON.stringify(text)})`);
  }
  return v;
}

export function parseArgs(argv: string[]): Options | 'help' {
  const o: Options = { calibs: [], outerDiameterM: 0.122, innerDiameterM: 0.05, track: false, plane: null, maxTargets: 0, paths: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '-h' || a === '--help') return 'help';
    else if (a === '--calib') o.calibs.push(...loadCalibrationFile(value()));
    else if (a === '--outer') o.outerDiameterM = positiveNumber('--outer', value(), 10);
    else if (a === '--inner') o.innerDiameterM = positiveNumber('--inner', value(), 10);
    else if (a === '--track') o.track = true;
    else if (a === '--plane') {
      const text = value();
      const m = /^\s*([0-9.eE+-]+)\s*[xX×]\s*([0-9.eE+-]+)\s*$/.exec(text);
      if (!m) throw new Error(`--plane must be WxH in metres, e.g. 1.2x0.8 (got ${JSON.stringify(text)})`);
      o.plane = { widthM: positiveNumber('--plane width', m[1], 1000), heightM: positiveNumber('--plane height', m[2], 1000) };
    } else if (a === '--max-targets') {
      const v = Number(value());
      if (!Number.isInteger(v) || v < 1 || v > 100000) throw new Error(`--max-targets must be an integer in [1, 100000]`);
      o.maxTargets = v;
    } else if (a === '--') continue;
    else if (a.startsWith('-') && a !== '-') throw new Error(`unknown option ${a} (see --help)`);
    else o.paths.push(a);
  }
  if (o.innerDiameterM >= o.outerDiameterM) {
    throw new Error(`--inner (${o.innerDiameterM}) must be smaller than --outer (${o.outerDiameterM})`);
  }
  if (o.paths.length === 0) throw new Error('no image files or directories given (see --help)');
  return o;
}

function round(v: number, digits: number): number {
  const f = 10 ** digits;
  return Math.round(v * f) / f;
}

function outputDetection(l: Located, floor: [number, number] | null) {
  const d: Record<string, number> = {
    u: round(l.u, 4),
    v: round(l.v, 4),
    x: round(l.position[0], 6),
    y: round(l.position[1], 6),
    z: round(l.position[2], 6),
  };
  if (floor) {
    d.wx = round(floor[0], 6);
    d.wy = round(floor[1], 6);
  }
  // coded markers (packages/detector/README-ids.md): the ID, the read's confidence and the yaw in the marker plane
  if (typeof l.target.id === 'number') {
    d.id = l.target.id;
    d.idConfidence = round(l.target.idConfidence ?? 0, 4);
    if (l.yawRad !== undefined) d.yaw = round(l.yawRad, 6);
  }
  return d;
}

async function main(argv: string[]): Promise<number> {
  let opts: Options | 'help';
  try {
    opts = parseArgs(argv);
  } catch (e) {
    process.stderr.write(`detect: ${(e as Error).message}\n`);
    return 2;
  }
  if (opts === 'help') {
    process.stdout.write(usage + '\n');
    return 0;
  }
  const { inputs, problems } = expandImagePaths(opts.paths);
  let failures = 0;
  for (const p of problems) {
    process.stderr.write(`detect: ${p}\n`);
    failures++;
  }
  if (opts.calibs.length === 0) process.stderr.write('detect: no --calib given; assuming an ideal camera with fx = fy = image width\n');

  const detector: Detector = await createDetector(readFileSync(detectorWasmUrl), {
    outerDiameterM: opts.outerDiameterM,
    innerDiameterM: opts.innerDiameterM,
    track: opts.track,
    ...(opts.maxTargets ? { maxTargets: opts.maxTargets } : {}),
  });

  for (const input of inputs) {
    const line: { image: string; detections: Record<string, number>[]; ms: number; error?: string } = {
      image: input.name,
      detections: [],
      ms: 0,
    };
    try {
      const img = readLumaImage(input.path);
      let cam: CameraModel | undefined;
      if (opts.calibs.length) {
        cam = opts.calibs.find((c) => c.width === img.width && c.height === img.height);
        if (!cam) {
          const sizes = opts.calibs.map((c) => `${c.width}x${c.height}`).join(', ');
          throw new Error(`no calibration matches the image size ${img.width}x${img.height} (calibrations: ${sizes})`);
        }
      } else cam = defaultCameraModel(img.width, img.height);
      if (!opts.track) detector.reset();
      const t0 = performance.now();
      const result = detector.detect(img.luma, img.width, img.height);
      const located = locateTargets(cam, result.targets, opts.outerDiameterM, opts.innerDiameterM);
      let floors: ([number, number] | null)[] = located.map(() => null);
      let planeError: string | null = null;
      if (opts.plane) {
        const f = floorCoordinates(cam, located, opts.plane.widthM, opts.plane.heightM);
        if (typeof f === 'string') planeError = f;
        else floors = f;
      }
      line.ms = round(performance.now() - t0, 3);
      line.detections = located.map((l, i) => outputDetection(l, floors[i]));
      if (planeError) {
        line.error = planeError;
        process.stderr.write(`detect: ${input.path}: ${planeError}\n`);
        failures++;
      }
    } catch (e) {
      line.error = (e as Error).message;
      process.stderr.write(`detect: ${input.path}: ${(e as Error).message}\n`);
      failures++;
    }
    process.stdout.write(JSON.stringify(line) + '\n');
  }
  if (failures) process.stderr.write(`detect: ${failures} problem(s); see the messages above\n`);
  return failures ? 1 : 0;
}

if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) {
  main(process.argv.slice(2)).then(
    (code) => {
      process.exitCode = code;
    },
    (e) => {
      process.stderr.write(`detect: ${(e as Error).stack ?? e}\n`);
      process.exitCode = 1;
    },
  );
}
