// photoScene(seed): one random photograph of roundels under one to three named conditions, what a phone camera
// and a printer do (PHOTO_CONDITIONS) and the hard set's combined degradations (COMBINED_CONDITIONS), with truth
// and the list of conditions applied. The detector evaluation (`eval:detector --sets photo`) and
// tests/detector-photo.test.ts draw their frames from it.
import type { CameraModel, ScenePlanar, TruthMarker, Vec3 } from './types.ts';
import { makeCamera, undistortPixel } from './camera.ts';
import { DEFAULT_INNER_DIAMETER_M, DEFAULT_OUTER_DIAMETER_M } from './objects.ts';
import { facingCamera } from './pose.ts';
import { createRng, type Rng } from './random.ts';
import { blurredEdgeShiftPx } from './tone.ts';
import { renderPhoto, type PhotoFrame, type PhotoOptions, type RGB } from './photo.ts';
import { cutOut, greyPrint, inkSpread, onRobotBody, touchingClutter, withGuideCircle } from './print.ts';

/** What a phone camera and a printer do (issue 12, part 3). */
export const PHOTO_CONDITIONS = [
  'tone',
  'sharpen',
  'inkSpread',
  'bloom',
  'bayer',
  'jpeg420',
  'vignette',
  'rollingShutter',
  'noMargin',
  'robotBody',
  'guideCircle',
  'touching',
  'greyPrint',
  'lowLight',
  'tiny',
  'huge',
] as const;
// tiny = 4–7 px webcam targets (half of them with 0.5–2 px of motion blur, half JPEG 70–90); huge = 300–700 px on 4032×3024.
/** The hard set's combined degradations (issue 12). */
export const COMBINED_CONDITIONS = ['motionBlur', 'blur', 'noise', 'jpeg', 'lowContrast', 'gain', 'strongLight'] as const;
export type PhotoCondition = (typeof PHOTO_CONDITIONS)[number] | (typeof COMBINED_CONDITIONS)[number];
export const ALL_CONDITIONS: readonly PhotoCondition[] = [...PHOTO_CONDITIONS, ...COMBINED_CONDITIONS];

/** Pairs that never go together: one size, one JPEG, one way of mounting the print, and no huge frame with the slow colour / motion stages. */
const EXCLUSIVE: PhotoCondition[][] = [
  ['tiny', 'huge'],
  ['jpeg', 'jpeg420'],
  ['noMargin', 'robotBody', 'guideCircle', 'touching'],
  ['lowLight', 'gain'],
  ['greyPrint', 'lowContrast'],
  ['huge', 'rollingShutter'],
  ['huge', 'bayer'],
  ['huge', 'jpeg420'],
  ['tiny', 'blur'],
  ['tiny', 'motionBlur'],
  ['tiny', 'rollingShutter'],
];
/** Relative draw weights (default 1): a few huge 4032×3024 frames. */
const WEIGHT: Partial<Record<PhotoCondition, number>> = { huge: 0.35 };

export interface PhotoSceneOptions {
  /** Apply exactly these conditions (default: 1..maxConditions drawn from `pool`). */
  conditions?: PhotoCondition[];
  /** Conditions to draw from (default ALL_CONDITIONS). */
  pool?: readonly PhotoCondition[];
  /** Most conditions at once (default 3). */
  maxConditions?: number;
  /** Markers in the frame (default: 1 on a huge frame, 3..6 tiny ones, else 1..4). */
  markers?: number;
  /** Distractors (wrong-ratio rings, discs, holed squares, letters, checkers, papers; default 3..8). */
  distractors?: number;
  outerDiameterM?: number;
  innerDiameterM?: number;
  /** Marker outer radius range, px (default: tiny 4..7, huge 300..700, else 10..120, log-uniform). */
  radiusPx?: [number, number];
  /** Use this camera instead of a random one (640×480 … 1920×1080, or 4032×3024 for 'huge'). */
  camera?: CameraModel;
  /** Supersampling (default 3; 2 on huge frames). */
  supersample?: number;
}

export interface PhotoScene {
  frame: PhotoFrame;
  truth: TruthMarker[];
  conditions: PhotoCondition[];
  camera: CameraModel;
  /** The renderPhoto options that made the frame (objects included). */
  options: PhotoOptions;
  /** The values drawn for each condition, for reports. */
  params: Record<string, number | string>;
}

function drawConditions(rng: Rng, pool: readonly PhotoCondition[], max: number): PhotoCondition[] {
  const n = rng.int(1, max),
    out: PhotoCondition[] = [];
  for (let tries = 0; out.length < n && tries < 100; tries++) {
    const free = pool.filter((c) => !out.includes(c) && !EXCLUSIVE.some((g) => g.includes(c) && g.some((o) => o !== c && out.includes(o))));
    if (!free.length) break;
    const total = free.reduce((s, c) => s + (WEIGHT[c] ?? 1), 0);
    let x = rng() * total;
    const pick = free.find((c) => (x -= WEIGHT[c] ?? 1) < 0) ?? free[free.length - 1];
    out.push(pick);
  }
  return out;
}

const saturated = (rng: Rng): RGB => {
  const c: RGB = [rng.uniform(0.2, 1), rng.uniform(0.2, 1), rng.uniform(0.2, 1)];
  c[rng.int(0, 2)] = rng.uniform(1.5, 2.5);
  return c;
};

function randomCamera(rng: Rng, huge: boolean): CameraModel {
  if (huge) return makeCamera(4032, 3024, { hfovDeg: rng.uniform(64, 72), k1: rng.uniform(-0.06, 0.02), k2: rng.uniform(0, 0.02) });
  const [w, h] = rng.pick([
    [640, 480],
    [1280, 720],
    [1920, 1080],
  ]);
  return makeCamera(w, h, {
    hfovDeg: rng.uniform(55, 75),
    cx: (w - 1) / 2 + rng.uniform(-10, 10),
    cy: (h - 1) / 2 + rng.uniform(-10, 10),
    k1: rng.uniform(-0.18, 0.05),
    k2: rng.uniform(0, 0.08),
    p1: rng.uniform(-0.001, 0.001),
    p2: rng.uniform(-0.001, 0.001),
  });
}

function validate(o: PhotoSceneOptions): void {
  for (const c of o.conditions ?? [])
    if (!ALL_CONDITIONS.includes(c)) throw new Error(`photoScene: unknown condition "${c}" (choose from ${ALL_CONDITIONS.join(', ')})`);
  for (const c of o.pool ?? []) if (!ALL_CONDITIONS.includes(c)) throw new Error(`photoScene: pool: unknown condition "${c}"`);
  const m = o.maxConditions ?? 3;
  if (!Number.isInteger(m) || m < 1 || m > 6) throw new Error(`photoScene: maxConditions must be an integer in 1..6, got ${m}`);
  if (o.markers !== undefined && !(Number.isInteger(o.markers) && o.markers >= 0 && o.markers <= 50))
    throw new Error(`photoScene: markers must be an integer in 0..50, got ${o.markers}`);
  if (o.radiusPx && !(o.radiusPx[0] >= 2 && o.radiusPx[1] >= o.radiusPx[0]))
    throw new Error(`photoScene: radiusPx must be [lo, hi] with 2 <= lo <= hi, got ${JSON.stringify(o.radiusPx)}`);
}

/** A random photograph of roundels under one to three conditions; deterministic for (seed, options). */
export function photoScene(seed: number, opts: PhotoSceneOptions = {}): PhotoScene {
  validate(opts);
  const rng = createRng(seed);
  const conditions = opts.conditions ? [...opts.conditions] : drawConditions(rng, opts.pool ?? ALL_CONDITIONS, opts.maxConditions ?? 3);
  const has = (c: PhotoCondition): boolean => conditions.includes(c);
  const params: Record<string, number | string> = {};
  const huge = has('huge'),
    tiny = has('tiny');
  const cam = opts.camera ?? randomCamera(rng, huge);
  const W = cam.width,
    H = cam.height,
    f = cam.fx;
  const OUTER = opts.outerDiameterM ?? DEFAULT_OUTER_DIAMETER_M,
    INNER = opts.innerDiameterM ?? DEFAULT_INNER_DIAMETER_M;
  const ratio = INNER / OUTER;
  const [r0, r1] = opts.radiusPx ?? (tiny ? [4, 7] : huge ? [300, 700] : [10, 120]);
  const nMarkers = opts.markers ?? (huge ? 1 : tiny ? rng.int(3, 6) : rng.int(1, 4));

  // Markers: non-overlapping footprints (ring, paper and what is mounted around it), whole ring inside the frame.
  const placed: { u: number; v: number; foot: number }[] = [];
  const markers: ScenePlanar[] = [];
  const radii: number[] = [];
  for (let tries = 0; markers.length < nMarkers && tries < 500; tries++) {
    const r = Math.exp(rng.uniform(Math.log(r0), Math.log(r1)));
    const foot = 2.7 * r,
      edge = 1.5 * r + 3;
    if (2 * edge > Math.min(W, H)) continue;
    const u = rng.uniform(edge, W - 1 - edge),
      v = rng.uniform(edge, H - 1 - edge);
    if (placed.some((p) => Math.hypot(p.u - u, p.v - v) < p.foot + foot)) continue;
    const [x, y] = undistortPixel(cam, u, v);
    if (!Number.isFinite(x)) continue;
    const z = (f * OUTER) / 2 / r;
    const position: Vec3 = [x * z, y * z, z];
    placed.push({ u, v, foot });
    radii.push(r);
    markers.push({
      kind: 'roundel',
      position,
      R: facingCamera(position, rng.uniform(0, 50) * (Math.PI / 180), rng.uniform(0, 2 * Math.PI), rng.uniform(0, 2 * Math.PI)),
      outerDiameterM: OUTER,
      innerDiameterM: INNER,
    });
  }

  // Print and mounting.
  const o: Omit<PhotoOptions, 'camera' | 'objects'> = {
    floorTexture: true,
    noiseSigma: 1.5,
    supersample: opts.supersample ?? (huge ? 2 : 3),
    seed: seed * 7 + 1,
  };
  const colours: Record<number, RGB> = {};
  let objects: ScenePlanar[] = [];
  const colourObject = (k: number): void => {
    colours[k] = saturated(rng);
  };

  // Distractors first (markers, listed later, win ties), away from the markers' footprints.
  const nd = opts.distractors ?? rng.int(3, 8);
  for (let k = 0, tries = 0; k < nd && tries < 200; tries++) {
    const u = rng.uniform(0, W - 1),
      v = rng.uniform(0, H - 1);
    const z = rng.uniform(0.6, 2) * (markers.length ? markers[0].position[2] : (f * OUTER) / 2 / 40);
    const sizeM = OUTER * rng.uniform(0.5, 1.5),
      footPx = (sizeM * f) / z;
    if (placed.some((p) => Math.hypot(p.u - u, p.v - v) < p.foot + footPx)) continue;
    const [x, y] = undistortPixel(cam, u, v);
    if (!Number.isFinite(x)) continue;
    const p: Vec3 = [x * z, y * z, z];
    const R = facingCamera(p, rng.uniform(0, 0.9), rng.uniform(0, Math.PI), rng.uniform(0, Math.PI));
    const kind = rng.int(0, 6);
    if (kind <= 1) {
      let q = rng.uniform(0.15, 0.8);
      if (Math.abs(q - ratio) < 0.12) q = q < ratio ? ratio - 0.12 : ratio + 0.12;
      objects.push({
        kind: 'ring',
        position: p,
        R,
        outerDiameterM: sizeM,
        innerDiameterM: sizeM * q,
        paperM: rng() < 0.5 ? sizeM * 1.3 : 0,
      });
    } else if (kind === 2) objects.push({ kind: 'disc', position: p, R, outerDiameterM: sizeM * 0.6, paperM: rng() < 0.5 ? sizeM : 0 });
    else if (kind === 3)
      objects.push({
        kind: 'holedSquare',
        position: p,
        R,
        sideM: sizeM,
        holeSizeM: sizeM * rng.uniform(0.3, 0.6),
        holeShape: rng() < 0.5 ? 'round' : 'square',
        paperM: rng() < 0.5 ? sizeM * 1.3 : 0,
      });
    else if (kind === 4)
      objects.push({ kind: 'strokes', position: p, R, text: 'OCDeo80'.slice(0, rng.int(2, 7)), letterHeightM: sizeM * 0.4, paperM: 0 });
    else if (kind === 5) {
      objects.push({ kind: 'paper', position: p, R, widthM: sizeM, heightM: sizeM * rng.uniform(0.4, 1), grey: rng.uniform(40, 240) });
      if (rng() < 0.6) colourObject(objects.length - 1);
    } else objects.push({ kind: 'checker', position: p, R, widthM: sizeM, heightM: sizeM, squareM: sizeM / rng.int(3, 6) });
    k++;
  }

  const markerObjects: number[] = [];
  const greyInk = has('greyPrint') ? (rng() < 0.5 ? [60, 140] : [90, 150]) : null;
  if (greyInk) {
    params.greyPrint = `${greyInk[0]}/${greyInk[1]}`;
    if (greyInk[0] === 90) {
      o.exposure = rng.uniform(0.55, 0.8);
      params.dim = +o.exposure.toFixed(2);
    }
  }
  const spread = has('inkSpread') ? (rng() < 0.5 ? -1 : 1) * rng.uniform(0.03, 0.1) : 0;
  if (spread) params.inkSpread = +spread.toFixed(3);
  const bodyGrey = rng.uniform(60, 180);
  for (const m0 of markers) {
    let m = m0;
    if (greyInk) m = greyPrint(m, greyInk[0], greyInk[1]);
    if (spread) m = inkSpread(m, spread);
    const add = (...xs: ScenePlanar[]): void => {
      for (const x of xs) {
        markerObjects.push(objects.length);
        objects.push(x);
      }
    };
    if (has('noMargin')) add(cutOut(m, rng() < 0.6 ? 1 : rng.uniform(1.03, 1.15)));
    else if (has('robotBody')) {
      const [body, mk] = onRobotBody(m, { grey: bodyGrey, sizeFactor: rng.uniform(1.4, 2.4), shape: rng() < 0.5 ? 'disc' : 'square' });
      add(body);
      colourObject(objects.length - 1);
      add(mk);
      params.bodyGrey = Math.round(bodyGrey);
    } else if (has('guideCircle')) {
      const rf = rng.uniform(1.1, 1.3);
      add(...withGuideCircle(m, rf, rng.uniform(0.008, 0.02)));
      params.guide = +rf.toFixed(2);
    } else if (has('touching')) {
      const g = rng.uniform(20, 160);
      add(...touchingClutter(m, { grey: g, angleRad: rng.uniform(0, 2 * Math.PI) }));
      params.touchGrey = Math.round(g);
    } else add(m);
  }

  // Camera and light.
  if (has('tone')) {
    const k = rng.int(0, 2);
    o.tone = k === 0 ? 'srgb' : k === 1 ? { gamma: rng.uniform(1.8, 2.6) } : { filmic: rng.uniform(1.2, 1.8) };
    o.blurSigmaPx = rng.uniform(0.6, 1.0);
    params.tone = `${JSON.stringify(o.tone)} blur ${o.blurSigmaPx.toFixed(2)}`;
  }
  if (has('blur')) {
    o.blurSigmaPx = rng.uniform(1, 2.5);
    params.blur = +o.blurSigmaPx.toFixed(2);
  }
  if (has('bloom')) {
    o.tone ??= 'srgb';
    const g = rng.uniform(1.3, 2.5),
      want = rng.uniform(0.03, 0.1),
      rMin = Math.min(...radii, 1e9);
    // ratio change ≈ d/r_inner + d/R for an edge shift d = σ·shift(σ = 1)
    const d1 = blurredEdgeShiftPx({
      dark: greyInk?.[0] ?? 25,
      bright: greyInk?.[1] ?? 230,
      sigmaPx: 1,
      exposure: g * (o.exposure ?? 1),
      tone: o.tone,
    });
    const sigma = Math.min(3, Math.max(0.3, (want * rMin) / (Math.max(d1, 0.05) * (1 / ratio + 1))));
    o.bloom = { overexposure: g, sigmaPx: sigma };
    params.bloom = `x${g.toFixed(2)} σ${sigma.toFixed(2)}`;
  }
  if (has('sharpen')) {
    o.sharpen = { radiusPx: rng.uniform(0.8, 2), amount: rng.uniform(0.5, 1.5) };
    params.sharpen = `r${o.sharpen.radiusPx.toFixed(1)} a${o.sharpen.amount.toFixed(2)}`;
  }
  if (has('bayer')) o.bayer = true;
  if (has('jpeg420')) {
    o.jpegQuality = rng.int(60, 95);
    o.colour = true;
    params.jpeg420 = o.jpegQuality;
  }
  if (has('jpeg')) {
    o.jpegQuality = rng.int(60, 90);
    params.jpeg = o.jpegQuality;
  }
  if (has('vignette')) {
    o.vignette = rng.uniform(0.3, 0.7);
    params.vignette = +o.vignette.toFixed(2);
  }
  if (has('lowLight')) {
    o.exposure = (o.exposure ?? 1) * rng.uniform(0.3, 0.5);
    o.noiseSigma = rng.uniform(5, 10);
    o.shotNoise = rng.uniform(1, 2);
    params.lowLight = `x${o.exposure.toFixed(2)} σ${o.noiseSigma.toFixed(1)}`;
  }
  if (has('noise')) {
    o.noiseSigma = rng.uniform(4, 10);
    o.shotNoise = rng.uniform(0.5, 2);
    params.noise = +o.noiseSigma.toFixed(1);
  }
  if (has('lowContrast')) {
    o.contrast = rng.uniform(0.35, 0.6);
    params.contrast = +o.contrast.toFixed(2);
  }
  if (has('gain')) {
    o.gain = rng() < 0.5 ? rng.uniform(0.35, 0.6) : rng.uniform(1.35, 1.8);
    params.gain = +o.gain.toFixed(2);
  }
  if (has('strongLight')) {
    if (rng() < 0.5)
      o.gradient = { fromGain: rng.uniform(0.25, 0.5), toGain: rng.uniform(1.1, 1.3), angleRad: rng.uniform(0, 2 * Math.PI) };
    else {
      o.radialLight = { centreGain: 1.3, edgeGain: rng.uniform(0.3, 0.5) };
      o.vignette = Math.max(o.vignette ?? 0, 0.4);
    }
  }
  if (has('motionBlur')) {
    const len = rng.uniform(3, 12),
      a = rng.uniform(0, Math.PI);
    o.lineBlur = { dxPx: len * Math.cos(a), dyPx: len * Math.sin(a) };
    params.motionBlur = +len.toFixed(1);
  }
  if (has('rollingShutter')) {
    const speed = rng.uniform(300, 2500) * (W / 1280),
      a = rng.uniform(0, 2 * Math.PI);
    const exposureMs = Math.min(rng.uniform(2, 10), (12 / speed) * 1000);
    o.motion = {
      objects: markerObjects,
      velocityPxPerS: [speed * Math.cos(a), speed * Math.sin(a)],
      exposureMs,
      lineTimeUs: (rng.uniform(16, 33) * 1000) / H,
    };
    params.rollingShutter = `${Math.round(speed)} px/s ${exposureMs.toFixed(1)} ms, skew ${((speed * Math.cos(a) * o.motion.lineTimeUs!) / 1e6).toFixed(3)} px/row`;
  }
  if (tiny) {
    // webcam targets: often a little motion blur and a compressed stream
    if (rng() < 0.5) {
      const len = rng.uniform(0.5, 2),
        a = rng.uniform(0, Math.PI);
      o.lineBlur ??= { dxPx: len * Math.cos(a), dyPx: len * Math.sin(a) };
      params.tinyBlur = +len.toFixed(2);
    }
    if (o.jpegQuality === undefined && rng() < 0.5) {
      o.jpegQuality = rng.int(70, 90);
      params.tinyJpeg = o.jpegQuality;
    }
  }
  objects = objects.slice();
  const options: PhotoOptions = { camera: cam, objects, colours, ...o };
  const frame = renderPhoto(options);
  return { frame, truth: frame.truth, conditions, camera: cam, options, params };
}
