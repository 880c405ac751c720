// renderPhoto: a scene seen through a phone camera instead of drawn. The print's grey levels become light (linear
// when a tone curve is set), the light falls off, a robot's layer moves under a rolling shutter, the lens blurs,
// over-exposed paper blooms into the ink, the sensor clips and sits behind a Bayer filter, the pipeline demosaics,
// applies its tone curve, noise shows, it sharpens and stores a JPEG with 4:2:0 chroma. The detector gets the
// decoded luma. Every stage is off unless asked for; see README "Photographs".
import type { CameraModel, RenderedFrame, ScenePlanar, Vec2 } from './types.ts';
import { renderReflectanceFrame } from './render.ts';
import { validateCamera } from './camera.ts';
import { prepareObject } from './objects.ts';
import { computeTruth } from './truth.ts';
import { addNoise, applyLinearGradient, applyRadialLight, applyVignette, gaussianBlur, lineMotionBlur, quantize } from './degrade.ts';
import {
  bayerMosaic,
  compositeMovingLayer,
  demosaicBilinear,
  jpeg420RoundTrip,
  lumaOfRGB,
  rollingShutterTime,
  unsharpMask,
  type LayerMotion,
} from './camera-ops.ts';
import { jpegRoundTrip } from './io.ts';
import { createRng } from './random.ts';
import { checkTone, srgbToLinear, toneFunction, type ToneCurve } from './tone.ts';

export type RGB = [number, number, number];

export interface PhotoOptions {
  camera: CameraModel;
  objects: ScenePlanar[];
  /** Scene as in renderScene: background grey (110), floor texture, default ink / paper (25 / 230), supersampling. */
  background?: number;
  floorTexture?: boolean;
  floorDistanceM?: number;
  ink?: number;
  paper?: number;
  supersample?: number;
  adaptive?: boolean;
  /** Print contrast: every grey level g of the scene becomes mid + (g − mid)·contrast before it is lit (default 1, mid 128). */
  contrast?: number;
  contrastMid?: number;
  /**
   * Colour of objects by index in `objects`: [r, g, b] multiplies that object's linear reflectance per channel
   * (normalised so 0.299 r + 0.587 g + 0.114 b = 1, so its luma stays its grey; channels clip at 255). Colours
   * matter only in three-channel frames (`colour` or `bayer`); a grey frame renders luma alone.
   */
  colours?: Record<number, RGB>;
  /** Render R, G, B (default false; implied by `bayer`): the luma is then BT.601 of the final RGB, and a JPEG is stored with 4:2:0 chroma. */
  colour?: boolean;
  /** Camera tone curve (default 'none': grey levels are the light and the output, as renderScene). Otherwise greys are sRGB reflectances, lit and blurred in linear light, then encoded by this curve. */
  tone?: ToneCurve;
  /** Linear-light exposure multiplier (default 1; 0.3 = dim room; above 1 over-exposes and the sensor clips at 255). */
  exposure?: number;
  /** Illumination on the light, as in renderScene. */
  gradient?: { fromGain: number; toGain: number; angleRad?: number };
  radialLight?: { centrePx?: Vec2; radiusPx?: number; centreGain: number; edgeGain: number };
  vignette?: number;
  /** Objects (indices) that move as one layer during the exposure, drawn over the rest: motion blur along their path and rolling-shutter skew. Truth centres move to where each centre's row was read. */
  motion?: LayerMotion & { objects: number[] };
  /** Whole-frame linear motion blur (hand shake), px. */
  lineBlur?: { dxPx: number; dyPx: number };
  /** Lens blur, Gaussian sigma px (default 0). */
  blurSigmaPx?: number;
  /** Bloom: the light is multiplied by `overexposure` (≥ 1) and spread by a Gaussian of `sigmaPx` before the sensor clips at full well: bright paper bleeds into the ink (bloomEdgeShiftPx predicts how far). */
  bloom?: { overexposure: number; sigmaPx: number };
  /** RGGB Bayer mosaic of the (clipped) light and bilinear demosaic (default false). */
  bayer?: boolean;
  /** Output-domain gain and offset, after the tone curve (as renderScene's gain/offset). */
  gain?: number;
  offset?: number;
  /** Output-referred noise: Gaussian sigma and shot-noise variance per grey level, added after the tone curve (defaults 0). */
  noiseSigma?: number;
  shotNoise?: number;
  /** Unsharp-mask sharpening on the output (radius = Gaussian sigma, px). */
  sharpen?: { radiusPx: number; amount: number };
  /** JPEG quality 1..100 (default none). Three-channel frames are stored with 4:2:0 chroma, grey ones as grey JPEG. */
  jpegQuality?: number;
  /** Seed of the noise and the floor texture (default 1). */
  seed?: number;
}

export interface PhotoFrame extends RenderedFrame {
  /** The 8-bit R, G, B planes the luma was computed from (three-channel frames only). */
  rgb?: Uint8Array[];
}

const LUMA: RGB = [0.299, 0.587, 0.114];

function check(name: string, v: number | undefined, dflt: number, lo: number, hi: number): number {
  const x = v ?? dflt;
  if (typeof x !== 'number' || !Number.isFinite(x) || x < lo || x > hi)
    throw new Error(`renderPhoto: ${name} must be a number in ${lo}..${hi}, got ${String(v)}`);
  return x;
}

/** Renders a photograph of the scene (see PhotoOptions for the stages, in their physical order). */
export function renderPhoto(opts: PhotoOptions): PhotoFrame {
  const tone = checkTone(opts.tone ?? 'none', 'renderPhoto: tone');
  const linear = tone !== 'none';
  const contrast = check('contrast', opts.contrast, 1, 0, 10),
    mid = check('contrastMid', opts.contrastMid, 128, 0, 255);
  const exposure = check('exposure', opts.exposure, 1, 0, 100);
  const blur = check('blurSigmaPx', opts.blurSigmaPx, 0, 0, 100);
  const gain = check('gain', opts.gain, 1, 0, 100),
    offset = check('offset', opts.offset, 0, -255, 255);
  const noise = check('noiseSigma', opts.noiseSigma, 0, 0, 255),
    shot = check('shotNoise', opts.shotNoise, 0, 0, 100);
  const vig = check('vignette', opts.vignette, 0, 0, 1);
  if (opts.jpegQuality !== undefined) check('jpegQuality', opts.jpegQuality, 85, 1, 100);
  if (opts.bloom) {
    check('bloom.overexposure', opts.bloom.overexposure, 1, 1, 100);
    check('bloom.sigmaPx', opts.bloom.sigmaPx, 0, 0, 100);
  }
  if (opts.sharpen) {
    check('sharpen.radiusPx', opts.sharpen.radiusPx, 1, 0.1, 50);
    check('sharpen.amount', opts.sharpen.amount, 0, 0, 10);
  }
  const tints = new Map<number, RGB>();
  for (const [k, c] of Object.entries(opts.colours ?? {})) {
    const i = Number(k);
    if (!Number.isInteger(i) || i < 0 || i >= opts.objects.length)
      throw new Error(`renderPhoto: colours: ${k} is not an index into objects (0..${opts.objects.length - 1})`);
    if (!Array.isArray(c) || c.length !== 3 || !c.every((x) => Number.isFinite(x) && x >= 0))
      throw new Error(`renderPhoto: colours[${k}] must be [r, g, b] >= 0, got ${JSON.stringify(c)}`);
    const l = LUMA[0] * c[0] + LUMA[1] * c[1] + LUMA[2] * c[2];
    if (!(l > 0)) throw new Error(`renderPhoto: colours[${k}] must not be black`);
    tints.set(i, [c[0] / l, c[1] / l, c[2] / l]);
  }
  const colour = !!opts.colour || !!opts.bayer;
  const nc = colour ? 3 : 1;
  const cam = opts.camera;
  const level = (g: number): number => {
    const v = contrast === 1 ? g : Math.min(255, Math.max(0, mid + (g - mid) * contrast));
    return linear ? 255 * srgbToLinear(v / 255) : v;
  };
  const mapFor =
    (c: number) =>
    (g: number, idx: number): number => {
      const t = nc === 3 ? tints.get(idx) : undefined;
      const v = level(g);
      return t ? Math.min(255, v * t[c]) : v;
    };
  const keyBase = `${linear ? 'lin' : 'grey'}|${contrast}|${mid}`;
  const scene = {
    camera: cam,
    background: opts.background,
    floorTexture: opts.floorTexture,
    floorDistanceM: opts.floorDistanceM,
    ink: opts.ink,
    paper: opts.paper,
    supersample: opts.supersample,
    adaptive: opts.adaptive,
    seed: opts.seed,
  };
  const W = cam.width,
    H = cam.height;
  const motion = opts.motion;
  const moving = new Set(motion?.objects ?? []);
  for (const i of moving)
    if (!Number.isInteger(i) || i < 0 || i >= opts.objects.length)
      throw new Error(`renderPhoto: motion.objects: ${i} is not an index into objects`);
  const hidden = (o: ScenePlanar): ScenePlanar => ({ ...o, position: [0, 0, -1] });
  const staticObjects = moving.size ? opts.objects.map((o, i) => (moving.has(i) ? hidden(o) : o)) : opts.objects;
  // Without motion the full scene's render is a plane (luma or G); with motion the static part is rendered instead and the truth alone is computed.
  const full = moving.size ? null : renderReflectanceFrame({ ...scene, objects: opts.objects }, mapFor(1), keyBase);
  const planes: Float32Array[] = [];
  for (let c = 0; c < nc; c++) {
    if (full && (nc === 1 || c === 1)) {
      planes.push(full.img);
      continue;
    }
    planes.push(renderReflectanceFrame({ ...scene, objects: staticObjects }, mapFor(c), keyBase).img);
  }
  const { truth, grids } =
    full ??
    computeTruth(
      validateCamera(cam),
      opts.objects,
      opts.objects.map((o, k) => prepareObject(o, k, opts.ink ?? 25, opts.paper ?? 230)),
    );
  if (motion && moving.size) {
    const v = motion.velocityPxPerS;
    if (!Array.isArray(v) || v.length !== 2 || !v.every(Number.isFinite))
      throw new Error('renderPhoto: motion.velocityPxPerS must be [vu, vv] px/s');
    check('motion.exposureMs', motion.exposureMs, 0, 0, 1000);
    check('motion.lineTimeUs', motion.lineTimeUs, 0, 0, 1000);
    const layerObjects = opts.objects.map((o, i) => (moving.has(i) ? o : hidden(o)));
    const layerMap = (c: number) => {
      const m = mapFor(c);
      return (g: number, idx: number) => (idx < 0 ? g : m(g, idx));
    };
    const layer = { ...scene, objects: layerObjects, floorTexture: false };
    const on0: Float32Array[] = [];
    for (let c = 0; c < nc; c++) on0.push(renderReflectanceFrame({ ...layer, background: 0 }, layerMap(c), `layer|${c}`).img);
    const on255 = renderReflectanceFrame({ ...layer, background: 255 }, layerMap(nc === 3 ? 1 : 0), 'layer255').img;
    const g0 = on0[nc === 3 ? 1 : 0];
    const alpha = new Float32Array(W * H);
    for (let p = 0; p < alpha.length; p++) {
      const a = 1 - (on255[p] - g0[p]) / 255;
      alpha[p] = a < 1e-6 ? 0 : a > 1 ? 1 : a;
    }
    compositeMovingLayer(planes, on0, alpha, W, H, motion);
    for (const tr of truth) {
      if (!moving.has(tr.index)) continue;
      const t = rollingShutterTime(motion, tr.centrePx[1], H);
      const du = v[0] * t,
        dv = v[1] * t;
      tr.centrePx = [tr.centrePx[0] + du, tr.centrePx[1] + dv];
      tr.outerEllipsePx = { ...tr.outerEllipsePx, cx: tr.outerEllipsePx.cx + du, cy: tr.outerEllipsePx.cy + dv };
      tr.innerEllipsePx = { ...tr.innerEllipsePx, cx: tr.innerEllipsePx.cx + du, cy: tr.innerEllipsePx.cy + dv };
    }
  }
  for (const img of planes) {
    if (exposure !== 1) for (let p = 0; p < img.length; p++) img[p] *= exposure;
    if (opts.gradient) applyLinearGradient(img, W, H, opts.gradient.fromGain, opts.gradient.toGain, opts.gradient.angleRad ?? 0);
    if (opts.radialLight) {
      const rl = opts.radialLight;
      applyRadialLight(
        img,
        W,
        H,
        rl.centrePx ?? [(W - 1) / 2, (H - 1) / 2],
        rl.radiusPx ?? Math.hypot(W, H) / 2,
        rl.centreGain,
        rl.edgeGain,
      );
    }
    if (vig > 0) applyVignette(img, W, H, vig, cam.cx, cam.cy);
    if (opts.lineBlur) lineMotionBlur(img, W, H, opts.lineBlur.dxPx, opts.lineBlur.dyPx);
    if (blur > 0) gaussianBlur(img, W, H, blur);
    if (opts.bloom) {
      const g = opts.bloom.overexposure;
      if (g !== 1) for (let p = 0; p < img.length; p++) img[p] *= g;
      if (opts.bloom.sigmaPx > 0) gaussianBlur(img, W, H, opts.bloom.sigmaPx);
    }
    for (let p = 0; p < img.length; p++) if (img[p] > 255) img[p] = 255; // the sensor's full well
  }
  let out = planes;
  if (opts.bayer) out = demosaicBilinear(bayerMosaic(planes, W, H), W, H);
  if (linear) {
    // 16-bit lookup table over 0..255 with linear interpolation (max error < 1e-3 grey levels).
    const f = toneFunction(tone),
      N = 65536,
      lut = new Float32Array(N + 1);
    for (let k = 0; k <= N; k++) lut[k] = 255 * f(k / N);
    for (const img of out)
      for (let p = 0; p < img.length; p++) {
        const x = (img[p] < 0 ? 0 : img[p]) * (N / 255),
          k = Math.floor(x);
        img[p] = k >= N ? lut[N] : lut[k] + (lut[k + 1] - lut[k]) * (x - k);
      }
  }
  const rng = createRng(opts.seed ?? 1);
  for (const img of out) {
    if (gain !== 1 || offset !== 0) for (let p = 0; p < img.length; p++) img[p] = img[p] * gain + offset;
    if (noise > 0 || shot > 0) addNoise(img, noise, shot, rng);
    if (opts.sharpen) unsharpMask(img, W, H, opts.sharpen.radiusPx, opts.sharpen.amount);
  }
  let q = out.map(quantize);
  let luma: Uint8Array;
  if (nc === 3) {
    if (opts.jpegQuality !== undefined) q = jpeg420RoundTrip(q, W, H, opts.jpegQuality);
    luma = lumaOfRGB(q[0], q[1], q[2]);
  } else {
    luma = opts.jpegQuality !== undefined ? jpegRoundTrip(q[0], W, H, opts.jpegQuality) : q[0];
  }
  return { width: W, height: H, luma, truth, grids, ...(nc === 3 ? { rgb: q } : {}) };
}
