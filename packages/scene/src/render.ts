import type { CameraModel, RenderedFrame, ScenePlanar, Vec2, Vec3 } from './types.ts';
import { cameraKey, maxValidRadius, undistortionGrid, validateCamera, type UndistortionGrid } from './camera.ts';
import { prepareObject, type PreparedObject } from './objects.ts';
export { castRay } from './objects.ts';
import { createRng } from './random.ts';
import { addNoise, applyLinearGradient, applyRadialLight, applyVignette, gaussianBlur, lineMotionBlur, quantize } from './degrade.ts';
import { jpegRoundTrip } from './io.ts';
import { computeTruth } from './truth.ts';

export interface RenderOptions {
  camera: CameraModel;
  objects: ScenePlanar[];
  /** Grey level where no object is hit (default 110). */
  background?: number;
  /** Replace the flat background by a seeded blotchy texture on a fronto-parallel plane at floorDistanceM (default false). */
  floorTexture?: boolean;
  /** Distance of the textured background plane, m (default 3). */
  floorDistanceM?: number;
  /** Default black-ink and white-paper grey levels (25, 230). */
  ink?: number;
  paper?: number;
  /** Sub-samples per axis inside objects' image bounding boxes (default 4 → 16 samples; 1..16). */
  supersample?: number;
  /** Skip supersampling pixels whose corners and centre see the same value, for objects whose smallest feature spans >= 3 px (default true; exact up to sub-pixel slivers of curved edges). */
  adaptive?: boolean;
  /** Scales reflectances about contrastMid (default 1 = unchanged; 0.3 = low-contrast print). */
  contrast?: number;
  contrastMid?: number;
  /** Linear multiplicative illumination, e.g. { fromGain: 0.3, toGain: 1.2, angleRad: 0 }. */
  gradient?: { fromGain: number; toGain: number; angleRad?: number };
  /** Radial multiplicative illumination (spotlight); centre defaults to the image centre, radius to the half diagonal. */
  radialLight?: { centrePx?: Vec2; radiusPx?: number; centreGain: number; edgeGain: number };
  /** Linear kernel over (dxPx, dyPx), or render `steps` (default 8) sub-frames with every object moving at velocityMps during exposureMs. */
  motionBlur?: { dxPx: number; dyPx: number } | { velocityMps: Vec3; exposureMs: number; steps?: number };
  /** Gaussian optical blur sigma, px (default 0). */
  blurSigmaPx?: number;
  /** Vignetting strength 0..1: gain 1 - v·(d/halfDiagonal)² around (cx, cy) (default 0). */
  vignette?: number;
  /** Exposure: out = gain·in + offset before noise and clipping (defaults 1, 0). */
  gain?: number;
  offset?: number;
  /** Alias of gain (used when gain is not given). */
  exposure?: number;
  /** Gaussian read noise sigma, grey levels (default 0). */
  noiseSigma?: number;
  /** Shot noise: extra variance per grey level of signal (default 0). */
  shotNoise?: number;
  /** JPEG round trip at this quality 1..100 (default none). */
  jpegQuality?: number;
  /** PRNG seed for noise and the floor texture (default 1). */
  seed?: number;
}

const TILE = 16;

/** Maps a grey level (0..255) of object `objectIndex` (-1 = background or floor) to the value that is area-averaged, e.g. linear light. */
export type LevelMap = (grey: number, objectIndex: number) => number;

function mappedPattern(p: PreparedObject['pattern'], map: LevelMap, index: number): PreparedObject['pattern'] {
  const memo = new Map<number, number>();
  return (x, y) => {
    const v = p(x, y);
    if (v < 0) return v;
    let m = memo.get(v);
    if (m === undefined) {
      m = map(v, index);
      memo.set(v, m);
    }
    return m;
  };
}

function num(name: string, v: number | undefined, dflt: number, lo: number, hi: number): number {
  const x = v ?? dflt;
  if (typeof x !== 'number' || !Number.isFinite(x) || x < lo || x > hi)
    throw new Error(`renderScene: ${name} must be a number in ${lo}..${hi}, got ${String(v)}`);
  return x;
}

function hash2(ix: number, iy: number, seed: number): number {
  let h = (Math.imul(ix, 374761393) + Math.imul(iy, 668265263) + Math.imul(seed, 982451653)) | 0;
  h = Math.imul(h ^ (h >>> 13), 1274126177);
  h ^= h >>> 16;
  return (h >>> 0) / 4294967296;
}

function valueNoise(x: number, y: number, seed: number): number {
  const ix = Math.floor(x),
    iy = Math.floor(y);
  let fx = x - ix,
    fy = y - iy;
  fx = fx * fx * (3 - 2 * fx);
  fy = fy * fy * (3 - 2 * fy);
  const a = hash2(ix, iy, seed),
    b = hash2(ix + 1, iy, seed),
    c = hash2(ix, iy + 1, seed),
    d = hash2(ix + 1, iy + 1, seed);
  return a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy;
}

/** Blotchy clutter texture (grey levels ~50..210) at floor-plane coordinates (m); smooth at the scale of a pixel for floors >= 1 m away. */
export function floorTextureValue(X: number, Y: number, seed: number): number {
  const blob = 0.65 * valueNoise(X / 0.22, Y / 0.22, seed) + 0.35 * valueNoise(X / 0.07, Y / 0.07, seed + 1);
  let t = (blob - 0.4) / 0.2;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  t = t * t * (3 - 2 * t);
  return 60 + 140 * t + 20 * (valueNoise(X / 0.03, Y / 0.03, seed + 2) - 0.5);
}

function distortPx(cam: CameraModel, X: number, Y: number, Z: number, out: Float64Array, k: number): void {
  const xn = X / Z,
    yn = Y / Z,
    r2 = xn * xn + yn * yn;
  const radial = 1 + r2 * (cam.k1 + r2 * (cam.k2 + r2 * cam.k3));
  out[k] = cam.fx * (xn * radial + 2 * cam.p1 * xn * yn + cam.p2 * (r2 + 2 * xn * xn)) + cam.cx;
  out[k + 1] = cam.fy * (yn * radial + cam.p1 * (r2 + 2 * yn * yn) + 2 * cam.p2 * xn * yn) + cam.cy;
}

/**
 * Conservative pixel bbox [x0, y0, x1, y1] (inclusive, clipped) of an object from its projected outline, or null
 * if it cannot be seen; `minScalePxPerM` is the smallest singular value of the plane→image Jacobian on the outline.
 */
export function objectBBox(
  cam: CameraModel,
  o: PreparedObject,
  rValid: number,
  marginPx = 2,
): { bbox: [number, number, number, number]; minScalePxPerM: number } | null {
  const N = 32;
  let u0 = Infinity,
    v0 = Infinity,
    u1 = -Infinity,
    v1 = -Infinity,
    minScale = Infinity;
  let full = false,
    anyFront = false;
  const q = new Float64Array(6),
    dl = 1e-4 * Math.max(o.halfW, o.halfH);
  const visit = (x: number, y: number): void => {
    const X = o.c[0] + x * o.ex[0] + y * o.ey[0],
      Y = o.c[1] + x * o.ex[1] + y * o.ey[1],
      Z = o.c[2] + x * o.ex[2] + y * o.ey[2];
    if (!(Z > 1e-6)) {
      full = true;
      return;
    }
    anyFront = true;
    const r2 = (X * X + Y * Y) / (Z * Z);
    if (r2 > rValid * rValid) {
      full = true;
      return;
    }
    distortPx(cam, X, Y, Z, q, 0);
    distortPx(cam, X + dl * o.ex[0], Y + dl * o.ex[1], Z + dl * o.ex[2], q, 2);
    distortPx(cam, X + dl * o.ey[0], Y + dl * o.ey[1], Z + dl * o.ey[2], q, 4);
    const a = (q[2] - q[0]) / dl,
      c = (q[3] - q[1]) / dl,
      b = (q[4] - q[0]) / dl,
      d = (q[5] - q[1]) / dl;
    const S = a * a + b * b + c * c + d * d,
      det = a * d - b * c;
    const smin = Math.sqrt(Math.max(0, (S - Math.sqrt(Math.max(0, S * S - 4 * det * det))) / 2));
    if (smin < minScale) minScale = smin;
    const u = q[0],
      v = q[1];
    if (u < u0) u0 = u;
    if (u > u1) u1 = u;
    if (v < v0) v0 = v;
    if (v > v1) v1 = v;
  };
  for (let k = 0; k <= N; k++) {
    const t = -1 + (2 * k) / N;
    visit(t * o.halfW, -o.halfH);
    visit(t * o.halfW, o.halfH);
    visit(-o.halfW, t * o.halfH);
    visit(o.halfW, t * o.halfH);
  }
  if (!anyFront) return null;
  const W = cam.width,
    H = cam.height;
  if (full) return { bbox: [0, 0, W - 1, H - 1], minScalePxPerM: 0 };
  const x0 = Math.max(0, Math.floor(u0 - marginPx)),
    y0 = Math.max(0, Math.floor(v0 - marginPx));
  const x1 = Math.min(W - 1, Math.ceil(u1 + marginPx)),
    y1 = Math.min(H - 1, Math.ceil(v1 + marginPx));
  if (x0 > x1 || y0 > y1) return null;
  return { bbox: [x0, y0, x1, y1], minScalePxPerM: minScale };
}

/** Pixels whose 4 corners and centre agree skip supersampling only if every active object's smallest feature spans at least this many px. */
const ADAPTIVE_MIN_FEATURE_PX = 3;

const floorCache = new Map<string, Float32Array>();

/** Floor texture at pixel centres, cached per camera, distance and seed (LRU of 4) so video frames reuse it. */
function floorImage(cam: CameraModel, grid: UndistortionGrid, floorZ: number, seed: number, map?: LevelMap, mapKey = ''): Float32Array {
  const key = `${cameraKey(cam)}|${floorZ}|${seed}|${mapKey}`;
  const hitImg = floorCache.get(key);
  if (hitImg) {
    floorCache.delete(key);
    floorCache.set(key, hitImg);
    return hitImg;
  }
  const W = cam.width,
    H = cam.height,
    g = grid.xy,
    gc = grid.cols * 2;
  const img = new Float32Array(W * H);
  for (let j = 0; j < H; j++)
    for (let i = 0; i < W; i++) {
      const b = j * gc + i * 2;
      const x = (g[b] + g[b + 2] + g[b + gc] + g[b + gc + 2]) / 4,
        y = (g[b + 1] + g[b + 3] + g[b + gc + 1] + g[b + gc + 3]) / 4;
      const fv = x === x ? floorTextureValue(x * floorZ, y * floorZ, seed) : NaN;
      img[j * W + i] = map && fv === fv ? map(fv, -1) : fv;
    }
  floorCache.set(key, img);
  if (floorCache.size > 4) floorCache.delete(floorCache.keys().next().value as string);
  return img;
}

/** Area-averaged reflectance image (float grey levels) of the scene. */
function renderReflectance(
  cam: CameraModel,
  objs: PreparedObject[],
  o: {
    background: number;
    floor: boolean;
    floorZ: number;
    ss: number;
    seed: number;
    adaptive: boolean;
    map?: LevelMap;
    mapKey?: string;
  },
): Float32Array {
  const W = cam.width,
    H = cam.height;
  const grid = undistortionGrid(cam);
  const g = grid.xy,
    gc = grid.cols * 2;
  const rValid = maxValidRadius(cam);
  const nObj = objs.length;
  const bx0 = new Int32Array(nObj),
    by0 = new Int32Array(nObj),
    bx1 = new Int32Array(nObj),
    by1 = new Int32Array(nObj);
  const tilesX = Math.ceil(W / TILE),
    tilesY = Math.ceil(H / TILE);
  const tiles: number[][] = Array.from({ length: tilesX * tilesY }, () => []);
  const adaptive = new Uint8Array(nObj);
  for (let k = 0; k < nObj; k++) {
    const res = objectBBox(cam, objs[k], rValid);
    if (!res) {
      bx0[k] = 1;
      bx1[k] = 0;
      continue;
    }
    const bb = res.bbox;
    [bx0[k], by0[k], bx1[k], by1[k]] = bb;
    adaptive[k] = o.adaptive && objs[k].featureM * res.minScalePxPerM >= ADAPTIVE_MIN_FEATURE_PX ? 1 : 0;
    for (let ty = Math.floor(bb[1] / TILE); ty <= Math.floor(bb[3] / TILE); ty++)
      for (let tx = Math.floor(bb[0] / TILE); tx <= Math.floor(bb[2] / TILE); tx++) tiles[ty * tilesX + tx].push(k);
  }
  // Pixels around sharp pattern corners are always supersampled (a corner can poke into a pixel between its samples).
  const forceFull = new Uint8Array(W * H);
  const qv = new Float64Array(2);
  for (let k = 0; k < nObj; k++) {
    if (!adaptive[k]) continue;
    const ob = objs[k];
    for (const [vx, vy] of ob.vertices) {
      const X = ob.c[0] + vx * ob.ex[0] + vy * ob.ey[0],
        Y = ob.c[1] + vx * ob.ex[1] + vy * ob.ey[1],
        Z = ob.c[2] + vx * ob.ex[2] + vy * ob.ey[2];
      if (!(Z > 1e-6)) continue;
      distortPx(cam, X, Y, Z, qv, 0);
      const iu = Math.round(qv[0]),
        iv = Math.round(qv[1]);
      for (let dj = -1; dj <= 1; dj++)
        for (let di = -1; di <= 1; di++) {
          const x = iu + di,
            y = iv + dj;
          if (x >= 0 && x < W && y >= 0 && y < H) forceFull[y * W + x] = 1;
        }
    }
  }
  // Flattened per-object data for the hot loop.
  const P = new Float64Array(nObj * 12);
  for (let k = 0; k < nObj; k++) {
    const ob = objs[k];
    P.set([ob.n[0], ob.n[1], ob.n[2], ob.nc, ob.ex[0], ob.ex[1], ob.ex[2], ob.exc, ob.ey[0], ob.ey[1], ob.ey[2], ob.eyc], k * 12);
  }
  const levelMap = o.map;
  const pats = levelMap ? objs.map((ob) => mappedPattern(ob.pattern, levelMap, ob.index)) : objs.map((ob) => ob.pattern);
  const out = new Float32Array(W * H);
  const act = new Int32Array(nObj);
  const ss = o.ss;
  const fracs = (n: number): Float64Array => Float64Array.from({ length: n }, (_, a) => (a + 0.5) / n);
  const fFull = fracs(ss);
  const { floor, floorZ, seed } = o;
  const background = levelMap ? levelMap(o.background, -1) : o.background;
  const floorValue = levelMap
    ? (x: number, y: number): number => levelMap(floorTextureValue(x, y, seed), -1)
    : (x: number, y: number): number => floorTextureValue(x, y, seed);
  // Values at pixel corners, computed once and shared by the 4 pixels around each corner (NaN = not yet).
  const floorImg = floor ? floorImage(cam, grid, floorZ, seed, levelMap, o.mapKey) : null;
  const corner = new Float32Array(grid.cols * grid.rows).fill(NaN);
  const cornerHit = new Int32Array(grid.cols * grid.rows);
  let m = 0,
    hit = -1;
  const sample = (x: number, y: number): number => {
    let bestT = Infinity,
      val = -1;
    hit = -1;
    for (let q = 0; q < m; q++) {
      const k = act[q],
        p = k * 12;
      const nd = P[p] * x + P[p + 1] * y + P[p + 2];
      if (nd === 0) continue;
      const t = P[p + 3] / nd;
      if (!(t > 0) || t >= bestT) continue;
      const v = pats[k](t * (P[p + 4] * x + P[p + 5] * y + P[p + 6]) - P[p + 7], t * (P[p + 8] * x + P[p + 9] * y + P[p + 10]) - P[p + 11]);
      if (v >= 0) {
        bestT = t;
        val = v;
        hit = k;
      }
    }
    return val >= 0 ? val : floor ? floorValue(x * floorZ, y * floorZ) : background;
  };
  const cornerValue = (ci: number): number => {
    let v = corner[ci];
    if (v !== v) {
      v = sample(g[ci * 2], g[ci * 2 + 1]);
      corner[ci] = v;
      cornerHit[ci] = hit;
    }
    return v;
  };

  for (let j = 0; j < H; j++) {
    const trow = Math.floor(j / TILE) * tilesX;
    for (let i = 0; i < W; i++) {
      const list = tiles[trow + Math.floor(i / TILE)];
      m = 0;
      let canSkip = true;
      for (let q = 0; q < list.length; q++) {
        const k = list[q];
        if (i >= bx0[k] && i <= bx1[k] && j >= by0[k] && j <= by1[k]) {
          act[m++] = k;
          if (!adaptive[k]) canSkip = false;
        }
      }
      if (m === 0) {
        const fv = floorImg ? floorImg[j * W + i] : background;
        out[j * W + i] = fv === fv ? fv : background;
        continue;
      }
      const b = j * gc + i * 2;
      const x00 = g[b],
        y00 = g[b + 1],
        x10 = g[b + 2],
        y10 = g[b + 3];
      const x01 = g[b + gc],
        y01 = g[b + gc + 1],
        x11 = g[b + gc + 2],
        y11 = g[b + gc + 3];
      if (!(x00 === x00 && x10 === x10 && x01 === x01 && x11 === x11)) {
        out[j * W + i] = background;
        continue;
      }
      if (canSkip && forceFull[j * W + i] === 0) {
        const ci = j * grid.cols + i;
        const c0 = cornerValue(ci),
          c1 = cornerValue(ci + 1),
          c2 = cornerValue(ci + grid.cols),
          c3 = cornerValue(ci + grid.cols + 1);
        const h0 = cornerHit[ci];
        if (h0 === cornerHit[ci + 1] && h0 === cornerHit[ci + grid.cols] && h0 === cornerHit[ci + grid.cols + 1]) {
          const vc = sample((x00 + x10 + x01 + x11) / 4, (y00 + y10 + y01 + y11) / 4);
          // Same object everywhere and a flat pattern, or background everywhere (the floor texture is smooth at pixel scale).
          if (hit === h0 && (h0 < 0 || (c0 === c1 && c0 === c2 && c0 === c3 && c0 === vc))) {
            out[j * W + i] = h0 < 0 && floorImg ? floorImg[j * W + i] : vc;
            continue;
          }
        }
      }
      const fr = fFull,
        n = fr.length;
      let acc = 0;
      for (let sy = 0; sy < n; sy++) {
        const fy = fr[sy];
        const xa = x00 + (x01 - x00) * fy,
          ya = y00 + (y01 - y00) * fy;
        const xb = x10 + (x11 - x10) * fy,
          yb = y10 + (y11 - y10) * fy;
        for (let sx = 0; sx < n; sx++) {
          const fx = fr[sx];
          acc += sample(xa + (xb - xa) * fx, ya + (yb - ya) * fx);
        }
      }
      out[j * W + i] = acc / (n * n);
    }
  }
  return out;
}

interface SceneSetup {
  cam: CameraModel;
  objs: PreparedObject[];
  ink: number;
  paper: number;
  seed: number;
  ro: { background: number; floor: boolean; floorZ: number; ss: number; seed: number; adaptive: boolean };
}

function setupScene(opts: RenderOptions): SceneSetup {
  if (opts === null || typeof opts !== 'object') throw new Error('renderScene: expected an options object');
  const cam = validateCamera(opts.camera);
  if (!Array.isArray(opts.objects)) throw new Error('renderScene: objects must be an array of ScenePlanar');
  const ink = num('ink', opts.ink, 25, 0, 255),
    paper = num('paper', opts.paper, 230, 0, 255);
  const background = num('background', opts.background, 110, 0, 255);
  const ss = num('supersample', opts.supersample, 4, 1, 16);
  if (!Number.isInteger(ss)) throw new Error(`renderScene: supersample must be an integer in 1..16, got ${ss}`);
  const seed = num('seed', opts.seed, 1, -2147483648, 4294967295);
  const floorZ = num('floorDistanceM', opts.floorDistanceM, 3, 1e-3, 1e6);
  const objs = opts.objects.map((ob, k) => prepareObject(ob, k, ink, paper));
  return { cam, objs, ink, paper, seed, ro: { background, floor: !!opts.floorTexture, floorZ, ss, seed, adaptive: opts.adaptive ?? true } };
}

/** Area-averaged reflectance of a scene before any degradation, as floats, with its truth. */
export interface ReflectanceFrame {
  width: number;
  height: number;
  /** Row-major float image (grey levels, or whatever `levelMap` returns), stride = width. */
  img: Float32Array;
  truth: RenderedFrame['truth'];
  grids: RenderedFrame['grids'];
}

/**
 * The first stage of renderScene alone: the supersampled, area-averaged reflectance of `objects`, the background and
 * the floor texture, before contrast, light, blur, noise and quantization (those options are ignored). With
 * `levelMap`, every grey level an object, the background or the floor shows is mapped before area averaging (e.g.
 * to linear light, or to one colour channel); `mapKey` names the map for the floor-texture cache (same key = same map).
 */
export function renderReflectanceFrame(opts: RenderOptions, levelMap?: LevelMap, mapKey = 'mapped'): ReflectanceFrame {
  const { cam, objs, ro } = setupScene(opts);
  const img = renderReflectance(cam, objs, levelMap ? { ...ro, map: levelMap, mapKey } : ro);
  const { truth, grids } = computeTruth(cam, opts.objects, objs);
  return { width: cam.width, height: cam.height, img, truth, grids };
}

/** Renders a grey frame of planar objects with exact ground truth (see README for conventions). */
export function renderScene(opts: RenderOptions): RenderedFrame {
  const { cam, objs, ink, paper, seed, ro } = setupScene(opts);
  const contrast = num('contrast', opts.contrast, 1, 0, 10),
    mid = num('contrastMid', opts.contrastMid, 128, 0, 255);
  const blur = num('blurSigmaPx', opts.blurSigmaPx, 0, 0, 100);
  const vig = num('vignette', opts.vignette, 0, 0, 1);
  const gain = num(opts.gain !== undefined ? 'gain' : 'exposure', opts.gain ?? opts.exposure, 1, 0, 100),
    offset = num('offset', opts.offset, 0, -255, 255);
  const noise = num('noiseSigma', opts.noiseSigma, 0, 0, 255),
    shot = num('shotNoise', opts.shotNoise, 0, 0, 100);
  if (opts.jpegQuality !== undefined) num('jpegQuality', opts.jpegQuality, 85, 1, 100);
  const W = cam.width,
    H = cam.height;
  let img: Float32Array;
  const mb = opts.motionBlur;
  if (mb && 'velocityMps' in mb) {
    const steps = num('motionBlur.steps', mb.steps, 8, 1, 64);
    const expS = num('motionBlur.exposureMs', mb.exposureMs, 0, 0, 1e5) / 1000;
    const v = mb.velocityMps;
    if (!Array.isArray(v) || v.length !== 3 || !v.every(Number.isFinite))
      throw new Error('renderScene: motionBlur.velocityMps must be [vx, vy, vz] m/s');
    img = new Float32Array(W * H);
    for (let s = 0; s < steps; s++) {
      const dt = (steps === 1 ? 0 : s / (steps - 1) - 0.5) * expS;
      const moved = opts.objects.map((ob, k) =>
        prepareObject(
          { ...ob, position: [ob.position[0] + v[0] * dt, ob.position[1] + v[1] * dt, ob.position[2] + v[2] * dt] },
          k,
          ink,
          paper,
        ),
      );
      const sub = renderReflectance(cam, moved, ro);
      for (let p = 0; p < img.length; p++) img[p] += sub[p] / steps;
    }
  } else {
    img = renderReflectance(cam, objs, ro);
  }
  if (contrast !== 1) for (let p = 0; p < img.length; p++) img[p] = mid + (img[p] - mid) * contrast;
  if (opts.gradient) {
    const gr = opts.gradient;
    applyLinearGradient(
      img,
      W,
      H,
      num('gradient.fromGain', gr.fromGain, 1, 0, 100),
      num('gradient.toGain', gr.toGain, 1, 0, 100),
      gr.angleRad ?? 0,
    );
  }
  if (opts.radialLight) {
    const rl = opts.radialLight;
    applyRadialLight(
      img,
      W,
      H,
      rl.centrePx ?? [(W - 1) / 2, (H - 1) / 2],
      num('radialLight.radiusPx', rl.radiusPx, Math.hypot(W, H) / 2, 1e-3, 1e6),
      num('radialLight.centreGain', rl.centreGain, 1, 0, 100),
      num('radialLight.edgeGain', rl.edgeGain, 1, 0, 100),
    );
  }
  if (mb && 'dxPx' in mb)
    lineMotionBlur(img, W, H, num('motionBlur.dxPx', mb.dxPx, 0, -1000, 1000), num('motionBlur.dyPx', mb.dyPx, 0, -1000, 1000));
  if (blur > 0) gaussianBlur(img, W, H, blur);
  if (vig > 0) applyVignette(img, W, H, vig, cam.cx, cam.cy);
  if (gain !== 1 || offset !== 0) for (let p = 0; p < img.length; p++) img[p] = img[p] * gain + offset;
  if (noise > 0 || shot > 0) addNoise(img, noise, shot, createRng(seed));
  let luma = quantize(img);
  if (opts.jpegQuality !== undefined) luma = jpegRoundTrip(luma, W, H, opts.jpegQuality);
  const { truth, grids } = computeTruth(cam, opts.objects, objs);
  return { width: W, height: H, luma, truth, grids };
}
