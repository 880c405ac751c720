import type { CameraModel, ScenePlanar, Vec3 } from './types.ts';
import { maxValidRadius, undistortPixel, validateCamera } from './camera.ts';
import { DEFAULT_INNER_DIAMETER_M, DEFAULT_OUTER_DIAMETER_M, prepareObject } from './objects.ts';
import { objectBBox } from './render.ts';
import { facingCamera } from './pose.ts';
import { createRng, type Rng } from './random.ts';

export interface RandomSceneOptions {
  camera: CameraModel;
  /** Number of roundels, all fully inside the frame and non-overlapping (0..500). */
  count: number;
  /** Depth range of marker centres, m; default chosen so `count` markers fill ~30% of the frame. */
  distanceRangeM?: [number, number];
  /** Maximum tilt away from facing the camera, degrees (default 45). */
  maxTiltDeg?: number;
  /** Number of distractor objects (rings of other ratios, discs, holed squares, text strokes, papers, occluders, checkers) placed where no marker is (default 0). */
  distractors?: number;
  /** Number of markers partly covered by a grey occluder in front of them (default 0); those get visible = false. */
  occluders?: number;
  outerDiameterM?: number;
  innerDiameterM?: number;
  /** Paper square side / outer diameter (default 1.3). */
  paperScale?: number;
  /** Minimum gap between objects' image bboxes and to the frame edge, px (default 4). */
  marginPx?: number;
  /** Draws per object before giving up (default 400). */
  maxAttempts?: number;
  seed?: number;
}

export interface RandomScene {
  camera: CameraModel;
  objects: ScenePlanar[];
  /** Indices in `objects` of the roundels (same order as RenderedFrame.truth). */
  markerIndices: number[];
  distanceRangeM: [number, number];
}

type Box = [number, number, number, number];
const overlaps = (a: Box, b: Box, m: number): boolean => !(a[2] + m < b[0] || b[2] + m < a[0] || a[3] + m < b[1] || b[3] + m < a[1]);

/** Places markers (and distractors) at random non-overlapping poses, fully inside the frame; deterministic for a seed. Spread the result into renderScene. */
export function randomMarkerScene(opts: RandomSceneOptions): RandomScene {
  const cam = validateCamera(opts.camera);
  const count = opts.count;
  if (!Number.isInteger(count) || count < 0 || count > 500)
    throw new Error(`randomMarkerScene: count must be an integer in 0..500, got ${count}`);
  const nDistract = opts.distractors ?? 0,
    nOcc = opts.occluders ?? 0;
  if (!Number.isInteger(nDistract) || nDistract < 0 || nDistract > 1000)
    throw new Error(`randomMarkerScene: distractors must be an integer in 0..1000, got ${nDistract}`);
  if (!Number.isInteger(nOcc) || nOcc < 0 || nOcc > count)
    throw new Error(`randomMarkerScene: occluders must be an integer in 0..count (${count}), got ${nOcc}`);
  const outer = opts.outerDiameterM ?? DEFAULT_OUTER_DIAMETER_M,
    inner = opts.innerDiameterM ?? DEFAULT_INNER_DIAMETER_M;
  const paperScale = opts.paperScale ?? 1.3;
  if (!(paperScale >= 1)) throw new Error(`randomMarkerScene: paperScale must be >= 1, got ${paperScale}`);
  const paperM = outer * paperScale;
  const maxTilt = ((opts.maxTiltDeg ?? 45) * Math.PI) / 180;
  if (!(maxTilt >= 0 && maxTilt < Math.PI / 2)) throw new Error(`randomMarkerScene: maxTiltDeg must be in 0..89, got ${opts.maxTiltDeg}`);
  const margin = opts.marginPx ?? 4,
    attempts = opts.maxAttempts ?? 400;
  const W = cam.width,
    H = cam.height,
    f = Math.min(cam.fx, cam.fy);
  let range = opts.distanceRangeM;
  if (!range) {
    const sidePx = Math.min(Math.sqrt((W * H * 0.3) / Math.max(1, count)), Math.min(W, H) / 3);
    const zNear = (f * paperM) / sidePx;
    range = [zNear, zNear * 1.5];
  }
  if (!(range[0] > 0 && range[1] >= range[0]))
    throw new Error(`randomMarkerScene: distanceRangeM must be [near, far] with 0 < near <= far, got ${JSON.stringify(range)}`);
  const rng = createRng(opts.seed ?? 1);
  const rValid = maxValidRadius(cam);
  const boxes: Box[] = [];
  const objects: ScenePlanar[] = [];
  const markerIndices: number[] = [];

  const tryPlace = (
    make: (position: Vec3, R: number[], r: Rng) => ScenePlanar,
    z0: number,
    z1: number,
    tiltMax: number,
  ): ScenePlanar | null => {
    for (let a = 0; a < attempts; a++) {
      const u = rng.uniform(0, W - 1),
        v = rng.uniform(0, H - 1);
      const [x, y] = undistortPixel(cam, u, v);
      if (!Number.isFinite(x)) continue;
      const z = rng.uniform(z0, z1);
      const position: Vec3 = [x * z, y * z, z];
      const R = facingCamera(position, rng.uniform(0, tiltMax), rng.uniform(0, 2 * Math.PI), rng.uniform(0, 2 * Math.PI));
      const obj = make(position, R, rng);
      const res = objectBBox(cam, prepareObject(obj, objects.length, 25, 230), rValid, 0);
      if (!res || res.minScalePxPerM === 0) continue;
      const bb = res.bbox;
      if (bb[0] < margin || bb[1] < margin || bb[2] > W - 1 - margin || bb[3] > H - 1 - margin) continue;
      if (boxes.some((b) => overlaps(b, bb, margin))) continue;
      boxes.push(bb);
      return obj;
    }
    return null;
  };

  for (let k = 0; k < count; k++) {
    let placed: ScenePlanar | null = null;
    for (let grow = 0; grow < 8 && !placed; grow++) {
      const s = 1.15 ** grow;
      placed = tryPlace(
        (position, R) => ({ kind: 'roundel', position, R, outerDiameterM: outer, innerDiameterM: inner, paperM }),
        range[0] * s,
        range[1] * s,
        maxTilt,
      );
    }
    if (!placed)
      throw new Error(
        `randomMarkerScene: could not place marker ${k + 1} of ${count} in ${W}x${H}; pass a larger distanceRangeM or fewer markers`,
      );
    markerIndices.push(objects.length);
    objects.push(placed);
  }

  const ratio = inner / outer;
  const distractor = (position: Vec3, R: number[], r: Rng): ScenePlanar => {
    const size = outer * r.uniform(0.5, 1.5);
    switch (r.int(0, 7)) {
      case 0:
      case 1: {
        let q = r.uniform(0.15, 0.85);
        if (Math.abs(q - ratio) < 0.1) q = q < ratio ? ratio - 0.1 : ratio + 0.1;
        return { kind: 'ring', position, R, outerDiameterM: size, innerDiameterM: size * q, paperM: r() < 0.5 ? size * 1.3 : 0 };
      }
      case 2:
        return { kind: 'disc', position, R, outerDiameterM: size * 0.6, paperM: r() < 0.5 ? size : 0 };
      case 3:
        return {
          kind: 'holedSquare',
          position,
          R,
          sideM: size,
          holeSizeM: size * r.uniform(0.3, 0.7),
          holeShape: r() < 0.5 ? 'round' : 'square',
          paperM: r() < 0.5 ? size * 1.3 : 0,
        };
      case 4:
      case 5: {
        const letters = 'OCDeo80|-/';
        const n = r.int(2, 6);
        let text = '';
        for (let q = 0; q < n; q++) text += letters[r.int(0, letters.length - 1)];
        return { kind: 'strokes', position, R, text, letterHeightM: size * 0.4, strokeWidthM: size * 0.4 * r.uniform(0.1, 0.25) };
      }
      case 6:
        return {
          kind: r() < 0.5 ? 'paper' : 'occluder',
          position,
          R,
          widthM: size,
          heightM: size * r.uniform(0.4, 1),
          grey: r.uniform(40, 240),
        };
      default:
        return { kind: 'checker', position, R, widthM: size, heightM: size, squareM: size / r.int(3, 6) };
    }
  };
  for (let k = 0; k < nDistract; k++) {
    const placed = tryPlace(distractor, range[0], range[1] * 1.5, Math.min(maxTilt + 0.2, 1.3));
    if (placed) objects.push(placed); // distractors are best-effort: a crowded frame simply gets fewer
  }

  for (let k = 0; k < nOcc; k++) {
    const m = objects[markerIndices[Math.floor((k * count) / nOcc)]];
    const z = m.position[2] * 0.9,
      s = z / m.position[2];
    const side = outer * 0.8;
    const ang = rng.uniform(0, 2 * Math.PI);
    const off = outer * rng.uniform(0.45, 0.7);
    const R = m.R;
    const position: Vec3 = [
      m.position[0] * s + off * (Math.cos(ang) * R[0] + Math.sin(ang) * R[1]) * s,
      m.position[1] * s + off * (Math.cos(ang) * R[3] + Math.sin(ang) * R[4]) * s,
      z + off * (Math.cos(ang) * R[6] + Math.sin(ang) * R[7]) * s,
    ];
    objects.push({
      kind: 'occluder',
      position,
      R: facingCamera(position),
      widthM: side * s,
      heightM: side * s,
      grey: rng.uniform(50, 140),
    });
  }
  return { camera: cam, objects, markerIndices, distanceRangeM: [range[0], range[1]] };
}
